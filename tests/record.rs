//! Recording (issue 7): rosbag2 MCAP bags from `simulate --record` and `run --record`,
//! read back by independent Python readers (rosbags, mcap + mcap-ros2-support), after a
//! clean end, SIGTERM and SIGKILL; `replay` received by rclpy in a private network
//! namespace. The Python checks are tests/ros/check_bag.py and tests/ros/bag_client.py.

mod common;
use common::{fluidrig, repo_path, ros_script_in_netns, ros_venv, temp_dir};
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::Simulation;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const SCENE: &str = "config/scenes/ros_test_tank.yaml";

/// One test at a time here: they share the Python environment (built on first use) and
/// two cores.
static SERIAL: Mutex<()> = Mutex::new(());

/// Runs a Python script of tests/ros in the venv; its output, and whether it passed.
fn python(venv: &Path, script: &str, args: &[String]) -> (bool, String) {
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("source {}/env.sh && exec {}/bin/python \"$@\"", venv.display(), venv.display()))
        .arg("python")
        .arg(repo_path(&format!("tests/ros/{script}")))
        .args(args)
        .output()
        .expect("bash runs python");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), log)
}

fn check_bag(venv: &Path, bag: &Path, frames: usize, fields: &str, last: &Path, killed: bool) -> String {
    let points = fluid_count().to_string();
    let mut args: Vec<String> = [bag.to_str().unwrap(), "--frames", &frames.to_string(), "--points", &points]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(["--fields".into(), fields.into(), "--out".into(), last.display().to_string()]);
    if killed {
        args.push("--killed".into());
    }
    let (ok, log) = python(venv, "check_bag.py", &args);
    assert!(ok && log.contains("check_bag: all checks passed"), "check_bag.py failed:\n{log}");
    log
}

fn fluid_count() -> usize {
    let scene = Scene::load(&repo_path(SCENE)).expect("test scene loads");
    Simulation::new(&scene).expect("test scene builds").world.fluid.len()
}

/// `/clock` messages in a bag's metadata.yaml (one per frame), if it is there yet.
fn recorded_frames(bag: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(bag.join("metadata.yaml")).ok()?;
    let v: serde_yaml::Value = serde_yaml::from_str(&text).ok()?;
    v["rosbag2_bagfile_information"]["topics_with_message_count"]
        .as_sequence()?
        .iter()
        .find(|t| t["topic_metadata"]["name"].as_str() == Some("/clock"))?["message_count"]
        .as_u64()
        .map(|n| n as usize)
}

fn read_f32(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).expect("check_bag.py wrote the last cloud");
    bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

#[test]
fn simulate_records_what_the_simulation_computed() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let venv = ros_venv();
    let dir = temp_dir("record-sim");
    let bag = dir.join("bag");
    let out = fluidrig(&["simulate", SCENE, "--duration", "0.2", "--threads", "2", "--record", bag.to_str().unwrap()]);
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "simulate --record failed:\n{log}");
    // Frames at t = 0, 1/30, ..., 6/30 = 0.2 s: seven.
    assert!(log.contains("recorded 7 frames"), "{log}");
    let last = dir.join("last.bin");
    check_bag(&venv, &bag, 7, "x,y,z,speed", &last, false);

    // The same run here, to the last frame's time (the run is deterministic for a
    // thread count): the recorded cloud is the fluid's positions.
    let scene = Scene::load(&repo_path(SCENE)).expect("scene loads");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let sim = pool.install(|| {
        let mut sim = Simulation::new(&scene).expect("scene builds");
        sim.run_until(0.2, |_| {}).expect("runs");
        sim
    });
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("last.bin.json")).expect("stamp written"))
            .expect("json");
    assert_eq!(meta["stamp_ns"].as_u64(), Some((sim.t * 1e9).round() as u64), "the last cloud is stamped t = 0.2 s");
    let xyz = read_f32(&last);
    let f = &sim.world.fluid;
    assert_eq!(xyz.len(), 3 * f.len());
    let mut worst = 0.0f32;
    for i in 0..f.len() {
        for k in 0..3 {
            worst = worst.max((xyz[3 * i + k] - f.x[i][k]).abs());
        }
    }
    // Positions are float32 in the simulation and in the cloud: the same bits are
    // expected; 1e-6 m (a thousandth of the 1 mm particle radius) allows only rounding.
    assert!(worst <= 1e-6, "recorded positions differ from the simulation's by up to {worst} m");
    println!("recorded cloud vs simulation: max |dx| = {worst:e} m");

    // Another layout and compression: pressure and density fields, lz4 chunks, 10 Hz.
    let bag2 = dir.join("bag_lz4");
    let out = fluidrig(&[
        "simulate",
        SCENE,
        "--duration",
        "0.3",
        "--record",
        bag2.to_str().unwrap(),
        "--compression",
        "lz4",
        "--point-fields",
        "pressure,density",
        "--record-rate",
        "10",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    check_bag(&venv, &bag2, 4, "x,y,z,pressure,density", &dir.join("last2.bin"), false);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Starts a long recording and waits until its metadata counts `frames` frames.
fn long_recording(bag: &Path, frames: usize) -> std::process::Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluidrig"))
        .current_dir(common::repo_root())
        .args(["simulate", SCENE, "--duration", "1000", "--record", bag.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fluidrig starts");
    let t0 = Instant::now();
    while recorded_frames(bag).unwrap_or(0) < frames {
        assert!(t0.elapsed() < Duration::from_secs(120), "the recording did not reach {frames} frames");
        if let Ok(Some(s)) = child.try_wait() {
            panic!("simulate --record ended early: {s}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    child
}

#[test]
fn sigkill_leaves_every_closed_chunk_readable() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let venv = ros_venv();
    let dir = temp_dir("record-kill");
    let bag = dir.join("bag");
    // Chunks close every second of wall time: 20 frames span at least two.
    let mut child = long_recording(&bag, 20);
    std::thread::sleep(Duration::from_millis(1500));
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("waited");
    assert!(!status.success(), "killed");
    let frames = recorded_frames(&bag).expect("metadata.yaml survives");
    assert!(frames >= 20);
    let log = check_bag(&venv, &bag, frames, "x,y,z,speed", &dir.join("last.bin"), true);
    println!("{log}");

    // `reindex` makes it whole: rosbags (which needs the summary) then reads all of it.
    let out = fluidrig(&["reindex", bag.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("rewritten with its"),
        "reindex failed:\n{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let kept = recorded_frames(&bag).expect("metadata.yaml rewritten");
    assert!(kept >= frames, "reindex kept {kept} frames, metadata counted {frames} before");
    check_bag(&venv, &bag, kept, "x,y,z,speed", &dir.join("last.bin"), false);
    let again = fluidrig(&["reindex", bag.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("already complete"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_and_sigint_close_the_bag() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let venv = ros_venv();
    let dir = temp_dir("record-term");
    for signal in ["TERM", "INT"] {
        let bag = dir.join(format!("bag_{signal}"));
        let child = long_recording(&bag, 10);
        let ok = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().expect("kill");
        assert!(ok.success());
        let out = child.wait_with_output().expect("waited");
        let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
        // An interrupted run is an error (exit 1) that says the recording was closed.
        assert_eq!(out.status.code(), Some(1), "SIG{signal}:\n{text}");
        assert!(text.contains("interrupted by a signal") && text.contains("recording is closed"), "{text}");
        let frames = recorded_frames(&bag).expect("metadata.yaml");
        assert!(
            text.contains(&format!("recorded {frames} frames")),
            "metadata.yaml counts the frames reported:\n{text}"
        );
        // A complete file: footer, summary, rosbag2 record; rosbags reads it all.
        check_bag(&venv, &bag, frames, "x,y,z,speed", &dir.join("last.bin"), false);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn node_recording_and_replay_reach_rclpy() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let venv = ros_venv();
    let dir = temp_dir("record-ros");
    let sim_bag = dir.join("sim_bag");
    let out = fluidrig(&["simulate", SCENE, "--duration", "0.5", "--record", sim_bag.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let args = [venv.into_os_string(), dir.join("work").into(), sim_bag.into(), fluid_count().to_string().into()];
    let (ok, log) = ros_script_in_netns("record_test.sh", &args);
    assert!(ok && log.contains("record_test.sh: all runs passed"), "the recording test failed:\n{log}");
    assert!(!log.contains("FAIL"), "{log}");
    let checks = log.lines().filter(|l| l.starts_with("ok: ")).count();
    // check_bag (29) + live (6) + replay and replay --start (7 each) + loop (6) + the
    // rosbags bag (2); fewer: it stopped early.
    assert!(checks >= 57, "only {checks} checks ran:\n{log}");
    println!("{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 22: the disk fills while the node records (a 600 KiB tmpfs): the node logs it
/// once, says it in get_simulation_state, goes on publishing and answering, and the bag
/// (reindexed off the full disk) reads whole up to its last closed chunk.
#[test]
fn a_full_disk_stops_the_recording_not_the_node() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let venv = ros_venv();
    let dir = temp_dir("record-full");
    let args = [venv.into_os_string(), dir.join("work").into(), fluid_count().to_string().into()];
    let (ok, log) = ros_script_in_netns("disk_full_test.sh", &args);
    println!("{log}");
    assert!(ok && log.contains("disk_full_test.sh: all checks passed"), "the disk-full test failed:\n{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_recording_and_replay_input_is_refused_with_a_reason() {
    let dir = temp_dir("record-bad");
    std::fs::write(dir.join("something"), "x").expect("write");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["simulate".into(), SCENE.into(), "--record".into(), dir.display().to_string()], "already exists"),
        (
            vec![
                "simulate".into(),
                SCENE.into(),
                "--record".into(),
                dir.join("b").display().to_string(),
                "--record-rate".into(),
                "0".into(),
            ],
            "--record-rate",
        ),
        (
            vec![
                "simulate".into(),
                SCENE.into(),
                "--record".into(),
                dir.join("b").display().to_string(),
                "--point-fields".into(),
                "colour".into(),
            ],
            "unknown point field `colour`",
        ),
        (vec!["run".into(), SCENE.into(), "--record".into(), dir.display().to_string()], "already exists"),
        (vec!["replay".into(), dir.join("nothing").display().to_string()], "metadata.yaml"),
        (vec!["reindex".into(), dir.display().to_string()], "no metadata.yaml"),
        (vec!["replay".into(), dir.display().to_string()], "a rosbag2 directory"),
        (
            vec!["replay".into(), dir.display().to_string(), "--rate".into(), "0".into()],
            "--rate: must be a positive factor",
        ),
    ];
    for (args, says) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = fluidrig(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?} must be refused as bad input:\n{err}");
        assert!(err.contains(says), "{args:?}: the error should say `{says}`:\n{err}");
    }
    // Nothing was written into the existing directory, and no half-made bag is left.
    assert_eq!(std::fs::read_dir(&dir).expect("dir").count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
