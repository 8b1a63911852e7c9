//! The task that runs the schedule: twice a second (and at once after an edit) it looks
//! at the next queued entry and the machine, and does what [`super::plan::step`] says —
//! begins the entry through the same start as `POST /observations`, skips it with the
//! reason, or pauses the schedule on an E-stop or a fault. It never touches the loop but
//! through that start and the status any client reads.

use std::time::Duration;

use feedtrack_rt::{ModeKind, StartRequest, Status};
use feedtrack_sky::UtcInstant;

use super::plan::{self, Machine, Next, Step};
use super::{ObservingMode, table};
use crate::AppState;
use crate::control_api;
use crate::events::EventBody;

/// How often the runner looks when nothing wakes it.
const PERIOD: Duration = Duration::from_millis(500);

/// How far ahead of a source entry's start the runner works out its lead (preflighting
/// its track), ms: longer than any approach.
const LOOKAHEAD_MS: i64 = 15 * 60_000;

/// Steps taken in one pass at most (skipping a backlog of missed entries).
const MAX_STEPS: usize = 1_000;

/// Whether the machine is halted: E-stopped or faulted.
pub enum Halt {
    Yes(String),
    No,
}

/// Whether `status` is a halt, and which.
pub fn halt_of(status: &Status) -> Halt {
    match status.mode {
        ModeKind::EStopped => Halt::Yes("E-stop".into()),
        ModeKind::Fault => Halt::Yes(match status.fault {
            Some(f) => format!("fault: {f}"),
            None => "fault".into(),
        }),
        ModeKind::Idle | ModeKind::Tracking | ModeKind::Stopping => Halt::No,
    }
}

fn machine_of(status: &Status) -> Machine {
    match (halt_of(status), status.mode) {
        (Halt::Yes(why), _) => Machine::Halted { why },
        (Halt::No, ModeKind::Idle) => Machine::Free,
        (Halt::No, _) => Machine::Busy {
            run_id: status.run_id,
        },
    }
}

/// The next entry's start request, preflighted, kept to tell its lead from where the
/// machine is at each look (the entry's id and last change say which it is).
#[derive(Default)]
struct Lead {
    of: Option<(i64, i64)>,
    request: Option<StartRequest>,
}

/// Runs the schedule until [`super::Schedule::stop`].
pub async fn run(state: AppState) {
    let mut lead = Lead::default();
    let stopping = || {
        state
            .schedule
            .stopping
            .load(std::sync::atomic::Ordering::SeqCst)
    };
    while !stopping() {
        if let Err(e) = pass(&state, &mut lead).await {
            tracing::error!("the schedule: {e:#}");
        }
        tokio::select! {
            () = tokio::time::sleep(PERIOD) => {}
            () = state.schedule.wake.notified() => {}
        }
    }
}

fn now_ms() -> anyhow::Result<i64> {
    Ok((UtcInstant::now()?.to_unix_s()? * 1e3).round() as i64)
}

/// One look: steps until nothing is due now.
async fn pass(state: &AppState, lead: &mut Lead) -> anyhow::Result<()> {
    let _held = state.schedule.changes.lock().await;
    if state
        .schedule
        .stopping
        .load(std::sync::atomic::Ordering::SeqCst)
    {
        return Ok(());
    }
    let pool = state.store.pool();
    for _ in 0..MAX_STEPS {
        let pause = table::pause(pool).await?;
        let status = state.rt.status();
        let machine = machine_of(&status);
        let row = table::next_queued(pool).await?;
        let now = now_ms()?;
        let next = match &row {
            None => None,
            Some(row) => match next_of(state, row, lead, &machine, now).await {
                Ok(next) => Some(next),
                Err(reason) => {
                    skip(state, row.id, &reason).await?;
                    continue;
                }
            },
        };
        match plan::step(now, next.as_ref(), &machine, pause.reason.as_deref()) {
            Step::Wait => return Ok(()),
            Step::Pause(reason) => {
                table::set_pause(pool, Some(&reason)).await?;
                tracing::warn!(reason, "schedule paused");
                state
                    .stream
                    .send_event(EventBody::SchedulePaused { reason });
            }
            Step::Skip(reason) => {
                let row = row.expect("a skip is of an entry");
                skip(state, row.id, &reason).await?;
            }
            Step::Begin => {
                let row = row.expect("a begin is of an entry");
                begin(state, &row).await?;
                // The machine is busy now; the next look sees it so.
                return Ok(());
            }
        }
    }
    Ok(())
}

/// The rules' view of entry `row`, or why it cannot be observed at all.
async fn next_of(
    state: &AppState,
    row: &table::EntryRow,
    lead: &mut Lead,
    machine: &Machine,
    now: i64,
) -> Result<Next, String> {
    let observation: serde_json::Value =
        serde_json::from_str(&row.observation).map_err(|e| format!("its observation: {e}"))?;
    let req = super::request_of(&row.start_utc, &observation).map_err(|e| e.message())?;
    let clocked = req.mode != ObservingMode::HourAngle;
    let key = (row.id, row.updated_at_ms);
    // Preflighted once, when it comes near and the machine is free to say its lead.
    if clocked
        && lead.of != Some(key)
        && *machine == Machine::Free
        && row.start_ms - now < LOOKAHEAD_MS
    {
        let (_, request) = control_api::preflight(state, &req)
            .await
            .map_err(|e| format!("it can no longer be observed: {}", e.message()))?;
        *lead = Lead {
            of: Some(key),
            request: Some(request),
        };
    }
    let lead_ms = match (&lead.of, &lead.request) {
        (Some(of), Some(request)) if *of == key => (state.rt.lead_s(request) * 1e3).ceil() as i64,
        _ => 0,
    };
    Ok(Next {
        id: row.id,
        start_ms: row.start_ms,
        clocked,
        lead_ms,
    })
}

async fn skip(state: &AppState, id: i64, reason: &str) -> anyhow::Result<()> {
    table::mark_skipped(state.store.pool(), id, reason).await?;
    tracing::warn!(entry_id = id, reason, "schedule entry skipped");
    state.stream.send_event(EventBody::ScheduleSkipped {
        entry_id: id,
        reason: reason.to_string(),
    });
    Ok(())
}

/// Starts entry `row`'s observation, or skips it with the start's refusal.
async fn begin(state: &AppState, row: &table::EntryRow) -> anyhow::Result<()> {
    let observation: serde_json::Value = serde_json::from_str(&row.observation)?;
    let started = match super::request_of(&row.start_utc, &observation) {
        Ok(mut req) => {
            req.label
                .get_or_insert_with(|| format!("schedule entry {}", row.id));
            control_api::start(state, &req).await
        }
        Err(e) => Err(e),
    };
    let run_id = match started {
        Ok(run_id) => run_id,
        Err(e) => {
            return skip(
                state,
                row.id,
                &format!("its start was refused: {}", e.message()),
            )
            .await;
        }
    };
    table::mark_started(state.store.pool(), row.id, run_id).await?;
    tracing::info!(entry_id = row.id, run_id, "schedule entry started");
    let body = EventBody::ScheduleStarted {
        entry_id: row.id,
        run_id,
    };
    if let Err(e) = state
        .recorder
        .append_event(run_id as i64, body.stored(None))
        .await
    {
        tracing::warn!(
            run_id,
            "the schedule's start was not logged in the run: {e}"
        );
    }
    state.stream.send_event(body);
    Ok(())
}
