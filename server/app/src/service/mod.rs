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
    println!(
        "feedtrack: serving http://{local}/api/v1/ (profile {name}{})",
        if simulated {
            ", SIMULATED hardware"
        } else {
            ""
        }
    );
    axum::serve(listener, app(state))
        .with_graceful_shutdown(shutdown_signal())
        .await
        .context("the HTTP server stopped")?;
    println!("feedtrack: stopped");
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
}
