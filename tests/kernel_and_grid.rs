//! The kernel and the neighbour search: properties with known answers.

mod common;
use fluidrig::sph::grid::{Grid, DROP};
use fluidrig::sph::kernel::CubicSpline;
use fluidrig::sph::neighbours::{NeighbourLists, BLOCK};
use fluidrig::sph::Vec3;
use fluidrig::util::SplitMix64;
use std::collections::BTreeSet;

#[test]
fn kernel_integrates_to_one() {
    // Midpoint rule on a lattice of h/40: the cubic spline is C2, so the error of the
    // sum is far below the 1e-3 asserted.
    let h = 0.1f32;
    let k = CubicSpline::new(h);
    let n = 40i32;
    let dx = h / n as f32;
    let mut sum = 0.0f64;
    for i in -n..n {
        for j in -n..n {
            for l in -n..n {
                let p = Vec3::new((i as f32 + 0.5) * dx, (j as f32 + 0.5) * dx, (l as f32 + 0.5) * dx);
                sum += k.w(p.norm()) as f64;
            }
        }
    }
    let integral = sum * (dx as f64).powi(3);
    assert!((integral - 1.0).abs() < 1e-3, "integral of W = {integral}");
    assert_eq!(k.w(h * 1.0001), 0.0, "compact support");
}

#[test]
fn kernel_gradient_is_antisymmetric_and_matches_the_derivative() {
    let h = 0.04f32;
    let k = CubicSpline::new(h);
    let mut rng = SplitMix64::new(7);
    for _ in 0..1000 {
        let d =
            Vec3::new(rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5, rng.next_f64() as f32 - 0.5) * h * 2.2;
        let r = d.norm();
        let g = k.grad(d, r);
        let g_neg = k.grad(-d, r);
        assert_eq!(g, -g_neg, "grad W(-x) = -grad W(x) exactly");
        // Central difference along d, eps = 1e-3 h: its truncation error is ~1e-6 of the
        // kernel's slope scale and f32 rounding ~3e-5, far inside the 1e-3 asserted. The
        // kinks at q = 1/2 and q = 1 (the third derivative jumps there) stay 2 eps away.
        if r > 2e-3 * h && (r - h).abs() > 2e-3 * h && (r - 0.5 * h).abs() > 2e-3 * h {
            let eps = 1e-3 * h;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            let along = g.dot(&d) / r;
            let scale = k.w_zero() / h;
            assert!((fd - along).abs() < 1e-3 * scale, "r = {r}: fd {fd} vs grad {along}");
        }
    }
}

fn brute_force(x: &[Vec3], h: f32) -> Vec<BTreeSet<u32>> {
    (0..x.len())
        .map(|i| (0..x.len()).filter(|&j| j != i && (x[i] - x[j]).norm_squared() < h * h).map(|j| j as u32).collect())
        .collect()
}

fn grid_lists(
    x: &[Vec3],
    bx: &[Vec3],
    lo: Vec3,
    hi: Vec3,
    h: f32,
    reach: usize,
) -> (Vec<Vec3>, NeighbourLists, Vec<Vec3>) {
    let mut grid = Grid::new(lo, hi, h, reach);
    let keys: Vec<u32> = x.iter().map(|p| grid.cell_of(p)).collect();
    let mut order = Vec::new();
    grid.sort(&keys, &mut order);
    let sorted: Vec<Vec3> = order.iter().map(|&i| x[i as usize]).collect();
    let mut bgrid = Grid::new(lo, hi, h, reach);
    let bkeys: Vec<u32> = bx.iter().map(|p| bgrid.cell_of(p)).collect();
    let mut border = Vec::new();
    bgrid.sort(&bkeys, &mut border);
    let bsorted: Vec<Vec3> = border.iter().map(|&i| bx[i as usize]).collect();
    let mut lists = NeighbourLists::default();
    lists.build(&sorted, &grid, &bsorted, &bgrid, h, None, None);
    (sorted, lists, bsorted)
}

#[test]
fn grid_search_equals_brute_force_on_random_clouds_and_cell_edges() {
    let h = 0.1f32;
    let (lo, hi) = (Vec3::zeros(), Vec3::new(1.0, 0.6, 0.5));
    let mut rng = SplitMix64::new(42);
    let mut x = Vec::new();
    for _ in 0..3000 {
        x.push(Vec3::new(rng.next_f64() as f32, 0.6 * rng.next_f64() as f32, 0.5 * rng.next_f64() as f32));
    }
    // Exactly on cell faces, edges and corners, and pairs exactly h apart (not neighbours).
    for i in 0..=10 {
        for j in 0..=6 {
            x.push(Vec3::new(i as f32 * h, j as f32 * h, 0.2));
            x.push(Vec3::new(i as f32 * h, 0.3, j.min(5) as f32 * h));
        }
    }
    // Outside the grid: clamped into border cells, still found.
    x.push(Vec3::new(-0.05, 0.3, 0.2));
    x.push(Vec3::new(-0.12, 0.3, 0.2));
    x.push(Vec3::new(1.07, 0.61, 0.55));
    let bx: Vec<Vec3> = (0..500).map(|_| Vec3::new(rng.next_f64() as f32, 0.6 * rng.next_f64() as f32, 0.0)).collect();

    for reach in [1, 2, 3] {
        let (sorted, lists, bsorted) = grid_lists(&x, &bx, lo, hi, h, reach);
        let expect = brute_force(&sorted, h);
        let mut pairs = 0;
        for i in 0..sorted.len() {
            let got: BTreeSet<u32> = lists.fluid_of(i).iter().copied().collect();
            assert_eq!(got.len(), lists.fluid_of(i).len(), "no duplicates");
            assert_eq!(got, expect[i], "reach {reach}: fluid neighbours of particle {i} at {:?}", sorted[i]);
            pairs += got.len();
            let blk = &lists.blocks[i / BLOCK];
            let gotb: BTreeSet<u32> = blk.bnd_of(i % BLOCK).iter().copied().collect();
            let expb: BTreeSet<u32> = (0..bsorted.len() as u32)
                .filter(|&k| (sorted[i] - bsorted[k as usize]).norm_squared() < h * h)
                .collect();
            assert_eq!(gotb, expb, "boundary neighbours of particle {i}");
        }
        assert!(pairs > 10_000, "the cloud is dense enough to test something ({pairs} pairs)");
    }
}

#[test]
fn sort_is_stable_and_drops_marked_particles() {
    let mut grid = Grid::new(Vec3::zeros(), Vec3::repeat(1.0), 0.5, 1);
    let x = [Vec3::new(0.9, 0.1, 0.1), Vec3::new(0.1, 0.1, 0.1), Vec3::new(0.8, 0.2, 0.1), Vec3::new(0.2, 0.2, 0.2)];
    let mut keys: Vec<u32> = x.iter().map(|p| grid.cell_of(p)).collect();
    keys[3] = DROP;
    let mut order = Vec::new();
    grid.sort(&keys, &mut order);
    assert_eq!(order, vec![1, 0, 2]);
}

/// `Grid::resort` (the fluid's sort from step to step: only the particles that changed
/// cell are sorted and merged in) gives the order and cell starts of a full sort, over
/// steps of small moves (a few per cent of the particles change cell), long jumps,
/// particles dropped, a step where nothing changes cell (reported, order untouched),
/// keys out of the order the last resort gave (swapped pairs), and a step that moves
/// most particles (the full sort it falls back to).
#[test]
fn resort_gives_the_full_sorts_order_and_cells() {
    let (lo, hi, h) = (Vec3::zeros(), Vec3::new(1.0, 0.5, 0.7), 0.1f32);
    let mut rng = SplitMix64::new(7);
    let mut r = move || rng.next_f64() as f32;
    let mut x: Vec<Vec3> = (0..20_000).map(|_| Vec3::new(r(), 0.5 * r(), 0.7 * r())).collect();
    let mut grid = Grid::new(lo, hi, h, 2);
    let mut order = Vec::new();
    let keys_of = |grid: &Grid, x: &[Vec3], drop: &dyn Fn(usize) -> bool| -> Vec<u32> {
        x.iter().enumerate().map(|(i, p)| if drop(i) { DROP } else { grid.cell_of(p) }).collect()
    };
    let mut last_keys: Vec<u32> = Vec::new();
    let mut fractions = Vec::new();
    for step in 0..12 {
        match step {
            0 | 6 => {}
            // Keys out of the last order: pairs of particles far apart swapped.
            9 => {
                let n = x.len();
                for k in 0..100 {
                    x.swap(k * 97 % n, (k * 7919 + n / 2) % n);
                }
            }
            // Most particles leave their cell.
            11 => x.iter_mut().for_each(|p| p.x = (p.x + 0.37) % 1.0),
            _ => {
                for p in x.iter_mut() {
                    // A move of up to 0.05 cells per axis, and one particle in 500 jumps anywhere.
                    *p += Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5) * (0.1 * 0.05);
                    if r() < 0.002 {
                        *p = Vec3::new(r(), 0.5 * r(), 0.7 * r());
                    }
                }
            }
        }
        // Every 4th step drops a few particles.
        let drop = |i: usize| step % 4 == 3 && i % 1000 == 17;
        let keys = keys_of(&grid, &x, &drop);
        if last_keys.len() == keys.len() {
            let changed = keys.iter().zip(&last_keys).filter(|(a, b)| a != b).count();
            fractions.push(changed as f64 / keys.len() as f64);
        }
        let mut full = Grid::new(lo, hi, h, 2);
        let mut expect = Vec::new();
        full.sort(&keys, &mut expect);
        let moved = grid.resort(&keys, &mut order);
        if step == 6 {
            assert!(!moved, "no particle changed cell, so the order is the identity");
            assert_eq!(expect, (0..x.len() as u32).collect::<Vec<_>>());
        } else {
            assert!(moved, "step {step}: particles changed cell");
            assert_eq!(order, expect, "step {step}: the order of the full sort");
        }
        assert_eq!(grid.cell_starts(), full.cell_starts(), "step {step}: the cell starts of the full sort");
        x = expect.iter().map(|&i| x[i as usize]).collect();
        last_keys = expect.iter().map(|&i| keys[i as usize]).collect();
    }
    // The steps of small moves took the merge (under a quarter of the particles
    // changed cell), the last one the full sort.
    let small: Vec<f64> = fractions[..fractions.len() - 1].to_vec();
    assert!(small.iter().all(|&f| f < 0.25), "changed fractions {fractions:?}");
    assert!(small.iter().filter(|&&f| f > 0.01).count() >= 6, "moves large enough to test something: {fractions:?}");
    assert!(fractions[fractions.len() - 1] > 0.25, "the last step moved most particles: {fractions:?}");
}

/// The boundary's re-sort from its last order (while bodies move): after a body's
/// particles are carried across many cells step by step, the sorted set holds every
/// source particle once with its own position, velocity, volume and body, in cell
/// order, and each cell's range holds exactly the particles in that cell.
#[test]
fn boundary_resort_keeps_every_particle_in_its_cell() {
    use fluidrig::sph::boundary_akinci2012::{BoundaryParticles, BoundarySource, STATIC};
    let (lo, hi, h) = (Vec3::zeros(), Vec3::new(1.0, 0.5, 0.7), 0.1f32);
    let mut rng = SplitMix64::new(11);
    let mut r = move || rng.next_f64() as f32;
    let mut src = BoundarySource::default();
    let wall: Vec<Vec3> = (0..3000).map(|_| Vec3::new(r(), 0.5 * r(), 0.0)).collect();
    src.push(&wall, &vec![1.0; wall.len()], STATIC);
    let body: Vec<Vec3> = (0..800).map(|_| Vec3::new(0.1 + 0.1 * r(), 0.1 + 0.1 * r(), 0.1 + 0.1 * r())).collect();
    let psi: Vec<f32> = (0..body.len()).map(|i| 2.0 + i as f32).collect();
    let moving = src.push(&body, &psi, 0);
    let mut sorted = BoundaryParticles::sorted(&src, Grid::new(lo, hi, h, 1));
    for step in 0..40 {
        // The body drifts 0.15 and 0.12 cells a step along x and z, and spins a little.
        let shift = Vec3::new(0.015, 0.0, 0.012);
        for i in moving.clone() {
            let p = src.x[i];
            src.x[i] = p + shift + Vec3::new(-(p.y - 0.15), p.x - 0.15, 0.0) * 0.02;
            src.v[i] = Vec3::new(step as f32, i as f32, 0.0);
        }
        sorted.resort(&src);
        let grid = &sorted.grid;
        let mut seen = vec![false; src.x.len()];
        for (k, p) in sorted.x.iter().enumerate() {
            // Volumes identify the body's particles; walls are matched by position.
            let i = if sorted.body[k] == STATIC {
                (0..wall.len()).find(|&i| src.x[i] == *p).expect("a wall particle of the source")
            } else {
                moving.start + (sorted.psi[k] - 2.0) as usize
            };
            assert!(!seen[i], "step {step}: particle {i} twice");
            seen[i] = true;
            assert_eq!((src.x[i], src.v[i], src.psi[i], src.body[i]), (*p, sorted.v[k], sorted.psi[k], sorted.body[k]));
        }
        assert!(seen.iter().all(|&s| s), "step {step}: every source particle is in the sorted set");
        let starts = grid.cell_starts();
        for c in 0..starts.len() - 1 {
            for k in starts[c] as usize..starts[c + 1] as usize {
                assert_eq!(grid.cell_of(&sorted.x[k]) as usize, c, "step {step}: particle {k} in cell {c}'s range");
            }
        }
        assert_eq!(starts[starts.len() - 1] as usize, src.x.len());
    }
}

/// A copy of `world` after a list build, density and force pass on `path`, with
/// every particle active under individual steps (so with density rates).
fn force_pass(
    world: &fluidrig::sph::FluidWorld,
    path: fluidrig::sph::neighbours::SimdPath,
) -> fluidrig::sph::FluidWorld {
    let mut w = world.clone();
    w.lists.path = path;
    w.enable_individual_steps();
    w.update_neighbours();
    w.compute_densities();
    w.compute_accelerations();
    w
}

/// The 8-wide (AVX2) list build and force pass against the one-at-a-time ones, on the
/// dam break with a floating body after 0.15 s of flow (splashes, walls and a moving
/// body in the lists), with every particle active under individual steps so that the
/// density rates are compared too.
#[test]
fn eight_wide_and_scalar_passes_agree() {
    use fluidrig::scene::Scene;
    use fluidrig::sim::Simulation;
    use fluidrig::sph::neighbours::SimdPath;

    let scene = Scene::load(&common::repo_path("config/scenes/dam_break_floating_body.yaml")).expect("scene");
    let mut sim = Simulation::new(&scene).expect("sim");
    sim.run_until(0.15, |_| {}).expect("run");
    let wide = SimdPath::Auto.wide();
    if !wide {
        eprintln!("NOTE: this CPU has no AVX2: both sides below take the scalar path");
    }
    let (s, v) = (force_pass(&sim.world, SimdPath::Scalar), force_pass(&sim.world, SimdPath::Auto));
    let n = s.fluid.len();
    assert!(n > 1000, "the scene has fluid");
    for i in 0..n {
        assert_eq!(s.lists.fluid_of(i), v.lists.fluid_of(i), "fluid neighbours of {i}");
        let (bs, bv) = (&s.lists.blocks[i / BLOCK], &v.lists.blocks[i / BLOCK]);
        assert_eq!(bs.bnd_of(i % BLOCK), bv.bnd_of(i % BLOCK), "boundary neighbours of {i}");
    }
    // Both sides add the same f32 terms (about 30 fluid and up to 30 boundary ones per
    // particle) in another order: each ordering's rounding error is below
    // n_terms * 2^-24 of the sum of the terms' magnitudes. Densities' terms are all
    // positive, so 60 * 6e-8 = 4e-6 of rho bounds it; 1e-5 leaves room.
    let max_rho = (0..n).map(|i| ((s.fluid.rho[i] - v.fluid.rho[i]) / s.fluid.rho[i]).abs()).fold(0.0, f32::max);
    assert!(max_rho < 1e-5, "densities differ by up to {max_rho:e} (relative)");
    // Pressure terms of a pair cancel against those of the pair opposite, so the error
    // is relative to the terms, not to their sum. In this scene (h = 0.05 m, c_s = 24
    // m/s) one pair's pressure term m (p_i + p_j) / rho^2 |grad W| is about 70 m/s^2 at 1 %
    // compression, and 60 such terms' rounding is below 60 * 6e-8 * 60 * 70 = 0.015 m/s^2:
    // 0.02 m/s^2, plus 1e-5 of a large |a_i| (a hit on a wall).
    let max_a =
        (0..n).map(|i| (s.fluid.a[i] - v.fluid.a[i]).norm() / (0.02 + 1e-5 * s.fluid.a[i].norm())).fold(0.0, f32::max);
    assert!(max_a < 1.0, "accelerations differ by up to {max_a} of the bound");
    let (ds, dv) = (&s.fluid.steps.as_ref().expect("steps").drho, &v.fluid.steps.as_ref().expect("steps").drho);
    let scale = ds.iter().map(|d| d.abs()).fold(0.0, f32::max).max(1.0);
    let max_d = ds.iter().zip(dv).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    // Rates sum terms of both signs, each below the largest rate: 60 * 6e-8 of it, so 1e-5.
    assert!(max_d < 1e-5 * scale, "density rates differ by up to {max_d} (largest {scale}) kg/m^3/s");
    eprintln!("8-wide {wide}: rho {max_rho:e} relative, a {max_a:.3} of its bound, drho/dt {max_d:e} of {scale:e}");
}

/// The density rate the force pass gives individual steps (the continuity equation,
/// drho_i/dt = sum_j m (v_i - v_j) . grad W_ij + sum_k Psi_k (v_i - v_k) . grad W_ik)
/// is the time derivative of the summation density for the same kernel, so it must
/// equal a central difference of summed densities with the particles moved by
/// -v dt / 2 and +v dt / 2 (static walls), on both paths.
#[test]
fn density_rate_is_the_derivative_of_the_summed_density() {
    use fluidrig::scene::Scene;
    use fluidrig::sim::Simulation;
    use fluidrig::sph::neighbours::SimdPath;

    let scene = Scene::load(&common::repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene");
    let mut sim = Simulation::new(&scene).expect("sim");
    sim.run_until(0.1, |_| {}).expect("run");
    for path in [SimdPath::Scalar, SimdPath::Auto] {
        let w = force_pass(&sim.world, path);
        let drho = w.fluid.steps.as_ref().expect("steps").drho.clone();
        let dt = 1e-4f32;
        let moved = |sign: f32| {
            let mut m = w.clone();
            for (x, v) in m.fluid.x.iter_mut().zip(&w.fluid.v) {
                *x += v * (sign * 0.5 * dt);
            }
            // Same order (no sort): the grid's cells are still right to within
            // v dt / 2 = 0.1 mm, where W and its gradient vanish at r = h anyway.
            m.fluid.steps = None;
            m.build_lists();
            m.fluid.rho
        };
        let (lo, hi) = (moved(-1.0), moved(1.0));
        let scale = drho.iter().map(|d| d.abs()).fold(0.0, f32::max);
        assert!(scale > 100.0, "the flow compresses and expands: largest rate {scale}");
        // Central difference error: dt^2 / 24 rho''' plus f32 rounding of rho (about
        // 1e-4 kg/m^3 over dt = 1e-4 s: 1 kg/m^3/s); 1 % of the largest rate
        // bounds both here, and a rate off by a factor (the particle mass, say) fails.
        let worst = (0..drho.len()).map(|i| ((hi[i] - lo[i]) / dt - drho[i]).abs()).fold(0.0, f32::max);
        assert!(worst < 0.01 * scale, "{path:?}: rate off the difference by {worst} (largest rate {scale})");
        eprintln!("{path:?}: drho/dt against the central difference: worst {worst:.2} of {scale:.0} kg/m^3/s");
    }
}
