//! Issue 22's storm against the node, in a test binary of its own so that no other
//! node test shares the two cores with it (with tests/ros_node.rs's client running
//! alongside, a round took 45 s against 14 s alone, and calls went unanswered).

mod common;
use common::{ros_script_in_netns, ros_venv};

/// Issue 22: 1,000 mixed service calls from 8 concurrent rclpy clients (spawns and
/// deletes above the water, states, steps, resets of the spawned, and bad spawns: a NaN
/// origin, a 1e7 m box, broken URDF, a step of 10^12), with a subscriber joining and
/// leaving the cloud: every call answered with its service's code, the bad ones refused
/// with the standard's, every cloud holding all the fluid, every message sent (no
/// send window full: no subscriber here stops acknowledging). `tests/ros/storm_test.sh`
/// with a MINUTES argument is the soak (README).
#[test]
fn node_answers_a_storm_of_calls_and_keeps_its_fluid() {
    let venv = ros_venv();
    let args = [venv.into_os_string(), "config/scenes/ros_test_tank.yaml".into(), "8".into(), "1000".into()];
    let (ok, log) = ros_script_in_netns("storm_test.sh", &args);
    println!("{log}");
    assert!(ok && log.contains("storm_test.sh: all checks passed"), "the storm test failed:\n{log}");
}
