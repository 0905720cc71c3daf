//! Poisson-disk sampling of a surface: Algorithm 1 of the paper, after Schechter and
//! Bridson (2012), "Ghost SPH for animating water", ACM TOG 31(4), section 4.1
//! (METHOD.md section 4), plus a closing pass that makes the set maximal.
//!
//! 1. Seeds: in every grid cell (side r) the surface crosses and growth has not yet
//!    reached, up to k random points are projected to the surface; the first that keeps
//!    the Poisson criterion (no sample closer than r) is kept.
//! 2. Growth: from each new sample, k random tangent steps of e r (e = 1.085, so that
//!    projection on a curved surface still leaves the step at least r) are projected
//!    and kept when they keep the criterion; kept ones grow in turn.
//! 3. Maximality (ours; the paper stops at 2): every sample sweeps rings of 40
//!    directions at 1.001 r and 1.04 r and adds whatever still fits, so that no surface
//!    point is left farther than about r from a sample.

use super::level_set::{LevelSet, P3};
use super::surface::{tangent_frame, SampleSet, Surface};
use crate::util::SplitMix64;
use std::collections::VecDeque;

/// Parameters of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedParams {
    /// Poisson-disk radius r: no two samples closer.
    pub radius: f64,
    /// Tries per cell and per growing sample (the paper: 30).
    pub k: u32,
    /// Growth step in units of r (the paper: 1.085).
    pub e: f64,
    pub seed: u64,
}

impl SeedParams {
    /// The paper's k = 30 and e = 1.085.
    pub fn paper(radius: f64, seed: u64) -> Self {
        SeedParams { radius, k: 30, e: 1.085, seed }
    }
}

/// Cells of side about `cell` that the zero set of `ls` may cross, by octree descent
/// from the bounds (cost grows with the surface's area, not the bounding volume). For
/// a signed distance, |phi(centre)| > half the diagonal means the cell misses it.
pub fn surface_cells(ls: &dyn LevelSet, cell: f64) -> Vec<(P3, f64)> {
    let (lo, hi) = ls.bounds();
    let margin = P3::repeat(cell);
    let (lo, hi) = (lo - margin, hi + margin);
    let ext = (hi - lo).max();
    let top = cell * 2f64.powi((ext / cell).log2().ceil().max(0.0) as i32);
    let mut stack = vec![(lo, top)];
    let mut out = Vec::new();
    while let Some((c0, s)) = stack.pop() {
        let centre = c0 + P3::repeat(s / 2.0);
        if ls.phi(&centre).abs() > 0.5 * 3f64.sqrt() * s * (1.0 + 1e-9) {
            continue;
        }
        if s <= cell * (1.0 + 1e-9) {
            out.push((c0, s));
            continue;
        }
        let h = s / 2.0;
        // Reverse order so the stack pops children in x, y, z order: a fixed traversal.
        for i in (0..8).rev() {
            let o = P3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * h;
            stack.push((c0 + o, h));
        }
    }
    out
}

fn grow(set: &mut SampleSet, surf: &dyn Surface, start: u32, p: &SeedParams, rng: &mut SplitMix64) {
    let r = set.radius();
    let mut queue = VecDeque::from([start]);
    while let Some(i) = queue.pop_front() {
        let x = set.points[i as usize];
        // A candidate within e r of x conflicts only with samples within (e + 1) r of x.
        let reach = (p.e + 1.0) * r;
        let mut near = set.near(&x, reach, i);
        near.push(i);
        let (t1, t2) = tangent_frame(&surf.normal(&x));
        for _ in 0..p.k {
            let a = std::f64::consts::TAU * rng.next_f64();
            if let Some(q) = surf.project(x + (t1 * a.cos() + t2 * a.sin()) * (p.e * r)) {
                let fits =
                    if (q - x).norm() <= p.e * r { set.conflicts_among(&q, &near) == 0 } else { set.accepts(&q) };
                if fits {
                    let j = set.insert(q);
                    near.push(j);
                    queue.push_back(j);
                }
            }
        }
    }
}

/// Adds samples wherever a ring around an existing one still has room, until none
/// does: the set becomes maximal up to the rings' resolution.
pub fn make_maximal(set: &mut SampleSet, surf: &dyn Surface, rng: &mut SplitMix64) -> usize {
    const STEPS: [f64; 2] = [1.001, 1.04];
    const DIRECTIONS: usize = 40;
    let r = set.radius();
    let before = set.points.len();
    let mut i = 0;
    while i < set.points.len() {
        let x = set.points[i];
        // A ring point within 1.05 r of x conflicts only with samples within 2.05 r of x.
        let mut near = set.near(&x, (STEPS[1] + 1.0) * r, i as u32);
        near.push(i as u32);
        let (t1, t2) = tangent_frame(&surf.normal(&x));
        let phase = std::f64::consts::TAU * rng.next_f64();
        for step in STEPS {
            for j in 0..DIRECTIONS {
                let a = phase + std::f64::consts::TAU * j as f64 / DIRECTIONS as f64;
                if let Some(q) = surf.project(x + (t1 * a.cos() + t2 * a.sin()) * (step * r)) {
                    // Projection may carry q away from the ring; beyond the list's reach
                    // ask the grid.
                    let fits = if (q - x).norm() <= STEPS[1] * r {
                        set.conflicts_among(&q, &near) == 0
                    } else {
                        set.accepts(&q)
                    };
                    if fits {
                        near.push(set.insert(q));
                    }
                }
            }
        }
        i += 1;
    }
    set.points.len() - before
}

/// Algorithm 1 on the zero set of `ls`: seeds in surface cells and growth.
pub fn seed_and_grow(ls: &dyn LevelSet, surf: &dyn Surface, p: &SeedParams) -> SampleSet {
    let mut rng = SplitMix64::new(p.seed);
    let mut set = SampleSet::new(p.radius);
    for (c0, s) in surface_cells(ls, p.radius) {
        // Seeds find parts of the surface growth has not reached; a cell whose centre
        // projects within r of a sample is reached (the maximality pass fills the rest).
        if let Some(c) = surf.project(c0 + P3::repeat(s / 2.0)) {
            if !set.accepts(&c) {
                continue;
            }
        }
        for _ in 0..p.k {
            let q = c0 + P3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * s;
            if let Some(q) = surf.project(q) {
                if set.accepts(&q) {
                    let i = set.insert(q);
                    grow(&mut set, surf, i, p, &mut rng);
                    break;
                }
            }
        }
    }
    set
}
