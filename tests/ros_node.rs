//! The ROS 2 node against a real rclpy client (the PyPI wheels), all DDS inside a private
//! network namespace: topics, services (success and error paths), parameters, names,
//! clean shutdown on SIGTERM and SIGINT, a stop signal (tests/ros/stop_test.sh) and a
//! subscriber that stops acknowledging (tests/ros/stall_test.sh). The
//! rclpy checks are in tests/ros/node_client.py; this test builds the client's
//! environment (cached by a hash of its inputs in target/ros-venv) and runs
//! tests/ros/node_test.sh.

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

/// A node stopped for a moment (SIGSTOP then SIGCONT, as Ctrl-Z and `fg` or a debugger
/// attaching do) loses RustDDS's threads to the EINTR that follows: it must then exit
/// with status 1 saying why, never go on simulating where no one can reach it; Ctrl-Z
/// (SIGTSTP) itself is ignored. tests/ros/stop_test.sh.
#[test]
fn a_node_stopped_for_a_moment_exits_rather_than_going_deaf() {
    let (ok, log) = ros_script_in_netns("stop_test.sh", &["config/scenes/ros_test_tank.yaml".into()]);
    println!("{log}");
    assert!(ok && log.contains("stop_test.sh: all checks passed"), "the stop test failed:\n{log}");
}

/// A reliable subscriber that stops acknowledging (stopped, hung, or killed while its
/// participant's lease runs) fills the node's send windows: the node must drop and
/// count what its writers cannot take and go on answering services, not wait on the
/// thread that serves them (it went deaf 68 s into such a stall at the default window).
/// tests/ros/stall_test.sh, with a window of 16 messages.
#[test]
fn a_subscriber_that_stops_acknowledging_never_stops_the_services() {
    let venv = ros_venv();
    let args = [venv.into_os_string(), "config/scenes/ros_test_tank.yaml".into(), "5".into()];
    let (ok, log) = ros_script_in_netns("stall_test.sh", &args);
    println!("{log}");
    assert!(ok && log.contains("stall_test.sh: all checks passed"), "the stall test failed:\n{log}");
}
