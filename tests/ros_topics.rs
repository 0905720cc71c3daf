//! Issue 21: the node's /rosout and its probe and wrench topics against real rclpy
//! clients, in a private network namespace (tests/ros/rosout_test.sh, probe_test.sh).
//! A test binary of its own: tests/ros_node.rs's storm must not share the two cores
//! with these (it starved and lost calls when four node tests ran at once).

mod common;
use common::{ros_script_in_netns, ros_venv};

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
