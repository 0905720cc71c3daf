//! fluidrig: water and rigid bodies together. WCSPH with Akinci boundary particles
//! (see `../shared/design/METHOD.md`), scenes from YAML, offline runs with JSON
//! reports, and benchmarks.
//!
//! Dependency direction: `cli -> {bench, sample_tool} -> sim -> {coupling, time, probes}
//! -> {sph, rigid, assets, sampling}`; `sph` imports nothing else of the crate, `sampling`
//! only `util`, and `coupling` is the only room that sees both `sph` and rapier.

pub mod assets;
pub mod bench;
pub mod cli;
pub mod coupling;
pub mod entities;
pub mod plot;
pub mod probes;
pub mod record;
pub mod report;
pub mod rigid;
pub mod ros;
pub mod sample_tool;
pub mod sampling;
pub mod scene;
pub mod sim;
pub mod sph;
pub mod time;
pub mod util;
