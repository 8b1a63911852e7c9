//! The `{id}` of the `/runs/{id}` paths: a path that is not a 64-bit integer is a JSON 400
//! like every other refusal, not axum's plain-text one.

use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;

use super::ApiError;

/// A run id from the path.
pub struct RunId(pub i64);

impl<S: Send + Sync> FromRequestParts<S> for RunId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let Path(id) = Path::<i64>::from_request_parts(parts, state)
            .await
            .map_err(|e| ApiError::BadRequest(format!("run id: {}", e.body_text())))?;
        Ok(RunId(id))
    }
}
