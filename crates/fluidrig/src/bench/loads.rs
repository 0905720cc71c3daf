//! `fluidrig bench loads`: Lobovsky et al. (2014)'s H = 300 mm dam break
//! (`config/scenes/dam_break_lobovsky.yaml`) against the experiment's pressure bands at
//! S1 and S3 and its surge front, for each density option and solver and at several
//! particle sizes. The comparison itself ([`compare`]) is what `tests/loads.rs` asserts
//! on a coarse copy.

use anyhow::Context;
use fluidrig_sim::probes::{ProbeSeries, ProbeValues};
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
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

/// Relative RMS error of the surge front's travel X = (x - L) / H against the
/// experiment's (T, X) rows over T >= 0.5 and until the front nears the far wall
/// (X < 0.98 of the travel there); the number of points.
pub fn front_error(
    t: &[f64],
    x: &[f64],
    rows: &[Vec<f64>],
    column: f64,
    height: f64,
    travel: f64,
    g: f64,
) -> (f64, usize) {
    let scale = (g / height).sqrt();
    let tt: Vec<f64> = t.iter().map(|t| t * scale).collect();
    let xx: Vec<f64> = x.iter().map(|x| (x - column) / height).collect();
    let (mut sq, mut n) = (0.0, 0usize);
    for r in rows {
        let (te, xe) = (r[0], r[1]);
        if te < 0.5 || xe >= 0.98 * travel / height {
            continue;
        }
        let Some(xs) = interpolate(&tt, &xx, te) else { continue };
        sq += ((xs - xe) / xe).powi(2);
        n += 1;
    }
    ((sq / n.max(1) as f64).sqrt(), n)
}

/// One run of the Lobovsky dam break against the experiment.
#[derive(Debug, Clone, Serialize)]
pub struct LoadsRow {
    pub option: String,
    pub particle_radius_m: f64,
    pub fluid_particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub s1: SensorFit,
    pub s3: SensorFit,
    pub front_rms: f64,
    pub front_points: usize,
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
    let (front_rms, front_points) = front_error(tf, xf, &data.front, column, height, travel, g);
    Ok(LoadsRow {
        option: option.to_string(),
        particle_radius_m: sc.solver.particle_radius,
        fluid_particles: sim.fluid_initial,
        steps: sim.steps,
        wall_s,
        s1: fit_sensor(t1, p1, &data.s1, height, rho0, g),
        s3: fit_sensor(t3, p3, &data.s3, height, rho0, g),
        front_rms,
        front_points,
    })
}

/// A density option and solver of the benchmark.
#[derive(Debug, Clone, Copy)]
pub enum LoadsOption {
    Summation,
    Continuity,
    Dfsph,
}

impl LoadsOption {
    pub const ALL: [LoadsOption; 3] = [LoadsOption::Summation, LoadsOption::Continuity, LoadsOption::Dfsph];

    pub fn name(self) -> &'static str {
        match self {
            LoadsOption::Summation => "wcsph summation",
            LoadsOption::Continuity => "wcsph continuity (delta 0.1)",
            LoadsOption::Dfsph => "dfsph",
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

/// The benchmark: every option at every particle radius (`radii`, m; the scene's own
/// when empty), a table in `loads.md` and the rows in `loads.json` under `out`.
pub fn loads(out: &Path, radii: &[f64], duration_factor: f64) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = Lobovsky::load(&root)?;
    let base = Scene::load(&root.join(LOBOVSKY_SCENE)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let radii: Vec<f64> = if radii.is_empty() { vec![base.solver.particle_radius] } else { radii.to_vec() };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench loads\n\nLobovsky et al. 2014, H = 300 mm, {} threads; T = t sqrt(g/H), p in rho g H. \
         'inside': share of the samples over T in [0, 7] inside the experiment's 2.5-97.5 % band; 'peak': the \
         largest value for T < 3.5 against the median curve's (S1 {:.2}, S3 {:.2}); 'late': mean over T in [4, 7] \
         (median S1 {:.2}, S3 {:.2} there); noise: S1's standard deviation over T in [4, 7] about its 50 ms moving \
         mean; front: relative RMS error of the travel X = (x - L) / H over T >= 0.5 until the far wall.\n\n\
         | option | radius mm | particles | steps | wall s | S1 inside | S1 peak (T) | S1 late | S1 noise Pa | S3 inside | S3 peak (T) | S3 late | front RMS |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|",
        rayon::current_num_threads(),
        max_below(&data.s1, T_FIRST_PEAK),
        max_below(&data.s3, T_FIRST_PEAK),
        mean_between(&data.s1, NOISE_WINDOW),
        mean_between(&data.s3, NOISE_WINDOW),
    );
    let mut rows = Vec::new();
    for &r in &radii {
        for option in LoadsOption::ALL {
            let mut scene = base.clone();
            scene.solver.particle_radius = r;
            scene.duration *= duration_factor;
            println!("{} at r = {:.2} mm ...", option.name(), 1e3 * r);
            let row = match run(&scene, option, &data) {
                Ok(row) => row,
                Err(e) => {
                    println!("  stopped: {e:#}");
                    let _ = writeln!(md, "| {} | {:.2} | | | | stopped: {e} | | | | | | | |", option.name(), 1e3 * r);
                    continue;
                }
            };
            let line = format!(
                "| {} | {:.2} | {} | {} | {:.0} | {:.2} | {:.2} ({:.2}) {:+.0} % | {:.3} | {:.0} | {:.2} | {:.2} ({:.2}) {:+.0} % | {:.3} | {:.3} |",
                row.option,
                1e3 * r,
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
    super::write_table(out, "loads", &md, &rows)
}

fn max_below(b: &Band, t_max: f64) -> f64 {
    b.t.iter().zip(&b.median).filter(|(t, _)| **t < t_max).map(|(_, m)| *m).fold(f64::NEG_INFINITY, f64::max)
}

fn mean_between(b: &Band, (lo, hi): (f64, f64)) -> f64 {
    let v: Vec<f64> = b.t.iter().zip(&b.median).filter(|(t, _)| (lo..=hi).contains(*t)).map(|(_, m)| *m).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
