//! `GET /api/v1/health`: is the service up, and on what.

use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;

/// The service's health.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// Always "ok" when the service answers.
    pub status: &'static str,
    /// The feedtrack version.
    pub version: &'static str,
    /// The loaded profile's name.
    pub profile: String,
    /// Whether any device is simulated.
    pub simulated: bool,
    /// Seconds since the service started.
    pub uptime_s: f64,
}

/// Liveness and what the service runs on.
#[utoipa::path(get, path = "/health", tag = "service", responses((status = OK, description = "The service answers, and on what it runs", body = Health)))]
async fn health(State(state): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok",
        version: env!("CARGO_PKG_VERSION"),
        profile: state.profile.name.clone(),
        simulated: state.profile.drivers.any_sim(),
        uptime_s: state.started.elapsed().as_secs_f64(),
    })
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(health))
}
