//! Rigid bodies as URDF describes them: links' collision shapes (box, cylinder,
//! sphere, capsule, mesh with scale) and where their mesh files are.
//!
//! Mesh paths resolve in order: `file://` as given; `package://PKG/REST` under each of
//! the scene's package paths (as `PATH/PKG/REST`, then `PATH/REST`), then
//! `share/PKG/REST` under each entry of `AMENT_PREFIX_PATH`, then `REST` beside the
//! URDF; plain relative paths beside the URDF.

use crate::sampling::level_set::Primitive;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};

/// What was wrong with a URDF, and where.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    #[error("{file}: cannot read the URDF: {why}")]
    Urdf { file: String, why: String },
    #[error("{file}: link `{link}`: {why}")]
    Link { file: String, link: String, why: String },
    #[error("{file}: link `{link}`: mesh `{mesh}` not found (tried {tried})")]
    MeshNotFound { file: String, link: String, mesh: String, tried: String },
}

/// Geometry of one collision element.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeSource {
    Primitive(Primitive),
    Mesh { path: PathBuf, scale: [f64; 3] },
}

/// One collision element of a link, placed in the link's frame.
#[derive(Debug, Clone)]
pub struct CollisionShape {
    pub link: String,
    /// The element's name, or `LINK/collision_K`.
    pub name: String,
    pub origin: Isometry3<f64>,
    /// The link's pose in the root link's frame with every joint at zero.
    pub link_pose: Isometry3<f64>,
    pub shape: ShapeSource,
}

/// URDF `xyz` and `rpy` (fixed axes: roll about x, then pitch about y, then yaw about z).
pub fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Finds a mesh file named in a URDF (see the module comment for the order).
pub fn resolve_mesh_path(filename: &str, urdf_dir: &Path, package_paths: &[PathBuf]) -> Result<PathBuf, Vec<PathBuf>> {
    let mut tried = Vec::new();
    let mut candidates = Vec::new();
    if let Some(rest) = filename.strip_prefix("file://") {
        candidates.push(PathBuf::from(rest));
    } else if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, inner) = rest.split_once('/').unwrap_or((rest, ""));
        for p in package_paths {
            candidates.push(p.join(pkg).join(inner));
            candidates.push(p.join(inner));
        }
        if let Some(prefixes) = std::env::var_os("AMENT_PREFIX_PATH") {
            for pre in std::env::split_paths(&prefixes) {
                candidates.push(pre.join("share").join(pkg).join(inner));
            }
        }
        candidates.push(urdf_dir.join(inner));
    } else {
        candidates.push(urdf_dir.join(filename));
    }
    for c in candidates {
        if c.is_file() {
            return Ok(c);
        }
        tried.push(c);
    }
    Err(tried)
}

/// The collision shapes of every link of the URDF at `path`.
pub fn collision_shapes(path: &Path, package_paths: &[PathBuf]) -> Result<Vec<CollisionShape>, AssetError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| AssetError::Urdf { file: file.clone(), why: e.to_string() })?;
    let robot =
        urdf_rs::read_from_string(&text).map_err(|e| AssetError::Urdf { file: file.clone(), why: e.to_string() })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let poses = link_poses(&robot).map_err(|why| AssetError::Urdf { file: file.clone(), why })?;
    let mut out = Vec::new();
    for link in &robot.links {
        for (k, c) in link.collision.iter().enumerate() {
            let bad = |why: String| AssetError::Link { file: file.clone(), link: link.name.clone(), why };
            let positive = |what: &str, x: f64| {
                if x.is_finite() && x > 0.0 {
                    Ok(x)
                } else {
                    Err(bad(format!("{what} must be positive, got {x}")))
                }
            };
            let shape = match &c.geometry {
                urdf_rs::Geometry::Box { size } => {
                    let s = size.0;
                    for (a, x) in s.iter().enumerate() {
                        positive(&format!("box size[{a}]"), *x)?;
                    }
                    ShapeSource::Primitive(Primitive::Box { size: s })
                }
                urdf_rs::Geometry::Sphere { radius } => {
                    ShapeSource::Primitive(Primitive::Sphere { radius: positive("sphere radius", *radius)? })
                }
                urdf_rs::Geometry::Cylinder { radius, length } => ShapeSource::Primitive(Primitive::Cylinder {
                    radius: positive("cylinder radius", *radius)?,
                    length: positive("cylinder length", *length)?,
                }),
                urdf_rs::Geometry::Capsule { radius, length } => ShapeSource::Primitive(Primitive::Capsule {
                    radius: positive("capsule radius", *radius)?,
                    length: positive("capsule length", *length)?,
                }),
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]);
                    let found =
                        resolve_mesh_path(filename, dir, package_paths).map_err(|tried| AssetError::MeshNotFound {
                            file: file.clone(),
                            link: link.name.clone(),
                            mesh: filename.clone(),
                            tried: tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
                        })?;
                    ShapeSource::Mesh { path: found, scale }
                }
            };
            out.push(CollisionShape {
                link: link.name.clone(),
                name: c.name.clone().unwrap_or_else(|| format!("{}/collision_{k}", link.name)),
                origin: pose(c.origin.xyz.0, c.origin.rpy.0),
                link_pose: poses.get(&link.name).copied().unwrap_or_else(Isometry3::identity),
                shape,
            });
        }
    }
    Ok(out)
}

/// Pose of every link in the root link's frame with all joints at zero: the product of
/// joint origins down the tree. Errors on a joint naming an unknown link, or a loop.
pub fn link_poses(robot: &urdf_rs::Robot) -> Result<std::collections::HashMap<String, Isometry3<f64>>, String> {
    use std::collections::HashMap;
    let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let mut parent_of: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        for l in [&j.parent.link, &j.child.link] {
            if !names.contains(&l.as_str()) {
                return Err(format!("joint `{}` names link `{l}`, which the URDF does not define", j.name));
            }
        }
        if parent_of.insert(j.child.link.as_str(), j).is_some() {
            return Err(format!("link `{}` is the child of two joints", j.child.link));
        }
    }
    let mut poses = HashMap::new();
    for &name in &names {
        let mut chain = Vec::new();
        let mut at = name;
        while let Some(j) = parent_of.get(at) {
            chain.push(pose(j.origin.xyz.0, j.origin.rpy.0));
            at = j.parent.link.as_str();
            if chain.len() > names.len() {
                return Err(format!("the joints form a loop through link `{name}`"));
            }
        }
        let p = chain.iter().rev().fold(Isometry3::identity(), |acc, t| acc * t);
        poses.insert(name.to_string(), p);
    }
    Ok(poses)
}
