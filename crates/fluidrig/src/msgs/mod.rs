//! ROS 2 message and service types the node speaks, as serde structs in their IDL field
//! order (CDR follows the order): geometry_msgs, tf2_msgs, rosgraph_msgs, std_srvs and
//! `simulation_interfaces` 1.6.1 (the Jazzy and Kilted layout; `interfaces/` ships it);
//! the fluid as PointCloud2 ([`cloud`]) and the node's topics ([`topics`]). The node and
//! the recorder both make their messages here, from snapshots.

pub mod cloud;
pub mod markers;
pub mod probes;
pub mod topics;

use cloud::{Header, Time};
use serde::{Deserialize, Serialize};

macro_rules! messages {
    ($($t:ident),* $(,)?) => { $(impl ros2_client::Message for $t {})* };
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// `geometry_msgs/Pose` (its position is a `Point`, the same fields as `Vector3`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub(crate) position: Vector3,
    pub(crate) orientation: Quaternion,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    pub(crate) header: Header,
    pub(crate) pose: Pose,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseArray {
    pub header: Header,
    pub poses: Vec<Pose>,
}

/// `geometry_msgs/Twist` and `geometry_msgs/Accel` (same fields).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub(crate) linear: Vector3,
    pub(crate) angular: Vector3,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// `rosgraph_msgs/Clock`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `sensor_msgs/JointState`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// `geometry_msgs/Wrench`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    pub force: Vector3,
    pub torque: Vector3,
}

/// `geometry_msgs/WrenchStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WrenchStamped {
    pub header: Header,
    pub wrench: Wrench,
}

/// `sensor_msgs/FluidPressure` (Pa; variance 0: unknown).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FluidPressure {
    pub header: Header,
    pub fluid_pressure: f64,
    pub variance: f64,
}

/// `std_msgs/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}

/// A 6x6 covariance, row-major: `float64[36]` on the wire (two arrays back to back,
/// as serde has no 36-element array: the same bytes).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Covariance {
    first: [f64; 32],
    last: [f64; 4],
}

/// `nav_msgs/Odometry`: the pose in `header.frame_id`, the twist in `child_frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: Pose,
    pub pose_covariance: Covariance,
    pub twist: Twist,
    pub twist_covariance: Covariance,
}

/// `diagnostic_msgs/KeyValue`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus` (level 0: OK).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/DiagnosticArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}

/// `std_msgs/ColorRGBA`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRgba {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

/// `builtin_interfaces/Duration`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

/// `sensor_msgs/CompressedImage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    pub format: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/UVCoordinate`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UvCoordinate {
    pub u: f32,
    pub v: f32,
}

/// `visualization_msgs/MeshFile`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker` (the Humble-and-later layout: textures and mesh files).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    pub ns: String,
    pub id: i32,
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRgba,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Vector3>,
    pub colors: Vec<ColorRgba>,
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UvCoordinate>,
    pub text: String,
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

/// `visualization_msgs/MarkerArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}

/// `rcl_interfaces/Log` (`level`: 10 debug, 20 info, 30 warn, 40 error, 50 fatal).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RosLog {
    pub stamp: Time,
    pub level: u8,
    pub name: String,
    pub msg: String,
    pub file: String,
    pub function: String,
    pub line: u32,
}

/// `std_msgs/String`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

/// A request or response without fields: rmw gives it one placeholder byte.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Empty {
    pub(crate) structure_needs_at_least_one_member: u8,
}

/// `std_srvs/SetBool` request.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBoolRequest {
    pub(crate) data: bool,
}

/// `std_srvs/SetBool` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SetBoolResponse {
    pub(crate) success: bool,
    pub(crate) message: String,
}

/// `simulation_interfaces/Result`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimResult {
    pub(crate) result: u8,
    pub(crate) error_message: String,
}

/// Result codes of `simulation_interfaces/Result` and the services' own.
pub mod code {
    pub const FEATURE_UNSUPPORTED: u8 = 0;
    pub const OK: u8 = 1;
    pub const NOT_FOUND: u8 = 2;
    pub const INCORRECT_STATE: u8 = 3;
    pub const OPERATION_FAILED: u8 = 4;
    // SpawnEntity
    pub const NAME_NOT_UNIQUE: u8 = 101;
    pub const NAME_INVALID: u8 = 102;
    pub const UNSUPPORTED_FORMAT: u8 = 103;
    pub const NO_RESOURCE: u8 = 104;
    pub const NAMESPACE_INVALID: u8 = 105;
    pub const RESOURCE_PARSE_ERROR: u8 = 106;
    pub const MISSING_ASSETS: u8 = 107;
    pub const INVALID_POSE: u8 = 109;
    // SetEntityState
    pub const STATE_INVALID_POSE: u8 = 101;
    // SetSimulationState
    pub const ALREADY_IN_TARGET_STATE: u8 = 101;
    pub const INCORRECT_TRANSITION: u8 = 103;
}

impl SimResult {
    pub fn ok() -> SimResult {
        SimResult { result: code::OK, error_message: String::new() }
    }
    pub fn err(result: u8, msg: impl Into<String>) -> SimResult {
        SimResult { result, error_message: msg.into() }
    }
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimulatorFeatures {
    pub(crate) features: Vec<u16>,
    pub(crate) spawn_formats: Vec<String>,
    pub(crate) custom_info: String,
}

/// `simulation_interfaces/SimulatorFeatures` constants the node offers.
pub mod feature {
    pub const SPAWNING: u16 = 0;
    pub const DELETING: u16 = 1;
    pub const ENTITY_CATEGORIES: u16 = 8;
    pub const SPAWNING_RESOURCE_STRING: u16 = 9;
    pub const ENTITY_STATE_GETTING: u16 = 10;
    pub const ENTITY_STATE_SETTING: u16 = 11;
    pub const SIMULATION_RESET: u16 = 20;
    pub const SIMULATION_RESET_TIME: u16 = 21;
    pub const SIMULATION_RESET_STATE: u16 = 22;
    pub const SIMULATION_RESET_SPAWNED: u16 = 23;
    pub const SIMULATION_STATE_GETTING: u16 = 24;
    pub const SIMULATION_STATE_SETTING: u16 = 25;
    pub const SIMULATION_STATE_PAUSE: u16 = 26;
    pub const STEP_SIMULATION_SINGLE: u16 = 31;
    pub const STEP_SIMULATION_MULTIPLE: u16 = 32;
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetSimulatorFeaturesResponse {
    pub(crate) features: SimulatorFeatures,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SpawnEntityRequest {
    pub(crate) name: String,
    pub(crate) allow_renaming: bool,
    pub(crate) uri: String,
    pub(crate) resource_string: String,
    pub(crate) entity_namespace: String,
    pub(crate) initial_pose: PoseStamped,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SpawnEntityResponse {
    pub(crate) result: SimResult,
    pub(crate) entity_name: String,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EntityRequest {
    pub(crate) entity: String,
}

/// A response that is only a `Result` (DeleteEntity, SetEntityState, ResetSimulation,
/// StepSimulation, SetSimulationState).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ResultResponse {
    pub(crate) result: SimResult,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EntityCategory {
    pub(crate) category: u8,
}

pub mod category {
    pub const DYNAMIC_OBJECT: u8 = 4;
    pub const STATIC_OBJECT: u8 = 5;
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TagsFilter {
    pub(crate) tags: Vec<String>,
    pub(crate) filter_mode: u8,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Bounds {
    #[serde(rename = "type")]
    pub(crate) kind: u8,
    pub(crate) points: Vec<Vector3>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EntityFilters {
    pub(crate) filter: String,
    pub(crate) categories: Vec<EntityCategory>,
    pub(crate) tags: TagsFilter,
    pub(crate) bounds: Bounds,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetEntitiesRequest {
    pub(crate) filters: EntityFilters,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetEntitiesResponse {
    pub(crate) result: SimResult,
    pub(crate) entities: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct EntityState {
    pub(crate) header: Header,
    pub(crate) pose: Pose,
    pub(crate) twist: Twist,
    pub(crate) acceleration: Twist,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetEntityStateResponse {
    pub(crate) result: SimResult,
    pub(crate) state: EntityState,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SetEntityStateRequest {
    pub(crate) entity: String,
    pub(crate) state: EntityState,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ResetSimulationRequest {
    pub(crate) scope: u8,
}

pub mod scope {
    pub const DEFAULT: u8 = 0;
    pub const TIME: u8 = 1;
    pub const STATE: u8 = 2;
    pub const SPAWNED: u8 = 4;
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepSimulationRequest {
    pub(crate) steps: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimulationState {
    pub(crate) state: u8,
}

pub mod sim_state {
    pub const STOPPED: u8 = 0;
    pub const PLAYING: u8 = 1;
    pub const PAUSED: u8 = 2;
    pub const QUITTING: u8 = 3;
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetSimulationStateResponse {
    pub(crate) state: SimulationState,
    pub(crate) result: SimResult,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SetSimulationStateRequest {
    pub(crate) state: SimulationState,
}

messages!(
    JointState,
    StringMsg,
    Empty,
    SetBoolRequest,
    SetBoolResponse,
    GetSimulatorFeaturesResponse,
    SpawnEntityRequest,
    SpawnEntityResponse,
    EntityRequest,
    ResultResponse,
    GetEntitiesRequest,
    GetEntitiesResponse,
    GetEntityStateResponse,
    SetEntityStateRequest,
    ResetSimulationRequest,
    StepSimulationRequest,
    GetSimulationStateResponse,
    SetSimulationStateRequest,
);
