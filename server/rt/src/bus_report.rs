//! What the console shows of the device bus (`GET /bus`): plain copies of the counters
//! and latencies the bus crate keeps, so the service reports the bus without linking it.

use hdrhistogram::Histogram;

/// Reads the device bus's counters for the API; the bus's statistics implement it.
pub trait BusMonitor: Send + Sync {
    /// A plain copy at loop time `now_s`.
    fn report(&self, now_s: f64) -> BusReport;
}

/// One role's link, for the API.
#[derive(Debug, Clone, serde::Serialize, utoipa::ToSchema)]
pub struct RoleReport {
    /// `tracker`, `actuators` or `winches`.
    pub role: &'static str,
    /// Since the role was last heard, ms (`null`: never).
    pub silent_ms: Option<f64>,
    /// Messages heard.
    pub received: u64,
    /// Messages that did not decode (another wire version, corrupt).
    pub malformed: u64,
    /// Messages dropped because the loop's queue was full.
    pub queue_full: u64,
    /// Messages refused as stale, reordered or replayed.
    pub refused: u64,
    /// Messages of a restarted node refused while a track ran.
    pub restart_refused: u64,
    /// Messages refused for a sequence number further ahead than the node could have
    /// counted (forged or corrupt).
    pub jump_refused: u64,
    /// Sequence numbers never seen.
    pub lost: u64,
    /// Restarts of the node taken back.
    pub restarts: u64,
    /// The newest message taken from the node: when its sender started (its
    /// incarnation, Unix ns; a restart changes it) …
    pub incarnation: Option<u64>,
    /// … and its sequence number.
    pub last_seq: Option<u64>,
    /// The node's clock minus the console's, µs, as the pings estimate it.
    pub clock_offset_us: Option<f64>,
    /// Round trip of the ping the estimate comes from, µs.
    pub rtt_us: Option<f64>,
    /// Ping exchanges so far.
    pub ping_exchanges: u64,
}

/// A latency distribution, µs.
#[derive(Debug, Clone, Copy, serde::Serialize, utoipa::ToSchema)]
pub struct LatencyReport {
    /// Samples.
    pub count: u64,
    /// Median, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// Largest, µs.
    pub max_us: f64,
}

impl LatencyReport {
    /// The summary of a histogram of ns.
    pub fn of(h: &Histogram<u64>) -> Self {
        let us = |ns: u64| ns as f64 * 1e-3;
        LatencyReport {
            count: h.len(),
            p50_us: us(h.value_at_quantile(0.5)),
            p99_us: us(h.value_at_quantile(0.99)),
            max_us: us(h.max()),
        }
    }
}

/// The device bus as `/status` shows it.
#[derive(Debug, Clone, serde::Serialize, utoipa::ToSchema)]
pub struct BusReport {
    /// The endpoint the console listens on.
    pub endpoint: String,
    /// The key prefix.
    pub key_prefix: String,
    /// `estimate` or `synchronized`.
    pub clock: &'static str,
    /// A role silent this long is a lost link, ms.
    pub link_timeout_ms: f64,
    /// Whether the bus is mutual TLS with access control (`[network.tls]`).
    pub tls: bool,
    /// Messages from the nodes the access control refused: a node publishing what its
    /// certificate does not grant, or subscribing to what it is not sent (`null`:
    /// no access control, a plain bus).
    pub acl_refused: Option<u64>,
    /// Connections refused in the handshake: a certificate the machine's authority did
    /// not sign, none, or one for another name (`null`: a plain bus).
    pub handshakes_failed: Option<u64>,
    /// Per role.
    pub roles: Vec<RoleReport>,
    /// Commands dropped because the outbox was full.
    pub outbox_dropped: u64,
    /// Tracker sample → controller use (measured → the tick that took it).
    pub tracker_age_at_use: LatencyReport,
    /// Tracker messages sent → heard.
    pub tracker_transport: LatencyReport,
    /// Between two tracker messages heard (the tracker samples at 330 Hz: 3 ms).
    pub tracker_gaps: LatencyReport,
}
