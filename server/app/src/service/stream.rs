//! `GET /api/v1/stream` (WebSocket): typed JSON messages — `status` snapshots at a fixed
//! rate decimated from the loop, and `event`s as they happen. Every client reads from a
//! broadcast channel: one that falls behind skips what it missed and goes on; it never
//! slows the others or the loop.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use serde_json::json;
use tokio::sync::broadcast;

use super::AppState;
use crate::rt::commands::{Event, RunOutcome};
use feedtrack_control::telemetry::{COLUMNS, TelemetrySample};

/// Messages a client may fall behind by before it skips.
const CLIENT_BACKLOG: usize = 256;

/// The channel every stream client subscribes to.
pub type StreamSender = broadcast::Sender<Arc<str>>;

/// A new stream channel.
pub fn channel() -> StreamSender {
    broadcast::channel(CLIENT_BACKLOG).0
}

/// The JSON of one event.
pub fn event_message(e: &Event) -> String {
    let body = match e {
        Event::ModeChanged { tick, from, to } => {
            json!({"kind": "mode_changed", "tick": tick, "from": from.name(), "to": to.name()})
        }
        Event::Faulted { tick, reason } => {
            json!({"kind": "faulted", "tick": tick, "reason": reason.to_string()})
        }
        Event::AlarmsRaised { tick, bits } => {
            json!({"kind": "alarms_raised", "tick": tick, "bits": bits})
        }
        Event::AlarmsCleared { tick, bits } => {
            json!({"kind": "alarms_cleared", "tick": tick, "bits": bits})
        }
        Event::Command { tick, reply } => json!({
            "kind": "command", "tick": tick, "command": reply.kind.name(),
            "result": match reply.result { Ok(()) => "accepted".to_string(), Err(r) => r.to_string() },
        }),
        Event::GainsChanged {
            tick,
            gains,
            run_id,
        } => json!({
            "kind": "gains_changed", "tick": tick, "run_id": run_id,
            "gains": super::gains_api::gains_json(gains),
        }),
        Event::RunStarted { tick, run_id } => {
            json!({"kind": "run_started", "tick": tick, "run_id": run_id})
        }
        Event::RunEnded {
            tick,
            run_id,
            outcome,
        } => {
            // The outcome's name as the runs list has it (an E-stop's own kept apart).
            let (name, reason) = match outcome {
                RunOutcome::Completed => ("completed", None),
                RunOutcome::Stopped => ("stopped", None),
                RunOutcome::EStopped => ("estopped", None),
                RunOutcome::Faulted(r) => ("faulted", Some(r.to_string())),
            };
            json!({
                "kind": "run_ended", "tick": tick, "run_id": run_id, "outcome": name, "reason": reason,
            })
        }
    };
    json!({"type": "event", "event": body}).to_string()
}

/// The latest telemetry sample as an object keyed by the columns of DESIGN.md §6, in
/// their units; an unknown value is `null`.
fn telemetry_object(sample: &TelemetrySample) -> serde_json::Value {
    let values = sample.values();
    let map: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .zip(values)
        .map(|(name, v)| {
            let v = serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into);
            ((*name).to_string(), v)
        })
        .collect();
    serde_json::Value::Object(map)
}

/// Publishes a status snapshot at the service's stream rate while anyone listens: the
/// `GET /status` body plus `telemetry`, the loop's latest sample (`null` before the first).
pub async fn publish_status(state: AppState) {
    let mut interval = tokio::time::interval(Duration::from_secs_f64(1.0 / state.stream_rate_hz));
    interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        interval.tick().await;
        if state.stream.receiver_count() == 0 {
            continue;
        }
        // One read of the loop's status for both halves of the snapshot.
        let status = state.rt.status();
        let body = super::control_api::status_body_of(&state, &status);
        let telemetry = status.sample.as_ref().map(telemetry_object);
        let message = json!({"type": "status", "status": body, "telemetry": telemetry}).to_string();
        let _ = state.stream.send(message.into());
    }
}

/// Upgrades to a WebSocket and streams.
pub async fn stream(ws: WebSocketUpgrade, State(state): State<AppState>) -> Response {
    ws.on_upgrade(move |socket| client(socket, state))
}

async fn client(socket: WebSocket, state: AppState) {
    let mut messages = state.stream.subscribe();
    let (mut tx, mut rx) = socket.split();
    let send = async {
        loop {
            match messages.recv().await {
                Ok(m) => {
                    if tx.send(Message::Text(m.as_ref().into())).await.is_err() {
                        break;
                    }
                }
                // Too slow: skip what was missed, keep the newest.
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => break,
            }
        }
    };
    // Clients send nothing the service acts on; reading keeps pings answered and
    // notices a close.
    let receive = async {
        while let Some(Ok(m)) = rx.next().await {
            if matches!(m, Message::Close(_)) {
                break;
            }
        }
    };
    tokio::select! {
        () = send => {},
        () = receive => {},
    }
}
