//! `get_entity_state`: an entity's root pose and twist, in the world frame.

use super::{edit_error, unanswered, Services};
use crate::app::command::Command;
use crate::msgs::cloud::{Header, Time};
use crate::msgs::topics::to_msg_pose;
use crate::msgs::*;

pub async fn answer(s: &Services, req: EntityRequest) -> GetEntityStateResponse {
    let world = s.world_frame();
    let fail = |result| GetEntityStateResponse { result, state: EntityState::default() };
    match s.ask(|reply| Command::EntityState { name: req.entity, reply }).await {
        Ok(Ok((t, st))) => GetEntityStateResponse {
            result: SimResult::ok(),
            state: EntityState {
                header: Header { stamp: Time::from_secs(t), frame_id: world },
                pose: to_msg_pose(&st),
                twist: Twist { linear: v3(st.linear_velocity_m_s), angular: v3(st.angular_velocity_rad_s) },
                acceleration: Twist::default(),
            },
        },
        Ok(Err(e)) => fail(edit_error(e, code::NOT_FOUND)),
        Err(u) => fail(unanswered(u)),
    }
}

fn v3(a: [f64; 3]) -> Vector3 {
    Vector3 { x: a[0], y: a[1], z: a[2] }
}
