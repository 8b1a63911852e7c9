//! `[network]`: the device bus (`net::bus`) for `zenoh` drivers and `feedtrack node`.
//! Required when a driver is `zenoh`; a node reads it from its own profile.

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

/// Transports this build's Zenoh has.
const TRANSPORTS: [&str; 2] = ["tcp/", "udp/"];

impl NetworkSection {
    /// In SI, for the bus; `endpoint` replaces the profile's (the command line's
    /// `--bus`).
    pub fn config(&self, endpoint: Option<&str>) -> BusConfig {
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
        }
    }

    /// `rate_hz`: the control rate, which turns the link timeout into ticks.
    pub(super) fn check(&self, rate_hz: f64, p: &mut Checker) {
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

/// Whether `endpoint` is a Zenoh endpoint this build can use: `tcp/HOST:PORT` or
/// `udp/HOST:PORT` with a port.
pub fn check_endpoint(endpoint: &str) -> Result<(), String> {
    let Some(address) = TRANSPORTS.iter().find_map(|t| endpoint.strip_prefix(t)) else {
        return Err(format!(
            "{endpoint:?}: expected tcp/HOST:PORT or udp/HOST:PORT"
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
        ] {
            assert_eq!(check_endpoint(ok), Ok(()), "{ok}");
        }
        for bad in [
            "127.0.0.1:7447",
            "tcp/127.0.0.1",
            "tcp/:7447",
            "tcp/h:0",
            "quic/h:1",
            "tcp/h:x",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
    }
}
