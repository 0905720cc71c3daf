//! Relaxation of surface samples toward a uniform distribution.
//!
//! - [`relax_density_gradient`]: Algorithm 2 of the paper. Each sample gets an SPH
//!   density over the others and its gradient (their eq. 12); it moves against the
//!   gradient, toward sparser places, by d = r |rho_i - mean rho| / mean rho * f, is
//!   projected back onto the surface, and the move is kept only if the Poisson
//!   criterion holds there (for a sample that already violates it: if it has no more
//!   conflicts than before, so the random start of the 2D test can relax at all).
//! - [`relax_random`]: the baseline the paper compares with, Schechter and Bridson
//!   (2012) section 4.2: each sample tries k random nearby surface points and moves to
//!   the one farthest from its neighbours if that improves on where it is.
//!
//! Both record the number of samples violating the criterion after each iteration.

use super::level_set::P3;
use super::surface::{tangent_frame, SampleSet, Surface};
use crate::util::SplitMix64;
use rayon::prelude::*;

/// Work items below which a parallel loop stays on one thread (the 2D test's 100
/// points would otherwise spend most of their time in rayon's hand-offs).
const MIN_PAR: usize = 512;

/// Support of the relaxation kernel in units of r: about six neighbours on a surface.
const SUPPORT: f64 = 2.0;

/// Kernel (1 - q^2)^3 with support h; normalisation cancels in rho / mean rho.
#[inline]
fn kernel_and_slope(d2: f64, h2: f64) -> (f64, f64) {
    let q2 = d2 / h2;
    if q2 >= 1.0 {
        return (0.0, 0.0);
    }
    let t = 1.0 - q2;
    // dW/d(d) / d = -6 t^2 / h^2, so grad W = -6 t^2 / h^2 * (x_i - x_j).
    (t * t * t, -6.0 * t * t / h2)
}

/// Violation counts after each iteration, and moves accepted in each.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RelaxationLog {
    pub violations: Vec<usize>,
    pub(crate) accepted: Vec<usize>,
}

/// Algorithm 2: `iterations` sweeps of density-gradient moves with coefficient `f`.
pub fn relax_density_gradient(set: &mut SampleSet, surf: &dyn Surface, iterations: u32, f: f64) -> RelaxationLog {
    let r = set.radius();
    let h = SUPPORT * r;
    let h2 = h * h;
    let mut log = RelaxationLog::default();
    for _ in 0..iterations {
        let n = set.points.len();
        // Moves are at most r / 2, so a sample that conflicts with sample i's proposal,
        // during or after the sweep, was within 2 r of i before it: one neighbour list
        // per sweep serves the density, the proposals' checks and the count.
        let keys = set.sort_by_cell();
        let (off, idx) = set.neighbour_csr(&keys, h);
        let list = |i: usize| &idx[off[i] as usize..off[i + 1] as usize];
        let dens: Vec<(f64, P3)> = (0..n)
            .into_par_iter()
            .with_min_len(MIN_PAR)
            .map(|i| {
                let x = set.points[i];
                let (mut rho, mut grad) = (0.0, P3::zeros());
                for &j in list(i) {
                    let d = x - set.points[j as usize];
                    let (w, s) = kernel_and_slope(d.norm_squared(), h2);
                    rho += w;
                    grad += d * s;
                }
                (rho, grad)
            })
            .collect();
        let mean = dens.iter().map(|d| d.0).sum::<f64>() / n.max(1) as f64;
        let proposals: Vec<Option<P3>> = (0..n)
            .into_par_iter()
            .with_min_len(MIN_PAR)
            .map(|i| {
                let (rho, grad) = dens[i];
                let g = grad.norm();
                if mean <= 0.0 || g <= 0.0 {
                    return None;
                }
                let x = set.points[i];
                let d = (r * (rho - mean).abs() / mean * f).min(0.45 * r);
                surf.project(x - grad * (d / g)).filter(|q| (q - x).norm() <= 0.5 * r)
            })
            .collect();
        let mut accepted = 0;
        for (i, q) in proposals.into_iter().enumerate() {
            if let Some(q) = q {
                let now = set.conflicts_among(&set.points[i], list(i));
                let then = set.conflicts_among(&q, list(i));
                if then == 0 || (now > 0 && then <= now) {
                    set.relocate(i as u32, q);
                    accepted += 1;
                }
            }
        }
        log.accepted.push(accepted);
        log.violations.push(
            (0..n)
                .into_par_iter()
                .with_min_len(MIN_PAR)
                .filter(|&i| set.conflicts_among(&set.points[i], list(i)) > 0)
                .count(),
        );
    }
    log
}

/// Schechter and Bridson's random relaxation: `k` candidates per sample per iteration,
/// within r of it along the surface.
pub fn relax_random(
    set: &mut SampleSet,
    surf: &dyn Surface,
    iterations: u32,
    k: u32,
    rng: &mut SplitMix64,
) -> RelaxationLog {
    let r = set.radius();
    let nearest = |set: &SampleSet, p: &P3, skip: u32| {
        let mut best = f64::INFINITY;
        set.for_each_near(p, 2.0 * r, skip, |_, d2| best = best.min(d2));
        best
    };
    let mut log = RelaxationLog::default();
    for _ in 0..iterations {
        let mut accepted = 0;
        for i in 0..set.points.len() as u32 {
            let x = set.points[i as usize];
            let (t1, t2) = tangent_frame(&surf.normal(&x));
            let mut best = (nearest(set, &x, i), x);
            for _ in 0..k {
                let a = std::f64::consts::TAU * rng.next_f64();
                let u = r * rng.next_f64();
                if let Some(q) = surf.project(x + (t1 * a.cos() + t2 * a.sin()) * u) {
                    let d = nearest(set, &q, i);
                    if d > best.0 {
                        best = (d, q);
                    }
                }
            }
            if best.1 != x {
                set.relocate(i, best.1);
                accepted += 1;
            }
        }
        log.accepted.push(accepted);
        log.violations.push(set.violations());
    }
    log
}
