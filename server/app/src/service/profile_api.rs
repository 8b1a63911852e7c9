//! `GET /api/v1/profile`: the loaded hardware profile, as its file says it.

use axum::Json;
use axum::extract::State;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;

/// The loaded profile, with the units in its key names.
#[utoipa::path(get, path = "/profile", tag = "service", responses((status = OK, description = "The profile as JSON, the same keys as its TOML file")))]
async fn profile(State(state): State<AppState>) -> Json<serde_json::Value> {
    Json(serde_json::to_value(state.profile.as_ref()).unwrap_or_default())
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(profile))
}
