//! `set_simulation_state`: play, pause, stop (which resets) or quit the node.

use super::{unanswered, Services};
use crate::app::command::{Command, TransitionError};
use crate::app::RunState;
use crate::msgs::*;

pub async fn answer(s: &Services, req: SetSimulationStateRequest) -> ResultResponse {
    let to = match req.state.state {
        sim_state::QUITTING => {
            let _ = s.stop.try_send("SetSimulationState(QUITTING)");
            return ResultResponse { result: SimResult::ok() };
        }
        sim_state::STOPPED => RunState::Stopped,
        sim_state::PLAYING => RunState::Playing,
        sim_state::PAUSED => RunState::Paused,
        other => {
            return ResultResponse {
                result: SimResult::err(
                    code::INCORRECT_TRANSITION,
                    format!("state {other} is not one fluidrig can go to (0 stopped, 1 playing, 2 paused, 3 quitting)"),
                ),
            }
        }
    };
    let result = match s.ask(|reply| Command::SetRunState { to, reply }).await {
        Ok(Ok(())) => SimResult::ok(),
        Ok(Err(e @ TransitionError::AlreadyThere(_))) => SimResult::err(code::ALREADY_IN_TARGET_STATE, e.to_string()),
        Ok(Err(e)) => SimResult::err(code::OPERATION_FAILED, e.to_string()),
        Err(u) => unanswered(u),
    };
    ResultResponse { result }
}
