//! Reading rosbag2 MCAP recordings back: `metadata.yaml`, the offered QoS of each
//! topic, and the messages of a file, also of one cut short (up to its last whole chunk).
//! `replay` and `reindex` read through here.

use crate::error::input_error;
use crate::msgs::topics::Qos;
use anyhow::Context as _;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A recorded topic as `metadata.yaml` describes it.
#[derive(Debug, Clone)]
pub struct BagTopic {
    pub(crate) name: String,
    pub ros_type: String,
    pub(crate) qos: Option<Qos>,
    pub count: u64,
}

/// `metadata.yaml`'s files and topics (format 8's QoS string or 9's list).
#[derive(Debug, Clone)]
pub struct BagMetadata {
    pub(crate) files: Vec<PathBuf>,
    pub(crate) topics: Vec<BagTopic>,
    pub(crate) custom_data: BTreeMap<String, String>,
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
            input_error(format!("{}: {e} (is {} a rosbag2 directory?)", meta.display(), path.display()))
        })?;
        let v: serde_yaml::Value =
            serde_yaml::from_str(&text).map_err(|e| input_error(format!("{}: not YAML: {e}", meta.display())))?;
        let info = v
            .get("rosbag2_bagfile_information")
            .ok_or_else(|| input_error(format!("{}: no rosbag2_bagfile_information", meta.display())))?;
        let storage = info.get("storage_identifier").and_then(|s| s.as_str()).unwrap_or("");
        if storage != "mcap" {
            return Err(input_error(format!(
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
            return Err(input_error(format!("{}: lists no files", meta.display())));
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
