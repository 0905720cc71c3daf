//! `step_simulation`: steps while paused (at most `MAX_STEPS` a request, taken between
//! other commands).

use super::{unanswered, Services};
use crate::app::command::{Command, StepError};
use crate::msgs::*;

pub async fn answer(s: &Services, req: StepSimulationRequest) -> ResultResponse {
    let result = match s.ask(|reply| Command::Step { steps: req.steps, reply }).await {
        Ok(Ok(())) => SimResult::ok(),
        Ok(Err(e @ (StepError::NotPaused(_) | StepError::InProgress { .. }))) => {
            SimResult::err(code::INCORRECT_STATE, e.to_string())
        }
        Ok(Err(e)) => SimResult::err(code::OPERATION_FAILED, e.to_string()),
        Err(u) => unanswered(u),
    };
    ResultResponse { result }
}
