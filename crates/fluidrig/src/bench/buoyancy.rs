//! `fluidrig bench buoyancy`: the floating box (`config/scenes/floating_box.yaml`, a 6 cm
//! cube) at three particle sizes and three densities under both solvers, its submerged
//! fraction at rest against Archimedes' rho_body / rho_water.

use anyhow::Context;
use fluidrig_sim::probes::ProbeValues;
use fluidrig_sim::scene::{BodySource, Method, Scene};
use fluidrig_sim::sim::Simulation;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// One case of the benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct BuoyancyRow {
    pub method: String,
    pub particle_radius_m: f64,
    pub density_kg_m3: f64,
    /// Mean submerged fraction over the last 0.3 s, and its spread there.
    pub submerged: f64,
    pub submerged_min: f64,
    pub submerged_max: f64,
    pub archimedes: f64,
    pub wall_s: f64,
}

/// Simulated seconds per case, and the window at its end that is averaged.
const DURATION: f64 = 1.2;
const WINDOW: f64 = 0.3;

/// The benchmark: `radii` (m) x `densities` (kg/m^3) x WCSPH at each of
/// `boundary_pressure` and DFSPH; a table in `buoyancy.md` and the rows in
/// `buoyancy.json` under `out`.
pub fn buoyancy(out: &Path, radii: &[f64], densities: &[f64], boundary_pressure: &[f64]) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let base = Scene::load(&root.join("config/scenes/floating_box.yaml")).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench buoyancy\n\nThe floating box (a 6 cm cube), {} threads: its submerged fraction (by volume, \
         at any tilt) averaged over the last {WINDOW} s of {DURATION} s, against Archimedes.\n\n\
         | method | radius mm | density | submerged (min-max) | Archimedes | error | wall s |\n|---|---|---|---|---|---|---|",
        rayon::current_num_threads()
    );
    let mut rows = Vec::new();
    let runs: Vec<(Method, Option<f64>)> =
        boundary_pressure.iter().map(|&b| (Method::Wcsph, Some(b))).chain([(Method::dfsph(), None)]).collect();
    for (method, bp) in runs {
        let label = match bp {
            Some(b) => format!("wcsph, boundary pressure {b}"),
            None => method.name().to_string(),
        };
        for &r in radii {
            for &rho in densities {
                let mut scene = base.with_method(method);
                if let Some(b) = bp {
                    scene.solver.boundary_pressure = b;
                }
                scene.solver.particle_radius = r;
                scene.duration = DURATION;
                let rho_water = scene.solver.rest_density;
                let BodySource::Primitive { mass, .. } = &mut scene.bodies[0].source else {
                    anyhow::bail!("floating_box's body is a primitive box")
                };
                *mass = rho * 0.06f64.powi(3);
                let start = Instant::now();
                let mut sim = Simulation::new(&scene).map_err(|e| anyhow::anyhow!("{e}"))?;
                let outcome = sim.run_until(scene.duration, |_| {});
                let wall_s = start.elapsed().as_secs_f64();
                if let Err(e) = outcome {
                    let _ = writeln!(md, "| {label} | {:.1} | {rho} | stopped: {e} | | | |", 1e3 * r);
                    continue;
                }
                let series = sim.probes.series();
                let s = series.iter().find(|s| s.name == "box").context("floating_box has a `box` probe")?;
                let ProbeValues::Bodies(v) = &s.value else { anyhow::bail!("`box` is a body_state probe") };
                let f: Vec<f64> =
                    s.t.iter()
                        .zip(v)
                        .filter(|(t, _)| **t >= DURATION - WINDOW - 1e-9)
                        .filter_map(|(_, b)| b.submerged_fraction)
                        .collect();
                anyhow::ensure!(!f.is_empty(), "no submerged fraction in the last {WINDOW} s");
                let mean = f.iter().sum::<f64>() / f.len() as f64;
                let (lo, hi) = f.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
                let row = BuoyancyRow {
                    method: label.clone(),
                    particle_radius_m: r,
                    density_kg_m3: rho,
                    submerged: mean,
                    submerged_min: lo,
                    submerged_max: hi,
                    archimedes: rho / rho_water,
                    wall_s,
                };
                let line = format!(
                    "| {} | {:.1} | {rho} | {mean:.3} ({lo:.3}-{hi:.3}) | {:.3} | {:+.3} | {wall_s:.0} |",
                    row.method,
                    1e3 * r,
                    row.archimedes,
                    mean - row.archimedes
                );
                println!("{line}");
                let _ = writeln!(md, "{line}");
                rows.push(row);
            }
        }
    }
    super::write_table(out, "buoyancy", &md, &rows)
}
