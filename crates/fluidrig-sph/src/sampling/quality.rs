//! Quality of a sampling: spacing, coverage and density against hexagonal packing
//! (METHOD.md section 4, "Quality measures").

use super::level_set::{LevelSet, P3};
use super::surface::SampleSet;
use crate::util::SplitMix64;
use rayon::prelude::*;

/// Measures of one sampled surface, lengths in units of the Poisson radius r.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Quality {
    pub count: usize,
    /// Smallest distance between two samples / r (>= 1 for a Poisson-disk set).
    pub min_pair_distance: f64,
    /// Mean distance from a sample to its nearest neighbour / r.
    pub mean_nearest_neighbour: f64,
    /// Largest distance from a (random) surface point to its nearest sample / r.
    pub largest_gap: f64,
    /// Surface points tried for `largest_gap`.
    pub gap_probes: usize,
    /// count / (area / (sqrt(3)/2 r^2)): the share of hexagonal packing reached.
    pub hexagonal_fraction: Option<f64>,
}

/// Random points on the zero set of `ls`: uniform in its bounds, projected (denser
/// where the surface is nearer to many bounds points, which is harmless for a max).
pub fn random_surface_points(ls: &dyn LevelSet, n: usize, tol: f64, seed: u64) -> Vec<P3> {
    let (lo, hi) = ls.bounds();
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < 20 * n {
        tries += 1;
        let p = lo + (hi - lo).component_mul(&P3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()));
        if let Some(q) = ls.project(p, tol) {
            out.push(q);
        }
    }
    out
}

/// Distance from `p` to the nearest sample, searching out to `reach`.
pub fn nearest_sample(set: &SampleSet, p: &P3, reach: f64) -> f64 {
    let mut best = f64::INFINITY;
    set.for_each_near(p, reach, u32::MAX, |_, d2| best = best.min(d2));
    best.sqrt()
}

/// Measures `set` on the zero set of `ls`, probing coverage with `probes` random points.
pub fn measure(set: &SampleSet, ls: &dyn LevelSet, area: Option<f64>, probes: usize, seed: u64) -> Quality {
    measure_part(set, ls, area, probes, seed, &|_| true)
}

/// [`measure`] on the part of the surface where `keep` holds (coverage is probed there
/// only; `area` is that part's).
pub fn measure_part(
    set: &SampleSet,
    ls: &dyn LevelSet,
    area: Option<f64>,
    probes: usize,
    seed: u64,
    keep: &(dyn Fn(&P3) -> bool + Sync),
) -> Quality {
    let r = set.radius();
    let nn: Vec<f64> = (0..set.points.len() as u32)
        .into_par_iter()
        .map(|i| {
            let mut best = f64::INFINITY;
            set.for_each_near(&set.points[i as usize], 4.0 * r, i, |_, d2| best = best.min(d2));
            best.sqrt()
        })
        .collect();
    let pts: Vec<P3> = random_surface_points(ls, probes, 1e-6 * r, seed).into_iter().filter(|p| keep(p)).collect();
    let gap = pts.par_iter().map(|p| nearest_sample(set, p, 4.0 * r)).reduce(|| 0.0, f64::max);
    let finite: Vec<f64> = nn.iter().copied().filter(|d| d.is_finite()).collect();
    Quality {
        count: set.points.len(),
        min_pair_distance: finite.iter().copied().fold(f64::INFINITY, f64::min) / r,
        mean_nearest_neighbour: finite.iter().sum::<f64>() / finite.len().max(1) as f64 / r,
        largest_gap: gap / r,
        gap_probes: pts.len(),
        hexagonal_fraction: area.map(|a| set.points.len() as f64 / (a / (3f64.sqrt() / 2.0 * r * r))),
    }
}
