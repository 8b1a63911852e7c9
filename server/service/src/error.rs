//! One error type for every handler: a status and a clear message for the client;
//! internal details go to the log, never into the response.

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// The body of every error response.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    /// What went wrong, for a person.
    pub error: String,
}

/// An error a handler returns.
#[derive(Debug)]
pub enum ApiError {
    /// 400: the request could not be read (malformed JSON, unknown field, wrong type).
    BadRequest(String),
    /// 403: refused whoever asks (a cross-origin request).
    Forbidden(String),
    /// 404: no such resource.
    NotFound(String),
    /// 421: the request names a host the console does not answer under (`Host`).
    Misdirected(String),
    /// 413: the body is larger than [`super::MAX_BODY_BYTES`].
    TooLarge(String),
    /// 408: the request was not complete within its deadline.
    Timeout(String),
    /// 409: the request conflicts with the machine's state (e.g. a second start).
    Conflict(String),
    /// 422: well-formed but not acceptable (an unreachable track, NaN).
    Unprocessable(String),
    /// 503: the loop did not take the command (withdrawn, nothing done) or has ended.
    Unavailable(String),
    /// 500: something failed inside; the message is logged, not sent.
    Internal(anyhow::Error),
}

impl ApiError {
    /// What a client is told (an internal error's details stay in the log).
    pub fn message(&self) -> String {
        match self {
            ApiError::BadRequest(m)
            | ApiError::Forbidden(m)
            | ApiError::NotFound(m)
            | ApiError::Misdirected(m)
            | ApiError::TooLarge(m)
            | ApiError::Timeout(m)
            | ApiError::Conflict(m)
            | ApiError::Unprocessable(m)
            | ApiError::Unavailable(m) => m.clone(),
            ApiError::Internal(_) => "internal error".into(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, message) = match self {
            ApiError::BadRequest(m) => (StatusCode::BAD_REQUEST, m),
            ApiError::Forbidden(m) => (StatusCode::FORBIDDEN, m),
            ApiError::NotFound(m) => (StatusCode::NOT_FOUND, m),
            ApiError::Misdirected(m) => (StatusCode::MISDIRECTED_REQUEST, m),
            ApiError::TooLarge(m) => (StatusCode::PAYLOAD_TOO_LARGE, m),
            ApiError::Timeout(m) => (StatusCode::REQUEST_TIMEOUT, m),
            ApiError::Conflict(m) => (StatusCode::CONFLICT, m),
            ApiError::Unprocessable(m) => (StatusCode::UNPROCESSABLE_ENTITY, m),
            ApiError::Unavailable(m) => (StatusCode::SERVICE_UNAVAILABLE, m),
            ApiError::Internal(e) => {
                tracing::error!("internal error: {e:#}");
                (
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "internal error".to_string(),
                )
            }
        };
        (status, Json(ErrorBody { error: message })).into_response()
    }
}

impl From<axum::extract::rejection::JsonRejection> for ApiError {
    /// A body that is too large is a 413; any other unreadable one a 400.
    fn from(e: axum::extract::rejection::JsonRejection) -> Self {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::TooLarge(format!(
                "the request body is larger than {} bytes",
                super::MAX_BODY_BYTES
            ))
        } else {
            ApiError::BadRequest(e.body_text())
        }
    }
}

/// The answer for a path under `/api/v1` that does not exist.
pub async fn not_found(axum::extract::OriginalUri(uri): axum::extract::OriginalUri) -> ApiError {
    ApiError::NotFound(format!("no such endpoint: {}", uri.path()))
}
