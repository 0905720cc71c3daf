//! `get_simulation_state`: stopped, playing or paused (quitting once the physics has
//! stopped). A recording that stopped (a full disk) is said in the result's
//! `error_message`, with result OK: the simulation itself is fine.

use super::{unanswered, Services};
use crate::app::command::{Command, Unanswered};
use crate::msgs::*;

pub async fn answer(s: &Services) -> GetSimulationStateResponse {
    let state = |state| SimulationState { state };
    match s.ask(|reply| Command::RunState { reply }).await {
        Ok((r, recording)) => GetSimulationStateResponse {
            state: state(r.code()),
            result: SimResult { error_message: recording.unwrap_or_default(), ..SimResult::ok() },
        },
        Err(Unanswered::Gone) => {
            GetSimulationStateResponse { state: state(sim_state::QUITTING), result: SimResult::ok() }
        }
        Err(u) => GetSimulationStateResponse { state: state(sim_state::QUITTING), result: unanswered(u) },
    }
}
