//! `fluidrig reindex BAG`: makes a recording cut short (SIGKILL, power loss) whole again.
//! Such a file has every closed chunk but no summary, index or footer, which rosbags and
//! `ros2 bag` need. Its readable messages are written into a new file with the same
//! schemas, channels, QoS and log times, which then replaces it; `metadata.yaml` is
//! rewritten to count them. The half-written chunk at the end is dropped (it cannot be
//! decompressed). A complete file is left alone.

use super::bag::{BagWriter, ChunkCompression, TopicInfo};
use super::read::{channel_qos, messages, BagMetadata};
use crate::error::input_error;
use crate::msgs::topics::Qos;
use anyhow::{anyhow, Context};
use std::collections::BTreeMap;
use std::path::Path;

/// What reindexing did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reindexed {
    /// The file had its summary already.
    AlreadyComplete,
    /// Messages kept, and why reading the old file stopped.
    Rewritten { messages: u64, cut: Option<String> },
}

pub fn reindex(dir: &Path, compression: ChunkCompression) -> anyhow::Result<Reindexed> {
    if !dir.join("metadata.yaml").is_file() {
        return Err(input_error(format!("{}: no metadata.yaml; reindex works on a rosbag2 directory", dir.display())));
    }
    let meta = BagMetadata::read(dir)?;
    let [file] = &meta.files[..] else {
        return Err(input_error(format!(
            "{}: {} files; reindex handles one-file recordings (fluidrig's)",
            dir.display(),
            meta.files.len()
        )));
    };
    let bytes = std::fs::read(file).map_err(|e| input_error(format!("{}: {e}", file.display())))?;
    if matches!(mcap::Summary::read(&bytes), Ok(Some(_))) {
        return Ok(Reindexed::AlreadyComplete);
    }
    // Topics in the order their channels first appear.
    let mut topics: Vec<TopicInfo> = Vec::new();
    let mut index: BTreeMap<u16, usize> = BTreeMap::new();
    for m in messages(&bytes).map_while(Result::ok) {
        if index.contains_key(&m.channel.id) {
            continue;
        }
        let schema =
            m.channel.schema.as_ref().ok_or_else(|| anyhow!("{}: a channel without a schema", m.channel.topic))?;
        let qos = channel_qos(&m.channel).unwrap_or(Qos::DEFAULT);
        let mut t = TopicInfo::new(&m.channel.topic, &schema.name, qos);
        t.schema = Some((schema.encoding.clone(), schema.data.to_vec()));
        index.insert(m.channel.id, topics.len());
        topics.push(t);
    }
    let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.reindexing"));
    let mut custom = meta.custom_data.clone();
    let mut w = BagWriter::create_in(dir, &tmp, &name, topics, compression, custom.clone())?;
    let (mut kept, mut cut) = (0u64, None);
    for m in messages(&bytes) {
        match m {
            Ok(m) => {
                w.write(index[&m.channel.id], m.log_time, &m.data)?;
                kept += 1;
            }
            Err(e) => {
                cut = Some(e.to_string());
                break;
            }
        }
    }
    custom.insert("reindexed".into(), format!("{kept} whole messages kept by fluidrig reindex"));
    w.set_custom_data(custom);
    w.finish()?;
    std::fs::rename(&tmp, file).with_context(|| format!("replacing {}", file.display()))?;
    Ok(Reindexed::Rewritten { messages: kept, cut })
}
