//! Mesh files sampled: the shipped torus on its surface, Poisson and maximal; STL welded,
//! closed and scaled; an open mesh as an unsigned distance; bad meshes named.

#[path = "../crates/fluidrig-sph/tests/support/mod.rs"]
mod support;

use fluidrig_sim::assets::mesh::{load_mesh, MeshError};
use fluidrig_sph::sampling::level_set::{LevelSet, P3};
use fluidrig_sph::sampling::mesh::MeshLevelSet;
use std::path::PathBuf;
use support::check;

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../urdf/meshes").join(name)
}

#[test]
fn shipped_torus_mesh_is_sampled_on_surface_poisson_and_maximal() {
    let (mesh, closed) = load_mesh(&shipped("torus.obj"), [1.0; 3]).expect("loads");
    assert!(closed, "the torus is closed");
    // Area of a torus 4 pi^2 R r = 0.158 m^2; the 48 x 24 facets lose about 1 %.
    let area = mesh.area();
    assert!((area - 4.0 * std::f64::consts::PI.powi(2) * 0.1 * 0.04).abs() < 0.02 * area, "area {area}");
    let r = 0.006;
    let ls = MeshLevelSet::new(mesh, closed, 4.0 * r);
    // Inside the tube, outside in the hole and beyond.
    // Inside the tube (beyond the band: -band), outside in the hole and beyond.
    assert!(ls.phi(&P3::new(0.1, 0.0, 0.0)) < 0.0);
    assert!((ls.phi(&P3::new(0.1, 0.0, 0.03)) + 0.01).abs() < 1e-3, "1 cm inside the tube wall");
    assert!(ls.phi(&P3::new(0.0, 0.0, 0.0)) > 0.0);
    assert!(ls.phi(&P3::new(0.3, 0.0, 0.0)) > 0.0);
    check("torus mesh", &ls, r, 20_000);
}

#[test]
fn stl_is_welded_closed_and_scaled() {
    let (mesh, closed) = load_mesh(&shipped("cube.stl"), [2.0, 1.0, 0.5]).expect("loads");
    assert!(closed, "welded STL cube is closed");
    assert_eq!(mesh.vertices.len(), 8);
    assert!((mesh.volume() - 0.2 * 0.1 * 0.05).abs() < 1e-9, "scaled, outward: {}", mesh.volume());
}

#[test]
fn open_mesh_falls_back_to_unsigned_distance() {
    let (mesh, closed) = load_mesh(&shipped("open_sheet.obj"), [1.0; 3]).expect("loads");
    assert!(!closed);
    let ls = MeshLevelSet::new(mesh, closed, 0.1);
    assert!(!ls.is_signed());
    assert!((ls.phi(&P3::new(0.5, 0.5, -0.05)) - 0.05).abs() < 1e-12, "unsigned below the sheet too");
}

fn temp(name: &str, bytes: &[u8]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fluidrig-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("dir");
    let p = d.join(name);
    std::fs::write(&p, bytes).expect("write");
    p
}

#[test]
fn bad_meshes_are_rejected_naming_the_file() {
    let missing = PathBuf::from("/nonexistent/part.stl");
    let e = load_mesh(&missing, [1.0; 3]).expect_err("missing");
    assert!(matches!(e, MeshError::Read { .. }) && e.to_string().contains("/nonexistent/part.stl"), "{e}");

    let garbage = temp("garbage.stl", b"solid x\nthis is not an stl\n");
    let e = load_mesh(&garbage, [1.0; 3]).expect_err("garbage");
    assert!(e.to_string().contains("garbage.stl"), "{e}");

    let empty = temp("empty.obj", b"# nothing\nv 0 0 0\nv 1 0 0\n");
    let e = load_mesh(&empty, [1.0; 3]).expect_err("empty");
    assert!(matches!(e, MeshError::Empty { .. }) && e.to_string().contains("empty.obj"), "{e}");

    let flat = temp("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let e = load_mesh(&flat, [1.0; 3]).expect_err("degenerate");
    assert!(matches!(e, MeshError::Degenerate { .. }) && e.to_string().contains("zero area"), "{e}");

    for scale in [[0.0, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, f64::NAN]] {
        let e = load_mesh(&shipped("cube.stl"), scale).expect_err("bad scale");
        assert!(matches!(e, MeshError::BadScale { .. }) && e.to_string().contains("cube.stl"), "{e}");
    }
}
