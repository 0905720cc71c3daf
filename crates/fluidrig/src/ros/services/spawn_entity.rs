//! `spawn_entity`: a URDF body (from `resource_string` or a file `uri`) at a pose.

use super::{edit_error, request_pose, unanswered, Services};
use crate::app::command::Command;
use crate::msgs::*;
use fluidrig_sim::scene::{Body, BodySource};
use std::path::PathBuf;
use std::sync::Arc;

pub async fn answer(s: &Services, req: SpawnEntityRequest) -> SpawnEntityResponse {
    let fail = |result| SpawnEntityResponse { result, entity_name: String::new() };
    let body = match spawn_body(&req, &s.world_frame()) {
        Ok(b) => b,
        Err(r) => return fail(r),
    };
    let allow_renaming = req.allow_renaming;
    match s.ask(|reply| Command::Spawn { body, allow_renaming, reply }).await {
        Ok(Ok(spawned)) => SpawnEntityResponse { result: SimResult::ok(), entity_name: spawned.name },
        Ok(Err(e)) => fail(edit_error(e, code::NOT_FOUND)),
        Err(u) => fail(unanswered(u)),
    }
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
        // Whether the file exists is the physics thread's to say, and only under the
        // spawn roots.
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
