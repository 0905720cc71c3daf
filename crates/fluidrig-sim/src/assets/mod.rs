//! Rigid bodies as URDF describes them: links' collision shapes (box, cylinder,
//! sphere, capsule, mesh with scale) and where their mesh files are.
//!
//! Mesh paths resolve in order: `file://` as given; `package://PKG/REST` under each of
//! the scene's package paths (as `PATH/PKG/REST`, then `PATH/REST`), then
//! `share/PKG/REST` under each entry of `AMENT_PREFIX_PATH`, then `REST` beside the
//! URDF; plain relative paths beside the URDF.
//!
//! A spawned URDF (any DDS participant can send one) reads files only under
//! [`FileRoots`]: a path outside them is refused before anything is opened, with the
//! same words whether or not it exists.

pub mod mesh;

use fluidrig_sph::sampling::level_set::Primitive;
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
    #[error("{file}: link `{link}`: mesh `{mesh}` refused: {OUTSIDE_ROOTS}")]
    MeshOutsideRoots { file: String, link: String, mesh: String },
}

/// Why a spawned URDF's file was refused (said the same way whether or not it exists).
pub const OUTSIDE_ROOTS: &str = "a spawned URDF may name files only under the node's spawn roots \
     (the scene's package paths, AMENT_PREFIX_PATH's share folders and the `spawn_roots` parameter)";

/// The folders under which spawned URDFs may read files (canonical paths).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileRoots {
    roots: Vec<PathBuf>,
}

impl FileRoots {
    /// The folders in `paths` that exist (others can hold nothing).
    pub fn new(paths: impl IntoIterator<Item = PathBuf>) -> FileRoots {
        let mut roots: Vec<PathBuf> = paths.into_iter().filter_map(|p| p.canonicalize().ok()).collect();
        roots.sort();
        roots.dedup();
        FileRoots { roots }
    }

    /// `package_paths`, the `share` folder of every `AMENT_PREFIX_PATH` entry, and `extra`.
    pub fn with_ament(package_paths: &[PathBuf], extra: &[PathBuf]) -> FileRoots {
        let ament: Vec<PathBuf> = std::env::var_os("AMENT_PREFIX_PATH")
            .map(|v| std::env::split_paths(&v).map(|p| p.join("share")).collect())
            .unwrap_or_default();
        FileRoots::new(package_paths.iter().chain(&ament).chain(extra).cloned())
    }

    /// A running scene's roots: its package paths, AMENT_PREFIX_PATH and `extra`.
    pub fn for_scene(scene: &crate::scene::Scene, extra: &[PathBuf]) -> FileRoots {
        FileRoots::with_ament(&scene.package_paths, extra)
    }

    /// Whether `path` lies under a root. Decided on the path's words first (`..`
    /// folded), so nothing outside is touched; then, for what exists, on its canonical
    /// path (a link inside a root pointing out of it is refused); for what does not,
    /// on its deepest existing folder.
    pub fn admits(&self, path: &Path) -> bool {
        let abs = match std::env::current_dir() {
            Ok(cwd) if path.is_relative() => cwd.join(path),
            _ => path.to_path_buf(),
        };
        let mut folded = PathBuf::new();
        for c in abs.components() {
            match c {
                std::path::Component::ParentDir => {
                    folded.pop();
                }
                std::path::Component::CurDir => {}
                other => folded.push(other),
            }
        }
        let under = |p: &Path| self.roots.iter().any(|r| p.starts_with(r));
        if !under(&folded) {
            return false;
        }
        let mut at = folded.as_path();
        loop {
            if let Ok(c) = at.canonicalize() {
                return under(&c);
            }
            match at.parent() {
                Some(p) => at = p,
                None => return false,
            }
        }
    }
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

/// Finds a mesh file named in a URDF (see the module comment for the order); under
/// `roots`, candidates outside them are neither tried nor named. `Err` lists what was
/// tried (empty: every candidate lay outside the roots).
pub fn resolve_mesh_path(
    filename: &str,
    urdf_dir: &Path,
    package_paths: &[PathBuf],
    roots: Option<&FileRoots>,
) -> Result<PathBuf, Vec<PathBuf>> {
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
        if roots.is_some_and(|r| !r.admits(&c)) {
            continue;
        }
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
    let robot = parse_urdf(&read_urdf(path)?, &file)?;
    shapes_of(&robot, &file, path.parent().unwrap_or(Path::new(".")), package_paths, None)
}

fn read_urdf(path: &Path) -> Result<String, AssetError> {
    std::fs::read_to_string(path).map_err(|e| AssetError::Urdf { file: path.display().to_string(), why: e.to_string() })
}

fn parse_urdf(text: &str, file: &str) -> Result<urdf_rs::Robot, AssetError> {
    urdf_rs::read_from_string(text).map_err(|e| AssetError::Urdf { file: file.to_string(), why: e.to_string() })
}

/// The collision shapes of `robot`, read from `file` (for messages), its relative mesh
/// paths beside `dir`.
fn shapes_of(
    robot: &urdf_rs::Robot,
    file: &str,
    dir: &Path,
    package_paths: &[PathBuf],
    roots: Option<&FileRoots>,
) -> Result<Vec<CollisionShape>, AssetError> {
    let file = file.to_string();
    let poses = link_poses(robot).map_err(|why| AssetError::Urdf { file: file.clone(), why })?;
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
                    let found = resolve_mesh_path(filename, dir, package_paths, roots).map_err(|tried| {
                        let (file, link, mesh) = (file.clone(), link.name.clone(), filename.clone());
                        if tried.is_empty() {
                            AssetError::MeshOutsideRoots { file, link, mesh }
                        } else {
                            let tried = tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
                            AssetError::MeshNotFound { file, link, mesh, tried }
                        }
                    })?;
                    ShapeSource::Mesh { path: found, scale }
                }
            };
            let (xyz, rpy) = (c.origin.xyz.0, c.origin.rpy.0);
            if !xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
                return Err(bad(format!("collision {k}: origin must be finite, got xyz {xyz:?} rpy {rpy:?}")));
            }
            out.push(CollisionShape {
                link: link.name.clone(),
                name: c.name.clone().unwrap_or_else(|| format!("{}/collision_{k}", link.name)),
                origin: pose(xyz, rpy),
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

/// A group of links joined by fixed joints: one rigid body.
#[derive(Debug, Clone)]
pub struct LinkGroup {
    /// The group's top link, whose frame is the group's frame.
    pub name: String,
    pub links: Vec<String>,
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass in the group's frame.
    pub com: nalgebra::Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the group's frame.
    pub inertia: nalgebra::Matrix3<f64>,
    /// Collision shapes placed in the group's frame.
    pub shapes: Vec<(Isometry3<f64>, ShapeSource)>,
    /// The group's frame in the robot's root frame with every joint at zero.
    pub(crate) pose: Isometry3<f64>,
    /// Each of its links' frames in the group's frame (the top link's is the identity).
    pub link_poses: Vec<(String, Isometry3<f64>)>,
}

/// A moving joint between two groups.
#[derive(Debug, Clone, PartialEq)]
pub enum JointKind {
    /// Limits in radians, if any (continuous joints have none).
    Revolute { limits: Option<[f64; 2]> },
    /// Limits in metres.
    Prismatic { limits: [f64; 2] },
}

/// A moving joint, with its frame in both groups' frames (the axis is the frame's x).
#[derive(Debug, Clone)]
pub struct JointModel {
    pub name: String,
    pub kind: JointKind,
    pub(crate) parent: usize,
    pub(crate) child: usize,
    /// Joint position and unit axis in the parent group's frame.
    pub anchor_in_parent: nalgebra::Vector3<f64>,
    pub axis_in_parent: nalgebra::Vector3<f64>,
    /// The same in the child group's frame.
    pub anchor_in_child: nalgebra::Vector3<f64>,
    pub(crate) axis_in_child: nalgebra::Vector3<f64>,
}

/// A URDF as rigid bodies and joints: links merged across fixed joints.
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub name: String,
    pub groups: Vec<LinkGroup>,
    pub joints: Vec<JointModel>,
    /// Index of the group holding the root link.
    pub root: usize,
    /// The link tree as the URDF writes it (for TF and joint states).
    pub tree: std::sync::Arc<LinkTree>,
}

/// What a URDF joint is, as TF and `sensor_msgs/JointState` need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TreeJointKind {
    Fixed,
    Revolute,
    Prismatic,
}

/// One URDF joint: parent and child link, the child's frame in the parent's with the
/// joint at zero, and the unit axis in the child's (the joint's) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeJoint {
    pub name: String,
    pub kind: TreeJointKind,
    pub parent: String,
    pub child: String,
    pub origin: Isometry3<f64>,
    pub axis: nalgebra::Vector3<f64>,
}

/// A URDF's links as a tree: its root link, every joint, and the URDF text itself
/// (published as the entity's `robot_description`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkTree {
    pub root_link: String,
    pub joints: Vec<TreeJoint>,
    pub description: String,
}

/// A revolute or prismatic joint's limits, finite and in order.
fn joint_limits(file: &str, j: &urdf_rs::Joint) -> Result<[f64; 2], AssetError> {
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    if lo.is_finite() && hi.is_finite() && lo <= hi {
        Ok([lo, hi])
    } else {
        Err(AssetError::Urdf {
            file: file.to_string(),
            why: format!("joint `{}`: limits must be finite with lower <= upper, got lower {lo}, upper {hi}", j.name),
        })
    }
}

fn finite_pose(file: &str, what: &str, xyz: [f64; 3], rpy: [f64; 3]) -> Result<Isometry3<f64>, AssetError> {
    if xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
        Ok(pose(xyz, rpy))
    } else {
        Err(AssetError::Urdf {
            file: file.to_string(),
            why: format!("{what}: origin must be finite, got xyz {xyz:?} rpy {rpy:?}"),
        })
    }
}

/// Reads a URDF into rigid groups and joints. Fixed joints merge links into one group
/// (masses summed, centres of mass mass-weighted, inertias moved by the parallel-axis
/// theorem); revolute, continuous and prismatic joints join groups. Floating, planar
/// and spherical joints are refused with the joint named. Under `roots` (a spawned
/// URDF) the file and its meshes must lie under them.
pub fn load_robot(path: &Path, package_paths: &[PathBuf], roots: Option<&FileRoots>) -> Result<RobotModel, AssetError> {
    let file = path.display().to_string();
    if roots.is_some_and(|r| !r.admits(path)) {
        return Err(AssetError::Urdf { file, why: format!("refused: {OUTSIDE_ROOTS}") });
    }
    load_robot_text(&read_urdf(path)?, &file, path.parent().unwrap_or(Path::new(".")), package_paths, roots)
}

/// [`load_robot`] for URDF text (a spawn request's), named `file` in messages, its
/// relative mesh paths resolved beside `dir`.
pub fn load_robot_text(
    text: &str,
    file: &str,
    dir: &Path,
    package_paths: &[PathBuf],
    roots: Option<&FileRoots>,
) -> Result<RobotModel, AssetError> {
    use nalgebra::{Matrix3, Vector3};
    let robot = parse_urdf(text, file)?;
    let file = file.to_string();
    if robot.links.is_empty() {
        return Err(AssetError::Urdf { file, why: "the robot has no links".into() });
    }
    for j in &robot.joints {
        finite_pose(&file, &format!("joint `{}`", j.name), j.origin.xyz.0, j.origin.rpy.0)?;
    }
    let shapes = shapes_of(&robot, &file, dir, package_paths, roots)?;
    let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let idx = |n: &str| names.iter().position(|&m| m == n);
    // Union-find over fixed joints; the group's top link is the one nearest the root.
    let mut parent_of: Vec<Option<(usize, &urdf_rs::Joint)>> = vec![None; names.len()];
    for j in &robot.joints {
        let (Some(p), Some(c)) = (idx(&j.parent.link), idx(&j.child.link)) else {
            return Err(AssetError::Urdf {
                file,
                why: format!("joint `{}` names a link the URDF does not define", j.name),
            });
        };
        parent_of[c] = Some((p, j));
    }
    let top = |mut l: usize| {
        while let Some((p, j)) = parent_of[l] {
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                break;
            }
            l = p;
        }
        l
    };
    let root = (0..names.len()).find(|&l| parent_of[l].is_none()).unwrap_or(0);
    let poses = link_poses(&robot).map_err(|why| AssetError::Urdf { file: file.clone(), why })?;
    let mut tops: Vec<usize> = Vec::new();
    let mut group_of = vec![0usize; names.len()];
    for l in 0..names.len() {
        let t = top(l);
        let g = match tops.iter().position(|&x| x == t) {
            Some(g) => g,
            None => {
                tops.push(t);
                tops.len() - 1
            }
        };
        group_of[l] = g;
    }
    let mut groups = Vec::new();
    for (g, &t) in tops.iter().enumerate() {
        let gpose = poses[names[t]];
        let members: Vec<usize> = (0..names.len()).filter(|&l| group_of[l] == g).collect();
        let (mut mass, mut first) = (0.0, Vector3::zeros());
        let mut parts = Vec::new();
        for &l in &members {
            let link = &robot.links[l];
            let m = link.inertial.mass.value;
            if !(m.is_finite() && m >= 0.0) {
                return Err(AssetError::Link {
                    file,
                    link: link.name.clone(),
                    why: format!("mass must be zero or positive, got {m}"),
                });
            }
            let o = &link.inertial.origin;
            let in_link = finite_pose(&file, &format!("link `{}` inertial", link.name), o.xyz.0, o.rpy.0)?;
            let in_group = gpose.inverse() * poses[names[l]] * in_link;
            let i = &link.inertial.inertia;
            let tensor = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
            if !tensor.iter().all(|x| x.is_finite()) {
                return Err(AssetError::Link { file, link: link.name.clone(), why: "inertia must be finite".into() });
            }
            // A body's principal moments are never negative (a negative one makes the
            // rigid solver accelerate the wrong way and blow up).
            let moments = tensor.symmetric_eigenvalues();
            let scale = moments.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if moments.iter().any(|&x| x < -1e-9 * scale) {
                return Err(AssetError::Link {
                    file,
                    link: link.name.clone(),
                    why: format!(
                        "inertia must be positive semi-definite, but its principal moments are {:.3e}, {:.3e}, {:.3e} kg m^2",
                        moments[0], moments[1], moments[2]
                    ),
                });
            }
            let rot = in_group.rotation.to_rotation_matrix().into_inner();
            parts.push((m, in_group.translation.vector, rot * tensor * rot.transpose()));
            mass += m;
            first += in_group.translation.vector * m;
        }
        let com = if mass > 0.0 { first / mass } else { Vector3::zeros() };
        let mut inertia = Matrix3::zeros();
        for (m, c, i) in parts {
            let d = c - com;
            inertia += i + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        }
        let gshapes = shapes
            .iter()
            .filter(|s| members.iter().any(|&l| names[l] == s.link))
            .map(|s| (gpose.inverse() * s.link_pose * s.origin, s.shape.clone()))
            .collect();
        groups.push(LinkGroup {
            name: names[t].to_string(),
            links: members.iter().map(|&l| names[l].to_string()).collect(),
            mass,
            com,
            inertia,
            shapes: gshapes,
            pose: gpose,
            link_poses: members.iter().map(|&l| (names[l].to_string(), gpose.inverse() * poses[names[l]])).collect(),
        });
    }
    let mut joints = Vec::new();
    for (c, entry) in parent_of.iter().enumerate() {
        let Some((p, j)) = entry else { continue };
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => continue,
            urdf_rs::JointType::Revolute => JointKind::Revolute { limits: Some(joint_limits(&file, j)?) },
            urdf_rs::JointType::Continuous => JointKind::Revolute { limits: None },
            urdf_rs::JointType::Prismatic => JointKind::Prismatic { limits: joint_limits(&file, j)? },
            _ => {
                return Err(AssetError::Urdf {
                    file,
                    why: format!("joint `{}`: {:?} joints are not supported", j.name, j.joint_type),
                })
            }
        };
        let axis = Vector3::from(j.axis.xyz.0);
        if !(axis.norm() > 0.0 && axis.iter().all(|x| x.is_finite())) {
            return Err(AssetError::Urdf {
                file,
                why: format!("joint `{}`: axis must be a finite non-zero vector", j.name),
            });
        }
        let axis = axis.normalize();
        let (pg, cg) = (group_of[*p], group_of[c]);
        // The joint frame is the child link's frame at zero; place it in both groups.
        let joint_in_root = poses[names[c]];
        let in_parent = groups[pg].pose.inverse() * joint_in_root;
        let in_child = groups[cg].pose.inverse() * joint_in_root;
        joints.push(JointModel {
            name: j.name.clone(),
            kind,
            parent: pg,
            child: cg,
            anchor_in_parent: in_parent.translation.vector,
            axis_in_parent: in_parent.rotation * axis,
            anchor_in_child: in_child.translation.vector,
            axis_in_child: in_child.rotation * axis,
        });
    }
    let tree = LinkTree {
        root_link: names[root].to_string(),
        joints: robot
            .joints
            .iter()
            .map(|j| TreeJoint {
                name: j.name.clone(),
                kind: match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => TreeJointKind::Revolute,
                    urdf_rs::JointType::Prismatic => TreeJointKind::Prismatic,
                    _ => TreeJointKind::Fixed,
                },
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose(j.origin.xyz.0, j.origin.rpy.0),
                axis: Vector3::from(j.axis.xyz.0).try_normalize(0.0).unwrap_or_else(Vector3::x),
            })
            .collect(),
        description: text.to_string(),
    };
    Ok(RobotModel { name: robot.name.clone(), root: group_of[root], groups, joints, tree: std::sync::Arc::new(tree) })
}
