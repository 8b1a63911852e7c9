//! The console service: REST under `/api/v1` with its OpenAPI document, served by axum.
//!
//! [`app`] builds the router from a [`AppState`] so tests can drive it without a socket;
//! [`serve`] binds, prints the address, and shuts down cleanly on SIGINT or SIGTERM.
//!
//! The invariant of this crate: no handler checks a role itself (the rule table of
//! [`auth`] does, in one middleware), and no handler blocks an async thread on the loop
//! (requests to [`feedtrack_rt::RtHandle`] go through `spawn_blocking`). It does not
//! link the device bus: [`serve`] is handed a [`LoopSpawner`], and `GET /bus` reads a
//! [`feedtrack_rt::bus_report::BusMonitor`].

mod alarm_list;
mod alarms_api;
pub mod auth;
mod control_api;
mod deadline;
mod error;
mod events;
mod faults_api;
mod gain_settings;
mod gains_api;
mod health;
pub mod host;
mod machine_api;
mod metrics_api;
mod origin;
mod profile_api;
mod pump;
mod run_id;
mod runs_api;
mod schedule;
mod series_api;
mod sky_api;
mod stream;
pub mod utc;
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

pub use deadline::DEFAULT_REQUEST_TIMEOUT;
pub use error::ApiError;

use feedtrack_profile::Profile;
use feedtrack_recorder::{Recorder, RecorderConfig, Store};
use feedtrack_rt::{LoopConfig, RtHandle, SimOptions};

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
    pub gains: Arc<std::sync::Mutex<feedtrack_rt::GainSet>>,
    /// Held while a gain change is on its way to the loop: one at a time.
    pub gains_change: Arc<tokio::sync::Mutex<()>>,
    /// Status snapshots per second on the stream.
    pub stream_rate_hz: f64,
    /// The simulated devices' injected faults, as the loop publishes them.
    pub sim_faults: Arc<feedtrack_rt::SimFaults>,
    /// How long an API request may take to arrive and be answered.
    pub request_timeout: std::time::Duration,
    /// Tokens, the command lease and the audit log.
    pub auth: Arc<auth::Auth>,
    /// The profile's workspace map, computed on its first request.
    pub workspace: Arc<tokio::sync::OnceCell<Arc<feedtrack_profile::workspace_map::WorkspaceMap>>>,
    /// When the loop last ticked and the recorder last stored, for `/health`.
    pub health_watch: Arc<health::Watch>,
    /// The observing schedule's edits and its runner.
    pub schedule: Arc<schedule::Schedule>,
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
#[openapi(
    info(
        title = "feedtrack console API",
        description = "Operator console and real-time controller of a radio telescope's feed. Degrees and millimetres at this edge, with the unit in every field name."
    ),
    // The messages of the WebSocket `GET /stream`, which no path of the document
    // describes, and the events a run's log stores as its `details`.
    components(schemas(stream::StreamMessage, events::EventBody, control_api::RunParameters))
)]
struct ApiDoc;

/// The largest request body the API reads: its biggest, a `PUT /gains`, is about 2 kB.
pub const MAX_BODY_BYTES: usize = 64 * 1024;

/// The whole HTTP application.
pub fn app(state: AppState) -> Router {
    let request_timeout = state.request_timeout;
    let (api, mut doc) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(health::router())
        .merge(profile_api::router())
        .merge(machine_api::router())
        .merge(control_api::router())
        .merge(runs_api::router())
        .merge(series_api::router())
        .merge(gains_api::router())
        .merge(auth::router())
        .merge(faults_api::router())
        .merge(alarms_api::router())
        .merge(sky_api::router())
        .merge(schedule::router())
        .split_for_parts();
    doc.info.version = env!("CARGO_PKG_VERSION").to_string();
    add_bearer_scheme(&mut doc);
    document_the_layers(&mut doc);
    schedule::document(&mut doc);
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
    let guard = axum::middleware::from_fn_with_state(state.auth.clone(), auth::guard::guard);
    Router::new()
        .route(
            "/metrics",
            get(metrics_api::metrics).route_layer(guard.clone()),
        )
        .nest(
            "/api/v1",
            api.fallback(error::not_found)
                .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
                .layer(axum::middleware::from_fn(origin::same_origin_only))
                // A request refused further in (cross-origin, too large) is audited too.
                .layer(guard)
                // Outermost: the guard reads a mutating request's body, which must
                // arrive within the deadline too.
                .layer(axum::middleware::from_fn(move |request, next| {
                    deadline::within(request_timeout, request, next)
                })),
        )
        .with_state(state)
}

/// Declares the bearer token every endpoint but `/health` needs.
fn add_bearer_scheme(doc: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::security::{
        HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme,
    };
    let components = doc.components.get_or_insert_with(Default::default);
    components.add_security_scheme(
        "bearer",
        SecurityScheme::Http(
            HttpBuilder::new()
                .scheme(HttpAuthScheme::Bearer)
                .description(Some(
                    "A token from the first start's sign-in (`POST /session/first-admin`) or `feedtrack token add`. \
                     The stream may send it as `?access_token=` instead; a download link carries a one-use \
                     `?ticket=` from `POST /downloads`.",
                ))
                .build(),
        ),
    );
    doc.security = Some(vec![SecurityRequirement::new(
        "bearer",
        Vec::<String>::new(),
    )]);
    // An empty requirement: no credentials needed.
    if let Some(health) = doc.paths.paths.get_mut("/health")
        && let Some(get) = health.get.as_mut()
    {
        get.security = Some(vec![SecurityRequirement::default()]);
    }
    if let Some(first) = doc.paths.paths.get_mut("/session/first-admin")
        && let Some(post) = first.post.as_mut()
    {
        post.security = Some(vec![SecurityRequirement::default()]);
    }
}

/// Adds to every operation the answers the layers around the handlers give: the guard's
/// 401, 403 and 429 (and, for a command, its 409 for the lease and its 202 for a handler
/// still running at the deadline), the deadline's 408 and the body limit's 413. A
/// handler's own description of a status is kept. The 429 and the 202 carry their bodies'
/// schemas and headers, so a client's types come from here too.
fn document_the_layers(doc: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::header::HeaderBuilder;
    use utoipa::openapi::{ContentBuilder, Object, Ref, RefOr, Response, ResponseBuilder, Type};
    use utoipa::{PartialSchema, ToSchema};
    let components = doc.components.get_or_insert_with(Default::default);
    components.schemas.insert(
        auth::pending::Accepted::name().into_owned(),
        auth::pending::Accepted::schema(),
    );
    let json = |schema: &str| {
        ContentBuilder::new()
            .schema(Some(Ref::from_schema_name(schema)))
            .build()
    };
    let header = |kind: Type, why: &str| {
        HeaderBuilder::new()
            .schema(Some(Object::with_type(kind)))
            .description(Some(why))
            .build()
    };
    let too_many = ResponseBuilder::new()
        .description(
            "too many requests without a valid token (`--unauthenticated-per-s`, `--unauthenticated-burst`): not audited one by one",
        )
        .content("application/json", json("ErrorBody"))
        .header(
            "Retry-After",
            header(Type::Integer, "seconds to wait before trying again"),
        )
        .build();
    let accepted = ResponseBuilder::new()
        .description(
            "accepted but not finished within the deadline (`--request-timeout-s`): it goes on, and `GET /requests/{id}` (the `request_id` given) tells how it ended",
        )
        .content("application/json", json("Accepted"))
        .header(
            "Location",
            header(Type::String, "the request's `GET /requests/{id}`"),
        )
        .build();
    for (path, item) in doc.paths.paths.iter_mut() {
        let operations = [
            (false, item.get.as_mut()),
            (true, item.put.as_mut()),
            (true, item.post.as_mut()),
            (true, item.delete.as_mut()),
            (true, item.patch.as_mut()),
        ];
        for (mutating, operation) in operations {
            let Some(op) = operation else { continue };
            // Open to anyone: the health check (never limited) and the first start's
            // sign-in (limited like every request without a token, but never a 401).
            let open_read = path == "/health";
            let open_mutation = path == "/session/first-admin";
            let mut put = |status: &str, response: &Response| {
                op.responses
                    .responses
                    .entry(status.to_string())
                    .or_insert_with(|| RefOr::T(response.clone()));
            };
            let mut add = |status: &str, why: &str| put(status, &Response::new(why));
            add(
                "408",
                "the request did not arrive within its deadline (`--request-timeout-s`): nothing was done",
            );
            add(
                "421",
                "the request's `Host` is not a name the console answers under (`--allowed-host`)",
            );
            if open_read {
                continue;
            }
            if !open_mutation {
                add("401", "no bearer token, or an unknown or revoked one");
            }
            add(
                "403",
                "the token's role is too low (the message names the role needed), or a cross-origin request",
            );
            if mutating {
                add(
                    "409",
                    "another console holds the command lease (the message names it), or the machine's state refuses the command",
                );
                add("413", "the body is larger than 64 KiB");
                add("400", "the body is malformed");
            }
            put("429", &too_many);
            if mutating {
                put("202", &accepted);
            }
        }
    }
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
    /// How long an API request may take to arrive and be answered.
    pub request_timeout: std::time::Duration,
    /// Whether bearer tokens are checked; `false` only on a loopback address.
    pub auth: bool,
    /// Host names the console answers under besides `localhost`, `127.0.0.1`, `[::1]`
    /// and the host of `listen` (each as [`host::parse_name`] gives it).
    pub allowed_hosts: Vec<String>,
    /// A TLS-terminating reverse proxy is in front: no warning for a non-loopback bind.
    pub tls_proxy: bool,
    /// How long the command lease lasts without a request from its holder.
    pub lease_timeout: std::time::Duration,
    /// Requests without a valid token let through per second (`auth::limit`).
    pub unauthenticated_per_s: f64,
    /// How many of those may come at once.
    pub unauthenticated_burst: u32,
    /// How long audit rows are kept (`None`: for ever).
    pub audit_keep: Option<std::time::Duration>,
    /// The device bus endpoint, in place of the profile's (`zenoh` drivers).
    pub bus: Option<String>,
    /// Starts the loop on the profile's drivers (the binary passes
    /// `feedtrack_bus::spawn_loop`, so this crate does not link the bus).
    pub spawn_loop: LoopSpawner,
}

/// Starts the real-time loop on `profile`'s drivers, with the simulator's options and
/// the device bus endpoint in place of the profile's.
pub type LoopSpawner =
    fn(&Profile, LoopConfig, SimOptions, Option<&str>) -> anyhow::Result<RtHandle>;

/// The nominal cabin pose at the start of the paper's track: a park from which its
/// observation starts without an approach.
pub fn paper_start_park(profile: &Profile) -> anyhow::Result<feedtrack_control::Pose> {
    let config = profile.controller_config()?;
    let home = feedtrack_control::stewart::Stewart::new(&config.stewart).home;
    let track = feedtrack_sim::HourAngleObservation {
        declination_deg: 30.0,
        hour_angle_start_deg: -8.0,
        hour_angle_end_deg: 8.0,
        feed_speed_mm_s: Some(5.0),
    }
    .track(profile.site())?;
    Ok(track.nominal_cabin_pose_at(0.0, &home))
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
        request_timeout,
        auth: auth_enabled,
        ref allowed_hosts,
        tls_proxy,
        lease_timeout,
        unauthenticated_per_s,
        unauthenticated_burst,
        audit_keep,
        ref bus,
        spawn_loop,
    } = options;
    if !auth_enabled && !listen.ip().is_loopback() {
        anyhow::bail!(
            "--auth off is allowed only on a loopback address (127.0.0.1, ::1); {listen} is not: \
             anyone on the network could command the machine"
        );
    }
    // One console per database, taken before opening it: opening closes a run a crash
    // left open as aborted, which would be a live run of another console's.
    let _writer = feedtrack_recorder::WriterLock::acquire(db)?;
    let store = Store::open_with(
        db,
        feedtrack_recorder::StoreOptions {
            max_size_bytes: db_max_bytes,
        },
    )
    .await
    .with_context(|| format!("run database {}", db.display()))?;
    let auth = Arc::new(
        auth::Auth::start(
            store.pool().clone(),
            auth::AuthOptions {
                enabled: auth_enabled,
                lease_timeout,
                unauthenticated_per_s,
                unauthenticated_burst,
                audit_keep,
                request_timeout,
            },
        )
        .await?,
    );
    let first_sign_in = if auth_enabled {
        auth.first_admin.open_if_no_tokens(&auth.tokens).await?
    } else {
        None
    };
    let (recorder, recorder_task) = Recorder::start(store.clone(), RecorderConfig::default());
    let simulated = profile.drivers.any_sim();
    let name = profile.name.clone();
    let park_cabin = match park {
        SimPark::Zenith => None,
        SimPark::PaperStart => Some(paper_start_park(&profile)?),
    };
    let sim_faults = Arc::new(feedtrack_rt::SimFaults::default());
    let rt = Arc::new(spawn_loop(
        &profile,
        LoopConfig::default(),
        SimOptions {
            seed,
            park_cabin,
            faults: sim_faults.clone(),
        },
        bus.as_deref(),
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
        sim_faults,
        request_timeout,
        auth,
        workspace: Arc::default(),
        health_watch: health::new_watch(),
        schedule: Arc::default(),
    };
    let publisher = tokio::spawn(stream::publish_status(state.clone()));
    let health_watch = tokio::spawn(health::watch(state.clone()));
    let schedule_runner = tokio::spawn(schedule::runner::run(state.clone()));
    let state_for_shutdown = state.clone();
    let state_for_shutdown_auth = state.auth.clone();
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
    sign_in_notice(local, auth_enabled, tls_proxy, first_sign_in.as_deref(), db);
    let dashboard = web::Dashboard::new(web_dir);
    if !dashboard.is_built() {
        tracing::warn!(
            dir = %web_dir.display(),
            "the dashboard is not built (`make web`); / says so, the API works"
        );
    }
    // Outermost, over the dashboard too: a foreign `Host` is refused before the guard.
    let allowed = Arc::new(host::AllowedHosts::new(listen, allowed_hosts));
    let router = app(state)
        .merge(dashboard.router())
        .layer(axum::middleware::from_fn_with_state(
            allowed,
            host::allowed_hosts_only,
        ));
    // The graceful shutdown waits for every connection: the stream's clients are told
    // to go at once, or an open dashboard would hold the console up until it is killed.
    let streams = state_for_shutdown.stream.clone();
    let shutdown = async move {
        shutdown.await;
        streams.close_all();
    };
    axum::serve(listener, router)
        .with_graceful_shutdown(shutdown)
        .await
        .context("the HTTP server stopped")?;
    // No entry begins once the shutdown has begun; one being begun finishes its start.
    state_for_shutdown.schedule.stop();
    if tokio::time::timeout(std::time::Duration::from_secs(10), schedule_runner)
        .await
        .is_err()
    {
        tracing::error!("the schedule's runner did not end within 10 s");
    }
    publisher.abort();
    health_watch.abort();
    // A controlled stop of the machine, then the loop's thread ends.
    let report = tokio::task::spawn_blocking(move || rt.shutdown()).await?;
    drop(pump);
    // The last partial chunks reach the database before the process ends.
    let AppState { recorder, .. } = state_for_shutdown;
    let _ = recorder.flush().await;
    drop(recorder);
    let _ = recorder_task.await;
    // The audit rows queued last (the shutdown's own requests) before the database closes.
    if !state_for_shutdown_auth
        .audit
        .flush(std::time::Duration::from_secs(5))
        .await
    {
        tracing::error!("audit rows queued at shutdown could not be stored");
    }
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

/// After the address: how to sign in, and what is unsafe about this bind.
fn sign_in_notice(
    local: SocketAddr,
    auth_enabled: bool,
    tls_proxy: bool,
    first_sign_in: Option<&str>,
    db: &std::path::Path,
) {
    if !auth_enabled {
        println!(
            "feedtrack: AUTH OFF: anyone who can reach {local} may command the machine (loopback only)"
        );
    } else if let Some(code) = first_sign_in {
        // A one-time code, not a token (auth::first_admin): once it is used, the log holds
        // nothing that signs anyone in. The fragment never reaches a server either.
        println!(
            "feedtrack: first start: sign in as {} at http://{local}/#sign-in={code} (the link works once)",
            auth::first_admin::NAME
        );
    } else {
        println!(
            "feedtrack: sign in with a token; `feedtrack token add --role operator --name NAME --db {}` makes one",
            db.display()
        );
    }
    if !local.ip().is_loopback() && !tls_proxy {
        eprintln!(
            "\n!!! WARNING: feedtrack listens on {local}, beyond this computer, WITHOUT TLS.\n\
             !!! Tokens and commands cross the network in clear text. Put a TLS-terminating\n\
             !!! reverse proxy in front (README: \"Behind a TLS proxy\") and pass --tls-proxy.\n"
        );
    }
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
