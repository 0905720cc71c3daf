//! The `--ros-args` command line: parameters, parameter files, remapping, names.

mod common;
use common::temp_dir;
use fluidrig::params::ParamValue;
use fluidrig::ros::args::RosArgs;

fn strings(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

#[test]
fn the_ros_section_is_split_off_the_program_arguments() {
    let (rest, ros) = RosArgs::split(&strings(&["fluidrig", "run", "s.yaml", "--ros-args", "-p", "a:=1", "--", "x"]));
    assert_eq!(rest, strings(&["fluidrig", "run", "s.yaml", "x"]));
    assert_eq!(ros, strings(&["-p", "a:=1"]));
    let (rest, ros) = RosArgs::split(&strings(&["fluidrig", "run"]));
    assert_eq!((rest.len(), ros.len()), (2, 0));
}

#[test]
fn parameters_are_typed_as_yaml_and_later_values_win() {
    let dir = temp_dir("ros_args");
    let file = dir.join("params.yaml");
    std::fs::write(
        &file,
        "/**:\n  ros__parameters:\n    publish_rate: 10.0\n    start_paused: true\n\
         fluidrig:\n  ros__parameters:\n    point_fields: [speed, pressure]\n    qos:\n      depth: 2\n\
         other_node:\n  ros__parameters:\n    publish_rate: 99.0\n",
    )
    .expect("write");
    let args = strings(&[
        "--params-file",
        file.to_str().expect("utf8"),
        "-p",
        "publish_rate:=30",
        "--param",
        "world_frame:=map",
        "-p",
        "real_time_factor:=0.5",
        "-p",
        "name_with_colon:=a:=b",
    ]);
    let r = RosArgs::parse(&args, "fluidrig").expect("parse");
    assert_eq!(r.params["publish_rate"], ParamValue::Integer(30), "-p after the file wins, typed as YAML");
    assert_eq!(r.params["start_paused"], ParamValue::Bool(true), "from /**");
    assert_eq!(r.params["point_fields"], ParamValue::StringArray(strings(&["speed", "pressure"])));
    assert_eq!(r.params["qos.depth"], ParamValue::Integer(2), "nested groups flatten with dots");
    assert_eq!(r.params["world_frame"], ParamValue::String("map".into()));
    assert_eq!(r.params["real_time_factor"], ParamValue::Double(0.5));
    assert_eq!(r.params["name_with_colon"], ParamValue::String("a:=b".into()));
    // The file alone: /** applies, another node's entry does not.
    let only_file = RosArgs::parse(&args[..2], "fluidrig").expect("parse");
    assert_eq!(only_file.params["publish_rate"], ParamValue::Double(10.0), "not other_node's 99.0");
}

#[test]
fn namespace_node_name_and_remaps_resolve_names() {
    let args =
        strings(&["-r", "__ns:=/sim", "-r", "__node:=water", "-r", "fluid/particles:=/cloud", "--log-level", "debug"]);
    let r = RosArgs::parse(&args, "fluidrig").expect("parse");
    assert_eq!(r.namespace.as_deref(), Some("/sim"));
    assert_eq!(r.node_name.as_deref(), Some("water"));
    assert_eq!(r.log_level.as_deref(), Some("debug"));
    assert_eq!(r.resolve("fluid/particles", "fluidrig"), "/cloud", "remapped");
    assert_eq!(r.resolve("rigid/poses", "fluidrig"), "/sim/rigid/poses", "relative names go under the namespace");
    assert_eq!(r.resolve("/clock", "fluidrig"), "/clock", "absolute names stay");
    assert_eq!(r.resolve("~/reset", "fluidrig"), "/sim/water/reset", "private names go under the node");
    let plain = RosArgs::parse(&[], "fluidrig").expect("empty");
    assert_eq!(plain.resolve("fluid/particles", "fluidrig"), "/fluid/particles");
    // A rule written with the fully qualified name matches too.
    let r = RosArgs::parse(&strings(&["-r", "/fluid/particles:=pts"]), "fluidrig").expect("parse");
    assert_eq!(r.resolve("fluid/particles", "fluidrig"), "/pts");
}

#[test]
fn bad_ros_arguments_say_what_is_wrong() {
    let cases: [(&[&str], &str); 7] = [
        (&["-p"], "needs a value"),
        (&["-p", "rate=3"], "NAME:=VALUE"),
        (&["-p", "9rate:=3"], "not a valid parameter name"),
        (&["-r", "__ns:=/bad-ns"], "not a valid namespace"),
        (&["--frobnicate"], "unknown argument `--frobnicate`"),
        (&["--params-file", "/nonexistent/params.yaml"], "cannot read it"),
        (&["-p", "mixed:=[1, true]"], "not a ROS parameter value"),
    ];
    for (args, want) in cases {
        let err = RosArgs::parse(&strings(args), "fluidrig").expect_err("bad input");
        assert!(err.to_string().contains(want), "{args:?}: {err}");
        assert!(err.to_string().starts_with("--ros-args"), "{err}");
    }
    let dir = temp_dir("ros_args_bad");
    let file = dir.join("p.yaml");
    std::fs::write(&file, "fluidrig:\n  parameters:\n    a: 1\n").expect("write");
    let err = RosArgs::parse(&strings(&["--params-file", file.to_str().expect("utf8")]), "fluidrig").expect_err("bad");
    assert!(err.to_string().contains("no `ros__parameters`"), "{err}");
}
