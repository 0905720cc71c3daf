//! The kernel and the neighbour search: properties with known answers.

use fluidrig_sph::grid::{Grid, DROP};
use fluidrig_sph::kernel::CubicSpline;
use fluidrig_sph::neighbours::{NeighbourLists, BLOCK};
use fluidrig_sph::util::SplitMix64;
use fluidrig_sph::Vec3;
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
    use fluidrig_sph::boundary_akinci2012::{BoundaryParticles, BoundarySource, STATIC};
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
