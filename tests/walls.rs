//! Sampled walls work for fluid: fluid at rest against a Poisson-disk sampled flat
//! wall and a curved one sees rho0 in its first layer, and none passes through.

mod common;
use common::{repo_path, run_scene};
use fluidrig_sim::bodies::{sample_cached, sampling_params, wall_sheet_offset};
use fluidrig_sim::scene::Scene;
use fluidrig_sph::boundary_akinci2012::{akinci_psi, BoundarySource, STATIC};
use fluidrig_sph::kernel::CubicSpline;
use fluidrig_sph::sampling::level_set::Primitive;
use fluidrig_sph::{FluidWorld, Real, Vec3, WcsphParams};

/// Mean rho / rho0 - 1 over the particles that `pick` selects.
fn mean_error(w: &FluidWorld, pick: impl Fn(&Vec3) -> bool) -> (f64, usize) {
    let f = &w.fluid;
    let idx: Vec<usize> = (0..f.len()).filter(|&i| pick(&f.x[i])).collect();
    let m = idx.iter().map(|&i| f.rho[i] as f64).sum::<f64>() / idx.len().max(1) as f64;
    (m / w.params.rho0 as f64 - 1.0, idx.len())
}

#[test]
fn fluid_at_rest_on_a_sampled_flat_floor_sees_rho0_in_its_first_layer() {
    let sim = run_scene("config/scenes/hydrostatic.yaml");
    let s = sim.scene.solver.spacing() as f32;
    let c = &sim.scene.container;
    let floor = c.min[2] as f32;
    let (err, n) = mean_error(&sim.world, |x| x.z - floor < s);
    assert!(n >= 100, "first layer found ({n} particles)");
    // 1 %: the bound. Hydrostatic compression at the floor is
    // rho0 g H / (rho0 c_s^2) = 0.5 % of that here; the rest is the wall's sampling.
    assert!(err.abs() <= 0.01, "first layer on the floor: rho/rho0 - 1 = {err:.4}");
    let (err, n) = mean_error(&sim.world, |x| (x.x as f64 - c.min[0]) < s as f64 && x.z - floor > s);
    assert!(n >= 50);
    assert!(err.abs() <= 0.01, "first layer on a side wall: rho/rho0 - 1 = {err:.4}");
    eprintln!("flat walls, first layer on a side wall: {err:+.4}");
}

#[test]
fn fluid_at_rest_in_a_sampled_sphere_sees_rho0_in_its_first_layer_and_stays_inside() {
    // The hydrostatic scene's solver and sampling, in a spherical bowl of radius 5 cm
    // filled to its equator.
    let scene = Scene::load(&repo_path("config/scenes/hydrostatic.yaml")).expect("scene");
    let sol = &scene.solver;
    let (s, h, radius) = (sol.spacing(), sol.support_radius(), 0.05);
    let offset = wall_sheet_offset(&scene);
    let sphere = Primitive::Sphere { radius: radius + offset };
    let walls: Vec<Vec3> = sample_cached(&format!("{sphere:?}"), &sphere, &sampling_params(&scene))
        .into_iter()
        .map(|p| Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real))
        .collect();
    let mut x = Vec::new();
    let n = (radius / s).ceil() as i32;
    for i in -n..n {
        for j in -n..n {
            for k in -n..0 {
                let p = nalgebra::Vector3::new((i as f64 + 0.5) * s, (j as f64 + 0.5) * s, (k as f64 + 0.5) * s);
                if p.norm() <= radius - 0.5 * s {
                    x.push(p.map(|c| c as Real));
                }
            }
        }
    }
    let g = 9.81;
    let c_s = 10.0 * (2.0 * g * radius).sqrt();
    let params = WcsphParams {
        h: h as Real,
        rho0: 1000.0,
        mass: (1000.0 * s.powi(3)) as Real,
        sound_speed: c_s as Real,
        alpha: sol.viscosity_alpha as Real,
        friction: sol.boundary_friction as Real,
        adhesion: 0.0,
        boundary_pressure: fluidrig_sph::wcsph::DEFAULT_BOUNDARY_PRESSURE as f32,
        tension: false,
        gravity: Vec3::new(0.0, 0.0, -g as Real),
        density: Default::default(),
    };
    let n0 = x.len();
    let v = vec![Vec3::zeros(); n0];
    let lim = (radius + 2.0 * h) as Real;
    let mut boundary = BoundarySource::default();
    boundary.push(&walls, &akinci_psi(&walls, &CubicSpline::new(params.h), params.rho0), STATIC);
    let mut w = FluidWorld::new(params, x, v, boundary, Vec3::repeat(-lim), Vec3::repeat(lim));
    // Settle, damped as the hydrostatic scene does, then run undamped.
    let dt = (0.2 * h / c_s) as Real;
    let steps = (0.6 / dt as f64) as usize;
    for step in 0..steps {
        w.compute_accelerations();
        w.integrate(dt);
        if step < steps / 2 {
            w.scale_velocities((-(dt as f64) / 0.03).exp() as Real);
        }
        w.update_neighbours();
        w.compute_densities();
    }
    assert_eq!(w.escaped, 0, "no particle left");
    assert_eq!(w.fluid.len(), n0);
    for p in &w.fluid.x {
        assert!((p.norm() as f64) < radius + offset, "a particle at {p:?} passed the wall sheet");
    }
    let st = w.stats();
    assert!(st.max_speed_m_s < 0.05, "at rest: {} m/s", st.max_speed_m_s);
    // First layer: within a spacing of the curved surface, below the free surface's
    // reach (its density deficiency is not the wall's doing).
    let (err, n) = mean_error(&w, |p| (radius - p.norm() as f64) < s && (p.z as f64) < -h);
    assert!(n >= 100, "first layer found ({n})");
    assert!(err.abs() <= 0.01, "first layer on the curved wall: rho/rho0 - 1 = {err:.4}");
    eprintln!("curved wall first layer: {err:+.4} over {n} particles");
}
