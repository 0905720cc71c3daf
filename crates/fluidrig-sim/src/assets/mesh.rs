//! Mesh files (STL, OBJ, COLLADA through mesh-loader) read into welded triangle meshes
//! ([`TriMesh`], whose level set samples them).

use fluidrig_sph::sampling::level_set::P3;
use fluidrig_sph::sampling::mesh::{TriMesh, WeldError};
use std::path::Path;

/// What was wrong with a mesh file.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{file}: cannot read the mesh: {source}")]
    Read { file: String, source: std::io::Error },
    #[error("{file}: malformed mesh: {why}")]
    Malformed { file: String, why: String },
    #[error("{file}: the mesh has no triangles")]
    Empty { file: String },
    #[error("{file}: the mesh is degenerate: {why}")]
    Degenerate { file: String, why: String },
    #[error("{file}: scale must be positive and finite on every axis, got {scale:?}")]
    BadScale { file: String, scale: [f64; 3] },
}

/// A caught panic's message, when its payload is a `&str` or a `String`.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned())
}

/// Reads a mesh file, applies `scale` per axis and welds coincident vertices
/// ([`TriMesh::weld`]). Returns the mesh and whether it is closed.
pub fn load_mesh(path: &Path, scale: [f64; 3]) -> Result<(TriMesh, bool), MeshError> {
    let file = path.display().to_string();
    if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err(MeshError::BadScale { file, scale });
    }
    // mesh-loader 0.1.13 panics on some malformed files (a COLLADA index past its
    // vertices, found by `fluidrig bench fuzz`): such a file is refused like any other
    // bad mesh, and the node goes on.
    let loaded =
        std::panic::catch_unwind(|| mesh_loader::Loader::default().load(path)).map_err(|p| MeshError::Malformed {
            file: file.clone(),
            why: panic_text(p.as_ref()).unwrap_or_else(|| "the mesh reader failed".into()),
        })?;
    let scene = loaded.map_err(|source| MeshError::Read { file: file.clone(), source })?;
    let mut raw_v = Vec::new();
    let mut raw_t = Vec::new();
    for m in &scene.meshes {
        let base = raw_v.len() as u32;
        raw_v.extend(
            m.vertices.iter().map(|v| P3::new(v[0] as f64 * scale[0], v[1] as f64 * scale[1], v[2] as f64 * scale[2])),
        );
        raw_t.extend(m.faces.iter().map(|f| [f[0] + base, f[1] + base, f[2] + base]));
    }
    TriMesh::weld(&raw_v, &raw_t).map_err(|e| match e {
        WeldError::Empty => MeshError::Empty { file },
        other => MeshError::Degenerate { file, why: other.why().into() },
    })
}
