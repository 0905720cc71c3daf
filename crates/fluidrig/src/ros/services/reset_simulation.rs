//! `reset_simulation`: time, state and spawned entities, as the request's scope says.

use super::{unanswered, Services};
use crate::app::command::{Command, ResetScope};
use crate::msgs::*;

pub async fn answer(s: &Services, req: ResetSimulationRequest) -> ResultResponse {
    let bits = if req.scope == scope::DEFAULT { 0xff } else { req.scope };
    let scope = ResetScope {
        time: bits & scope::TIME != 0,
        state: bits & scope::STATE != 0,
        spawned: bits & scope::SPAWNED != 0,
    };
    let result = match s.ask(|reply| Command::Reset { scope, reply }).await {
        Ok(Ok(())) => SimResult::ok(),
        Ok(Err(e)) => SimResult::err(code::OPERATION_FAILED, format!("reset failed: {e}")),
        Err(u) => unanswered(u),
    };
    ResultResponse { result }
}
