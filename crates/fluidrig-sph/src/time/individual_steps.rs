//! Individual (per-particle) time steps: the paper's Algorithm 3 (METHOD.md section 5),
//! whole in this file but for the two passes it shares with global steps.
//!
//! Each step of the system (its size is the global CFL formula on the largest speed
//! and acceleration, so both modes take the same system step for the same lambdas):
//! 1. every particle j's own condition `cond_j` from |v_j| and |a_j| ([`ParticleCfl`]);
//! 2. particle i's step dt_i is the smallest condition in its neighbourhood, and i is
//!    *active* once dt_i has passed since its last force pass
//!    ([`ParticleSteps::update_activity`]);
//! 3. only active particles get a neighbour list and a summed density (the list
//!    build, [`crate::neighbours`], skips the others);
//! 4. inactive particles extrapolate their density with their last drho/dt
//!    ([`ParticleSteps::extrapolated_density`], called from the density pass of
//!    [`crate::wcsph::compute_densities`]);
//! 5. only active particles get new accelerations and density rates (the force pass
//!    of [`crate::wcsph::compute_accelerations`] skips the others and sums drho/dt
//!    beside the forces);
//! 6. every particle moves with its last acceleration over its age plus the step
//!    ([`ParticleSteps::integrate`], eq. 20).
//!
//! Steps 3 to 5 live in the fused passes because splitting them out would read every
//! particle's neighbours a second time.

use crate::boundary_akinci2012::{BoundaryParticles, STATIC};
use crate::grid::Grid;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// What individual (per-particle) time steps keep for each particle (the paper's
/// Algorithm 3). A particle is *active* in a step when its forces, density rate and
/// neighbour list are recomputed; an inactive one keeps its last acceleration and
/// extrapolates its density with its last drho/dt.
#[derive(Debug, Clone, Default)]
pub struct ParticleSteps {
    /// Time since the particle's forces were last computed, s.
    pub age: Vec<Real>,
    /// drho/dt from the continuity equation at the last force pass.
    pub drho: Vec<Real>,
    /// Whether the particle is active in the current step.
    pub active: Vec<bool>,
    /// Scratch: each particle's own step condition.
    cond: Vec<Real>,
    /// Scratch: per coarse cell condition minima.
    coarse: Vec<Real>,
    coarse_tmp: Vec<Real>,
    /// The last step, by which inactive densities are extrapolated.
    pub(crate) last_dt: Real,
    /// Active particle-steps summed over the run (for the mean active fraction).
    pub active_sum: u64,
    /// Particle-steps summed over the run.
    pub particle_steps: u64,
}

impl ParticleSteps {
    /// All `n` particles active, none aged.
    pub fn new(n: usize) -> ParticleSteps {
        ParticleSteps { age: vec![0.0; n], drho: vec![0.0; n], active: vec![true; n], ..Default::default() }
    }
}

impl ParticleSteps {
    /// Step 4 (Algorithm 3): the density of an inactive particle `i`, extrapolated over
    /// the last step with its last drho/dt; `None` for an active one (its density was
    /// summed with its neighbour list).
    #[inline(always)]
    pub fn extrapolated_density(&self, i: usize, rho: Real) -> Option<Real> {
        (!self.active[i]).then(|| rho + self.last_dt * self.drho[i])
    }

    /// Step 6 (eq. 20): every particle moves as if it took one step of dt' = age + dt
    /// from its last force pass with its last acceleration (v = v_last + dt' a,
    /// x = x_last + dt' v). Written incrementally, from the state at t: v += dt a,
    /// x += dt v + age dt a; active particles have age 0 and take the plain step.
    pub fn integrate(&mut self, x: &mut [Vec3], v: &mut [Vec3], a: &[Vec3], dt: Real) {
        self.last_dt = dt;
        v.par_iter_mut()
            .zip(x.par_iter_mut())
            .zip(a.par_iter())
            .zip(self.age.par_iter_mut().zip(&self.active))
            .for_each(|(((v, x), a), (age, &active))| {
                let aged = if active { 0.0 } else { *age };
                *v += a * dt;
                *x += *v * dt + a * (aged * dt);
                *age = aged + dt;
            });
    }
}

/// The CFL conditions of one particle: min(vel / |v|, force / sqrt|a|,
/// acoustic / (c + |v|), dt_max).
#[derive(Debug, Clone, Copy)]
pub struct ParticleCfl {
    vel: f32,
    force: f32,
    acoustic: f32,
    c: f32,
    dt_max: f32,
}

impl ParticleCfl {
    /// The condition for speed `v` and acceleration `a` (magnitudes).
    #[inline(always)]
    pub fn dt(&self, v: f32, a: f32) -> f32 {
        let mut dt = self.dt_max.min(self.acoustic / (self.c + v));
        if v > 0.0 {
            dt = dt.min(self.vel / v);
        }
        if a > 0.0 {
            dt = dt.min(self.force / a.sqrt());
        }
        dt
    }
}

impl ParticleCfl {
    /// The conditions' constants, pre-multiplied ([`super::Cfl::per_particle`]).
    pub(crate) fn new(vel: f32, force: f32, acoustic: f32, c: f32, dt_max: f32) -> ParticleCfl {
        ParticleCfl { vel, force, acoustic, c, dt_max }
    }
}

impl ParticleSteps {
    /// Steps 1-2: decides which particles are active in the coming step (particles
    /// sorted in `grid`, at `x` with speeds `v` and accelerations `a`). Particle j's own
    /// condition is `cond(|v_j|, |a_j|)`; particle i's step dt_i is the smallest
    /// condition within the 3 x 3 x 3 coarse cells (h wide) around it, a superset of its
    /// neighbours, and 0 near a moving body's boundary particles (`body_moves`, a body
    /// not listed counts as moving), whose force sums need every fluid neighbour's
    /// current terms. As in the paper, i is active once dt_i has passed since its last
    /// force pass (t_last + dt_i <= t), so its step is between dt_i and dt_i plus one
    /// system step; the individual CFL numbers are half the global ones for that.
    /// `all` forces every particle active. Returns the number of active particles.
    #[allow(clippy::too_many_arguments)]
    pub fn update_activity(
        &mut self,
        x: &[Vec3],
        v: &[Vec3],
        a: &[Vec3],
        grid: &Grid,
        boundary: &BoundaryParticles,
        body_moves: &[bool],
        cond: &(dyn Fn(Real, Real) -> Real + Sync),
        all: bool,
    ) -> usize {
        let st = self;
        let n = v.len();
        st.active.resize(n, true);
        if all {
            st.active.iter_mut().for_each(|x| *x = true);
        } else {
            (0..n).into_par_iter().map(|i| cond(v[i].norm(), a[i].norm())).collect_into_vec(&mut st.cond);
            grid.coarse_min(&st.cond, &mut st.coarse);
            for (x, &b) in boundary.x.iter().zip(&boundary.body) {
                if b != STATIC && body_moves.get(b as usize).is_none_or(|&m| m) {
                    st.coarse[grid.coarse_of(x)] = 0.0;
                }
            }
            grid.coarse_dilate_min(&mut st.coarse, &mut st.coarse_tmp);
            let (coarse, age) = (&st.coarse, &st.age);
            st.active.par_iter_mut().enumerate().for_each(|(i, act)| {
                let dt_i = coarse[grid.coarse_of(&x[i])];
                *act = age[i] >= dt_i * 0.999;
            });
        }
        let count = st.active.par_iter().filter(|&&a| a).count();
        st.active_sum += count as u64;
        st.particle_steps += n as u64;
        count
    }
}
