//! `fluidrig bench ...`: timings and their context, printed as tables and JSON.
//! Nothing here is asserted; tests check physics, benchmarks report cost.

pub mod buoyancy;
pub mod fuzz;
pub mod loads;
pub mod record;
pub mod solution;
pub mod stability;
pub mod stepping;

use anyhow::Context;
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::{Phase, PhaseTimes, Simulation};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The 3D dam break the speed benchmark scales: Koshizuka and Oka's column (L = 0.146 m,
/// 2L high, tank 4L) with a depth of L/4.
pub const SPEED_SCENE: &str = include_str!("../../../../config/scenes/dam_break_koshizuka_oka_fine.yaml");

/// One size and thread count of the speed benchmark.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct SpeedRow {
    pub(crate) fluid_particles: usize,
    pub(crate) boundary_particles: usize,
    pub(crate) particle_radius_m: f64,
    pub(crate) threads: usize,
    pub(crate) steps: usize,
    pub(crate) mean_fluid_neighbours: f64,
    /// Microseconds per fluid-particle step, from the median step (robust to the
    /// machine's hiccups); `mean_us_per_particle_step` from the total.
    pub(crate) us_per_particle_step: f64,
    pub(crate) mean_us_per_particle_step: f64,
    /// From the fastest step: a busy machine only ever adds time to a step, so the
    /// fastest is the closest to what a quiet one gives.
    #[serde(default)]
    pub(crate) best_us_per_particle_step: f64,
    pub(crate) ms_per_step: f64,
    /// Peak resident memory of the row's process, per fluid particle.
    pub(crate) peak_rss_bytes_per_particle: Option<f64>,
    /// Share of the step time spent in each phase, in percent.
    pub(crate) phase_percent: Vec<(String, f64)>,
    /// Simulated seconds of the dam break run before the timed steps (0: the column
    /// at rest, particles still on their lattice).
    #[serde(default)]
    pub(crate) flow_s: f64,
    /// With more than one thread: the median one-thread step over the median step
    /// of this row, both from the same process, timed in alternating blocks (so
    /// both see the same states and the same spells of a busy machine).
    #[serde(default)]
    pub(crate) paired_speedup: Option<f64>,
    /// The same per phase: one-thread time per step over this row's, from the
    /// alternating blocks (which phase keeps the threads from scaling).
    #[serde(default)]
    pub(crate) paired_phase_speedup: Vec<(String, f64)>,
    /// The fastest one-thread step over the fastest step of this row, from the same
    /// alternating blocks.
    #[serde(default)]
    pub(crate) paired_best_speedup: Option<f64>,
    /// `wcsph` or `dfsph`.
    #[serde(default)]
    pub(crate) method: String,
    /// DFSPH: density and divergence-free iterations per timed step, and microseconds
    /// per fluid particle and iteration of the pressure phase (over the row's own steps).
    #[serde(default)]
    pub(crate) iterations_per_step: Option<f64>,
    #[serde(default)]
    pub(crate) us_per_particle_iteration: Option<f64>,
}

/// Steps that carry the dam break to the timed state quickly: the paper's CFL rule
/// (no acoustic limit) at three times its numbers, with steps of at most 1 ms; `cargo
/// bench --bench salva_side_by_side` runs this scene with it ("CFL x3, no acoustic")
/// and measures it stable and accurate. For `bench speed` only the state reached matters.
/// Writes a benchmark's table `md` to `NAME.md` and its `rows` to `NAME.json` under
/// `out`, and prints the table.
pub(crate) fn write_table<T: Serialize + ?Sized>(out: &Path, name: &str, md: &str, rows: &T) -> anyhow::Result<()> {
    std::fs::write(out.join(format!("{name}.md")), md).with_context(|| format!("writing {name}.md"))?;
    std::fs::write(out.join(format!("{name}.json")), serde_json::to_string_pretty(rows)?)
        .with_context(|| format!("writing {name}.json"))?;
    println!("{md}");
    Ok(())
}

pub fn fast_cfl() -> fluidrig_sph::time::Cfl {
    fluidrig_sph::time::Cfl {
        lambda_v: 0.3,
        lambda_f: 0.15,
        lambda_c: f64::INFINITY,
        dt_max: 1e-3,
        ..fluidrig_sph::time::Cfl::GLOBAL
    }
}

/// The mean of `f` over a run's `fluid_stats` samples (its first such probe), if it
/// has any.
pub(crate) fn stats_mean(
    probes: &[fluidrig_sim::probes::ProbeSeries],
    f: impl Fn(&fluidrig_sph::interpolation::FluidStats) -> f64,
) -> Option<f64> {
    probes.iter().find_map(|p| match &p.value {
        fluidrig_sim::probes::ProbeValues::Stats(v) if !v.is_empty() => {
            Some(v.iter().map(&f).sum::<f64>() / v.len() as f64)
        }
        _ => None,
    })
}

fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Radius that gives about `target` fluid particles in `scene` (count goes as r^-3).
pub fn radius_for(scene: &Scene, target: usize) -> f64 {
    let mut s = scene.clone();
    for _ in 0..4 {
        let n = s.fluid_particle_count().max(1) as f64;
        s.solver.particle_radius *= (n / target as f64).cbrt();
    }
    s.solver.particle_radius
}

/// [`SPEED_SCENE`] at about `target` fluid particles, without probes (what `bench
/// speed` and the salva side-by-side benchmark run).
pub fn speed_scene(target: usize) -> anyhow::Result<Scene> {
    let base = Scene::from_yaml(SPEED_SCENE, "dam_break_koshizuka_oka_fine.yaml", "dam_break_koshizuka_oka_fine")?;
    let mut scene = base.clone();
    scene.solver.particle_radius = radius_for(&base, target);
    scene.probes.clear();
    Ok(scene)
}

/// Peak resident set size of this process (Linux `VmHWM`), bytes.
pub fn peak_rss_bytes() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// One row of the speed benchmark: the dam break at about `target` fluid particles
/// with `threads` workers for `steps` timed steps after `flow_s` simulated seconds of
/// the dam break (see [`fast_cfl`]) and 10 warm-up steps. Runs in a process of its
/// own (`bench speed` starts one per row) so that its peak memory is its own. With
/// `paired` (and more than one thread) it also times one-thread steps, in blocks of 5
/// alternating with the row's own, for [`SpeedRow::paired_speedup`]; that row's peak
/// memory is not the row's (glibc keeps freed blocks in each thread's arena), so
/// `bench speed` runs it in a process of its own too.
pub fn speed_row(
    target: usize,
    threads: usize,
    steps: usize,
    flow_s: f64,
    paired: bool,
    method: Method,
) -> anyhow::Result<SpeedRow> {
    let scene = speed_scene(target)?.with_method(method);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("worker threads")?;
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().context("worker thread")?;
    let mut sim = pool.install(|| Simulation::new(&scene))?;
    let stepper = sim.stepper;
    // DFSPH's own steps are already as long as the flow allows.
    if method == Method::Wcsph {
        sim.stepper = fluidrig_sph::time::Stepper::GlobalCfl(fast_cfl());
    }
    pool.install(|| -> anyhow::Result<()> {
        while sim.t < flow_s {
            sim.step(flow_s - sim.t)?;
        }
        Ok(())
    })?;
    sim.stepper = stepper;
    let step = |sim: &mut Simulation, on: &rayon::ThreadPool| -> anyhow::Result<f64> {
        let t0 = Instant::now();
        on.install(|| sim.step(f64::INFINITY))?;
        Ok(t0.elapsed().as_secs_f64())
    };
    for _ in 0..10 {
        step(&mut sim, &pool)?;
    }
    let (mut times, mut single_times) = (Vec::with_capacity(steps), Vec::new());
    let (mut phases, mut single_phases) = (PhaseTimes::default(), PhaseTimes::default());
    let mut iterations = 0u64;
    let solver_iterations =
        |sim: &Simulation| sim.solve_stats.density_iterations + sim.solve_stats.divergence_iterations;
    const BLOCK: usize = 5;
    while times.len() < steps {
        sim.phase_times = Default::default();
        let before = solver_iterations(&sim);
        for _ in 0..BLOCK.min(steps - times.len()) {
            times.push(step(&mut sim, &pool)?);
        }
        iterations += solver_iterations(&sim) - before;
        phases.add(&sim.phase_times);
        if paired && threads > 1 {
            sim.phase_times = Default::default();
            for _ in 0..BLOCK {
                single_times.push(step(&mut sim, &single)?);
            }
            single_phases.add(&sim.phase_times);
        }
    }
    let n = sim.world.fluid.len();
    let total: f64 = times.iter().sum();
    let best = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
    let best_step = best(&times);
    let median_step = median(&mut times);
    let phase_total = phases.total().max(1e-12);
    let dfsph = sim.world.dfsph.is_some();
    Ok(SpeedRow {
        method: method.name().to_string(),
        iterations_per_step: dfsph.then(|| iterations as f64 / steps as f64),
        us_per_particle_iteration: (dfsph && iterations > 0)
            .then(|| phases.0[Phase::Pressure as usize] * 1e6 / (iterations as f64 * n as f64)),
        fluid_particles: n,
        boundary_particles: sim.world.boundary.len(),
        particle_radius_m: scene.solver.particle_radius,
        threads,
        steps,
        mean_fluid_neighbours: sim.world.lists.fluid_pairs() as f64 / n.max(1) as f64,
        us_per_particle_step: median_step * 1e6 / n as f64,
        mean_us_per_particle_step: total * 1e6 / (steps as f64 * n as f64),
        best_us_per_particle_step: best_step * 1e6 / n as f64,
        ms_per_step: median_step * 1e3,
        peak_rss_bytes_per_particle: peak_rss_bytes().map(|b| b / n as f64),
        phase_percent: Phase::ALL
            .iter()
            .map(|p| (p.name().to_string(), 100.0 * phases.0[*p as usize] / phase_total))
            .collect(),
        flow_s,
        paired_best_speedup: (!single_times.is_empty()).then(|| best(&single_times) / best_step),
        paired_speedup: (!single_times.is_empty()).then(|| median(&mut single_times) / median_step),
        paired_phase_speedup: if single_times.is_empty() {
            Vec::new()
        } else {
            Phase::ALL
                .iter()
                .filter(|p| phases.0[**p as usize] > 0.0)
                .map(|p| {
                    let per_step = |t: &PhaseTimes, n: usize| t.0[*p as usize] / n as f64;
                    (p.name().to_string(), per_step(&single_phases, single_times.len()) / per_step(&phases, steps))
                })
                .collect()
        },
    })
}

/// Runs [`speed_row`] for each size (ascending) and thread count, each in a child
/// process (`fluidrig bench speed-row`); prints a table of microseconds per
/// fluid-particle step (median step), the share of each phase, the speedup over one
/// thread and the peak memory per particle; writes `DIR/speed.json` and `DIR/speed.svg`.
pub fn speed(
    sizes: &[usize],
    steps: usize,
    threads: &[usize],
    flow_s: f64,
    method: Method,
    out_dir: &Path,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let exe = std::env::current_exe().context("locating the fluidrig binary")?;
    let mut sizes = sizes.to_vec();
    sizes.sort_unstable();
    let mut rows: Vec<SpeedRow> = Vec::new();
    let run_row = |target: usize, nt: usize, paired: bool| -> anyhow::Result<SpeedRow> {
        let mut cmd = std::process::Command::new(&exe);
        cmd.args(["bench", "speed-row", "--size", &target.to_string(), "--threads", &nt.to_string()]).args([
            "--steps",
            &steps.to_string(),
            "--flow-s",
            &flow_s.to_string(),
            "--method",
            method.name(),
        ]);
        if paired {
            cmd.arg("--paired");
        }
        let out = cmd.output().context("running a benchmark row")?;
        if !out.status.success() {
            anyhow::bail!("benchmark row {target} x {nt} failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        serde_json::from_slice(&out.stdout).context("reading a benchmark row")
    };
    let state = if flow_s > 0.0 { format!("after {flow_s} s of flow") } else { "column at rest".to_string() };
    println!(
        "dam break (Koshizuka & Oka, 3D, depth L/4), {} + Akinci boundaries, {steps} timed steps per row, {state}",
        method.name().to_uppercase()
    );
    println!("speedup: over the 1-thread row; paired: over 1-thread steps timed in the same process, alternating");
    println!(
        "us/p-step and paired from the median steps; best: from the fastest steps (a busy machine only adds time)"
    );
    println!(
        "{:>9} {:>9} {:>10} {:>7} {:>7} {:>9} {:>10} {:>8} {:>9} {:>7} {:>7} {:>8}  phases (% of step)",
        "fluid",
        "boundary",
        "radius_m",
        "threads",
        "neigh",
        "ms/step",
        "us/p-step",
        "best us",
        "speedup",
        "paired",
        "best",
        "B/part"
    );
    for &target in &sizes {
        for &nt in threads {
            let mut row = run_row(target, nt, false)?;
            if nt > 1 && threads.contains(&1) {
                let paired = run_row(target, nt, true)?;
                row.paired_speedup = paired.paired_speedup;
                row.paired_best_speedup = paired.paired_best_speedup;
                row.paired_phase_speedup = paired.paired_phase_speedup;
            }
            let times = |s: Option<f64>| s.map_or("-".to_string(), |s| format!("{s:.2}x"));
            let one = rows.iter().find(|r| r.fluid_particles == row.fluid_particles && r.threads == 1);
            let speedup = times(one.map(|o| o.us_per_particle_step / row.us_per_particle_step));
            let phases: Vec<String> =
                row.phase_percent.iter().filter(|(_, v)| *v >= 0.5).map(|(k, v)| format!("{k} {v:.0}")).collect();
            let iters = match (row.iterations_per_step, row.us_per_particle_iteration) {
                (Some(i), Some(u)) => format!("; {i:.1} solver iterations a step, {u:.4} us per particle-iteration"),
                _ => String::new(),
            };
            println!(
                "{:>9} {:>9} {:>10.5} {:>7} {:>7.1} {:>9.2} {:>10.3} {:>8.3} {:>9} {:>7} {:>7} {:>8.0}  {}{iters}",
                row.fluid_particles,
                row.boundary_particles,
                row.particle_radius_m,
                row.threads,
                row.mean_fluid_neighbours,
                row.ms_per_step,
                row.us_per_particle_step,
                row.best_us_per_particle_step,
                speedup,
                times(row.paired_speedup),
                times(row.paired_best_speedup),
                row.peak_rss_bytes_per_particle.unwrap_or(f64::NAN),
                phases.join(", ")
            );
            rows.push(row);
        }
    }
    let series: Vec<(String, Vec<(f64, f64)>)> = threads
        .iter()
        .map(|&nt| {
            let pts = rows
                .iter()
                .filter(|r| r.threads == nt)
                .map(|r| ((r.fluid_particles as f64).log10(), r.us_per_particle_step))
                .collect();
            (format!("{nt} thread{}", if nt == 1 { "" } else { "s" }), pts)
        })
        .collect();
    let series: Vec<crate::plot::Series> =
        series.iter().map(|(n, p)| crate::plot::Series { name: n, points: p.clone() }).collect();
    let title = format!("{} dam break: cost per fluid-particle step", method.name().to_uppercase());
    let svg = crate::plot::line_chart(&title, "log10(fluid particles)", "microseconds per particle-step", &series);
    let stem = match method {
        Method::Wcsph => "speed".to_string(),
        Method::Dfsph(_) => format!("speed_{}", method.name()),
    };
    let (json, plot) = (out_dir.join(format!("{stem}.json")), out_dir.join(format!("{stem}.svg")));
    std::fs::write(&plot, svg)?;
    std::fs::write(&json, serde_json::to_string_pretty(&rows)?)?;
    println!("data: {}, plot: {}", json.display(), plot.display());
    Ok(())
}

/// `fluidrig bench sampling2d`: the paper's 2D relaxation experiment at several radii
/// (a table and an SVG plot), and the time to seed and relax a unit sphere at r = 0.01.
pub fn sampling2d(out_dir: &Path, iterations: u32) -> anyhow::Result<()> {
    use fluidrig_sph::sampling::{experiment_2d, sample, settling_iteration, SamplingParams};
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let radii = [0.006, 0.008, 0.01];
    println!(
        "2D experiment: 100 random points in 0.1 x 0.1, {iterations} iterations; violations of the Poisson criterion"
    );
    println!(
        "{:>7} {:>9} {:>10} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "r", "method", "start", "iter 10", "iter 30", "final", "settles at", "time ms"
    );
    let mut runs = Vec::new();
    let mut series = Vec::new();
    for &r in &radii {
        let e = experiment_2d(r, 2024, iterations);
        for (name, log, secs) in
            [("gradient", &e.density_gradient, e.seconds_density_gradient), ("random", &e.random, e.seconds_random)]
        {
            let v = &log.violations;
            let at = |i: usize| v.get(i - 1).copied().unwrap_or(0);
            println!(
                "{r:>7} {name:>9} {:>10} {:>10} {:>10} {:>10} {:>12} {:>12.3}",
                e.initial_violations,
                at(10),
                at(30),
                v.last().copied().unwrap_or(0),
                settling_iteration(v, 1),
                secs * 1e3
            );
            if r == 0.008 {
                let mut pts = vec![(0.0, e.initial_violations as f64)];
                pts.extend(v.iter().enumerate().map(|(i, &c)| ((i + 1) as f64, c as f64)));
                series.push(crate::plot::Series {
                    name: if name == "gradient" { "density gradient (paper)" } else { "random (Schechter-Bridson)" },
                    points: pts,
                });
            }
        }
        runs.push(e);
    }
    let svg = crate::plot::line_chart(
        "Poisson-disk violations, 100 points, r = 0.008",
        "iteration",
        "points violating the criterion",
        &series,
    );
    let svg_path = out_dir.join("sampling2d.svg");
    std::fs::write(&svg_path, svg)?;
    std::fs::write(out_dir.join("sampling2d.json"), serde_json::to_string_pretty(&runs)?)?;
    println!("plot: {}, data: {}", svg_path.display(), out_dir.join("sampling2d.json").display());

    // The issue's "about 36k samples" at r = 0.01 matches hexagonal packing at a
    // spacing of 2 r; a Poisson-disk set with minimum distance r has about 97k. Both
    // radii are timed.
    let sphere = fluidrig_sph::sampling::level_set::Primitive::Sphere { radius: 1.0 };
    for r in [0.01, 0.02] {
        let t0 = Instant::now();
        let s = sample(&sphere, &SamplingParams::paper(r, 1));
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "unit sphere, Poisson radius {r}, {} threads: {} samples; seeding {:.3} s, 30 relaxation sweeps {:.3} s \
             (seed + relax {:.3} s), maximality pass {:.3} s, total {wall:.3} s",
            rayon::current_num_threads(),
            s.set.points.len(),
            s.seconds[0],
            s.seconds[1],
            s.seconds[0] + s.seconds[1],
            s.seconds[2]
        );
    }
    Ok(())
}
