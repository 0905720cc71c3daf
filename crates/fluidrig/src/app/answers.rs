//! How the physics thread answers each [`Command`], between two steps.

use super::command::{Command, Reply, ResetScope, Spawned, StepError, TransitionError, MAX_STEPS};
use super::{Physics, RunState, Stepping};
use crate::params::ParamValue;
use fluidrig_sim::assets::FileRoots;
use fluidrig_sim::entities::EditError;
use fluidrig_sim::scene::{Body, Scene};
use fluidrig_sim::sim::Simulation;

impl Physics {
    /// Runs one command and sends its answer (a front end that stopped waiting is no
    /// error).
    pub fn handle(&mut self, c: Command) {
        match c {
            Command::Spawn { body, allow_renaming, reply } => {
                let _ = reply.send(self.spawn(body, allow_renaming));
            }
            Command::Delete { name, reply } => {
                let r = self.sim.delete(&name);
                if r.is_ok() {
                    self.bodies_changed();
                    self.publish();
                }
                let _ = reply.send(r);
            }
            Command::Entities { reply } => {
                let _ = reply.send(self.sim.entities());
            }
            Command::EntityState { name, reply } => {
                let _ = reply.send(self.sim.entity_state(&name).map(|s| (self.sim.t, s)));
            }
            Command::SetEntityState { name, pose, linear, angular, reply } => {
                let r = self.sim.set_entity_state(&name, &pose, linear, angular);
                if r.is_ok() {
                    self.bodies_changed();
                    self.publish();
                }
                let _ = reply.send(r);
            }
            Command::Reset { scope, reply } => {
                let _ = reply.send(self.reset(scope));
            }
            Command::Step { steps, reply } => self.start_stepping(steps, reply),
            Command::RunState { reply } => {
                let _ = reply.send((self.state, self.recording_error.clone()));
            }
            Command::SetRunState { to, reply } => {
                let _ = reply.send(self.transition(to));
            }
            Command::Pause { paused, reply } => {
                let was = self.state;
                let to = if paused { RunState::Paused } else { RunState::Playing };
                self.set_state(to);
                let _ = reply.send((was, to));
            }
            Command::SetParameter { name, value, reply } => {
                let _ = reply.send(self.set_parameter(&name, &value));
            }
            Command::FluidCount { reply } => {
                let _ = reply.send((self.sim.world.fluid.len(), self.sim.world.escaped));
            }
            Command::Quit => self.quit = true,
        }
    }

    /// Adds a body (renamed `NAME_k` when asked to and its name is empty or taken).
    fn spawn(&mut self, mut body: Body, allow_renaming: bool) -> Result<Spawned, EditError> {
        let taken: Vec<String> = self.sim.entities().into_iter().map(|e| e.name).collect();
        if allow_renaming && (body.name.is_empty() || taken.contains(&body.name)) {
            let base = if body.name.is_empty() { "entity".to_string() } else { body.name.clone() };
            body.name = (1..).map(|k| format!("{base}_{k}")).find(|n| !taken.contains(n)).unwrap_or(base);
        }
        let name = body.name.clone();
        let displaced = self.sim.spawn(body, Some(&self.roots))?;
        if displaced > 0 {
            crate::info!("spawned `{name}`; {displaced} fluid particles made way");
        }
        self.bodies_changed();
        self.publish();
        Ok(Spawned { name, displaced })
    }

    /// Resets what `scope` covers: the state is rebuilt from the scene (keeping the
    /// spawned entities unless they are in scope too), or only time and entities change.
    pub fn reset(&mut self, scope: ResetScope) -> Result<(), String> {
        self.interrupt_stepping("the simulation was reset");
        let keep_spawned = !scope.spawned;
        if scope.state {
            let mut sim = Simulation::within(&self.scene, true, self.config.budget()).map_err(|e| e.to_string())?;
            if keep_spawned {
                for b in self.sim.spawned.clone() {
                    sim.spawn(b, Some(&self.roots)).map_err(|e| e.to_string())?;
                }
            }
            if !scope.time {
                sim.t = self.sim.t;
                sim.steps = self.sim.steps;
            }
            self.replace(sim);
        } else {
            if !keep_spawned {
                for b in self.sim.spawned.clone() {
                    self.sim.delete(&b.name).map_err(|e| e.to_string())?;
                }
            }
            if scope.time {
                self.sim.t = 0.0;
                self.sim.steps = 0;
            }
            self.bodies_changed();
            self.restart_pacing();
            self.rewind_frames();
            self.publish();
        }
        self.last_error = None;
        Ok(())
    }

    /// Starts `steps` steps while paused: they are taken one at a time between other
    /// commands ([`Physics::advance_stepping`]), and the request is answered when the
    /// last is done (or when something ends them early).
    fn start_stepping(&mut self, steps: u64, reply: Reply<Result<(), StepError>>) {
        let refused = if self.state != RunState::Paused {
            Some(StepError::NotPaused(self.state))
        } else if steps == 0 {
            Some(StepError::Zero)
        } else if steps > MAX_STEPS {
            Some(StepError::TooMany(steps))
        } else {
            self.stepping.as_ref().map(|s| StepError::InProgress { done: s.done, of: s.of })
        };
        match refused {
            Some(e) => {
                let _ = reply.send(Err(e));
            }
            None => self.stepping = Some(Stepping { done: 0, of: steps, reply }),
        }
    }

    /// One step of the request in progress; answers it after its last step or a
    /// failure, with a frame.
    pub(crate) fn advance_stepping(&mut self) {
        let Some(mut s) = self.stepping.take() else { return };
        if let Err(e) = self.step() {
            self.publish();
            let _ = s.reply.send(Err(StepError::Failed { step: s.done + 1, of: s.of, cause: e.to_string() }));
            return;
        }
        s.done += 1;
        if s.done == s.of {
            self.publish();
            let _ = s.reply.send(Ok(()));
        } else {
            self.stepping = Some(s);
        }
    }

    /// Ends the step request in progress early, saying why.
    pub(crate) fn interrupt_stepping(&mut self, why: &'static str) {
        if let Some(s) = self.stepping.take() {
            self.publish();
            let _ = s.reply.send(Err(StepError::Interrupted { done: s.done, of: s.of, why }));
        }
    }

    /// Play, pause or stop (stopping resets everything).
    fn transition(&mut self, to: RunState) -> Result<(), TransitionError> {
        if to == self.state {
            return Err(TransitionError::AlreadyThere(to));
        }
        if to == RunState::Stopped {
            self.reset(ResetScope::ALL).map_err(TransitionError::ResetFailed)?;
        }
        self.set_state(to);
        Ok(())
    }

    /// Applies a node parameter; a new scene is loaded and replaces the simulation.
    fn set_parameter(&mut self, name: &str, v: &ParamValue) -> Result<(), String> {
        // ros2-client runs the set action for every declared parameter when the node
        // starts: a value the node already has changes nothing (the scene is not built
        // twice).
        if self.config.value(name) == *v {
            return Ok(());
        }
        let mut c = self.config.clone();
        c.set(name, v).map_err(|e| e.to_string())?;
        if name == "scene" {
            let scene = Scene::load(&c.scene).map_err(|e| e.to_string())?;
            let sim = Simulation::within(&scene, true, c.budget()).map_err(|e| e.to_string())?;
            self.scene = scene;
            self.replace(sim);
        }
        self.roots = FileRoots::for_scene(&self.scene, &c.spawn_roots);
        self.sim.budget = c.budget();
        self.config = c;
        self.restart_pacing();
        self.regrid_frames();
        Ok(())
    }
}
