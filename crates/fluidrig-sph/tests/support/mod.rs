//! What every sampling test checks, shared with the mesh tests of the workspace's
//! `tests/meshes.rs` (which read mesh files through fluidrig-sim).

use fluidrig_sph::sampling::level_set::LevelSet;
use fluidrig_sph::sampling::quality::measure;
use fluidrig_sph::sampling::{sample, SamplingParams};

/// Checks the three properties on the zero set of `ls` sampled at radius `r`.
pub fn check(name: &str, ls: &dyn LevelSet, r: f64, probes: usize) -> usize {
    let s = sample(ls, &SamplingParams::paper(r, 7));
    let pts = &s.set.points;
    assert!(pts.len() > 10, "{name}: {} samples", pts.len());
    for p in pts {
        let phi = ls.phi(p);
        // 1e-3 r: the issue's bound; projection stops at 1e-5 r.
        assert!(phi.abs() <= 1e-3 * r, "{name}: sample {p:?} off the surface by {phi}");
    }
    let q = measure(&s.set, ls, None, probes, 99);
    // r (1 - 1e-6): the Poisson criterion, with room for rounding only.
    assert!(q.min_pair_distance >= 1.0 - 1e-6, "{name}: min pair distance {} r", q.min_pair_distance);
    // Maximal: every surface point within 1.05 r of a sample, probed at random points
    // that the sampler never saw (another seed).
    assert!(q.gap_probes >= probes / 2, "{name}: enough probes ({})", q.gap_probes);
    assert!(q.largest_gap <= 1.05, "{name}: a surface point {} r from any sample", q.largest_gap);
    eprintln!(
        "{name}: {} samples, min pair {:.4} r, mean nn {:.3} r, gap {:.3} r, seed {:.3}s relax {:.3}s fill {:.3}s",
        q.count, q.min_pair_distance, q.mean_nearest_neighbour, q.largest_gap, s.seconds[0], s.seconds[1], s.seconds[2]
    );
    pts.len()
}
