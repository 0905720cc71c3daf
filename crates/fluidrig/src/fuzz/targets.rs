//! What each kind of case is driven through, and the invariants checked on the way.

use super::gen::{self, Gen};
use super::{Input, Kind, Outcome};
use crate::app::command::{self, Command, Handle, ResetScope};
use crate::app::{Frame, Physics, RunState};
use crate::msgs::code;
use crate::params::Config;
use crate::ros::services::{Call, Services};
use fluidrig_sim::assets::FileRoots;
use fluidrig_sim::budget::Budget;
use fluidrig_sim::scene::{Body, BodySource, Scene};
use fluidrig_sim::sim::Simulation;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

/// Stands for the mesh file in a mesh case's URDF.
pub(super) const MESH: &str = "MESH_FILE";

/// Steps an accepted scene or spawn is run for.
const STEPS: usize = 3;

/// The scene URDF and mesh cases are spawned into: 400 particles of water in a 0.2 m
/// tank (its package path is the repository's `urdf/`).
const SPAWN_SCENE: &str = r#"
name: fuzz_spawn
container: { size_m: [0.2, 0.2, 0.3] }
fluid_blocks: [{ min_m: [0.0, 0.0, 0.0], max_m: [0.2, 0.2, 0.08] }]
solver: { method: dfsph, particle_radius_m: 0.0125 }
time_stepping: { mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 2.0e-3 }
duration_s: 1.0
package_paths: [../../urdf]
"#;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A simulation and the files spawned URDFs may read.
pub(super) struct SpawnInto {
    sim: Option<Simulation>,
    roots: FileRoots,
    /// Spawns since the simulation was built (it is rebuilt now and then, as spawns
    /// take water out).
    spawns: u64,
}

/// The node's physics thread and services, in-process, without DDS.
pub(super) struct Node {
    services: Services,
    handle: Handle,
    physics: Option<std::thread::JoinHandle<()>>,
    _stop: async_channel::Receiver<&'static str>,
    cases: u64,
}

pub(super) enum Target {
    Scene { budget: Budget },
    Spawn { kind: Kind, budget: Budget, dir: PathBuf, into: SpawnInto },
    Service { budget: Budget, node: Option<Node> },
}

fn budget(mib: f64) -> Budget {
    Budget { bytes: mib * 1024.0 * 1024.0, why: "the fuzzer's budget" }
}

impl Target {
    pub(super) fn new(kind: Kind, budget_mib: f64, dir: &Path) -> Target {
        let budget = budget(budget_mib);
        match kind {
            Kind::Scene => Target::Scene { budget },
            Kind::Urdf | Kind::Mesh => {
                let dir = dir.join(format!("meshes-{}", std::process::id()));
                let _ = std::fs::create_dir_all(&dir);
                let roots = FileRoots::new([repo().join("urdf"), dir.clone()]);
                Target::Spawn { kind, budget, dir, into: SpawnInto { sim: None, roots, spawns: 0 } }
            }
            Kind::Service => Target::Service { budget, node: None },
        }
    }

    pub(super) fn generate(&mut self, g: &mut Gen) -> Input {
        let meshes =
            ["package://fluidrig/meshes/cube.stl", "package://fluidrig/meshes/torus.obj", "meshes/open_sheet.obj"]
                .map(String::from);
        match self {
            Target::Scene { .. } => Input::Scene(gen::scene(g)),
            Target::Spawn { kind: Kind::Mesh, .. } => {
                let (bytes, ext) = gen::mesh(g);
                let scale = if g.chance(3, 4) { [1.0; 3] } else { g.num3([1.0; 3]) };
                let urdf = format!(
                    "<robot name=\"m\"><link name=\"base\"><inertial><mass value=\"0.05\"/><inertia ixx=\"1e-5\" iyy=\"1e-5\" izz=\"1e-5\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><mesh filename=\"{MESH}\" scale=\"{} {} {}\"/></geometry></collision></link></robot>",
                    scale[0], scale[1], scale[2]
                );
                Input::Mesh { bytes, ext, urdf }
            }
            Target::Spawn { .. } => Input::Urdf(gen::urdf(g, &meshes)),
            Target::Service { .. } => {
                let n = g.int(1, 4);
                Input::Calls((0..n).map(|_| gen::call(g, |g| gen::urdf(g, &meshes))).collect())
            }
        }
    }

    /// Runs one case: `Ok` with what became of it, `Err` when an invariant broke.
    pub(super) fn drive(&mut self, input: &Input) -> Result<Outcome, String> {
        match (self, input) {
            (Target::Scene { budget }, Input::Scene(text)) => scene(text, *budget),
            (Target::Spawn { budget, into, .. }, Input::Urdf(text)) => spawn(into, *budget, urdf_text(text)),
            (Target::Spawn { budget, dir, into, .. }, Input::Mesh { bytes, ext, urdf }) => {
                let file = dir.join(format!("case.{ext}"));
                std::fs::write(&file, bytes).map_err(|e| format!("cannot write {}: {e}", file.display()))?;
                let text = urdf.replace(MESH, &format!("file://{}", file.display()));
                spawn(into, *budget, urdf_text(&text))
            }
            (Target::Service { budget, node }, Input::Calls(calls)) => {
                let n = match node {
                    Some(n) => n,
                    None => node.insert(Node::start(*budget)?),
                };
                let r = n.calls(calls);
                if r.is_err() || n.physics.as_ref().is_none_or(|t| t.is_finished()) {
                    *node = None;
                }
                r
            }
            _ => Err("the input does not match the target".into()),
        }
    }

    /// Runs a case read from `file` (a URDF spawned from its file, so that a mesh
    /// beside it is found).
    pub(super) fn drive_file(&mut self, input: &Input, file: &Path) -> Result<Outcome, String> {
        match (&mut *self, input) {
            (Target::Spawn { budget, into, .. }, Input::Urdf(_)) => {
                let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
                into.roots = FileRoots::new([repo().join("urdf"), dir]);
                spawn(into, *budget, BodySource::Urdf { path: file.to_path_buf(), fixed_root: false })
            }
            _ => self.drive(input),
        }
    }

    /// After a panic: nothing built so far is trusted.
    pub(super) fn recover(&mut self) {
        match self {
            Target::Scene { .. } => {}
            Target::Spawn { into, .. } => into.sim = None,
            Target::Service { node, .. } => *node = None,
        }
    }

    pub(super) fn finish(&mut self) {
        if let Target::Spawn { dir, .. } = self {
            let _ = std::fs::remove_dir_all(dir);
        }
        self.recover();
    }
}

/// A scene: parse and validate, budget, build, a few steps. A blow-up is an answer
/// (the run stops with its reason); a non-finite state after an accepted step is not.
fn scene(text: &str, budget: Budget) -> Result<Outcome, String> {
    let file = repo().join("config/scenes/fuzz.yaml");
    let scene = match Scene::from_yaml(text, &file.display().to_string(), "fuzz") {
        Ok(s) => s,
        Err(e) => return Ok(Outcome::Refused(e.to_string())),
    };
    if let Err(e) = budget.check_scene(&scene) {
        return Ok(Outcome::Refused(e.to_string()));
    }
    let mut sim = match Simulation::within(&scene, false, budget) {
        Ok(s) => s,
        Err(e) => return Ok(Outcome::Refused(e.to_string())),
    };
    let lattice = scene.fluid_particle_count();
    if sim.world.fluid.len() > lattice {
        return Err(format!("{} fluid particles built from a lattice of {lattice}", sim.world.fluid.len()));
    }
    for _ in 0..STEPS {
        if let Err(e) = sim.step(f64::INFINITY) {
            return Ok(Outcome::Refused(format!("ran: {e}")));
        }
        if let Some(i) = sim.world.first_non_finite() {
            return Err(format!("particle {i} is not finite after an accepted step at t = {}", sim.t));
        }
    }
    Ok(Outcome::Ran)
}

fn urdf_text(text: &str) -> BodySource {
    BodySource::UrdfText { text: Arc::from(text), label: "fuzz case".into(), fixed_root: false }
}

/// A URDF spawned into a small running scene: refused with nothing changed, or spawned
/// (the fluid it displaced accounted for), stepped, and deleted again.
fn spawn(into: &mut SpawnInto, budget: Budget, source: BodySource) -> Result<Outcome, String> {
    if into.spawns >= 200 {
        into.sim = None;
    }
    let sim = match &mut into.sim {
        Some(s) => s,
        None => {
            let file = repo().join("config/scenes/fuzz_spawn.yaml").display().to_string();
            let scene = Scene::from_yaml(SPAWN_SCENE, &file, "fuzz_spawn").map_err(|e| e.to_string())?;
            into.spawns = 0;
            into.sim.insert(Simulation::within(&scene, true, budget).map_err(|e| e.to_string())?)
        }
    };
    into.spawns += 1;
    let before = (sim.world.fluid.len(), sim.entities().len(), sim.state_hash());
    let body = Body {
        name: "fz".into(),
        source,
        position: [0.1, 0.1, 0.12],
        rpy: [0.0; 3],
        dynamic: true,
        linear_velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    };
    let displaced = match sim.spawn(body, Some(&into.roots)) {
        Err(e) => {
            let after = (sim.world.fluid.len(), sim.entities().len(), sim.state_hash());
            if after != before {
                return Err(format!("a refused spawn changed the simulation ({before:?} -> {after:?}): {e}"));
            }
            return Ok(Outcome::Refused(e.to_string()));
        }
        Ok(d) => d,
    };
    if sim.world.fluid.len() + displaced != before.0 || sim.entities().len() != before.1 + 1 {
        return Err(format!(
            "spawned: {} fluid particles + {displaced} displaced != {} before",
            sim.world.fluid.len(),
            before.0
        ));
    }
    for _ in 0..STEPS {
        if let Err(e) = sim.step(f64::INFINITY) {
            // The run stops with its reason, as the node pauses; start afresh.
            into.sim = None;
            return Ok(Outcome::Refused(format!("ran: {e}")));
        }
        if let Some(i) = sim.world.first_non_finite() {
            return Err(format!("particle {i} is not finite after an accepted step"));
        }
    }
    sim.delete("fz").map_err(|e| format!("the spawned body cannot be deleted: {e}"))?;
    if sim.entities().len() != before.1 {
        return Err("deleting the spawned body left entities behind".into());
    }
    Ok(Outcome::Ran)
}

impl Node {
    fn start(budget: Budget) -> Result<Node, String> {
        let path = repo().join("config/scenes/ros_test_tank.yaml");
        let scene = Scene::load(&path).map_err(|e| e.to_string())?;
        let sim = Simulation::within(&scene, true, budget).map_err(|e| e.to_string())?;
        let mut config = Config::defaults(path);
        config.max_memory_gib = budget.bytes / (1024.0 * 1024.0 * 1024.0);
        config.real_time_factor = 0.0;
        let (frames_tx, frames_rx) = async_channel::bounded::<Frame>(2);
        let physics = Physics::new(sim, scene, RunState::Paused, config, frames_tx, Arc::new(AtomicBool::new(false)));
        let (handle, commands) = command::queue();
        let thread = std::thread::Builder::new()
            .name("fuzz-physics".into())
            .spawn(move || {
                // Frames are taken as the ROS side would, and dropped.
                let drain = std::thread::spawn(move || while frames_rx.recv_blocking().is_ok() {});
                physics.run(commands);
                let _ = drain.join();
            })
            .map_err(|e| e.to_string())?;
        let (stop_tx, stop_rx) = async_channel::bounded(16);
        let services = Services { physics: handle.clone(), world: Arc::new(Mutex::new("world".into())), stop: stop_tx };
        Ok(Node { services, handle, physics: Some(thread), _stop: stop_rx, cases: 0 })
    }

    /// Fluid held and escaped so far.
    fn fluid(&self) -> Result<(usize, u64), String> {
        futures::executor::block_on(self.handle.ask(|reply| Command::FluidCount { reply }))
            .map_err(|e| format!("the physics thread did not answer: {e}"))
    }

    fn calls(&mut self, calls: &[(String, Vec<u8>)]) -> Result<Outcome, String> {
        self.cases += 1;
        if self.cases % 50 == 0 {
            // Spawned entities pile up under renaming: clear them now and then.
            let scope = ResetScope { time: false, state: false, spawned: true };
            let _ = futures::executor::block_on(self.handle.ask(|reply| Command::Reset { scope, reply }));
        }
        let mut refused = None;
        for (service, bytes) in calls {
            let before = self.fluid()?;
            let call = match Call::decode(service, bytes) {
                Ok(c) => c,
                Err(e) => {
                    refused = Some(format!("{service}: bad request: {e}"));
                    continue;
                }
            };
            // What may change the fluid when it succeeds.
            let edits = matches!(call, Call::Spawn(_) | Call::ResetSim(_) | Call::Reset | Call::SetSim(_));
            let result = futures::executor::block_on(call.answer(&self.services));
            let own: &[u8] = match service.as_str() {
                "spawn_entity" => &[101, 102, 103, 104, 105, 106, 107, 108, 109],
                "set_entity_state" => &[101],
                "set_simulation_state" => &[101, 102, 103],
                _ => &[],
            };
            let standard =
                [code::FEATURE_UNSUPPORTED, code::OK, code::NOT_FOUND, code::INCORRECT_STATE, code::OPERATION_FAILED];
            if !standard.contains(&result.result) && !own.contains(&result.result) {
                return Err(format!("{service}: result code {} is not one of the service's", result.result));
            }
            if self.physics.as_ref().is_none_or(|t| t.is_finished()) {
                let why = match self.physics.take().map(|t| t.join()) {
                    Some(Err(p)) => super::panic_message(p.as_ref()),
                    _ => "it returned".into(),
                };
                return Err(format!("{service}: the physics thread stopped: {why}"));
            }
            let after = self.fluid()?;
            let kept = before.0 as u64 + before.1 == after.0 as u64 + after.1;
            if !kept && !(edits && result.result == code::OK) {
                return Err(format!(
                    "{service} answered {} ({}) and the fluid went from {before:?} to {after:?} (held, escaped)",
                    result.result, result.error_message
                ));
            }
            if result.result != code::OK {
                refused = Some(format!("{service}: {}", result.error_message));
            }
        }
        Ok(refused.map_or(Outcome::Ran, Outcome::Refused))
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        let _ = self.handle.send(Command::Quit);
        if let Some(t) = self.physics.take() {
            let _ = t.join();
        }
    }
}
