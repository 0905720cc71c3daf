//! A rosbag2 directory with one MCAP file, as `ros2 bag record -s mcap` writes it:
//! `metadata.yaml` (format version 9) and `NAME_0.mcap` with profile `ros2`, one
//! `ros2msg` schema per type, CDR channels carrying `offered_qos_profiles`, and a
//! `rosbag2` metadata record.
//!
//! Chunks are closed every [`CHUNK_BYTES`] of messages or every [`CHUNK_SECONDS`] of
//! wall time, whichever comes first, and `metadata.yaml` is rewritten after each: a
//! process killed mid-recording leaves every closed chunk readable, and a metadata file
//! that counts exactly the messages in them.

use crate::msgs::topics::Qos;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Messages per chunk before it is closed (compressed and written).
pub const CHUNK_BYTES: usize = 4 << 20;
/// A chunk is closed at least this often (what a SIGKILL can lose at most).
pub const CHUNK_SECONDS: f64 = 1.0;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChunkCompression {
    Zstd,
    Lz4,
    None,
}

/// One recorded topic.
#[derive(Debug, Clone)]
pub struct TopicInfo {
    /// Fully resolved (`/fluid/particles`).
    pub(crate) name: String,
    /// `pkg/msg/Type`.
    pub(crate) ros_type: String,
    pub(crate) qos: Qos,
    /// Schema encoding and text for a type fluidrig does not know (a reindexed foreign
    /// bag); `None`: from [`super::msgdef`].
    pub(crate) schema: Option<(String, Vec<u8>)>,
}

impl TopicInfo {
    pub fn new(name: &str, ros_type: &str, qos: Qos) -> TopicInfo {
        TopicInfo { name: name.to_string(), ros_type: ros_type.to_string(), qos, schema: None }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{0}")]
    Input(String),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: MCAP: {}", with_causes(.source))]
    Mcap { path: PathBuf, source: mcap::McapError },
}

/// An error and what caused it (mcap's I/O error says only "I/O error from writing";
/// its cause says "No space left on device").
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut at = e.source();
    while let Some(c) = at {
        s += &format!(": {c}");
        at = c.source();
    }
    s
}

/// What a finished (or interrupted) recording holds.
#[derive(Debug, Clone, Default)]
pub struct BagStats {
    pub(crate) messages: u64,
    pub(crate) per_topic: Vec<u64>,
    /// Message bytes before compression.
    pub(crate) payload_bytes: u64,
    pub(crate) chunks: u64,
    pub(crate) start_ns: Option<u64>,
    pub(crate) end_ns: u64,
    /// The MCAP file's size once finished.
    pub(crate) file_bytes: u64,
}

pub struct BagWriter {
    dir: PathBuf,
    /// The file being written, and its name in metadata.yaml.
    file: PathBuf,
    file_name: String,
    mcap: mcap::Writer<BufWriter<File>>,
    topics: Vec<TopicInfo>,
    channels: Vec<u16>,
    sequence: Vec<u32>,
    custom_data: BTreeMap<String, String>,
    stats: BagStats,
    /// Messages in the open chunk and their bytes.
    open_messages: u64,
    open_bytes: usize,
    chunk_started: Instant,
}

/// The infinite duration as rosbag2 writes it (`RMW_DURATION_INFINITE`).
#[derive(Debug, Clone, Copy, Serialize)]
struct RosDuration {
    sec: i64,
    nsec: u32,
}
const INFINITE: RosDuration = RosDuration { sec: 9_223_372_036, nsec: 854_775_807 };

/// rosbag2's QoS entry (format 9).
#[derive(Debug, Serialize)]
struct QosYaml {
    history: &'static str,
    depth: usize,
    reliability: &'static str,
    durability: &'static str,
    deadline: RosDuration,
    lifespan: RosDuration,
    liveliness: &'static str,
    liveliness_lease_duration: RosDuration,
    avoid_ros_namespace_conventions: bool,
}

impl From<Qos> for QosYaml {
    fn from(q: Qos) -> QosYaml {
        QosYaml {
            history: "keep_last",
            depth: q.depth,
            reliability: if q.reliable { "reliable" } else { "best_effort" },
            durability: if q.transient_local { "transient_local" } else { "volatile" },
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: "automatic",
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}
#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}
#[derive(Serialize)]
struct TopicMetadata {
    name: String,
    #[serde(rename = "type")]
    ros_type: String,
    serialization_format: &'static str,
    offered_qos_profiles: Vec<QosYaml>,
    type_description_hash: String,
}
#[derive(Serialize)]
struct TopicCount {
    topic_metadata: TopicMetadata,
    message_count: u64,
}
#[derive(Serialize)]
struct FileInfo {
    path: String,
    starting_time: SinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}
#[derive(Serialize)]
struct BagInformation {
    version: u32,
    storage_identifier: &'static str,
    duration: Nanoseconds,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicCount>,
    compression_format: &'static str,
    compression_mode: &'static str,
    relative_file_paths: Vec<String>,
    files: Vec<FileInfo>,
    custom_data: BTreeMap<String, String>,
    ros_distro: &'static str,
}
#[derive(Serialize)]
struct MetadataFile {
    rosbag2_bagfile_information: BagInformation,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io { path: path.to_path_buf(), source }
}

/// A recording goes into a new (or empty) directory, as with `ros2 bag record -o`.
pub fn check_new_dir(dir: &Path) -> Result<(), BagError> {
    if dir.exists() {
        let empty = dir.is_dir() && std::fs::read_dir(dir).map_err(io(dir))?.next().is_none();
        if !empty {
            return Err(BagError::Input(format!(
                "--record {}: already exists; give a new directory (a recording never writes into an old one)",
                dir.display()
            )));
        }
    }
    Ok(())
}

impl BagWriter {
    /// Creates `dir` (it must not exist, or be empty) and starts the MCAP file.
    pub fn create(
        dir: &Path,
        topics: Vec<TopicInfo>,
        compression: ChunkCompression,
        custom_data: BTreeMap<String, String>,
    ) -> Result<BagWriter, BagError> {
        check_new_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let stem = dir
            .canonicalize()
            .ok()
            .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "recording".into());
        let name = format!("{stem}_0.mcap");
        BagWriter::create_in(dir, &dir.join(&name), &name, topics, compression, custom_data)
    }

    /// Writes `file` in `dir`, named `file_name` in `dir/metadata.yaml`.
    pub fn create_in(
        dir: &Path,
        file: &Path,
        file_name: &str,
        topics: Vec<TopicInfo>,
        compression: ChunkCompression,
        custom_data: BTreeMap<String, String>,
    ) -> Result<BagWriter, BagError> {
        let file = file.to_path_buf();
        let out = BufWriter::with_capacity(1 << 20, File::create(&file).map_err(io(&file))?);
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("fluidrig-{}", env!("CARGO_PKG_VERSION")))
            .compression(match compression {
                ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
                ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
                ChunkCompression::None => None,
            })
            // Chunks are closed here, by size and by time.
            .chunk_size(None);
        let mcap_err = |source| BagError::Mcap { path: file.clone(), source };
        let mut mcap = options.create(out).map_err(mcap_err)?;
        let mut channels = Vec::new();
        let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
        for t in &topics {
            let (encoding, text) = match &t.schema {
                Some(s) => s.clone(),
                None => super::msgdef::schema_text(&t.ros_type)
                    .map(|s| ("ros2msg".to_string(), s.into_bytes()))
                    .ok_or_else(|| BagError::Input(format!("no message definition for {}", t.ros_type)))?,
            };
            let schema = match schemas.get(&t.ros_type) {
                Some(&id) => id,
                None => {
                    let id = mcap.add_schema(&t.ros_type, &encoding, &text).map_err(mcap_err)?;
                    schemas.insert(t.ros_type.clone(), id);
                    id
                }
            };
            let qos = serde_yaml::to_string(&[QosYaml::from(t.qos)])
                .map_err(|e| BagError::Input(format!("QoS of {}: {e}", t.name)))?;
            let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos.trim_end().to_string())]);
            channels.push(mcap.add_channel(schema, &t.name, "cdr", &metadata).map_err(mcap_err)?);
        }
        let n = topics.len();
        let stats = BagStats { per_topic: vec![0; n], ..BagStats::default() };
        let w = BagWriter {
            dir: dir.to_path_buf(),
            file,
            file_name: file_name.to_string(),
            mcap,
            topics,
            channels,
            sequence: vec![0; n],
            custom_data,
            stats,
            open_messages: 0,
            open_bytes: 0,
            chunk_started: Instant::now(),
        };
        w.write_metadata_file()?;
        Ok(w)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Replaces `metadata.yaml`'s `custom_data` (from the next write of it on).
    pub fn set_custom_data(&mut self, custom_data: BTreeMap<String, String>) {
        self.custom_data = custom_data;
    }

    /// Adds one serialized message (CDR with its encapsulation header).
    pub fn write(&mut self, topic: usize, log_time_ns: u64, data: &[u8]) -> Result<(), BagError> {
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence[topic],
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|source| BagError::Mcap { path: self.file.clone(), source })?;
        self.sequence[topic] = self.sequence[topic].wrapping_add(1);
        let s = &mut self.stats;
        s.messages += 1;
        s.per_topic[topic] += 1;
        s.payload_bytes += data.len() as u64;
        s.start_ns = Some(s.start_ns.map_or(log_time_ns, |t| t.min(log_time_ns)));
        s.end_ns = s.end_ns.max(log_time_ns);
        if self.open_messages == 0 {
            self.chunk_started = Instant::now();
        }
        self.open_messages += 1;
        self.open_bytes += data.len();
        if self.open_bytes >= CHUNK_BYTES {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Closes the open chunk if it has waited [`CHUNK_SECONDS`].
    pub fn tick(&mut self) -> Result<(), BagError> {
        if self.open_messages > 0 && self.chunk_started.elapsed() >= Duration::from_secs_f64(CHUNK_SECONDS) {
            self.close_chunk()?;
        }
        Ok(())
    }

    /// Writes the open chunk to the file and `metadata.yaml` to match.
    pub fn close_chunk(&mut self) -> Result<(), BagError> {
        if self.open_messages == 0 {
            return Ok(());
        }
        self.mcap.flush().map_err(|source| BagError::Mcap { path: self.file.clone(), source })?;
        self.stats.chunks += 1;
        self.open_messages = 0;
        self.open_bytes = 0;
        self.write_metadata_file()
    }

    /// Ends the file (summary, index, footer) and writes the final `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagStats, BagError> {
        self.close_chunk()?;
        let yaml = serde_yaml::to_string(&self.information())
            .map_err(|e| BagError::Input(format!("rosbag2 metadata: {e}")))?;
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml)]),
        };
        let mcap_err = |source| BagError::Mcap { path: self.file.clone(), source };
        self.mcap.write_metadata(&record).map_err(mcap_err)?;
        self.mcap.finish().map_err(mcap_err)?;
        self.write_metadata_file()?;
        // The last bytes leave the buffer here, with their error (a full disk) if any.
        self.mcap.into_inner().flush().map_err(io(&self.file))?;
        self.stats.file_bytes = std::fs::metadata(&self.file).map_err(io(&self.file))?.len();
        Ok(self.stats)
    }

    /// The bag's description; `metadata.yaml` holds it under `rosbag2_bagfile_information`,
    /// the MCAP file's `rosbag2` record as it is.
    fn information(&self) -> BagInformation {
        let s = &self.stats;
        let start = s.start_ns.unwrap_or(0);
        let duration = s.end_ns.saturating_sub(start);
        let file_name = self.file_name.clone();
        BagInformation {
            version: 9,
            storage_identifier: "mcap",
            duration: Nanoseconds { nanoseconds: duration },
            starting_time: SinceEpoch { nanoseconds_since_epoch: start },
            message_count: s.messages,
            topics_with_message_count: self
                .topics
                .iter()
                .zip(&s.per_topic)
                .map(|(t, &n)| TopicCount {
                    topic_metadata: TopicMetadata {
                        name: t.name.clone(),
                        ros_type: t.ros_type.clone(),
                        serialization_format: "cdr",
                        offered_qos_profiles: vec![QosYaml::from(t.qos)],
                        type_description_hash: super::msgdef::type_hash(&t.ros_type).unwrap_or_default(),
                    },
                    message_count: n,
                })
                .collect(),
            // Chunk compression is MCAP's own; rosbag2's file/message compression is off.
            compression_format: "",
            compression_mode: "",
            relative_file_paths: vec![file_name.clone()],
            files: vec![FileInfo {
                path: file_name,
                starting_time: SinceEpoch { nanoseconds_since_epoch: start },
                duration: Nanoseconds { nanoseconds: duration },
                message_count: s.messages,
            }],
            custom_data: self.custom_data.clone(),
            ros_distro: "kilted",
        }
    }

    /// `metadata.yaml`, replaced atomically (a reader never sees half a file).
    fn write_metadata_file(&self) -> Result<(), BagError> {
        let text = serde_yaml::to_string(&MetadataFile { rosbag2_bagfile_information: self.information() })
            .map_err(|e| BagError::Input(format!("metadata.yaml: {e}")))?;
        let tmp = self.dir.join(".metadata.yaml.tmp");
        let path = self.dir.join("metadata.yaml");
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))
    }
}
