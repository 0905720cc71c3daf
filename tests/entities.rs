//! Bodies spawned, deleted and placed while a scene runs (what the node's services do),
//! without ROS: the world stays consistent and a refused edit changes nothing.

mod common;
use common::repo_path;
use fluidrig_sim::entities::EditError;
use fluidrig_sim::scene::{Body, BodySource, Scene};
use fluidrig_sim::sim::Simulation;
use std::sync::Arc;

const CUBE: &str = r#"<robot name="cube"><link name="base">
  <inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link></robot>"#;

fn body(name: &str, text: &str, at: [f64; 3]) -> Body {
    Body {
        name: name.into(),
        source: BodySource::UrdfText { text: Arc::from(text), label: format!("test `{name}`"), fixed_root: false },
        position: at,
        rpy: [0.0; 3],
        dynamic: true,
        linear_velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    }
}

fn sim() -> Simulation {
    let scene = Scene::load(&repo_path("config/scenes/ros_test_tank.yaml")).expect("scene");
    Simulation::new_editable(&scene).expect("builds")
}

#[test]
fn spawn_delete_and_place_keep_the_world_consistent() {
    let mut s = sim();
    let names = |s: &Simulation| s.entities().into_iter().map(|e| e.name).collect::<Vec<_>>();
    assert_eq!(names(&s), ["box", "pillar"]);
    let (n0, b0) = (s.world.fluid.len(), s.world.boundary.len());

    // Into the middle of the water block (z 0.1..0.2): the fluid there makes way.
    let removed = s.spawn(body("cube", CUBE, [0.07, 0.1, 0.15]), None).expect("spawns");
    // A 5 cm cube with half a spacing (1 cm) of margin takes (5+2)^3 / 2^3 ~ 43 lattice
    // sites of 2 cm at most, and at least the 2^3 sites wholly inside it.
    assert!((8..=64).contains(&removed), "fluid removed by the spawn: {removed}");
    assert_eq!(s.world.fluid.len(), n0 - removed);
    assert_eq!(names(&s), ["box", "pillar", "cube"]);
    let added = s.world.boundary.len() - b0;
    assert!(added > 0 && s.world.body_forces.len() == 3 && s.world.body_moves == [true, false, true]);
    for _ in 0..50 {
        s.step(f64::INFINITY).expect("steps with the spawned body");
    }
    let st = s.entity_state("cube").expect("state");
    assert!(st.position_m.iter().all(|x| x.is_finite()));

    // Refused edits change nothing.
    let hash = s.state_hash();
    assert_eq!(s.spawn(body("cube", CUBE, [0.1, 0.1, 0.3]), None), Err(EditError::NameTaken("cube".into())));
    assert!(matches!(s.spawn(body("bad", "<robot name='x'><link", [0.1, 0.1, 0.3]), None), Err(EditError::Parse(_))));
    assert!(matches!(s.spawn(body("far", CUBE, [0.1, 0.1, 3.0]), None), Err(EditError::BadPose(_))));
    assert!(matches!(s.spawn(body("a/b", CUBE, [0.1, 0.1, 0.3]), None), Err(EditError::BadName(_))));
    assert_eq!(s.delete("nope"), Err(EditError::NotFound("nope".into())));
    assert_eq!(s.state_hash(), hash);
    assert_eq!(names(&s), ["box", "pillar", "cube"]);

    // Deleting the box (first) renumbers the others' particles; the cube still moves.
    s.delete("box").expect("deletes");
    assert_eq!(names(&s), ["pillar", "cube"]);
    assert_eq!(s.world.body_moves, [false, true]);
    let c = s.coupling.as_ref().expect("coupling");
    let src = &s.world.boundary_source;
    for (i, b) in c.bodies.iter().enumerate() {
        assert!(src.body[b.range.clone()].iter().all(|&id| id as usize == i), "particles of `{}` renumbered", b.name);
    }

    // Place the cube above the water, falling: it is where it was put, then falls.
    let pose = nalgebra::Isometry3::translation(0.2, 0.1, 0.3);
    s.set_entity_state("cube", &pose, [0.0, 0.0, -0.5], [0.0; 3]).expect("placed");
    let st = s.entity_state("cube").expect("state");
    assert!((st.position_m[2] - 0.3).abs() < 1e-6 && (st.linear_velocity_m_s[2] + 0.5).abs() < 1e-6);
    for _ in 0..100 {
        s.step(f64::INFINITY).expect("steps");
    }
    // 100 steps of 0.2 ms at -0.5 m/s under gravity: 1.0 cm + 0.2 cm down (no water there).
    let z = s.entity_state("cube").expect("state").position_m[2];
    assert!((z - (0.3 - 0.5 * 0.02 - 0.5 * 9.81 * 0.02 * 0.02)).abs() < 1e-3, "cube fell to {z}");
}

/// Issue 22: a spawned URDF whose collision origin is NaN was accepted and its samples
/// "displaced" the whole fluid. It is refused, naming the link, and nothing changes.
#[test]
fn issue_22_nan_collision_origin_is_refused_and_the_fluid_kept() {
    const NAN_ORIGIN: &str = r#"<robot name="nan_o"><link name="base">
  <inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><origin xyz="nan 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link></robot>"#;
    let mut s = sim();
    let (n0, hash) = (s.world.fluid.len(), s.state_hash());
    let e = s.spawn(body("nan_o", NAN_ORIGIN, [0.07, 0.1, 0.15]), None).expect_err("a NaN origin is refused");
    let msg = e.to_string();
    assert!(msg.contains("link `base`") && msg.contains("origin must be finite"), "{msg}");
    assert_eq!(s.world.fluid.len(), n0, "no fluid made way");
    assert_eq!(s.state_hash(), hash, "the refused spawn changed nothing");
    assert_eq!(s.entities().len(), 2);
}

/// Issue 22: a spawned 1e7 m box made the node abort in the allocator. It is refused
/// before it is sampled, and the scene goes on unchanged.
#[test]
fn issue_22_an_oversized_spawn_is_refused_and_the_scene_goes_on() {
    const BIG: &str = r#"<robot name="big"><link name="base">
  <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><geometry><box size="1e7 1e7 1e7"/></geometry></collision></link></robot>"#;
    let mut s = sim();
    let (n0, hash) = (s.world.fluid.len(), s.state_hash());
    let e = s.spawn(body("big", BIG, [0.07, 0.1, 0.15]), None).expect_err("too big to sample");
    assert!(e.to_string().contains("memory budget"), "{e}");
    assert_eq!((s.world.fluid.len(), s.state_hash(), s.entities().len()), (n0, hash, 2));
    s.step(f64::INFINITY).expect("the scene goes on");
}

/// Issue 22: a simulation built within a budget (the node's `max_memory_gib`) refuses a
/// spawn that fits the machine but not the budget, and keeps what it has.
#[test]
fn issue_22_a_spawn_over_the_simulations_budget_is_refused() {
    use fluidrig_sim::budget::{Budget, Estimate};
    let scene = Scene::load(&repo_path("config/scenes/ros_test_tank.yaml")).expect("scene");
    // Room for the scene and half as much again: a 1 m box's surface (6 m^2, some 30,000
    // samples at this scene's radius) is far beyond that.
    let budget = Budget { bytes: 1.5 * Estimate::of(&scene).bytes(), why: "test" };
    let mut s = Simulation::within(&scene, true, budget).expect("the scene fits");
    let n0 = s.world.fluid.len();
    let e = s.spawn(body("slab", &CUBE.replace("0.05 0.05 0.05", "1 1 1"), [0.07, 0.1, 0.15]), None).expect_err("over");
    assert!(e.to_string().contains("over the memory budget") && e.to_string().contains("(test)"), "{e}");
    assert_eq!((s.world.fluid.len(), s.entities().len()), (n0, 2));
    s.spawn(body("cube", CUBE, [0.07, 0.1, 0.15]), None).expect("a 5 cm cube fits");
}

/// Issue 22: any DDS participant can spawn, so a spawned URDF may read files only
/// under the spawn roots; outside them the refusal is the same whether the file exists
/// or not (a remote caller learns nothing about the host's files), and a mesh under a
/// root loads as before.
#[test]
fn issue_22_spawned_files_outside_the_roots_are_refused_alike() {
    use fluidrig_sim::assets::FileRoots;
    let dir = std::env::temp_dir().join(format!("fluidrig-roots-{}", std::process::id()));
    let (inside, outside) = (dir.join("inside"), dir.join("outside"));
    for d in [&inside, &outside] {
        std::fs::create_dir_all(d).expect("temp dir");
    }
    std::fs::copy(repo_path("urdf/meshes/cube.stl"), inside.join("cube.stl")).expect("mesh");
    std::fs::copy(repo_path("urdf/meshes/cube.stl"), outside.join("cube.stl")).expect("mesh");
    std::fs::write(outside.join("cube.urdf"), CUBE).expect("urdf");
    // A link inside the root that points out of it.
    let _ = std::os::unix::fs::symlink(&outside, inside.join("escape"));
    let roots = FileRoots::new([inside.clone()]);
    let mesh = |file: &str| {
        CUBE.replace("<box size=\"0.05 0.05 0.05\"/>", &format!("<mesh filename=\"{file}\" scale=\"0.5 0.5 0.5\"/>"))
    };
    let mut s = sim();
    let (n0, hash) = (s.world.fluid.len(), s.state_hash());
    let refusal = |s: &mut Simulation, b: Body, shown: &str| {
        let e = s.spawn(b, Some(&roots)).expect_err("outside the roots");
        // The caller's own words come back; nothing else about the path.
        let msg = e.to_string().replace(shown, "PATH");
        assert!(msg.contains("spawn roots") && !msg.contains("not found") && !msg.contains("no such"), "{msg}");
        (std::mem::discriminant(&e), msg)
    };
    let mut seen = Vec::new();
    for file in [outside.join("cube.stl"), outside.join("missing.stl"), inside.join("escape/cube.stl")] {
        let url = format!("file://{}", file.display());
        seen.push(refusal(&mut s, body("m", &mesh(&url), [0.07, 0.1, 0.15]), &url));
    }
    assert!(matches!(
        s.spawn(body("m", &mesh("file:///etc/passwd"), [0.07, 0.1, 0.15]), Some(&roots)),
        Err(EditError::MissingAssets(_))
    ));
    for file in [outside.join("cube.urdf"), outside.join("missing.urdf"), inside.join("../outside/cube.urdf")] {
        let b = Body {
            source: BodySource::Urdf { path: file.clone(), fixed_root: false },
            ..body("u", CUBE, [0.07, 0.1, 0.15])
        };
        let shown = file.display().to_string();
        let (kind, msg) = refusal(&mut s, b, &shown);
        assert_eq!(kind, std::mem::discriminant(&EditError::NoResource(String::new())), "{msg}");
        seen.push((kind, msg));
    }
    assert!(seen[..3].windows(2).all(|w| w[0] == w[1]), "mesh refusals differ: {seen:?}");
    assert!(seen[3..].windows(2).all(|w| w[0] == w[1]), "URDF refusals differ: {seen:?}");
    assert_eq!((s.world.fluid.len(), s.state_hash(), s.entities().len()), (n0, hash, 2), "nothing changed");
    // Under the root: a missing file is said to be missing, a present one loads.
    let url = format!("file://{}", inside.join("missing.stl").display());
    let e = s.spawn(body("m", &mesh(&url), [0.07, 0.1, 0.15]), Some(&roots)).expect_err("missing");
    assert!(e.to_string().contains("not found"), "{e}");
    let url = format!("file://{}", inside.join("cube.stl").display());
    s.spawn(body("m", &mesh(&url), [0.07, 0.1, 0.15]), Some(&roots)).expect("a mesh under the root spawns");
    let _ = std::fs::remove_dir_all(&dir);
}
