//! Recording and playback (issue 7): rosbag2 directories with one MCAP file, written
//! from frames on a thread of their own, and read back for `fluidrig replay`.
//!
//! The recorder takes the snapshots the physics produces (the node's or `simulate`'s),
//! turns them into the node's messages ([`crate::msgs::topics::FrameMessages`]) on its
//! own thread, and
//! serialises them with the node's CDR serializer: a bag holds the bytes the node
//! publishes. Log times are simulated time; when the node's time is reset, later frames
//! are logged after the earlier ones (the bag's timeline never runs backwards, the
//! messages keep the stamps they were published with).

pub mod bag;
pub mod msgdef;
pub mod read;
pub mod reindex;

use crate::msgs::cloud::{CloudLayout, Time};
use crate::msgs::topics::{FrameMessages, Topic};
use bag::{BagError, BagStats, BagWriter, ChunkCompression, TopicInfo};
use fluidrig_sim::snapshot::Snapshot;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Frames waiting for the writer before the physics waits for it.
const QUEUE: usize = 8;

/// What to record and how.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    pub(crate) dir: PathBuf,
    pub(crate) compression: ChunkCompression,
    /// Each topic's resolved name (namespace and remaps applied), in [`Topic::ALL`] order.
    pub(crate) names: Vec<String>,
    pub(crate) cloud_best_effort: bool,
    /// Written to `metadata.yaml`'s `custom_data`.
    pub(crate) custom_data: BTreeMap<String, String>,
    /// `/clock` comes from [`Recorder::tick`] (the node's ticks, as it publishes them),
    /// not one per frame.
    pub(crate) clock_ticks: bool,
}

impl RecordOptions {
    /// The node's topics under their default names.
    pub fn new(dir: &Path, compression: ChunkCompression) -> RecordOptions {
        RecordOptions {
            dir: dir.to_path_buf(),
            compression,
            names: Topic::ALL
                .iter()
                .map(|t| if t.name().starts_with('/') { t.name().to_string() } else { format!("/{}", t.name()) })
                .collect(),
            cloud_best_effort: false,
            custom_data: BTreeMap::new(),
            clock_ticks: false,
        }
    }
}

/// A finished recording.
#[derive(Debug, Clone)]
pub struct Summary {
    pub(crate) dir: PathBuf,
    pub frames: u64,
    pub(crate) stats: BagStats,
    /// Wall time the physics spent waiting for the writer (queue full).
    pub(crate) physics_waited_s: f64,
    /// Frames not recorded because the writer stayed stalled past the recorder's
    /// patience (the node's; `simulate` waits as long as it takes).
    pub dropped_frames: u64,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let per_frame = if self.frames > 0 { self.stats.file_bytes as f64 / self.frames as f64 } else { 0.0 };
        write!(
            f,
            "recorded {} frames ({} messages, {:.1} s of simulated time) to {}: {:.2} MB on disk \
             ({:.0} bytes per frame, {:.2} MB before compression), {} chunks; the physics waited {:.2} s for the writer",
            self.frames,
            self.stats.messages,
            (self.stats.end_ns.saturating_sub(self.stats.start_ns.unwrap_or(0))) as f64 * 1e-9,
            self.dir.display(),
            self.stats.file_bytes as f64 / 1e6,
            per_frame,
            self.stats.payload_bytes as f64 / 1e6,
            self.stats.chunks,
            self.physics_waited_s
        )?;
        if self.dropped_frames > 0 {
            write!(f, "; {} frames dropped while the writer was stalled", self.dropped_frames)?;
        }
        Ok(())
    }
}

/// What to write next: the `/clock` ticks since the last frame, then the frame (the
/// state, how its clouds are packed, the frame id being the world frame, and whether
/// `/tf_static` is due), if any.
struct Entry {
    ticks: Vec<f64>,
    frame: Option<(Arc<Snapshot>, CloudLayout, bool)>,
}

/// The writer thread and the queue to it.
pub struct Recorder {
    tx: Option<SyncSender<Entry>>,
    thread: Option<JoinHandle<Result<(u64, BagStats), BagError>>>,
    dir: PathBuf,
    waited: std::cell::Cell<Duration>,
    /// How long one frame may wait for a full queue before it is dropped (`None`: as
    /// long as it takes).
    patience: Option<Duration>,
    dropped: std::cell::Cell<u64>,
    /// `/clock` ticks waiting for the next frame.
    ticks: std::cell::RefCell<Vec<f64>>,
}

impl Recorder {
    /// Creates the bag (errors such as an existing directory come back here, before any
    /// simulation) and starts the writer thread.
    pub fn start(opts: RecordOptions) -> Result<Recorder, BagError> {
        let topics = Topic::ALL
            .iter()
            .zip(&opts.names)
            .map(|(t, name)| TopicInfo::new(name, &t.ros_type(), t.qos(opts.cloud_best_effort)))
            .collect();
        let mut custom = opts.custom_data.clone();
        custom.insert("recorded_by".into(), format!("fluidrig {}", env!("CARGO_PKG_VERSION")));
        custom.insert("log_time".into(), "simulated time".into());
        let writer = BagWriter::create(&opts.dir, topics, opts.compression, custom)?;
        let clock_ticks = opts.clock_ticks;
        let (tx, rx) = std::sync::mpsc::sync_channel::<Entry>(QUEUE);
        let thread = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || write_frames(writer, rx, clock_ticks))
            .map_err(|e| BagError::Io { path: opts.dir.clone(), source: e })?;
        Ok(Recorder {
            tx: Some(tx),
            thread: Some(thread),
            dir: opts.dir,
            waited: Default::default(),
            patience: None,
            dropped: Default::default(),
            ticks: Default::default(),
        })
    }

    /// A frame that finds the queue full waits at most `d`, then is dropped and counted
    /// (the node: a stalled disk must not stall the simulation and its services).
    pub fn with_patience(mut self, d: Duration) -> Recorder {
        self.patience = Some(d);
        self
    }

    /// Queues the snapshot (shared, not copied) with the layout of its clouds and
    /// whether the set of bodies changed; waits only when the writer is [`QUEUE`] frames
    /// behind (at most the patience, then the frame is dropped and counted). False when
    /// the writer has stopped (its error comes from [`Recorder::finish`]).
    pub fn record(&self, snapshot: &Arc<Snapshot>, layout: &CloudLayout, bodies_changed: bool) -> bool {
        let Some(tx) = &self.tx else { return false };
        let ticks = std::mem::take(&mut *self.ticks.borrow_mut());
        let entry = Entry { ticks, frame: Some((snapshot.clone(), layout.clone(), bodies_changed)) };
        match tx.try_send(entry) {
            Ok(()) => true,
            Err(TrySendError::Full(f)) => {
                let t0 = Instant::now();
                let ok = match self.patience {
                    None => tx.send(f).is_ok(),
                    Some(p) => {
                        let mut f = f;
                        loop {
                            std::thread::sleep(Duration::from_millis(2));
                            match tx.try_send(f) {
                                Ok(()) => break true,
                                Err(TrySendError::Disconnected(_)) => break false,
                                Err(TrySendError::Full(back)) if t0.elapsed() >= p => {
                                    drop(back);
                                    let n = self.dropped.get() + 1;
                                    self.dropped.set(n);
                                    if n.is_power_of_two() {
                                        crate::warn!(
                                            "recording: the writer has been stalled for {:.1} s; \
                                             {n} frames dropped so far",
                                            p.as_secs_f64()
                                        );
                                    }
                                    break true;
                                }
                                Err(TrySendError::Full(back)) => f = back,
                            }
                        }
                    }
                };
                self.waited.set(self.waited.get() + t0.elapsed());
                ok
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }

    /// A `/clock` tick at simulated time `t` (with [`RecordOptions`]' `clock_ticks`):
    /// written before the next frame.
    pub fn tick(&self, t: f64) {
        self.ticks.borrow_mut().push(t);
    }

    /// Writes what is queued, closes the bag and says what it holds.
    pub fn finish(mut self) -> Result<Summary, BagError> {
        let ticks = std::mem::take(&mut *self.ticks.borrow_mut());
        if let (false, Some(tx)) = (ticks.is_empty(), &self.tx) {
            let _ = tx.send(Entry { ticks, frame: None });
        }
        self.tx = None;
        let (frames, stats) = match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r?,
            _ => return Err(BagError::Input("the recorder thread panicked".into())),
        };
        Ok(Summary {
            dir: self.dir.clone(),
            frames,
            stats,
            physics_waited_s: self.waited.get().as_secs_f64(),
            dropped_frames: self.dropped.get(),
        })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Dropped without finish (an error path): still close the bag properly.
        self.tx = None;
        if let Some(t) = self.thread.take() {
            if let Ok(Err(e)) = t.join() {
                crate::error!("recording {}: {e}", self.dir.display());
            }
        }
    }
}

/// The writer thread: frames to messages to the bag, chunks closed by size and time.
fn write_frames(mut w: BagWriter, rx: Receiver<Entry>, clock_ticks: bool) -> Result<(u64, BagStats), BagError> {
    let index = |t: Topic| Topic::ALL.iter().position(|&a| a == t).unwrap_or(0);
    let (mut frames, mut offset, mut last) = (0u64, 0u64, 0u64);
    let result = loop {
        match rx.recv_timeout(Duration::from_secs_f64(bag::CHUNK_SECONDS / 4.0)) {
            Ok(Entry { ticks, frame }) => {
                // The published stamp's nanoseconds (its rounding) on the log's timeline.
                let mut log_of = |t: f64| {
                    let stamp = Time::from_secs(t).nanos();
                    if stamp + offset < last {
                        // Time was reset: continue the timeline where it was.
                        offset = last - stamp;
                    }
                    last = stamp + offset;
                    last
                };
                let mut written = Ok(());
                for t in ticks {
                    let log = log_of(t);
                    written = written.and_then(|()| {
                        let bytes = crate::msgs::topics::cdr(&crate::msgs::Clock { clock: Time::from_secs(t) })
                            .map_err(BagError::Input)?;
                        w.write(index(Topic::Clock), log, &bytes)
                    });
                }
                if let Some((snapshot, layout, bodies_changed)) = &frame {
                    let log = log_of(snapshot.t);
                    let messages = FrameMessages::of(snapshot, Some(layout), &layout.frame_id, *bodies_changed)
                        .serialized()
                        .map_err(BagError::Input);
                    written = written.and_then(|()| messages).and_then(|m| {
                        m.iter()
                            .filter(|(t, _)| !(clock_ticks && *t == Topic::Clock))
                            .try_for_each(|(t, bytes)| w.write(index(*t), log, bytes))
                    });
                    frames += 1;
                }
                if let Err(e) = written.and_then(|()| w.tick()) {
                    break Err(e);
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = w.tick() {
                    break Err(e);
                }
            }
            Err(RecvTimeoutError::Disconnected) => break Ok(()),
        }
    };
    match result {
        Ok(()) => Ok((frames, w.finish()?)),
        Err(e) => {
            // What was written stays readable up to its last closed chunk (the caller
            // says what happened, once).
            let _ = w.finish();
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 22: with patience (the node's), a writer that stalls costs the physics at
    /// most the patience per frame, and the frames it could not take are counted, not
    /// queued without bound.
    #[test]
    fn a_stalled_writer_drops_frames_after_the_patience() {
        let scene_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scenes/ros_test_tank.yaml");
        let scene = fluidrig_sim::scene::Scene::load(&scene_file).expect("scene");
        let sim = fluidrig_sim::sim::Simulation::new(&scene).expect("builds");
        let snapshot = Arc::new(Snapshot::capture(&sim, None));
        let layout = crate::params::Config::defaults(scene_file).layout();
        // A writer that never reads: its receiver is held, never drained.
        let (tx, _stalled) = std::sync::mpsc::sync_channel::<Entry>(QUEUE);
        let patience = Duration::from_millis(30);
        let r = Recorder {
            tx: Some(tx),
            thread: None,
            dir: PathBuf::from("stalled"),
            waited: Default::default(),
            patience: Some(patience),
            dropped: Default::default(),
            ticks: Default::default(),
        };
        let t0 = Instant::now();
        for _ in 0..QUEUE + 5 {
            assert!(r.record(&snapshot, &layout, false), "a stalled writer is not a stopped one");
        }
        let took = t0.elapsed();
        assert_eq!(r.dropped.get(), 5, "the frames past the queue are dropped and counted");
        // Each dropped frame waited its patience and not much more (5 x 30 ms; the
        // bound leaves room for a busy machine's scheduling).
        assert!(took >= 5 * patience && took < Duration::from_secs(5), "{took:?}");
    }
}
