//! `GET /api/v1/profile`: the hardware profile in force, as its file would say it.

use axum::Json;
use axum::extract::State;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use feedtrack_profile::Profile;

/// The profile in force, with the units in its key names: as loaded, with the gains in
/// force (`PUT /gains`) in their keys — what `POST /gains/save` would write.
#[utoipa::path(get, path = "/profile", tag = "service", responses((status = OK, description = "The profile as JSON, the same keys as its TOML file", body = Profile)))]
async fn profile(State(state): State<AppState>) -> Result<Json<Profile>, ApiError> {
    let gains = *state.gains.lock().expect("no panic holds the lock");
    let keys = super::gain_settings::gain_keys(&gains);
    let in_force = toml::to_string(state.profile.as_ref())
        .map_err(|e| e.to_string())
        .and_then(|text| feedtrack_profile::edit_gains(&text, &keys))
        .and_then(|text| Profile::parse(&text).map_err(|e| format!("{e:#}")))
        .map_err(|e| ApiError::Internal(anyhow::anyhow!("the profile in force: {e}")))?;
    Ok(Json(in_force))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(profile))
}
