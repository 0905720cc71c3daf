//! URDF loading: fixed joints merge links with the right mass and centre of mass,
//! package:// paths resolve, moving joints keep their frames, and bad URDFs give
//! errors that name the file and the element.

mod common;
use common::{repo_path, temp_dir};
use fluidrig_sim::assets::{load_robot, JointKind, ShapeSource};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    temp_dir("urdf").join(name)
}

#[test]
fn fixed_joints_merge_links_with_total_mass_and_centre_of_mass() {
    let m = load_robot(&repo_path("urdf/sculpture.urdf"), &[], None).expect("loads");
    assert_eq!(m.groups.len(), 1, "plinth and torus are one rigid body");
    let g = &m.groups[0];
    assert_eq!(g.links.len(), 2);
    assert!((g.mass - (8.1 + 8.53)).abs() < 1e-12, "mass {}", g.mass);
    // Plinth's centre at z = 0.025, the torus's at its joint, z = 0.19.
    let z = (8.1 * 0.025 + 8.53 * 0.19) / (8.1 + 8.53);
    assert!((g.com - nalgebra::Vector3::new(0.0, 0.0, z)).norm() < 1e-12, "com {:?}", g.com);
    // Parallel axis: izz is the sum (both centres on the z axis), ixx gains m d^2.
    assert!((g.inertia[(2, 2)] - (0.0608 + 0.0921)).abs() < 1e-9);
    let d1: f64 = z - 0.025;
    let d2: f64 = 0.19 - z;
    let ixx = 0.0371 + 8.1 * d1 * d1 + 0.0496 + 8.53 * d2 * d2;
    assert!((g.inertia[(0, 0)] - ixx).abs() < 1e-9, "ixx {} vs {ixx}", g.inertia[(0, 0)]);
    assert_eq!(g.shapes.len(), 2);
    let (torus_pose, torus) = g.shapes.iter().find(|(_, s)| matches!(s, ShapeSource::Mesh { .. })).expect("mesh");
    assert!((torus_pose.translation.vector.z - 0.19).abs() < 1e-12, "the torus's collision sits at its joint");
    assert!(matches!(torus, ShapeSource::Mesh { path, .. } if path.ends_with("meshes/torus.obj")));
}

#[test]
fn revolute_joint_keeps_its_frame_and_limits() {
    let m = load_robot(&repo_path("urdf/flap_gate.urdf"), &[], None).expect("loads");
    assert_eq!(m.groups.len(), 2);
    assert_eq!(m.joints.len(), 1);
    let j = &m.joints[0];
    assert_eq!(j.kind, JointKind::Revolute { limits: Some([-0.5, 0.05]) });
    assert!((j.anchor_in_parent - nalgebra::Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
    assert!(j.anchor_in_child.norm() < 1e-12);
    assert!((j.axis_in_parent - nalgebra::Vector3::y()).norm() < 1e-12);
    assert_eq!(m.groups[m.root].name, "bar");
}

#[test]
fn package_paths_resolve_meshes() {
    let root = tmp("pkgs");
    let meshes = root.join("my_pkg").join("meshes");
    std::fs::create_dir_all(&meshes).expect("dirs");
    std::fs::copy(repo_path("urdf/meshes/cube.stl"), meshes.join("cube.stl")).expect("copy");
    let urdf = tmp("pkg.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="r"><link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
           <collision><geometry><mesh filename="package://my_pkg/meshes/cube.stl" scale="2 2 2"/></geometry></collision></link></robot>"#,
    )
    .expect("write");
    let m = load_robot(&urdf, std::slice::from_ref(&root), None).expect("resolves");
    let ShapeSource::Mesh { path, scale } = &m.groups[0].shapes[0].1 else { panic!("mesh") };
    assert_eq!(path, &meshes.join("cube.stl"));
    assert_eq!(*scale, [2.0; 3]);
}

#[test]
fn bad_urdfs_name_the_file_and_the_element() {
    let cases: [(&str, &str, &[&str]); 9] = [
        ("notxml.urdf", "this is not xml <", &["notxml.urdf", "cannot read the URDF"]),
        (
            "noattr.urdf",
            r#"<robot name="r"><link name="a"><collision><geometry><box/></geometry></collision></link></robot>"#,
            &["noattr.urdf"],
        ),
        (
            "nomesh.urdf",
            r#"<robot name="r"><link name="a"><collision><geometry><mesh filename="meshes/none.stl"/></geometry></collision></link></robot>"#,
            &["nomesh.urdf", "link `a`", "none.stl"],
        ),
        (
            "negmass.urdf",
            r#"<robot name="r"><link name="a"><inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#,
            &["negmass.urdf", "link `a`", "mass"],
        ),
        (
            "nan.urdf",
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 NaN 0"/></joint></robot>"#,
            &["nan.urdf", "joint `j`", "finite"],
        ),
        (
            "nan_collision_origin.urdf",
            r#"<robot name="r"><link name="a"><collision><origin xyz="nan 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link></robot>"#,
            &["nan_collision_origin.urdf", "link `a`", "collision 0", "origin must be finite", "NaN"],
        ),
        (
            "nan_limit.urdf",
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="hinge" type="revolute"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/><limit lower="nan" upper="1" effort="1" velocity="1"/></joint></robot>"#,
            &["nan_limit.urdf", "joint `hinge`", "limits must be finite"],
        ),
        (
            // Issue 22: a negative principal moment passed (finite is not enough).
            "neginertia.urdf",
            r#"<robot name="r"><link name="a"><inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="-1e-3" iyz="0" izz="1e-3"/></inertial></link></robot>"#,
            &["neginertia.urdf", "link `a`", "positive semi-definite", "-1.000e-3"],
        ),
        (
            "badjoint.urdf",
            r#"<robot name="r"><link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="zz"/></joint></robot>"#,
            &["badjoint.urdf", "zz"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = tmp(name);
        std::fs::write(&p, text).expect("write");
        let e = load_robot(&p, &[], None).expect_err(name).to_string();
        for n in needles {
            assert!(e.contains(n), "{name}: `{n}` in {e}");
        }
    }
}
