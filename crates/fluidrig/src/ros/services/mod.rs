//! The node's services (`simulation_interfaces` and two of `std_srvs`): one function per
//! service, each in its own file, turning a request into a [`Command`] for the physics
//! thread and its typed answer into the response. Requests are checked here, before
//! they reach the physics thread.

mod delete_entity;
mod get_entities;
mod get_entity_state;
mod get_simulation_state;
mod get_simulator_features;
mod pause;
mod reset;
mod reset_simulation;
mod set_entity_state;
mod set_simulation_state;
mod spawn_entity;
mod step_simulation;

use crate::app::command::{Command, Handle, Unanswered};
use crate::msgs::cloud::Header;
use crate::msgs::*;
use fluidrig_sim::entities::EditError;
use futures::StreamExt;
use ros2_client::{Message, Name, Node, QosProfile, Server, ServiceMapping, ServiceTypeName};
use std::sync::{Arc, Mutex};

/// What every service needs: the physics thread's command queue, the world frame
/// (a parameter that may change) and the way to stop the node.
pub struct Services {
    pub(crate) physics: Handle,
    pub(crate) world: Arc<Mutex<String>>,
    pub(crate) stop: async_channel::Sender<&'static str>,
}

impl Services {
    /// The world frame poses are given in now.
    fn world_frame(&self) -> String {
        self.world.lock().map(|w| w.clone()).unwrap_or_else(|_| "world".into())
    }

    /// Asks the physics thread.
    async fn ask<T>(&self, make: impl FnOnce(crate::app::command::Reply<T>) -> Command) -> Result<T, Unanswered> {
        self.physics.ask(make).await
    }
}

/// The servers of the node, created under `~/` (the node's name).
pub struct Servers {
    features: Server<Empty, GetSimulatorFeaturesResponse>,
    spawn: Server<SpawnEntityRequest, SpawnEntityResponse>,
    delete: Server<EntityRequest, ResultResponse>,
    entities: Server<GetEntitiesRequest, GetEntitiesResponse>,
    get_state: Server<EntityRequest, GetEntityStateResponse>,
    set_state: Server<SetEntityStateRequest, ResultResponse>,
    reset_sim: Server<ResetSimulationRequest, ResultResponse>,
    step: Server<StepSimulationRequest, ResultResponse>,
    get_sim: Server<Empty, GetSimulationStateResponse>,
    set_sim: Server<SetSimulationStateRequest, ResultResponse>,
    reset: Server<Empty, Empty>,
    pause: Server<SetBoolRequest, SetBoolResponse>,
}

impl Servers {
    /// Creates every server; `name_of` resolves `~/NAME` with the node's remappings.
    pub fn create(
        node: &mut Node,
        mapping: ServiceMapping,
        qos: &QosProfile,
        name_of: impl Fn(&str) -> anyhow::Result<Name>,
    ) -> anyhow::Result<Servers> {
        const SI: &str = "simulation_interfaces";
        let n = |s: &str| name_of(&format!("~/{s}"));
        Ok(Servers {
            features: server(node, mapping, qos, n("get_simulator_features"), (SI, "GetSimulatorFeatures"))?,
            spawn: server(node, mapping, qos, n("spawn_entity"), (SI, "SpawnEntity"))?,
            delete: server(node, mapping, qos, n("delete_entity"), (SI, "DeleteEntity"))?,
            entities: server(node, mapping, qos, n("get_entities"), (SI, "GetEntities"))?,
            get_state: server(node, mapping, qos, n("get_entity_state"), (SI, "GetEntityState"))?,
            set_state: server(node, mapping, qos, n("set_entity_state"), (SI, "SetEntityState"))?,
            reset_sim: server(node, mapping, qos, n("reset_simulation"), (SI, "ResetSimulation"))?,
            step: server(node, mapping, qos, n("step_simulation"), (SI, "StepSimulation"))?,
            get_sim: server(node, mapping, qos, n("get_simulation_state"), (SI, "GetSimulationState"))?,
            set_sim: server(node, mapping, qos, n("set_simulation_state"), (SI, "SetSimulationState"))?,
            reset: server(node, mapping, qos, n("reset"), ("std_srvs", "Empty"))?,
            pause: server(node, mapping, qos, n("pause"), ("std_srvs", "SetBool"))?,
        })
    }

    /// Answers every service, concurrent calls concurrently, until the node stops.
    pub async fn serve(&self, s: &Services) {
        futures::join!(
            serve("get_simulator_features", &self.features, |_: Empty| async { get_simulator_features::answer() }),
            serve("spawn_entity", &self.spawn, |r| spawn_entity::answer(s, r)),
            serve("delete_entity", &self.delete, |r| delete_entity::answer(s, r)),
            serve("get_entities", &self.entities, |r| get_entities::answer(s, r)),
            serve("get_entity_state", &self.get_state, |r| get_entity_state::answer(s, r)),
            serve("set_entity_state", &self.set_state, |r| set_entity_state::answer(s, r)),
            serve("reset_simulation", &self.reset_sim, |r| reset_simulation::answer(s, r)),
            serve("step_simulation", &self.step, |r| step_simulation::answer(s, r)),
            serve("get_simulation_state", &self.get_sim, |_: Empty| get_simulation_state::answer(s)),
            serve("set_simulation_state", &self.set_sim, |r| set_simulation_state::answer(s, r)),
            serve("reset", &self.reset, |_: Empty| reset::answer(s)),
            serve("pause", &self.pause, |r| pause::answer(s, r)),
        );
    }
}

/// A server of `pkg/Type` on `name` (the node's and the parameter services).
pub(super) fn server<Req: Message + Clone + 'static, Resp: Message + 'static>(
    node: &mut Node,
    mapping: ServiceMapping,
    qos: &QosProfile,
    name: anyhow::Result<Name>,
    (pkg, ty): (&str, &str),
) -> anyhow::Result<Server<Req, Resp>> {
    let name = name?;
    node.create_server::<Req, Resp>(mapping, &name, &ServiceTypeName::new(pkg, ty), qos.clone(), qos.clone())
        .map_err(|e| anyhow::anyhow!("service {name}: {e:?}"))
}

/// Serves `server`, answering concurrent calls concurrently.
pub(super) async fn serve<Req, Resp, F, Fut>(name: &str, server: &Server<Req, Resp>, handler: F)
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
                        crate::warn!("{name}: cannot send the response: {e:?}");
                    }
                }
                Err(e) => crate::warn!("{name}: bad request: {e:?}"),
            }
        })
        .await
}

/// A request to one of the node's services, decoded from the CDR bytes a client sends
/// (the fuzzer drives the services this way; the servers get them typed from
/// ros2-client).
#[derive(Debug, Clone)]
pub(crate) enum Call {
    Features,
    Spawn(SpawnEntityRequest),
    Delete(EntityRequest),
    Entities(GetEntitiesRequest),
    GetState(EntityRequest),
    SetState(SetEntityStateRequest),
    ResetSim(ResetSimulationRequest),
    Step(StepSimulationRequest),
    GetSim,
    SetSim(SetSimulationStateRequest),
    Reset,
    Pause(SetBoolRequest),
}

/// The services' names, as [`Call::decode`] takes them.
pub(crate) const SERVICES: [&str; 12] = [
    "get_simulator_features",
    "spawn_entity",
    "delete_entity",
    "get_entities",
    "get_entity_state",
    "set_entity_state",
    "reset_simulation",
    "step_simulation",
    "get_simulation_state",
    "set_simulation_state",
    "reset",
    "pause",
];

impl Call {
    /// Decodes a request to `service` as RustDDS does: a 4-byte encapsulation header
    /// (CDR little or big endian), then the body.
    pub(crate) fn decode(service: &str, bytes: &[u8]) -> Result<Call, String> {
        use ros2_client::dds::rustdds::no_key::DeserializerAdapter;
        use ros2_client::dds::rustdds::{CDRDeserializerAdapter, RepresentationIdentifier};
        fn de<M: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<M, String> {
            let (head, body) = bytes.split_at_checked(4).ok_or("shorter than the encapsulation header")?;
            let enc = RepresentationIdentifier::from_bytes(&head[..2]).map_err(|e| e.to_string())?;
            if !<CDRDeserializerAdapter<M> as DeserializerAdapter<M>>::supported_encodings().contains(&enc) {
                return Err(format!("unsupported encapsulation {head:02x?}"));
            }
            CDRDeserializerAdapter::<M>::from_bytes(body, enc).map_err(|e| e.to_string())
        }
        Ok(match service {
            "get_simulator_features" => Call::Features,
            "spawn_entity" => Call::Spawn(de(bytes)?),
            "delete_entity" => Call::Delete(de(bytes)?),
            "get_entities" => Call::Entities(de(bytes)?),
            "get_entity_state" => Call::GetState(de(bytes)?),
            "set_entity_state" => Call::SetState(de(bytes)?),
            "reset_simulation" => Call::ResetSim(de(bytes)?),
            "step_simulation" => Call::Step(de(bytes)?),
            "get_simulation_state" => Call::GetSim,
            "set_simulation_state" => Call::SetSim(de(bytes)?),
            "reset" => Call::Reset,
            "pause" => Call::Pause(de(bytes)?),
            other => return Err(format!("no service `{other}`")),
        })
    }

    /// Answers the call as the node's server would; the response's result (std_srvs
    /// answers as OK, or OPERATION_FAILED for a refused pause).
    pub(crate) async fn answer(self, s: &Services) -> SimResult {
        match self {
            Call::Features => {
                get_simulator_features::answer();
                SimResult::ok()
            }
            Call::Spawn(r) => spawn_entity::answer(s, r).await.result,
            Call::Delete(r) => delete_entity::answer(s, r).await.result,
            Call::Entities(r) => get_entities::answer(s, r).await.result,
            Call::GetState(r) => get_entity_state::answer(s, r).await.result,
            Call::SetState(r) => set_entity_state::answer(s, r).await.result,
            Call::ResetSim(r) => reset_simulation::answer(s, r).await.result,
            Call::Step(r) => step_simulation::answer(s, r).await.result,
            Call::GetSim => get_simulation_state::answer(s).await.result,
            Call::SetSim(r) => set_simulation_state::answer(s, r).await.result,
            Call::Reset => {
                reset::answer(s).await;
                SimResult::ok()
            }
            Call::Pause(r) => match pause::answer(s, r).await {
                SetBoolResponse { success: true, .. } => SimResult::ok(),
                SetBoolResponse { message, .. } => SimResult::err(code::OPERATION_FAILED, message),
            },
        }
    }
}

/// A command the physics thread did not answer (busy, or stopped).
fn unanswered(u: Unanswered) -> SimResult {
    SimResult::err(code::OPERATION_FAILED, u.to_string())
}

/// An edit's error as a result code; `not_found` is the service's own code for a
/// missing entity.
fn edit_error(e: EditError, not_found: u8) -> SimResult {
    let c = match &e {
        EditError::NotFound(_) => not_found,
        EditError::NameTaken(_) => code::NAME_NOT_UNIQUE,
        EditError::BadName(_) => code::NAME_INVALID,
        EditError::Parse(_) => code::RESOURCE_PARSE_ERROR,
        EditError::MissingAssets(_) => code::MISSING_ASSETS,
        EditError::NoResource(_) => code::NO_RESOURCE,
        EditError::BadPose(_) => code::INVALID_POSE,
        EditError::Failed(_) => code::OPERATION_FAILED,
    };
    SimResult::err(c, e.to_string())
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
