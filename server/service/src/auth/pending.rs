//! Mutating requests answered before their handler finished: what `202 Accepted` points
//! to (`GET /requests/{id}`).
//!
//! A mutating request's handler runs as a task of its own once its body is in, so
//! neither the deadline nor a client that hangs up cancels it half-way (a command
//! handed to the loop, a run created in the database). If it has not answered by the
//! deadline, the client gets 202 with a request id; the handler runs on, its audit row
//! is written with its real outcome when it ends, and the outcome is kept here for the
//! last [`KEPT`] such requests.

use std::collections::VecDeque;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;
use utoipa::ToSchema;

/// Outcomes kept, oldest forgotten first.
pub const KEPT: usize = 256;

/// `GET /requests/{id}`: what became of a request answered 202.
#[derive(Debug, Clone, Serialize, ToSchema, PartialEq)]
pub struct RequestOutcome {
    /// The id the 202 gave.
    pub request_id: u64,
    /// `pending` while its handler runs, then `done`.
    pub state: &'static str,
    /// The method and path.
    pub request: String,
    /// The status its handler answered, once done.
    pub status: Option<u16>,
    /// The refusal's message once done, empty when accepted.
    pub reason: Option<String>,
}

/// The 202 answer of a mutating request whose handler did not finish by the deadline.
#[derive(Debug, Serialize, ToSchema)]
pub struct Accepted {
    /// Its id, for `GET /requests/{id}`.
    pub request_id: u64,
    /// Always `pending`.
    pub outcome: &'static str,
    /// What to do, for a person.
    pub message: String,
}

/// The requests answered 202, newest last.
#[derive(Debug, Default)]
pub struct Pending {
    next_id: AtomicU64,
    outcomes: Mutex<VecDeque<RequestOutcome>>,
}

impl Pending {
    fn outcomes(&self) -> std::sync::MutexGuard<'_, VecDeque<RequestOutcome>> {
        self.outcomes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Notes a request whose handler is still running; its id.
    pub fn register(&self, request: String) -> u64 {
        let request_id = self.next_id.fetch_add(1, Ordering::Relaxed) + 1;
        let mut outcomes = self.outcomes();
        if outcomes.len() == KEPT {
            outcomes.pop_front();
        }
        outcomes.push_back(RequestOutcome {
            request_id,
            state: "pending",
            request,
            status: None,
            reason: None,
        });
        request_id
    }

    /// Records how request `id` ended.
    pub fn finish(&self, id: u64, status: u16, reason: &str) {
        if let Some(o) = self.outcomes().iter_mut().find(|o| o.request_id == id) {
            o.state = "done";
            o.status = Some(status);
            o.reason = Some(reason.to_string());
        }
    }

    /// What became of request `id`, if it is still kept.
    pub fn get(&self, id: u64) -> Option<RequestOutcome> {
        self.outcomes().iter().find(|o| o.request_id == id).cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pending_request_is_done_once_finished_and_the_oldest_are_forgotten() {
        let p = Pending::default();
        let id = p.register("POST /api/v1/observations".into());
        assert_eq!(p.get(id).unwrap().state, "pending");
        p.finish(id, 201, "");
        let o = p.get(id).unwrap();
        assert_eq!((o.state, o.status), ("done", Some(201)));
        for _ in 0..KEPT {
            p.register("x".into());
        }
        assert!(p.get(id).is_none());
    }
}
