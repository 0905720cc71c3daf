//! The physics thread of the node: it owns the [`Simulation`], steps it (paced to the
//! wall clock by `real_time_factor`), answers the commands the ROS side sends between steps ([`command`]),
//! and hands frames (an `Arc<Snapshot>` each) to the ROS side and the recorder, which
//! make their messages from them on their own threads. Nothing here waits on ROS: a
//! frame the ROS thread has not taken yet is dropped (and counted), never queued
//! without bound.

pub mod answers;
pub mod command;

use crate::msgs::cloud::CloudLayout;
use crate::params::Config;
use command::Command;
use fluidrig_sim::assets::FileRoots;
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::{SimError, Simulation};
use fluidrig_sim::snapshot::Snapshot;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Play, pause or stop (`simulation_interfaces/SimulationState` numbering).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    Stopped,
    Playing,
    Paused,
}

impl RunState {
    /// The state's word in messages.
    pub fn word(self) -> &'static str {
        match self {
            RunState::Stopped => "stopped",
            RunState::Playing => "playing",
            RunState::Paused => "paused",
        }
    }

    /// `simulation_interfaces/SimulationState` number.
    pub fn code(self) -> u8 {
        match self {
            RunState::Stopped => 0,
            RunState::Playing => 1,
            RunState::Paused => 2,
        }
    }
}

/// What the ROS side publishes at one instant.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The state; its fluid only when the cloud has subscribers or a recorder runs.
    pub(crate) snapshot: Arc<Snapshot>,
    /// The set of bodies or a static body's pose changed since the last frame the ROS
    /// side took (`/tf_static` is sent again).
    pub(crate) bodies_changed: bool,
    /// How its clouds are packed, with the world frame: the node's parameters when the
    /// snapshot was taken.
    pub(crate) layout: CloudLayout,
}

/// Probe samples for the ROS side: the probe, the time, the value.
pub type ProbeBatch = Vec<(fluidrig_sim::scene::Probe, f64, fluidrig_sim::probes::SampleValue)>;

/// The first time on the grid k / rate after `t` (a frame time reached within rounding,
/// t summing many steps, counts as passed).
pub fn next_frame_time(t: f64, rate: f64) -> f64 {
    let period = 1.0 / rate;
    ((t / period + 1e-6).floor() + 1.0) * period
}

/// Whether a frame due at `next` is due at time `t`.
pub fn frame_due(t: f64, next: f64, rate: f64) -> bool {
    t >= next - 1e-6 / rate
}

/// If `period` of wall time has passed since the window (its start's wall clock and
/// simulated time) began, the simulated and wall seconds over it, and the window starts
/// again now, at simulated time `t`.
fn window_passed(window: &mut (Instant, f64), t: f64, period: Duration) -> Option<(f64, f64)> {
    let wall = window.0.elapsed();
    if wall < period {
        return None;
    }
    let sim = t - window.1;
    *window = (Instant::now(), t);
    Some((sim, wall.as_secs_f64()))
}

/// How often `fluidrig run` logs its real-time factor while playing.
pub const RTF_LOG_PERIOD: Duration = Duration::from_secs(5);
/// How often it offers it on the `real_time_factor` topic.
pub const RTF_TOPIC_PERIOD: Duration = Duration::from_secs(1);

/// The physics thread's state.
pub struct Physics {
    pub(crate) sim: Simulation,
    /// The scene as loaded (resets rebuild from it).
    pub(crate) scene: Scene,
    pub(crate) state: RunState,
    /// The node's parameters (publish rate, pacing, cloud layout).
    pub(crate) config: Config,
    /// The last run error (a blow-up pauses the run).
    pub(crate) last_error: Option<String>,
    pub(crate) quit: bool,
    next_frame: f64,
    bodies_changed: bool,
    /// Wall clock and simulated time when pacing last restarted.
    pace_origin: (Instant, f64),
    /// Wall clock and simulated time at the start of the real-time factor's window
    /// (restarted with the pacing; see [`Physics::log_real_time_factor`]).
    rtf_window: (Instant, f64),
    /// The same for the `real_time_factor` topic ([`RTF_TOPIC_PERIOD`]).
    rtf_topic_window: (Instant, f64),
    /// Where the real-time factor goes for the topic (a value the ROS side has not
    /// taken is dropped).
    pub(crate) rtf: Option<async_channel::Sender<f64>>,
    frames: async_channel::Sender<Frame>,
    /// Set by the ROS side when the cloud has subscribers.
    pub(crate) want_cloud: Arc<AtomicBool>,
    /// Frames dropped because the ROS side was still busy with earlier ones.
    pub(crate) dropped: Arc<AtomicU64>,
    /// Frames offered to the ROS side.
    pub(crate) offered: Arc<AtomicU64>,
    /// For the throughput benchmark: while not playing, offer the current frame again
    /// this many times per wall second.
    pub(crate) republish_hz: Option<f64>,
    /// Where the simulated time goes for `/clock`: every 1 / `clock_rate` simulated
    /// seconds (every step when steps are longer) and at every frame, never twice the
    /// same time in a row (none while paused). Ticks the ROS side has not taken are
    /// dropped, never queued without bound.
    pub(crate) clock: Option<async_channel::Sender<f64>>,
    /// Where the probes' samples go (the ROS side publishes them). The physics thread
    /// keeps none: a long run must not grow with its samples. Batches the ROS side has
    /// not taken are dropped and counted.
    pub(crate) probe_samples: Option<async_channel::Sender<ProbeBatch>>,
    pub(crate) probe_batches_dropped: Arc<AtomicU64>,
    /// The next `/clock` tick and the last time sent.
    next_clock: f64,
    last_clock: Option<f64>,
    /// Where frames are recorded (`run --record`).
    pub(crate) recorder: Option<crate::record::Recorder>,
    /// Why the recording stopped (a full disk), if it did: logged once, and said by
    /// `get_simulation_state` from then on.
    pub(crate) recording_error: Option<String>,
    /// The `step_simulation` request being worked through, if any.
    pub(crate) stepping: Option<Stepping>,
    /// Where spawned URDFs may read files (the scene's package paths, AMENT_PREFIX_PATH,
    /// the `spawn_roots` parameter).
    pub(crate) roots: FileRoots,
}

/// A `step_simulation` request in progress: steps taken of those asked for, and where
/// the answer goes.
pub struct Stepping {
    pub(crate) done: u64,
    pub(crate) of: u64,
    pub(crate) reply: command::Reply<Result<(), command::StepError>>,
}

impl Physics {
    pub fn new(
        sim: Simulation,
        scene: Scene,
        state: RunState,
        config: Config,
        frames: async_channel::Sender<Frame>,
        want_cloud: Arc<AtomicBool>,
    ) -> Physics {
        let t = sim.t;
        let roots = FileRoots::for_scene(&scene, &config.spawn_roots);
        Physics {
            roots,
            sim,
            scene,
            state,
            config,
            last_error: None,
            quit: false,
            next_frame: t,
            bodies_changed: true,
            pace_origin: (Instant::now(), t),
            rtf_window: (Instant::now(), t),
            rtf_topic_window: (Instant::now(), t),
            rtf: None,
            frames,
            want_cloud,
            dropped: Arc::new(AtomicU64::new(0)),
            offered: Arc::new(AtomicU64::new(0)),
            republish_hz: None,
            clock: None,
            probe_samples: None,
            probe_batches_dropped: Arc::new(AtomicU64::new(0)),
            next_clock: t,
            last_clock: None,
            recorder: None,
            recording_error: None,
            stepping: None,
        }
    }

    /// Switches play, pause and stop; pacing restarts from now, and a frame shows the
    /// time it happened at (a paused clock reads the time of the pause).
    pub fn set_state(&mut self, s: RunState) {
        self.state = s;
        self.restart_pacing();
        self.publish();
    }

    pub fn restart_pacing(&mut self) {
        self.pace_origin = (Instant::now(), self.sim.t);
        self.rtf_window = self.pace_origin;
        self.rtf_topic_window = self.pace_origin;
    }

    /// Every [`RTF_TOPIC_PERIOD`] of wall time spent playing, offers the real-time
    /// factor reached over it (simulated over wall seconds; at most the pacing target
    /// `real_time_factor` when that is set, 0 runs unpaced) to the topic; every
    /// [`RTF_LOG_PERIOD`], logs it.
    fn log_real_time_factor(&mut self) {
        let t = self.sim.t;
        if let Some((sim, wall)) = window_passed(&mut self.rtf_topic_window, t, RTF_TOPIC_PERIOD) {
            if let Some(tx) = &self.rtf {
                let _ = tx.try_send(sim / wall);
            }
        }
        let Some((sim, wall)) = window_passed(&mut self.rtf_window, t, RTF_LOG_PERIOD) else { return };
        let target = match self.config.real_time_factor {
            r if r > 0.0 => format!("paced to {r}"),
            _ => "unpaced".to_string(),
        };
        crate::info!(
            "real-time factor {:.2} ({target}): {sim:.2} s simulated in {wall:.1} s, t = {t:.2} s",
            sim / wall
        );
    }

    /// The next frame is due now (after a reset of time or a new publish rate).
    pub fn rewind_frames(&mut self) {
        self.next_frame = self.sim.t;
    }

    /// The next frame on the grid k / publish_rate after now (a new rate).
    pub fn regrid_frames(&mut self) {
        self.next_frame = next_frame_time(self.sim.t, self.config.publish_rate);
    }

    /// Marks the bodies as changed (spawn, delete, reset, a body placed).
    pub fn bodies_changed(&mut self) {
        self.bodies_changed = true;
    }

    /// Replaces the simulation (a reset or a new scene) and publishes its first frame.
    pub fn replace(&mut self, sim: Simulation) {
        self.sim = sim;
        self.next_frame = self.sim.t;
        self.bodies_changed = true;
        self.restart_pacing();
        self.publish();
    }

    /// Sends the simulated time to `/clock` when a tick is due (or `now`, for a
    /// frame), unless that time was the last one sent.
    fn tick_clock(&mut self, now: bool) {
        let t = self.sim.t;
        let Some(clock) = &self.clock else { return };
        if !(now || frame_due(t, self.next_clock, self.config.clock_rate)) || self.last_clock == Some(t) {
            return;
        }
        if let Err(async_channel::TrySendError::Closed(_)) = clock.try_send(t) {
            self.quit = true;
        }
        if let Some(r) = &self.recorder {
            r.tick(t);
        }
        self.last_clock = Some(t);
        self.next_clock = next_frame_time(t, self.config.clock_rate);
    }

    /// Hands the probes' new samples to the ROS side (and forgets them).
    fn forward_probes(&mut self) {
        let samples = self.sim.probes.drain_samples();
        if let (false, Some(tx)) = (samples.is_empty(), &self.probe_samples) {
            let probes: Vec<_> = self.sim.probes.probes().cloned().collect();
            let batch =
                samples.into_iter().filter_map(|s| Some((probes.get(s.probe)?.clone(), s.t, s.value))).collect();
            match tx.try_send(batch) {
                Ok(()) => {}
                Err(async_channel::TrySendError::Full(_)) => {
                    self.probe_batches_dropped.fetch_add(1, Ordering::Relaxed);
                }
                Err(async_channel::TrySendError::Closed(_)) => self.quit = true,
            }
        }
    }

    /// One step; a blow-up pauses the run and is kept in `last_error`.
    pub fn step(&mut self) -> Result<(), SimError> {
        match self.sim.step(f64::INFINITY) {
            Ok(_) => {
                self.tick_clock(false);
                self.forward_probes();
                Ok(())
            }
            Err(e) => {
                self.last_error = Some(e.to_string());
                self.state = RunState::Paused;
                Err(e)
            }
        }
    }

    /// Builds a frame of the current state and offers it to the ROS side (with a
    /// `/clock` tick at its time).
    pub fn publish(&mut self) {
        self.tick_clock(true);
        self.forward_probes();
        let clouds = self.want_cloud.load(Ordering::Relaxed) || self.recorder.is_some();
        let fields = clouds.then_some(self.config.point_fields.as_slice());
        let frame = Frame {
            snapshot: Arc::new(Snapshot::capture(&self.sim, fields)),
            bodies_changed: self.bodies_changed,
            layout: self.config.layout(),
        };
        // Every frame is recorded, whether or not the ROS side keeps up.
        if self.recorder.as_ref().is_some_and(|r| !r.record(&frame.snapshot, &frame.layout, frame.bodies_changed)) {
            let why = match self.recorder.take().map(|r| r.finish()) {
                Some(Err(e)) => e.to_string(),
                _ => "the recorder stopped".to_string(),
            };
            let said = format!("recording stopped at t = {:.3} s, the simulation goes on: {why}", self.sim.t);
            crate::error!("{said}");
            self.recording_error = Some(said);
        }
        self.offered.fetch_add(1, Ordering::Relaxed);
        match self.frames.try_send(frame) {
            Ok(()) => self.bodies_changed = false,
            Err(async_channel::TrySendError::Full(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(async_channel::TrySendError::Closed(_)) => self.quit = true,
        }
        self.regrid_frames();
    }

    /// Runs until [`Command::Quit`] or until the front end or the ROS side goes away,
    /// then closes the recording.
    pub fn run(mut self, commands: Receiver<Command>) {
        self.serve(commands);
        self.interrupt_stepping("the node is shutting down");
        if let Some(r) = self.recorder.take() {
            match r.finish() {
                Ok(summary) => crate::info!("{summary}"),
                Err(e) => crate::error!("recording: {e}"),
            }
        }
    }

    fn serve(&mut self, commands: Receiver<Command>) {
        self.publish();
        let mut next_republish = Instant::now();
        loop {
            // A step request in progress keeps the loop turning, as play does.
            let playing = self.state == RunState::Playing || self.stepping.is_some();
            // Paused: wait for a command, waking now and then to notice a closed queue
            // (and to offer the frame again for the throughput benchmark).
            let first = if playing {
                match commands.try_recv() {
                    Ok(c) => Some(c),
                    Err(TryRecvError::Empty) => None,
                    Err(TryRecvError::Disconnected) => return,
                }
            } else {
                let wait = match self.republish_hz {
                    Some(_) => next_republish.saturating_duration_since(Instant::now()),
                    None => Duration::from_millis(200),
                };
                match commands.recv_timeout(wait) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => {
                        if let Some(hz) = self.republish_hz {
                            next_republish += Duration::from_secs_f64(1.0 / hz);
                            self.publish();
                        }
                        None
                    }
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            };
            if let Some(c) = first {
                self.handle(c);
                while let Ok(c) = commands.try_recv() {
                    self.handle(c);
                }
            }
            if self.quit {
                return;
            }
            if self.stepping.is_some() {
                if self.state == RunState::Paused {
                    self.advance_stepping();
                } else {
                    self.interrupt_stepping("the simulation was played or stopped");
                }
                continue;
            }
            if self.state != RunState::Playing {
                continue;
            }
            let rtf = self.config.real_time_factor;
            if rtf > 0.0 {
                let (wall0, t0) = self.pace_origin;
                let due = wall0 + Duration::from_secs_f64(((self.sim.t - t0) / rtf).max(0.0));
                let now = Instant::now();
                if due > now {
                    // Ahead of the wall clock: wait in slices so commands are still served.
                    std::thread::sleep((due - now).min(Duration::from_millis(20)));
                    continue;
                }
            }
            if self.step().is_err() {
                self.publish();
                continue;
            }
            self.log_real_time_factor();
            if frame_due(self.sim.t, self.next_frame, self.config.publish_rate) {
                self.publish();
            }
        }
    }
}
