//! Boundary particles after Akinci, Ihmsen, Akinci, Solenthaler and Teschner (2012),
//! "Versatile rigid-fluid coupling for incompressible SPH", ACM TOG 31(4).
//!
//! Each boundary particle k carries the volume V_k = 1 / sum_k' W_kk' over the boundary
//! particles around it (itself included; their eq. 4), which corrects for uneven
//! sampling, and contributes Psi_k = rho0 V_k to fluid densities (their eq. 5). Their
//! pressure and friction terms are in [`super::wcsph`] (METHOD.md section 3).

use crate::grid::Grid;
use crate::kernel::CubicSpline;
use crate::Vec3;
use rayon::prelude::*;

/// Marks a boundary particle that belongs to no moving body (the static container).
pub const STATIC: u32 = u32::MAX;

/// Force and torque on each of `bodies` bodies, summed from per-block partial sums in
/// block order, so that the totals do not depend on the thread count.
pub fn sum_body_forces(
    per_block: Vec<Vec<[nalgebra::Vector3<f64>; 2]>>,
    bodies: usize,
) -> Vec<[nalgebra::Vector3<f64>; 2]> {
    let mut total = vec![[nalgebra::Vector3::zeros(); 2]; bodies];
    for blk in per_block {
        for (t, f) in total.iter_mut().zip(blk) {
            t[0] += f[0];
            t[1] += f[1];
        }
    }
    total
}

/// Psi_k = rho0 V_k of each of `points`, all of one body: V_k = 1 / sum_k' W_kk' over
/// that body's particles only, so a body's volumes do not change as it moves.
pub fn akinci_psi(points: &[Vec3], kernel: &CubicSpline, rho0: f32) -> Vec<f32> {
    if points.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = points.iter().fold((points[0], points[0]), |(l, h), p| (l.inf(p), h.sup(p)));
    let h = kernel.support();
    // A dense grid over the samples' box, unless the box is mostly empty space (a link
    // placed far from the others): then cells are hashed, so that memory follows the
    // samples (`fluidrig bench fuzz` found a URDF whose dense grid the allocator could
    // not give). Both sum the same neighbours; the dense grid's order is kept where
    // it fits, so no scene's result changes.
    let cells: f64 = (0..3).map(|a| (((hi[a] - lo[a]) / h) as f64 + 3.0).max(1.0)).product();
    if !(cells <= (64.0 * points.len() as f64).max(1e6)) {
        return akinci_psi_sparse(points, kernel, rho0);
    }
    let mut grid = Grid::new(lo - Vec3::repeat(h), hi + Vec3::repeat(h), h, 1);
    let keys: Vec<u32> = points.iter().map(|p| grid.cell_of(p)).collect();
    let mut order = Vec::new();
    grid.sort(&keys, &mut order);
    let sorted: Vec<Vec3> = order.iter().map(|&i| points[i as usize]).collect();
    let h2 = h * h;
    let psi_sorted: Vec<f32> = sorted
        .par_iter()
        .map(|xk| {
            let mut sum = 0.0f32;
            grid.for_each_range(xk, |r| {
                for xl in &sorted[r] {
                    let r2 = (xk - xl).norm_squared();
                    if r2 < h2 {
                        sum += kernel.w(r2.sqrt());
                    }
                }
            });
            rho0 / sum
        })
        .collect();
    let mut psi = vec![0.0; points.len()];
    for (k, &i) in order.iter().enumerate() {
        psi[i as usize] = psi_sorted[k];
    }
    psi
}

/// [`akinci_psi`] with hashed cells of side h: memory proportional to the samples
/// however far apart they lie.
fn akinci_psi_sparse(points: &[Vec3], kernel: &CubicSpline, rho0: f32) -> Vec<f32> {
    use std::collections::HashMap;
    let h = kernel.support();
    let cell = |p: &Vec3| [0, 1, 2].map(|a| (p[a] / h).floor() as i64);
    let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        cells.entry(cell(p)).or_default().push(i as u32);
    }
    let h2 = h * h;
    points
        .par_iter()
        .map(|xk| {
            let c = cell(xk);
            let mut sum = 0.0f32;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let key = [c[0].saturating_add(dx), c[1].saturating_add(dy), c[2].saturating_add(dz)];
                        for &l in cells.get(&key).map_or(&[][..], |v| v.as_slice()) {
                            let r2 = (xk - points[l as usize]).norm_squared();
                            if r2 < h2 {
                                sum += kernel.w(r2.sqrt());
                            }
                        }
                    }
                }
            }
            rho0 / sum
        })
        .collect()
}

/// Boundary particles in source order: the static container first, then each body's
/// samples; the coupling rewrites the moving ones' positions and velocities each step.
#[derive(Debug, Clone, Default)]
pub struct BoundarySource {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub psi: Vec<f32>,
    /// Body index of each particle, or [`STATIC`].
    pub body: Vec<u32>,
}

impl BoundarySource {
    /// Appends particles of one body (or [`STATIC`]) with their Psi; returns their range.
    pub fn push(&mut self, x: &[Vec3], psi: &[f32], body: u32) -> std::ops::Range<usize> {
        let start = self.x.len();
        self.x.extend_from_slice(x);
        self.v.extend(std::iter::repeat_n(Vec3::zeros(), x.len()));
        self.psi.extend_from_slice(psi);
        self.body.extend(std::iter::repeat_n(body, x.len()));
        start..self.x.len()
    }
}

/// Boundary particles sorted by cell, as the fluid passes read them.
#[derive(Debug, Clone)]
pub struct BoundaryParticles {
    /// World positions.
    pub x: Vec<Vec3>,
    /// Velocity of the surface at each particle.
    pub v: Vec<Vec3>,
    /// Psi_k = rho0 V_k.
    pub psi: Vec<f32>,
    /// Body index, or [`STATIC`].
    pub body: Vec<u32>,
    /// The grid the particles are sorted into.
    pub grid: Grid,
    /// The source index of each sorted particle, and scratch for the next re-sort
    /// (kept while bodies move, see [`Self::release_resort_state`]).
    order: Vec<u32>,
    keys: Vec<u32>,
    moves: Vec<u32>,
}

impl BoundaryParticles {
    /// `src` sorted into `grid`.
    pub fn sorted(src: &BoundarySource, grid: Grid) -> Self {
        let mut b = BoundaryParticles {
            x: Vec::new(),
            v: Vec::new(),
            psi: Vec::new(),
            body: Vec::new(),
            grid,
            order: Vec::new(),
            keys: Vec::new(),
            moves: Vec::new(),
        };
        b.resort(src);
        b
    }

    /// Sorts `src` again into the same grid, reusing this set's storage (once a step
    /// while bodies move). From the last sort's order: only the particles that changed
    /// cell, a moving body's few, are sorted again ([`Grid::resort`]), so the static
    /// walls cost one pass, not a sort. Within a cell the particles keep the order they
    /// had (the source order at the first sort, or after the set changed size).
    pub fn resort(&mut self, src: &BoundarySource) {
        let n = src.x.len();
        if self.order.len() != n {
            self.order.clear();
            self.order.extend(0..n as u32);
        }
        let grid = &self.grid;
        self.order.par_iter().map(|&i| grid.cell_of(&src.x[i as usize])).collect_into_vec(&mut self.keys);
        fn gather<T: Copy + Send + Sync>(dst: &mut Vec<T>, from: &[T], order: &[u32]) {
            order.par_iter().map(|&i| from[i as usize]).collect_into_vec(dst);
        }
        if self.grid.resort(&self.keys, &mut self.moves) {
            gather(&mut self.keys, &self.order, &self.moves);
            std::mem::swap(&mut self.order, &mut self.keys);
            gather(&mut self.psi, &src.psi, &self.order);
            gather(&mut self.body, &src.body, &self.order);
        }
        gather(&mut self.x, &src.x, &self.order);
        gather(&mut self.v, &src.v, &self.order);
    }

    /// Frees what only a re-sort needs (when no body moves, nothing is re-sorted).
    pub fn release_resort_state(&mut self) {
        self.order = Vec::new();
        self.keys = Vec::new();
        self.moves = Vec::new();
        self.grid.forget_order();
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
