//! The ROS 2 node against a real rclpy client (the PyPI wheels), all DDS inside a private
//! network namespace: topics, services (success and error paths), parameters, names,
//! clean shutdown on SIGTERM and SIGINT. The checks themselves are in
//! tests/ros/node_client.py; this test builds the client's environment (cached by a
//! hash of its inputs in target/ros-venv) and runs tests/ros/node_test.sh.

mod common;
use common::{repo_path, ros_venv};
use fluidrig::scene::Scene;
use fluidrig::sim::Simulation;
use fluidrig::time::Stepper;
use std::process::Command;

#[test]
fn node_serves_a_real_rclpy_client() {
    let venv = ros_venv();

    // What the client must find: the scene's fluid particle count and its constant step.
    let scene = Scene::load(&repo_path("config/scenes/ros_test_tank.yaml")).expect("test scene loads");
    let Stepper::Constant { dt } = scene.time_stepping else { panic!("the ROS test scene has constant steps") };
    let n = Simulation::new(&scene).expect("test scene builds").world.fluid.len();

    let out = Command::new("bash")
        .arg(repo_path("tests/ros/in_netns.sh"))
        .arg("bash")
        .arg(repo_path("tests/ros/node_test.sh"))
        .arg(env!("CARGO_BIN_EXE_fluidrig"))
        .arg(&venv)
        .arg(n.to_string())
        .arg(format!("{dt:e}"))
        .output()
        .expect("bash runs tests/ros/in_netns.sh");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success() && log.contains("node_test.sh: all runs passed"), "the node test failed:\n{log}");
    let checks = log.lines().filter(|l| l.starts_with("ok: ")).count();
    // Every check prints one `ok:` line; fewer than this means the client stopped early.
    assert!(checks >= 100, "only {checks} checks ran:\n{log}");
    println!("{log}");
}
