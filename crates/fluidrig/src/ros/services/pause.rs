//! `pause` (`std_srvs/SetBool`): true pauses, false plays.

use super::Services;
use crate::app::command::Command;
use crate::msgs::*;

pub async fn answer(s: &Services, req: SetBoolRequest) -> SetBoolResponse {
    match s.ask(|reply| Command::Pause { paused: req.data, reply }).await {
        Ok((was, to)) => SetBoolResponse { success: true, message: format!("{} -> {}", was.word(), to.word()) },
        Err(u) => SetBoolResponse { success: false, message: u.to_string() },
    }
}
