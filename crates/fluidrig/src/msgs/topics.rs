//! The node's topics (name, type, offered QoS) and what one [`Snapshot`] becomes on them.
//! The node publishes these messages and the recorder serialises the very same ones
//! with the very same CDR serializer, so a recording holds the bytes the node sends.

use super::cloud::{CloudLayout, Header, PointCloud2, Time};
use super::{Clock, JointState, Pose, PoseArray, Quaternion, TfMessage, Transform, TransformStamped, Vector3};
use fluidrig_sim::assets::TreeJointKind;
use fluidrig_sim::coupling::BodyState;
use fluidrig_sim::snapshot::Snapshot;
use nalgebra::Isometry3;
use ros2_client::dds::rustdds::no_key::SerializerAdapter;
use ros2_client::dds::rustdds::CDRSerializerAdapter;
use serde::Serialize;
use std::collections::HashMap;

/// A topic the node publishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    Cloud,
    Poses,
    Tf,
    TfStatic,
    Clock,
}

/// The QoS a publisher offers (deadline, lifespan and liveliness lease are infinite,
/// liveliness automatic: ros2-client's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub(crate) reliable: bool,
    pub(crate) transient_local: bool,
    pub(crate) depth: usize,
}

impl Qos {
    /// rclpy's default for a publisher: reliable, volatile, keep last 10.
    pub const DEFAULT: Qos = Qos { reliable: true, transient_local: false, depth: 10 };
}

impl Topic {
    pub const ALL: [Topic; 5] = [Topic::Cloud, Topic::Poses, Topic::Tf, Topic::TfStatic, Topic::Clock];

    /// The name before namespace and remapping (relative names follow the node's namespace).
    pub fn name(self) -> &'static str {
        match self {
            Topic::Cloud => "fluid/particles",
            Topic::Poses => "rigid/poses",
            Topic::Tf => "/tf",
            Topic::TfStatic => "/tf_static",
            Topic::Clock => "/clock",
        }
    }

    /// Package and message name.
    pub fn type_parts(self) -> (&'static str, &'static str) {
        match self {
            Topic::Cloud => ("sensor_msgs", "PointCloud2"),
            Topic::Poses => ("geometry_msgs", "PoseArray"),
            Topic::Tf | Topic::TfStatic => ("tf2_msgs", "TFMessage"),
            Topic::Clock => ("rosgraph_msgs", "Clock"),
        }
    }

    /// `pkg/msg/Type`, as rosbag2 and rclpy name it.
    pub fn ros_type(self) -> String {
        let (p, t) = self.type_parts();
        format!("{p}/msg/{t}")
    }

    /// What the node's publisher offers; the cloud is best effort when asked.
    pub fn qos(self, cloud_best_effort: bool) -> Qos {
        match self {
            // Two clouds in flight at most: a slow subscriber gets the newest frames.
            Topic::Cloud => Qos { reliable: !cloud_best_effort, transient_local: false, depth: 2 },
            Topic::Poses => Qos { reliable: true, transient_local: false, depth: 2 },
            Topic::Tf => Qos { reliable: true, transient_local: false, depth: 100 },
            // Latched: a late subscriber (rviz2) still learns where the fixed bodies are.
            Topic::TfStatic => Qos { reliable: true, transient_local: true, depth: 1 },
            Topic::Clock => Qos { reliable: true, transient_local: false, depth: 10 },
        }
    }
}

/// The messages of one frame, in the order they are published.
#[derive(Debug, Clone)]
pub struct FrameMessages {
    pub(crate) clouds: Vec<PointCloud2>,
    pub poses: PoseArray,
    /// The moving links (none: not sent).
    pub tf: Option<TfMessage>,
    /// The fixed bodies, when the set of bodies changed.
    pub tf_static: Option<TfMessage>,
    pub clock: Clock,
    /// Each URDF entity with moving joints: its joint positions.
    pub joint_states: Vec<(String, JointState)>,
    /// Each URDF entity's URDF text, when the set of bodies changed.
    pub descriptions: Vec<(String, String)>,
}

pub fn to_msg_pose(s: &BodyState) -> Pose {
    let (p, q) = (s.position_m, s.orientation_xyzw);
    Pose {
        position: Vector3 { x: p[0], y: p[1], z: p[2] },
        orientation: Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] },
    }
}

fn stamped(header: &Header, parent: &str, child: String, iso: &Isometry3<f64>) -> TransformStamped {
    let (t, q) = (iso.translation.vector, iso.rotation);
    TransformStamped {
        header: Header { stamp: header.stamp, frame_id: parent.to_string() },
        child_frame_id: child,
        transform: Transform {
            translation: Vector3 { x: t.x, y: t.y, z: t.z },
            rotation: Quaternion { x: q.i, y: q.j, z: q.k, w: q.w },
        },
    }
}

/// The entity a body's frame belongs to (`ENTITY` or `ENTITY/LINK`).
fn entity_of(frame: &str) -> &str {
    frame.split('/').next().unwrap_or(frame)
}

/// The TF tree of a snapshot's bodies, shaped as their URDFs are: a primitive's frame
/// (its entity's name) and a URDF's root link (`ENTITY/LINK`) hang off the world frame,
/// every other link (`ENTITY/LINK`) off its URDF parent. A transform that cannot change
/// (a fixed joint, or between two bodies that do not move) is fixed, for `/tf_static`.
struct TfTree {
    moving: Vec<TransformStamped>,
    fixed: Vec<TransformStamped>,
    joint_states: Vec<(String, JointState)>,
    descriptions: Vec<(String, String)>,
}

impl TfTree {
    fn of(snap: &Snapshot, header: &Header, with_descriptions: bool) -> TfTree {
        let mut t =
            TfTree { moving: Vec::new(), fixed: Vec::new(), joint_states: Vec::new(), descriptions: Vec::new() };
        let world = header.frame_id.as_str();
        // An entity's groups are consecutive.
        for group in snap.bodies.chunk_by(|a, b| entity_of(&a.frame) == entity_of(&b.frame)) {
            let Some(tree) = group.iter().find_map(|b| b.tree.as_ref()) else {
                for b in group {
                    let tf = stamped(header, world, b.frame.clone(), &b.state.isometry());
                    if b.dynamic { &mut t.moving } else { &mut t.fixed }.push(tf);
                }
                continue;
            };
            let entity = entity_of(&group[0].frame);
            // Each link: its world frame, whether it moves, which group holds it.
            let mut links: HashMap<&str, (Isometry3<f64>, bool, usize)> = HashMap::new();
            for (g, b) in group.iter().enumerate() {
                let at = b.state.isometry();
                for (link, in_group) in b.links.iter() {
                    links.insert(link.as_str(), (at * in_group, b.dynamic, g));
                }
            }
            let frame = |link: &str| format!("{entity}/{link}");
            if let Some((at, dynamic, _)) = links.get(tree.root_link.as_str()) {
                let tf = stamped(header, world, frame(&tree.root_link), at);
                if *dynamic { &mut t.moving } else { &mut t.fixed }.push(tf);
            }
            let mut js = JointState { header: header.clone(), ..JointState::default() };
            for j in &tree.joints {
                let (Some(p), Some(c)) = (links.get(j.parent.as_str()), links.get(j.child.as_str())) else { continue };
                let same_group = p.2 == c.2;
                // Within one rigid group the joint's origin is exact; across groups the
                // transform is what the bodies' poses make it.
                let rel = if same_group { j.origin } else { p.0.inverse() * c.0 };
                let tf = stamped(header, &frame(&j.parent), frame(&j.child), &rel);
                if same_group || !(p.1 || c.1) { &mut t.fixed } else { &mut t.moving }.push(tf);
                // The joint's own motion: the child's frame against the joint at zero.
                let d = j.origin.inverse() * rel;
                let position = match j.kind {
                    TreeJointKind::Fixed => continue,
                    TreeJointKind::Revolute => {
                        let q = d.rotation;
                        let a = 2.0 * q.imag().dot(&j.axis).atan2(q.w);
                        // (-pi, pi]
                        if a > std::f64::consts::PI {
                            a - 2.0 * std::f64::consts::PI
                        } else if a <= -std::f64::consts::PI {
                            a + 2.0 * std::f64::consts::PI
                        } else {
                            a
                        }
                    }
                    TreeJointKind::Prismatic => d.translation.vector.dot(&j.axis),
                };
                js.name.push(j.name.clone());
                js.position.push(position);
            }
            if !js.name.is_empty() {
                t.joint_states.push((entity.to_string(), js));
            }
            if with_descriptions {
                t.descriptions.push((entity.to_string(), tree.description.clone()));
            }
        }
        t
    }
}

impl FrameMessages {
    /// The messages of `snap`: poses and transforms in `world_frame`, clouds when a
    /// layout is given and the snapshot carries the fluid, `/tf_static` when the set of
    /// bodies changed since the last frame sent.
    pub fn of(snap: &Snapshot, layout: Option<&CloudLayout>, world_frame: &str, bodies_changed: bool) -> FrameMessages {
        let header = Header { stamp: Time::from_secs(snap.t), frame_id: world_frame.to_string() };
        let poses = snap.bodies.iter().filter(|b| b.entity_root).map(|b| to_msg_pose(&b.state)).collect();
        let tree = TfTree::of(snap, &header, bodies_changed);
        let tf_static = bodies_changed.then(|| TfMessage { transforms: tree.fixed });
        let clouds = match (layout, &snap.fluid) {
            (Some(l), Some(fluid)) => l.clouds(fluid, snap.t),
            _ => Vec::new(),
        };
        FrameMessages {
            clouds,
            poses: PoseArray { header: header.clone(), poses },
            tf: (!tree.moving.is_empty()).then_some(TfMessage { transforms: tree.moving }),
            tf_static,
            clock: Clock { clock: header.stamp },
            joint_states: tree.joint_states,
            descriptions: tree.descriptions,
        }
    }

    /// Every message as the node's DataWriter puts it on the wire, in publish order.
    pub fn serialized(&self) -> Result<Vec<(Topic, Vec<u8>)>, String> {
        let mut out = Vec::with_capacity(self.clouds.len() + 4);
        for c in &self.clouds {
            out.push((Topic::Cloud, cdr(c)?));
        }
        out.push((Topic::Poses, cdr(&self.poses)?));
        if let Some(m) = &self.tf {
            out.push((Topic::Tf, cdr(m)?));
        }
        if let Some(m) = &self.tf_static {
            out.push((Topic::TfStatic, cdr(m)?));
        }
        out.push((Topic::Clock, cdr(&self.clock)?));
        Ok(out)
    }
}

/// A message as a subscriber receives it from the node: the CDR encapsulation a
/// little-endian RustDDS writer sends (`00 01` = CDR_LE, two zero option bytes), the
/// body from the adapter the DataWriter itself uses, then zeros to a multiple of 4
/// bytes: RTPS aligns every submessage to 4, and the receiver (Fast DDS, hence rclpy
/// and `ros2 bag record`) takes that padding as part of the payload.
pub fn cdr<M: Serialize>(m: &M) -> Result<Vec<u8>, String> {
    let body = CDRSerializerAdapter::<M>::to_bytes(m).map_err(|e| format!("CDR serialization: {e}"))?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&<CDRSerializerAdapter<M> as SerializerAdapter<M>>::output_encoding().to_bytes());
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&body);
    out.resize(out.len().next_multiple_of(4), 0);
    Ok(out)
}
