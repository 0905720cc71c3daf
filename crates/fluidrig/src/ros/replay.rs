//! `fluidrig replay DIR`: publishes a rosbag2 MCAP recording as ROS 2 topics, at the
//! recorded pace scaled by `--rate`, from node `fluidrig_replay`.
//!
//! Every CDR topic in the bag is published with its recorded type and offered QoS, its
//! bytes passed through unchanged. `/clock` is published as recorded; a bag without it
//! gets one `rosgraph_msgs/Clock` per distinct log time. `--start S` skips the first S
//! seconds but first sends the newest message of each transient-local topic before S
//! (`/tf_static`), as a late-joining subscriber would have had it. With `--loop` the
//! recording starts over when it ends (`/clock` then jumps back, as `ros2 bag play
//! --loop` does). A file cut short (a killed recording) plays up to its last whole chunk.

use super::args::RosArgs;
use super::dds::{create_publisher, Writer};
use crate::error::input_error;
use crate::msgs::topics::{Qos, Topic};
use crate::msgs::Clock;
use crate::record::read::{channel_qos, messages, BagMetadata};
use anyhow::{anyhow, Context as _};
use ros2_client::{NodeName, NodeOptions};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The replay node's default name.
pub const NODE_NAME: &str = "fluidrig_replay";

/// A CDR body passed through as it is: serialized element by element as bytes, which
/// CDR writes without length or padding.
#[derive(Debug)]
struct RawCdr(Vec<u8>);

impl Serialize for RawCdr {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(self.0.len())?;
        for b in &self.0 {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// Options of `fluidrig replay`.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub(crate) rate: f64,
    pub(crate) looping: bool,
    pub(crate) start_s: f64,
    pub(crate) delay_s: f64,
}

/// A channel of the recording.
struct ChannelInfo {
    topic: String,
    ros_type: String,
    encoding: String,
    /// The offered QoS in the channel's metadata.
    qos: Option<Qos>,
}

/// One topic's publisher.
struct Outlet {
    publisher: Writer<RawCdr>,
    transient_local: bool,
}

/// Sleeps until `due` in short slices; false when interrupted.
fn wait_until(due: Instant, stop: &AtomicBool) -> bool {
    loop {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        let now = Instant::now();
        if now >= due {
            return true;
        }
        std::thread::sleep((due - now).min(Duration::from_millis(20)));
    }
}

/// What the first pass over the recording found.
struct Scan {
    channels: BTreeMap<(usize, u16), ChannelInfo>,
    /// First and last log time, nanoseconds.
    first: u64,
    last: u64,
    /// Whole messages.
    total: u64,
    /// Why a file ends early (cut short), if one does.
    truncated: Option<String>,
}

/// Maps the recording's files.
fn map_files(meta: &BagMetadata) -> anyhow::Result<Vec<(PathBuf, memmap2::Mmap)>> {
    let mut maps = Vec::new();
    for f in &meta.files {
        let file = std::fs::File::open(f).map_err(|e| input_error(format!("{}: {e}", f.display())))?;
        // SAFETY: the file is only read; a recording still being written only grows.
        let map = unsafe { memmap2::Mmap::map(&file) }.with_context(|| format!("mapping {}", f.display()))?;
        maps.push((f.clone(), map));
    }
    Ok(maps)
}

/// The first pass: the time range and the channels.
fn scan(maps: &[(PathBuf, memmap2::Mmap)]) -> Scan {
    let mut s = Scan { channels: BTreeMap::new(), first: u64::MAX, last: 0, total: 0, truncated: None };
    for (k, (f, map)) in maps.iter().enumerate() {
        for m in messages(map) {
            match m {
                Ok(m) => {
                    s.first = s.first.min(m.log_time);
                    s.last = s.last.max(m.log_time);
                    s.total += 1;
                    let ty = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
                    let qos = channel_qos(&m.channel);
                    s.channels.entry((k, m.channel.id)).or_insert(ChannelInfo {
                        topic: m.channel.topic.clone(),
                        ros_type: ty,
                        encoding: m.channel.message_encoding.clone(),
                        qos,
                    });
                }
                Err(e) => {
                    s.truncated = Some(format!("{}: {e}", f.display()));
                    break;
                }
            }
        }
    }
    s
}

/// A publisher per recorded CDR topic, with its recorded QoS (topics of another
/// encoding or type naming are skipped with a warning).
fn outlets(
    node: &mut ros2_client::Node,
    participant: &ros2_client::dds::rustdds::DomainParticipant,
    scan: &Scan,
    meta: &BagMetadata,
    resolve: impl Fn(&str) -> String,
) -> anyhow::Result<BTreeMap<String, Outlet>> {
    let mut outlets: BTreeMap<String, Outlet> = BTreeMap::new();
    for ChannelInfo { topic, ros_type: ty, encoding, qos: channel_qos } in scan.channels.values() {
        if outlets.contains_key(topic) {
            continue;
        }
        if encoding != "cdr" {
            eprintln!("fluidrig: warning: skipping {topic}: message encoding `{encoding}`, not CDR");
            continue;
        }
        let parts: Vec<&str> = ty.split('/').collect();
        let [pkg, "msg", name] = parts[..] else {
            eprintln!("fluidrig: warning: skipping {topic}: type `{ty}` is not pkg/msg/Type");
            continue;
        };
        // metadata.yaml's QoS, else the channel's (a lone .mcap), else rclpy's default.
        let qos =
            meta.topics.iter().find(|t| &t.name == topic).and_then(|t| t.qos).or(*channel_qos).unwrap_or(Qos::DEFAULT);
        let publisher = create_publisher(node, participant, &resolve(topic), (pkg, name), qos)?;
        outlets.insert(topic.clone(), Outlet { publisher, transient_local: qos.transient_local });
    }
    Ok(outlets)
}

/// Plays the bag until it ends (or forever with `--loop`), SIGINT or SIGTERM.
pub fn replay(path: &Path, opts: &ReplayOptions, ros_args: &[String]) -> anyhow::Result<()> {
    let meta = BagMetadata::read(path)?;
    let maps = map_files(&meta)?;
    let ros = RosArgs::parse(ros_args, NODE_NAME).map_err(|e| input_error(e.to_string()))?;
    let node_name = ros.node_name.clone().unwrap_or_else(|| NODE_NAME.to_string());
    let namespace = ros.namespace.clone().unwrap_or_else(|| "/".to_string());
    let (ctx, domain) = super::dds::ros_context()?;
    let mut node = ctx
        .new_node(
            NodeName::new(&namespace, &node_name).map_err(|e| input_error(format!("node name: {e:?}")))?,
            NodeOptions::new().enable_rosout(true),
        )
        .map_err(|e| anyhow!("cannot create the node: {e:?}"))?;

    let scan = scan(&maps);
    if scan.total == 0 {
        return Err(input_error(format!("{}: no messages to replay", path.display())));
    }
    if let Some(t) = &scan.truncated {
        let total = scan.total;
        eprintln!("fluidrig: warning: the recording ends early ({t}); replaying the {total} whole messages before");
    }
    let participant = ctx.domain_participant();
    let outlets = outlets(&mut node, &participant, &scan, &meta, |t| ros.resolve(t, &node_name))?;
    let clock = if outlets.contains_key("/clock") {
        None
    } else {
        let clock = Topic::Clock;
        let name = ros.resolve(clock.name(), &node_name);
        Some(create_publisher::<Clock>(&mut node, &participant, &name, clock.type_parts(), clock.qos(false))?)
    };
    // No ros2-client spinner: it would add a `builtin_interfaces/Time` reader to `/clock`
    // (see `super::spin`); the replaying node serves no parameters.

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("cannot install the SIGINT/SIGTERM handler")?;
    }
    eprintln!(
        "fluidrig: replaying {} ({} messages on {} topics, {:.3} s) as node {} on ROS domain {domain}, rate {}{}",
        path.display(),
        scan.total,
        outlets.len(),
        (scan.last - scan.first) as f64 * 1e-9,
        node.fully_qualified_name(),
        opts.rate,
        if opts.looping { ", looping" } else { "" }
    );
    if !wait_until(Instant::now() + Duration::from_secs_f64(opts.delay_s), &stop) {
        return Ok(());
    }
    let sent = play(&maps, &outlets, clock.as_ref(), opts, scan.first, &stop)?;
    // Reliable subscribers get the last messages before the writers go away.
    std::thread::sleep(Duration::from_millis(500));
    eprintln!("fluidrig: replay done: {sent} messages published");
    if let Some(unsent) = super::dds::unsent_summary() {
        eprintln!("fluidrig: {unsent}");
    }
    Ok(())
}

/// Publishes the messages at their recorded pace (scaled by the rate) from `--start`
/// on, over and over with `--loop`, until `stop`; returns how many were sent. `first`
/// is the recording's first log time.
fn play(
    maps: &[(PathBuf, memmap2::Mmap)],
    outlets: &BTreeMap<String, Outlet>,
    clock: Option<&Writer<Clock>>,
    opts: &ReplayOptions,
    first: u64,
    stop: &AtomicBool,
) -> anyhow::Result<u64> {
    let from = first.saturating_add((opts.start_s * 1e9).round() as u64);
    // Whether the message went out (one not sent is counted by its writer).
    let publish = |topic: &str, data: &[u8]| -> anyhow::Result<bool> {
        let Some(o) = outlets.get(topic) else { return Ok(false) };
        // Bytes 0-1: representation (CDR_LE is 00 01); the writer adds its own header.
        match data.get(..4) {
            Some([0, 1, _, _]) => Ok(o.publisher.publish(RawCdr(data[4..].to_vec()))),
            _ => Err(anyhow!("{topic}: not little-endian CDR; replay passes CDR_LE through only")),
        }
    };
    let mut sent = 0u64;
    'outer: loop {
        // Latched topics: their newest message before the start.
        if from > first {
            let mut latest: BTreeMap<String, Vec<u8>> = BTreeMap::new();
            for (_, map) in maps {
                for m in messages(map).map_while(Result::ok).take_while(|m| m.log_time < from) {
                    if outlets.get(&m.channel.topic).is_some_and(|o| o.transient_local) {
                        latest.insert(m.channel.topic.clone(), m.data.to_vec());
                    }
                }
            }
            for (topic, data) in &latest {
                sent += u64::from(publish(topic, data)?);
            }
        }
        let wall0 = Instant::now();
        let mut last_clock = None;
        for (_, map) in maps {
            for m in messages(map).map_while(Result::ok) {
                if m.log_time < from {
                    continue;
                }
                let due = wall0 + Duration::from_secs_f64((m.log_time - from) as f64 * 1e-9 / opts.rate);
                if !wait_until(due, stop) {
                    break 'outer;
                }
                if let Some(c) = clock {
                    if last_clock != Some(m.log_time) {
                        c.publish(Clock { clock: crate::msgs::cloud::Time::from_nanos(m.log_time) });
                        last_clock = Some(m.log_time);
                    }
                }
                match publish(&m.channel.topic, &m.data) {
                    Ok(went) => sent += u64::from(went),
                    Err(e) => eprintln!("fluidrig: warning: {e}"),
                }
            }
        }
        if !opts.looping {
            break;
        }
    }
    Ok(sent)
}
