//! `fluidrig sample` as a user meets it: URDF, mesh and scene inputs, the report and
//! the PLY, and clear errors for bad input.

mod common;
use common::{fluidrig, repo_path, temp_dir};

fn tmp(name: &str) -> std::path::PathBuf {
    temp_dir("sample").join(name)
}

#[test]
fn urdf_is_sampled_per_collision_shape_with_report_and_ply() {
    let urdf = repo_path("urdf/sculpture.urdf");
    let (ply, rep) = (tmp("s.ply"), tmp("s.json"));
    let out = fluidrig(&[
        "sample",
        urdf.to_str().expect("utf8"),
        "--radius",
        "0.01",
        "--out",
        ply.to_str().expect("utf8"),
        "--report",
        rep.to_str().expect("utf8"),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&rep).expect("report")).expect("json");
    let shapes = r["shapes"].as_array().expect("shapes");
    assert_eq!(shapes.len(), 2, "plinth box and torus mesh");
    let mut total = 0;
    for s in shapes {
        let q = &s["quality"];
        assert!(q["min_pair_distance"].as_f64().expect("min") >= 1.0 - 1e-6);
        assert!(q["largest_gap"].as_f64().expect("gap") <= 1.05);
        let hex = q["hexagonal_fraction"].as_f64().expect("hex");
        assert!((0.5..0.9).contains(&hex), "a maximal Poisson-disk set: {hex}");
        assert_eq!(s["violations"].as_array().expect("violations").len(), 30);
        for k in ["seeding", "relaxation", "maximality"] {
            assert!(s["seconds"][k].as_f64().is_some());
        }
        total += q["count"].as_u64().expect("count");
    }
    assert_eq!(r["total_samples"].as_u64(), Some(total));
    let text = std::fs::read_to_string(&ply).expect("ply");
    assert!(text.starts_with("ply\nformat ascii 1.0\n"));
    assert!(text.contains(&format!("element vertex {total}\n")));
    assert_eq!(text.lines().count() as u64, 9 + total);
    // The torus stands 0.19 m above the plinth, turned upright (rpy x = 90 degrees):
    // its samples reach 0.19 + 0.14 m.
    let top =
        text.lines().skip(9).map(|l| l.split(' ').nth(2).expect("z").parse::<f64>().expect("num")).fold(0.0, f64::max);
    assert!((top - 0.33).abs() < 0.01, "top of the sculpture at {top}");
}

#[test]
fn scene_walls_and_meshes_are_sampled() {
    let out = fluidrig(&["sample", repo_path("config/scenes/hydrostatic.yaml").to_str().expect("utf8")]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("container"));
    let out = fluidrig(&["sample", repo_path("urdf/meshes/cube.stl").to_str().expect("utf8"), "--radius", "0.01"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn open_mesh_warns_and_falls_back() {
    let out =
        fluidrig(&["sample", repo_path("urdf/meshes/open_sheet.obj").to_str().expect("utf8"), "--radius", "0.05"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("open_sheet.obj") && err.contains("unsigned"), "{err}");
}

#[test]
fn bad_sample_input_exits_2_naming_what_is_wrong() {
    let cube = repo_path("urdf/meshes/cube.stl");
    let c = cube.to_str().expect("utf8");
    for (args, needle) in [
        (vec!["sample", c], "--radius"),
        (vec!["sample", c, "--radius=-1"], "positive"),
        (vec!["sample", "/nonexistent/x.stl", "--radius", "0.01"], "/nonexistent/x.stl"),
        (vec!["sample", "/tmp/whatever.xyz", "--radius", "0.01"], "unknown input type"),
    ] {
        let out = fluidrig(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // A URDF naming a mesh that is not there, and one with a negative box size.
    let urdf = tmp("bad.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="r"><link name="a"><collision><geometry><mesh filename="package://nopkg/meshes/gone.stl"/></geometry></collision></link></robot>"#,
    )
    .expect("write");
    let out = fluidrig(&["sample", urdf.to_str().expect("utf8"), "--radius", "0.01"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.urdf") && err.contains("link `a`") && err.contains("gone.stl") && err.contains("tried"),
        "{err}"
    );
    std::fs::write(&urdf, r#"<robot name="r"><link name="b"><collision><geometry><box size="0.1 -0.2 0.1"/></geometry></collision></link></robot>"#)
        .expect("write");
    let out = fluidrig(&["sample", urdf.to_str().expect("utf8"), "--radius", "0.01"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("link `b`") && err.contains("box size[1] must be positive"), "{err}");
    std::fs::write(&urdf, "<robot name='r'><link").expect("write");
    let out = fluidrig(&["sample", urdf.to_str().expect("utf8"), "--radius", "0.01"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read the URDF"));
}
