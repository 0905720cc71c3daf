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

use crate::ros::args::RosArgs;
use crate::ros::msgs::Clock;
use crate::ros::node::create_publisher;
use crate::ros::topics::{Qos, Topic};
use anyhow::{anyhow, Context as _};
use ros2_client::{NodeName, NodeOptions, Publisher};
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

/// A recorded topic as `metadata.yaml` describes it.
#[derive(Debug, Clone)]
pub struct BagTopic {
    pub name: String,
    pub ros_type: String,
    pub qos: Option<Qos>,
    pub count: u64,
}

/// `metadata.yaml`'s files and topics (format 8's QoS string or 9's list).
#[derive(Debug, Clone)]
pub struct BagMetadata {
    pub files: Vec<PathBuf>,
    pub topics: Vec<BagTopic>,
    pub custom_data: BTreeMap<String, String>,
}

/// The first offered QoS of a topic: metadata.yaml's list (format 9) or YAML text
/// (format 8, and MCAP channel metadata).
pub fn qos_of(v: &serde_yaml::Value) -> Option<Qos> {
    let first = match v {
        serde_yaml::Value::String(s) => serde_yaml::from_str::<serde_yaml::Value>(s).ok()?.get(0)?.clone(),
        other => other.get(0)?.clone(),
    };
    let text = |k: &str| first.get(k).and_then(|x| x.as_str()).map(str::to_string);
    Some(Qos {
        reliable: text("reliability").as_deref() != Some("best_effort"),
        transient_local: text("durability").as_deref() == Some("transient_local"),
        depth: first.get("depth").and_then(|d| d.as_u64()).filter(|&d| d > 0).unwrap_or(10) as usize,
    })
}

/// The offered QoS an MCAP channel's metadata records (rosbag2 puts it there too).
pub fn channel_qos(channel: &mcap::Channel) -> Option<Qos> {
    channel.metadata.get("offered_qos_profiles").and_then(|q| qos_of(&serde_yaml::Value::String(q.clone())))
}

impl BagMetadata {
    /// Reads `DIR/metadata.yaml`; a lone `.mcap` file stands for itself.
    pub fn read(path: &Path) -> anyhow::Result<BagMetadata> {
        if path.is_file() {
            return Ok(BagMetadata {
                files: vec![path.to_path_buf()],
                topics: Vec::new(),
                custom_data: BTreeMap::new(),
            });
        }
        let meta = path.join("metadata.yaml");
        let text = std::fs::read_to_string(&meta).map_err(|e| {
            crate::cli::input_error(format!("{}: {e} (is {} a rosbag2 directory?)", meta.display(), path.display()))
        })?;
        let v: serde_yaml::Value = serde_yaml::from_str(&text)
            .map_err(|e| crate::cli::input_error(format!("{}: not YAML: {e}", meta.display())))?;
        let info = v
            .get("rosbag2_bagfile_information")
            .ok_or_else(|| crate::cli::input_error(format!("{}: no rosbag2_bagfile_information", meta.display())))?;
        let storage = info.get("storage_identifier").and_then(|s| s.as_str()).unwrap_or("");
        if storage != "mcap" {
            return Err(crate::cli::input_error(format!(
                "{}: storage `{storage}`; replay reads MCAP bags (convert with `ros2 bag convert`)",
                meta.display()
            )));
        }
        let files: Vec<PathBuf> = info
            .get("relative_file_paths")
            .and_then(|f| f.as_sequence())
            .map(|s| s.iter().filter_map(|p| p.as_str()).map(|p| path.join(p)).collect())
            .unwrap_or_default();
        if files.is_empty() {
            return Err(crate::cli::input_error(format!("{}: lists no files", meta.display())));
        }
        let mut topics = Vec::new();
        for t in info.get("topics_with_message_count").and_then(|t| t.as_sequence()).into_iter().flatten() {
            let m = t.get("topic_metadata");
            let s = |k: &str| m.and_then(|m| m.get(k)).and_then(|x| x.as_str()).unwrap_or("").to_string();
            topics.push(BagTopic {
                name: s("name"),
                ros_type: s("type"),
                qos: m.and_then(|m| m.get("offered_qos_profiles")).and_then(qos_of),
                count: t.get("message_count").and_then(|c| c.as_u64()).unwrap_or(0),
            });
        }
        let custom_data = info
            .get("custom_data")
            .and_then(|c| c.as_mapping())
            .map(|m| m.iter().filter_map(|(k, v)| Some((k.as_str()?.to_string(), v.as_str()?.to_string()))).collect())
            .unwrap_or_default();
        Ok(BagMetadata { files, topics, custom_data })
    }
}

/// Options of `fluidrig replay`.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub rate: f64,
    pub looping: bool,
    pub start_s: f64,
    pub delay_s: f64,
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
    publisher: Publisher<RawCdr>,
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

/// Plays the bag until it ends (or forever with `--loop`), SIGINT or SIGTERM.
pub fn replay(path: &Path, opts: &ReplayOptions, ros_args: &[String]) -> anyhow::Result<()> {
    let meta = BagMetadata::read(path)?;
    let mut maps = Vec::new();
    for f in &meta.files {
        let file = std::fs::File::open(f).map_err(|e| crate::cli::input_error(format!("{}: {e}", f.display())))?;
        // SAFETY: the file is only read; a recording still being written only grows.
        let map = unsafe { memmap2::Mmap::map(&file) }.with_context(|| format!("mapping {}", f.display()))?;
        maps.push((f.clone(), map));
    }
    let ros = RosArgs::parse(ros_args, NODE_NAME).map_err(|e| crate::cli::input_error(e.to_string()))?;
    let node_name = ros.node_name.clone().unwrap_or_else(|| NODE_NAME.to_string());
    let namespace = ros.namespace.clone().unwrap_or_else(|| "/".to_string());
    let (ctx, domain) = crate::ros::node::ros_context()?;
    let mut node = ctx
        .new_node(
            NodeName::new(&namespace, &node_name).map_err(|e| crate::cli::input_error(format!("node name: {e:?}")))?,
            NodeOptions::new().enable_rosout(true),
        )
        .map_err(|e| anyhow!("cannot create the node: {e:?}"))?;

    // The first pass over the file finds its time range and channels.
    let mut channels: BTreeMap<(usize, u16), ChannelInfo> = BTreeMap::new();
    let (mut first, mut last, mut total) = (u64::MAX, 0u64, 0u64);
    let mut truncated = None;
    for (k, (f, map)) in maps.iter().enumerate() {
        for m in messages(map) {
            match m {
                Ok(m) => {
                    first = first.min(m.log_time);
                    last = last.max(m.log_time);
                    total += 1;
                    let ty = m.channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default();
                    let qos = channel_qos(&m.channel);
                    channels.entry((k, m.channel.id)).or_insert(ChannelInfo {
                        topic: m.channel.topic.clone(),
                        ros_type: ty,
                        encoding: m.channel.message_encoding.clone(),
                        qos,
                    });
                }
                Err(e) => {
                    truncated = Some(format!("{}: {e}", f.display()));
                    break;
                }
            }
        }
    }
    if total == 0 {
        return Err(crate::cli::input_error(format!("{}: no messages to replay", path.display())));
    }
    if let Some(t) = &truncated {
        eprintln!("fluidrig: warning: the recording ends early ({t}); replaying the {total} whole messages before");
    }

    let mut outlets: BTreeMap<String, Outlet> = BTreeMap::new();
    for ChannelInfo { topic, ros_type: ty, encoding, qos: channel_qos } in channels.values() {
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
        let publisher = create_publisher(&mut node, &ros.resolve(topic, &node_name), (pkg, name), qos)?;
        outlets.insert(topic.clone(), Outlet { publisher, transient_local: qos.transient_local });
    }
    let clock = if outlets.contains_key("/clock") {
        None
    } else {
        let clock = Topic::Clock;
        let name = ros.resolve(clock.name(), &node_name);
        Some(create_publisher::<Clock>(&mut node, &name, clock.type_parts(), clock.qos(false))?)
    };
    let spinner = node.spinner().map_err(|e| anyhow!("cannot start the node's spinner: {e:?}"))?;
    std::thread::Builder::new()
        .name("spinner".into())
        .spawn(move || futures::executor::block_on(spinner.spin()))
        .context("cannot start the spinner thread")?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("cannot install the SIGINT/SIGTERM handler")?;
    }
    let from = first.saturating_add((opts.start_s * 1e9).round() as u64);
    eprintln!(
        "fluidrig: replaying {} ({} messages on {} topics, {:.3} s) as node {} on ROS domain {domain}, rate {}{}",
        path.display(),
        total,
        outlets.len(),
        (last - first) as f64 * 1e-9,
        node.fully_qualified_name(),
        opts.rate,
        if opts.looping { ", looping" } else { "" }
    );
    if !wait_until(Instant::now() + Duration::from_secs_f64(opts.delay_s), &stop) {
        return Ok(());
    }
    let publish = |topic: &str, data: &[u8]| -> anyhow::Result<()> {
        let Some(o) = outlets.get(topic) else { return Ok(()) };
        // Bytes 0-1: representation (CDR_LE is 00 01); the writer adds its own header.
        match data.get(..4) {
            Some([0, 1, _, _]) => {
                o.publisher.publish(RawCdr(data[4..].to_vec())).map_err(|e| anyhow!("{topic}: {e:?}"))
            }
            _ => Err(anyhow!("{topic}: not little-endian CDR; replay passes CDR_LE through only")),
        }
    };
    let mut sent = 0u64;
    'outer: loop {
        // Latched topics: their newest message before the start.
        if from > first {
            let mut latest: BTreeMap<String, Vec<u8>> = BTreeMap::new();
            for (_, map) in &maps {
                for m in messages(map).map_while(Result::ok).take_while(|m| m.log_time < from) {
                    if outlets.get(&m.channel.topic).is_some_and(|o| o.transient_local) {
                        latest.insert(m.channel.topic.clone(), m.data.to_vec());
                    }
                }
            }
            for (topic, data) in &latest {
                publish(topic, data)?;
                sent += 1;
            }
        }
        let wall0 = Instant::now();
        let mut last_clock = None;
        for (_, map) in &maps {
            for m in messages(map).map_while(Result::ok) {
                if m.log_time < from {
                    continue;
                }
                let due = wall0 + Duration::from_secs_f64((m.log_time - from) as f64 * 1e-9 / opts.rate);
                if !wait_until(due, &stop) {
                    break 'outer;
                }
                if let Some(c) = &clock {
                    if last_clock != Some(m.log_time) {
                        let _ = c.publish(Clock { clock: crate::ros::cloud::Time::from_nanos(m.log_time) });
                        last_clock = Some(m.log_time);
                    }
                }
                if let Err(e) = publish(&m.channel.topic, &m.data) {
                    eprintln!("fluidrig: warning: {e}");
                }
                sent += 1;
            }
        }
        if !opts.looping {
            break;
        }
    }
    // Reliable subscribers get the last messages before the writers go away.
    std::thread::sleep(Duration::from_millis(500));
    eprintln!("fluidrig: replay done: {sent} messages published");
    Ok(())
}

/// A message read back from a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedMessage {
    pub topic: String,
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Every message of one MCAP file in file order, and why reading stopped early (a file
/// cut short: its last chunk was never finished).
pub fn read_messages(file: &Path) -> anyhow::Result<(Vec<RecordedMessage>, Option<String>)> {
    let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
    let mut out = Vec::new();
    for m in messages(&bytes) {
        match m {
            Ok(m) => out.push(RecordedMessage {
                topic: m.channel.topic.clone(),
                log_time: m.log_time,
                data: m.data.to_vec(),
            }),
            Err(e) => return Ok((out, Some(e.to_string()))),
        }
    }
    Ok((out, None))
}

/// The messages of a (possibly cut short) MCAP file, in file order.
pub fn messages(map: &[u8]) -> impl Iterator<Item = mcap::McapResult<mcap::Message<'static>>> + '_ {
    let stream = mcap::MessageStream::new_with_options(map, mcap::read::Options::IgnoreEndMagic.into());
    let (ok, err) = match stream {
        Ok(s) => (Some(s), None),
        Err(e) => (None, Some(Err(e))),
    };
    ok.into_iter().flatten().chain(err)
}
