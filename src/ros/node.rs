//! `fluidrig run`: the ROS 2 node (ros2-client over RustDDS, no ROS install).
//!
//! Two threads. The physics thread ([`super::physics`]) owns the simulation and never
//! waits on ROS. This thread runs ros2-client's spinner (discovery, parameter services)
//! and everything else as async tasks on one executor: it publishes the frames the
//! physics thread hands over, and turns service calls and parameter changes into jobs
//! for the physics thread, answering each call when its job is done.

use super::args::{ParamValue, RosArgs};
use super::cloud::{CloudLayout, Extra, Header, Oversize, PointCloud2, Time};
use super::msgs::*;
use super::physics::{Frame, Job, Physics, RunState};
use super::topics::{to_msg_pose, FrameMessages, Qos, Topic};
use crate::entities::EditError;
use crate::record::bag::{BagError, ChunkCompression};
use crate::record::{RecordOptions, Recorder};
use crate::scene::{Body, BodySource, Scene};
use crate::sim::Simulation;
use anyhow::{anyhow, Context as _};
use futures::{FutureExt, StreamExt};
use ros2_client::{
    Context, Message, MessageTypeName, Name, NodeName, NodeOptions, ParameterValue, Publisher, Server, ServiceMapping,
    ServiceTypeName,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The node's default name.
pub const NODE_NAME: &str = "fluidrig";
/// The scene `run` starts when none is given (relative to the repository).
pub const DEFAULT_SCENE: &str = "config/scenes/dam_break_floating_body.yaml";

/// The node's parameters, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub scene: PathBuf,
    pub publish_rate: f64,
    pub point_fields: Vec<Extra>,
    pub best_effort: bool,
    pub max_points: usize,
    pub oversize: Oversize,
    pub real_time_factor: f64,
    pub start_paused: bool,
    pub world_frame: String,
}

/// Parameter names, in the order they are declared.
pub const PARAMETERS: [&str; 9] = [
    "scene",
    "publish_rate",
    "point_fields",
    "reliability",
    "max_points",
    "oversize",
    "real_time_factor",
    "start_paused",
    "world_frame",
];

/// Parameters that take effect only at start.
const READ_ONLY: [&str; 2] = ["reliability", "start_paused"];

fn as_f64(v: &ParamValue) -> Option<f64> {
    match v {
        ParamValue::Double(x) => Some(*x),
        ParamValue::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(x) => ParameterValue::Double(*x),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
        ParamValue::BoolArray(a) => ParameterValue::BooleanArray(a.clone()),
        ParamValue::IntegerArray(a) => ParameterValue::IntegerArray(a.clone()),
        ParamValue::DoubleArray(a) => ParameterValue::DoubleArray(a.clone()),
        ParamValue::StringArray(a) => ParameterValue::StringArray(a.clone()),
    }
}

fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(x) => ParamValue::Double(*x),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::BooleanArray(a) => ParamValue::BoolArray(a.clone()),
        ParameterValue::IntegerArray(a) => ParamValue::IntegerArray(a.clone()),
        ParameterValue::DoubleArray(a) => ParamValue::DoubleArray(a.clone()),
        ParameterValue::StringArray(a) => ParamValue::StringArray(a.clone()),
        ParameterValue::NotSet | ParameterValue::ByteArray(_) => return None,
    })
}

impl Config {
    /// Defaults, with `scene` as the scene.
    pub fn defaults(scene: PathBuf) -> Config {
        Config {
            scene,
            publish_rate: 30.0,
            point_fields: vec![Extra::Speed],
            best_effort: false,
            max_points: 100_000,
            oversize: Oversize::Split,
            real_time_factor: 1.0,
            start_paused: false,
            world_frame: "world".into(),
        }
    }

    /// Applies one parameter, or says what is wrong with it.
    pub fn set(&mut self, name: &str, v: &ParamValue) -> Result<(), String> {
        let bad = |want: &str| Err(format!("parameter `{name}`: expected {want}, got {v:?}"));
        match name {
            "scene" => match v {
                ParamValue::String(s) if !s.is_empty() => self.scene = PathBuf::from(s),
                _ => return bad("the path of a scene file"),
            },
            "publish_rate" => match as_f64(v) {
                Some(r) if r.is_finite() && r > 0.0 && r <= 10_000.0 => self.publish_rate = r,
                _ => return bad("frames per simulated second in (0, 10000]"),
            },
            "point_fields" => {
                let names: Vec<String> = match v {
                    ParamValue::StringArray(a) => a.clone(),
                    ParamValue::String(s) => {
                        s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect()
                    }
                    _ => return bad("a list of speed, pressure, density"),
                };
                let mut out = Vec::new();
                for n in names {
                    if ["x", "y", "z"].contains(&n.as_str()) {
                        continue;
                    }
                    let e = Extra::parse(&n).map_err(|e| format!("parameter `point_fields`: {e}"))?;
                    if !out.contains(&e) {
                        out.push(e);
                    }
                }
                self.point_fields = out;
            }
            "reliability" => match v {
                ParamValue::String(s) if s == "reliable" => self.best_effort = false,
                ParamValue::String(s) if s == "best_effort" => self.best_effort = true,
                _ => return bad("`reliable` or `best_effort`"),
            },
            "max_points" => match v {
                ParamValue::Integer(n) if *n >= 1 => self.max_points = *n as usize,
                _ => return bad("a positive number of points per message"),
            },
            "oversize" => match v {
                ParamValue::String(s) if s == "split" => self.oversize = Oversize::Split,
                ParamValue::String(s) if s == "decimate" => self.oversize = Oversize::Decimate,
                _ => return bad("`split` or `decimate`"),
            },
            "real_time_factor" => match as_f64(v) {
                Some(r) if r.is_finite() && r >= 0.0 => self.real_time_factor = r,
                _ => return bad("simulated seconds per wall second, >= 0 (0: as fast as possible)"),
            },
            "start_paused" => match v {
                ParamValue::Bool(b) => self.start_paused = *b,
                _ => return bad("true or false"),
            },
            "world_frame" => match v {
                ParamValue::String(s) if !s.is_empty() && !s.starts_with('/') => self.world_frame = s.clone(),
                _ => return bad("a frame name without a leading `/`"),
            },
            _ => return Err(format!("no parameter `{name}`; the node has {}", PARAMETERS.join(", "))),
        }
        Ok(())
    }

    /// The current value of parameter `name`, as declared.
    pub fn value(&self, name: &str) -> ParamValue {
        match name {
            "scene" => ParamValue::String(self.scene.display().to_string()),
            "publish_rate" => ParamValue::Double(self.publish_rate),
            "point_fields" => ParamValue::StringArray(self.point_fields.iter().map(|e| e.name().to_string()).collect()),
            "reliability" => ParamValue::String(if self.best_effort { "best_effort" } else { "reliable" }.into()),
            "max_points" => ParamValue::Integer(self.max_points as i64),
            "oversize" => ParamValue::String(
                match self.oversize {
                    Oversize::Split => "split",
                    Oversize::Decimate => "decimate",
                }
                .into(),
            ),
            "real_time_factor" => ParamValue::Double(self.real_time_factor),
            "start_paused" => ParamValue::Bool(self.start_paused),
            _ => ParamValue::String(self.world_frame.clone()),
        }
    }

    /// How the clouds are packed.
    pub fn layout(&self) -> CloudLayout {
        CloudLayout {
            extras: self.point_fields.clone(),
            frame_id: self.world_frame.clone(),
            max_points: self.max_points,
            oversize: self.oversize,
        }
    }
}

/// The default scene: under the working directory, else in the source tree the binary
/// was built from.
pub fn default_scene() -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENE);
    if here.is_file() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_SCENE)
    }
}

/// `ROS_DOMAIN_ID`, 0 when unset.
pub fn domain_id() -> anyhow::Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(crate::cli::input_error(format!("ROS_DOMAIN_ID: expected 0..=232, got `{s}`"))),
        },
    }
}

/// Calls into the physics thread.
#[derive(Clone)]
struct PhysicsHandle {
    jobs: std::sync::mpsc::Sender<Job>,
}

impl PhysicsHandle {
    /// Runs `f` on the physics thread between two steps; `None` once it has stopped.
    async fn call<R: Send + 'static>(&self, f: impl FnOnce(&mut Physics) -> R + Send + 'static) -> Option<R> {
        let (tx, rx) = futures::channel::oneshot::channel();
        self.jobs
            .send(Box::new(move |p: &mut Physics| {
                let _ = tx.send(f(p));
            }))
            .ok()?;
        rx.await.ok()
    }

    /// Runs `f` on the physics thread for a service whose response is only a Result.
    async fn answer(&self, f: impl FnOnce(&mut Physics) -> SimResult + Send + 'static) -> ResultResponse {
        ResultResponse { result: self.call(f).await.unwrap_or_else(gone) }
    }
}

fn gone() -> SimResult {
    SimResult::err(code::OPERATION_FAILED, "the simulation has stopped (the node is shutting down)")
}

/// Serves `server`, answering concurrent calls concurrently.
async fn serve<Req, Resp, F, Fut>(name: &str, server: &Server<Req, Resp>, handler: F)
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
    F: Fn(Req) -> Fut,
    Fut: std::future::Future<Output = Resp>,
{
    let handler = &handler;
    server
        .receive_request_stream()
        .for_each_concurrent(None, |r| async move {
            match r {
                Ok((id, req)) => {
                    let resp = handler(req).await;
                    if let Err(e) = server.async_send_response(id, resp).await {
                        eprintln!("fluidrig: {name}: cannot send the response: {e:?}");
                    }
                }
                Err(e) => eprintln!("fluidrig: {name}: bad request: {e:?}"),
            }
        })
        .await
}

fn edit_error(e: EditError, not_found: u8) -> SimResult {
    let c = match &e {
        EditError::NotFound(_) => not_found,
        EditError::NameTaken(_) => code::NAME_NOT_UNIQUE,
        EditError::BadName(_) => code::NAME_INVALID,
        EditError::Parse(_) => code::RESOURCE_PARSE_ERROR,
        EditError::MissingAssets(_) => code::MISSING_ASSETS,
        EditError::BadPose(_) => code::INVALID_POSE,
        EditError::Failed(_) => code::OPERATION_FAILED,
    };
    SimResult::err(c, e.to_string())
}

fn v3(a: [f64; 3]) -> Vector3 {
    Vector3 { x: a[0], y: a[1], z: a[2] }
}

/// The pose a request gives, checked: finite, a non-zero quaternion (normalised), in
/// the world frame.
fn request_pose(header: &Header, pose: &Pose, world: &str) -> Result<nalgebra::Isometry3<f64>, String> {
    if !(header.frame_id.is_empty() || header.frame_id == world) {
        return Err(format!(
            "poses are given in the world frame `{world}` (or with an empty frame_id), not `{}`",
            header.frame_id
        ));
    }
    let (p, q) = (pose.position, pose.orientation);
    let v = [p.x, p.y, p.z, q.x, q.y, q.z, q.w];
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !v.iter().all(|x| x.is_finite()) || n < 1e-9 {
        return Err(format!("the pose must be finite with a non-zero quaternion, got {pose:?}"));
    }
    let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
    Ok(nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(p.x, p.y, p.z), rot))
}

/// A body from a spawn request (the physics thread checks name, pose and URDF further).
fn spawn_body(req: &SpawnEntityRequest, world: &str) -> Result<Body, SimResult> {
    if !req.entity_namespace.is_empty() {
        return Err(SimResult::err(
            code::NAMESPACE_INVALID,
            format!(
                "entity_namespace `{}`: fluidrig's entities have no ROS namespaces; leave it empty",
                req.entity_namespace
            ),
        ));
    }
    let source = if !req.resource_string.is_empty() {
        if !req.resource_string.contains("<robot") {
            return Err(SimResult::err(
                code::UNSUPPORTED_FORMAT,
                "resource_string is not URDF (no <robot> element); fluidrig spawns URDF only",
            ));
        }
        BodySource::UrdfText {
            text: Arc::from(req.resource_string.as_str()),
            label: format!("spawn request `{}`", req.name),
            fixed_root: false,
        }
    } else if !req.uri.is_empty() {
        let path = PathBuf::from(req.uri.strip_prefix("file://").unwrap_or(&req.uri));
        if req.uri.contains("://") && !req.uri.starts_with("file://") {
            return Err(SimResult::err(
                code::UNSUPPORTED_FORMAT,
                format!("uri `{}`: only file:// URIs and paths", req.uri),
            ));
        }
        if path.extension().and_then(|e| e.to_str()) != Some("urdf") {
            return Err(SimResult::err(
                code::UNSUPPORTED_FORMAT,
                format!("uri `{}`: fluidrig spawns .urdf files only", req.uri),
            ));
        }
        if !path.is_file() {
            return Err(SimResult::err(code::NO_RESOURCE, format!("uri `{}`: no such file", req.uri)));
        }
        BodySource::Urdf { path, fixed_root: false }
    } else {
        return Err(SimResult::err(code::NO_RESOURCE, "give the URDF in resource_string or a file in uri"));
    };
    let iso = request_pose(&req.initial_pose.header, &req.initial_pose.pose, world)
        .map_err(|e| SimResult::err(code::INVALID_POSE, e))?;
    let (r, p, y) = iso.rotation.euler_angles();
    let t = iso.translation.vector;
    Ok(Body {
        name: req.name.clone(),
        source,
        position: [t.x, t.y, t.z],
        rpy: [r, p, y],
        dynamic: true,
        linear_velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    })
}

/// Resets `scope` (`simulation_interfaces` bits; 0 means everything).
pub fn reset(p: &mut Physics, scope_bits: u8) -> Result<(), String> {
    let s = if scope_bits == scope::DEFAULT { 0xff } else { scope_bits };
    let keep_spawned = s & scope::SPAWNED == 0;
    if s & scope::STATE != 0 {
        let mut sim = Simulation::new_editable(&p.scene).map_err(|e| e.to_string())?;
        if keep_spawned {
            for b in p.sim.spawned.clone() {
                sim.spawn(b).map_err(|e| e.to_string())?;
            }
        }
        if s & scope::TIME == 0 {
            sim.t = p.sim.t;
            sim.steps = p.sim.steps;
        }
        p.replace(sim);
    } else {
        if !keep_spawned {
            for b in p.sim.spawned.clone() {
                p.sim.delete(&b.name).map_err(|e| e.to_string())?;
            }
        }
        if s & scope::TIME != 0 {
            p.sim.t = 0.0;
            p.sim.steps = 0;
        }
        p.bodies_changed();
        p.restart_pacing();
        p.rewind_frames();
        p.publish();
    }
    p.last_error = None;
    Ok(())
}

/// A ROS 2 context on `ROS_DOMAIN_ID`: DDS on loopback only when FLUIDRIG_LOOPBACK_ONLY
/// is set, otherwise on every interface, as ROS 2 does.
pub fn ros_context() -> anyhow::Result<(Context, u16)> {
    let domain = domain_id()?;
    let mut dp = ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain);
    if std::env::var_os("FLUIDRIG_LOOPBACK_ONLY").is_some() {
        dp = dp.with_only_networks([std::net::IpAddr::from([127, 0, 0, 1])]);
    }
    let dp = dp.build().map_err(|e| anyhow!("cannot start DDS on domain {domain}: {e:?}"))?;
    let ctx = Context::from_domain_participant(dp).map_err(|e| anyhow!("cannot start ROS 2: {e:?}"))?;
    Ok((ctx, domain))
}

/// A publisher of `pkg/msg/Type` on the fully resolved topic `name`, offering `qos`.
pub fn create_publisher<M: serde::Serialize>(
    node: &mut ros2_client::Node,
    name: &str,
    (pkg, ty): (&str, &str),
    qos: Qos,
) -> anyhow::Result<Publisher<M>> {
    let n = Name::parse(name).map_err(|e| anyhow!("topic name `{name}`: {e:?}"))?;
    let q = qos.profile();
    let t = node.create_topic(&n, MessageTypeName::new(pkg, ty), &q).map_err(|e| anyhow!("topic {name}: {e:?}"))?;
    node.create_publisher::<M>(&t, Some(q)).map_err(|e| anyhow!("publisher {name}: {e:?}"))
}

/// Runs the node until SIGINT, SIGTERM or SetSimulationState(QUITTING).
pub fn run(
    scene_arg: Option<PathBuf>,
    ros_args: &[String],
    threads: Option<usize>,
    republish_hz: Option<f64>,
    record: Option<(PathBuf, ChunkCompression)>,
) -> anyhow::Result<()> {
    let ros = RosArgs::parse(ros_args, NODE_NAME).map_err(|e| crate::cli::input_error(e.to_string()))?;
    let node_name = ros.node_name.clone().unwrap_or_else(|| NODE_NAME.to_string());
    let namespace = ros.namespace.clone().unwrap_or_else(|| "/".to_string());
    let mut config = Config::defaults(default_scene());
    for (name, v) in &ros.params {
        if PARAMETERS.contains(&name.as_str()) {
            config.set(name, v).map_err(crate::cli::input_error)?;
        } else {
            eprintln!(
                "fluidrig: warning: ignoring unknown parameter `{name}` (the node has {})",
                PARAMETERS.join(", ")
            );
        }
    }
    if let Some(s) = scene_arg {
        config.scene = s;
    }
    let scene = Scene::load(&config.scene)?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    let sim = pool.install(|| Simulation::new_editable(&scene))?;
    eprintln!(
        "fluidrig: scene `{}`: {} fluid particles, {} bodies",
        scene.name,
        sim.world.fluid.len(),
        sim.entities().len()
    );

    let (ctx, domain) = ros_context()?;

    let (param_tx, param_rx) = async_channel::unbounded::<(String, ParamValue)>();
    let checked = std::sync::Mutex::new(config.clone());
    let start = config.clone();
    let mut options = NodeOptions::new().enable_rosout(true).start_parameter_services(true);
    for name in PARAMETERS {
        options = options.declare_parameter(name, to_ros(&config.value(name)));
    }
    options = options
        .parameter_validator(Box::new(move |name: &str, value: &ParameterValue| {
            // Declaring runs this too, with the start values.
            if READ_ONLY.contains(&name) && from_ros(value) != Some(start.value(name)) {
                return Err(format!("`{name}` is read-only while running; restart with --ros-args -p {name}:=VALUE"));
            }
            let v = from_ros(value).ok_or_else(|| format!("parameter `{name}`: unsupported value {value:?}"))?;
            let mut c = checked.lock().map_err(|_| "internal error".to_string())?;
            let mut next = c.clone();
            next.set(name, &v)?;
            if name == "scene" {
                Scene::load(&next.scene).map_err(|e| e.to_string())?;
            }
            *c = next;
            Ok(())
        }))
        .parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
            if let Some(v) = from_ros(value) {
                let _ = param_tx.try_send((name.to_string(), v));
            }
            Ok(())
        }));
    let mut node = ctx
        .new_node(
            NodeName::new(&namespace, &node_name).map_err(|e| crate::cli::input_error(format!("node name: {e:?}")))?,
            options,
        )
        .map_err(|e| anyhow!("cannot create the node: {e:?}"))?;

    let name_of = |rel: &str| -> anyhow::Result<Name> {
        let full = ros.resolve(rel, &node_name);
        Name::parse(&full).map_err(|e| anyhow!("topic or service name `{full}`: {e:?}"))
    };
    macro_rules! publisher {
        ($t:ty, $topic:expr) => {{
            let topic: Topic = $topic;
            let name = ros.resolve(topic.name(), &node_name);
            create_publisher::<$t>(&mut node, &name, topic.type_parts(), topic.qos(config.best_effort))?
        }};
    }
    let cloud_pub: Publisher<PointCloud2> = publisher!(PointCloud2, Topic::Cloud);
    let poses_pub: Publisher<PoseArray> = publisher!(PoseArray, Topic::Poses);
    let tf_pub: Publisher<TfMessage> = publisher!(TfMessage, Topic::Tf);
    let tf_static_pub: Publisher<TfMessage> = publisher!(TfMessage, Topic::TfStatic);
    let clock_pub: Publisher<Clock> = publisher!(Clock, Topic::Clock);

    let service_qos = Qos::DEFAULT.profile();
    macro_rules! server {
        ($req:ty, $resp:ty, $name:expr, $pkg:expr, $ty:expr) => {
            node.create_server::<$req, $resp>(
                ServiceMapping::Enhanced,
                &name_of(&format!("~/{}", $name))?,
                &ServiceTypeName::new($pkg, $ty),
                service_qos.clone(),
                service_qos.clone(),
            )
            .map_err(|e| anyhow!("service {}: {e:?}", $name))?
        };
    }
    const SI: &str = "simulation_interfaces";
    let s_features = server!(Empty, GetSimulatorFeaturesResponse, "get_simulator_features", SI, "GetSimulatorFeatures");
    let s_spawn = server!(SpawnEntityRequest, SpawnEntityResponse, "spawn_entity", SI, "SpawnEntity");
    let s_delete = server!(EntityRequest, ResultResponse, "delete_entity", SI, "DeleteEntity");
    let s_entities = server!(GetEntitiesRequest, GetEntitiesResponse, "get_entities", SI, "GetEntities");
    let s_get_state = server!(EntityRequest, GetEntityStateResponse, "get_entity_state", SI, "GetEntityState");
    let s_set_state = server!(SetEntityStateRequest, ResultResponse, "set_entity_state", SI, "SetEntityState");
    let s_reset_sim = server!(ResetSimulationRequest, ResultResponse, "reset_simulation", SI, "ResetSimulation");
    let s_step = server!(StepSimulationRequest, ResultResponse, "step_simulation", SI, "StepSimulation");
    let s_get_sim = server!(Empty, GetSimulationStateResponse, "get_simulation_state", SI, "GetSimulationState");
    let s_set_sim =
        server!(SetSimulationStateRequest, ResultResponse, "set_simulation_state", SI, "SetSimulationState");
    let s_reset = server!(Empty, Empty, "reset", "std_srvs", "Empty");
    let s_pause = server!(SetBoolRequest, SetBoolResponse, "pause", "std_srvs", "SetBool");

    let spinner = node.spinner().map_err(|e| anyhow!("cannot start the node's spinner: {e:?}"))?;

    // The physics thread.
    let (frames_tx, frames_rx) = async_channel::bounded::<Frame>(2);
    let want_cloud = Arc::new(AtomicBool::new(false));
    let state = if config.start_paused { RunState::Paused } else { RunState::Playing };
    let physics = Physics::new(sim, scene, state, config.clone(), frames_tx, want_cloud.clone());
    let mut physics = physics;
    physics.republish_hz = republish_hz;
    if let Some((dir, compression)) = record {
        let mut opts = RecordOptions::new(&dir, compression);
        opts.names = Topic::ALL.iter().map(|t| ros.resolve(t.name(), &node_name)).collect();
        opts.cloud_best_effort = config.best_effort;
        opts.custom_data.insert("scene".into(), config.scene.display().to_string());
        opts.custom_data.insert("node".into(), node.fully_qualified_name());
        physics.recorder = Some(Recorder::start(opts).map_err(|e| match e {
            BagError::Input(m) => crate::cli::input_error(m),
            e => e.into(),
        })?);
        eprintln!("fluidrig: recording to {}", dir.display());
    }
    let (dropped, offered) = (physics.dropped.clone(), physics.offered.clone());
    let clouds_sent = std::sync::atomic::AtomicU64::new(0);
    let (jobs_tx, jobs_rx) = std::sync::mpsc::channel::<Job>();
    let physics_thread = std::thread::Builder::new()
        .name("physics".into())
        .spawn(move || pool.install(move || physics.run(jobs_rx)))
        .context("cannot start the physics thread")?;
    let ph = PhysicsHandle { jobs: jobs_tx };

    let (stop_tx, stop_rx) = async_channel::bounded::<&'static str>(4);
    {
        let stop_tx = stop_tx.clone();
        ctrlc::set_handler(move || {
            let _ = stop_tx.try_send("signal");
        })
        .context("cannot install the SIGINT/SIGTERM handler")?;
    }
    eprintln!(
        "fluidrig: node {} on ROS domain {domain}; {}",
        node.fully_qualified_name(),
        if config.start_paused { "paused" } else { "playing" }
    );

    // The world frame for service requests (frames carry the physics thread's own).
    let world = std::sync::Mutex::new(config.world_frame.clone());
    let world_frame = || world.lock().map(|w| w.clone()).unwrap_or_else(|_| "world".into());

    let frames_task = async {
        while let Ok(f) = frames_rx.recv().await {
            let subscribed = cloud_pub.get_subscription_count(&node) > 0;
            want_cloud.store(subscribed, Ordering::Relaxed);
            let m = FrameMessages::of(f);
            // Clouds packed for the recorder alone are not serialised for nobody.
            for c in m.clouds.into_iter().filter(|_| subscribed) {
                match cloud_pub.publish(c) {
                    Ok(()) => {
                        clouds_sent.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(e) => eprintln!("fluidrig: fluid/particles: {e:?}"),
                }
            }
            let _ = poses_pub.publish(m.poses);
            if let Some(tf) = m.tf {
                let _ = tf_pub.publish(tf);
            }
            if let Some(tf) = m.tf_static {
                let _ = tf_static_pub.publish(tf);
            }
            let _ = clock_pub.publish(m.clock);
        }
    };

    let params_task = async {
        while let Ok((name, v)) = param_rx.recv().await {
            if let ("world_frame", ParamValue::String(s)) = (name.as_str(), &v) {
                if let Ok(mut w) = world.lock() {
                    *w = s.clone();
                }
            }
            let r = ph
                .call(move |p: &mut Physics| -> Result<(), String> {
                    // ros2-client runs the set action for every declared parameter when
                    // the node starts: a value the node already has changes nothing (the
                    // scene is not built twice).
                    if p.config.value(&name) == v {
                        return Ok(());
                    }
                    let mut c = p.config.clone();
                    c.set(&name, &v)?;
                    if name == "scene" {
                        let scene = Scene::load(&c.scene).map_err(|e| e.to_string())?;
                        let sim = Simulation::new_editable(&scene).map_err(|e| e.to_string())?;
                        p.scene = scene;
                        p.replace(sim);
                    }
                    p.config = c;
                    p.restart_pacing();
                    p.regrid_frames();
                    Ok(())
                })
                .await;
            if let Some(Err(e)) = r {
                eprintln!("fluidrig: parameter change not applied: {e}");
            }
        }
    };

    let features = || GetSimulatorFeaturesResponse {
        features: SimulatorFeatures {
            features: vec![
                feature::SPAWNING,
                feature::DELETING,
                feature::ENTITY_CATEGORIES,
                feature::SPAWNING_RESOURCE_STRING,
                feature::ENTITY_STATE_GETTING,
                feature::ENTITY_STATE_SETTING,
                feature::SIMULATION_RESET,
                feature::SIMULATION_RESET_TIME,
                feature::SIMULATION_RESET_STATE,
                feature::SIMULATION_RESET_SPAWNED,
                feature::SIMULATION_STATE_GETTING,
                feature::SIMULATION_STATE_SETTING,
                feature::SIMULATION_STATE_PAUSE,
                feature::STEP_SIMULATION_SINGLE,
                feature::STEP_SIMULATION_MULTIPLE,
            ],
            spawn_formats: vec!["urdf".into()],
            custom_info: "fluidrig: SPH water (WCSPH, Akinci boundaries) coupled with rapier rigid bodies; \
                          entities are URDF bodies; poses in the world frame"
                .into(),
        },
    };

    let services = async {
        futures::join!(
            serve("get_simulator_features", &s_features, |_req: Empty| async { features() }),
            serve("spawn_entity", &s_spawn, |req: SpawnEntityRequest| {
                let ph = ph.clone();
                let world = world_frame();
                async move {
                    let fail = |result| SpawnEntityResponse { result, entity_name: String::new() };
                    let body = match spawn_body(&req, &world) {
                        Ok(b) => b,
                        Err(r) => return fail(r),
                    };
                    let allow = req.allow_renaming;
                    ph.call(move |p: &mut Physics| {
                        let mut body = body;
                        let taken: Vec<String> = p.sim.entities().into_iter().map(|e| e.name).collect();
                        if allow && (body.name.is_empty() || taken.contains(&body.name)) {
                            let base = if body.name.is_empty() { "entity".to_string() } else { body.name.clone() };
                            body.name =
                                (1..).map(|k| format!("{base}_{k}")).find(|n| !taken.contains(n)).unwrap_or(base);
                        }
                        let name = body.name.clone();
                        match p.sim.spawn(body) {
                            Ok(removed) => {
                                if removed > 0 {
                                    eprintln!("fluidrig: spawned `{name}`; {removed} fluid particles made way");
                                }
                                p.bodies_changed();
                                p.publish();
                                SpawnEntityResponse { result: SimResult::ok(), entity_name: name }
                            }
                            Err(e) => fail(edit_error(e, code::NOT_FOUND)),
                        }
                    })
                    .await
                    .unwrap_or_else(|| fail(gone()))
                }
            }),
            serve("delete_entity", &s_delete, |req: EntityRequest| {
                let ph = ph.clone();
                async move {
                    ph.answer(move |p: &mut Physics| match p.sim.delete(&req.entity) {
                        Ok(()) => {
                            p.bodies_changed();
                            p.publish();
                            SimResult::ok()
                        }
                        Err(e) => edit_error(e, code::NOT_FOUND),
                    })
                    .await
                }
            }),
            serve("get_entities", &s_entities, |req: GetEntitiesRequest| {
                let ph = ph.clone();
                async move {
                    let f = req.filters;
                    if !f.tags.tags.is_empty() || f.bounds.kind != 0 {
                        return GetEntitiesResponse {
                            result: SimResult::err(
                                code::FEATURE_UNSUPPORTED,
                                "fluidrig's entities have no tags or bounds to filter by",
                            ),
                            entities: Vec::new(),
                        };
                    }
                    let re = if f.filter.is_empty() {
                        None
                    } else {
                        match regex::Regex::new(&f.filter) {
                            Ok(r) => Some(r),
                            Err(e) => {
                                return GetEntitiesResponse {
                                    result: SimResult::err(
                                        code::OPERATION_FAILED,
                                        format!("filter `{}` is not a regular expression: {e}", f.filter),
                                    ),
                                    entities: Vec::new(),
                                }
                            }
                        }
                    };
                    let cats: Vec<u8> = f.categories.iter().map(|c| c.category).collect();
                    let list = ph.call(|p: &mut Physics| p.sim.entities()).await;
                    match list {
                        None => GetEntitiesResponse { result: gone(), entities: Vec::new() },
                        Some(list) => GetEntitiesResponse {
                            result: SimResult::ok(),
                            entities: list
                                .into_iter()
                                .filter(|e| re.as_ref().is_none_or(|r| r.is_match(&e.name)))
                                .filter(|e| {
                                    let c = if e.dynamic { category::DYNAMIC_OBJECT } else { category::STATIC_OBJECT };
                                    cats.is_empty() || cats.contains(&c)
                                })
                                .map(|e| e.name)
                                .collect(),
                        },
                    }
                }
            }),
            serve("get_entity_state", &s_get_state, |req: EntityRequest| {
                let ph = ph.clone();
                let world = world_frame();
                async move {
                    ph.call(move |p: &mut Physics| match p.sim.entity_state(&req.entity) {
                        Ok(s) => GetEntityStateResponse {
                            result: SimResult::ok(),
                            state: EntityState {
                                header: Header { stamp: Time::from_secs(p.sim.t), frame_id: world },
                                pose: to_msg_pose(&s),
                                twist: Twist {
                                    linear: v3(s.linear_velocity_m_s),
                                    angular: v3(s.angular_velocity_rad_s),
                                },
                                acceleration: Twist::default(),
                            },
                        },
                        Err(e) => GetEntityStateResponse {
                            result: edit_error(e, code::NOT_FOUND),
                            state: EntityState::default(),
                        },
                    })
                    .await
                    .unwrap_or_else(|| GetEntityStateResponse { result: gone(), state: EntityState::default() })
                }
            }),
            serve("set_entity_state", &s_set_state, |req: SetEntityStateRequest| {
                let ph = ph.clone();
                let world = world_frame();
                async move {
                    let pose = match request_pose(&req.state.header, &req.state.pose, &world) {
                        Ok(p) => p,
                        Err(e) => return ResultResponse { result: SimResult::err(code::STATE_INVALID_POSE, e) },
                    };
                    let (l, a) = (req.state.twist.linear, req.state.twist.angular);
                    ph.answer(move |p: &mut Physics| {
                        match p.sim.set_entity_state(&req.entity, &pose, [l.x, l.y, l.z], [a.x, a.y, a.z]) {
                            Ok(()) => {
                                p.bodies_changed();
                                p.publish();
                                SimResult::ok()
                            }
                            Err(EditError::BadPose(m)) => SimResult::err(code::STATE_INVALID_POSE, m),
                            Err(e) => edit_error(e, code::NOT_FOUND),
                        }
                    })
                    .await
                }
            }),
            serve("reset_simulation", &s_reset_sim, |req: ResetSimulationRequest| {
                let ph = ph.clone();
                async move {
                    ph.answer(move |p: &mut Physics| match reset(p, req.scope) {
                        Ok(()) => SimResult::ok(),
                        Err(e) => SimResult::err(code::OPERATION_FAILED, format!("reset failed: {e}")),
                    })
                    .await
                }
            }),
            serve("step_simulation", &s_step, |req: StepSimulationRequest| {
                let ph = ph.clone();
                async move {
                    ph.answer(move |p: &mut Physics| {
                        if p.state != RunState::Paused {
                            let now = if p.state == RunState::Playing { "playing" } else { "stopped" };
                            return SimResult::err(
                                code::INCORRECT_STATE,
                                format!(
                                    "steps are taken only while paused, and the simulation is {now}; pause it first"
                                ),
                            );
                        }
                        if req.steps == 0 {
                            return SimResult::err(code::OPERATION_FAILED, "steps must be at least 1");
                        }
                        for k in 0..req.steps {
                            if let Err(e) = p.step() {
                                p.publish();
                                return SimResult::err(
                                    code::OPERATION_FAILED,
                                    format!("step {} of {} failed: {e}", k + 1, req.steps),
                                );
                            }
                        }
                        p.publish();
                        SimResult::ok()
                    })
                    .await
                }
            }),
            serve("get_simulation_state", &s_get_sim, |_req: Empty| {
                let ph = ph.clone();
                async move {
                    match ph.call(|p: &mut Physics| p.state.code()).await {
                        Some(s) => {
                            GetSimulationStateResponse { state: SimulationState { state: s }, result: SimResult::ok() }
                        }
                        None => GetSimulationStateResponse {
                            state: SimulationState { state: sim_state::QUITTING },
                            result: SimResult::ok(),
                        },
                    }
                }
            }),
            serve("set_simulation_state", &s_set_sim, |req: SetSimulationStateRequest| {
                let ph = ph.clone();
                let stop_tx = stop_tx.clone();
                async move {
                    let target = req.state.state;
                    if target == sim_state::QUITTING {
                        let _ = stop_tx.try_send("SetSimulationState(QUITTING)");
                        return ResultResponse { result: SimResult::ok() };
                    }
                    ph.answer(move |p: &mut Physics| {
                            let to = match target {
                                sim_state::STOPPED => RunState::Stopped,
                                sim_state::PLAYING => RunState::Playing,
                                sim_state::PAUSED => RunState::Paused,
                                other => {
                                    return SimResult::err(code::INCORRECT_TRANSITION, format!("state {other} is not one fluidrig can go to (0 stopped, 1 playing, 2 paused, 3 quitting)"))
                                }
                            };
                            if to == p.state {
                                return SimResult::err(code::ALREADY_IN_TARGET_STATE, format!("the simulation is {:?} already", p.state).to_lowercase());
                            }
                            if to == RunState::Stopped {
                                if let Err(e) = reset(p, scope::DEFAULT) {
                                    return SimResult::err(code::OPERATION_FAILED, format!("stopping resets, and the reset failed: {e}"));
                                }
                            }
                            p.set_state(to);
                            SimResult::ok()
                        })
                    .await
                }
            }),
            serve("reset", &s_reset, |_req: Empty| {
                let ph = ph.clone();
                async move {
                    if let Some(Err(e)) = ph.call(|p: &mut Physics| reset(p, scope::DEFAULT)).await {
                        eprintln!("fluidrig: reset failed: {e}");
                    }
                    Empty::default()
                }
            }),
            serve("pause", &s_pause, |req: SetBoolRequest| {
                let ph = ph.clone();
                async move {
                    let r = ph
                        .call(move |p: &mut Physics| {
                            let to = if req.data { RunState::Paused } else { RunState::Playing };
                            let was = p.state;
                            p.set_state(to);
                            format!("{was:?} -> {to:?}").to_lowercase()
                        })
                        .await;
                    match r {
                        Some(message) => SetBoolResponse { success: true, message },
                        None => SetBoolResponse { success: false, message: gone().error_message },
                    }
                }
            }),
        )
    };

    let why = futures::executor::block_on(async {
        futures::select! {
            r = spinner.spin().fuse() => format!("the spinner stopped ({r:?})"),
            why = stop_rx.recv().fuse() => why.unwrap_or("stop").to_string(),
            _ = frames_task.fuse() => "the physics thread stopped".to_string(),
            _ = params_task.fuse() => "parameters closed".to_string(),
            _ = services.fuse() => "services closed".to_string(),
        }
    });
    eprintln!("fluidrig: shutting down ({why})");
    let _ = ph.jobs.send(Box::new(|p: &mut Physics| p.quit = true));
    drop(ph);
    let _ = physics_thread.join();
    eprintln!(
        "fluidrig: {} frames offered, {} dropped because publishing lagged behind the physics, {} cloud messages sent",
        offered.load(Ordering::Relaxed),
        dropped.load(Ordering::Relaxed),
        clouds_sent.load(Ordering::Relaxed)
    );
    Ok(())
}
