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

/// How far behind a wall surface a flat sheet of boundary particles must lie so that
/// fluid on a cubic lattice of spacing `spacing`, its first layer half a spacing in
/// front of the surface, sees rho0 in that layer on average.
///
/// `sheet` is a flat patch of the wall's sampling in the plane z = 0, centred on the
/// origin and reaching at least h + 2 spacings from it. With V_k = 1 / sum W_kk' a
/// single sheet weighs like a thick slab of fluid: for h = 4 r a particle half a
/// spacing from a square grid sheet sees 1.55 rho0 (measured here), so the sheet sits
/// behind the surface (0.60 spacings for that grid). The density at the first layer,
/// averaged over 16 lateral positions of the lattice against the sheet, falls
/// monotonically with the offset: found by bisection.
pub fn wall_offset(kernel: &CubicSpline, spacing: f32, sheet: &[Vec3]) -> f32 {
    let h = kernel.support();
    let h2 = h * h;
    let reach = (h / spacing).ceil() as i32 + 1;
    // Akinci volumes of the sheet particles that matter: those within h of the centre
    // column, each summed over the whole patch.
    let near: Vec<(Vec3, f32)> = sheet
        .iter()
        .filter(|p| p.x * p.x + p.y * p.y < (h + spacing) * (h + spacing))
        .map(|p| {
            let sum: f32 =
                sheet.iter().map(|q| (p - q).norm_squared()).filter(|&d2| d2 < h2).map(|d2| kernel.w(d2.sqrt())).sum();
            (*p, 1.0 / sum)
        })
        .collect();
    let shifts: Vec<Vec3> =
        (0..16).map(|i| Vec3::new((i % 4) as f32 + 0.5, (i / 4) as f32 + 0.5, 0.0) * (spacing / 4.0)).collect();
    // Fluid part of the density (relative to rho0) at the first layer: the same for
    // every lateral shift of a lattice.
    let mut fluid = 0.0f32;
    for k in 0..=reach {
        for i in -reach..=reach {
            for j in -reach..=reach {
                let q = Vec3::new(i as f32 * spacing, j as f32 * spacing, k as f32 * spacing);
                fluid += kernel.w(q.norm());
            }
        }
    }
    let fluid = fluid * spacing.powi(3);
    let total = |offset: f32| -> f32 {
        let mut b = 0.0f32;
        for s in &shifts {
            let probe = Vec3::new(s.x, s.y, 0.5 * spacing + offset);
            for (p, v) in &near {
                let d = (probe - p).norm();
                if d < h {
                    b += v * kernel.w(d);
                }
            }
        }
        fluid + b / shifts.len() as f32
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
