//! `reset` (`std_srvs/Empty`): everything back to the scene's start.

use super::Services;
use crate::app::command::{Command, ResetScope};
use crate::msgs::*;

pub async fn answer(s: &Services) -> Empty {
    match s.ask(|reply| Command::Reset { scope: ResetScope::ALL, reply }).await {
        Ok(Ok(())) => {}
        Ok(Err(e)) => crate::error!("reset failed: {e}"),
        Err(u) => crate::info!("reset not done: {u}"),
    }
    Empty::default()
}
