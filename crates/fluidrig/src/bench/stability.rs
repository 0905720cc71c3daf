//! `fluidrig bench stability`: a stress suite. Each case runs a small closed tank to
//! its end or to the blow-up the simulation reports, and records the largest
//! compression, the mechanical energy of fluid and bodies (kinetic plus potential
//! above the floor) at the start, its largest value and at the end, non-finite values and
//! escaped particles. Cases marked stable must finish with no NaN and nothing
//! escaped; the others must stop with an error that names the step and the cause.

use anyhow::Context;
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::time::Stepper;
use fluidrig_sph::{deterministic_sum, Vec3};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// A closed tank `size` (m) with water to `depth`, particles of radius `r`, sound
/// speed `c` (m/s) and the given extra YAML (bodies).
fn tank(name: &str, size: f64, depth: f64, r: f64, c: f64, duration: f64, extra: &str) -> String {
    format!(
        "name: {name}\ngravity_m_s2: [0.0, 0.0, -9.81]\ncontainer:\n  size_m: [{size}, {size}, {size}]\n  open_top: false\n\
         fluid_blocks:\n  - min_m: [0.0, 0.0, 0.0]\n    max_m: [{size}, {size}, {depth}]\n\
         solver:\n  particle_radius_m: {r}\n  support_radius_factor: 4.0\n  speed_of_sound_m_s: {c}\n  \
         viscosity_alpha: 0.05\n  boundary_friction: 0.5\n\
         time_stepping:\n  mode: global_cfl\n  dt_min_s: 1.0e-7\n  dt_max_s: 1.0e-3\n\
         duration_s: {duration}\nseed: 1\n{extra}"
    )
}

/// One case of the suite.
struct Case {
    name: &'static str,
    what: &'static str,
    scene: String,
    /// Replaces the scene's step rule (under WCSPH).
    stepper: Option<Stepper>,
    /// Replaces it under DFSPH.
    dfsph_stepper: Option<Stepper>,
    /// Run this many steps instead of the scene's duration.
    steps: Option<u64>,
    /// Horizontal shaking of the tank: amplitude (m) and frequency (Hz), applied in the
    /// tank's frame as the fictitious acceleration -a_tank(t) added to gravity.
    shake: Option<(f64, f64)>,
    /// Whether the case is meant to run to its end.
    stable: bool,
}

/// What one case gave.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityResult {
    pub(crate) case: String,
    pub(crate) description: String,
    pub(crate) meant_stable: bool,
    pub(crate) completed: bool,
    pub(crate) error: Option<String>,
    pub(crate) steps: u64,
    pub(crate) simulated_s: f64,
    pub(crate) wall_s: f64,
    pub(crate) fluid_particles: usize,
    pub(crate) max_compression: f64,
    pub(crate) energy_start_j: f64,
    pub(crate) energy_max_j: f64,
    pub(crate) energy_end_j: f64,
    /// (end - start) / start.
    pub(crate) energy_drift: f64,
    pub(crate) max_speed_end_m_s: f64,
    pub(crate) nan_count: usize,
    pub(crate) escaped: u64,
    pub(crate) dt_reductions: u64,
    /// Whether the outcome is the one the case expects.
    pub(crate) as_expected: bool,
}

fn cases(quick: bool) -> Vec<Case> {
    let rest_steps = if quick { 10_000 } else { 100_000 };
    let body = |density: f64, z: f64, vz: f64| {
        format!(
            "bodies:\n  - name: cube\n    shape: {{ type: box, size_m: [0.06, 0.06, 0.06] }}\n    density_kg_m3: {density}\n    \
             position_m: [0.15, 0.15, {z}]\n    linear_velocity_m_s: [0.0, 0.0, {vz}]\n    dynamic: true\n"
        )
    };
    vec![
        Case {
            name: "heavy_body_at_10_m_s",
            what: "a 6 cm cube of density 5000 enters 15 cm of water at 10 m/s (c_s = 100 m/s: ten times the impact)",
            scene: tank("heavy_body", 0.3, 0.15, 0.0075, 100.0, 0.3, &body(5000.0, 0.19, -10.0)),
            stepper: None,
            dfsph_stepper: None,
            steps: None,
            shake: None,
            stable: true,
        },
        Case {
            name: "light_body_released_deep",
            what: "a 6 cm cube of density 100 released on the floor under 15 cm of water: buoyancy 9 g",
            scene: tank("light_body", 0.3, 0.15, 0.0075, 30.0, 0.6, &body(100.0, 0.035, 0.0)),
            stepper: None,
            dfsph_stepper: None,
            steps: None,
            shake: None,
            stable: true,
        },
        Case {
            name: "shaken_tank",
            what: "the tank shaken sideways, 2 cm at 4 Hz (peak 1.3 g), for 1 s",
            scene: tank("shaken_tank", 0.3, 0.15, 0.0075, 30.0, 1.0, ""),
            stepper: None,
            dfsph_stepper: None,
            steps: None,
            shake: Some((0.02, 4.0)),
            stable: true,
        },
        Case {
            name: "tank_at_rest_long",
            what: "a 10 cm tank of water at rest, run for many steps (100,000 by default)",
            scene: tank("tank_at_rest", 0.1, 0.1, 0.005, 15.0, 1e3, ""),
            stepper: None,
            dfsph_stepper: None,
            steps: Some(rest_steps),
            shake: None,
            stable: true,
        },
        Case {
            name: "dt_too_large",
            what: "the shaken tank with a constant step 10 times its acoustic limit (DFSPH: 50 ms)",
            scene: tank("dt_too_large", 0.3, 0.15, 0.0075, 30.0, 0.5, ""),
            // 0.2 h / c_s = 0.2 * 0.03 / 30 = 2e-4 s. (4 times it, c_s dt = 0.8 h, still
            // ran stably here: the acoustic limit keeps a wide margin.)
            stepper: Some(Stepper::Constant { dt: 2e-3 }),
            // DFSPH's own limit is the flow's: 0.2 h / v_max, about 6 ms at 1 m/s; 50 ms
            // lets gravity and the shaking carry particles past half of h in one step.
            dfsph_stepper: Some(Stepper::Constant { dt: 5e-2 }),
            steps: None,
            shake: Some((0.02, 4.0)),
            stable: false,
        },
    ]
}

/// Mechanical energy of fluid and bodies: kinetic plus potential in the (unshaken)
/// gravity field, measured from the floor.
fn energy(sim: &Simulation, g: &nalgebra::Vector3<f64>) -> f64 {
    let w = &sim.world;
    let (m, floor) = (w.params.mass as f64, nalgebra::Vector3::new(0.0, 0.0, sim.scene.container.min[2]));
    let f = &w.fluid;
    let fluid = deterministic_sum(f.len(), |i| {
        0.5 * m * f.v[i].norm_squared() as f64 - m * g.dot(&(f.x[i].map(|c| c as f64) - floor))
    });
    let bodies: f64 = sim.coupling.as_ref().map_or(0.0, |c| {
        (0..c.bodies.len())
            .filter(|&i| c.bodies[i].dynamic)
            .map(|i| {
                let (ke, mass, com) = c.energy_parts(i);
                ke - mass * g.dot(&(com - floor))
            })
            .sum()
    });
    fluid + bodies
}

fn run_case(case: &Case, method: Method) -> anyhow::Result<StabilityResult> {
    let mut scene = Scene::from_yaml(&case.scene, &format!("{}.yaml", case.name), case.name)
        .with_context(|| format!("stress case {}", case.name))?
        .with_method(method);
    let stepper = match method {
        Method::Wcsph => case.stepper,
        Method::Dfsph(_) => case.dfsph_stepper,
    };
    if let Some(s) = stepper {
        scene.time_stepping = s;
    }
    let t0 = Instant::now();
    let mut sim = Simulation::new(&scene)?;
    let g0 = sim.world.params.gravity;
    let g = g0.map(|c| c as f64);
    let e0 = energy(&sim, &g);
    let (mut e_max, mut worst, mut error) = (e0, 0.0f64, None);
    let mut nan_count = 0usize;
    loop {
        if case.steps.map_or(scene.duration - sim.t <= 1e-9, |n| sim.steps >= n) {
            break;
        }
        if let Some((amp, freq)) = case.shake {
            let om = 2.0 * std::f64::consts::PI * freq;
            // Tank at x(t) = amp sin(om t): in its frame the fluid feels -x''(t).
            let ax = amp * om * om * (om * sim.t).sin();
            sim.world.params.gravity = g0 + Vec3::new(ax as f32, 0.0, 0.0);
        }
        match sim.step(scene.duration - sim.t) {
            Ok(_) => {}
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        }
        worst = worst.max(sim.world.max_compression().0);
        if sim.steps % 50 == 0 {
            let e = energy(&sim, &g);
            nan_count += usize::from(!e.is_finite());
            e_max = e_max.max(e);
        }
    }
    let e1 = energy(&sim, &g);
    nan_count += sim.world.fluid.x.iter().filter(|x| !x.iter().all(|c| c.is_finite())).count();
    let completed = error.is_none();
    let escaped = sim.world.escaped;
    let as_expected = if case.stable {
        completed && nan_count == 0 && escaped == 0
    } else {
        error.as_deref().is_some_and(|e| e.contains("step") && e.contains("blow-up"))
    };
    Ok(StabilityResult {
        case: case.name.to_string(),
        description: case.what.to_string(),
        meant_stable: case.stable,
        completed,
        error,
        steps: sim.steps,
        simulated_s: sim.t,
        wall_s: t0.elapsed().as_secs_f64(),
        fluid_particles: sim.world.fluid.len(),
        max_compression: worst,
        energy_start_j: e0,
        energy_max_j: e_max.max(e1),
        energy_end_j: e1,
        energy_drift: (e1 - e0) / e0.abs().max(1e-30),
        max_speed_end_m_s: sim.world.max_speed() as f64,
        nan_count,
        escaped,
        dt_reductions: sim.dt_stats.reductions,
        as_expected,
    })
}

/// Runs the suite with `method`, prints a table and writes `stability.json` and
/// `stability.md` (`stability_dfsph.*` under DFSPH).
/// Fails when a case does not behave as it should.
pub fn stability(out_dir: &Path, quick: bool, method: Method) -> anyhow::Result<()> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# fluidrig bench stability\n\n{}, {} threads.\n\n| case | meant stable | outcome | steps | sim s | wall s | max compression % | energy start J | energy max J | energy end J | drift % | NaN | escaped | dt halved |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        method.name(),
        rayon::current_num_threads()
    );
    let mut results = Vec::new();
    for case in cases(quick) {
        println!("{}: {}", case.name, case.what);
        let r = run_case(&case, method)?;
        let outcome = match &r.error {
            None => "completed".to_string(),
            Some(e) => format!("stopped: {e}"),
        };
        println!(
            "  {outcome}\n  {} steps, {:.3} s simulated in {:.1} s; max compression {:.2} %; energy {:.4e} -> {:.4e} J \
             (max {:.4e}, drift {:+.2} %); NaN {}; escaped {}; dt halved {}; {}",
            r.steps,
            r.simulated_s,
            r.wall_s,
            100.0 * r.max_compression,
            r.energy_start_j,
            r.energy_end_j,
            r.energy_max_j,
            100.0 * r.energy_drift,
            r.nan_count,
            r.escaped,
            r.dt_reductions,
            if r.as_expected { "as expected" } else { "NOT AS EXPECTED" }
        );
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3} | {:.1} | {:.2} | {:.4e} | {:.4e} | {:.4e} | {:+.2} | {} | {} | {} |",
            r.case,
            r.meant_stable,
            outcome.replace('|', "/"),
            r.steps,
            r.simulated_s,
            r.wall_s,
            100.0 * r.max_compression,
            r.energy_start_j,
            r.energy_max_j,
            r.energy_end_j,
            100.0 * r.energy_drift,
            r.nan_count,
            r.escaped,
            r.dt_reductions
        );
        results.push(r);
    }
    // WCSPH's files keep their names; DFSPH's say so.
    let stem = match method {
        Method::Wcsph => "stability".to_string(),
        Method::Dfsph(_) => format!("stability_{}", method.name()),
    };
    let (json, table) = (out_dir.join(format!("{stem}.json")), out_dir.join(format!("{stem}.md")));
    std::fs::write(&json, serde_json::to_string_pretty(&results)?)?;
    std::fs::write(&table, &md)?;
    println!("table: {}, data: {}", table.display(), json.display());
    let bad: Vec<&str> = results.iter().filter(|r| !r.as_expected).map(|r| r.case.as_str()).collect();
    if !bad.is_empty() {
        anyhow::bail!("stress cases not as expected: {}", bad.join(", "));
    }
    Ok(())
}
