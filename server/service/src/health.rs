//! `GET /api/v1/health`: is the service up, on what, and are the parts an observation
//! needs working: the real-time loop ticking, the recorder storing what it is given, and,
//! when the devices are on a bus, each device role heard within the link timeout. A
//! load balancer or the Docker health check reads the status code: 200 when they are,
//! 503 with the reasons when not. A latched machine fault is not one of them: the
//! service is then doing its job (the alarm list and `GET /status` say why it stopped).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Serialize;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;

/// How long the loop may go without a tick before it counts as stalled: a thousand
/// periods at 1 kHz, beyond the host-made stalls of a few tens of ms a virtual machine
/// shows, short of a Docker health check's interval.
const LOOP_STALL: Duration = Duration::from_secs(1);

/// How long a run may go with nothing stored before the recorder counts as not
/// writing: chunks are of one second, written as they fill.
const RECORDER_STALL: Duration = Duration::from_secs(10);

/// How often [`watch`] looks.
const WATCH_PERIOD: Duration = Duration::from_millis(100);

/// When the loop's tick count and the recorder's stored ticks last moved, in ms since the
/// service started, as [`watch`] saw them; a new run counts as a move of the recorder's,
/// so its first second is not a stall.
#[derive(Debug, Default)]
pub struct Watch {
    ticks: AtomicU64,
    ticks_moved_ms: AtomicU64,
    written: AtomicU64,
    written_moved_ms: AtomicU64,
    run: AtomicU64,
}

/// Notes, every [`WATCH_PERIOD`], when the loop ticked and the recorder stored; runs
/// until aborted.
pub(super) async fn watch(state: AppState) {
    let mut interval = tokio::time::interval(WATCH_PERIOD);
    loop {
        interval.tick().await;
        let now_ms = state.started.elapsed().as_millis() as u64;
        let w = &state.health_watch;
        let c = state.rt.counters();
        if w.ticks.swap(c.ticks, Ordering::Relaxed) != c.ticks {
            w.ticks_moved_ms.store(now_ms, Ordering::Relaxed);
        }
        let written = state.recorder.stats().ticks_written;
        let run = c.run_id.unwrap_or(u64::MAX);
        let new_run = w.run.swap(run, Ordering::Relaxed) != run;
        if w.written.swap(written, Ordering::Relaxed) != written || new_run {
            w.written_moved_ms.store(now_ms, Ordering::Relaxed);
        }
    }
}

/// The real-time loop, as `/health` judges it.
#[derive(Debug, Serialize, ToSchema)]
pub struct LoopCheck {
    /// Whether its thread runs and it ticked within the last second.
    pub ticking: bool,
    /// Ticks so far.
    pub ticks: u64,
    /// Seconds since its tick count last moved (to the watcher's 0.1 s).
    pub since_tick_s: f64,
    /// Its mode (idle, tracking, stopping, fault, estopped): a fault is the machine's,
    /// not the service's, and leaves the status ok.
    pub mode: &'static str,
}

/// The recorder, as `/health` judges it.
#[derive(Debug, Serialize, ToSchema)]
pub struct RecorderCheck {
    /// Whether it stores what it is given: no write failure or lost sample alarm
    /// active, and during a run something stored within the last 10 s.
    pub writing: bool,
    /// Ticks stored since the service started.
    pub ticks_written: u64,
    /// Seconds since it last stored a chunk, or since the run began (to the watcher's
    /// 0.1 s).
    pub since_write_s: f64,
    /// The latest write error, if any.
    pub last_error: Option<String>,
}

/// One device role's link, as `/health` judges it: the loop's link watchdog's rule.
#[derive(Debug, Serialize, ToSchema)]
pub struct LinkCheck {
    /// `tracker`, `actuators` or `winches`.
    pub role: &'static str,
    /// Whether the role was heard within the link timeout.
    pub up: bool,
    /// Since the role was last heard, ms (`null`: never heard).
    pub silent_ms: Option<f64>,
}

/// The device bus, as `/health` judges it.
#[derive(Debug, Serialize, ToSchema)]
pub struct BusCheck {
    /// Whether the devices are on a bus. With the built-in simulator they are not:
    /// `links` is empty and the bus never makes the service unhealthy.
    pub on_bus: bool,
    /// A role silent longer than this is a lost link, ms (`null` without a bus).
    pub link_timeout_ms: Option<f64>,
    /// Each device role's link.
    pub links: Vec<LinkCheck>,
}

impl BusCheck {
    /// The links as `report` gives them, and a sentence for each lost one.
    fn of(report: Option<&feedtrack_rt::bus_report::BusReport>) -> (Self, Vec<String>) {
        let Some(report) = report else {
            let none = BusCheck {
                on_bus: false,
                link_timeout_ms: None,
                links: Vec::new(),
            };
            return (none, Vec::new());
        };
        let timeout_ms = report.link_timeout_ms;
        let mut problems = Vec::new();
        let links = report
            .roles
            .iter()
            .map(|r| {
                // As the loop's watchdog: never heard, or silent past the timeout.
                let up = r.silent_ms.is_some_and(|ms| ms <= timeout_ms);
                if !up {
                    problems.push(match r.silent_ms {
                        Some(ms) => format!(
                            "the {} link is lost: silent for {:.1} s (timeout {:.1} s)",
                            r.role,
                            ms / 1e3,
                            timeout_ms / 1e3
                        ),
                        None => format!("the {} link is lost: never heard", r.role),
                    });
                }
                LinkCheck {
                    role: r.role,
                    up,
                    silent_ms: r.silent_ms,
                }
            })
            .collect();
        let check = BusCheck {
            on_bus: true,
            link_timeout_ms: Some(timeout_ms),
            links,
        };
        (check, problems)
    }
}

/// The service's health.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// "ok" (200), or "unhealthy" (503) with the reasons in `problems`.
    pub status: &'static str,
    /// What is wrong, one sentence each; empty when ok.
    pub problems: Vec<String>,
    /// The feedtrack version.
    pub version: &'static str,
    /// The loaded profile's name.
    pub profile: String,
    /// Whether any device is simulated.
    pub simulated: bool,
    /// Seconds since the service started.
    pub uptime_s: f64,
    /// The real-time loop.
    #[serde(rename = "loop")]
    #[schema(rename = "loop")]
    pub rt: LoopCheck,
    /// The recorder.
    pub recorder: RecorderCheck,
    /// The device bus's links.
    pub bus: BusCheck,
}

/// Liveness, what the service runs on, and whether the loop, the recorder and the
/// device bus's links work.
#[utoipa::path(get, path = "/health", tag = "service", responses(
    (status = OK, description = "The loop ticks, the recorder stores, and every device role on the bus (if any) is heard", body = Health),
    (status = SERVICE_UNAVAILABLE, description = "The loop is stalled or stopped, the recorder fails or stores nothing during a run, or a device role's link is lost: `problems` says which", body = Health),
))]
async fn health(State(state): State<AppState>) -> (StatusCode, Json<Health>) {
    let now_ms = state.started.elapsed().as_millis() as u64;
    let w = &state.health_watch;
    let since =
        |moved: &AtomicU64| now_ms.saturating_sub(moved.load(Ordering::Relaxed)) as f64 / 1e3;
    let c = state.rt.counters();
    let since_tick_s = since(&w.ticks_moved_ms);
    let mut problems = Vec::new();
    let ticking = c.running && since_tick_s < LOOP_STALL.as_secs_f64();
    if !c.running {
        problems.push("the real-time loop has stopped".to_string());
    } else if !ticking {
        problems.push(format!(
            "the real-time loop has not ticked for {since_tick_s:.1} s"
        ));
    }
    let r = state.recorder.stats();
    let since_write_s = since(&w.written_moved_ms);
    let failing: Vec<&'static str> = state
        .pumped
        .alarms()
        .listed()
        .iter()
        .filter(|a| a.active && matches!(a.id, "recorder_write_failed" | "recorder_dropped"))
        .map(|a| a.id)
        .collect();
    for id in &failing {
        problems.push(format!("the recorder is failing: alarm {id} is active"));
    }
    let stalled = c.run_id.is_some() && since_write_s >= RECORDER_STALL.as_secs_f64();
    if stalled {
        problems.push(format!(
            "the recorder has stored nothing for {since_write_s:.1} s during a run"
        ));
    }
    // The loop's clock, as `GET /bus` reads the roles' silences against it.
    let report = state
        .rt
        .bus()
        .map(|b| b.report(c.ticks as f64 * state.rt.controller_config().period_s));
    let (bus, lost) = BusCheck::of(report.as_ref());
    problems.extend(lost);
    let code = if problems.is_empty() {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    let body = Health {
        status: if problems.is_empty() {
            "ok"
        } else {
            "unhealthy"
        },
        problems,
        version: env!("CARGO_PKG_VERSION"),
        profile: state.profile.name.clone(),
        simulated: state.profile.drivers.any_sim(),
        uptime_s: state.started.elapsed().as_secs_f64(),
        rt: LoopCheck {
            ticking,
            ticks: c.ticks,
            since_tick_s,
            mode: c.mode.name(),
        },
        recorder: RecorderCheck {
            writing: failing.is_empty() && !stalled,
            ticks_written: r.ticks_written,
            since_write_s,
            last_error: r.last_error,
        },
        bus,
    };
    (code, Json(body))
}

pub(super) fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(health))
}

/// A fresh watch for a service starting now: the loop and the recorder counted as
/// having moved at the start, no run.
pub(super) fn new_watch() -> Arc<Watch> {
    let watch = Watch::default();
    watch.run.store(u64::MAX, Ordering::Relaxed);
    Arc::new(watch)
}
