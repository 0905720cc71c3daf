//! `fluidrig bench stepping`: constant, global-CFL and individual steps of WCSPH, and
//! DFSPH's global CFL steps, on the same scenes, each against a reference run with a small constant step, as error against
//! run time (METHOD.md section 5; the paper's Table 2).
//!
//! Errors are measured on what the scenes' probes record: the surge front, the water
//! heights at the gauges and, with a body, its trajectory; each is the RMS difference
//! from the reference over the run's samples, the reference interpolated linearly in
//! time. The combined error is their mean, each divided by a length of the scene (the
//! front by the tank's length, heights by the column's height, the body by its size)
//! so that one number ranks the runs.

use crate::plot::{line_chart, Series};
use anyhow::Context;
use fluidrig_sim::probes::{ProbeSeries, ProbeValues};
use fluidrig_sim::scene::{BodySource, Method, Scene};
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::time::{Cfl, Stepper};
use fluidrig_sph::util::interpolate;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The two scenes: the paper's breaking dam with obstacles, scaled, and a dam break
/// carrying a floating box.
pub const SCENES: [(&str, &str); 2] = [
    ("dam_break_obstacles", include_str!("../../../../config/scenes/dam_break_obstacles.yaml")),
    ("dam_break_floating_body", include_str!("../../../../config/scenes/dam_break_floating_body.yaml")),
];

/// One run of one scene.
#[derive(Debug, Clone, Serialize)]
pub struct SteppingRun {
    pub(crate) scene: String,
    /// What was run, e.g. `individual x0.5 (no acoustic)`.
    pub(crate) label: String,
    pub(crate) mode: &'static str,
    /// CFL numbers relative to the mode's defaults (1 for constant steps).
    pub(crate) cfl_scale: f64,
    pub(crate) acoustic_limit: bool,
    pub(crate) wall_s: f64,
    pub(crate) steps: u64,
    pub(crate) mean_dt_s: f64,
    pub(crate) min_dt_s: f64,
    pub(crate) mean_active_fraction: f64,
    pub(crate) fluid_particles: usize,
    pub(crate) escaped: u64,
    /// Mean over the run of the fluid's mean |rho / rho0 - 1|.
    pub(crate) mean_density_error: f64,
    /// Failure, if the run blew up.
    pub(crate) error: Option<String>,
    pub(crate) front_rms_m: Option<f64>,
    pub(crate) heights_rms_m: Option<f64>,
    pub(crate) body_rms_m: Option<f64>,
    /// Mean of the relative errors (see the module's doc); `None` for the reference.
    pub(crate) combined_error: Option<f64>,
}

struct Outcome {
    run: SteppingRun,
    probes: Vec<ProbeSeries>,
}

fn run(scene: &Scene, label: String, stepper: Stepper, cfl_scale: f64, acoustic: bool) -> Outcome {
    let mut s = scene.clone();
    s.time_stepping = stepper;
    let t0 = Instant::now();
    let (result, sim) = match Simulation::new(&s) {
        Ok(mut sim) => {
            let r = sim.run_until(s.duration, |_| {});
            (r, Some(sim))
        }
        Err(e) => (Err(e), None),
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let probes = sim.as_ref().map(|s| s.probes.series()).unwrap_or_default();
    let mean_density_error = super::stats_mean(&probes, |s| s.mean_density_error).unwrap_or(f64::NAN);
    let run = SteppingRun {
        scene: s.name.clone(),
        label,
        mode: stepper.mode(),
        cfl_scale,
        acoustic_limit: acoustic,
        wall_s,
        steps: sim.as_ref().map_or(0, |s| s.steps),
        mean_dt_s: sim.as_ref().map_or(0.0, |s| s.dt_stats.sum / s.steps.max(1) as f64),
        min_dt_s: sim.as_ref().map_or(0.0, |s| s.dt_stats.min),
        mean_active_fraction: sim.as_ref().map_or(0.0, |s| s.active_fraction()),
        fluid_particles: sim.as_ref().map_or(0, |s| s.world.fluid.len()),
        escaped: sim.as_ref().map_or(0, |s| s.world.escaped),
        mean_density_error,
        error: result.err().map(|e| e.to_string()),
        front_rms_m: None,
        heights_rms_m: None,
        body_rms_m: None,
        combined_error: None,
    };
    Outcome { run, probes }
}

/// RMS difference between a run's samples and the reference's, interpolated at the
/// run's times (over the reference's time range).
fn rms(t: &[f64], v: &[f64], rt: &[f64], rv: &[f64]) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (&ti, &vi) in t.iter().zip(v) {
        let Some(r) = interpolate(rt, rv, ti) else { continue };
        if vi.is_finite() && r.is_finite() {
            sum += (vi - r) * (vi - r);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

fn errors(scene: &Scene, run: &mut SteppingRun, probes: &[ProbeSeries], reference: &[ProbeSeries]) {
    let (mut heights, mut parts) = (Vec::new(), Vec::new());
    let c = &scene.container;
    let column = scene.fluid_height();
    for p in probes {
        let Some(r) = reference.iter().find(|r| r.name == p.name) else { continue };
        match (&p.value, &r.value) {
            (ProbeValues::Scalar(v), ProbeValues::Scalar(rv)) => {
                let Some(e) = rms(&p.t, v, &r.t, rv) else { continue };
                if p.kind == "surge_front" {
                    run.front_rms_m = Some(e);
                    parts.push(e / (c.max[0] - c.min[0]));
                } else if p.kind == "water_height" {
                    heights.push(e);
                }
            }
            (ProbeValues::Bodies(v), ProbeValues::Bodies(rv)) => {
                let rt = &r.t;
                let mut sq = 0.0;
                for a in 0..3 {
                    let x: Vec<f64> = v.iter().map(|s| s.position_m[a]).collect();
                    let rx: Vec<f64> = rv.iter().map(|s| s.position_m[a]).collect();
                    sq += rms(&p.t, &x, rt, &rx).unwrap_or(f64::NAN).powi(2);
                }
                let e = sq.sqrt();
                run.body_rms_m = Some(e);
                let size = scene
                    .bodies
                    .iter()
                    .find_map(|b| match &b.source {
                        BodySource::Primitive { shape, .. } => Some(shape.volume().cbrt()),
                        BodySource::Urdf { .. } | BodySource::UrdfText { .. } => None,
                    })
                    .unwrap_or(column);
                parts.push(e / size);
            }
            _ => {}
        }
    }
    if !heights.is_empty() {
        let e = (heights.iter().map(|e| e * e).sum::<f64>() / heights.len() as f64).sqrt();
        run.heights_rms_m = Some(e);
        parts.push(e / column);
    }
    if run.error.is_none() && !parts.is_empty() {
        run.combined_error = Some(parts.iter().sum::<f64>() / parts.len() as f64);
    }
}

/// Every mode on `scene`: the CFL variants, constant steps at the smallest stable
/// CFL step and half of it, and the noise floor; then the reference run.
fn run_modes(scene: &Scene, name: &str) -> anyhow::Result<(Vec<Outcome>, Outcome)> {
    // Global CFL first: its smallest step is the largest constant step known to be
    // stable for this flow.
    let mut outcomes = Vec::new();
    let variants: Vec<(String, Stepper, f64, bool)> = [1.0, 0.5]
        .into_iter()
        .flat_map(|k: f64| {
            let g = Cfl { lambda_v: k * 0.1, lambda_f: k * 0.05, lambda_c: k * 0.2, ..Cfl::GLOBAL };
            let i = Cfl { lambda_v: k * 0.05, lambda_f: k * 0.025, lambda_c: k * 0.2, ..Cfl::INDIVIDUAL };
            let no = |c: Cfl| Cfl { lambda_c: f64::INFINITY, ..c };
            [
                (format!("global_cfl x{k}"), Stepper::GlobalCfl(g), k, true),
                (format!("individual x{k}"), Stepper::Individual(i), k, true),
                (format!("global_cfl x{k} (no acoustic)"), Stepper::GlobalCfl(no(g)), k, false),
                (format!("individual x{k} (no acoustic)"), Stepper::Individual(no(i)), k, false),
            ]
        })
        .collect();
    for (label, stepper, k, acoustic) in variants {
        let o = run(scene, label, stepper, k, acoustic);
        println!(
            "  {:<34} {:>7.1} s, {:>6} steps, active {:.2}",
            o.run.label, o.run.wall_s, o.run.steps, o.run.mean_active_fraction
        );
        outcomes.push(o);
    }
    // DFSPH at its CFL number and half of it, with its 5 ms step bound.
    let dfsph = scene.with_method(Method::dfsph());
    for k in [1.0, 0.5] {
        let cfl = Cfl { lambda_v: k * Cfl::DFSPH.lambda_v, dt_min: Cfl::DFSPH.dt_min, ..Cfl::DFSPH };
        let mut o = run(&dfsph, format!("dfsph x{k}"), Stepper::GlobalCfl(cfl), k, false);
        o.run.mode = "dfsph";
        println!("  {:<34} {:>7.1} s, {:>6} steps", o.run.label, o.run.wall_s, o.run.steps);
        outcomes.push(o);
    }
    // And at WCSPH's compression: `bench solution`'s flow setting, with the 5 ms bound
    // of the rows above (twice these scenes' 1 ms, as `bench solution` would take,
    // gave the obstacles' run 300 steps against 120: 2.5 s against 1.6, in two sittings).
    let flow = scene.with_method(Method::Dfsph(super::solution::FLOW));
    let cfl = Cfl { lambda_v: super::solution::FLOW_LAMBDA_V, ..Cfl::DFSPH };
    let mut o = run(&flow, "dfsph flow".to_string(), Stepper::GlobalCfl(cfl), 1.5, false);
    o.run.mode = "dfsph";
    println!("  {:<34} {:>7.1} s, {:>6} steps", o.run.label, o.run.wall_s, o.run.steps);
    outcomes.push(o);
    let dt_stable = outcomes[0].run.min_dt_s;
    for (label, dt) in [("constant", dt_stable), ("constant /2", 0.5 * dt_stable)] {
        let o = run(scene, format!("{label} ({dt:.2e} s)"), Stepper::Constant { dt }, 1.0, true);
        println!("  {:<34} {:>7.1} s, {:>6} steps", o.run.label, o.run.wall_s, o.run.steps);
        outcomes.push(o);
    }
    let dt_ref = 0.25 * dt_stable;
    let reference = run(scene, format!("reference ({dt_ref:.2e} s)"), Stepper::Constant { dt: dt_ref }, 1.0, true);
    println!("  {:<34} {:>7.1} s, {:>6} steps", reference.run.label, reference.run.wall_s, reference.run.steps);
    if let Some(e) = &reference.run.error {
        anyhow::bail!("{name}: the reference run failed: {e}");
    }
    // The same reference with a 10 % shorter step: how far two runs that both
    // resolve time well drift apart (free-surface SPH is chaotic). No mode can
    // be told apart from another below this floor.
    let floor_dt = 0.9 * dt_ref;
    let floor = run(scene, format!("noise floor ({floor_dt:.2e} s)"), Stepper::Constant { dt: floor_dt }, 1.0, true);
    println!("  {:<34} {:>7.1} s, {:>6} steps", floor.run.label, floor.run.wall_s, floor.run.steps);
    outcomes.push(floor);
    Ok((outcomes, reference))
}

/// The table of one scene's runs (the first is global CFL x1, the speedups' base),
/// and a sentence comparing individual steps with global and constant ones.
fn write_table(md: &mut String, runs: &[SteppingRun]) {
    let _ = writeln!(
        md,
        "| run | wall s | steps | mean dt ms | active | mean density err % | front m | heights m | body m | combined % | speedup vs global_cfl x1 |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let base_wall = runs[0].wall_s;
    for r in runs {
        let f = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.4}"));
        let _ = writeln!(
            md,
            "| {} | {:.1} | {} | {:.4} | {:.2} | {:.3} | {} | {} | {} | {} | {} |",
            r.label,
            r.wall_s,
            r.steps,
            r.mean_dt_s * 1e3,
            r.mean_active_fraction,
            100.0 * r.mean_density_error,
            f(r.front_rms_m),
            f(r.heights_rms_m),
            f(r.body_rms_m),
            r.combined_error
                .map_or(if r.error.is_some() { "blew up".into() } else { "-".into() }, |e| format!("{:.3}", 100.0 * e)),
            if r.error.is_none() { format!("{:.2}", base_wall / r.wall_s) } else { "-".into() },
        );
    }
    md.push('\n');
    let find = |label: &str| runs.iter().find(|r| r.label.starts_with(label) && r.error.is_none());
    if let (Some(g), Some(i), Some(c), Some(f)) =
        (find("global_cfl x1"), find("individual x1"), find("constant ("), find("noise floor"))
    {
        let e = |r: &SteppingRun| r.combined_error.map_or(f64::NAN, |e| 100.0 * e);
        let _ = writeln!(
            md,
            "Individual x1 against global CFL x1: {:.2}x faster (errors {:.2} % and {:.2} %); against constant \
             steps: {:.2}x (error {:.2} %); mean active fraction {:.0} %. Noise floor (two references): {:.2} %.\n",
            g.wall_s / i.wall_s,
            e(i),
            e(g),
            c.wall_s / i.wall_s,
            e(c),
            100.0 * i.mean_active_fraction,
            e(f)
        );
    }
}

/// The error against wall time of one scene's runs, per step mode, as SVG.
fn chart(name: &str, threads: usize, runs: &[SteppingRun]) -> String {
    let find = |label: &str| runs.iter().find(|r| r.label.starts_with(label) && r.error.is_none());
    let mut scene_series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for family in ["constant", "global_cfl", "individual", "dfsph"] {
        for acoustic in [true, false] {
            let pts: Vec<(f64, f64)> = runs
                .iter()
                .filter(|r| {
                    r.mode == family
                        && r.acoustic_limit == acoustic
                        && !r.label.starts_with("reference")
                        && !r.label.starts_with("noise")
                })
                .filter_map(|r| r.combined_error.map(|e| (r.wall_s, 100.0 * e)))
                .collect();
            if !pts.is_empty() {
                let tag = if acoustic || family == "constant" || family == "dfsph" { "" } else { " (no acoustic)" };
                scene_series.push((format!("{family}{tag}"), pts));
            }
        }
    }
    if let Some(e) = find("noise floor").and_then(|f| f.combined_error) {
        let xs = scene_series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
        let (lo, hi) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
        scene_series.push(("noise floor (two references)".into(), vec![(lo, 100.0 * e), (hi, 100.0 * e)]));
    }
    let series: Vec<Series> = scene_series.iter().map(|(n, p)| Series { name: n, points: p.clone() }).collect();
    line_chart(
        &format!("{name}: error against run time ({threads} threads)"),
        "wall time, s",
        "combined error vs reference, %",
        &series,
    )
}

/// Runs every scene in every mode, writes `stepping.json`, `stepping.md` and
/// `stepping.svg` into `out_dir`, and prints the table.
pub fn stepping(out_dir: &Path, scale_time: f64) -> anyhow::Result<()> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let threads = rayon::current_num_threads();
    let mut all: Vec<SteppingRun> = Vec::new();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench stepping\n\n{threads} threads. The paper's breaking dam with obstacles (Table 1) is \
         scaled to 1/10 of its size and 9,216 particles so that each run takes seconds to a minute here; \
         errors are RMS differences from a reference run with a constant step a quarter of the smallest \
         adaptive step.\n"
    );
    for (name, text) in SCENES {
        let mut scene = Scene::from_yaml(text, &format!("{name}.yaml"), name)?;
        scene.duration *= scale_time;
        let h = scene.solver.support_radius();
        println!("== {name}: {} fluid particles, {:.2} s simulated", scene.fluid_particle_count(), scene.duration);
        let (outcomes, reference) = run_modes(&scene, name)?;
        let _ = writeln!(
            md,
            "## {name}\n\n{} fluid particles, h = {h} m, {:.2} s simulated, c_s = {:.1} m/s.\n",
            reference.run.fluid_particles, scene.duration, scene.solver.speed_of_sound
        );
        let first = all.len();
        for mut o in outcomes {
            errors(&scene, &mut o.run, &o.probes, &reference.probes);
            all.push(o.run);
        }
        all.push(reference.run);
        write_table(&mut md, &all[first..]);
        let svg = chart(name, threads, &all[first..]);
        std::fs::write(out_dir.join(format!("stepping_{name}.svg")), svg)?;
    }
    std::fs::write(out_dir.join("stepping.json"), serde_json::to_string_pretty(&all)?)?;
    std::fs::write(out_dir.join("stepping.md"), &md)?;
    println!("\n{md}");
    println!(
        "table: {}, data: {}, plots: {}",
        out_dir.join("stepping.md").display(),
        out_dir.join("stepping.json").display(),
        out_dir.join("stepping_*.svg").display()
    );
    Ok(())
}
