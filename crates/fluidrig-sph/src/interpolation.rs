//! Measurements of the fluid at points: pressure next to walls, water height, surge
//! front and global statistics. They read the state and never change it.

use crate::boundary_akinci2012::STATIC;
use crate::world::{deterministic_sum, FluidWorld};
use crate::{Real, Vec3};
use rayon::prelude::*;

/// A pressure sensor's face on a boundary sheet (see [`FluidWorld::sensor_pressure`]).
#[derive(Debug, Clone, Copy)]
pub struct SensorDisc {
    /// The face's centre, on the surface.
    pub centre: Vec3,
    /// The surface's unit normal into the fluid.
    pub normal: Vec3,
    /// The face's radius.
    pub radius: Real,
    /// Whose samples: [`STATIC`] for the tank's walls, else the body's index.
    pub owner: u32,
    /// The samples' depth behind the surface, lowest and highest, that belong to the
    /// face's sheet (a wall's sheet lies at its offset; a body's on its surface).
    pub depth: (Real, Real),
    /// The fluid's lattice spacing.
    pub spacing: Real,
    /// The face's surface, where it is a box's side (a tank wall: the interior): samples
    /// whose foot on the surface lies outside the box belong to the sheet beyond the
    /// surface's edge (below the floor, for a sensor next to it), which carries no load
    /// of the face.
    pub within: Option<(Vec3, Vec3)>,
}

/// Global statistics of the fluid.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FluidStats {
    /// Mean of |rho/rho0 - 1| over all particles (free-surface particles included).
    pub mean_density_error: f64,
    /// Max of |rho/rho0 - 1|.
    pub(crate) max_density_error: f64,
    /// Mean of max(rho/rho0 - 1, 0): compression only, the measure of incompressible
    /// solvers, blind to the kernel deficiency at the free surface.
    pub mean_compression: f64,
    /// Max of max(rho/rho0 - 1, 0).
    pub(crate) max_compression: f64,
    /// Kinetic energy, J.
    pub(crate) kinetic_energy_j: f64,
    /// Largest speed, m/s.
    pub max_speed_m_s: f64,
    /// Particles that left the domain so far.
    pub escaped: u64,
    /// Particles with a non-finite position, velocity or density.
    pub nan_count: u64,
}

/// The 2D cubic spline of support `support` at q = r / support, normalised over the
/// plane (sigma = 40 / (7 pi support^2)); zero for q >= 1.
fn disc_kernel(q: Real, support: Real) -> Real {
    if q >= 1.0 {
        return 0.0;
    }
    let sigma = 40.0 / (7.0 * std::f32::consts::PI * support * support);
    sigma * if q <= 0.5 { 6.0 * q * q * (q - 1.0) + 1.0 } else { 2.0 * (1.0 - q).powi(3) }
}

impl FluidWorld {
    /// Pressure at `x`, extrapolated from the fluid around it with the hydrostatic
    /// correction of Adami, Hu and Adams (2012), eq. 27:
    /// p(x) = [sum_j p_j W + g . sum_j rho_j (x - x_j) W] / sum_j W, which stays right at a
    /// wall where all the fluid lies on one side. Zero where no fluid is within h.
    pub fn pressure_at(&self, x: Vec3) -> f64 {
        let f = &self.fluid;
        let h2 = self.params.h * self.params.h;
        let g = self.params.gravity;
        let (mut sw, mut sp, mut sg) = (0.0f64, 0.0f64, 0.0f64);
        self.grid.for_each_range(&x, |r| {
            for j in r {
                let d = x - f.x[j];
                let r2 = d.norm_squared();
                if r2 < h2 {
                    let w = self.kernel.w(r2.sqrt()) as f64;
                    sw += w;
                    sp += self.params.fluid_pressure(f.pressure(j)) as f64 * w;
                    sg += (f.rho[j] * g.dot(&d)) as f64 * w;
                }
            }
        });
        if sw > 0.0 {
            ((sp + sg) / sw).max(0.0)
        } else {
            0.0
        }
    }

    /// Mean pressure of the fluid on a disc of a static wall: the disc's centre
    /// `centre` on the wall's inner surface, `normal` the wall's unit normal into the
    /// fluid, `radius`; the wall's boundary sheet lies `sheet_offset` behind its
    /// surface, its samples `spacing` apart or more.
    ///
    /// It is the load the solver's own pair forces put on the wall's samples, per unit
    /// of area: sample k takes F_k = sum_i m Psi_k M_i p_i / rho_i^2 grad W(x_i - x_k),
    /// with M_i the boundary pressure's multiple in the force on particle i (WCSPH: 2
    /// for p >= 0 and the adhesion below; DFSPH: `boundary_pressure`, over both solves'
    /// pressures). Weighted by a 2D cubic spline of support `radius` normalised over the
    /// wall's plane, sum_k w_k F_k . (-n) is the mean pressure, as long as the samples
    /// tile the wall evenly (Poisson-disk sheets do). Unlike [`Self::pressure_at`] it
    /// does not depend on the pressure the particles touching the wall hold, which
    /// under DFSPH's unmirrored boundary reads high (README, "Solvers"): in equilibrium
    /// the wall carries the fluid's weight, whatever the boundary model.
    pub fn wall_pressure(&self, centre: Vec3, normal: Vec3, radius: Real, sheet_offset: Real, spacing: Real) -> f64 {
        let b = &self.boundary;
        deterministic_sum(b.x.len(), |kk| {
            if b.body[kk] != STATIC {
                return 0.0;
            }
            let d = b.x[kk] - centre;
            let depth = -d.dot(&normal);
            if (depth - sheet_offset).abs() > 0.25 * spacing {
                return 0.0;
            }
            let q = (d + normal * depth).norm() / radius;
            if q >= 1.0 {
                return 0.0;
            }
            disc_kernel(q, radius) as f64 * self.sample_load(kk, normal)
        })
    }

    /// The load the fluid puts on boundary sample `kk` along `-normal` (N): the
    /// reaction of the solver's own pair forces (see [`Self::wall_pressure`]).
    fn sample_load(&self, kk: usize, normal: Vec3) -> f64 {
        let (f, b, k) = (&self.fluid, &self.boundary, &self.kernel);
        let prm = &self.params;
        let h2 = prm.h * prm.h;
        let dfsph = self.dfsph.as_ref().map(|d| d.params.boundary_pressure);
        let inv_rho0 = 1.0 / prm.rho0;
        let mut c = 0.0f64;
        self.grid.for_each_range(&b.x[kk], |r| {
            for i in r {
                let dd = f.x[i] - b.x[kk];
                let r2 = dd.norm_squared();
                if r2 < h2 {
                    let p = f.p_rho2[i];
                    let m = match dfsph {
                        Some(bp) => bp * (p + f.kappa_v.get(i).copied().unwrap_or(0.0) * inv_rho0),
                        None => prm.boundary_kappa(p),
                    };
                    c += (m * k.grad(dd, r2.sqrt()).dot(&-normal)) as f64;
                }
            }
        });
        (prm.mass * b.psi[kk]) as f64 * c
    }

    /// What a pressure transducer reads: the mean pressure over its face, a disc: the
    /// normal loads of the boundary samples under the face ([`Self::sample_load`])
    /// over their areas, both weighted with a 2D cubic spline of support `window` =
    /// max(face radius, the fluid spacing) about the face's centre, p = sum_k w_k L_k /
    /// sum_k w_k A_k. A face narrower than the spacing holds too few samples for a
    /// smooth load: the window is then the resolution's own limit.
    ///
    /// - A sample's area is A_k = 1 / sum_l W2(x_k - x_l) over the face's sheet within
    ///   two spacings (the 2D analogue of Akinci's volume), right for uneven sheets (a
    ///   body's Poisson-disk samples) and at a surface's edges.
    /// - Samples whose foot lies beyond the face's surface (`within`: below the floor,
    ///   for a sensor next to it) are left out, and the sum of weights is the window's
    ///   part on the surface (Shepard), so a face at an edge reads the mean of its own
    ///   samples, not a fraction of it.
    /// - Next to a tank's concave edge (a wall's face near the floor) a sample's
    ///   Akinci volume V_k = 1 / sum_l W_kl counts the samples of the surface across,
    ///   and of its own sheet beyond the edge, so it is smaller than on the open wall,
    ///   and with it the load the sample takes (Psi_k = rho0 V_k scales every pair
    ///   force): the fluid in the corner leans on both surfaces. The load of a tank
    ///   wall's sample is divided by its own sheet's share of that sum (the samples
    ///   within the face's surface; 1 on the open wall), the load it would take with the
    ///   volume its area has there. Measured in the settled `hydrostatic` tank (r =
    ///   2.5 mm, a side wall's face 0.15 to 0.8 spacings above the floor, against rho0 g
    ///   (H - z) with H from the floor's load): WCSPH -30, -29, -25, -19 % without it,
    ///   -9, -8, -6, -4 % with it; DFSPH -28, -27, -23, -16 % and -6, -5, -3, -1 %; from
    ///   1.5 spacings up the reading is unchanged (-0.2 % and +3.4 %). What is left near
    ///   the floor is the corner's fluid itself. A body's faces are read as they are.
    pub fn sensor_pressure(&self, s: &SensorDisc) -> f64 {
        let b = &self.boundary;
        let n = s.normal;
        let spacing = s.spacing;
        let window = s.radius.max(spacing);
        let area_reach = 2.0 * spacing;
        // A window sample's own-sheet neighbours, for its share below.
        let h = self.kernel.support();
        let reach = area_reach.max(h);
        // (sample, its foot's offset from the centre on the face's plane, distance)
        // for the face's sheet near the window.
        let foot = |kk: usize| -> Option<(usize, Vec3, Real)> {
            if b.body[kk] != s.owner {
                return None;
            }
            let d = b.x[kk] - s.centre;
            let depth = -d.dot(&n);
            if depth < s.depth.0 || depth > s.depth.1 {
                return None;
            }
            let t = d + n * depth;
            if let Some((lo, hi)) = s.within {
                let at = s.centre + t;
                let tol = 0.01 * spacing;
                if (0..3).any(|a| at[a] < lo[a] - tol || at[a] > hi[a] + tol) {
                    return None;
                }
            }
            let r = t.norm();
            (r < window + reach).then_some((kk, t, r))
        };
        let near: Vec<(usize, Vec3, Real)> = (0..b.x.len()).into_par_iter().filter_map(foot).collect();
        let (mut load, mut area) = (0.0f64, 0.0f64);
        for &(kk, t, r) in &near {
            let w = disc_kernel(r / window, window) as f64;
            if w == 0.0 {
                continue;
            }
            // In one pass over the sheet: its 2D sample density about the sample, and the
            // sheet's part of the sample's Akinci sum (for a tank wall's share, below).
            let wall = s.owner == STATIC;
            let (mut density, mut own): (Real, Real) = (0.0, 0.0);
            for &(l, u, _) in &near {
                density += disc_kernel((u - t).norm() / area_reach, area_reach);
                if wall {
                    let r = (b.x[l] - b.x[kk]).norm();
                    if r < h {
                        own += self.kernel.w(r);
                    }
                }
            }
            let share = if wall { (own * b.psi[kk] / self.params.rho0).min(1.0) } else { 1.0 };
            load += w * self.sample_load(kk, n) / share as f64;
            area += w / density as f64;
        }
        if area > 0.0 {
            load / area
        } else {
            0.0
        }
    }

    /// Free-surface height above `floor_z` at horizontal position (x, y): the top of the
    /// fluid column within one particle spacing of the vertical line, walked up from the
    /// floor and stopping at the first gap wider than h (so droplets above the surface
    /// do not count). Zero where the floor is dry.
    pub fn water_height_at(&self, x: Real, y: Real, floor_z: Real, spacing: Real) -> f64 {
        let f = &self.fluid;
        let p = Vec3::new(x, y, floor_z);
        let mut zs: Vec<Real> = Vec::new();
        self.grid.for_each_column_range(&p, |r| {
            for j in r {
                let dx = f.x[j].x - x;
                let dy = f.x[j].y - y;
                if dx * dx + dy * dy <= spacing * spacing {
                    zs.push(f.x[j].z);
                }
            }
        });
        zs.sort_by(|a, b| a.total_cmp(b));
        let h = self.params.h;
        let mut top = floor_z;
        let mut wet = false;
        for z in zs {
            if z - top > h {
                break;
            }
            top = z;
            wet = true;
        }
        if wet {
            (top + 0.5 * spacing - floor_z) as f64
        } else {
            0.0
        }
    }

    /// Furthest extent of the fluid along `axis` (0, 1, 2) in direction `sign`, over
    /// particles with at least `min_neighbours` fluid neighbours (isolated droplets do not
    /// count), plus half a spacing: a particle stands for the fluid up to its edge.
    /// Returned as a world coordinate; NaN when no particle qualifies.
    pub fn surge_front(&self, axis: usize, sign: f64, min_neighbours: u32, spacing: Real) -> f64 {
        let f = &self.fluid;
        let best = (0..f.len())
            .into_par_iter()
            .filter(|&i| self.has_fluid_neighbours(i, min_neighbours))
            .map(|i| sign * f.x[i][axis] as f64)
            .reduce(|| f64::NEG_INFINITY, f64::max);
        if best.is_finite() {
            sign * (best + 0.5 * spacing as f64)
        } else {
            f64::NAN
        }
    }

    /// Whether fluid particle `i` has at least `n` fluid neighbours closer than h,
    /// counted from the grid (neighbour lists are partial under individual steps).
    pub fn has_fluid_neighbours(&self, i: usize, n: u32) -> bool {
        let (x, h2) = (&self.fluid.x, self.params.h * self.params.h);
        let xi = x[i];
        let mut count = 0u32;
        self.grid.for_each_range(&xi, |r| {
            if count < n {
                count += r.filter(|&j| j != i && (xi - x[j]).norm_squared() < h2).count() as u32;
            }
        });
        count >= n
    }

    /// Density error, kinetic energy, speed and counts.
    pub fn stats(&self) -> FluidStats {
        let f = &self.fluid;
        let n = f.len();
        let rho0 = self.params.rho0 as f64;
        let m = self.params.mass as f64;
        let err = |i: usize| f.rho[i] as f64 / rho0 - 1.0;
        let denom = n.max(1) as f64;
        let max_f = |g: &(dyn Fn(usize) -> f64 + Sync)| (0..n).into_par_iter().map(g).reduce(|| 0.0, f64::max);
        let nan_count = (0..n).into_par_iter().filter(|&i| !f.is_finite_at(i)).count() as u64;
        FluidStats {
            mean_density_error: deterministic_sum(n, |i| err(i).abs()) / denom,
            max_density_error: max_f(&|i| err(i).abs()),
            mean_compression: deterministic_sum(n, |i| err(i).max(0.0)) / denom,
            max_compression: max_f(&|i| err(i).max(0.0)),
            kinetic_energy_j: deterministic_sum(n, |i| 0.5 * m * f.v[i].norm_squared() as f64),
            max_speed_m_s: self.max_speed() as f64,
            escaped: self.escaped,
            nan_count,
        }
    }
}
