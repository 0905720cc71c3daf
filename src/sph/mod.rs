//! The SPH fluid: kernel, neighbour grid, particle state and WCSPH with Akinci
//! boundaries. It imports nothing else of the crate, and never rapier or ROS.

pub mod boundary_akinci2012;
pub mod grid;
pub mod interpolation;
pub mod kernel;
pub mod neighbours;
pub mod wcsph;

use boundary_akinci2012::{BoundaryParticles, BoundarySource};
use grid::{Grid, DROP};
use kernel::CubicSpline;
use neighbours::NeighbourLists;
use rayon::prelude::*;
pub use wcsph::WcsphParams;

/// Grid cells per support radius of the fluid's grid (see [`grid`]).
pub const GRID_REACH: usize = 2;
/// Grid cells per support radius of the boundary's grid. Boundary particles lie on
/// surfaces, so most fluid particles find no boundary cell near them: cells of h
/// answer that with 9 ranges instead of 25, and take an eighth of the memory
/// (measured: the two dense grids were an eighth of the peak memory at 1M particles).
pub const BOUNDARY_GRID_REACH: usize = 1;

/// Scalar type of particle data.
pub type Real = f32;
/// 3-vector of particle data.
pub type Vec3 = nalgebra::Vector3<Real>;

/// Fluid particles as a struct of arrays, kept sorted by grid cell.
#[derive(Debug, Clone, Default)]
pub struct FluidParticles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    /// Accelerations of the step's force pass. Under global steps they are the step's
    /// own: the sort that ends the step uses this array as its scratch (see
    /// [`Self::permute`]), so between steps it holds no accelerations. Under individual
    /// steps they are kept, since an inactive particle moves with its last one.
    pub a: Vec<Vec3>,
    pub rho: Vec<Real>,
    /// Pressure from the equation of state, unclamped, over density squared: p / rho^2,
    /// the form the pressure force uses per pair (see [`Self::pressure`]).
    pub p_rho2: Vec<Real>,
    /// Stable identity of each particle across reorderings.
    pub id: Vec<u32>,
    /// Per-particle step state, under individual time steps only.
    pub steps: Option<ParticleSteps>,
}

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
    pub last_dt: Real,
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

impl FluidParticles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Pressure of particle `i`, unclamped.
    #[inline(always)]
    pub fn pressure(&self, i: usize) -> Real {
        self.p_rho2[i] * self.rho[i] * self.rho[i]
    }
    /// Whether particle `i` has a finite position, velocity and density.
    #[inline]
    pub fn is_finite_at(&self, i: usize) -> bool {
        self.x[i].iter().all(|c| c.is_finite()) && self.v[i].iter().all(|c| c.is_finite()) && self.rho[i].is_finite()
    }
    /// Puts the particles in `order` (old indices), through kept buffers instead of a
    /// fresh array per field: a fresh array per field and step would be mapped and
    /// zero-filled by the kernel page by page, at 1M particles some 10,000 page faults
    /// per step, 7 % of a 2-thread step (measured: with glibc's mmap threshold raised,
    /// which keeps freed arrays on the heap, 0.226 against 0.242 us per particle-step).
    /// The 3-vectors are swapped in turn with a scratch array: under global steps `a`
    /// itself (its accelerations are spent, see its field; that saves 12 bytes per
    /// particle at the memory peak), else `vecs`. The 4-byte and smaller values go
    /// through `words` and are copied back.
    fn permute(&mut self, order: &[u32], vecs: &mut Vec<Vec3>, words: &mut Vec<u32>) {
        fn vec3s(v: &mut Vec<Vec3>, order: &[u32], scratch: &mut Vec<Vec3>) {
            order.par_iter().map(|&i| v[i as usize]).collect_into_vec(scratch);
            std::mem::swap(v, scratch);
        }
        fn words_of<T: Word>(v: &mut Vec<T>, order: &[u32], scratch: &mut Vec<u32>) {
            order.par_iter().map(|&i| v[i as usize].to_word()).collect_into_vec(scratch);
            v.truncate(order.len());
            v.par_iter_mut().zip(scratch.par_iter()).for_each(|(v, &w)| *v = T::from_word(w));
        }
        if self.steps.is_some() {
            vec3s(&mut self.x, order, vecs);
            vec3s(&mut self.v, order, vecs);
            vec3s(&mut self.a, order, vecs);
        } else {
            vec3s(&mut self.x, order, &mut self.a);
            vec3s(&mut self.v, order, &mut self.a);
            self.a.resize(order.len(), Vec3::zeros());
        }
        words_of(&mut self.rho, order, words);
        words_of(&mut self.p_rho2, order, words);
        words_of(&mut self.id, order, words);
        if let Some(s) = &mut self.steps {
            words_of(&mut s.age, order, words);
            words_of(&mut s.drho, order, words);
            words_of(&mut s.active, order, words);
        }
    }
}

/// A particle value that fits in 32 bits, for [`FluidParticles::permute`]'s buffer.
trait Word: Copy + Send + Sync {
    fn to_word(self) -> u32;
    fn from_word(w: u32) -> Self;
}

impl Word for f32 {
    fn to_word(self) -> u32 {
        self.to_bits()
    }
    fn from_word(w: u32) -> f32 {
        f32::from_bits(w)
    }
}

impl Word for u32 {
    fn to_word(self) -> u32 {
        self
    }
    fn from_word(w: u32) -> u32 {
        w
    }
}

impl Word for bool {
    fn to_word(self) -> u32 {
        self as u32
    }
    fn from_word(w: u32) -> bool {
        w != 0
    }
}

/// The whole SPH state: fluid, boundary, grid and neighbour lists.
#[derive(Debug, Clone)]
pub struct FluidWorld {
    pub params: WcsphParams,
    pub kernel: CubicSpline,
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
    pub grid: Grid,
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
}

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
            .filter(|&&b| b != boundary_akinci2012::STATIC)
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
            grid,
            lists: NeighbourLists::default(),
            domain_min,
            domain_max,
            escaped: 0,
            keys: Vec::new(),
            order: Vec::new(),
            vecs: Vec::new(),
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
    /// (see [`Self::compute_densities`]).
    pub fn build_lists(&mut self) {
        let h = self.params.h;
        let f = &mut self.fluid;
        let active = f.steps.as_ref().map(|s| &s.active[..]);
        let density = neighbours::DensitySum {
            kernel: self.kernel,
            mass: self.params.mass,
            psi: &self.boundary.psi,
            rho: &mut f.rho,
        };
        self.lists.build(&f.x, &self.grid, &self.boundary.x, &self.boundary.grid, h, active, Some(density));
    }

    /// Switches individual time steps on: every particle active and unaged.
    pub fn enable_individual_steps(&mut self) {
        self.fluid.steps = Some(ParticleSteps::new(self.fluid.len()));
    }

    /// Decides which particles are active in the coming step (individual steps only;
    /// particles must be sorted). Particle j's own condition is `cond(|v_j|, |a_j|)`;
    /// particle i's step dt_i is the smallest condition within the 3 x 3 x 3 coarse
    /// cells (h wide) around it, a superset of its neighbours, and 0 near a moving
    /// body's boundary particles (`body_moves`), whose force sums need every fluid neighbour's
    /// current terms. As in the paper, i is active once dt_i has passed since its last
    /// force pass (t_last + dt_i <= t), so its step is between dt_i and dt_i plus one
    /// system step; the individual CFL numbers are half the global ones for that.
    /// `all` forces every particle active. Returns the number of active particles.
    pub fn update_activity(&mut self, cond: &(dyn Fn(Real, Real) -> Real + Sync), all: bool) -> usize {
        let Some(st) = self.fluid.steps.as_mut() else { return self.fluid.len() };
        let (v, a) = (&self.fluid.v, &self.fluid.a);
        let n = v.len();
        st.active.resize(n, true);
        if all {
            st.active.iter_mut().for_each(|x| *x = true);
        } else {
            (0..n).into_par_iter().map(|i| cond(v[i].norm(), a[i].norm())).collect_into_vec(&mut st.cond);
            self.grid.coarse_min(&st.cond, &mut st.coarse);
            for (x, &b) in self.boundary.x.iter().zip(&self.boundary.body) {
                if b != boundary_akinci2012::STATIC && self.body_moves.get(b as usize).is_none_or(|&m| m) {
                    st.coarse[self.grid.coarse_of(x)] = 0.0;
                }
            }
            self.grid.coarse_dilate_min(&mut st.coarse, &mut st.coarse_tmp);
            let (grid, x, coarse, age) = (&self.grid, &self.fluid.x, &st.coarse, &st.age);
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

    /// Pressures, and the densities of inactive particles (see
    /// [`wcsph::compute_densities`]); the active ones were summed by [`Self::build_lists`].
    pub fn compute_densities(&mut self) {
        wcsph::compute_densities(self);
    }

    /// Accelerations (see [`wcsph::compute_accelerations`]).
    pub fn compute_accelerations(&mut self) {
        wcsph::compute_accelerations(self);
    }

    /// Semi-implicit Euler: v += dt a, then x += dt v.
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
            return;
        };
        st.last_dt = dt;
        f.v.par_iter_mut()
            .zip(f.x.par_iter_mut())
            .zip(f.a.par_iter())
            .zip(st.age.par_iter_mut().zip(&st.active))
            .for_each(|(((v, x), a), (age, &active))| {
                let aged = if active { 0.0 } else { *age };
                *v += a * dt;
                *x += *v * dt + a * (aged * dt);
                *age = aged + dt;
            });
    }

    /// Multiplies every velocity by `factor` (damping while settling).
    pub fn scale_velocities(&mut self, factor: Real) {
        self.fluid.v.par_iter_mut().for_each(|v| *v *= factor);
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

/// Sums `f(i)` over `0..n` in fixed chunks so the result does not depend on the
/// thread count (floating-point addition is not associative).
pub fn deterministic_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    const CHUNK: usize = 4096;
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    parts.iter().sum()
}
