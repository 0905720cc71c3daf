//! Step-size rules and blow-up detection.

mod common;
use common::repo_path;
use fluidrig::scene::{Scene, TimeStepping};
use fluidrig::sim::{SimError, Simulation};
use fluidrig::time::{DtLimit, Stepper};

const CFL: Stepper = Stepper::GlobalCfl { lambda_v: 0.1, lambda_f: 0.05, lambda_c: 0.2, dt_min: 1e-7, dt_max: 1e-3 };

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
    let TimeStepping::GlobalCfl { lambda_c, .. } = scene.time_stepping else { panic!("scene uses global CFL") };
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
    scene.time_stepping = TimeStepping::Constant { dt: 2.5e-3 };
    let mut sim = Simulation::new(&scene).expect("sim");
    let err = sim.run_until(scene.duration, |_| {}).expect_err("an unstable step blows up");
    let SimError::BlowUp { step, t, ref cause } = err else { panic!("a blow-up, not {err}") };
    assert!((1..50).contains(&step), "caught within a few steps, at step {step}");
    assert!((t - step as f64 * 2.5e-3).abs() < 1e-9, "t names the step's end");
    let msg = err.to_string();
    assert!(msg.contains(&format!("step {step}")), "{msg}");
    assert!(cause.contains("too large"), "{cause}");
}
