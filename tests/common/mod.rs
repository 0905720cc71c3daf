//! Helpers shared by the physics tests.
#![allow(dead_code)]

use fluidrig_sim::probes::{ProbeSeries, ProbeValues};
use fluidrig_sim::scene::{Method, Scene};
use fluidrig_sim::sim::Simulation;
use std::path::PathBuf;

/// Runs the `fluidrig` binary with `args`, its sample cache in a folder of this test
/// run's own.
pub fn fluidrig(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_fluidrig"))
        .current_dir(repo_root())
        .args(args)
        .env("FLUIDRIG_CACHE_DIR", std::env::temp_dir().join(format!("fluidrig-cache-{}", std::process::id())))
        .output()
        .expect("binary runs")
}

/// A fresh folder for this test run, named after `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fluidrig-test-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The repository's root (these tests belong to `crates/fluidrig`).
pub fn repo_root() -> PathBuf {
    let crate_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    crate_dir.parent().and_then(|c| c.parent()).expect("crates/fluidrig lies two folders down").to_path_buf()
}

/// A path inside the repository.
pub fn repo_path(rel: &str) -> PathBuf {
    repo_root().join(rel)
}

/// Loads a shipped scene and runs it to its duration.
pub fn run_scene(rel: &str) -> Simulation {
    run_scene_with(rel, Method::Wcsph)
}

/// Loads a shipped scene and runs it to its duration with the pressure solver `method`
/// ([`Scene::with_method`]).
pub fn run_scene_with(rel: &str, method: Method) -> Simulation {
    let scene = Scene::load(&repo_path(rel)).expect("shipped scene is valid").with_method(method);
    let mut sim = Simulation::new(&scene).expect("settles");
    sim.run_until(scene.duration, |_| {}).expect("runs without blow-up");
    sim
}

/// The series of the probe named `name`.
pub fn probe<'a>(series: &'a [ProbeSeries], name: &str) -> &'a ProbeSeries {
    series.iter().find(|s| s.name == name).unwrap_or_else(|| panic!("probe {name} in the scene"))
}

/// The numbers of a scalar probe.
pub fn scalars(s: &ProbeSeries) -> &[f64] {
    match &s.value {
        ProbeValues::Scalar(v) => v,
        _ => panic!("{} is not a scalar probe", s.name),
    }
}

/// (T, value) rows of a CSV of experimental data: comment lines start with '#', the
/// first other line is the header.
pub fn read_csv(rel: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(repo_path(rel)).expect("data file");
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| {
            let mut it = l.split(',').map(|x| x.trim().parse::<f64>().expect("number"));
            (it.next().expect("T"), it.next().expect("value"))
        })
        .collect()
}

/// Linear interpolation of the samples (t, v) at time `tq`.
pub fn interpolate(t: &[f64], v: &[f64], tq: f64) -> f64 {
    let inside = !t.is_empty() && tq >= t[0] && tq < t[t.len() - 1];
    assert!(inside, "{tq} inside the sampled range [{}, {}]", t[0], t[t.len() - 1]);
    fluidrig_sph::util::interpolate(t, v, tq).expect("inside the samples")
}

/// The Python environment of the ROS tests (rclpy, rosbags, mcap; built by
/// tests/ros/setup_venv.sh on first use, cached by a hash of its inputs).
pub fn ros_venv() -> PathBuf {
    let venv = repo_path("target/ros-venv");
    let ok = std::process::Command::new("bash")
        .arg(repo_path("tests/ros/setup_venv.sh"))
        .arg(&venv)
        .status()
        .expect("bash runs tests/ros/setup_venv.sh");
    assert!(ok.success(), "tests/ros/setup_venv.sh failed: the Python side of the ROS tests cannot be installed");
    venv
}

/// Runs `bash tests/ros/SCRIPT FLUIDRIG ARGS...` inside a private network namespace
/// (tests/ros/in_netns.sh: only loopback, so no DDS packet leaves the machine); whether
/// it passed, and its output.
pub fn ros_script_in_netns(script: &str, args: &[std::ffi::OsString]) -> (bool, String) {
    let out = std::process::Command::new("bash")
        .arg(repo_path("tests/ros/in_netns.sh"))
        .arg("bash")
        .arg(repo_path(&format!("tests/ros/{script}")))
        .arg(env!("CARGO_BIN_EXE_fluidrig"))
        .args(args)
        .output()
        .expect("bash runs tests/ros/in_netns.sh");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), log)
}
