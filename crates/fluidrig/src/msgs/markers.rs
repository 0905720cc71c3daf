//! The tank and every body's collision shapes as `visualization_msgs/MarkerArray` on
//! `markers`, in the world frame at the bodies' poses, for rviz2: a box, sphere or
//! cylinder marker per primitive (a capsule as its cylinder and end caps' length), a
//! mesh marker per mesh (its file as a `file://` resource), and the tank's twelve edges
//! as a line list. Each array starts with DELETEALL, so bodies deleted since the last
//! one vanish.

use super::cloud::{Header, Time};
use super::{ColorRgba, Marker, MarkerArray, Pose, Quaternion, Vector3};
use fluidrig_sim::assets::ShapeSource;
use fluidrig_sim::snapshot::Snapshot;
use fluidrig_sph::sampling::level_set::Primitive;
use nalgebra::Isometry3;

/// `visualization_msgs/Marker` types and actions used here.
pub mod kind {
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_LIST: i32 = 5;
    pub const MESH_RESOURCE: i32 = 10;
    pub const DELETEALL: i32 = 3;
}

const BODY: ColorRgba = ColorRgba { r: 0.8, g: 0.45, b: 0.2, a: 0.9 };
const FIXED: ColorRgba = ColorRgba { r: 0.55, g: 0.55, b: 0.6, a: 0.9 };
const TANK: ColorRgba = ColorRgba { r: 0.2, g: 0.3, b: 0.9, a: 1.0 };

fn pose_of(iso: &Isometry3<f64>) -> Pose {
    let (t, q) = (iso.translation.vector, iso.rotation);
    Pose { position: Vector3 { x: t.x, y: t.y, z: t.z }, orientation: Quaternion { x: q.i, y: q.j, z: q.k, w: q.w } }
}

/// The markers of `snap` in `world_frame`.
pub fn markers(snap: &Snapshot, world_frame: &str) -> MarkerArray {
    let header = Header { stamp: Time::from_secs(snap.t), frame_id: world_frame.to_string() };
    let base = |ns: &str, id: i32| Marker { header: header.clone(), ns: ns.to_string(), id, ..Marker::default() };
    let mut out = vec![Marker { action: kind::DELETEALL, ..base("", 0) }];
    // The tank: its twelve edges.
    let [lo, hi] = snap.tank;
    let corner = |i: usize| Vector3 {
        x: if i & 1 == 0 { lo[0] } else { hi[0] },
        y: if i & 2 == 0 { lo[1] } else { hi[1] },
        z: if i & 4 == 0 { lo[2] } else { hi[2] },
    };
    let mut points = Vec::new();
    for i in 0..8usize {
        for bit in [1usize, 2, 4] {
            if i & bit == 0 {
                points.extend([corner(i), corner(i | bit)]);
            }
        }
    }
    out.push(Marker {
        kind: kind::LINE_LIST,
        pose: Pose::default(),
        scale: Vector3 { x: 0.004, y: 0.0, z: 0.0 },
        color: TANK,
        points,
        ..base("tank", 0)
    });
    for b in &snap.bodies {
        let at = b.state.isometry();
        for (k, (in_body, shape)) in b.shapes.iter().enumerate() {
            let mut m = Marker {
                pose: pose_of(&(at * in_body)),
                color: if b.dynamic { BODY } else { FIXED },
                ..base(&b.frame, k as i32)
            };
            match shape {
                ShapeSource::Primitive(Primitive::Box { size }) => {
                    m.kind = kind::CUBE;
                    m.scale = Vector3 { x: size[0], y: size[1], z: size[2] };
                }
                ShapeSource::Primitive(Primitive::Sphere { radius }) => {
                    m.kind = kind::SPHERE;
                    m.scale = Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: 2.0 * radius };
                }
                ShapeSource::Primitive(Primitive::Cylinder { radius, length }) => {
                    m.kind = kind::CYLINDER;
                    m.scale = Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: *length };
                }
                ShapeSource::Primitive(Primitive::Capsule { radius, length }) => {
                    m.kind = kind::CYLINDER;
                    m.scale = Vector3 { x: 2.0 * radius, y: 2.0 * radius, z: length + 2.0 * radius };
                }
                ShapeSource::Mesh { path, scale } => {
                    m.kind = kind::MESH_RESOURCE;
                    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.clone());
                    m.mesh_resource = format!("file://{}", abs.display());
                    m.scale = Vector3 { x: scale[0], y: scale[1], z: scale[2] };
                }
            }
            out.push(m);
        }
    }
    MarkerArray { markers: out }
}
