//! Surface sampling: every sample on the surface, none closer than r, no surface point
//! farther than 1.05 r from a sample, same seed same samples.

mod support;

use fluidrig_sph::sampling::level_set::{Offset, Primitive, P3};
use fluidrig_sph::sampling::{sample, SamplingParams};
use support::check;

#[test]
fn sphere_is_sampled_on_surface_poisson_and_maximal() {
    check("sphere", &Primitive::Sphere { radius: 0.1 }, 0.005, 20_000);
}

#[test]
fn box_with_edges_and_corners_is_sampled_on_surface_poisson_and_maximal() {
    let b = Primitive::Box { size: [0.2, 0.1, 0.06] };
    check("box", &b, 0.005, 20_000);
    // Corners and edges explicitly: the random probes rarely land there.
    let s = sample(&b, &SamplingParams::paper(0.005, 7));
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let corner = P3::new(0.1 * sx, 0.05 * sy, 0.03 * sz);
                let d = fluidrig_sph::sampling::quality::nearest_sample(&s.set, &corner, 0.02) / 0.005;
                assert!(d <= 1.05, "corner {corner:?} is {d} r from a sample");
                for t in 0..20 {
                    let u = t as f64 / 19.0 * 2.0 - 1.0;
                    for e in [
                        P3::new(0.1 * u, 0.05 * sy, 0.03 * sz),
                        P3::new(0.1 * sx, 0.05 * u, 0.03 * sz),
                        P3::new(0.1 * sx, 0.05 * sy, 0.03 * u),
                    ] {
                        let d = fluidrig_sph::sampling::quality::nearest_sample(&s.set, &e, 0.02) / 0.005;
                        assert!(d <= 1.05, "edge point {e:?} is {d} r from a sample");
                    }
                }
            }
        }
    }
}

#[test]
fn cylinder_and_capsule_are_sampled() {
    check("cylinder", &Primitive::Cylinder { radius: 0.05, length: 0.12 }, 0.005, 10_000);
    check("capsule", &Primitive::Capsule { radius: 0.04, length: 0.1 }, 0.005, 10_000);
}

#[test]
fn inward_offset_surfaces_are_sampled() {
    let b = Primitive::Box { size: [0.2, 0.1, 0.06] };
    check("box offset inward", &Offset { base: &b, iso: -0.004 }, 0.005, 10_000);
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let s = Primitive::Sphere { radius: 0.05 };
    let a = sample(&s, &SamplingParams::paper(0.005, 3)).set.points;
    let b = sample(&s, &SamplingParams::paper(0.005, 3)).set.points;
    let c = sample(&s, &SamplingParams::paper(0.005, 4)).set.points;
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn paper_2d_experiment_relaxation_settles_within_30_iterations_for_less_work_than_random() {
    use fluidrig_sph::sampling::{experiment_2d, settling_iteration};
    // r = 0.008: 100 points are then ~55 % of hexagonal packing, near a maximal
    // Poisson-disk set (METHOD.md); the paper does not give its r.
    for seed in 1..=8 {
        let e = experiment_2d(0.008, seed, 100);
        assert!(e.initial_violations >= 70, "seed {seed}: a random start violates ({})", e.initial_violations);
        let g = &e.density_gradient.violations;
        let r = &e.random.violations;
        // "Settled": within 2 points of the final count for good (the paper's "slight
        // concussion"), and the final count small.
        let settle_g = settling_iteration(g, 2);
        assert!(settle_g <= 30, "seed {seed}: Algorithm 2 settles at iteration {settle_g}: {g:?}");
        assert!(*g.last().expect("100 counts") <= 2, "seed {seed}: final {}", g[99]);
        // Work, counted rather than timed: Algorithm 2 evaluates one candidate per
        // sample per sweep, the random baseline k = 30.
        let settle_r = settling_iteration(r, 2);
        let (work_g, work_r) = (settle_g * 100, settle_r * 100 * 30);
        assert!(work_g < work_r, "seed {seed}: {work_g} candidates to settle against the baseline's {work_r}");
    }
}
