//! Choosing the step size (METHOD.md section 5): constant, globally adaptive under the
//! CFL conditions, or individual per-particle steps (the paper's Algorithm 3).
//!
//! CFL: dt = min(lambda_v h / v_max, lambda_f sqrt(h / a_max), lambda_c h / (c_s + v_max)),
//! clamped to [dt_min, dt_max]. The first two are the paper's; the third is the acoustic
//! limit that WCSPH needs (Monaghan 1992), since pressure waves travel at c_s whatever the
//! flow does. `lambda_c = inf` drops it, as the paper does (measured in `bench stepping`).
//!
//! Individual steps apply the same conditions per particle: particle j's own condition
//! `cond_j` uses |v_j| and |a_j|; particle i's step dt_i is the smallest condition in its
//! neighbourhood; the system step is min_i dt_i, which is the global formula on the
//! largest speed and acceleration, so both modes take the same system step for the same
//! lambdas.

pub mod cfl;
pub mod individual_steps;

pub use cfl::{Cfl, DtLimit, Stepper};
pub use individual_steps::ParticleCfl;
