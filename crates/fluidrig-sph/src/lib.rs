//! fluidrig-sph: the SPH method itself, one file per method (see
//! `../shared/design/METHOD.md`): the cubic spline kernel, the neighbour grid and lists,
//! the fluid's state, WCSPH (Becker & Teschner 2007) and DFSPH (Bender & Koschier 2015,
//! 2017) with Akinci et al. 2012 boundary particles, interpolation, the step-size rules, and the sampling of surfaces into
//! boundary particles (Poisson-disk seeding and relaxation on level sets).
//!
//! It depends on nalgebra and rayon only (serde behind the `serde` feature, for the
//! reports of the crates above): no rigid-body engine, no ROS, no files.

//!
//! Modules import only downwards: `world` (the [`FluidWorld`] that steps the fluid) and
//! `interpolation` (what probes read of it) on `wcsph`, `dfsph`, `neighbours`,
//! `time::individual_steps`, `boundary_akinci2012`, `fluid` (the particles), `grid`, `kernel`;
//! `sampling` on `util`.

pub mod boundary_akinci2012;
pub mod dfsph;
pub mod fluid;
pub mod grid;
pub mod interpolation;
pub mod kernel;
pub mod neighbours;
pub mod sampling;
pub mod time;
pub mod util;
pub mod wcsph;
pub mod world;

pub use dfsph::DfsphParams;
pub use fluid::FluidParticles;
pub use time::individual_steps::ParticleSteps;
pub use wcsph::WcsphParams;
pub use world::{deterministic_sum, FluidWorld, BOUNDARY_GRID_REACH, GRID_REACH};

/// Scalar type of particle data.
pub type Real = f32;
/// 3-vector of particle data.
pub type Vec3 = nalgebra::Vector3<Real>;
