//! `GET /api/v1/stream` (WebSocket): typed JSON messages — `status` snapshots at a fixed
//! rate decimated from the loop, and `event`s as they happen.
//!
//! The two travel apart. Snapshots are latest-only (a `watch` channel): a client that
//! falls behind gets the newest one and has lost nothing, since each carries the whole
//! state, the alarm list included. Events are never dropped on the way: each carries a
//! sequence number and goes into every client's own bounded queue; a client whose
//! queue overflows is sent what its queue holds and then a close frame
//! ([`OVERFLOW_CLOSE_CODE`]), so it reconnects and resyncs from the snapshot instead of
//! missing an event without knowing. The first message of a connection is `hello` with
//! the sequence number its first event will carry.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::extract::State;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use serde::Serialize;
use tokio::sync::{mpsc, watch};
use utoipa::ToSchema;

use super::AppState;
use super::alarm_list::AlarmView;
use super::control_api::StatusBody;
use super::events::EventBody;
use feedtrack_control::telemetry::{COLUMNS, TelemetrySample};

/// Events a client may fall behind by before it is disconnected: events come a few a
/// second, in bursts of tens on mode changes; a client this far behind has stalled.
pub const CLIENT_EVENT_QUEUE: usize = 256;

/// The WebSocket close code of a client whose event queue overflowed (a private-use
/// code: 4000–4999).
pub const OVERFLOW_CLOSE_CODE: u16 = 4000;

/// The WebSocket close code of a client whose token was revoked.
pub const REVOKED_CLOSE_CODE: u16 = 4001;

struct ClientQueue {
    tx: mpsc::Sender<Arc<str>>,
    overflowed: Arc<AtomicBool>,
}

#[derive(Default)]
struct Clients {
    /// The sequence number the next event gets.
    next_seq: u64,
    queues: Vec<ClientQueue>,
}

struct Hub {
    status: watch::Sender<Option<Arc<str>>>,
    /// Set when the service shuts down: every client is closed, so the server's
    /// graceful shutdown has no connection left to wait for.
    closing: watch::Sender<bool>,
    clients: Mutex<Clients>,
    events_sent: AtomicU64,
    clients_overflowed: AtomicU64,
}

/// What every stream client receives: the latest snapshot and every event.
#[derive(Clone)]
pub struct StreamSender {
    hub: Arc<Hub>,
}

/// A new stream hub.
pub fn channel() -> StreamSender {
    StreamSender {
        hub: Arc::new(Hub {
            status: watch::channel(None).0,
            closing: watch::channel(false).0,
            clients: Mutex::new(Clients {
                next_seq: 1,
                queues: Vec::new(),
            }),
            events_sent: AtomicU64::new(0),
            clients_overflowed: AtomicU64::new(0),
        }),
    }
}

/// One client's ends.
struct Subscription {
    first_seq: u64,
    events: mpsc::Receiver<Arc<str>>,
    overflowed: Arc<AtomicBool>,
    status: watch::Receiver<Option<Arc<str>>>,
}

impl StreamSender {
    /// Closes every client's stream (close code 1001, going away) and any opened from
    /// now on: the service is shutting down.
    pub fn close_all(&self) {
        self.hub.closing.send_replace(true);
    }

    fn clients(&self) -> std::sync::MutexGuard<'_, Clients> {
        self.hub.clients.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Sends one event (the `event` object) to every client with the next sequence
    /// number; a client whose queue is full is cut off and counted.
    pub fn send_event(&self, event: EventBody) {
        let mut c = self.clients();
        let seq = c.next_seq;
        c.next_seq += 1;
        let message: Arc<str> = StreamMessage::Event { seq, event }.text().into();
        let overflowed = &self.hub.clients_overflowed;
        c.queues.retain(|q| match q.tx.try_send(message.clone()) {
            Ok(()) => true,
            Err(mpsc::error::TrySendError::Full(_)) => {
                q.overflowed.store(true, Ordering::Relaxed);
                overflowed.fetch_add(1, Ordering::Relaxed);
                false
            }
            Err(mpsc::error::TrySendError::Closed(_)) => false,
        });
        self.hub.events_sent.fetch_add(1, Ordering::Relaxed);
    }

    /// The sequence number of the last event sent (0: none yet).
    pub fn last_seq(&self) -> u64 {
        self.clients().next_seq - 1
    }

    /// Replaces the snapshot every client gets next.
    pub fn publish_status(&self, message: String) {
        self.hub.status.send_replace(Some(message.into()));
    }

    /// Clients connected now.
    pub fn client_count(&self) -> usize {
        self.clients().queues.len()
    }

    /// Events sent since the start.
    pub fn events_sent(&self) -> u64 {
        self.hub.events_sent.load(Ordering::Relaxed)
    }

    /// Clients cut off because their event queue overflowed.
    pub fn clients_overflowed(&self) -> u64 {
        self.hub.clients_overflowed.load(Ordering::Relaxed)
    }

    fn subscribe(&self) -> Subscription {
        let (tx, events) = mpsc::channel(CLIENT_EVENT_QUEUE);
        let overflowed = Arc::new(AtomicBool::new(false));
        let mut c = self.clients();
        c.queues.push(ClientQueue {
            tx,
            overflowed: overflowed.clone(),
        });
        let mut status = self.hub.status.subscribe();
        // A new client gets the snapshot in hand at once.
        status.mark_changed();
        Subscription {
            first_seq: c.next_seq,
            events,
            overflowed,
            status,
        }
    }
}

/// A message of `GET /api/v1/stream`, tagged by its `type`.
#[derive(Debug, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
#[allow(
    clippy::large_enum_variant,
    reason = "each message is built, serialised and dropped at once"
)]
pub enum StreamMessage {
    /// The first message of a connection.
    Hello {
        /// The sequence number the connection's first event will carry.
        next_seq: u64,
    },
    /// An event. Events are never dropped: a client too far behind is closed with
    /// code 4000, to reconnect and resync from the next snapshot.
    Event {
        /// One more than the previous event's.
        seq: u64,
        event: EventBody,
    },
    /// A snapshot, latest-only, at the service's stream rate.
    Status {
        /// The last event sent before it.
        event_seq: u64,
        status: StatusBody,
        /// The whole alarm list.
        alarms: Vec<AlarmView>,
        /// The loop's latest sample keyed by the telemetry columns (`docs/TELEMETRY.md`),
        /// in their units (`utc` ISO 8601 text), an unknown value `null`; `null` before
        /// the first sample.
        #[schema(value_type = Option<std::collections::HashMap<String, TelemetryValue>>, required = true)]
        telemetry: Option<serde_json::Value>,
    },
}

impl StreamMessage {
    fn text(&self) -> String {
        serde_json::to_string(self).expect("a stream message serialises")
    }
}

/// One value of a telemetry snapshot: a number in its column's unit, or for `utc` the
/// instant as the CSV writes it (ISO 8601, `Z`); `null` when unknown.
struct TelemetryValue;

impl utoipa::PartialSchema for TelemetryValue {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, SchemaType, Type};
        ObjectBuilder::new()
            .schema_type(SchemaType::from_iter([Type::Number, Type::String, Type::Null]))
            .description(Some(
                "a number in the column's unit; for `utc` ISO 8601 text (`…Z`); `null` when unknown",
            ))
            .into()
    }
}

impl ToSchema for TelemetryValue {}

/// The latest telemetry sample as an object keyed by the columns of `docs/TELEMETRY.md`, in
/// their units, `utc` as ISO 8601 text; an unknown value is `null`.
fn telemetry_object(sample: &TelemetrySample) -> serde_json::Value {
    let values = sample.values();
    let map: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .zip(values)
        .enumerate()
        .map(|(c, (name, v))| {
            let v = if !v.is_finite() {
                serde_json::Value::Null
            } else if c == feedtrack_sim::csv::UTC_COLUMN {
                let mut text = Vec::with_capacity(27);
                feedtrack_sim::csv::write_utc(v, &mut text);
                String::from_utf8(text)
                    .expect("an ISO instant is ASCII")
                    .into()
            } else {
                serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into)
            };
            ((*name).to_string(), v)
        })
        .collect();
    serde_json::Value::Object(map)
}

/// Publishes a status snapshot at the service's stream rate while anyone listens: the
/// `GET /status` body plus `telemetry`, the loop's latest sample (`null` before the
/// first), `alarms`, the whole alarm list, and `event_seq`, the last event sent before it.
pub async fn publish_status(state: AppState) {
    let mut interval = tokio::time::interval(Duration::from_secs_f64(1.0 / state.stream_rate_hz));
    interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        interval.tick().await;
        if state.stream.client_count() == 0 {
            continue;
        }
        let event_seq = state.stream.last_seq();
        // One read of the loop's status for both halves of the snapshot.
        let status = state.rt.status();
        let body = super::control_api::status_body_of(&state, &status);
        let telemetry = status.sample.as_ref().map(telemetry_object);
        let alarms = state.pumped.alarms().listed();
        let message = StreamMessage::Status {
            event_seq,
            status: body,
            alarms,
            telemetry,
        }
        .text();
        state.stream.publish_status(message);
    }
}

/// The largest message a stream client may send.
const MAX_CLIENT_MESSAGE_BYTES: usize = 4096;

/// Upgrades to a WebSocket and streams.
pub async fn stream(
    ws: WebSocketUpgrade,
    State(state): State<AppState>,
    principal: Option<axum::Extension<super::auth::Principal>>,
) -> Response {
    // Subscribed before the upgrade: a revoke from now on is seen.
    let revocations = state.auth.tokens.revocations();
    let token_name = principal
        .filter(|_| state.auth.enabled)
        .map(|axum::Extension(p)| p.name);
    // Clients send nothing but control frames: a small limit keeps a large message from
    // being buffered at all.
    ws.max_message_size(MAX_CLIENT_MESSAGE_BYTES)
        .max_frame_size(MAX_CLIENT_MESSAGE_BYTES)
        .on_upgrade(move |socket| client(socket, state, token_name, revocations))
}

/// Resolves when the token `name` is revoked (never for `None`: auth off).
async fn revoked(
    state: &AppState,
    name: Option<String>,
    mut revocations: tokio::sync::broadcast::Receiver<String>,
) -> CloseFrame {
    let Some(name) = name else {
        return std::future::pending().await;
    };
    let frame = || CloseFrame {
        code: REVOKED_CLOSE_CODE,
        reason: "the token was revoked: sign in again".into(),
    };
    // Revoked between the guard's check and the subscription.
    if !state.auth.tokens.is_live(&name) {
        return frame();
    }
    loop {
        match revocations.recv().await {
            Ok(n) if n == name => return frame(),
            Ok(_) => {}
            Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {
                if !state.auth.tokens.is_live(&name) {
                    return frame();
                }
            }
            Err(tokio::sync::broadcast::error::RecvError::Closed) => {
                return std::future::pending().await;
            }
        }
    }
}

async fn client(
    socket: WebSocket,
    state: AppState,
    token_name: Option<String>,
    revocations: tokio::sync::broadcast::Receiver<String>,
) {
    let Subscription {
        first_seq,
        mut events,
        overflowed,
        mut status,
    } = state.stream.subscribe();
    let (mut tx, mut rx) = socket.split();
    let send = async {
        let hello = StreamMessage::Hello {
            next_seq: first_seq,
        }
        .text();
        if tx.send(Message::Text(hello.into())).await.is_err() {
            return;
        }
        loop {
            // Events first: a snapshot can wait, it is replaced by the next anyway.
            let message = tokio::select! {
                biased;
                e = events.recv() => match e {
                    Some(m) => m,
                    None => {
                        if overflowed.load(Ordering::Relaxed) {
                            let frame = CloseFrame {
                                code: OVERFLOW_CLOSE_CODE,
                                reason: "event queue overflowed: reconnect and resync from the snapshot".into(),
                            };
                            let _ = tx.send(Message::Close(Some(frame))).await;
                        }
                        return;
                    }
                },
                changed = status.changed() => {
                    if changed.is_err() {
                        return;
                    }
                    let Some(m) = status.borrow_and_update().clone() else { continue };
                    m
                }
            };
            if tx
                .send(Message::Text(message.as_ref().into()))
                .await
                .is_err()
            {
                return;
            }
        }
    };
    // Clients send nothing the service acts on; reading keeps pings answered and
    // notices a close. A data message is a client that misunderstands the stream: it is
    // told so and closed (a message over the size limit ends the connection at once).
    let receive = async {
        while let Some(Ok(m)) = rx.next().await {
            match m {
                Message::Close(_) => return None,
                Message::Text(_) | Message::Binary(_) => {
                    return Some(CloseFrame {
                        code: axum::extract::ws::close_code::POLICY,
                        reason: "this stream takes no messages: it only sends".into(),
                    });
                }
                Message::Ping(_) | Message::Pong(_) => {}
            }
        }
        None
    };
    let mut closing = state.stream.hub.closing.subscribe();
    let shutting_down = async {
        // Already set, or set later; an error is a hub gone, which is a shutdown too.
        let _ = closing.wait_for(|c| *c).await;
        CloseFrame {
            code: axum::extract::ws::close_code::AWAY,
            reason: "the console is shutting down".into(),
        }
    };
    let refusal = tokio::select! {
        () = send => None,
        r = receive => r,
        f = revoked(&state, token_name, revocations) => Some(f),
        f = shutting_down => Some(f),
    };
    if let Some(frame) = refusal {
        let _ = tx.send(Message::Close(Some(frame))).await;
    }
}
