//! Sampling surfaces into boundary particles: level sets of shapes, Poisson-disk
//! seeding and growth (Algorithm 1), relaxation (Algorithm 2 and the random baseline),
//! quality measures. Geometry only: no SPH world, no ROS.

pub mod level_set;
pub mod mesh;
pub mod poisson_disk;
pub mod quality;
pub mod relaxation;
pub mod surface;

use level_set::LevelSet;
use poisson_disk::{make_maximal, seed_and_grow, SeedParams};
use relaxation::{relax_density_gradient, relax_random, RelaxationLog};
use std::time::Instant;
use surface::{LevelSetSurface, SampleSet};

/// Which relaxation follows seeding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum Relaxation {
    /// The paper's Algorithm 2.
    DensityGradient,
    /// Schechter and Bridson's random relaxation.
    Random,
    None,
}

/// Everything the sampler needs, with the paper's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingParams {
    pub seed: SeedParams,
    pub relaxation: Relaxation,
    /// Relaxation sweeps t.
    pub iterations: u32,
    /// Distance coefficient f of Algorithm 2.
    pub f: f64,
}

impl SamplingParams {
    /// Poisson radius `radius`, k = 30, e = 1.085, 30 sweeps of Algorithm 2 with f = 1.
    pub fn paper(radius: f64, seed: u64) -> Self {
        SamplingParams {
            seed: SeedParams::paper(radius, seed),
            relaxation: Relaxation::DensityGradient,
            iterations: 30,
            f: 1.0,
        }
    }
}

/// A sampled surface: its points (in the shape's frame) and how they came about.
pub struct SampledSurface {
    pub set: SampleSet,
    pub relaxation: RelaxationLog,
    /// Wall seconds of seeding, relaxation and the maximality pass.
    pub seconds: [f64; 3],
}

/// Samples the zero set of `ls`: Algorithm 1, relaxation, then the maximality pass
/// (relaxation opens gaps that the pass fills, so coverage holds at the end).
pub fn sample(ls: &dyn LevelSet, p: &SamplingParams) -> SampledSurface {
    sample_part(ls, p, &|_| true)
}

/// [`sample`] restricted to the part of the surface where `keep` holds: every stage
/// rejects points outside it, so the part's cut edges are covered too.
pub fn sample_part(
    ls: &dyn LevelSet,
    p: &SamplingParams,
    keep: &(dyn Fn(&level_set::P3) -> bool + Sync),
) -> SampledSurface {
    let surf = LevelSetSurface { level_set: ls, tol: 1e-5 * p.seed.radius, keep };
    let t0 = Instant::now();
    let mut set = seed_and_grow(ls, &surf, &p.seed);
    let t1 = Instant::now();
    let mut rng = crate::util::SplitMix64::new(p.seed.seed ^ 0x5eed);
    let relaxation = match p.relaxation {
        Relaxation::DensityGradient => relax_density_gradient(&mut set, &surf, p.iterations, p.f),
        Relaxation::Random => relax_random(&mut set, &surf, p.iterations, p.seed.k, &mut rng),
        Relaxation::None => RelaxationLog::default(),
    };
    let t2 = Instant::now();
    make_maximal(&mut set, &surf, &mut rng);
    let t3 = Instant::now();
    SampledSurface {
        set,
        relaxation,
        seconds: [(t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64(), (t3 - t2).as_secs_f64()],
    }
}

/// The paper's 2D test (its Figures 3 and 4): 100 random points in a 0.1 x 0.1 square,
/// relaxed for `iterations` sweeps by Algorithm 2 and by the random baseline from the
/// same start, counting the points that violate the Poisson criterion after each.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Experiment2d {
    pub radius: f64,
    /// Violating points at the start (the same for both methods).
    pub initial_violations: usize,
    pub density_gradient: RelaxationLog,
    pub random: RelaxationLog,
    /// Wall seconds of each method's sweeps.
    pub seconds_density_gradient: f64,
    pub seconds_random: f64,
}

/// Runs [`Experiment2d`] with Poisson radius `radius` (the paper does not give it).
pub fn experiment_2d(radius: f64, seed: u64, iterations: u32) -> Experiment2d {
    let square = surface::Square2d { side: 0.1 };
    let mut rng = crate::util::SplitMix64::new(seed);
    let start: Vec<level_set::P3> =
        (0..100).map(|_| level_set::P3::new(0.1 * rng.next_f64(), 0.1 * rng.next_f64(), 0.0)).collect();
    let fill = |pts: &[level_set::P3]| {
        let mut s = SampleSet::new(radius);
        for p in pts {
            s.insert(*p);
        }
        s
    };
    let mut a = fill(&start);
    let initial_violations = a.violations();
    let t0 = Instant::now();
    let density_gradient = relax_density_gradient(&mut a, &square, iterations, 1.0);
    let t1 = Instant::now();
    let mut b = fill(&start);
    let random = relax_random(&mut b, &square, iterations, 30, &mut rng);
    let t2 = Instant::now();
    Experiment2d {
        radius,
        initial_violations,
        density_gradient,
        random,
        seconds_density_gradient: (t1 - t0).as_secs_f64(),
        seconds_random: (t2 - t1).as_secs_f64(),
    }
}

/// First iteration from which a violation count stays within `band` of its final value
/// (1-based: iteration 1 is after the first sweep).
pub fn settling_iteration(violations: &[usize], band: usize) -> usize {
    let last = *violations.last().unwrap_or(&0);
    let mut settle = violations.len();
    for i in (0..violations.len()).rev() {
        if violations[i].abs_diff(last) > band {
            break;
        }
        settle = i + 1;
    }
    settle
}
