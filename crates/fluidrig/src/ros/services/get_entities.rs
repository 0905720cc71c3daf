//! `get_entities`: the entities' names, filtered by a regular expression and category.

use super::{unanswered, Services};
use crate::app::command::Command;
use crate::msgs::*;

pub async fn answer(s: &Services, req: GetEntitiesRequest) -> GetEntitiesResponse {
    let fail = |result| GetEntitiesResponse { result, entities: Vec::new() };
    let f = req.filters;
    if !f.tags.tags.is_empty() || f.bounds.kind != 0 {
        return fail(SimResult::err(
            code::FEATURE_UNSUPPORTED,
            "fluidrig's entities have no tags or bounds to filter by",
        ));
    }
    let re = if f.filter.is_empty() {
        None
    } else {
        match regex::Regex::new(&f.filter) {
            Ok(r) => Some(r),
            Err(e) => {
                return fail(SimResult::err(
                    code::OPERATION_FAILED,
                    format!("filter `{}` is not a regular expression: {e}", f.filter),
                ))
            }
        }
    };
    let cats: Vec<u8> = f.categories.iter().map(|c| c.category).collect();
    match s.ask(|reply| Command::Entities { reply }).await {
        Err(u) => fail(unanswered(u)),
        Ok(list) => GetEntitiesResponse {
            result: SimResult::ok(),
            entities: list
                .into_iter()
                .filter(|e| re.as_ref().is_none_or(|r| r.is_match(&e.name)))
                .filter(|e| {
                    let c = if e.dynamic { category::DYNAMIC_OBJECT } else { category::STATIC_OBJECT };
                    cats.is_empty() || cats.contains(&c)
                })
                .map(|e| e.name)
                .collect(),
        },
    }
}
