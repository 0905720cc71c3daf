//! `fluidrig bench ...`: timings and their context, printed as tables and JSON.
//! Nothing here is asserted; tests check physics, benchmarks report cost.

pub mod stability;
pub mod stepping;

use crate::scene::Scene;
use crate::sim::{Phase, Simulation};
use anyhow::Context;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The 3D dam break the speed benchmark scales: Koshizuka and Oka's column (L = 0.146 m,
/// 2L high, tank 4L) with a depth of L/4.
pub const SPEED_SCENE: &str = include_str!("../../config/scenes/dam_break_koshizuka_oka_fine.yaml");

/// One size of the speed benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedRow {
    pub fluid_particles: usize,
    pub boundary_particles: usize,
    pub particle_radius_m: f64,
    pub threads: usize,
    pub steps: usize,
    pub mean_fluid_neighbours: f64,
    pub us_per_particle_step: f64,
    pub ms_per_step: f64,
    /// Share of the step time spent in each phase, in percent.
    pub phase_percent: Vec<(String, f64)>,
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

/// Runs the dam break at each size for `steps` steps after 10 warm-up steps and
/// reports microseconds per fluid-particle step with the share of each phase.
pub fn speed(sizes: &[usize], steps: usize, json: Option<&Path>) -> anyhow::Result<()> {
    let base = Scene::from_yaml(SPEED_SCENE, "dam_break_koshizuka_oka_fine.yaml", "dam_break_koshizuka_oka_fine")?;
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    println!("dam break (Koshizuka & Oka, 3D, depth L/4), WCSPH + Akinci boundaries, {threads} threads, {steps} steps");
    println!(
        "{:>9} {:>9} {:>10} {:>7} {:>9} {:>10}  phases (% of step)",
        "fluid", "boundary", "radius_m", "neigh", "ms/step", "us/p-step"
    );
    for &target in sizes {
        let mut scene = base.clone();
        scene.solver.particle_radius = radius_for(&base, target);
        scene.probes.clear();
        let mut sim = Simulation::new(&scene)?;
        for _ in 0..10 {
            sim.step(f64::INFINITY)?;
        }
        sim.phase_times = Default::default();
        let t0 = Instant::now();
        for _ in 0..steps {
            sim.step(f64::INFINITY)?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let n = sim.world.fluid.len();
        let total = sim.phase_times.total().max(1e-12);
        let phase_percent: Vec<(String, f64)> =
            Phase::ALL.iter().map(|p| (p.name().to_string(), 100.0 * sim.phase_times.0[*p as usize] / total)).collect();
        let row = SpeedRow {
            fluid_particles: n,
            boundary_particles: sim.world.boundary.len(),
            particle_radius_m: scene.solver.particle_radius,
            threads,
            steps,
            mean_fluid_neighbours: sim.world.lists.fluid_pairs() as f64 / n.max(1) as f64,
            us_per_particle_step: wall * 1e6 / (steps as f64 * n as f64),
            ms_per_step: wall * 1e3 / steps as f64,
            phase_percent,
        };
        let phases: Vec<String> =
            row.phase_percent.iter().filter(|(_, v)| *v >= 0.5).map(|(k, v)| format!("{k} {v:.0}")).collect();
        println!(
            "{:>9} {:>9} {:>10.5} {:>7.1} {:>9.2} {:>10.3}  {}",
            row.fluid_particles,
            row.boundary_particles,
            row.particle_radius_m,
            row.mean_fluid_neighbours,
            row.ms_per_step,
            row.us_per_particle_step,
            phases.join(", ")
        );
        rows.push(row);
    }
    if let Some(p) = json {
        std::fs::write(p, serde_json::to_string_pretty(&rows)?).with_context(|| format!("writing {}", p.display()))?;
        println!("results written to {}", p.display());
    }
    Ok(())
}

/// `fluidrig bench sampling2d`: the paper's 2D relaxation experiment at several radii
/// (a table and an SVG plot), and the time to seed and relax a unit sphere at r = 0.01.
pub fn sampling2d(out_dir: &Path, iterations: u32) -> anyhow::Result<()> {
    use crate::sampling::{experiment_2d, sample, settling_iteration, SamplingParams};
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
    let sphere = crate::sampling::level_set::Primitive::Sphere { radius: 1.0 };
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
