//! The console service: REST under `/api/v1` with its OpenAPI document, served by axum.
//!
//! [`app`] builds the router from a [`AppState`] so tests can drive it without a socket;
//! [`serve`] binds, prints the address, and shuts down cleanly on SIGINT or SIGTERM.

mod error;
mod health;
mod profile_api;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use axum::Router;
use axum::routing::get;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;

pub use error::ApiError;

use crate::profile::Profile;

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The loaded hardware profile.
    pub profile: Arc<Profile>,
    /// When the service started.
    pub started: Instant,
}

#[derive(OpenApi)]
#[openapi(info(
    title = "feedtrack console API",
    description = "Operator console and real-time controller of a radio telescope's feed. Degrees and millimetres at this edge, with the unit in every field name."
))]
struct ApiDoc;

/// The whole HTTP application.
pub fn app(state: AppState) -> Router {
    let (api, mut doc) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(health::router())
        .merge(profile_api::router())
        .split_for_parts();
    doc.info.version = env!("CARGO_PKG_VERSION").to_string();
    // Paths are written relative to the prefix they are served under.
    doc.servers = Some(vec![utoipa::openapi::Server::new("/api/v1")]);
    let doc = Arc::new(doc);
    let api = api.route(
        "/openapi.json",
        get(move || {
            let doc = doc.clone();
            async move { axum::Json(doc.as_ref().clone()) }
        }),
    );
    Router::new()
        .nest("/api/v1", api.fallback(error::not_found))
        .with_state(state)
}

/// Binds `listen`, prints the address it serves, and runs until SIGINT or SIGTERM.
pub async fn serve(profile: Profile, listen: SocketAddr) -> anyhow::Result<()> {
    let simulated = profile.drivers.any_sim();
    let name = profile.name.clone();
    let state = AppState {
        profile: Arc::new(profile),
        started: Instant::now(),
    };
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .with_context(|| format!("cannot listen on {listen}"))?;
    let local = listener.local_addr()?;
    let shutdown = shutdown_signal()?;
    println!(
        "feedtrack: serving http://{local}/api/v1/ (profile {name}{})",
        if simulated {
            ", SIMULATED hardware"
        } else {
            ""
        }
    );
    axum::serve(listener, app(state))
        .with_graceful_shutdown(shutdown)
        .await
        .context("the HTTP server stopped")?;
    println!("feedtrack: stopped");
    Ok(())
}

/// Resolves on SIGINT or SIGTERM. The handlers are installed here, before the address is
/// printed, so a signal sent as soon as the address appears is not lost to the default
/// action (which would kill the process without a clean stop).
fn shutdown_signal() -> anyhow::Result<impl std::future::Future<Output = ()>> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut interrupt = signal(SignalKind::interrupt()).context("cannot handle SIGINT")?;
    let mut terminate = signal(SignalKind::terminate()).context("cannot handle SIGTERM")?;
    Ok(async move {
        tokio::select! {
            _ = interrupt.recv() => {},
            _ = terminate.recv() => {},
        }
    })
}
