//! The ROS 2 node against a real rclpy client (the PyPI wheels), all DDS inside a private
//! network namespace: topics, services (success and error paths), parameters, names,
//! clean shutdown on SIGTERM and SIGINT. The checks themselves are in
//! tests/ros/node_client.py; this test builds the client's environment (cached by a
//! hash of its inputs in target/ros-venv) and runs tests/ros/node_test.sh.

mod common;
use common::{repo_path, ros_script_in_netns, ros_venv};
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::Simulation;
use fluidrig_sph::time::Stepper;

#[test]
fn node_serves_a_real_rclpy_client() {
    let venv = ros_venv();

    // What the client must find: the scene's fluid particle count and its constant step.
    let scene = Scene::load(&repo_path("config/scenes/ros_test_tank.yaml")).expect("test scene loads");
    let Stepper::Constant { dt } = scene.time_stepping else { panic!("the ROS test scene has constant steps") };
    let n = Simulation::new(&scene).expect("test scene builds").world.fluid.len();

    let (ok, log) = ros_script_in_netns("node_test.sh", &[venv.into(), n.to_string().into(), format!("{dt:e}").into()]);
    assert!(ok && log.contains("node_test.sh: all runs passed"), "the node test failed:\n{log}");
    let checks = log.lines().filter(|l| l.starts_with("ok: ")).count();
    // Every check prints one `ok:` line; fewer than this means the client stopped early.
    assert!(checks >= 100, "only {checks} checks ran:\n{log}");
    println!("{log}");
}

/// Issue 22: 1,000 mixed service calls from 8 concurrent rclpy clients (spawns and
/// deletes above the water, states, steps, resets of the spawned, and bad spawns: a NaN
/// origin, a 1e7 m box, broken URDF, a step of 10^12), with a subscriber joining and
/// leaving the cloud: every call answered with its service's code, the bad ones refused
/// with the standard's, every cloud holding all the fluid. `tests/ros/storm_test.sh`
/// with a MINUTES argument is the soak (README).
#[test]
fn node_answers_a_storm_of_calls_and_keeps_its_fluid() {
    let venv = ros_venv();
    let args = [venv.into_os_string(), "config/scenes/ros_test_tank.yaml".into(), "8".into(), "1000".into()];
    let (ok, log) = ros_script_in_netns("storm_test.sh", &args);
    println!("{log}");
    assert!(ok && log.contains("storm_test.sh: all checks passed"), "the storm test failed:\n{log}");
}

#[test]
fn issue_21_the_node_logs_to_rosout_at_its_log_level() {
    let venv = ros_venv();
    let (ok, log) = ros_script_in_netns("rosout_test.sh", &[venv.into()]);
    println!("{log}");
    assert!(ok, "tests/ros/rosout_test.sh failed:\n{log}");
    assert!(log.contains("rosout_client: all checks passed"), "{log}");
}

#[test]
fn issue_21_probes_and_fluid_wrenches_are_on_topics_as_the_report_has_them() {
    let venv = ros_venv();
    let (ok, log) = ros_script_in_netns("probe_test.sh", &[venv.into()]);
    println!("{log}");
    assert!(ok && log.contains("probe_client: all checks passed"), "tests/ros/probe_test.sh failed:\n{log}");
}
