//! The 8-wide (AVX2) and the scalar passes on a real flow, and the density rate of
//! individual steps against the summed densities: the fluid's passes on shipped scenes.

mod common;
use fluidrig_sph::neighbours::BLOCK;

/// A copy of `world` after a list build, density and force pass on `path`, with
/// every particle active under individual steps (so with density rates).
fn force_pass(world: &fluidrig_sph::FluidWorld, path: fluidrig_sph::neighbours::SimdPath) -> fluidrig_sph::FluidWorld {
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
    use fluidrig_sim::scene::Scene;
    use fluidrig_sim::sim::Simulation;
    use fluidrig_sph::neighbours::SimdPath;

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
    use fluidrig_sim::scene::Scene;
    use fluidrig_sim::sim::Simulation;
    use fluidrig_sph::neighbours::SimdPath;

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
