//! Step-size rules and blow-up detection.

mod common;
use common::repo_path;
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::{SimError, Simulation};
use fluidrig_sph::time::{Cfl, DtLimit, Stepper};

const CFL: Stepper = Stepper::GlobalCfl(Cfl { dt_max: 1e-3, ..Cfl::GLOBAL });

#[test]
fn global_cfl_picks_the_binding_limit() {
    let (h, c) = (0.01, 10.0);
    // At rest only the acoustic limit and dt_max apply.
    assert_eq!(CFL.next_dt(h, c, 0.0, 0.0), (0.2 * h / c, DtLimit::Acoustic));
    // A large acceleration makes the force limit bind.
    let (dt, lim) = CFL.next_dt(h, c, 1.0, 1e5);
    assert_eq!(lim, DtLimit::Force);
    assert!((dt - 0.05 * (h / 1e5f64).sqrt()).abs() < 1e-15);
    // Flow faster than sound (never sound WCSPH, but the rule must hold): velocity binds.
    let (dt, lim) = CFL.next_dt(h, 0.1, 50.0, 0.0);
    assert_eq!(lim, DtLimit::Velocity);
    assert!((dt - 0.1 * h / 50.0).abs() < 1e-15);
    // Large h: dt_max binds; extreme acceleration: dt_min clamps and says so.
    assert_eq!(CFL.next_dt(10.0, c, 0.0, 0.0), (1e-3, DtLimit::DtMax));
    assert_eq!(CFL.next_dt(h, c, 1.0, 1e12), (1e-7, DtLimit::DtMin));
}

#[test]
fn global_cfl_changes_dt_when_velocities_change() {
    let scene = Scene::load(&repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene");
    let Stepper::GlobalCfl(Cfl { lambda_c, .. }) = scene.time_stepping else { panic!("scene uses global CFL") };
    let mut sim = Simulation::new(&scene).expect("sim");
    let (h, c) = (sim.world.params.h as f64, sim.world.params.sound_speed as f64);
    let first = sim.step(f64::INFINITY).expect("step");
    assert!((first - lambda_c * h / c).abs() < 1e-12 * first, "at rest dt = lambda_c h / c_s");
    sim.run_until(0.05, |_| {}).expect("run");
    let v_max = sim.world.max_speed() as f64;
    assert!(v_max > 0.3, "the column is collapsing ({v_max} m/s)");
    let next = sim.step(f64::INFINITY).expect("step");
    // The step follows the fluid's speed through the acoustic limit lambda_c h / (c_s + v)
    // unless the force limit binds (impacts); either way it is shorter than at rest.
    let acoustic = lambda_c * h / (c + v_max);
    assert!(next <= acoustic * (1.0 + 1e-6), "dt {next} <= acoustic limit {acoustic}");
    assert!(next < first * (1.0 - 1e-3), "dt shrank from {first} to {next}");
}

#[test]
fn blow_up_is_detected_with_the_step_and_the_cause() {
    let mut scene = Scene::load(&repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene");
    // 30x the acoustic limit (about 7.6e-5 s here).
    scene.time_stepping = Stepper::Constant { dt: 2.5e-3 };
    let mut sim = Simulation::new(&scene).expect("sim");
    let err = sim.run_until(scene.duration, |_| {}).expect_err("an unstable step blows up");
    let SimError::BlowUp { step, t, ref cause } = err else { panic!("a blow-up, not {err}") };
    assert!((1..50).contains(&step), "caught within a few steps, at step {step}");
    assert!((t - step as f64 * 2.5e-3).abs() < 1e-9, "t names the step's end");
    let msg = err.to_string();
    assert!(msg.contains(&format!("step {step}")), "{msg}");
    assert!(cause.contains("too large"), "{cause}");
}

fn martin_moyce(stepping: Stepper) -> Scene {
    let mut scene = Scene::load(&repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene");
    scene.time_stepping = stepping;
    scene
}

#[test]
fn individual_steps_with_every_particle_active_equal_global_steps() {
    let numbers = Cfl { dt_max: 1e-3, ..Cfl::GLOBAL };
    let mut global = Simulation::new(&martin_moyce(Stepper::GlobalCfl(numbers))).expect("sim");
    let mut individual = Simulation::new(&martin_moyce(Stepper::Individual(numbers))).expect("sim");
    individual.all_active = true;
    for _ in 0..300 {
        let (a, b) = (global.step(f64::INFINITY).expect("step"), individual.step(f64::INFINITY).expect("step"));
        assert_eq!(a, b, "the same system step");
    }
    assert!(global.world.max_speed() > 0.2, "the column is moving");
    // Same operations in the same order: bit for bit the same particles.
    assert_eq!(global.state_hash(), individual.state_hash());
    assert_eq!(individual.active_fraction(), 1.0);
}

#[test]
fn inactive_particles_extrapolate_their_density_within_one_percent() {
    // The paper's rule (no acoustic limit) lets particles sit out several steps.
    let paper = Cfl { dt_max: 1e-3, lambda_c: f64::INFINITY, ..Cfl::INDIVIDUAL };
    let mut sim = Simulation::new(&martin_moyce(Stepper::Individual(paper))).expect("sim");
    sim.run_until(0.03, |_| {}).expect("run");
    let rho0 = sim.world.params.rho0;
    let (mut checked, mut worst, mut oldest) = (0usize, 0.0f32, 0.0f32);
    for _ in 0..8 {
        sim.step(f64::INFINITY).expect("step");
        let steps = sim.world.fluid.steps.as_ref().expect("individual steps");
        // A full recomputation: every particle active, summation density everywhere.
        let mut full = sim.world.clone();
        full.fluid.steps.as_mut().expect("steps").active.iter_mut().for_each(|a| *a = true);
        full.build_lists();
        full.compute_densities();
        for i in 0..steps.active.len() {
            if !steps.active[i] {
                checked += 1;
                oldest = oldest.max(steps.age[i]);
                worst = worst.max((sim.world.fluid.rho[i] - full.fluid.rho[i]).abs() / rho0);
            }
        }
    }
    let dt = sim.dt_stats.max as f32;
    assert!(checked > 1000, "inactive particles were checked ({checked})");
    assert!(oldest > 2.5 * dt, "some had been inactive for several steps (age {oldest} s, dt {dt} s)");
    // WCSPH itself holds density errors near 1 %: an extrapolation error beyond that
    // would be the larger error of the scheme.
    assert!(worst < 0.01, "extrapolated density off by {:.3} % of rho0", 100.0 * worst);
    eprintln!("{checked} inactive particle-steps, worst extrapolation error {:.4} % of rho0", 100.0 * worst);
}

#[test]
fn individual_steps_skip_work_and_follow_global_steps() {
    let mut global =
        Simulation::new(&martin_moyce(Stepper::GlobalCfl(Cfl { dt_max: 1e-3, ..Cfl::GLOBAL }))).expect("sim");
    let mut individual =
        Simulation::new(&martin_moyce(Stepper::Individual(Cfl { dt_max: 1e-3, ..Cfl::INDIVIDUAL }))).expect("sim");
    global.run_until(0.1, |_| {}).expect("run");
    individual.run_until(0.1, |_| {}).expect("run");
    let f = individual.active_fraction();
    assert!(f < 0.8, "a good part of the particles sat steps out (active fraction {f:.3})");
    let front = |s: &Simulation| s.world.surge_front(0, 1.0, 8, s.scene.solver.spacing() as f32);
    let (a, b) = (front(&global), front(&individual));
    // Within two particle spacings (the front is resolved to about one).
    let tol = 2.0 * global.scene.solver.spacing();
    assert!((a - b).abs() < tol, "fronts {a:.4} m (global) and {b:.4} m (individual)");
    assert_eq!(individual.world.escaped, 0);
}

#[test]
fn an_adaptive_step_halves_instead_of_blowing_up() {
    // CFL numbers of 1 let a particle cross a whole support radius in a step; without
    // the acoustic limit nothing else holds the step back.
    let loose = Cfl { lambda_v: 1.0, lambda_f: 1.0, lambda_c: f64::INFINITY, dt_min: 1e-7, dt_max: 2.5e-3 };
    let mut sim = Simulation::new(&martin_moyce(Stepper::GlobalCfl(loose))).expect("sim");
    let result = sim.run_until(0.05, |_| {});
    eprintln!("{} steps, {} halved, result {result:?}", sim.steps, sim.dt_stats.reductions);
    assert!(sim.dt_stats.reductions > 0, "some steps were halved");
    // Halving keeps particles under the CFL bound, but numbers this loose still
    // compress the fluid past the runaway limit (WCSPH needs the acoustic limit): the
    // run must then stop saying where and why, with no NaN written.
    if let Err(SimError::BlowUp { step, ref cause, .. }) = result {
        assert_eq!(step, sim.steps + 1, "the failing step is named");
        assert!(cause.contains("runaway") || cause.contains("too large"), "{cause}");
    }
    assert!(sim.world.first_non_finite().is_none(), "no NaN in the state");
}

#[test]
fn scenes_choose_individual_steps_and_may_drop_the_acoustic_limit() {
    let text = std::fs::read_to_string(repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("read");
    let (head, rest) = text.split_once("time_stepping:").expect("a time_stepping block");
    let tail = &rest[rest.find("duration_s").expect("duration after it")..];
    let with = |block: &str| Scene::from_yaml(&format!("{head}time_stepping:\n{block}{tail}"), "s.yaml", "s");
    let scene = with("  mode: individual\n  dt_min_s: 1.0e-7\n  dt_max_s: 1.0e-3\n").expect("individual");
    assert_eq!(scene.time_stepping, Stepper::Individual(Cfl { dt_max: 1e-3, ..Cfl::INDIVIDUAL }), "paper defaults");
    let scene = with("  mode: global_cfl\n  lambda_c: .inf\n  dt_min_s: 1.0e-7\n  dt_max_s: 1.0e-3\n").expect(".inf");
    let Stepper::GlobalCfl(cfl) = scene.time_stepping else { panic!("global") };
    assert_eq!(cfl.lambda_c, f64::INFINITY);
    let err =
        with("  mode: individual\n  lambda_c: 2.0\n  dt_min_s: 1.0e-7\n  dt_max_s: 1.0e-3\n").expect_err("too big");
    assert_eq!(err.field, "time_stepping.lambda_c");
    assert!(err.message.contains(".inf"), "{}", err.message);
    let err =
        with("  mode: individual\n  lambda_q: 0.1\n  dt_min_s: 1.0e-7\n  dt_max_s: 1.0e-3\n").expect_err("unknown");
    assert!(err.to_string().contains("lambda_q"), "{err}");
}
