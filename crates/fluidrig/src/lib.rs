//! fluidrig, the binary's crate: the physics thread's runtime, the ROS 2 node, recording
//! and replay, the CLI and the benchmarks, on `fluidrig_sim` (scenes and their runs) and
//! `fluidrig_sph` (the method). It is a library too so that the tests drive the same
//! code in-process.
//!
//! Modules import only downwards: `cli -> {ros, bench, sample_tool} -> app -> record
//! -> msgs`, `bench -> fuzz -> {ros::services, app}`, with `params` (the node's parameters) under `app` and `ros`, and `error`
//! (bad input) under all; `ros` also uses `record` (replay reads bags) and `msgs`.

pub mod app;
pub mod bench;
pub mod cli;
pub mod error;
pub mod fuzz;
pub mod log;
pub mod msgs;
pub mod params;
pub mod plot;
pub mod record;
pub mod ros;
pub mod sample_tool;
