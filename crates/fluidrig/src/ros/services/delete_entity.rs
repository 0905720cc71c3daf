//! `delete_entity`: removes an entity (the fluid it displaced does not come back).

use super::{edit_error, unanswered, Services};
use crate::app::command::Command;
use crate::msgs::*;

pub async fn answer(s: &Services, req: EntityRequest) -> ResultResponse {
    let result = match s.ask(|reply| Command::Delete { name: req.entity, reply }).await {
        Ok(Ok(())) => SimResult::ok(),
        Ok(Err(e)) => edit_error(e, code::NOT_FOUND),
        Err(u) => unanswered(u),
    };
    ResultResponse { result }
}
