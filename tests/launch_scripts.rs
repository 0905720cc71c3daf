//! launch_scripts/ and config/params/ stay true to the node: the params file sets only
//! the node's parameters, each to a value the node accepts, and the files the launch
//! file names exist. (`ros2 launch` itself needs a ROS installation, which is not here.)

mod common;
use common::repo_path;
use fluidrig::params::{Config, PARAMETERS};
use fluidrig::ros::args::params_file;

#[test]
fn params_file_sets_every_parameter_to_an_accepted_value() {
    let got = params_file(&repo_path("config/params/fluidrig.yaml"), "fluidrig", "/fluidrig").expect("parses");
    let names: Vec<&str> = got.iter().map(|(n, _)| n.as_str()).collect();
    let mut sorted = names.clone();
    sorted.sort();
    let mut all = PARAMETERS.to_vec();
    all.sort();
    assert_eq!(sorted, all, "the params file lists every node parameter once");
    let mut c = Config::defaults(repo_path("config/scenes/ros_test_tank.yaml"));
    for (n, v) in &got {
        c.set(n, v).unwrap_or_else(|e| panic!("config/params/fluidrig.yaml: {e}"));
    }
    // It documents the defaults: applying it to the defaults changes nothing but the scene.
    let mut d = Config::defaults(c.scene.clone());
    d.scene = c.scene.clone();
    assert_eq!(c, d, "the params file holds the defaults");
    assert!(repo_path(&c.scene.display().to_string()).is_file(), "its scene exists");
}

#[test]
fn launch_file_names_files_that_exist() {
    let text = std::fs::read_to_string(repo_path("launch_scripts/fluidrig.launch.py")).expect("launch file");
    for f in ["fluidrig.rviz", "fastdds_large_messages.xml"] {
        assert!(text.contains(f), "the launch file uses {f}");
        assert!(repo_path(&format!("launch_scripts/{f}")).is_file(), "launch_scripts/{f} exists");
    }
    for f in ["config/params/fluidrig.yaml", "config/scenes/dam_break_floating_body_dfsph.yaml"] {
        let parts: Vec<&str> = f.split('/').collect();
        let quoted = parts.iter().map(|p| format!("\"{p}\"")).collect::<Vec<_>>().join(", ");
        assert!(text.contains(&quoted), "the launch file names {f}");
        assert!(repo_path(f).is_file(), "{f} exists");
    }
    let rviz = std::fs::read_to_string(repo_path("launch_scripts/fluidrig.rviz")).expect("rviz config");
    assert!(
        rviz.contains("Fixed Frame: world")
            && rviz.contains("Channel Name: speed")
            && rviz.contains("/fluid/particles")
    );
}
