//! Two-way coupling with rigid bodies: Archimedes, neutral buoyancy, momentum
//! conservation over an impact, and the sense of spin of an off-centre hit.

mod common;
use common::repo_path;
use fluidrig_sim::probes::ProbeValues;
use fluidrig_sim::scene::{Method, Probe, ProbeKind, Scene};
use fluidrig_sim::sim::Simulation;

fn body_series(sim: &Simulation, name: &str) -> Vec<(f64, fluidrig_sim::coupling::BodyState)> {
    let series = sim.probes.series();
    let s = series.iter().find(|s| s.name == name).expect("probe");
    let ProbeValues::Bodies(v) = &s.value else { panic!("body probe") };
    s.t.iter().copied().zip(v.iter().cloned()).collect()
}

fn run(scene: &Scene) -> Simulation {
    let mut sim = Simulation::new(scene).expect("builds");
    sim.run_until(scene.duration, |_| {}).expect("runs");
    assert_eq!(sim.world.escaped, 0, "no particle escaped");
    sim
}

#[test]
fn box_of_density_500_floats_half_submerged_and_its_heave_settles() {
    floating_box(Method::Wcsph);
}

#[test]
fn box_of_density_500_floats_half_submerged_and_its_heave_settles_dfsph() {
    floating_box(Method::dfsph());
}

fn floating_box(method: Method) {
    let mut scene = Scene::load(&repo_path("config/scenes/floating_box.yaml")).expect("scene").with_method(method);
    scene.duration = 1.2;
    // Issue 21: the fluid wrench the node publishes on box/fluid_wrench, every step of
    // the settled stretch (the last 0.3 s).
    let mut lift = Vec::new();
    let mut sim = Simulation::new(&scene).expect("builds");
    sim.run_until(scene.duration, |s| {
        if s.t >= 0.9 {
            let snap = fluidrig_sim::snapshot::Snapshot::capture(s, None);
            let b = snap.bodies.iter().find(|b| b.frame == "box").expect("the box");
            let w = fluidrig::msgs::probes::fluid_wrench(b, fluidrig::msgs::cloud::Time::from_secs(s.t));
            assert_eq!(w.header.frame_id, "box", "in the box's frame");
            // The message is in the box's axes (a cube of half the water's density
            // floats tilted): turned back to the world's, its vertical part.
            let q = b.state.orientation_xyzw;
            let q = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
            let f = w.wrench.force;
            lift.push((q * nalgebra::Vector3::new(f.x, f.y, f.z)).z);
        }
    })
    .expect("runs");
    assert_eq!(sim.world.escaped, 0, "no particle escaped");
    // At rest the fluid carries the box: its vertical force is the weight. 3 %: the
    // issue's bound; the mean over the stretch, as the heave still rocks the box a
    // little (the spread is printed).
    let scene_mass = match &scene.bodies[0].source {
        fluidrig_sim::scene::BodySource::Primitive { mass, .. } => *mass,
        _ => panic!("a primitive box"),
    };
    let weight = scene_mass * 9.81;
    let mean = lift.iter().sum::<f64>() / lift.len() as f64;
    let (lo, hi) = lift.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    eprintln!(
        "floating box, {}: fluid lift {mean:.4} N (steps {lo:.4} to {hi:.4}) against the weight {weight:.4} N",
        method.name()
    );
    assert!((mean - weight).abs() <= 0.03 * weight, "{}: lift {mean:.4} N, weight {weight:.4} N", method.name());
    let s = body_series(&sim, "box");
    // "After settling": the last 0.3 s. Archimedes: half the height under water.
    let late: Vec<_> = s.iter().filter(|(t, _)| *t >= 0.9).collect();
    assert!(late.len() >= 20);
    // The submerged fraction is by volume at the box's tilt (it floats tilted by 45
    // degrees). 0.02, issue 20's bound for buoyancy at any resolution (measured
    // 0.489-0.499 under DFSPH). WCSPH's boundary pressure used to be mirrored (2),
    // which held the water about a third of a particle radius off the body and floated
    // the box at 0.446-0.456; with 1 (the default since) it floats at 0.49-0.50.
    let bound = 0.02;
    for (t, b) in &late {
        let f = b.submerged_fraction.expect("a box has a submerged fraction");
        assert!((f - 0.5).abs() <= bound, "{}: t = {t:.2}: submerged fraction {f:.3}", method.name());
    }
    // The heave settles: the vertical speed's envelope shrinks from the first
    // oscillation to the last stretch.
    let peak = |from: f64, to: f64| {
        s.iter().filter(|(t, _)| *t >= from && *t < to).map(|(_, b)| b.linear_velocity_m_s[2].abs()).fold(0.0, f64::max)
    };
    let (early, last) = (peak(0.1, 0.4), peak(0.9, 1.2));
    assert!(last < 0.25 * early, "{}: heave peak speed {early:.3} m/s early, {last:.3} m/s late", method.name());
    eprintln!(
        "floating box, {}: submerged {:.3}, heave {early:.3} -> {last:.3} m/s",
        method.name(),
        late[late.len() - 1].1.submerged_fraction.unwrap_or(0.0)
    );
}

#[test]
fn box_of_density_1000_hovers_where_released() {
    let mut scene = Scene::load(&repo_path("config/scenes/floating_box.yaml")).expect("scene");
    scene.duration = 0.8;
    let b = &mut scene.bodies[0];
    let volume = 0.06f64.powi(3);
    let fluidrig_sim::scene::BodySource::Primitive { mass, .. } = &mut b.source else { panic!("a primitive box") };
    *mass = 1000.0 * volume;
    b.position[2] = 0.04; // fully under the 7.8 cm of water
                          // Transducers on the box's top and bottom faces, in its frame (issue 20).
    for (name, z) in [("top", 0.03), ("bottom", -0.03)] {
        scene.probes.push(Probe {
            name: name.into(),
            rate_hz: 100.0,
            kind: ProbeKind::PressureSensor {
                point: [0.0, 0.0, z],
                normal: [0.0, 0.0, z.signum()],
                radius: 0.01,
                body: Some("box".into()),
            },
        });
    }
    let sim = run(&scene);
    let s = body_series(&sim, "box");
    for (t, st) in &s {
        let dz = st.position_m[2] - 0.04;
        // 0.1 of its height (6 mm): the issue's bound.
        assert!(dz.abs() <= 0.1 * 0.06, "t = {t:.2}: moved {dz:+.4} m");
    }
    eprintln!("neutral box: final dz {:+.5} m", s[s.len() - 1].1.position_m[2] - 0.04);
    // The sensors ride with the box and read the hydrostatic pressure across it: the
    // bottom face rho0 g L more than the top (588.6 Pa for L = 6 cm), over the last
    // 0.3 s. Bound 10 %: each face reads within a few % of the still water's
    // pressure (README, "Loads"), about 2 % of the bottom's 670 Pa on the difference,
    // and the top face is 8 mm, little more than a spacing, below the surface.
    let series = sim.probes.series();
    let values = |n: &str| {
        let p = series.iter().find(|p| p.name == n).expect("sensor probe");
        let ProbeValues::Scalar(v) = &p.value else { panic!("a scalar probe") };
        p.t.iter().copied().zip(v.iter().copied()).filter(|(t, _)| *t >= 0.5).map(|(_, v)| v).collect::<Vec<_>>()
    };
    let (top, bottom) = (values("top"), values("bottom"));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let diff = mean(&bottom) - mean(&top);
    let expect = 1000.0 * 9.81 * 0.06;
    eprintln!(
        "neutral box: sensors top {:.1} Pa, bottom {:.1} Pa, difference {diff:.1} Pa against {expect:.1}",
        mean(&top),
        mean(&bottom)
    );
    assert!(top.len() >= 20 && top.iter().chain(&bottom).all(|p| p.is_finite()));
    assert!((diff - expect).abs() <= 0.10 * expect, "bottom minus top {diff:.1} Pa, rho0 g L {expect:.1} Pa");
}

const BLOB: &str = r#"
name: blob_hits_box
gravity_m_s2: [0.0, 0.0, 0.0]
container: { size_m: [0.6, 0.4, 0.4], origin_m: [-0.3, -0.2, -0.2] }
fluid_blocks:
  - { min_m: [-0.12, -0.02, -0.02], max_m: [-0.08, 0.02, 0.02], velocity_m_s: [1.0, 0.0, 0.0] }
solver: { particle_radius_m: 0.002, viscosity_alpha: 0.05, speed_of_sound_m_s: 15.0 }
time_stepping: { mode: global_cfl, dt_min_s: 1.0e-7, dt_max_s: 1.0e-3 }
duration_s: 0.12
bodies:
  - { name: box, shape: { type: box, size_m: [0.04, 0.04, 0.04] }, density_kg_m3: 1000.0, position_m: [0.0, 0.0, ZOFF] }
probes:
  - { name: box, kind: body_state, body: box, rate_hz: 200 }
"#;

/// Momentum of fluid and body, with the impulse in flight from fluid to body (DFSPH's
/// divergence-free solve acts on the fluid at a step's end and on the body in the next,
/// and its added-mass stabilisation passes the fluid's force on over a few steps).
fn momentum(sim: &Simulation) -> [f64; 3] {
    let m = sim.world.params.mass as f64;
    let mut p = [0.0; 3];
    for v in &sim.world.fluid.v {
        for a in 0..3 {
            p[a] += m * v[a] as f64;
        }
    }
    let c = sim.coupling.as_ref().expect("coupled");
    let rb = c.rigid.body(0);
    let (mb, vb) = (rb.mass() as f64, rb.linvel());
    let (flight, held) = (sim.world.pending_body_impulse(0), c.rigid.deferred_impulse(0));
    let flight = [0, 1, 2].map(|a| flight[a] + held[a] as f64);
    [p[0] + mb * vb.x as f64 + flight[0], p[1] + mb * vb.y as f64 + flight[1], p[2] + mb * vb.z as f64 + flight[2]]
}

#[test]
fn a_blob_hitting_a_free_body_conserves_momentum_and_an_off_centre_hit_spins_it_the_right_way() {
    blob_hits_body(Method::Wcsph);
}

#[test]
fn a_blob_hitting_a_free_body_conserves_momentum_and_an_off_centre_hit_spins_it_the_right_way_dfsph() {
    blob_hits_body(Method::dfsph());
}

fn blob_hits_body(method: Method) {
    // Far walls (the blob never reaches them in 0.12 s) and no gravity: only fluid and body.
    for (zoff, expect_spin) in [("0.0", false), ("0.012", true)] {
        let scene =
            Scene::from_yaml(&BLOB.replace("ZOFF", zoff), "blob.yaml", "blob").expect("scene").with_method(method);
        let mut sim = Simulation::new(&scene).expect("builds");
        let p0 = momentum(&sim);
        let norm0 = (p0[0] * p0[0] + p0[1] * p0[1] + p0[2] * p0[2]).sqrt();
        assert!(norm0 > 0.0);
        let mut worst = 0.0f64;
        while sim.t < scene.duration - 1e-9 {
            sim.step(scene.duration - sim.t).expect("step");
            let p = momentum(&sim);
            let err = ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt() / norm0;
            worst = worst.max(err);
        }
        assert_eq!(sim.world.escaped, 0);
        let c = sim.coupling.as_ref().expect("coupled");
        let vb = c.rigid.body(0).linvel();
        assert!(vb.x > 0.05, "the blob pushed the body along +x ({} m/s)", vb.x);
        // The blob starts 4 cm from the box (its particles reach 2.8 cm from its centre,
        // the margin is 1.5 h = 1.2 cm): until it comes near, the box's boundary
        // particles are neither moved nor re-sorted, and the momentum above is exact.
        let (skipped, _) = c.skipped();
        assert!(skipped > 0, "the box's particles were left in place while no fluid was near");
        // 1e-4: the issue's bound; pair forces are exactly antisymmetric in f32 and
        // the body gets exactly the negated boundary terms, so only rounding remains.
        assert!(worst <= 1e-4, "{}, z offset {zoff}: momentum drift {worst:.2e} of the total", method.name());
        let w = c.rigid.body(0).angvel();
        if expect_spin {
            // The body sits 12 mm above the blob's axis, so the blob hits below its
            // centre while pushing +x: torque (0, 0, -z) x (F, 0, 0) = (0, -zF, 0), about -y.
            assert!(w.y < -0.1, "a hit below the centre spins about -y, got {w:?}");
        }
        eprintln!(
            "blob, {}, z offset {zoff}: momentum drift {worst:.2e}, body v {:.3} m/s, spin y {:.3} rad/s",
            method.name(),
            vb.x,
            w.y
        );
    }
}

#[test]
fn the_flap_gate_hinge_holds_its_limits_while_water_pushes_it() {
    let scene = Scene::load(&repo_path("config/scenes/flap_gate.yaml")).expect("scene");
    let sim = run(&scene);
    let s = body_series(&sim, "flap");
    let angle = |b: &fluidrig_sim::coupling::BodyState| {
        let q = b.orientation_xyzw;
        // The flap turns about y only: the quaternion is (0, sin(a/2), 0, cos(a/2)).
        assert!(q[0].abs() < 1e-3 && q[2].abs() < 1e-3, "a turn about y only: {q:?}");
        2.0 * q[1].atan2(q[3])
    };
    let mut lowest = 0.0f64;
    for (t, b) in &s {
        let a = angle(b);
        lowest = lowest.min(a);
        // Limits -0.5 .. 0.05 rad (urdf/flap_gate.urdf); 0.01 rad for the joint solver's
        // give.
        assert!((-0.51..=0.06).contains(&a), "t = {t:.3}: hinge angle {a:.4} rad past its limits");
        // The hinge holds the flap: its frame's origin is the hinge, 0.1 m above the floor.
        let p = b.position_m;
        let off = ((p[0] - 0.25).powi(2) + (p[1] - 0.05).powi(2) + (p[2] - 0.1).powi(2)).sqrt();
        assert!(off < 1e-3, "t = {t:.3}: the flap left its hinge by {off:.5} m");
    }
    assert!(lowest < -0.45, "the water swung the flap onto its stop ({lowest:.3} rad)");
}
