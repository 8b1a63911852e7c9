//! The console service: REST under `/api/v1` with its OpenAPI document, served by axum.
//!
//! [`app`] builds the router from a [`AppState`] so tests can drive it without a socket;
//! [`serve`] binds, prints the address, and shuts down cleanly on SIGINT or SIGTERM.

mod alarm_list;
mod alarms_api;
mod control_api;
mod error;
mod gains_api;
mod health;
mod metrics_api;
mod origin;
mod profile_api;
mod pump;
mod runs_api;
mod series_api;
mod stream;
mod web;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::get;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;

pub use error::ApiError;

use crate::profile::Profile;
use crate::recorder::{Recorder, RecorderConfig, Store};
use crate::rt::{LoopConfig, RtHandle, SimOptions};

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The loaded hardware profile.
    pub profile: Arc<Profile>,
    /// When the service started.
    pub started: Instant,
    /// The real-time loop.
    pub rt: Arc<RtHandle>,
    /// What the telemetry pump keeps.
    pub pumped: Arc<pump::Pumped>,
    /// What `/api/v1/stream` clients receive.
    pub stream: stream::StreamSender,
    /// The run database.
    pub store: Store,
    /// The recorder task writing runs into it.
    pub recorder: Recorder,
    /// The gains the next observation starts with (and the running one uses, once
    /// changed): `gains_api`.
    pub gains: Arc<std::sync::Mutex<crate::rt::GainSet>>,
    /// Held while a gain change is on its way to the loop: one at a time.
    pub gains_change: Arc<tokio::sync::Mutex<()>>,
    /// Status snapshots per second on the stream.
    pub stream_rate_hz: f64,
}

/// How the simulated hardware starts, for `feedtrack serve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SimPark {
    /// Under a source at the zenith, the middle of the workspace.
    #[default]
    Zenith,
    /// At the start of the paper's track (σ = 30°, H = −8°), so its observation
    /// starts without an approach: for demonstrations and tests.
    PaperStart,
}

#[derive(OpenApi)]
#[openapi(info(
    title = "feedtrack console API",
    description = "Operator console and real-time controller of a radio telescope's feed. Degrees and millimetres at this edge, with the unit in every field name."
))]
struct ApiDoc;

/// The largest request body the API reads: its biggest, a `PUT /gains`, is about 2 kB.
pub const MAX_BODY_BYTES: usize = 64 * 1024;

/// The whole HTTP application.
pub fn app(state: AppState) -> Router {
    let (api, mut doc) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(health::router())
        .merge(profile_api::router())
        .merge(control_api::router())
        .merge(runs_api::router())
        .merge(series_api::router())
        .merge(gains_api::router())
        .merge(alarms_api::router())
        .split_for_parts();
    doc.info.version = env!("CARGO_PKG_VERSION").to_string();
    // Paths are written relative to the prefix they are served under.
    doc.servers = Some(vec![utoipa::openapi::Server::new("/api/v1")]);
    let doc = Arc::new(doc);
    let api = api.route("/stream", get(stream::stream)).route(
        "/openapi.json",
        get(move || {
            let doc = doc.clone();
            async move { axum::Json(doc.as_ref().clone()) }
        }),
    );
    Router::new()
        .route("/metrics", get(metrics_api::metrics))
        .nest(
            "/api/v1",
            api.fallback(error::not_found)
                .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
                .layer(axum::middleware::from_fn(origin::same_origin_only)),
        )
        .with_state(state)
}

/// How `feedtrack serve` runs, beyond its profile.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Address to listen on (port 0: a free one, printed).
    pub listen: SocketAddr,
    /// The run database.
    pub db: PathBuf,
    /// Largest size of the run database, bytes.
    pub db_max_bytes: Option<u64>,
    /// Where the simulated cabin starts.
    pub park: SimPark,
    /// Seed of the simulated plant.
    pub seed: u64,
    /// Status snapshots per second on the stream.
    pub stream_rate_hz: f64,
    /// The built dashboard served at `/`.
    pub web_dir: PathBuf,
}

/// Binds `listen`, prints the address it serves, and runs until SIGINT or SIGTERM.
pub async fn serve(profile: Profile, options: ServeOptions) -> anyhow::Result<()> {
    let ServeOptions {
        listen,
        ref db,
        db_max_bytes,
        park,
        seed,
        stream_rate_hz,
        ref web_dir,
    } = options;
    // Opening closes a run a crash left open as aborted.
    let store = Store::open_with(
        db,
        crate::recorder::StoreOptions {
            max_size_bytes: db_max_bytes,
        },
    )
    .await
    .with_context(|| format!("run database {}", db.display()))?;
    let (recorder, recorder_task) = Recorder::start(store.clone(), RecorderConfig::default());
    let simulated = profile.drivers.any_sim();
    let name = profile.name.clone();
    let park_cabin = match park {
        SimPark::Zenith => None,
        SimPark::PaperStart => {
            let config = profile.controller_config()?;
            let home = feedtrack_control::stewart::Stewart::new(&config.stewart).home;
            let track = crate::sim::Observation {
                declination_deg: 30.0,
                hour_angle_start_deg: -8.0,
                hour_angle_end_deg: 8.0,
                feed_speed_mm_s: Some(5.0),
            }
            .track(profile.site())?;
            Some(track.nominal_cabin_pose_at(0.0, &home))
        }
    };
    let rt = Arc::new(RtHandle::spawn(
        &profile,
        LoopConfig::default(),
        SimOptions {
            seed,
            park_cabin,
            ..SimOptions::default()
        },
    )?);
    let stream = stream::channel();
    let gains = Arc::new(std::sync::Mutex::new(rt.initial_gains()));
    let pump = pump::Pump::start(
        &rt,
        stream.clone(),
        recorder.clone(),
        gains.clone(),
        tokio::runtime::Handle::current(),
    )?;
    let state = AppState {
        profile: Arc::new(profile),
        started: Instant::now(),
        rt: rt.clone(),
        pumped: pump.shared.clone(),
        stream,
        store: store.clone(),
        recorder,
        gains,
        gains_change: Arc::default(),
        stream_rate_hz,
    };
    let publisher = tokio::spawn(stream::publish_status(state.clone()));
    let state_for_shutdown = state.clone();
    let listener = tokio::net::TcpListener::bind(listen)
        .await
        .with_context(|| format!("cannot listen on {listen}"))?;
    let local = listener.local_addr()?;
    let shutdown = shutdown_signal()?;
    println!(
        "feedtrack: serving http://{local}/ (dashboard; API under /api/v1, profile {name}{})",
        if simulated {
            ", SIMULATED hardware"
        } else {
            ""
        }
    );
    let dashboard = web::Dashboard::new(web_dir);
    if !dashboard.is_built() {
        tracing::warn!(
            dir = %web_dir.display(),
            "the dashboard is not built (`make web`); / says so, the API works"
        );
    }
    axum::serve(listener, app(state).merge(dashboard.router()))
        .with_graceful_shutdown(shutdown)
        .await
        .context("the HTTP server stopped")?;
    publisher.abort();
    // A controlled stop of the machine, then the loop's thread ends.
    let report = tokio::task::spawn_blocking(move || rt.shutdown()).await?;
    drop(pump);
    // The last partial chunks reach the database before the process ends.
    let AppState { recorder, .. } = state_for_shutdown;
    let _ = recorder.flush().await;
    drop(recorder);
    let _ = recorder_task.await;
    store.close().await;
    if let Some(r) = report {
        tracing::info!(
            ticks = r.ticks,
            missed_deadlines = r.missed_deadlines,
            "real-time loop ended"
        );
    }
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
