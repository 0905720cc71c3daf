//! Weakly compressible SPH after Becker and Teschner (2007), "Weakly compressible SPH
//! for free surface flows", SCA, with Akinci 2012 boundary terms (METHOD.md sections 2-3).
//!
//! - density by summation over fluid and boundary: rho_i = sum_j m W_ij + sum_k Psi_k W_ik
//! - Tait: p_i = B ((rho_i / rho0)^7 - 1), B = rho0 c_s^2 / 7; negative pressure is
//!   clamped to 0 between fluid particles unless the scene asks for tension
//! - pressure: a_i -= sum_j m (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij
//! - artificial viscosity (Monaghan): Pi_ij = -nu min(v_ij . x_ij, 0) / (|x_ij|^2 + 0.01 h^2),
//!   nu = 2 alpha h c_s / (rho_i + rho_j), a_i -= sum_j m Pi_ij grad W_ij
//! - boundary pressure (Akinci eq. 10 with mirrored pressure): a_i -= kappa Psi_k p_i / rho_i^2
//!   grad W_ik, kappa = 2 for p_i >= 0 and the scene's adhesion for p_i < 0
//! - boundary friction (Akinci eq. 11): Pi_ik with nu = sigma h c_s / (2 rho_i)
//!
//! h is the kernel's support radius throughout, so alpha and sigma are relative to it.

use super::boundary_akinci2012::STATIC;
use super::neighbours::{block_chunks, BLOCK};
use super::{FluidWorld, Vec3};

type V64 = nalgebra::Vector3<f64>;
use rayon::prelude::*;

/// Constants of the WCSPH model, in SI units.
#[derive(Debug, Clone, Copy)]
pub struct WcsphParams {
    /// Kernel support radius h.
    pub h: f32,
    /// Rest density rho0.
    pub rho0: f32,
    /// Mass of one fluid particle.
    pub mass: f32,
    /// Speed of sound c_s.
    pub sound_speed: f32,
    /// Artificial viscosity alpha.
    pub alpha: f32,
    /// Boundary friction sigma.
    pub friction: f32,
    /// Boundary kappa for negative pressure (adhesion).
    pub adhesion: f32,
    /// Keep negative pressure between fluid particles.
    pub tension: bool,
    /// Gravity.
    pub gravity: Vec3,
}

impl WcsphParams {
    /// Tait stiffness B = rho0 c_s^2 / gamma with gamma = 7.
    pub fn stiffness(&self) -> f32 {
        self.rho0 * self.sound_speed * self.sound_speed / 7.0
    }

    /// Tait equation of state, unclamped.
    #[inline(always)]
    pub fn pressure(&self, rho: f32) -> f32 {
        let s = rho / self.rho0;
        let s3 = s * s * s;
        self.stiffness() * (s3 * s3 * s - 1.0)
    }

    /// Pressure between fluid particles: clamped to 0 unless tension is on.
    #[inline(always)]
    pub fn fluid_pressure(&self, p: f32) -> f32 {
        if self.tension {
            p
        } else {
            p.max(0.0)
        }
    }
}

/// Pressures of every fluid particle from its density. Active particles' densities
/// were summed while their neighbour lists were built (`NeighbourLists::build` with a
/// `DensitySum`: rho_i = m W(0) + sum_j m W_ij + sum_k Psi_k W_ik); under individual
/// steps, inactive particles extrapolate theirs here: rho += dt drho/dt.
pub fn compute_densities(w: &mut FluidWorld) {
    let prm = w.params;
    let f = &mut w.fluid;
    let steps = &f.steps;
    f.rho.par_chunks_mut(BLOCK).zip(f.p_rho2.par_chunks_mut(BLOCK)).enumerate().for_each(|(b, (rho, p))| {
        for l in 0..rho.len() {
            if let Some(st) = steps.as_ref().filter(|st| !st.active[b * BLOCK + l]) {
                rho[l] += st.last_dt * st.drho[b * BLOCK + l];
            }
            p[l] = prm.pressure(rho[l]) / (rho[l] * rho[l]);
        }
    });
}

/// Accelerations of every fluid particle: gravity, pressure, viscosity, boundary
/// pressure and friction. The boundary terms' reactions, -m a_ik on boundary particle
/// k (Akinci 2012 eq. 14), are summed per body into force and torque about the body's
/// centre of mass, block by block in a fixed order so the sums do not depend on the
/// thread count.
///
/// Under individual steps only active particles are computed (the others keep their
/// acceleration), and each also gets its density rate from the continuity equation,
/// drho_i/dt = sum_j m (v_i - v_j) . grad W_ij + sum_k Psi_k (v_i - v_k) . grad W_ik,
/// by which it extrapolates its density while inactive.
pub fn compute_accelerations(w: &mut FluidWorld) {
    let k = w.kernel;
    let prm = w.params;
    let m = prm.mass;
    let h = prm.h;
    let eps = 0.01 * h * h;
    let c = prm.sound_speed;
    // nu (rho_i + rho_j) of the fluid viscosity: nu = 2 alpha h c_s / (rho_i + rho_j).
    let visc_c = 2.0 * prm.alpha * h * c;
    let nb = w.body_com.len();
    let coms = &w.body_com;
    let f = &mut w.fluid;
    let (x, v, rho, p_rho2) = (&f.x, &f.v, &f.rho, &f.p_rho2);
    let (bx, bv, psi, bbody) = (&w.boundary.x, &w.boundary.v, &w.boundary.psi, &w.boundary.body);
    // Density rates only where individual steps need them.
    let (active, drho) = match f.steps.as_mut() {
        Some(st) => (Some(&st.active[..]), Some(&mut st.drho[..])),
        None => (None, None),
    };
    let drho_chunks = block_chunks(drho, f.a.len());
    let per_block: Vec<Vec<[V64; 2]>> =
        f.a.par_chunks_mut(BLOCK)
            .zip(w.lists.blocks.par_iter())
            .zip(drho_chunks.into_par_iter())
            .enumerate()
            .map(|(b, ((acc, blk), mut drho))| {
                let mut forces = vec![[V64::zeros(); 2]; nb];
                for l in 0..acc.len() {
                    let i = b * BLOCK + l;
                    if active.is_some_and(|a| !a[i]) {
                        continue;
                    }
                    let (xi, vi, rhoi) = (x[i], v[i], rho[i]);
                    let mut div = 0.0f32;
                    // p_i / rho_i^2, unclamped.
                    let p_raw = p_rho2[i];
                    let pi = prm.fluid_pressure(p_raw);
                    let mut a = Vec3::zeros();
                    for &j in blk.fluid_of(l) {
                        let j = j as usize;
                        let d = xi - x[j];
                        let r2 = d.norm_squared();
                        let r = r2.sqrt();
                        // Viscosity only for approaching pairs (v_ij . x_ij < 0), as
                        // max(-v_ij . x_ij, 0): branch-free, since the sign is random
                        // in a resting fluid, and with one division.
                        let vd = (vi - v[j]).dot(&d);
                        let visc = visc_c * (-vd).max(0.0) / ((rhoi + rho[j]) * (r2 + eps));
                        let s = pi + prm.fluid_pressure(p_rho2[j]) + visc;
                        let g = k.grad(d, r);
                        if drho.is_some() {
                            div += (vi - v[j]).dot(&g);
                        }
                        a -= g * (m * s);
                    }
                    div *= m;
                    let kappa_p = if p_raw >= 0.0 { 2.0 * p_raw } else { prm.adhesion * p_raw };
                    let nu_b = prm.friction * h * c / (2.0 * rhoi);
                    for &kk in blk.bnd_of(l) {
                        let kk = kk as usize;
                        let d = xi - bx[kk];
                        let r2 = d.norm_squared();
                        let r = r2.sqrt();
                        let vd = (vi - bv[kk]).dot(&d);
                        let s = kappa_p + nu_b * (-vd).max(0.0) / (r2 + eps);
                        let g = k.grad(d, r);
                        if drho.is_some() {
                            div += psi[kk] * (vi - bv[kk]).dot(&g);
                        }
                        let a_ik = g * (-psi[kk] * s);
                        a += a_ik;
                        let body = bbody[kk];
                        if body != STATIC {
                            let f = a_ik.map(|c| c as f64) * -(m as f64);
                            let arm = (bx[kk] - coms[body as usize]).map(|c| c as f64);
                            let e = &mut forces[body as usize];
                            e[0] += f;
                            e[1] += arm.cross(&f);
                        }
                    }
                    acc[l] = a + prm.gravity;
                    if let Some(d) = drho.as_deref_mut() {
                        d[l] = div;
                    }
                }
                forces
            })
            .collect();
    let mut total = vec![[V64::zeros(); 2]; nb];
    for blk in per_block {
        for (t, f) in total.iter_mut().zip(blk) {
            t[0] += f[0];
            t[1] += f[1];
        }
    }
    w.body_forces = total;
}
