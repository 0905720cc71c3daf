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

/// Grid cells per support radius (see [`grid`]).
pub const GRID_REACH: usize = 2;

/// Scalar type of particle data.
pub type Real = f32;
/// 3-vector of particle data.
pub type Vec3 = nalgebra::Vector3<Real>;

/// Fluid particles as a struct of arrays, kept sorted by grid cell.
#[derive(Debug, Clone, Default)]
pub struct FluidParticles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub a: Vec<Vec3>,
    pub rho: Vec<Real>,
    /// Pressure from the equation of state, unclamped.
    pub p: Vec<Real>,
    /// Stable identity of each particle across reorderings.
    pub id: Vec<u32>,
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
    /// Whether particle `i` has a finite position, velocity and density.
    #[inline]
    pub fn is_finite_at(&self, i: usize) -> bool {
        self.x[i].iter().all(|c| c.is_finite()) && self.v[i].iter().all(|c| c.is_finite()) && self.rho[i].is_finite()
    }
    fn permute(&mut self, order: &[u32]) {
        fn gather<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32]) {
            *v = order.par_iter().map(|&i| v[i as usize]).collect();
        }
        gather(&mut self.x, order);
        gather(&mut self.v, order);
        gather(&mut self.a, order);
        gather(&mut self.rho, order);
        gather(&mut self.p, order);
        gather(&mut self.id, order);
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
    pub grid: Grid,
    pub lists: NeighbourLists,
    /// Particles outside `domain_min..domain_max` are removed and counted here.
    pub domain_min: Vec3,
    pub domain_max: Vec3,
    /// Fluid particles removed for leaving the domain.
    pub escaped: u64,
    keys: Vec<u32>,
    order: Vec<u32>,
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
        let sorted = BoundaryParticles::sorted(&boundary, grid.clone());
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
            p: vec![0.0; n],
            id: (0..n as u32).collect(),
        };
        let mut w = FluidWorld {
            params,
            kernel,
            fluid,
            boundary_source: boundary,
            boundary: sorted,
            body_com: vec![Vec3::zeros(); bodies],
            body_forces: vec![[nalgebra::Vector3::zeros(); 2]; bodies],
            grid,
            lists: NeighbourLists::default(),
            domain_min,
            domain_max,
            escaped: 0,
            keys: Vec::new(),
            order: Vec::new(),
        };
        w.update_neighbours();
        w.compute_densities();
        w
    }

    /// Removes particles that left the domain, sorts the rest by cell and rebuilds the
    /// neighbour lists.
    pub fn update_neighbours(&mut self) {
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
        self.grid.sort(&self.keys, &mut self.order);
        self.escaped += (self.fluid.len() - self.order.len()) as u64;
        self.fluid.permute(&self.order);
        let h = self.params.h;
        self.lists.build(&self.fluid.x, &self.grid, &self.boundary.x, &self.boundary.grid, h);
    }

    /// Re-sorts the boundary after the coupling moved bodies' particles in
    /// `boundary_source`.
    pub fn rebuild_boundary(&mut self) {
        self.boundary.resort(&self.boundary_source);
    }

    /// Densities and pressures (see [`wcsph::compute_densities`]).
    pub fn compute_densities(&mut self) {
        wcsph::compute_densities(self);
    }

    /// Accelerations (see [`wcsph::compute_accelerations`]).
    pub fn compute_accelerations(&mut self) {
        wcsph::compute_accelerations(self);
    }

    /// Semi-implicit Euler: v += dt a, then x += dt v.
    pub fn integrate(&mut self, dt: Real) {
        self.fluid.v.par_iter_mut().zip(self.fluid.x.par_iter_mut()).zip(self.fluid.a.par_iter()).for_each(
            |((v, x), a)| {
                *v += a * dt;
                *x += *v * dt;
            },
        );
    }

    /// Multiplies every velocity by `factor` (damping while settling).
    pub fn scale_velocities(&mut self, factor: Real) {
        self.fluid.v.par_iter_mut().for_each(|v| *v *= factor);
    }

    /// Largest particle speed (exact for any thread count: max is associative).
    pub fn max_speed(&self) -> Real {
        self.fluid.v.par_iter().map(|v| v.norm()).reduce(|| 0.0, Real::max)
    }

    /// Largest acceleration magnitude from the last force pass.
    pub fn max_accel(&self) -> Real {
        self.fluid.a.par_iter().map(|a| a.norm()).reduce(|| 0.0, Real::max)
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
