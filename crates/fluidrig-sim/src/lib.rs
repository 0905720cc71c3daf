//! fluidrig-sim: a scene and its run, without ROS. Scene files (raw, then validated),
//! assets (URDF, meshes, package paths), the bodies' boundary samples and their cache,
//! rigid bodies (rapier3d), the two-way coupling of bodies and fluid, the `Simulation`
//! with its named, timed phases, probes, reports and the entities of a running scene.
//!
//! Dependency direction inside: `entities -> sim -> {coupling, probes} -> {bodies, rigid,
//! assets} -> scene`, all on `fluidrig_sph`; `coupling` is the only room that sees both
//! the SPH fluid and rapier.

pub mod assets;
pub mod bodies;
pub mod budget;
pub mod coupling;
pub mod entities;
pub mod probes;
pub mod report;
pub mod rigid;
pub mod scene;
pub mod sim;
pub mod snapshot;
