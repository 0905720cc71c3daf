//! A scene's probes and the fluid's loads as ROS messages: each probe on
//! `probes/NAME`, typed by its kind as a ROS user would look for it, and each body's
//! fluid wrench on `BODY/fluid_wrench`.
//!
//! | probe kind | message |
//! |---|---|
//! | `pressure`, `wall_pressure`, `pressure_sensor` | `sensor_msgs/FluidPressure` (Pa) |
//! | `water_height`, `surge_front` | `std_msgs/Float64` (m) |
//! | `body_state` | `nav_msgs/Odometry` (pose in the world frame, twist in the body's) |
//! | `fluid_stats` | `diagnostic_msgs/DiagnosticArray` (one status, a key per field) |

use super::cloud::{Header, Time};
use super::topics::to_msg_pose;
use super::{
    DiagnosticArray, DiagnosticStatus, Float64, FluidPressure, KeyValue, Odometry, Twist, Vector3, Wrench,
    WrenchStamped,
};
use fluidrig_sim::probes::SampleValue;
use fluidrig_sim::scene::{Probe, ProbeKind};
use fluidrig_sim::snapshot::BodyPose;

/// One probe sample as its topic carries it.
#[derive(Debug, Clone, PartialEq)]
pub enum ProbeMessage {
    Pressure(FluidPressure),
    Length(Float64),
    Body(Odometry),
    Stats(DiagnosticArray),
}

/// The message type of `probe`'s topic.
pub fn probe_type(probe: &Probe) -> (&'static str, &'static str) {
    match probe.kind {
        ProbeKind::Pressure { .. } | ProbeKind::WallPressure { .. } | ProbeKind::PressureSensor { .. } => {
            ("sensor_msgs", "FluidPressure")
        }
        ProbeKind::WaterHeight { .. } | ProbeKind::SurgeFront { .. } => ("std_msgs", "Float64"),
        ProbeKind::BodyState { .. } => ("nav_msgs", "Odometry"),
        ProbeKind::FluidStats => ("diagnostic_msgs", "DiagnosticArray"),
    }
}

fn vector(v: nalgebra::Vector3<f64>) -> Vector3 {
    Vector3 { x: v.x, y: v.y, z: v.z }
}

/// A sample of `probe` at `t`, stamped in `world_frame`.
pub fn probe_message(probe: &Probe, t: f64, value: &SampleValue, world_frame: &str) -> ProbeMessage {
    let header = Header { stamp: Time::from_secs(t), frame_id: world_frame.to_string() };
    match value {
        SampleValue::Scalar(x) => match probe.kind {
            ProbeKind::Pressure { .. } | ProbeKind::WallPressure { .. } | ProbeKind::PressureSensor { .. } => {
                ProbeMessage::Pressure(FluidPressure { header, fluid_pressure: *x, variance: 0.0 })
            }
            _ => ProbeMessage::Length(Float64 { data: *x }),
        },
        SampleValue::Body(b) => {
            let body = match &probe.kind {
                ProbeKind::BodyState { body } => body.clone(),
                _ => String::new(),
            };
            // nav_msgs/Odometry's twist is in the child frame: the body's axes.
            let to_body = b.isometry().rotation.inverse();
            let twist = Twist {
                linear: vector(to_body * nalgebra::Vector3::from(b.linear_velocity_m_s)),
                angular: vector(to_body * nalgebra::Vector3::from(b.angular_velocity_rad_s)),
            };
            ProbeMessage::Body(Odometry {
                header,
                child_frame_id: body,
                pose: to_msg_pose(b),
                twist,
                ..Odometry::default()
            })
        }
        SampleValue::Stats(s) => {
            let values = match serde_json::to_value(s) {
                Ok(serde_json::Value::Object(m)) => {
                    m.into_iter().map(|(key, v)| KeyValue { key, value: v.to_string() }).collect()
                }
                _ => Vec::new(),
            };
            ProbeMessage::Stats(DiagnosticArray {
                header,
                status: vec![DiagnosticStatus {
                    level: 0,
                    name: format!("fluidrig: {}", probe.name),
                    message: "fluid statistics".into(),
                    hardware_id: String::new(),
                    values,
                }],
            })
        }
    }
}

/// The TF frame of body `b`: a primitive's is its name, a URDF group's its top link's
/// (`ENTITY/LINK`).
pub fn body_frame(b: &BodyPose) -> String {
    match &b.tree {
        Some(tree) => format!("{}/{}", b.frame, tree.root_link),
        None => b.frame.clone(),
    }
}

/// The fluid's force and torque on `b` (about its frame origin), in the body's frame.
pub fn fluid_wrench(b: &BodyPose, stamp: Time) -> WrenchStamped {
    let to_body = b.state.isometry().rotation.inverse();
    WrenchStamped {
        header: Header { stamp, frame_id: body_frame(b) },
        wrench: Wrench {
            force: vector(to_body * nalgebra::Vector3::from(b.fluid_force)),
            torque: vector(to_body * nalgebra::Vector3::from(b.fluid_torque)),
        },
    }
}
