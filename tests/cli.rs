//! The command line as a user meets it: bad scene input exits with status 2 and says
//! which file, which field and what is wrong; good input runs and writes a report.

mod common;
use common::{fluidrig, repo_path, temp_dir};

const GOOD: &str = r#"
name: tiny
container: { size_m: [0.1, 0.02, 0.1] }
fluid_blocks:
  - { min_m: [0.0, 0.0, 0.0], max_m: [0.04, 0.02, 0.04] }
solver: { particle_radius_m: 0.0025 }
time_stepping: { mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 1.0e-3 }
duration_s: 0.01
probes:
  - { kind: surge_front, axis: x }
  - { kind: fluid_stats, rate_hz: 500 }
"#;

/// Writes `text` as a scene, runs `check` and `simulate` on it, expects status 2 and
/// every one of `needles` in the message.
fn expect_rejected(case: &str, text: &str, needles: &[&str]) {
    let dir = temp_dir(case);
    let path = dir.join(format!("{case}.yaml"));
    std::fs::write(&path, text).expect("write scene");
    let p = path.to_str().expect("utf8 path");
    for cmd in ["check", "simulate"] {
        let out = fluidrig(&[cmd, p]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{case}: `{cmd}` exits 2; stderr: {err}");
        assert!(err.contains(p), "{case}: message names the file: {err}");
        for n in needles {
            assert!(err.contains(n), "{case}: message contains `{n}`: {err}");
        }
    }
}

#[test]
fn good_scene_checks_and_runs_with_a_report() {
    let dir = temp_dir("good");
    let scene = dir.join("good.yaml");
    std::fs::write(&scene, GOOD).expect("write");
    let out = fluidrig(&["check", scene.to_str().expect("utf8")]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("fluid particles     256"));

    let report = dir.join("report.json");
    let out = fluidrig(&[
        "simulate",
        scene.to_str().expect("utf8"),
        "--report",
        report.to_str().expect("utf8"),
        "--threads",
        "1",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
    assert_eq!(r["particles"]["fluid"], 256);
    assert!(r["particles"]["boundary"].as_u64().expect("count") > 0);
    assert!((r["simulated_s"].as_f64().expect("t") - 0.01).abs() < 1e-9);
    for k in ["min", "mean", "max"] {
        assert!(r["dt_s"][k].as_f64().expect("dt") > 0.0);
    }
    for phase in ["forces", "neighbours", "density", "integrate"] {
        assert!(r["timing"]["phases_s"][phase].as_f64().is_some(), "phase {phase} timed");
    }
    let probes = r["probes"].as_array().expect("probes");
    assert_eq!(probes.len(), 2);
    let stats = &probes[1];
    assert_eq!(stats["kind"], "fluid_stats");
    // 500 Hz over 0.01 s: t = 0, 0.002, ..., 0.01.
    assert_eq!(stats["t"].as_array().expect("t").len(), 6);
    assert!(stats["value"][0]["mean_density_error"].as_f64().is_some());
}

#[test]
fn duration_flag_overrides_the_scene() {
    let dir = temp_dir("duration");
    let scene = dir.join("s.yaml");
    std::fs::write(&scene, GOOD).expect("write");
    let report = dir.join("r.json");
    let out = fluidrig(&[
        "simulate",
        scene.to_str().expect("utf8"),
        "--duration",
        "0.002",
        "--report",
        report.to_str().expect("utf8"),
    ]);
    assert!(out.status.success());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
    assert!((r["simulated_s"].as_f64().expect("t") - 0.002).abs() < 1e-9);
}

#[test]
fn a_blow_up_exits_1_and_names_the_step_and_writes_no_report() {
    let dir = temp_dir("blowup");
    let scene = dir.join("s.yaml");
    let text =
        GOOD.replace("{ mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 1.0e-3 }", "{ mode: constant, dt_s: 5.0e-3 }");
    std::fs::write(&scene, text).expect("write");
    let report = dir.join("r.json");
    let out = fluidrig(&["simulate", scene.to_str().expect("utf8"), "--report", report.to_str().expect("utf8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("blow-up at step"), "{err}");
    assert!(!report.exists(), "no report of a broken run");
}

#[test]
fn bad_bodies_are_rejected() {
    let body = |b: &str| format!("{GOOD}bodies:\n  - {b}\n");
    expect_rejected(
        "both",
        &body("{ name: a, shape: { type: sphere, radius_m: 0.01 }, urdf: x.urdf, mass_kg: 1.0, position_m: [0.05, 0.01, 0.05] }"),
        &["bodies[0]", "exactly one of `shape` and `urdf`"],
    );
    expect_rejected(
        "nomass",
        &body("{ name: a, shape: { type: sphere, radius_m: 0.01 }, position_m: [0.05, 0.01, 0.05] }"),
        &["bodies[0]", "density_kg_m3 and mass_kg"],
    );
    expect_rejected(
        "nourdf",
        &body("{ name: a, urdf: missing.urdf, position_m: [0.05, 0.01, 0.05] }"),
        &["bodies[0].urdf", "no such file"],
    );
    expect_rejected(
        "badshape",
        &body("{ name: a, shape: { type: box, size_m: [0.01, -0.01, 0.01] }, mass_kg: 1.0 }"),
        &["bodies[0].shape.size_m[1]", "positive"],
    );
    // A URDF whose moving link has no mass: found when the bodies are built.
    let dir = temp_dir("massless");
    std::fs::write(
        dir.join("r.urdf"),
        r#"<robot name="r"><link name="a"><collision><geometry><sphere radius="0.01"/></geometry></collision></link></robot>"#,
    )
    .expect("write");
    expect_rejected(
        "massless",
        &body("{ name: a, urdf: r.urdf, position_m: [0.05, 0.01, 0.05] }"),
        &["link `a`", "no mass"],
    );
}

#[test]
fn unknown_field_is_rejected() {
    let text = GOOD.replace("particle_radius_m: 0.0025", "particle_radius_m: 0.0025, particle_radious: 1");
    expect_rejected("unknown", &text, &["solver", "unknown field `particle_radious`", "line"]);
}

#[test]
fn negative_radius_is_rejected() {
    let text = GOOD.replace("particle_radius_m: 0.0025", "particle_radius_m: -0.0025");
    expect_rejected("negative", &text, &["solver.particle_radius_m", "must be positive", "-0.0025"]);
}

#[test]
fn fluid_block_outside_the_tank_is_rejected() {
    let text = GOOD.replace("max_m: [0.04, 0.02, 0.04]", "max_m: [0.14, 0.02, 0.04]");
    expect_rejected("outside", &text, &["fluid_blocks[0]", "outside the container along x"]);
}

#[test]
fn block_with_zero_particles_is_rejected() {
    let text = GOOD.replace("max_m: [0.04, 0.02, 0.04]", "max_m: [0.004, 0.02, 0.04]");
    expect_rejected("zero", &text, &["fluid_blocks[0]", "holds no particle"]);
}

#[test]
fn no_fluid_block_is_rejected() {
    let text =
        GOOD.replace("fluid_blocks:\n  - { min_m: [0.0, 0.0, 0.0], max_m: [0.04, 0.02, 0.04] }", "fluid_blocks: []");
    expect_rejected("empty", &text, &["fluid_blocks", "at least one fluid block"]);
}

#[test]
fn nan_is_rejected() {
    let text = GOOD.replace("size_m: [0.1, 0.02, 0.1]", "size_m: [0.1, .nan, 0.1]");
    expect_rejected("nan", &text, &["container.size_m[1]", "finite"]);
}

#[test]
fn a_file_that_is_not_yaml_is_rejected() {
    expect_rejected("notyaml", "container: [unclosed\n  : : {", &["line"]);
}

#[test]
fn missing_file_is_an_input_error() {
    let out = fluidrig(&["check", "/nonexistent/scene.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/scene.yaml"));
}

#[test]
fn bad_flags_exit_2() {
    let scene = repo_path("config/scenes/hydrostatic.yaml");
    let s = scene.to_str().expect("utf8");
    for args in [
        vec!["simulate", s, "--threads", "0"],
        vec!["simulate", s, "--duration", "-1"],
        vec!["simulate", s, "--duration", "soon"],
        vec!["simulate"],
        vec!["frobnicate"],
        vec!["bench", "loads", "--frictions=-0.1"],
        vec!["bench", "loads", "--frictions", "nan"],
        vec!["bench", "loads", "--options", "dfsph,vof"],
        vec!["bench", "solution", "--rounds", "0"],
        vec!["bench", "solution", "--duration=-1"],
        vec!["bench", "solution", "--settings", "dfsph,vof"],
        vec!["bench", "solution", "--scene", "/nonexistent/scene.yaml"],
    ] {
        let out = fluidrig(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let out = fluidrig(&["bench", "loads", "--options", "vof"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("'vof'") && err.contains("dfsph-chebyshev"), "names the bad option and the good ones: {err}");
    // A scene without the probes the benchmark reads is refused before any run.
    let out = fluidrig(&["bench", "solution", "--scene", s, "--settings", "wcsph", "--rounds", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("hydrostatic") && err.contains("surge_front"), "names the scene and the probe: {err}");
}

#[test]
fn every_shipped_scene_is_valid() {
    let dir = repo_path("config/scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("scenes dir") {
        let p = e.expect("entry").path();
        if p.extension().and_then(|x| x.to_str()) == Some("yaml") {
            let out = fluidrig(&["check", p.to_str().expect("utf8")]);
            assert!(out.status.success(), "{}: {}", p.display(), String::from_utf8_lossy(&out.stderr));
            n += 1;
        }
    }
    assert!(n >= 6, "small and fine variants of three scenes, found {n}");
}

/// Issue 22: a fluid block of about 8e15 particles made `check` abort in the allocator
/// (exit 134); it is refused before anything is allocated, naming the estimate.
#[test]
fn issue_22_an_oversized_scene_is_refused_with_its_estimate() {
    let huge = "name: huge\ncontainer: { size_m: [1000.0, 1000.0, 1000.0] }\nfluid_blocks:\n  - { min_m: [0.0, 0.0, 0.0], max_m: [1000.0, 1000.0, 1000.0] }\nsolver: { particle_radius_m: 0.0025 }\ntime_stepping: { mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 1.0e-3 }\nduration_s: 0.01\n";
    expect_rejected("huge", huge, &["the fluid blocks", "particles", "GiB", "memory budget"]);
}

/// Issue 22: a URDF box of 1e7 m made `sample` (and a scene using it) abort; and a NaN
/// collision origin made a scene run with no fluid. Both are refused with status 2.
#[test]
fn issue_22_a_huge_or_nan_urdf_body_is_refused() {
    let dir = temp_dir("issue22");
    let big = dir.join("big.urdf");
    std::fs::write(
        &big,
        r#"<robot name="big"><link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial><collision><geometry><box size="1e7 1e7 1e7"/></geometry></collision></link></robot>"#,
    )
    .expect("write");
    let out = fluidrig(&["sample", big.to_str().expect("utf8"), "--radius", "0.005"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "sample: {err}");
    assert!(err.contains("a/collision_0") && err.contains("memory budget"), "{err}");
    std::fs::write(
        dir.join("nan.urdf"),
        r#"<robot name="nan_o"><link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial><collision><origin xyz="nan 0 0"/><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link></robot>"#,
    )
    .expect("write");
    let body = |urdf: &str| {
        format!(
            "{GOOD}bodies:\n  - {{ name: b, urdf: {}, position_m: [0.05, 0.01, 0.05] }}\n",
            dir.join(urdf).display()
        )
    };
    expect_rejected("bigbody", &body("big.urdf"), &["body `b`", "memory budget"]);
    expect_rejected("nanbody", &body("nan.urdf"), &["nan.urdf", "link `a`", "origin must be finite"]);
}

/// Issue 22: `fluidrig ... | head` panicked once `head` had gone. Output to a pipe whose
/// reader is closed ends quietly with status 0.
#[test]
fn issue_22_a_closed_stdout_ends_quietly() {
    use std::os::fd::FromRawFd;
    let mut fds = [0i32; 2];
    // SAFETY: pipe writes two new descriptors into the array; the read end is closed at
    // once (so every write fails with EPIPE) and the write end is owned by the File.
    let write_end = unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0, "pipe");
        libc::close(fds[0]);
        std::fs::File::from_raw_fd(fds[1])
    };
    let scene = repo_path("config/scenes/hydrostatic.yaml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fluidrig"))
        .args(["check", scene.to_str().expect("utf8")])
        .stdout(std::process::Stdio::from(write_end))
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Issue 22: `--max-memory` sets the budget (GiB); a scene above it is refused with the
/// flag named, and a budget that is no positive number is bad input.
#[test]
fn issue_22_max_memory_sets_the_budget() {
    let scene = repo_path("config/scenes/hydrostatic.yaml");
    let scene = scene.to_str().expect("utf8");
    let out = fluidrig(&["check", scene, "--max-memory", "0.0001"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("over the memory budget of 0.1 MiB (--max-memory)"), "{err}");
    let out = fluidrig(&["check", scene, "--max-memory", "4"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("budget 4.0 GiB, --max-memory"), "{text}");
    for bad in ["0", "-1", "nan"] {
        let out = fluidrig(&["simulate", scene, &format!("--max-memory={bad}")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--max-memory: must be a positive number of GiB"), "{bad}: {err}");
    }
}

#[test]
fn issue_21_a_middleware_the_node_cannot_serve_is_refused_at_start() {
    // In a private network namespace all the same: were the check to fail, the node
    // would start DDS.
    let scene = repo_path("config/scenes/ros_test_tank.yaml");
    for (rmw, needle) in [("rmw_zenoh_cpp", "Zenoh"), ("rmw_nonesuch", "rmw_cyclonedds_cpp")] {
        let out = std::process::Command::new("bash")
            .arg(repo_path("tests/ros/in_netns.sh"))
            .args([env!("CARGO_BIN_EXE_fluidrig"), "run"])
            .arg(&scene)
            .env("RMW_IMPLEMENTATION", rmw)
            .output()
            .expect("bash runs tests/ros/in_netns.sh");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{rmw}: exits 2; stderr: {err}");
        assert!(err.contains(rmw) && err.contains(needle), "{rmw}: the message says why: {err}");
    }
}
