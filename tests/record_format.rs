//! The recorder's file format without Python: chunks and what a cut-short file still
//! gives, the timeline across a time reset, and the messages being the node's.

mod common;
use common::temp_dir;
use fluidrig::msgs::cloud::{CloudLayout, Oversize};
use fluidrig::msgs::topics::{cdr, FrameMessages, Topic};
use fluidrig::record::bag::{BagWriter, ChunkCompression, TopicInfo};
use fluidrig::record::read::read_messages;
use fluidrig::record::{RecordOptions, Recorder};
use fluidrig_sim::coupling::BodyState;
use fluidrig_sim::snapshot::{BodyPose, Snapshot};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A snapshot at `t` of a moving box and a fixed pillar (no fluid).
fn frame(t: f64) -> Snapshot {
    let state = BodyState {
        position_m: [0.1, 0.2, t],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        linear_velocity_m_s: [0.0; 3],
        angular_velocity_rad_s: [0.0; 3],
        submerged_fraction: None,
    };
    Snapshot {
        t,
        steps: (t * 1e4) as u64,
        fluid: None,
        bodies: vec![
            BodyPose {
                frame: "box".into(),
                entity_root: true,
                dynamic: true,
                state: state.clone(),
                links: Default::default(),
                tree: None,
                fluid_force: [0.0; 3],
                fluid_torque: [0.0; 3],
                shapes: Default::default(),
            },
            BodyPose {
                frame: "pillar".into(),
                entity_root: true,
                dynamic: false,
                state,
                links: Default::default(),
                tree: None,
                fluid_force: [0.0; 3],
                fluid_torque: [0.0; 3],
                shapes: Default::default(),
            },
        ],
        tank: [[0.0; 3], [0.3, 0.2, 0.4]],
    }
}

/// The messages of [`frame`] at `t`, in frame `world`.
fn messages_of(t: f64, bodies_changed: bool) -> FrameMessages {
    FrameMessages::of(&frame(t), None, "world", bodies_changed)
}

/// The recording's MCAP file.
fn mcap_file(bag: &std::path::Path) -> std::path::PathBuf {
    std::fs::read_dir(bag)
        .expect("dir")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        .expect("an .mcap file")
}

#[test]
fn a_cut_short_file_reads_up_to_its_last_whole_chunk() {
    let dir = temp_dir("format-cut");
    let bag = dir.join("bag");
    let topics = vec![TopicInfo::new("/clock", &Topic::Clock.ros_type(), Topic::Clock.qos(false))];
    let mut w = BagWriter::create(&bag, topics, ChunkCompression::Zstd, BTreeMap::new()).expect("bag");
    let msg = |k: u64| cdr(&messages_of(k as f64 * 0.01, false).clock).expect("cdr");
    // Three chunks of ten messages, then a fourth chunk that is never closed.
    for k in 0..30 {
        w.write(0, k * 10_000_000, &msg(k)).expect("write");
        if k % 10 == 9 {
            w.close_chunk().expect("chunk");
        }
    }
    let file = mcap_file(&bag);
    let closed_len = std::fs::metadata(&file).expect("size").len();
    for k in 30..35 {
        w.write(0, k * 10_000_000, &msg(k)).expect("write");
    }
    // A copy of the file as a SIGKILL would leave it: whole chunks, then half a record.
    let mut bytes = std::fs::read(&file).expect("read");
    bytes.truncate(closed_len as usize);
    bytes.extend_from_slice(&[0x06, 0xff, 0xff]);
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes).expect("write the cut copy");
    let (messages, error) = read_messages(&cut).expect("opens");
    assert_eq!(messages.len(), 30, "the three closed chunks' messages");
    assert!(error.is_some(), "the partial record is reported");
    for (k, m) in messages.iter().enumerate() {
        assert_eq!(m.log_time, k as u64 * 10_000_000);
        assert_eq!(m.data, msg(k as u64), "message {k} as written");
    }
    // The finished file has all 35 and no error.
    w.finish().expect("finish");
    let (messages, error) = read_messages(&file).expect("opens");
    assert_eq!((messages.len(), error.is_none()), (35, true));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_time_reset_continues_the_timeline_and_keeps_the_stamps() {
    let dir = temp_dir("format-reset");
    let bag = dir.join("bag");
    let r = Recorder::start(RecordOptions::new(&bag, ChunkCompression::Lz4)).expect("recorder");
    let layout =
        CloudLayout { extras: Vec::new(), frame_id: "world".into(), max_points: 100_000, oversize: Oversize::Split };
    // 0, 0.1, 0.2, then a reset to 0 and on to 0.1 (the node's reset_simulation).
    for (t, changed) in [(0.0, true), (0.1, false), (0.2, false), (0.0, true), (0.1, false)] {
        assert!(r.record(&Arc::new(frame(t)), &layout, changed));
    }
    let summary = r.finish().expect("finish");
    assert_eq!(summary.frames, 5);
    let file = mcap_file(&bag);
    let (messages, error) = read_messages(&file).expect("opens");
    assert!(error.is_none());
    let clocks: Vec<_> = messages.iter().filter(|m| m.topic == "/clock").collect();
    let logs: Vec<u64> = clocks.iter().map(|m| m.log_time).collect();
    // The log runs on: 0, 0.1, 0.2, 0.2 (the reset frame, logged where the run was), 0.3.
    assert_eq!(logs, [0, 100_000_000, 200_000_000, 200_000_000, 300_000_000]);
    // ... while the messages are what was published: the clock reads 0.1 again at the end.
    let published = cdr(&messages_of(0.1, false).clock).expect("cdr");
    assert_eq!(clocks[4].data, published);
    // /tf_static with the first frame and again after the reset (bodies changed).
    assert_eq!(messages.iter().filter(|m| m.topic == "/tf_static").count(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_frame_becomes_the_node_messages_in_publish_order() {
    let m = messages_of(1.25, true);
    let topics: Vec<Topic> = m.serialized().expect("serializes").into_iter().map(|(t, _)| t).collect();
    assert_eq!(topics, [Topic::Poses, Topic::Tf, Topic::TfStatic, Topic::Clock]);
    assert_eq!(m.poses.poses.len(), 2, "both entity roots");
    assert_eq!(m.tf.as_ref().map(|t| t.transforms.len()), Some(1), "the moving box only");
    assert_eq!(m.tf_static.as_ref().map(|t| t.transforms[0].child_frame_id.as_str()), Some("pillar"));
    assert_eq!((m.clock.clock.sec, m.clock.clock.nanosec), (1, 250_000_000));
    // Clock on the wire: CDR_LE header, sec, nanosec (8 bytes, already aligned).
    let bytes = cdr(&m.clock).expect("cdr");
    assert_eq!(bytes, [0, 1, 0, 0, 1, 0, 0, 0, 0x80, 0xb2, 0xe6, 0x0e]);
    // An odd-length body is padded to a multiple of 4, as a subscriber receives it.
    let frame_id = cdr(&m.poses.header).expect("cdr");
    assert_eq!(frame_id.len() % 4, 0);
}
