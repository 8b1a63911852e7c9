//! Every API request has a deadline for its answer. A client that opens a request and
//! then sends its body slowly, or not at all, would otherwise hold a connection and a
//! task for as long as it likes; past the deadline it gets a 408.
//!
//! This layer keeps the deadline of safe requests (GET, HEAD, OPTIONS), whose handlers
//! change nothing and may be dropped at any point. A mutating request's deadline is kept
//! by the guard (`auth::guard`), which must not be dropped: it audits the request, and
//! its handler may have acted by the deadline — it answers 408 only before the handler
//! started, and 202 with a request id to follow after.
//!
//! The deadline covers the handler up to its response's head. The live stream (a
//! WebSocket upgrade) and the CSV export (a streamed body) answer at once and then run
//! as long as they need, so they are not cut off.

use std::time::Duration;

use axum::extract::Request;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::ApiError;

/// The default deadline: the slowest handler, a run listing on a large database, takes
/// milliseconds; a `PUT /gains` waits at most a loop round trip.
pub const DEFAULT_REQUEST_TIMEOUT: Duration = Duration::from_secs(10);

/// Runs a safe request's handler until `timeout`; a 408 past it. A mutating request
/// goes on untimed to the guard, which holds it to the same deadline.
pub async fn within(timeout: Duration, request: Request, next: Next) -> Response {
    use axum::http::Method;
    if matches!(
        *request.method(),
        Method::POST | Method::PUT | Method::DELETE | Method::PATCH
    ) {
        return next.run(request).await;
    }
    match tokio::time::timeout(timeout, next.run(request)).await {
        Ok(response) => response,
        Err(_) => ApiError::Timeout(format!(
            "no complete request within {:.1} s: the body arrived too slowly or not at all",
            timeout.as_secs_f64()
        ))
        .into_response(),
    }
}
