//! A tank at rest (config/scenes/hydrostatic.yaml): 0.1 m of water, settled.
//! Known answer: p = rho0 g d at depth d; density rho0; nothing moves.

mod common;
use common::{probe, run_scene_with, scalars};
use fluidrig_sim::probes::ProbeValues;
use fluidrig_sim::scene::Method;

#[test]
fn hydrostatic_tank_settles_to_the_hydrostatic_pressure() {
    hydrostatic(Method::Wcsph);
}

#[test]
fn hydrostatic_tank_settles_to_the_hydrostatic_pressure_dfsph() {
    hydrostatic(Method::dfsph());
}

fn hydrostatic(method: Method) {
    let sim = run_scene_with("config/scenes/hydrostatic.yaml", method);
    let series = sim.probes.series();
    let scene = &sim.scene;
    let g = 9.81;
    let rho0 = scene.solver.rest_density;
    // The fluid column's mass per floor area is rho0 H with H the block's height
    // (the lattice fills it exactly), so the floor pressure is rho0 g H.
    let block = &scene.fluid_blocks[0];
    let depth = block.max[2] - block.min[2];
    let expect_floor = rho0 * g * depth;

    // "After settling": the last 0.1 s of the run (the scene settles 0.6 s before t = 0).
    let t_end = sim.t;
    let window = |s: &fluidrig_sim::probes::ProbeSeries| -> Vec<usize> {
        (0..s.t.len()).filter(|&i| s.t[i] >= t_end - 0.1 - 1e-9).collect()
    };

    let floor = probe(&series, "floor_pressure");
    let idx = window(floor);
    assert!(idx.len() >= 5, "enough samples in the window");
    let mut worst = 0.0f64;
    for &i in &idx {
        let p = scalars(floor)[i];
        // 3 %: the bound. Sample by sample, not averaged: WCSPH pressure carries
        // acoustic noise (period 4 H / c_s = 0.03 s here) that settling must have damped,
        // DFSPH's the residual of its solves (mean density error 0.05 %).
        assert!(
            (p - expect_floor).abs() <= 0.03 * expect_floor,
            "{}: floor pressure {p:.1} Pa at t = {:.3} s, expected {expect_floor:.1} Pa within 3 %",
            method.name(),
            floor.t[i]
        );
        worst = worst.max((p - expect_floor).abs() / expect_floor);
    }

    eprintln!("{}: floor pressure within {:.2} % of rho0 g H over the last 0.1 s", method.name(), 100.0 * worst);

    // The hydrostatic gradient between the floor and mid-depth (0.05 m up) is rho0 g.
    // Bound 10 %: each reading carries the ~2 % acoustic noise of ~1000 Pa seen above,
    // about 4 % of the 490 Pa difference, and the probes are a particle size across.
    let mid = probe(&series, "mid_depth_pressure");
    for &i in &window(mid) {
        assert_eq!(mid.t[i], floor.t[i], "probes sampled together");
        let gradient = (scalars(floor)[i] - scalars(mid)[i]) / 0.05;
        assert!(
            (gradient - rho0 * g).abs() <= 0.10 * rho0 * g,
            "pressure gradient {gradient:.0} Pa/m at t = {:.3}, expected {:.0}",
            mid.t[i],
            rho0 * g
        );
    }

    let stats = probe(&series, "stats");
    let ProbeValues::Stats(st) = &stats.value else { panic!("stats probe") };
    for &i in &window(stats) {
        let s = &st[i];
        assert!(s.mean_density_error <= 0.01, "mean |rho/rho0 - 1| = {}", s.mean_density_error);
        assert!(s.max_speed_m_s <= 0.05, "max speed {} m/s at t = {}", s.max_speed_m_s, stats.t[i]);
        assert_eq!(s.nan_count, 0);
        assert_eq!(s.escaped, 0);
    }

    // No particle left the tank: every one is inside its interior.
    let c = &scene.container;
    assert_eq!(sim.world.escaped, 0);
    assert_eq!(sim.world.fluid.len(), sim.fluid_initial);
    for x in &sim.world.fluid.x {
        for a in 0..3 {
            assert!(
                (x[a] as f64) >= c.min[a] && (x[a] as f64) <= c.max[a],
                "particle at {x:?} outside the tank interior"
            );
        }
    }

    // The water height gauge reads the column's height (within one particle spacing:
    // the gauge resolves the surface to a particle).
    let wh = probe(&series, "water_height");
    let last = *scalars(wh).last().expect("samples");
    assert!((last - depth).abs() <= scene.solver.spacing(), "water height {last} vs {depth}");
}
