//! The world that steps the fluid: its particles with their sort, neighbour lists,
//! densities, forces and integration, its boundary, and the fluid's forces on bodies.

use crate::boundary_akinci2012::{BoundaryParticles, BoundarySource};
use crate::dfsph::{Dfsph, DfsphParams, Solve, SolveInputs};
use crate::fluid::FluidParticles;
use crate::grid::{Grid, DROP};
use crate::kernel::CubicSpline;
use crate::neighbours::{self, NeighbourLists};
use crate::time::individual_steps::ParticleSteps;
pub use crate::util::deterministic_sum;
use crate::wcsph::{self, Density, WcsphParams};
use crate::{Real, Vec3};
use rayon::prelude::*;

/// Grid cells per support radius of the fluid's grid (see [`crate::grid`]).
pub const GRID_REACH: usize = 2;
/// Grid cells per support radius of the boundary's grid. Boundary particles lie on
/// surfaces, so most fluid particles find no boundary cell near them: cells of h
/// answer that with 9 ranges instead of 25, and take an eighth of the memory
/// (measured: the two dense grids were an eighth of the peak memory at 1M particles).
pub const BOUNDARY_GRID_REACH: usize = 1;

/// The whole SPH state: fluid, boundary, grid and neighbour lists.
#[derive(Debug, Clone)]
pub struct FluidWorld {
    pub params: WcsphParams,
    pub(crate) kernel: CubicSpline,
    pub fluid: FluidParticles,
    /// Boundary particles in source order (the coupling moves bodies' ones here).
    pub boundary_source: BoundarySource,
    /// The same, sorted by cell for the passes.
    pub boundary: BoundaryParticles,
    /// Centre of mass of each body, about which `body_forces` takes torques.
    pub body_com: Vec<Vec3>,
    /// Force and torque of the fluid on each body from the last force pass (f64 sums).
    pub body_forces: Vec<[nalgebra::Vector3<f64>; 2]>,
    /// Whether each body moves (its force sums must then be complete every step; a
    /// body not listed counts as moving).
    pub body_moves: Vec<bool>,
    /// The DFSPH solver, when the scene asks for it (else WCSPH).
    pub dfsph: Option<Dfsph>,
    /// Under DFSPH: the impulse of the last divergence-free solve on each body (it runs
    /// after the bodies moved), added to the next step's forces.
    pending_impulse: Vec<[nalgebra::Vector3<f64>; 2]>,
    pub(crate) grid: Grid,
    pub lists: NeighbourLists,
    /// Particles outside `domain_min..domain_max` are removed and counted here.
    pub domain_min: Vec3,
    pub domain_max: Vec3,
    /// Fluid particles removed for leaving the domain.
    pub escaped: u64,
    /// Cell keys of the fluid particles for the sort; after it, the buffer through which
    /// [`FluidParticles::permute`] moves the 4-byte values.
    keys: Vec<u32>,
    order: Vec<u32>,
    /// The buffer through which [`FluidParticles::permute`] moves the 3-vectors under
    /// individual steps (empty under global steps).
    vecs: Vec<Vec3>,
    /// Under continuity density: the summed density of each particle from the last
    /// list build, the cap of its integrated one (see [`Self::compute_densities`]).
    rho_sum: Vec<Real>,
}

/// Under continuity density, a particle's density is at most this multiple of its
/// summed one: see [`FluidWorld::compute_densities`].
pub const CONTINUITY_CAP: Real = 1.02;

impl FluidWorld {
    /// Builds the world, sorts the particles and computes the first densities.
    pub fn new(
        params: WcsphParams,
        x: Vec<Vec3>,
        v: Vec<Vec3>,
        boundary: BoundarySource,
        domain_min: Vec3,
        domain_max: Vec3,
    ) -> FluidWorld {
        let h = params.h;
        let kernel = CubicSpline::new(h);
        let margin = Vec3::repeat(h);
        let grid = Grid::new(domain_min - margin, domain_max + margin, h, GRID_REACH);
        let bgrid = Grid::new(domain_min - margin, domain_max + margin, h, BOUNDARY_GRID_REACH);
        let sorted = BoundaryParticles::sorted(&boundary, bgrid);
        let bodies = boundary
            .body
            .iter()
            .filter(|&&b| b != crate::boundary_akinci2012::STATIC)
            .map(|&b| b as usize + 1)
            .max()
            .unwrap_or(0);
        let n = x.len();
        let fluid = FluidParticles {
            x,
            v,
            a: vec![Vec3::zeros(); n],
            rho: vec![params.rho0; n],
            p_rho2: vec![0.0; n],
            kappa_v: Vec::new(),
            drho: Vec::new(),
            id: (0..n as u32).collect(),
            steps: None,
        };
        let mut w = FluidWorld {
            params,
            kernel,
            fluid,
            boundary_source: boundary,
            boundary: sorted,
            body_com: vec![Vec3::zeros(); bodies],
            body_forces: vec![[nalgebra::Vector3::zeros(); 2]; bodies],
            body_moves: vec![true; bodies],
            dfsph: None,
            pending_impulse: Vec::new(),
            grid,
            lists: NeighbourLists::default(),
            domain_min,
            domain_max,
            escaped: 0,
            keys: Vec::new(),
            order: Vec::new(),
            vecs: Vec::new(),
            rho_sum: Vec::new(),
        };
        w.update_neighbours();
        w.compute_densities();
        w
    }

    /// Removes particles that left the domain, sorts the rest by cell and rebuilds the
    /// neighbour lists.
    pub fn update_neighbours(&mut self) {
        self.sort_particles();
        self.build_lists();
    }

    /// Neighbour lists of the active particles (all without individual steps), and
    /// their summed densities; inactive ones get empty lists and keep their density
    /// (see [`Self::compute_densities`]). Under continuity density the sums go aside,
    /// as the cap of the integrated densities ([`Self::compute_densities`]).
    pub fn build_lists(&mut self) {
        let h = self.params.h;
        let f = &mut self.fluid;
        let active = f.steps.as_ref().map(|s| &s.active[..]);
        let rho = match self.params.density {
            Density::Summation => &mut f.rho,
            Density::Continuity { .. } => {
                self.rho_sum.resize(f.x.len(), 0.0);
                &mut self.rho_sum
            }
        };
        let density =
            neighbours::DensitySum { kernel: self.kernel, mass: self.params.mass, psi: &self.boundary.psi, rho };
        self.lists.build(&f.x, &self.grid, &self.boundary.x, &self.boundary.grid, h, active, Some(density));
    }

    /// Switches to densities from the continuity equation with density diffusion
    /// `delta` ([`Density::Continuity`]; global steps only): every particle starts at
    /// the rest density, as a column released from rest is (the summed start would
    /// keep the free surface's kernel deficit for good, since the continuity equation
    /// only carries densities along).
    pub fn enable_continuity(&mut self, delta: Real) {
        assert!(
            self.fluid.steps.is_none() && self.dfsph.is_none(),
            "continuity density is WCSPH's, under global steps"
        );
        self.params.density = Density::Continuity { delta };
        self.fluid.rho.iter_mut().for_each(|r| *r = self.params.rho0);
        self.build_lists();
        self.compute_densities();
    }

    /// Switches individual time steps on: every particle active and unaged.
    pub fn enable_individual_steps(&mut self) {
        self.fluid.steps = Some(ParticleSteps::new(self.fluid.len()));
    }

    /// Switches to DFSPH: pressures start at zero, and the factors and pairs' gradients
    /// are computed for the current lists.
    pub fn enable_dfsph(&mut self, params: DfsphParams) {
        let n = self.fluid.len();
        self.fluid.p_rho2 = vec![0.0; n];
        self.fluid.kappa_v = vec![0.0; n];
        self.dfsph = Some(Dfsph::new(params));
        self.compute_densities();
    }

    /// Which particles are active in the coming step under individual steps
    /// ([`ParticleSteps::update_activity`]; particles must be sorted); all of them
    /// without. Returns the number of active particles.
    pub fn update_activity(&mut self, cond: &(dyn Fn(Real, Real) -> Real + Sync), all: bool) -> usize {
        let f = &mut self.fluid;
        let Some(st) = f.steps.as_mut() else { return f.len() };
        st.update_activity(&f.x, &f.v, &f.a, &self.grid, &self.boundary, &self.body_moves, cond, all)
    }

    /// Brings the world up to date after bodies were added, removed or placed by hand
    /// (between steps): fluid particles for which `remove` holds are taken out (where a
    /// body was spawned), the per-body arrays are sized to `body_moves` (one entry per
    /// body), the boundary is re-sorted, and every particle gets a fresh neighbour
    /// list, density and (under individual steps) a force pass in the coming step.
    /// Returns the number of fluid particles removed.
    pub fn edited(&mut self, body_moves: Vec<bool>, remove: &(dyn Fn(&Vec3) -> bool + Sync)) -> usize {
        let keep: Vec<u32> =
            (0..self.fluid.len() as u32).into_par_iter().filter(|&i| !remove(&self.fluid.x[i as usize])).collect();
        let removed = self.fluid.len() - keep.len();
        if removed > 0 {
            self.fluid.permute(&keep, &mut self.vecs, &mut self.keys);
        }
        let n = body_moves.len();
        self.body_moves = body_moves;
        self.body_com.resize(n, Vec3::zeros());
        self.body_forces.resize(n, [nalgebra::Vector3::zeros(); 2]);
        self.boundary.resort(&self.boundary_source);
        self.sort_particles();
        self.update_activity(&|_, _| 0.0, true);
        self.build_lists();
        self.compute_densities();
        removed
    }

    /// Removes particles that left the domain and sorts the rest by cell.
    pub fn sort_particles(&mut self) {
        let (lo, hi) = (self.domain_min, self.domain_max);
        let grid = &self.grid;
        self.fluid
            .x
            .par_iter()
            .map(|p| {
                let inside = (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]);
                if inside {
                    grid.cell_of(p)
                } else {
                    DROP
                }
            })
            .collect_into_vec(&mut self.keys);
        if self.grid.resort(&self.keys, &mut self.order) {
            self.escaped += (self.fluid.len() - self.order.len()) as u64;
            self.fluid.permute(&self.order, &mut self.vecs, &mut self.keys);
        }
    }

    /// Re-sorts the boundary after the coupling moved bodies' particles in
    /// `boundary_source`.
    pub fn rebuild_boundary(&mut self) {
        assert!(
            self.boundary_source.x.len() == self.boundary.len(),
            "the boundary's source was released (no body moves), so it cannot be re-sorted"
        );
        self.boundary.resort(&self.boundary_source);
    }

    /// Frees the boundary's unsorted copy when no body moves (`body_moves`): the sorted
    /// particles are all the passes read, and the copy is only needed to re-sort
    /// moving bodies' particles.
    pub fn release_static_boundary_source(&mut self) {
        if !self.body_moves.iter().any(|&m| m) {
            self.boundary_source = BoundarySource::default();
            self.boundary.release_resort_state();
        }
    }

    /// Under WCSPH, pressures, and the densities of inactive particles (see
    /// [`wcsph::compute_densities`]); the active ones were summed by [`Self::build_lists`].
    /// Under DFSPH, what the solves need of the new lists ([`Dfsph::prepare`]).
    ///
    /// Under continuity density each particle's integrated density is first capped at
    /// [`CONTINUITY_CAP`] times its summed one, or at rest density where that is less
    /// (a cap below rest would stay with the particle as a deficit when it rejoins the
    /// bulk: measured, the Lobovsky front then lagged 20 %). Where the kernel is full the two agree
    /// to the summation's noise (0.1-0.5 %), so the cap does not bite; where it is not
    /// (the free surface, a splash) the integrated density means nothing, and uncapped
    /// it ran away: a lone particle sliding into a wall kept adding its approach to
    /// its density (1208 kg/m^3, 230 kPa, in the Lobovsky dam break) until its
    /// repulsion passed the speed of sound within a step.
    pub fn compute_densities(&mut self) {
        if let Density::Continuity { .. } = self.params.density {
            let (sum, rho0) = (&self.rho_sum, self.params.rho0);
            self.fluid
                .rho
                .par_iter_mut()
                .zip(sum.par_iter())
                .for_each(|(r, s)| *r = r.min((CONTINUITY_CAP * s).max(rho0)));
        }
        let inputs = solve_inputs(&self.lists, &self.boundary, &self.params);
        match self.dfsph.as_mut() {
            Some(d) => d.prepare(&self.fluid, &self.kernel, inputs),
            None => wcsph::compute_densities(&mut self.fluid, self.params),
        }
    }

    /// DFSPH's constant-density solve for a step of `dt` (after [`Self::predict_velocities`]):
    /// the fluid's forces on the bodies become those of the non-pressure pass, the
    /// solve's pressures and the last divergence-free solve's impulse over `dt`.
    /// `None` under WCSPH.
    pub fn solve_density(&mut self, dt: Real) -> Option<Solve> {
        let d = self.dfsph.as_mut()?;
        let inputs = solve_inputs(&self.lists, &self.boundary, &self.params);
        let out = d.density_solve(&mut self.fluid, dt, inputs);
        let forces = d.reactions(d.last_pressures(), inputs, &self.body_com);
        let impulse = std::mem::take(&mut self.pending_impulse);
        for (b, f) in self.body_forces.iter_mut().enumerate() {
            for (c, r) in f.iter_mut().enumerate() {
                *r += forces.get(b).map_or(nalgebra::Vector3::zeros(), |x| x[c]);
                *r += impulse.get(b).map_or(nalgebra::Vector3::zeros(), |x| x[c] / dt as f64);
            }
        }
        Some(out)
    }

    /// DFSPH's divergence-free solve for the velocities at the end of a step of `dt`
    /// (after the lists and [`Self::compute_densities`] of the new positions); its
    /// impulse on the bodies is kept for the next step. `None` under WCSPH.
    pub fn solve_divergence(&mut self, dt: Real) -> Option<Solve> {
        let d = self.dfsph.as_mut()?;
        let inputs = solve_inputs(&self.lists, &self.boundary, &self.params);
        let out = d.divergence_solve(&mut self.fluid, dt, inputs);
        let mut impulse = d.reactions(&self.fluid.kappa_v, inputs, &self.body_com);
        for f in &mut impulse {
            f[0] *= dt as f64;
            f[1] *= dt as f64;
        }
        self.pending_impulse = impulse;
        Some(out)
    }

    /// The impulse of the last divergence-free solve on body `body` that the body has
    /// not yet received (it does in the next step; zero under WCSPH).
    pub fn pending_body_impulse(&self, body: usize) -> [f64; 3] {
        self.pending_impulse.get(body).map_or([0.0; 3], |f| [f[0].x, f[0].y, f[0].z])
    }

    /// v += dt a: the predicted velocities of DFSPH (the non-pressure accelerations).
    pub fn predict_velocities(&mut self, dt: Real) {
        let f = &mut self.fluid;
        f.v.par_iter_mut().zip(f.a.par_iter()).for_each(|(v, a)| *v += a * dt);
    }

    /// x += dt v: DFSPH's move after the constant-density solve.
    pub fn advance_positions(&mut self, dt: Real) {
        let f = &mut self.fluid;
        f.x.par_iter_mut().zip(f.v.par_iter()).for_each(|(x, v)| *x += v * dt);
    }

    /// Accelerations (see [`wcsph::compute_accelerations`]); under DFSPH without the
    /// pressure terms, which its solves replace.
    pub fn compute_accelerations(&mut self) {
        let inputs = wcsph::ForceInputs {
            kernel: self.kernel,
            params: self.params,
            lists: &self.lists,
            boundary: &self.boundary,
            body_com: &self.body_com,
            pressure: self.dfsph.is_none(),
        };
        self.body_forces = wcsph::compute_accelerations(&mut self.fluid, inputs);
    }

    /// Semi-implicit Euler: v += dt a, then x += dt v (and rho += dt drho/dt under
    /// continuity density, with the rate of the same force pass).
    ///
    /// Under individual steps every particle moves as if it took one step of
    /// dt' = age + dt from its last force pass with its last acceleration (the paper's
    /// eq. 20: v = v_last + dt' a, x = x_last + dt' v). Written incrementally, from the
    /// state at t: v += dt a, x += dt v + age dt a; active particles have age 0 and take
    /// the plain step.
    pub fn integrate(&mut self, dt: Real) {
        let f = &mut self.fluid;
        let Some(st) = f.steps.as_mut() else {
            f.v.par_iter_mut().zip(f.x.par_iter_mut()).zip(f.a.par_iter()).for_each(|((v, x), a)| {
                *v += a * dt;
                *x += *v * dt;
            });
            if let Density::Continuity { .. } = self.params.density {
                // No lower than a lone particle's summed density, m W(0): a particle
                // flying apart from its neighbours could otherwise thin towards zero,
                // where the viscosity's 1 / (rho_i + rho_j) and the boundary friction's
                // 1 / rho_i grow without bound. A guard: no run measured here reached
                // it (the Lobovsky blow-up was a density running up, which the cap in
                // `compute_densities` stops).
                let floor = self.params.mass * self.kernel.w(0.0);
                f.rho.par_iter_mut().zip(f.drho.par_iter()).for_each(|(r, d)| *r = (*r + d * dt).max(floor));
            }
            return;
        };
        st.integrate(&mut f.x, &mut f.v, &f.a, dt);
    }

    /// Multiplies every velocity by `factor` (damping while settling).
    pub fn scale_velocities(&mut self, factor: Real) {
        self.fluid.v.par_iter_mut().for_each(|v| *v *= factor);
    }

    /// The box around every fluid particle (lowest and highest coordinates), `None`
    /// without fluid.
    pub fn fluid_bounds(&self) -> Option<(Vec3, Vec3)> {
        let x = &self.fluid.x;
        let empty = || (Vec3::repeat(Real::INFINITY), Vec3::repeat(Real::NEG_INFINITY));
        let (lo, hi) = x
            .par_iter()
            // A pass of a few microseconds: tasks of a few thousand particles.
            .with_min_len(8192)
            .fold(empty, |(lo, hi), p| (lo.inf(p), hi.sup(p)))
            .reduce(empty, |a, b| (a.0.inf(&b.0), a.1.sup(&b.1)));
        (!x.is_empty()).then_some((lo, hi))
    }

    /// Largest particle speed (exact for any thread count: max is associative).
    pub fn max_speed(&self) -> Real {
        self.fluid.v.par_iter().map(|v| v.norm()).reduce(|| 0.0, Real::max)
    }

    /// Largest acceleration magnitude from the last force pass; NaN if any
    /// acceleration is NaN (`Real::max` would skip it), so one pass also tells
    /// whether [`Self::first_non_finite_accel`] needs to look.
    pub fn max_accel(&self) -> Real {
        let nan_max = |a: Real, b: Real| if a.is_nan() || b.is_nan() { Real::NAN } else { a.max(b) };
        self.fluid.a.par_iter().map(|a| a.norm()).reduce(|| 0.0, nan_max)
    }

    /// Largest speed after a step of `dt` with the current accelerations.
    pub fn max_speed_after(&self, dt: Real) -> Real {
        let f = &self.fluid;
        f.v.par_iter().zip(&f.a).map(|(v, a)| (v + a * dt).norm()).reduce(|| 0.0, Real::max)
    }

    /// Index of a particle with a non-finite acceleration, if any.
    pub fn first_non_finite_accel(&self) -> Option<usize> {
        self.fluid.a.par_iter().position_first(|a| !a.iter().all(|c| c.is_finite()))
    }

    /// Largest compression rho / rho0 - 1 (NaN if any density is NaN) and the density
    /// that has it. Densities below rest are the free surface's kernel deficit, not an
    /// error.
    pub fn max_compression(&self) -> (f64, f64) {
        let rho0 = self.params.rho0 as f64;
        self.fluid.rho.par_iter().map(|&r| (r as f64 / rho0 - 1.0, r as f64)).reduce(
            || (0.0, rho0),
            |a, b| {
                if a.0.is_nan() {
                    a
                } else if b.0.is_nan() || b.0 > a.0 {
                    b
                } else {
                    a
                }
            },
        )
    }

    /// Index of a particle with a non-finite position, velocity or density, if any.
    pub fn first_non_finite(&self) -> Option<usize> {
        (0..self.fluid.len()).into_par_iter().find_first(|&i| !self.fluid.is_finite_at(i))
    }
}

/// What DFSPH's passes read of a world (its fields, so that the solver may be borrowed
/// mutably beside them).
fn solve_inputs<'a>(lists: &'a NeighbourLists, boundary: &'a BoundaryParticles, p: &WcsphParams) -> SolveInputs<'a> {
    SolveInputs { lists, boundary, rho0: p.rho0, mass: p.mass, h: p.h }
}
