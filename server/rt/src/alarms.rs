//! The alarm catalogue and the loop's alarm edges.
//!
//! Every alarm has a stable id, a name, a severity, a raise delay (its condition must
//! hold this long before it is raised) and a clear hold (absent this long before it
//! clears), so a value on the edge of a limit does not chatter. `docs/ALARMS.md` gives
//! each alarm's numbers and why. The controller's alarm bits are debounced here, in the
//! loop, without allocating; the alarms the service sees for itself (faults, the
//! recorder, drops, a gain rollback) are debounced by the service's alarm list with the
//! same numbers.

use super::commands::Event;
use super::commands::EventSink;

/// How much an alarm matters, least first. A latched fault is the top one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// Worth knowing; rolls up to `ok`.
    Info,
    /// The machine works but not as it should; rolls up to `warning`.
    Warning,
    /// Something is lost or about to be; rolls up to `alarm`.
    Critical,
    /// The machine has stopped; rolls up to `fault`. Cannot be shelved.
    Fault,
}

impl Severity {
    /// The API name.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Critical => "critical",
            Severity::Fault => "fault",
        }
    }
}

/// One alarm of the catalogue.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlarmDef {
    /// Stable id, the API's and the event log's.
    pub id: &'static str,
    /// For a person.
    pub name: &'static str,
    /// How much it matters.
    pub severity: Severity,
    /// The condition must hold this long before the alarm is raised, s.
    pub raise_delay_s: f64,
    /// The condition must be absent this long before the alarm clears, s.
    pub clear_hold_s: f64,
}

const fn def(
    id: &'static str,
    name: &'static str,
    severity: Severity,
    raise_delay_s: f64,
    clear_hold_s: f64,
) -> AlarmDef {
    AlarmDef {
        id,
        name,
        severity,
        raise_delay_s,
        clear_hold_s,
    }
}

/// The controller's alarm bits (`feedtrack_control::conditions::Alarms`), by bit. A
/// bit not named here still gets an alarm: [`controller_alarm`].
const CONTROLLER_ALARMS: [AlarmDef; 13] = [
    def(
        "leg_limited",
        "leg command limited",
        Severity::Warning,
        0.05,
        1.0,
    ),
    def(
        "workspace_clamped",
        "platform target clamped to the workspace",
        Severity::Warning,
        0.05,
        1.0,
    ),
    def(
        "prediction_fallback",
        "cabin prediction fell back to the measurement",
        Severity::Warning,
        0.1,
        1.0,
    ),
    def(
        "bad_cabin_sample",
        "bad cabin sample refused",
        Severity::Warning,
        0.03,
        2.0,
    ),
    def(
        "feed_measurement_failed",
        "feed measurement failed",
        Severity::Warning,
        0.05,
        1.0,
    ),
    def(
        "macro_correction_limited",
        "cabin feedback at its limit",
        Severity::Warning,
        1.0,
        5.0,
    ),
    def(
        "sag_fallback",
        "cable sag solution fell back to straight cables",
        Severity::Warning,
        0.1,
        2.0,
    ),
    // The interlocks' warnings: the interlock already waits its own hold before it
    // faults, so these raise almost at once and are held long enough to be read.
    def(
        "following_error",
        "a leg lags its command past the warning level",
        Severity::Warning,
        0.01,
        1.0,
    ),
    def(
        "leg_overspeed",
        "a leg measured faster than its drive allows",
        Severity::Critical,
        0.002,
        1.0,
    ),
    def(
        "cable_slack",
        "a cable's tension is below its warning level",
        Severity::Critical,
        0.05,
        2.0,
    ),
    def(
        "cable_overload",
        "a cable's tension is above its warning level",
        Severity::Critical,
        0.05,
        2.0,
    ),
    // The buildability limits of the commanded pose: a command past them faults at
    // once (the last good one holds), so the warnings raise at once too.
    def(
        "leg_clearance_low",
        "two legs are close to touching",
        Severity::Warning,
        0.0,
        2.0,
    ),
    def(
        "joint_near_limit",
        "a platform joint is near its angle limit",
        Severity::Warning,
        0.0,
        2.0,
    ),
];

/// Ids of the bits the catalogue does not name yet: `controller_bit_N`.
const UNKNOWN_BIT_IDS: [&str; 16] = [
    "controller_bit_0",
    "controller_bit_1",
    "controller_bit_2",
    "controller_bit_3",
    "controller_bit_4",
    "controller_bit_5",
    "controller_bit_6",
    "controller_bit_7",
    "controller_bit_8",
    "controller_bit_9",
    "controller_bit_10",
    "controller_bit_11",
    "controller_bit_12",
    "controller_bit_13",
    "controller_bit_14",
    "controller_bit_15",
];

/// The alarm of controller bit `bit` (0–15): its catalogue entry, or a generic
/// warning with the same delay and hold as the shaper's.
pub const fn controller_alarm(bit: usize) -> AlarmDef {
    if bit < CONTROLLER_ALARMS.len() {
        CONTROLLER_ALARMS[bit]
    } else {
        def(
            UNKNOWN_BIT_IDS[bit & 15],
            "controller alarm",
            Severity::Warning,
            0.05,
            1.0,
        )
    }
}

/// A latched fault: active from the fault to its reset.
pub const FAULT: AlarmDef = def("fault", "latched fault", Severity::Fault, 0.0, 0.0);
/// An E-stop: active from the E-stop to its reset.
pub const ESTOP: AlarmDef = def("estop", "E-stop", Severity::Fault, 0.0, 0.0);
/// The recorder failed to write a chunk or an event (read-only or full database).
pub const RECORDER_WRITE_FAILED: AlarmDef = def(
    "recorder_write_failed",
    "run database write failed",
    Severity::Critical,
    0.0,
    10.0,
);
/// The recorder's queue overflowed: telemetry samples of a run were not stored.
pub const RECORDER_DROPPED: AlarmDef = def(
    "recorder_dropped",
    "run telemetry dropped before storage",
    Severity::Critical,
    0.0,
    5.0,
);
/// The loop's telemetry queue overflowed.
pub const TELEMETRY_DROPPED: AlarmDef = def(
    "telemetry_dropped",
    "loop telemetry dropped",
    Severity::Warning,
    0.0,
    5.0,
);
/// The loop's event queue overflowed: events were lost between the loop and the service.
pub const EVENTS_DROPPED: AlarmDef = def(
    "events_dropped",
    "loop events dropped",
    Severity::Critical,
    0.0,
    10.0,
);
/// The gain guard put the previous gains back.
pub const GAINS_ROLLED_BACK: AlarmDef = def(
    "gains_rolled_back",
    "gain change rolled back",
    Severity::Warning,
    0.0,
    0.0,
);

/// Every alarm the service raises by itself, beside the controller's bits.
pub const SERVICE_ALARMS: [AlarmDef; 7] = [
    FAULT,
    ESTOP,
    RECORDER_WRITE_FAILED,
    RECORDER_DROPPED,
    TELEMETRY_DROPPED,
    EVENTS_DROPPED,
    GAINS_ROLLED_BACK,
];

/// The whole catalogue: the controller's bits 0–15, then the service's alarms.
pub fn catalogue() -> impl Iterator<Item = AlarmDef> {
    (0..16).map(controller_alarm).chain(SERVICE_ALARMS)
}

/// The entry of `id`, if the catalogue has one.
pub fn find(id: &str) -> Option<AlarmDef> {
    catalogue().find(|d| d.id == id)
}

/// The controller bits' raise delays and clear holds, debounced in the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlarmEdges {
    active: u16,
    /// When each bit's pending raise began, s (NaN: none pending).
    first_seen_s: [f64; 16],
    /// When each bit was last present, s.
    last_seen_s: [f64; 16],
}

/// A pending raise is abandoned when its bit is absent longer than this, s: the
/// shaper's flags come and go tick by tick while a condition lasts.
const PENDING_GAP_S: f64 = 0.01;

impl Default for AlarmEdges {
    fn default() -> Self {
        AlarmEdges {
            active: 0,
            first_seen_s: [f64::NAN; 16],
            last_seen_s: [f64::NEG_INFINITY; 16],
        }
    }
}

impl AlarmEdges {
    /// The bits raised and not yet cleared.
    pub fn active(&self) -> u16 {
        self.active
    }

    /// One tick's bits at loop time `now_s`; emits what was raised and what cleared.
    pub fn update(&mut self, bits: u16, now_s: f64, tick: u64, events: &mut impl EventSink) {
        let mut raised = 0u16;
        let mut cleared = 0u16;
        for b in 0..16 {
            let mask = 1u16 << b;
            let d = controller_alarm(b);
            if bits & mask != 0 {
                if self.first_seen_s[b].is_nan() {
                    self.first_seen_s[b] = now_s;
                }
                self.last_seen_s[b] = now_s;
            }
            if self.active & mask != 0 {
                if now_s - self.last_seen_s[b] >= d.clear_hold_s && bits & mask == 0 {
                    cleared |= mask;
                    self.first_seen_s[b] = f64::NAN;
                }
            } else if !self.first_seen_s[b].is_nan() {
                if now_s - self.last_seen_s[b] > PENDING_GAP_S {
                    self.first_seen_s[b] = f64::NAN;
                } else if self.last_seen_s[b] - self.first_seen_s[b] >= d.raise_delay_s {
                    raised |= mask;
                }
            }
        }
        self.active = (self.active | raised) & !cleared;
        if raised != 0 {
            events.emit(Event::AlarmsRaised { tick, bits: raised });
        }
        if cleared != 0 {
            events.emit(Event::AlarmsCleared {
                tick,
                bits: cleared,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(edges: &mut AlarmEdges, bits: impl Fn(u64) -> u16, ticks: u64) -> Vec<Event> {
        let mut out = Vec::new();
        for k in 0..ticks {
            edges.update(bits(k), k as f64 * 1e-3, k, &mut out);
        }
        out
    }

    #[test]
    fn a_bit_is_raised_only_after_its_delay_and_cleared_after_its_hold() {
        let mut e = AlarmEdges::default();
        // Leg limited (50 ms delay, 1 s hold) for 200 ms, then gone.
        let events = run(&mut e, |k| u16::from(k < 200), 2000);
        assert_eq!(
            events,
            vec![
                Event::AlarmsRaised { tick: 50, bits: 1 },
                Event::AlarmsCleared {
                    tick: 1199,
                    bits: 1
                },
            ]
        );
    }

    #[test]
    fn a_blip_shorter_than_the_delay_raises_nothing() {
        let mut e = AlarmEdges::default();
        let events = run(&mut e, |k| u16::from(k < 30), 500);
        assert!(events.is_empty(), "{events:?}");
    }

    #[test]
    fn a_value_on_the_edge_does_not_chatter() {
        let mut e = AlarmEdges::default();
        // Present every other tick for 3 s: one raise, no clear until it has gone.
        let events = run(&mut e, |k| u16::from(k % 2 == 0 && k < 3000), 3000);
        assert_eq!(events, vec![Event::AlarmsRaised { tick: 50, bits: 1 }]);
    }

    #[test]
    fn bits_the_catalogue_does_not_know_get_a_generic_alarm() {
        let d = controller_alarm(13);
        assert_eq!(d.id, "controller_bit_13");
        assert_eq!(d.severity, Severity::Warning);
        let mut e = AlarmEdges::default();
        let events = run(&mut e, |_| 1 << 13, 100);
        assert_eq!(
            events,
            vec![Event::AlarmsRaised {
                tick: 50,
                bits: 1 << 13
            }]
        );
        assert!(find("controller_bit_13").is_some());
        assert!(find("no_such_alarm").is_none());
    }

    #[test]
    fn ids_are_unique() {
        let ids: Vec<&str> = catalogue().map(|d| d.id).collect();
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), ids.len());
    }
}
