//! Surface sampling: every sample on the surface, none closer than r, no surface point
//! farther than 1.05 r from a sample, same seed same samples.

use fluidrig_sph::sampling::level_set::{LevelSet, Offset, Primitive, P3};
use fluidrig_sph::sampling::quality::measure;
use fluidrig_sph::sampling::{sample, SamplingParams};

/// Checks the three properties on the zero set of `ls` sampled at radius `r`.
fn check(name: &str, ls: &dyn LevelSet, r: f64, probes: usize) -> usize {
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

mod meshes {
    use super::check;
    use fluidrig_sim::assets::mesh::{load_mesh, MeshError};
    use fluidrig_sph::sampling::level_set::{LevelSet, P3};
    use fluidrig_sph::sampling::mesh::MeshLevelSet;
    use std::path::PathBuf;

    fn shipped(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../urdf/meshes").join(name)
    }

    #[test]
    fn shipped_torus_mesh_is_sampled_on_surface_poisson_and_maximal() {
        let (mesh, closed) = load_mesh(&shipped("torus.obj"), [1.0; 3]).expect("loads");
        assert!(closed, "the torus is closed");
        // Area of a torus 4 pi^2 R r = 0.158 m^2; the 48 x 24 facets lose about 1 %.
        let area = mesh.area();
        assert!((area - 4.0 * std::f64::consts::PI.powi(2) * 0.1 * 0.04).abs() < 0.02 * area, "area {area}");
        let r = 0.006;
        let ls = MeshLevelSet::new(mesh, closed, 4.0 * r);
        // Inside the tube, outside in the hole and beyond.
        // Inside the tube (beyond the band: -band), outside in the hole and beyond.
        assert!(ls.phi(&P3::new(0.1, 0.0, 0.0)) < 0.0);
        assert!((ls.phi(&P3::new(0.1, 0.0, 0.03)) + 0.01).abs() < 1e-3, "1 cm inside the tube wall");
        assert!(ls.phi(&P3::new(0.0, 0.0, 0.0)) > 0.0);
        assert!(ls.phi(&P3::new(0.3, 0.0, 0.0)) > 0.0);
        check("torus mesh", &ls, r, 20_000);
    }

    #[test]
    fn stl_is_welded_closed_and_scaled() {
        let (mesh, closed) = load_mesh(&shipped("cube.stl"), [2.0, 1.0, 0.5]).expect("loads");
        assert!(closed, "welded STL cube is closed");
        assert_eq!(mesh.vertices.len(), 8);
        assert!((mesh.volume() - 0.2 * 0.1 * 0.05).abs() < 1e-9, "scaled, outward: {}", mesh.volume());
    }

    #[test]
    fn open_mesh_falls_back_to_unsigned_distance() {
        let (mesh, closed) = load_mesh(&shipped("open_sheet.obj"), [1.0; 3]).expect("loads");
        assert!(!closed);
        let ls = MeshLevelSet::new(mesh, closed, 0.1);
        assert!(!ls.is_signed());
        assert!((ls.phi(&P3::new(0.5, 0.5, -0.05)) - 0.05).abs() < 1e-12, "unsigned below the sheet too");
    }

    fn temp(name: &str, bytes: &[u8]) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fluidrig-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("dir");
        let p = d.join(name);
        std::fs::write(&p, bytes).expect("write");
        p
    }

    #[test]
    fn bad_meshes_are_rejected_naming_the_file() {
        let missing = PathBuf::from("/nonexistent/part.stl");
        let e = load_mesh(&missing, [1.0; 3]).expect_err("missing");
        assert!(matches!(e, MeshError::Read { .. }) && e.to_string().contains("/nonexistent/part.stl"), "{e}");

        let garbage = temp("garbage.stl", b"solid x\nthis is not an stl\n");
        let e = load_mesh(&garbage, [1.0; 3]).expect_err("garbage");
        assert!(e.to_string().contains("garbage.stl"), "{e}");

        let empty = temp("empty.obj", b"# nothing\nv 0 0 0\nv 1 0 0\n");
        let e = load_mesh(&empty, [1.0; 3]).expect_err("empty");
        assert!(matches!(e, MeshError::Empty { .. }) && e.to_string().contains("empty.obj"), "{e}");

        let flat = temp("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
        let e = load_mesh(&flat, [1.0; 3]).expect_err("degenerate");
        assert!(matches!(e, MeshError::Degenerate { .. }) && e.to_string().contains("zero area"), "{e}");

        for scale in [[0.0, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, f64::NAN]] {
            let e = load_mesh(&shipped("cube.stl"), scale).expect_err("bad scale");
            assert!(matches!(e, MeshError::BadScale { .. }) && e.to_string().contains("cube.stl"), "{e}");
        }
    }
}
