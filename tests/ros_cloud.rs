//! The fluid as sensor_msgs/PointCloud2: layout, values, splitting and decimation.

mod common;
use common::repo_path;
use fluidrig::msgs::cloud::{read_field, CloudLayout, Extra, Oversize, Time, FLOAT32};
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::Simulation;
use fluidrig_sim::snapshot::{FluidSnapshot, Snapshot};

fn falling_column() -> Simulation {
    let scene = Scene::load(&repo_path("config/scenes/dam_break_martin_moyce.yaml")).expect("scene");
    let mut sim = Simulation::new(&scene).expect("sim");
    sim.run_until(0.02, |_| {}).expect("run");
    sim
}

/// The fluid of `sim` as the node takes it, with every field a cloud may carry.
fn fluid(sim: &Simulation) -> FluidSnapshot {
    let all = [Extra::Speed, Extra::Pressure, Extra::Density];
    Snapshot::capture(sim, Some(&all)).fluid.expect("asked for the fluid")
}

fn layout(max_points: usize, oversize: Oversize) -> CloudLayout {
    CloudLayout {
        extras: vec![Extra::Speed, Extra::Pressure, Extra::Density],
        frame_id: "world".into(),
        max_points,
        oversize,
    }
}

#[test]
fn a_cloud_carries_every_particle_with_its_fields() {
    let sim = falling_column();
    let n = sim.world.fluid.len();
    let clouds = layout(usize::MAX, Oversize::Split).clouds(&fluid(&sim), sim.t);
    assert_eq!(clouds.len(), 1);
    let c = &clouds[0];
    let names: Vec<&str> = c.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["x", "y", "z", "speed", "pressure", "density"]);
    assert!(c
        .fields
        .iter()
        .enumerate()
        .all(|(i, f)| f.offset == 4 * i as u32 && f.datatype == FLOAT32 && f.count == 1));
    assert_eq!((c.height, c.width, c.point_step, c.row_step), (1, n as u32, 24, 24 * n as u32));
    assert_eq!(c.data.len(), 24 * n);
    assert!(!c.is_bigendian && c.is_dense);
    assert_eq!(c.header.frame_id, "world");
    assert!((c.header.stamp.secs() - sim.t).abs() < 1e-9, "stamped with simulated time");
    let f = &sim.world.fluid;
    let (x, z, speed, rho) = (
        read_field(c, "x").expect("x"),
        read_field(c, "z").expect("z"),
        read_field(c, "speed").expect("s"),
        read_field(c, "density").expect("d"),
    );
    for i in 0..n {
        assert_eq!(x[i], f.x[i].x);
        assert_eq!(z[i], f.x[i].z);
        assert_eq!(speed[i], f.v[i].norm());
        assert_eq!(rho[i], f.rho[i]);
    }
    let p = read_field(c, "pressure").expect("p");
    assert!(p.iter().all(|v| v.is_finite()) && p.iter().any(|&v| v > 0.0), "pressures are there");
    assert!(speed.iter().any(|&s| s > 0.1), "the column is falling");
}

#[test]
fn large_frames_split_into_clouds_or_are_decimated() {
    let sim = falling_column();
    let n = sim.world.fluid.len();
    let max = n / 3 + 7;
    let split = layout(max, Oversize::Split).clouds(&fluid(&sim), sim.t);
    assert_eq!(split.len(), n.div_ceil(max));
    assert!(split.iter().all(|c| c.width as usize <= max && c.header == split[0].header));
    assert_eq!(split.iter().map(|c| c.width as usize).sum::<usize>(), n, "every particle once");
    let xs: Vec<f32> = split.iter().flat_map(|c| read_field(c, "x").expect("x")).collect();
    assert_eq!(xs, sim.world.fluid.x.iter().map(|p| p.x).collect::<Vec<_>>());

    let dec = layout(max, Oversize::Decimate).clouds(&fluid(&sim), sim.t);
    assert_eq!(dec.len(), 1);
    assert_eq!(dec[0].width as usize, max);
    let xd = read_field(&dec[0], "x").expect("x");
    // Evenly spaced over the particles: the first and one near the last are kept.
    assert_eq!(xd[0], sim.world.fluid.x[0].x);
    assert_eq!(xd[max - 1], sim.world.fluid.x[(max - 1) * n / max].x);
}

#[test]
fn times_and_field_names_convert() {
    assert_eq!(Time::from_secs(1.25), Time { sec: 1, nanosec: 250_000_000 });
    assert_eq!(Time::from_secs(-1.0), Time { sec: 0, nanosec: 0 });
    assert!((Time::from_secs(12.3456789).secs() - 12.3456789).abs() < 1e-9);
    assert_eq!(Extra::parse("pressure"), Ok(Extra::Pressure));
    assert!(Extra::parse("vorticity").expect_err("unknown").contains("speed, pressure or density"));
}
