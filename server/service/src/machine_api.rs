//! `GET /api/v1/machine` and `GET /api/v1/workspace`: the resolved machine of the
//! profile in force, and its workspace map (computed once, on the first request, off
//! the async threads).

use std::sync::Arc;

use axum::Json;
use axum::extract::State;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{ApiError, AppState};
use feedtrack_profile::machine::MachineView;
use feedtrack_profile::workspace_map::{Grid, WorkspaceMap, compute};

/// The resolved machine: every joint and attachment position, the pairing, the home
/// leg, the limits and the layout's margins over its task space — what
/// `feedtrack profile show --json` prints.
#[utoipa::path(get, path = "/machine", tag = "service", responses((status = OK, description = "The machine's geometry, as the control core uses it", body = MachineView)))]
async fn machine(State(state): State<AppState>) -> Result<Json<MachineView>, ApiError> {
    let profile = state.profile.clone();
    let view = tokio::task::spawn_blocking(move || {
        let config = profile.controller_config()?;
        anyhow::Ok(MachineView::of(&profile, &config))
    })
    .await
    .map_err(|e| ApiError::Internal(anyhow::anyhow!("machine view: {e}")))?
    .map_err(ApiError::Internal)?;
    Ok(Json(view))
}

/// The workspace map of the profile in force on the default grid (1° rings, 5° apart),
/// as `feedtrack workspace` writes it into `workspace.json`.
#[utoipa::path(get, path = "/workspace", tag = "service", responses((status = OK, description = "The focal surface mapped against every workspace limit", body = WorkspaceMap)))]
async fn workspace(State(state): State<AppState>) -> Result<Json<Arc<WorkspaceMap>>, ApiError> {
    let profile = state.profile.clone();
    let map = state
        .workspace
        .get_or_try_init(|| async move {
            tokio::task::spawn_blocking(move || {
                let config = profile.controller_config()?;
                compute(
                    &profile.name,
                    &profile.site(),
                    &config,
                    Grid::default(),
                    |_| {},
                )
                .map(Arc::new)
            })
            .await
            .map_err(|e| anyhow::anyhow!("workspace map: {e}"))?
        })
        .await
        .map_err(ApiError::Internal)?;
    Ok(Json(map.clone()))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(machine))
        .routes(routes!(workspace))
}
