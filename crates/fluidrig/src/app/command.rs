//! What a front end (the ROS node's services and parameters) asks of the physics
//! thread: one typed [`Command`] each, with a reply channel of its own, answered with a
//! plain result that the front end turns into its response. The queue to the physics
//! thread is bounded; a command that finds it full is refused at once (and counted),
//! so neither side ever waits on the other.

use super::RunState;
use crate::params::ParamValue;
use fluidrig_sim::coupling::BodyState;
use fluidrig_sim::entities::{EditError, Entity};
use fluidrig_sim::scene::Body;
use futures::channel::oneshot;
use nalgebra::Isometry3;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;

/// Commands waiting for the physics thread before new ones are refused.
pub const QUEUE: usize = 64;

/// Where a command's answer goes.
pub type Reply<T> = oneshot::Sender<T>;

/// What a reset covers (`simulation_interfaces/ResetSimulation` scopes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResetScope {
    /// Time back to 0.
    pub(crate) time: bool,
    /// Fluid and bodies back to the scene's start.
    pub(crate) state: bool,
    /// Spawned entities removed.
    pub(crate) spawned: bool,
}

impl ResetScope {
    /// Everything.
    pub const ALL: ResetScope = ResetScope { time: true, state: true, spawned: true };
}

/// A spawned entity: its name (renamed when asked to) and the fluid particles that made
/// way for it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Spawned {
    pub(crate) name: String,
    pub(crate) displaced: usize,
}

/// Why steps were not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("steps are taken only while paused, and the simulation is {}; pause it first", .0.word())]
    NotPaused(RunState),
    #[error("steps must be at least 1")]
    Zero,
    #[error("at most {MAX_STEPS} steps a request (asked for {0}); for longer runs play the simulation")]
    TooMany(u64),
    #[error("a step request is in progress ({done} of {of} steps taken); wait for its answer")]
    InProgress { done: u64, of: u64 },
    #[error("stopped after {done} of {of} steps: {why}")]
    Interrupted { done: u64, of: u64, why: &'static str },
    #[error("step {step} of {of} failed: {cause}")]
    Failed { step: u64, of: u64, cause: String },
}

/// The most steps one `step_simulation` request may ask for. The steps are taken one
/// at a time between other commands, so a long request never holds the node up; the
/// bound keeps one request from occupying the simulation for hours (at the default
/// scene's 5 ms steps it is 500 s of simulated time).
pub const MAX_STEPS: u64 = 100_000;

/// Why the run state did not change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    #[error("the simulation is {} already", .0.word())]
    AlreadyThere(RunState),
    #[error("stopping resets, and the reset failed: {0}")]
    ResetFailed(String),
}

/// A request to the physics thread.
pub enum Command {
    Spawn {
        body: Body,
        allow_renaming: bool,
        reply: Reply<Result<Spawned, EditError>>,
    },
    Delete {
        name: String,
        reply: Reply<Result<(), EditError>>,
    },
    Entities {
        reply: Reply<Vec<Entity>>,
    },
    /// The entity's root state and the simulated time it holds at.
    EntityState {
        name: String,
        reply: Reply<Result<(f64, BodyState), EditError>>,
    },
    SetEntityState {
        name: String,
        pose: Isometry3<f64>,
        linear: [f64; 3],
        angular: [f64; 3],
        reply: Reply<Result<(), EditError>>,
    },
    Reset {
        scope: ResetScope,
        reply: Reply<Result<(), String>>,
    },
    Step {
        steps: u64,
        reply: Reply<Result<(), StepError>>,
    },
    /// The run state, and what stopped the recording if something did.
    RunState {
        reply: Reply<(RunState, Option<String>)>,
    },
    SetRunState {
        to: RunState,
        reply: Reply<Result<(), TransitionError>>,
    },
    /// Pause or play; answers the state before and after.
    Pause {
        paused: bool,
        reply: Reply<(RunState, RunState)>,
    },
    /// How many fluid particles the simulation holds, and how many have left its
    /// domain so far (the fuzzer's check that nothing is lost).
    FluidCount {
        reply: Reply<(usize, u64)>,
    },
    /// A node parameter changed (already checked by the parameter validator).
    SetParameter {
        name: String,
        value: ParamValue,
        reply: Reply<Result<(), String>>,
    },
    Quit,
}

/// Why a command got no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Unanswered {
    #[error("the simulation is busy: {QUEUE} requests are waiting already; try again")]
    Busy,
    #[error("the simulation has stopped (the node is shutting down)")]
    Gone,
}

/// The front end's end of the command queue.
#[derive(Clone)]
pub struct Handle {
    tx: SyncSender<Command>,
    /// Commands refused because the queue was full.
    pub(crate) refused: Arc<AtomicU64>,
}

/// A bounded command queue: the front end's handle and the physics thread's receiver.
pub fn queue() -> (Handle, Receiver<Command>) {
    let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
    (Handle { tx, refused: Arc::new(AtomicU64::new(0)) }, rx)
}

impl Handle {
    /// Sends the command `make` builds around a reply channel and waits (asynchronously)
    /// for its answer.
    pub async fn ask<T>(&self, make: impl FnOnce(Reply<T>) -> Command) -> Result<T, Unanswered> {
        let (tx, rx) = oneshot::channel();
        self.send(make(tx))?;
        rx.await.map_err(|_| Unanswered::Gone)
    }

    /// Queues a command that needs no answer.
    pub fn send(&self, c: Command) -> Result<(), Unanswered> {
        match self.tx.try_send(c) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => {
                self.refused.fetch_add(1, Ordering::Relaxed);
                Err(Unanswered::Busy)
            }
            Err(TrySendError::Disconnected(_)) => Err(Unanswered::Gone),
        }
    }
}
