//! `fluidrig bench loads`: Lobovsky et al. (2014)'s H = 300 mm dam break
//! (`config/scenes/dam_break_lobovsky.yaml`) against the experiment's pressure bands at
//! S1 and S3 and its surge front, for each density option and solver and at several
//! particle sizes. The comparison itself ([`compare`]) is what `tests/loads.rs` asserts
//! on a coarse copy.

use anyhow::Context;
use fluidrig_sim::probes::{ProbeSeries, ProbeValues};
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::dfsph::DfsphParams;
use fluidrig_sph::util::interpolate;
use fluidrig_sph::wcsph::{Density, DEFAULT_DENSITY_DIFFUSION};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The scene `bench loads` runs.
pub const LOBOVSKY_SCENE: &str = "config/scenes/dam_break_lobovsky.yaml";
/// The experiment's files, in `tests/data/`.
pub const S1_BAND: &str = "tests/data/lobovsky_2014_H300_S1_z3mm_percentiles.csv";
pub const S3_BAND: &str = "tests/data/lobovsky_2014_H300_S3_z30mm_percentiles.csv";
pub const FRONT: &str = "tests/data/lobovsky_2014_H300_surge_front_ETSIN.csv";

/// The window of the comparison, T = t sqrt(g / H) in [0, 7], and that of the first
/// impact's peak, T < 3.5 (the issue's).
pub const T_END: f64 = 7.0;
pub const T_FIRST_PEAK: f64 = 3.5;
/// Where the noise of S1 is measured (after the first impact), and the moving mean
/// that detrends it (s).
pub const NOISE_WINDOW: (f64, f64) = (4.0, 7.0);
pub const NOISE_DETREND_S: f64 = 0.05;
/// Where the convergence table reads the front's early travel (where it lags most).
pub const T_EARLY: f64 = 0.5;

/// Rows of an experiment's CSV: '#' lines are comments, the first other line the header.
pub fn read_rows(text: &str) -> anyhow::Result<Vec<Vec<f64>>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .enumerate()
        .map(|(i, l)| {
            l.split(',')
                .map(|x| x.trim().parse::<f64>().with_context(|| format!("row {}: `{x}` is no number", i + 1)))
                .collect()
        })
        .collect()
}

/// A percentile band: T, 2.5 %, median and 97.5 % of p / (rho g H).
pub struct Band {
    pub t: Vec<f64>,
    pub lo: Vec<f64>,
    pub median: Vec<f64>,
    pub hi: Vec<f64>,
}

impl Band {
    pub fn parse(text: &str) -> anyhow::Result<Band> {
        let rows = read_rows(text)?;
        anyhow::ensure!(rows.iter().all(|r| r.len() == 4), "a band has four columns: T, 2.5 %, median, 97.5 %");
        let col = |c: usize| rows.iter().map(|r| r[c]).collect();
        Ok(Band { t: col(0), lo: col(1), median: col(2), hi: col(3) })
    }
}

/// How one sensor's signal compares with its band.
#[derive(Debug, Clone, Serialize)]
pub struct SensorFit {
    /// Share of the samples with T in [0, 7] inside the 2.5-97.5 % band.
    pub inside: f64,
    /// The largest value for T < 3.5 (p / rho g H), its T, and the median curve's.
    pub peak: f64,
    pub peak_t: f64,
    pub median_peak: f64,
    /// Mean of p / (rho g H) over T in [4, 7], simulated and the median's.
    pub mean_late: f64,
    pub median_mean_late: f64,
    /// Standard deviation (Pa) of the signal over T in [4, 7] about its moving mean.
    pub noise_pa: f64,
}

impl SensorFit {
    /// The first peak's error against the median's peak (a fraction).
    pub fn peak_error(&self) -> f64 {
        self.peak / self.median_peak - 1.0
    }
}

/// Compares a pressure series (times in s, Pa) with `band`, for a column of height
/// `height` and rest density `rho0` under gravity `g`.
pub fn fit_sensor(t: &[f64], p: &[f64], band: &Band, height: f64, rho0: f64, g: f64) -> SensorFit {
    let scale = (g / height).sqrt();
    let unit = rho0 * g * height;
    let (mut inside, mut n) = (0usize, 0usize);
    let (mut peak, mut peak_t) = (f64::NEG_INFINITY, 0.0);
    let (mut late, mut late_median, mut n_late) = (0.0, 0.0, 0usize);
    for (&ti, &pi) in t.iter().zip(p) {
        let tt = ti * scale;
        let x = pi / unit;
        if tt > T_END {
            break;
        }
        let (Some(lo), Some(hi), Some(med)) = (
            interpolate(&band.t, &band.lo, tt),
            interpolate(&band.t, &band.hi, tt),
            interpolate(&band.t, &band.median, tt),
        ) else {
            continue;
        };
        n += 1;
        inside += (lo <= x && x <= hi) as usize;
        if tt < T_FIRST_PEAK && x > peak {
            (peak, peak_t) = (x, tt);
        }
        if tt >= NOISE_WINDOW.0 {
            late += x;
            late_median += med;
            n_late += 1;
        }
    }
    let median_peak = max_below(band, T_FIRST_PEAK);
    let nl = n_late.max(1) as f64;
    SensorFit {
        inside: inside as f64 / n.max(1) as f64,
        peak,
        peak_t,
        median_peak,
        mean_late: late / nl,
        median_mean_late: late_median / nl,
        noise_pa: noise(t, p, scale),
    }
}

/// Standard deviation of `p` about its centred moving mean of [`NOISE_DETREND_S`], over
/// the samples with T in [`NOISE_WINDOW`] whose whole window was sampled.
fn noise(t: &[f64], p: &[f64], scale: f64) -> f64 {
    let (mut sq, mut n) = (0.0, 0usize);
    let mut lo = 0;
    let mut hi = 0;
    let mut sum = 0.0;
    for i in 0..t.len() {
        let tt = t[i] * scale;
        // The window [t_i - w/2, t_i + w/2], kept as a running sum.
        while hi < t.len() && t[hi] <= t[i] + 0.5 * NOISE_DETREND_S + 1e-12 {
            sum += p[hi];
            hi += 1;
        }
        while t[lo] < t[i] - 0.5 * NOISE_DETREND_S - 1e-12 {
            sum -= p[lo];
            lo += 1;
        }
        let whole = t[i] - 0.5 * NOISE_DETREND_S >= t[0] - 1e-12 && hi < t.len();
        if (NOISE_WINDOW.0..=NOISE_WINDOW.1).contains(&tt) && whole {
            let d = p[i] - sum / (hi - lo) as f64;
            sq += d * d;
            n += 1;
        }
    }
    if n > 0 {
        (sq / n as f64).sqrt()
    } else {
        f64::NAN
    }
}

/// A simulated surge front in the experiment's units: travel X = (x - L) / H against
/// T = t sqrt(g / H).
pub struct Front {
    t: Vec<f64>,
    x: Vec<f64>,
}

/// The time shifts [`Front::best_shift`] tries: T from -0.5 to 0.5 by 0.01.
const SHIFTS: std::ops::RangeInclusive<i32> = -50..=50;

impl Front {
    /// The front probe's (t, x) series of a column of width `column` and height `height`.
    pub fn new(t: &[f64], x: &[f64], column: f64, height: f64, g: f64) -> Self {
        let scale = (g / height).sqrt();
        Front { t: t.iter().map(|t| t * scale).collect(), x: x.iter().map(|x| (x - column) / height).collect() }
    }

    /// X at `t` (T), where the series covers it.
    pub fn at(&self, t: f64) -> Option<f64> {
        interpolate(&self.t, &self.x, t)
    }

    /// Relative RMS error of X against the experiment's (T, X) rows over T >= 0.5 and
    /// until the front nears the far wall (X < 0.98 `travel`, the wall's X), the
    /// simulation read at T + `shift`; the number of points.
    pub fn error(&self, rows: &[Vec<f64>], travel: f64, shift: f64) -> (f64, usize) {
        let (mut sq, mut n) = (0.0, 0usize);
        for r in rows {
            let (te, xe) = (r[0], r[1]);
            if te < 0.5 || xe >= 0.98 * travel {
                continue;
            }
            let Some(xs) = self.at(te + shift) else { continue };
            sq += ((xs - xe) / xe).powi(2);
            n += 1;
        }
        ((sq / n.max(1) as f64).sqrt(), n)
    }

    /// The shift (T) of the simulation's clock that best fits the experiment, and the
    /// RMS error there: if the front's error is a late start, not a slow flow, a shift
    /// removes most of it. Only shifts that keep 80 % of the unshifted points count.
    pub fn best_shift(&self, rows: &[Vec<f64>], travel: f64) -> (f64, f64) {
        let (rms0, n0) = self.error(rows, travel, 0.0);
        let mut best = (0.0, rms0);
        for k in SHIFTS {
            let shift = 0.01 * k as f64;
            let (rms, n) = self.error(rows, travel, shift);
            if 5 * n >= 4 * n0 && rms < best.1 {
                best = (shift, rms);
            }
        }
        best
    }
}

/// One run of the Lobovsky dam break against the experiment.
#[derive(Debug, Clone, Serialize)]
pub struct LoadsRow {
    pub option: String,
    pub particle_radius_m: f64,
    /// The tank's `boundary_friction` in the run.
    pub boundary_friction: f64,
    pub fluid_particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub s1: SensorFit,
    pub s3: SensorFit,
    pub front_rms: f64,
    pub front_points: usize,
    /// The simulated front's travel X at T = [`T_EARLY`] (X = (x - column) / H, T = t sqrt(g / H)).
    pub front_early: f64,
    /// [`Front::best_shift`]: the clock shift (T) that best fits the experiment's front,
    /// and the front's RMS error with it.
    pub front_shift: f64,
    pub front_shifted_rms: f64,
}

/// The experiment's data, read from the repository at `root`.
pub struct Lobovsky {
    pub s1: Band,
    pub s3: Band,
    pub front: Vec<Vec<f64>>,
}

impl Lobovsky {
    pub fn load(root: &Path) -> anyhow::Result<Lobovsky> {
        let read = |rel: &str| {
            let p = root.join(rel);
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
        };
        Ok(Lobovsky {
            s1: Band::parse(&read(S1_BAND)?).context(S1_BAND)?,
            s3: Band::parse(&read(S3_BAND)?).context(S3_BAND)?,
            front: read_rows(&read(FRONT)?).context(FRONT)?,
        })
    }
}

fn scalar<'a>(series: &'a [ProbeSeries], name: &str) -> anyhow::Result<(&'a [f64], &'a [f64])> {
    let s = series.iter().find(|s| s.name == name).with_context(|| format!("the scene has no probe `{name}`"))?;
    match &s.value {
        ProbeValues::Scalar(v) => Ok((&s.t, v)),
        _ => anyhow::bail!("probe `{name}` is not a scalar one"),
    }
}

/// Compares a finished run of a Lobovsky scene (probes `S1`, `S3`, `front`) with the
/// experiment.
pub fn compare(sim: &Simulation, data: &Lobovsky, option: &str, wall_s: f64) -> anyhow::Result<LoadsRow> {
    let sc = &sim.scene;
    let series = sim.probes.series();
    let height = sc.fluid_height();
    let g = -sc.gravity[2];
    let rho0 = sc.solver.rest_density;
    let column = sc.fluid_blocks.iter().map(|b| b.max[0]).fold(f64::NEG_INFINITY, f64::max);
    let travel = sc.container.max[0] - column;
    let (t1, p1) = scalar(&series, "S1")?;
    let (t3, p3) = scalar(&series, "S3")?;
    let (tf, xf) = scalar(&series, "front")?;
    let front = Front::new(tf, xf, column, height, g);
    let wall_x = travel / height;
    let (front_rms, front_points) = front.error(&data.front, wall_x, 0.0);
    let (front_shift, front_shifted_rms) = front.best_shift(&data.front, wall_x);
    Ok(LoadsRow {
        option: option.to_string(),
        particle_radius_m: sc.solver.particle_radius,
        boundary_friction: sc.solver.boundary_friction,
        fluid_particles: sim.fluid_initial,
        steps: sim.steps,
        wall_s,
        s1: fit_sensor(t1, p1, &data.s1, height, rho0, g),
        s3: fit_sensor(t3, p3, &data.s3, height, rho0, g),
        front_rms,
        front_points,
        front_early: front.at(T_EARLY).unwrap_or(f64::NAN),
        front_shift,
        front_shifted_rms,
    })
}

/// A density option and solver of the benchmark (`--options` names them in kebab case:
/// summation, continuity, dfsph, dfsph-chebyshev, dfsph-flow).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum LoadsOption {
    Summation,
    Continuity,
    Dfsph,
    /// DFSPH at the column's fast settings (README, "Solvers"): Chebyshev's
    /// extrapolation at 0.9 and a looser tolerance, with its smoothing iterations.
    DfsphChebyshev,
    /// DFSPH's flow setting (`bench solution`'s `dfsph-flow`: WCSPH's compression, steps
    /// of 0.6 particle diameters); on request only, not among [`LoadsOption::ALL`].
    DfsphFlow,
}

impl LoadsOption {
    /// What the benchmark runs by default and `tests/loads.rs` checks.
    pub const ALL: [LoadsOption; 4] =
        [LoadsOption::Summation, LoadsOption::Continuity, LoadsOption::Dfsph, LoadsOption::DfsphChebyshev];

    /// [`LoadsOption::DfsphChebyshev`]'s settings.
    pub const CHEBYSHEV: DfsphParams = DfsphParams { chebyshev: 0.9, max_density_error: 8e-4, ..DfsphParams::DEFAULT };

    pub fn name(self) -> &'static str {
        match self {
            LoadsOption::Summation => "wcsph summation",
            LoadsOption::Continuity => "wcsph continuity (delta 0.1)",
            LoadsOption::Dfsph => "dfsph",
            LoadsOption::DfsphChebyshev => "dfsph chebyshev 0.9 at 8e-4",
            LoadsOption::DfsphFlow => super::solution::SolutionSetting::DfsphFlow.name(),
        }
    }

    /// `scene` under this option.
    pub fn apply(self, scene: &Scene) -> Scene {
        match self {
            LoadsOption::Summation => scene.with_method(Method::Wcsph).with_density(Density::Summation),
            LoadsOption::Continuity => scene
                .with_method(Method::Wcsph)
                .with_density(Density::Continuity { delta: DEFAULT_DENSITY_DIFFUSION as f32 }),
            LoadsOption::Dfsph => scene.with_method(Method::dfsph()),
            LoadsOption::DfsphChebyshev => scene.with_method(Method::Dfsph(LoadsOption::CHEBYSHEV)),
            LoadsOption::DfsphFlow => super::solution::SolutionSetting::DfsphFlow.apply(scene),
        }
    }
}

/// Runs `scene` under `option` to its end and compares it.
pub fn run(scene: &Scene, option: LoadsOption, data: &Lobovsky) -> anyhow::Result<LoadsRow> {
    let s = option.apply(scene);
    let start = Instant::now();
    let mut sim = Simulation::new(&s).map_err(|e| anyhow::anyhow!("{}: {e}", option.name()))?;
    sim.run_until(s.duration, |_| {}).map_err(|e| anyhow::anyhow!("{}: {e}", option.name()))?;
    compare(&sim, data, option.name(), start.elapsed().as_secs_f64())
}

/// What `fluidrig bench loads` runs: each of `options` (all when empty) at each particle
/// radius (`radii`, m) and wall friction (`frictions`, the tank's `boundary_friction`;
/// the scene's own where empty).
#[derive(Debug, Clone)]
pub struct LoadsRuns {
    pub radii: Vec<f64>,
    pub frictions: Vec<f64>,
    pub options: Vec<LoadsOption>,
    /// Fraction of the scene's duration to run.
    pub duration_factor: f64,
}

/// The benchmark: `runs`, a table in `loads.md` and the rows in `loads.json` under `out`.
pub fn loads(out: &Path, runs: &LoadsRuns) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = Lobovsky::load(&root)?;
    let base = Scene::load(&root.join(LOBOVSKY_SCENE)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let pick = |given: &[f64], own: f64| if given.is_empty() { vec![own] } else { given.to_vec() };
    let radii = pick(&runs.radii, base.solver.particle_radius);
    let frictions = pick(&runs.frictions, base.solver.boundary_friction);
    let options = if runs.options.is_empty() { LoadsOption::ALL.to_vec() } else { runs.options.clone() };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench loads\n\nLobovsky et al. 2014, H = 300 mm, {} threads; T = t sqrt(g/H), p in rho g H. \
         'inside': share of the samples over T in [0, 7] inside the experiment's 2.5-97.5 % band; 'peak': the \
         largest value for T < 3.5 against the median curve's (S1 {:.2}, S3 {:.2}); 'late': mean over T in [4, 7] \
         (median S1 {:.2}, S3 {:.2} there); noise: S1's standard deviation over T in [4, 7] about its 50 ms moving \
         mean; front: relative RMS error of the travel X = (x - L) / H over T >= 0.5 until the far wall.\n\n\
         | option | radius mm | wall friction | particles | steps | wall s | S1 inside | S1 peak (T) | S1 late | S1 noise Pa | S3 inside | S3 peak (T) | S3 late | front RMS |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        rayon::current_num_threads(),
        max_below(&data.s1, T_FIRST_PEAK),
        max_below(&data.s3, T_FIRST_PEAK),
        mean_between(&data.s1, NOISE_WINDOW),
        mean_between(&data.s3, NOISE_WINDOW),
    );
    let mut rows = Vec::new();
    for (&r, &friction) in radii.iter().flat_map(|r| frictions.iter().map(move |f| (r, f))) {
        for &option in &options {
            let mut scene = base.clone();
            scene.solver.particle_radius = r;
            scene.solver.boundary_friction = friction;
            scene.duration *= runs.duration_factor;
            println!("{} at r = {:.2} mm, wall friction {friction} ...", option.name(), 1e3 * r);
            let row = match run(&scene, option, &data) {
                Ok(row) => row,
                Err(e) => {
                    println!("  stopped: {e:#}");
                    let _ = writeln!(
                        md,
                        "| {} | {:.2} | {friction} | | | | stopped: {e} | | | | | | | |",
                        option.name(),
                        1e3 * r
                    );
                    continue;
                }
            };
            let line = format!(
                "| {} | {:.2} | {} | {} | {} | {:.0} | {:.2} | {:.2} ({:.2}) {:+.0} % | {:.3} | {:.0} | {:.2} | {:.2} ({:.2}) {:+.0} % | {:.3} | {:.3} |",
                row.option,
                1e3 * r,
                row.boundary_friction,
                row.fluid_particles,
                row.steps,
                row.wall_s,
                row.s1.inside,
                row.s1.peak,
                row.s1.peak_t,
                100.0 * row.s1.peak_error(),
                row.s1.mean_late,
                row.s1.noise_pa,
                row.s3.inside,
                row.s3.peak,
                row.s3.peak_t,
                100.0 * row.s3.peak_error(),
                row.s3.mean_late,
                row.front_rms,
            );
            println!("  {line}");
            let _ = writeln!(md, "{line}");
            rows.push(row);
        }
    }
    if radii.len() > 1 {
        md.push_str(&convergence(
            &rows,
            interpolate(
                &data.front.iter().map(|r| r[0]).collect::<Vec<_>>(),
                &data.front.iter().map(|r| r[1]).collect::<Vec<_>>(),
                T_EARLY,
            )
            .unwrap_or(f64::NAN),
        ));
    }
    super::write_table(out, "loads", &md, &rows)
}

/// The observed order of convergence of an error between two particle sizes,
/// ln(e_coarse / e_fine) / ln(r_coarse / r_fine); NaN where either error is 0 or not
/// finite.
pub fn observed_order(r_coarse: f64, e_coarse: f64, r_fine: f64, e_fine: f64) -> f64 {
    let (a, b) = (e_coarse.abs(), e_fine.abs());
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) || r_coarse <= r_fine {
        return f64::NAN;
    }
    (a / b).ln() / (r_coarse / r_fine).ln()
}

/// The convergence table: per option, the front's RMS error, its early travel (against
/// the experiment's `early` at T = 0.5) and S1's first-peak error at each radius, coarse
/// to fine, each with the observed order from the next coarser radius.
fn convergence(rows: &[LoadsRow], early: f64) -> String {
    let mut md = format!(
        "\n## Convergence\n\nObserved order p = ln(e_coarse / e_fine) / ln(r_coarse / r_fine) from the next coarser \
         radius; the early front is the travel X at T = {T_EARLY} (experiment {early:.3}), its error X - {early:.3}; the best shift is the clock shift of the simulation (read at T + shift) that fits the \
         experiment's front best, and the RMS error left with it: a late start is removed by a shift, a slow flow is not.\n\n\
         | option | radius mm | wall friction | front RMS | p | early front X | error | p | S1 peak error | p | best shift T | RMS shifted |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let mut groups: Vec<(&str, f64)> = Vec::new();
    for r in rows {
        if !groups.contains(&(r.option.as_str(), r.boundary_friction)) {
            groups.push((&r.option, r.boundary_friction));
        }
    }
    for (option, friction) in groups {
        let mut mine: Vec<&LoadsRow> =
            rows.iter().filter(|r| r.option == option && r.boundary_friction == friction).collect();
        mine.sort_by(|a, b| b.particle_radius_m.total_cmp(&a.particle_radius_m));
        let order = |k: usize, e: &dyn Fn(&LoadsRow) -> f64| {
            if k == 0 {
                String::new()
            } else {
                let (c, f) = (mine[k - 1], mine[k]);
                format!("{:.2}", observed_order(c.particle_radius_m, e(c), f.particle_radius_m, e(f)))
            }
        };
        for (k, r) in mine.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {option} | {:.2} | {friction} | {:.3} | {} | {:.3} | {:+.3} | {} | {:+.0} % | {} | {:+.2} | {:.3} |",
                1e3 * r.particle_radius_m,
                r.front_rms,
                order(k, &|r| r.front_rms),
                r.front_early,
                r.front_early - early,
                order(k, &|r| r.front_early - early),
                100.0 * r.s1.peak_error(),
                order(k, &|r| r.s1.peak_error()),
                r.front_shift,
                r.front_shifted_rms,
            );
        }
    }
    md
}

fn max_below(b: &Band, t_max: f64) -> f64 {
    b.t.iter().zip(&b.median).filter(|(t, _)| **t < t_max).map(|(_, m)| *m).fold(f64::NEG_INFINITY, f64::max)
}

fn mean_between(b: &Band, (lo, hi): (f64, f64)) -> f64 {
    let v: Vec<f64> = b.t.iter().zip(&b.median).filter(|(t, _)| (lo..=hi).contains(*t)).map(|(_, m)| *m).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::{observed_order, Front};

    #[test]
    fn best_shift_finds_a_late_start() {
        // X = T^2 / 2 in the experiment; the simulation starts 0.3 late and runs the
        // same (a clock shift removes all of it), then the same run 10 % slower (a
        // shift removes only part).
        let rows: Vec<Vec<f64>> = (0..40).map(|k| 0.5 + 0.05 * k as f64).map(|t| vec![t, 0.5 * t * t]).collect();
        let t: Vec<f64> = (0..400).map(|k| 0.01 * k as f64).collect();
        let late: Vec<f64> = t.iter().map(|t| 0.5 * (t - 0.3f64).max(0.0).powi(2)).collect();
        let front = Front::new(&t, &late, 0.0, 1.0, 1.0);
        let (shift, rms) = front.best_shift(&rows, 100.0);
        assert!((shift - 0.3).abs() < 0.011 && rms < 0.01, "shift {shift}, rms {rms}");
        assert!(front.error(&rows, 100.0, 0.0).0 > 0.3);
        let slow: Vec<f64> = t.iter().map(|t| 0.45 * t * t).collect();
        let (_, rms) = Front::new(&t, &slow, 0.0, 1.0, 1.0).best_shift(&rows, 100.0);
        assert!(rms > 0.02, "a 10 % slower flow keeps an error after any shift, got {rms}");
    }

    #[test]
    fn observed_order_reads_the_rate_of_a_known_error() {
        // e = C r^2 at r = 7.5 and 5 mm: order 2; a sign does not change it.
        let e = |r: f64| 3.0 * r * r;
        assert!((observed_order(7.5e-3, e(7.5e-3), 5e-3, -e(5e-3)) - 2.0).abs() < 1e-12);
        // An error that grows when refined has a negative order; none without an error.
        assert!(observed_order(7.5e-3, 0.1, 5e-3, 0.2) < 0.0);
        assert!(observed_order(7.5e-3, 0.0, 5e-3, 0.2).is_nan());
        assert!(observed_order(5e-3, 0.1, 7.5e-3, 0.2).is_nan());
    }
}
