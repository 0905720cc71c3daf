//! Same scene, seed and thread count give identical reports (all but wall-clock
//! timing), and so do different thread counts: every reduction is order-independent.

mod common;
use common::repo_path;
use fluidrig_sim::report::Report;
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;

fn report_without_timing(threads: usize, seed: u64) -> serde_json::Value {
    report_of(threads, seed, Method::Wcsph)
}

fn report_of(threads: usize, seed: u64, method: Method) -> serde_json::Value {
    let mut scene =
        Scene::load(&repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene").with_method(method);
    scene.duration = 0.03;
    scene.solver.initial_jitter = 0.1;
    scene.seed = seed;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let report = pool.install(|| {
        let mut sim = Simulation::new(&scene).expect("sim");
        sim.run_until(scene.duration, |_| {}).expect("run");
        Report::new(&sim, 0.0, threads)
    });
    let mut v = serde_json::to_value(&report).expect("json");
    v.as_object_mut().expect("object").remove("timing");
    v
}

#[test]
fn same_scene_seed_and_threads_give_identical_reports() {
    let a = report_without_timing(2, 1);
    let b = report_without_timing(2, 1);
    assert_eq!(a, b);
    assert!(a["steps"].as_u64().expect("steps") > 100, "the run did something");
}

#[test]
fn one_and_two_threads_give_identical_reports() {
    let a = report_without_timing(1, 1);
    let b = report_without_timing(2, 1);
    assert_eq!(a["state_hash"], b["state_hash"]);
    assert_eq!(a, b);
}

#[test]
fn one_and_two_threads_give_identical_reports_dfsph() {
    let a = report_of(1, 1, Method::dfsph());
    let b = report_of(2, 1, Method::dfsph());
    assert!(a["pressure_solves"]["density_iterations_mean"].as_f64().expect("DFSPH ran") >= 2.0);
    assert_eq!(a["state_hash"], b["state_hash"]);
    assert_eq!(a, b);
}

#[test]
fn another_seed_gives_another_run() {
    // Guards the two tests above against comparing runs that ignore their input.
    let a = report_without_timing(2, 1);
    let b = report_without_timing(2, 2);
    assert_ne!(a["state_hash"], b["state_hash"]);
}
