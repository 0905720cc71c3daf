//! Issue 21: the TF tree the node publishes is shaped as the URDF is. Every link is an
//! `ENTITY/LINK` frame, parented as in the URDF, and the root link hangs off the world
//! frame. Fixed joints go on `/tf_static`. A hinge's joint state is the angle its
//! link's pose makes. The URDF text is the entity's robot_description. The messages
//! are checked here as the node builds them; tests/ros/node_client.py checks them on
//! the wire.

mod common;
use common::repo_path;
use fluidrig::msgs::topics::FrameMessages;
use fluidrig::msgs::TransformStamped;
use fluidrig_sim::scene::Scene;
use fluidrig_sim::sim::Simulation;
use fluidrig_sim::snapshot::Snapshot;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;

fn snapshot(scene: &str) -> (Snapshot, Scene) {
    let scene = Scene::load(&repo_path(scene)).expect("scene");
    let sim = Simulation::new(&scene).expect("builds");
    (Snapshot::capture(&sim, None), scene)
}

fn iso(t: &TransformStamped) -> Isometry3<f64> {
    let (p, q) = (&t.transform.translation, &t.transform.rotation);
    Isometry3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// Every transform of a frame's messages, by child frame: (parent, transform, static).
fn transforms(m: &FrameMessages) -> HashMap<String, (String, Isometry3<f64>, bool)> {
    let mut out = HashMap::new();
    for (msg, fixed) in [(&m.tf, false), (&m.tf_static, true)] {
        for t in msg.iter().flat_map(|m| m.transforms.iter()) {
            let old = out.insert(t.child_frame_id.clone(), (t.header.frame_id.clone(), iso(t), fixed));
            assert!(old.is_none(), "{} has one parent", t.child_frame_id);
        }
    }
    out
}

/// The world pose of `frame`, composed down the tree.
fn world_pose(all: &HashMap<String, (String, Isometry3<f64>, bool)>, frame: &str) -> Isometry3<f64> {
    match all.get(frame) {
        Some((parent, t, _)) => world_pose(all, parent) * t,
        None => Isometry3::identity(),
    }
}

#[test]
fn the_flap_gates_tree_follows_its_urdf_and_the_hinge_angle_is_the_flaps() {
    let (mut snap, _) = snapshot("config/scenes/flap_gate.yaml");
    // Swing the flap by 0.3 rad about its hinge (the y axis through the joint's origin,
    // 0.1 m above the bar's frame, which the scene puts at (0.25, 0.05, 0)).
    let angle = 0.3;
    let hinge = Vector3::new(0.25, 0.05, 0.1);
    let flap = snap.bodies.iter_mut().find(|b| b.frame == "gate/flap").expect("the flap's group");
    let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), angle);
    flap.state.position_m = hinge.into();
    flap.state.orientation_xyzw = [q.i, q.j, q.k, q.w];

    let m = FrameMessages::of(&snap, None, "world", true);
    let all = transforms(&m);
    let mut frames: Vec<&str> = all.keys().map(|s| s.as_str()).collect();
    frames.sort();
    assert_eq!(frames, ["gate/bar", "gate/flap"], "one frame per link, named ENTITY/LINK");
    let (parent, _, fixed) = &all["gate/bar"];
    assert_eq!((parent.as_str(), *fixed), ("world", true), "the pinned root hangs off world, on /tf_static");
    let (parent, bar_to_flap, fixed) = &all["gate/flap"];
    assert_eq!((parent.as_str(), *fixed), ("gate/bar", false), "the flap hangs off the bar, on /tf");
    // bar -> flap is the joint's origin turned by the hinge angle. The bar's pose comes
    // from rapier in f32 (0.05 m is 7e-10 m off there): 1e-6 is f32's rounding at
    // these sizes, and far below any error that matters (a wrong parent or origin is
    // off by centimetres, a wrong angle by 0.3 rad).
    const F32: f64 = 1e-6;
    let want = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), q);
    assert!((bar_to_flap.to_homogeneous() - want.to_homogeneous()).abs().max() < F32, "{bar_to_flap}");
    let flap_world = world_pose(&all, "gate/flap");
    assert!((flap_world.translation.vector - hinge).norm() < F32, "the tree puts the flap where its body is");

    let (entity, js) = m.joint_states.iter().find(|(e, _)| e == "gate").expect("the gate's joint states");
    assert_eq!((entity.as_str(), js.name.as_slice()), ("gate", ["hinge".to_string()].as_slice()));
    assert!((js.position[0] - angle).abs() < F32, "the hinge reads the flap's angle: {}", js.position[0]);

    let text = std::fs::read_to_string(repo_path("urdf/flap_gate.urdf")).expect("urdf");
    assert_eq!(m.descriptions, vec![("gate".to_string(), text)], "the URDF text is the robot_description");
    let later = FrameMessages::of(&snap, None, "world", false);
    assert!(later.descriptions.is_empty() && later.tf_static.is_none(), "sent again only when the bodies change");
}

#[test]
fn the_sculptures_fixed_link_is_on_tf_static_at_its_joint_origin() {
    let (snap, scene) = snapshot("config/scenes/dam_break_sculpture.yaml");
    let m = FrameMessages::of(&snap, None, "world", true);
    let all = transforms(&m);
    let (parent, torus, fixed) = &all["sculpture/torus"];
    assert_eq!((parent.as_str(), *fixed), ("sculpture/plinth", true), "a fixed joint: on /tf_static, off its parent");
    // urdf/sculpture.urdf: <joint name="plinth_to_torus" type="fixed"> at xyz 0 0 0.19.
    // Within one rigid group the joint's origin is sent as the URDF gives it (f64).
    assert!((torus.translation.vector - Vector3::new(0.0, 0.0, 0.19)).norm() < 1e-12, "{torus}");
    let (parent, root, _) = &all["sculpture/plinth"];
    assert_eq!(parent, "world");
    let b = &scene.bodies[0];
    assert!((root.translation.vector - Vector3::from(b.position)).norm() < 1e-6, "the root where the scene puts it");
    assert!(m.joint_states.is_empty(), "no moving joint, no joint states");
    assert_eq!(m.descriptions.len(), 1);
}

#[test]
fn markers_show_the_tank_and_every_shape_meshes_included() {
    use fluidrig::msgs::markers::{kind, markers};
    let (snap, _) = snapshot("config/scenes/dam_break_sculpture.yaml");
    let m = markers(&snap, "world");
    assert_eq!(m.markers[0].action, kind::DELETEALL, "each array replaces the last");
    let tank: Vec<_> = m.markers.iter().filter(|k| k.ns == "tank").collect();
    assert_eq!(tank.len(), 1);
    assert_eq!((tank[0].kind, tank[0].points.len()), (kind::LINE_LIST, 24), "the tank's 12 edges");
    let shapes: usize = snap.bodies.iter().map(|b| b.shapes.len()).sum();
    assert_eq!(m.markers.len(), 2 + shapes, "one marker per collision shape");
    let mesh = m.markers.iter().find(|k| k.kind == kind::MESH_RESOURCE).expect("the sculpture's mesh");
    let path = mesh.mesh_resource.strip_prefix("file://").expect("a file:// resource");
    assert!(std::path::Path::new(path).is_file(), "the mesh file exists: {path}");
}
