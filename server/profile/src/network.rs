//! `[network]`: the device bus (`net::bus`) for `zenoh` drivers and `feedtrack node`.
//! Required when a driver is `zenoh`; a node reads it from its own profile.

use std::path::{Path, PathBuf};

use feedtrack_control::history::HISTORY_TICKS;

use super::keys::{Checker, Keys, Rule, section};

section! {
    /// `[network]`
    pub struct NetworkSection {
        /// Words joined by `/`, no wildcards.
        pub key_prefix: String => Any,
        pub console_endpoint: String => Any,
        /// Below the leg commands the controller keeps.
        pub link_timeout_ms: f64 => Positive,
        pub ping_interval_ms: f64 => Positive,
        /// `estimate` or `synchronized`.
        pub clock: String => Any,
        pub startup_timeout_s: f64 => Positive,
        /// Absent: true.
        #[serde(default = "yes")]
        pub compensate_leg_lag: bool => Any,
        /// Absent: [`DEFAULT_COMMAND_PLAYOUT_MS`]; below `link_timeout_ms`.
        #[serde(default = "default_playout")]
        pub command_playout_ms: f64 => NonNegative,
        /// Absent: the bus is plain TCP or UDP, neither authenticated nor encrypted.
        #[serde(default)]
        pub tls: Option<NetworkTlsSection> => Any,
    }
}

section! {
    /// `[network.tls]`: this computer's identity on the device bus (mutual TLS). Paths are
    /// PEM files, relative to the profile's folder; `feedtrack cert` makes them. A node's
    /// certificate names the roles it may serve (docs/SAFETY.md, "The device bus").
    pub struct NetworkTlsSection {
        /// The authority that signed every certificate of this machine's bus.
        pub ca_certificate: String => Any,
        /// This computer's certificate.
        pub certificate: String => Any,
        /// Its private key (keep it readable by the service's user only).
        pub private_key: String => Any,
    }
}

fn yes() -> bool {
    true
}

/// A node plays a leg command this long after the earliest such commands arrive, ms.
pub const DEFAULT_COMMAND_PLAYOUT_MS: f64 = 1.0;

fn default_playout() -> f64 {
    DEFAULT_COMMAND_PLAYOUT_MS
}

/// Transports this build's Zenoh has. The authenticated bus is QUIC (TLS 1.3 inside);
/// Zenoh 1.10's `tls/` link reads and writes one TLS stream from two threads at once
/// (its issue 2557), which crashed the console under the bus's two-way traffic here.
const TRANSPORTS: [&str; 3] = ["tcp/", "udp/", "quic/"];

impl NetworkSection {
    /// In SI, for the bus; `endpoint` replaces the profile's (the command line's
    /// `--bus`); the TLS files' relative paths are taken from `folder` (the profile's);
    /// `rate_hz`: the control rate.
    pub fn config(&self, endpoint: Option<&str>, folder: &Path, rate_hz: f64) -> BusConfig {
        BusConfig {
            key_prefix: self.key_prefix.clone(),
            console_endpoint: endpoint.unwrap_or(&self.console_endpoint).to_string(),
            link_timeout_s: self.link_timeout_ms * 1e-3,
            ping_interval_s: self.ping_interval_ms * 1e-3,
            clock: if self.clock == "synchronized" {
                ClockMode::Synchronized
            } else {
                ClockMode::Estimate
            },
            startup_timeout_s: self.startup_timeout_s,
            compensate_leg_lag: self.compensate_leg_lag,
            command_playout_s: self.command_playout_ms * 1e-3,
            // The fastest streams, the leg commands and readings, go once a control
            // tick; the tracker and the pings slower.
            max_stream_rate_hz: 4.0 * rate_hz,
            tls: self.tls.as_ref().map(|t| BusTls {
                ca_certificate: folder.join(&t.ca_certificate),
                certificate: folder.join(&t.certificate),
                private_key: folder.join(&t.private_key),
            }),
        }
    }

    /// `rate_hz`: the control rate, which turns the link timeout into ticks; `folder`:
    /// where the TLS files' relative paths start.
    pub(super) fn check(&self, rate_hz: f64, folder: &Path, p: &mut Checker) {
        let prefix_ok = !self.key_prefix.is_empty()
            && !self.key_prefix.starts_with('/')
            && !self.key_prefix.ends_with('/')
            && !self.key_prefix.contains(['*', '$', '?', '#'])
            && !self.key_prefix.contains("//");
        if !prefix_ok {
            p.push(
                "network.key_prefix",
                format!(
                    "{:?} is not a key prefix: words joined by '/', no wildcards, no leading \
                     or trailing '/'",
                    self.key_prefix
                ),
            );
        }
        if let Err(e) = check_endpoint(&self.console_endpoint) {
            p.push("network.console_endpoint", e);
        }
        if let Some(problem) = tls_mismatch(&self.console_endpoint, self.tls.is_some()) {
            p.push("network.console_endpoint", problem);
        }
        if let Some(tls) = &self.tls {
            for (key, file) in [
                ("ca_certificate", &tls.ca_certificate),
                ("certificate", &tls.certificate),
                ("private_key", &tls.private_key),
            ] {
                let path = folder.join(file);
                if let Err(e) = std::fs::metadata(&path) {
                    p.push(
                        &format!("network.tls.{key}"),
                        format!("cannot read {}: {e}", path.display()),
                    );
                }
            }
        }
        self.check_keys("network", Rule::Any, p);
        // The controller compares a late leg reading with the commands of its tick: it
        // keeps that many, and a link silent longer is lost.
        let kept_ms = HISTORY_TICKS as f64 / rate_hz * 1e3;
        if self.link_timeout_ms >= kept_ms {
            p.push(
                "network.link_timeout_ms",
                format!(
                    "{} ms: must be below {kept_ms:.0} ms, the leg commands the controller \
                     keeps at control.rate_hz = {rate_hz}",
                    self.link_timeout_ms
                ),
            );
        }
        if self.command_playout_ms >= self.link_timeout_ms {
            p.push(
                "network.command_playout_ms",
                format!(
                    "{} ms: must be below link_timeout_ms ({} ms), or every command would \
                     come too late for the link",
                    self.command_playout_ms, self.link_timeout_ms
                ),
            );
        }
        if !["estimate", "synchronized"].contains(&self.clock.as_str()) {
            p.push(
                "network.clock",
                format!(
                    "{:?}: expected \"estimate\" or \"synchronized\"",
                    self.clock
                ),
            );
        }
    }
}

/// Whether `endpoint` is a Zenoh endpoint this build can use: `tcp/HOST:PORT`,
/// `udp/HOST:PORT` or `quic/HOST:PORT` with a port.
pub fn check_endpoint(endpoint: &str) -> Result<(), String> {
    if endpoint.starts_with("tls/") {
        return Err(format!(
            "{endpoint:?}: Zenoh's tls/ link is unsound under two-way traffic (zenoh issue \
             2557); the authenticated bus is quic/HOST:PORT with [network.tls]"
        ));
    }
    let Some(address) = TRANSPORTS.iter().find_map(|t| endpoint.strip_prefix(t)) else {
        return Err(format!(
            "{endpoint:?}: expected tcp/HOST:PORT, udp/HOST:PORT or quic/HOST:PORT"
        ));
    };
    match address.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok_and(|p| p > 0) => {
            Ok(())
        }
        _ => Err(format!(
            "{endpoint:?}: expected HOST:PORT after the transport"
        )),
    }
}

/// Why an endpoint does not go with the profile's TLS choice: a `quic/` endpoint needs
/// `[network.tls]`, and with `[network.tls]` every endpoint is `quic/` (a bus that is
/// authenticated on paper but plain on the wire is refused).
pub fn tls_mismatch(endpoint: &str, tls: bool) -> Option<String> {
    match (endpoint.starts_with("quic/"), tls) {
        (true, false) => Some(format!(
            "{endpoint:?} is a QUIC endpoint (TLS), but the profile has no [network.tls] section"
        )),
        (false, true) => Some(format!(
            "{endpoint:?}: with [network.tls] the bus endpoint must be quic/HOST:PORT"
        )),
        _ => None,
    }
}

/// How device clocks are put on the console's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockMode {
    /// Subtract each node's offset as the pings estimate it.
    Estimate,
    /// Trust the clocks (PTP-synchronised); the offset is only reported.
    Synchronized,
}

/// The profile's `[network]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BusConfig {
    /// Every key of this machine begins with it: one prefix per telescope.
    pub key_prefix: String,
    /// The Zenoh endpoint the console listens on and every node connects to.
    pub console_endpoint: String,
    /// A device silent this long is a lost link, s.
    pub link_timeout_s: f64,
    /// How often the console pings each node for the clock offset, s.
    pub ping_interval_s: f64,
    /// How device clocks are put on the console's.
    pub clock: ClockMode,
    /// How long the console waits at start-up for every device's first report, s.
    pub startup_timeout_s: f64,
    /// Compare leg readings with the commands they answer (false: as of now, the
    /// paper's way, which the round trip destabilises: docs/PERFORMANCE.md).
    pub compensate_leg_lag: bool,
    /// A node plays a leg command this long after the earliest such commands arrive, s.
    pub command_playout_s: f64,
    /// No sender counts a stream's messages faster, a second (four times the control
    /// rate): a sequence number further ahead than that allows is refused (`fresh`).
    pub max_stream_rate_hz: f64,
    /// Mutual TLS, with this computer's identity (`None`: a plain bus).
    pub tls: Option<BusTls>,
}

/// This computer's TLS files, as paths it can open.
#[derive(Debug, Clone, PartialEq)]
pub struct BusTls {
    /// The machine's certificate authority (PEM).
    pub ca_certificate: PathBuf,
    /// This computer's certificate (PEM), signed by it.
    pub certificate: PathBuf,
    /// Its private key (PEM).
    pub private_key: PathBuf,
}

#[cfg(test)]
mod tests {
    use super::check_endpoint;

    #[test]
    fn endpoints_need_a_known_transport_a_host_and_a_port() {
        for ok in [
            "tcp/127.0.0.1:7447",
            "udp/10.0.0.2:9000",
            "tcp/[::1]:7447",
            "tcp/console.lan:1",
            "quic/127.0.0.1:7447",
        ] {
            assert_eq!(check_endpoint(ok), Ok(()), "{ok}");
        }
        for bad in [
            "127.0.0.1:7447",
            "tcp/127.0.0.1",
            "tcp/:7447",
            "tcp/h:0",
            "tls/h:1",
            "tcp/h:x",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
    }
}
