//! The wall clock every device stamps its messages with: Unix time in ns, which the
//! loop also starts its device clocks from ([`crate::drivers::Links::start_clock`]).

use std::sync::atomic::{AtomicI64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

/// The Unix time now, ns: every clock on the wire (synchronise the computers' clocks
/// with PTP or NTP; the console also estimates each node's offset from pings), plus
/// the drill skew of [`set_clock_skew_ns`].
pub fn unix_ns() -> u64 {
    let now = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    now.saturating_add_signed(CLOCK_SKEW_NS.load(Ordering::Relaxed))
}

static CLOCK_SKEW_NS: AtomicI64 = AtomicI64::new(0);

/// Makes this process's clock on the wire run `skew_ns` ahead (negative: behind): a
/// drill of an unsynchronised computer (`feedtrack node --clock-skew-ms`).
pub fn set_clock_skew_ns(skew_ns: i64) {
    CLOCK_SKEW_NS.store(skew_ns, Ordering::Relaxed);
}
