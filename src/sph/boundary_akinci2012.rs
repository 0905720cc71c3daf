//! Boundary particles after Akinci, Ihmsen, Akinci, Solenthaler and Teschner (2012),
//! "Versatile rigid-fluid coupling for incompressible SPH", ACM TOG 31(4).
//!
//! Each boundary particle k carries the volume V_k = 1 / sum_k' W_kk' over the boundary
//! particles around it (itself included; their eq. 4), which corrects for uneven
//! sampling, and contributes Psi_k = rho0 V_k to fluid densities (their eq. 5). Their
//! pressure and friction terms are in [`super::wcsph`] (METHOD.md section 3).

use super::grid::Grid;
use super::kernel::CubicSpline;
use super::Vec3;
use rayon::prelude::*;

/// Boundary particles, sorted by cell, with their volumes.
#[derive(Debug, Clone)]
pub struct BoundaryParticles {
    /// World positions.
    pub x: Vec<Vec3>,
    /// Velocity of the surface at each particle (zero for the static container).
    pub v: Vec<Vec3>,
    /// Psi_k = rho0 V_k.
    pub psi: Vec<f32>,
    /// The grid the particles are sorted into.
    pub grid: Grid,
}

impl BoundaryParticles {
    /// Sorts `points` into `grid` and computes their Akinci volumes.
    pub fn new(points: Vec<Vec3>, mut grid: Grid, kernel: &CubicSpline, rho0: f32) -> Self {
        let keys: Vec<u32> = points.iter().map(|p| grid.cell_of(p)).collect();
        let mut order = Vec::new();
        grid.sort(&keys, &mut order);
        let x: Vec<Vec3> = order.iter().map(|&i| points[i as usize]).collect();
        let h2 = kernel.support() * kernel.support();
        let psi = x
            .par_iter()
            .map(|xk| {
                let mut sum = 0.0f32;
                grid.for_each_range(xk, |r| {
                    for xl in &x[r] {
                        let r2 = (xk - xl).norm_squared();
                        if r2 < h2 {
                            sum += kernel.w(r2.sqrt());
                        }
                    }
                });
                rho0 / sum
            })
            .collect();
        let v = vec![Vec3::zeros(); x.len()];
        BoundaryParticles { x, v, psi, grid }
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// How far behind a wall surface a flat sheet of boundary particles (spacing
/// `spacing`) must lie so that fluid on a lattice of the same spacing, its first layer
/// half a spacing in front of the surface, sees exactly rho0 in that layer.
///
/// With V_k = 1 / sum W_kk' a single sheet weighs as much as a thick slab of fluid:
/// for h = 4 r a particle half a spacing from the sheet sees 1.55 rho0 (measured
/// here), so the sheet must sit behind the surface (0.60 spacings for h = 4 r); the
/// fluid then fills the tank's nominal interior at rest density. Found by bisection
/// on the density at the first layer, which falls monotonically with the offset.
pub fn wall_offset(kernel: &CubicSpline, spacing: f32) -> f32 {
    let h = kernel.support();
    let reach = (h / spacing).ceil() as i32 + 1;
    let sheet: Vec<Vec3> = (-reach..=reach)
        .flat_map(|i| (-reach..=reach).map(move |j| Vec3::new(i as f32 * spacing, j as f32 * spacing, 0.0)))
        .collect();
    let volume = 1.0 / sheet.iter().map(|p| kernel.w(p.norm())).sum::<f32>();
    let probe = Vec3::new(0.0, 0.0, 0.5 * spacing);
    let mut fluid = 0.0f32;
    for k in 0..=reach {
        for p in &sheet {
            let q = Vec3::new(p.x, p.y, (k as f32 + 0.5) * spacing);
            fluid += kernel.w((probe - q).norm());
        }
    }
    // Densities relative to rho0: a lattice particle stands for spacing^3 of fluid.
    let fluid = fluid * spacing.powi(3);
    let total = |offset: f32| -> f32 {
        let behind = Vec3::new(0.0, 0.0, -offset);
        fluid + volume * sheet.iter().map(|p| kernel.w((probe - (p + behind)).norm())).sum::<f32>()
    };
    if total(0.0) <= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f32, h);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if total(mid) > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
