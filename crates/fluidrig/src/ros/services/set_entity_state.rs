//! `set_entity_state`: places an entity (pose in the world frame) and sets its twist.

use super::{edit_error, request_pose, unanswered, Services};
use crate::app::command::Command;
use crate::msgs::*;
use fluidrig_sim::entities::EditError;

pub async fn answer(s: &Services, req: SetEntityStateRequest) -> ResultResponse {
    let pose = match request_pose(&req.state.header, &req.state.pose, &s.world_frame()) {
        Ok(p) => p,
        Err(e) => return ResultResponse { result: SimResult::err(code::STATE_INVALID_POSE, e) },
    };
    let (l, a) = (req.state.twist.linear, req.state.twist.angular);
    let (linear, angular) = ([l.x, l.y, l.z], [a.x, a.y, a.z]);
    let result = match s.ask(|reply| Command::SetEntityState { name: req.entity, pose, linear, angular, reply }).await {
        Ok(Ok(())) => SimResult::ok(),
        Ok(Err(EditError::BadPose(m))) => SimResult::err(code::STATE_INVALID_POSE, m),
        Ok(Err(e)) => edit_error(e, code::NOT_FOUND),
        Err(u) => unanswered(u),
    };
    ResultResponse { result }
}
