//! The physics thread of the node: it owns the [`Simulation`], steps it (paced to the
//! wall clock by `real_time_factor`), runs the jobs the ROS side sends between steps,
//! and hands frames to the ROS side. Nothing here waits on ROS: a frame the ROS thread
//! has not taken yet is dropped (and counted), never queued without bound.

use super::cloud::{CloudLayout, PointCloud2};
use crate::coupling::BodyState;
use crate::scene::Scene;
use crate::sim::{SimError, Simulation};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    pub fn code(self) -> u8 {
        match self {
            RunState::Stopped => 0,
            RunState::Playing => 1,
            RunState::Paused => 2,
        }
    }
}

/// One link group's pose in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyPose {
    /// TF frame: the entity's name for its root, `ENTITY/LINK` for other links.
    pub frame: String,
    pub entity_root: bool,
    pub dynamic: bool,
    pub state: BodyState,
}

/// What the ROS side publishes at one instant.
#[derive(Debug, Clone)]
pub struct Frame {
    pub t: f64,
    pub steps: u64,
    /// Empty when nobody subscribes to the cloud.
    pub clouds: Vec<PointCloud2>,
    pub bodies: Vec<BodyPose>,
    /// The set of bodies or a static body's pose changed since the last frame
    /// (`/tf_static` is sent again).
    pub bodies_changed: bool,
    /// The frame poses and transforms are given in.
    pub world_frame: String,
}

impl Frame {
    /// The simulation's state now; clouds only with a layout.
    pub fn capture(sim: &Simulation, layout: Option<&CloudLayout>, world_frame: &str, bodies_changed: bool) -> Frame {
        let clouds = layout.map(|l| l.clouds(&sim.world, sim.t)).unwrap_or_default();
        let mut bodies = Vec::new();
        if let Some(c) = &sim.coupling {
            for (i, b) in c.bodies.iter().enumerate() {
                bodies.push(BodyPose {
                    frame: b.name.clone(),
                    entity_root: !b.name.contains('/'),
                    dynamic: b.dynamic,
                    state: c.state(i),
                });
            }
        }
        Frame { t: sim.t, steps: sim.steps, clouds, bodies, bodies_changed, world_frame: world_frame.to_string() }
    }
}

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

/// Work for the physics thread, run between two steps.
pub type Job = Box<dyn FnOnce(&mut Physics) + Send>;

/// The physics thread's state.
pub struct Physics {
    pub sim: Simulation,
    /// The scene as loaded (resets rebuild from it).
    pub scene: Scene,
    pub state: RunState,
    /// The node's parameters (publish rate, pacing, cloud layout).
    pub config: super::node::Config,
    /// The last run error (a blow-up pauses the run).
    pub last_error: Option<String>,
    pub quit: bool,
    next_frame: f64,
    bodies_changed: bool,
    /// Wall clock and simulated time when pacing last restarted.
    pace_origin: (Instant, f64),
    frames: async_channel::Sender<Frame>,
    /// Set by the ROS side when the cloud has subscribers.
    pub want_cloud: Arc<AtomicBool>,
    /// Frames dropped because the ROS side was still busy with earlier ones.
    pub dropped: Arc<AtomicU64>,
    /// Frames offered to the ROS side.
    pub offered: Arc<AtomicU64>,
    /// For the throughput benchmark: while not playing, offer the current frame again
    /// this many times per wall second.
    pub republish_hz: Option<f64>,
    /// Where frames are recorded (`run --record`).
    pub recorder: Option<crate::record::Recorder>,
}

impl Physics {
    pub fn new(
        sim: Simulation,
        scene: Scene,
        state: RunState,
        config: super::node::Config,
        frames: async_channel::Sender<Frame>,
        want_cloud: Arc<AtomicBool>,
    ) -> Physics {
        let t = sim.t;
        Physics {
            sim,
            scene,
            state,
            config,
            last_error: None,
            quit: false,
            next_frame: t,
            bodies_changed: true,
            pace_origin: (Instant::now(), t),
            frames,
            want_cloud,
            dropped: Arc::new(AtomicU64::new(0)),
            offered: Arc::new(AtomicU64::new(0)),
            republish_hz: None,
            recorder: None,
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

    /// One step; a blow-up pauses the run and is kept in `last_error`.
    pub fn step(&mut self) -> Result<(), SimError> {
        match self.sim.step(f64::INFINITY) {
            Ok(_) => Ok(()),
            Err(e) => {
                self.last_error = Some(e.to_string());
                self.state = RunState::Paused;
                Err(e)
            }
        }
    }

    /// Builds a frame of the current state and offers it to the ROS side.
    pub fn publish(&mut self) {
        let clouds = self.want_cloud.load(Ordering::Relaxed) || self.recorder.is_some();
        let layout = clouds.then(|| self.config.layout());
        let frame = Frame::capture(&self.sim, layout.as_ref(), &self.config.world_frame, self.bodies_changed);
        // Every frame is recorded, whether or not the ROS side keeps up.
        if self.recorder.as_ref().is_some_and(|r| !r.record(&frame)) {
            if let Some(Err(e)) = self.recorder.take().map(|r| r.finish()) {
                eprintln!("fluidrig: error: recording stopped, the node goes on: {e}");
            }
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

    /// Runs until a job sets `quit` or the ROS side goes away, then closes the recording.
    pub fn run(mut self, jobs: std::sync::mpsc::Receiver<Job>) {
        self.serve(jobs);
        if let Some(r) = self.recorder.take() {
            match r.finish() {
                Ok(summary) => eprintln!("fluidrig: {summary}"),
                Err(e) => eprintln!("fluidrig: error: recording: {e}"),
            }
        }
    }

    fn serve(&mut self, jobs: std::sync::mpsc::Receiver<Job>) {
        self.publish();
        let mut next_republish = Instant::now();
        loop {
            let playing = self.state == RunState::Playing;
            // Paused: wait for work, waking now and then to notice a closed channel (and
            // to offer the frame again for the throughput benchmark).
            let first = if playing {
                jobs.try_recv().ok()
            } else {
                let wait = match self.republish_hz {
                    Some(_) => next_republish.saturating_duration_since(Instant::now()),
                    None => Duration::from_millis(200),
                };
                match jobs.recv_timeout(wait) {
                    Ok(j) => Some(j),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if let Some(hz) = self.republish_hz {
                            next_republish += Duration::from_secs_f64(1.0 / hz);
                            self.publish();
                        }
                        None
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return,
                }
            };
            if let Some(job) = first {
                job(self);
                while let Ok(job) = jobs.try_recv() {
                    job(self);
                }
            }
            if self.quit {
                return;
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
                    // Ahead of the wall clock: wait in slices so jobs are still served.
                    std::thread::sleep((due - now).min(Duration::from_millis(20)));
                    continue;
                }
            }
            if self.step().is_err() {
                self.publish();
                continue;
            }
            if frame_due(self.sim.t, self.next_frame, self.config.publish_rate) {
                self.publish();
            }
        }
    }
}
