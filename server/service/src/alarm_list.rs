//! The server's alarm list, in the states of ISA-18.2: normal, unacknowledged active,
//! acknowledged active, unacknowledged returned-to-normal, and shelved. An alarm
//! leaves the list only when it has returned to normal and been acknowledged; a
//! shelved one is kept out of the overall state until it is unshelved or its time is
//! up, when it comes back as its condition then is.
//!
//! The pump feeds it (the loop's debounced controller alarms and faults, and the
//! conditions it polls: drops, the recorder), the alarm API acknowledges and shelves.
//! Each change is returned to the caller as the alarm's new view, for the stream.

use std::collections::BTreeMap;
use std::time::{Duration, Instant, SystemTime};

use serde::Serialize;
use utoipa::ToSchema;

use feedtrack_rt::alarms::{AlarmDef, Severity};

/// The longest shelving, s: one night shift.
pub const MAX_SHELVE_S: f64 = 8.0 * 3600.0;

/// The overall state rolled up from every alarm that is active and not shelved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Overall {
    /// Nothing above info.
    Ok,
    /// A warning is active.
    Warning,
    /// A critical alarm is active.
    Alarm,
    /// A fault (or E-stop) is active.
    Fault,
}

impl Overall {
    /// The API name.
    pub fn name(self) -> &'static str {
        match self {
            Overall::Ok => "ok",
            Overall::Warning => "warning",
            Overall::Alarm => "alarm",
            Overall::Fault => "fault",
        }
    }

    fn of(s: Severity) -> Self {
        match s {
            Severity::Info => Overall::Ok,
            Severity::Warning => Overall::Warning,
            Severity::Critical => Overall::Alarm,
            Severity::Fault => Overall::Fault,
        }
    }
}

/// Why an operator's request on an alarm was refused. Nothing changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ListError {
    /// No alarm of the catalogue has this id.
    #[error("no alarm {0:?} in the catalogue")]
    Unknown(String),
    /// The alarm is normal and acknowledged: nothing to acknowledge.
    #[error("alarm {0:?} has nothing to acknowledge")]
    NothingToAcknowledge(String),
    /// Faults stop the machine: they are never hidden.
    #[error("alarm {0:?} is a fault, which cannot be shelved")]
    FaultNotShelvable(String),
    /// Unshelve of an alarm that is not shelved.
    #[error("alarm {0:?} is not shelved")]
    NotShelved(String),
}

/// One moment, as the loop and the wall clock saw it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct Moment {
    /// Wall-clock time, UTC, RFC 3339.
    #[schema(value_type = String)]
    pub utc: Utc,
    /// The loop's tick.
    pub tick: u64,
}

/// A wall-clock time, serialised as RFC 3339 UTC with milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Utc(pub SystemTime);

impl Serialize for Utc {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&rfc3339(self.0))
    }
}

/// `t` as `YYYY-MM-DDTHH:MM:SS.mmmZ`.
pub fn rfc3339(t: SystemTime) -> String {
    let d = t.duration_since(SystemTime::UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs();
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (year, month, day) = crate::utc::civil_from_days(days as i64);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        d.subsec_millis()
    )
}

/// One alarm as the API shows it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AlarmView {
    /// Stable id (`docs/ALARMS.md`).
    pub id: &'static str,
    /// For a person.
    pub name: &'static str,
    /// info, warning, critical or fault.
    pub severity: &'static str,
    /// normal, unack_active, ack_active, unack_rtn or shelved.
    pub state: &'static str,
    /// Whether its condition is present now.
    pub active: bool,
    /// What the source said last (a fault's reason, a rollback's measure).
    pub message: Option<String>,
    /// When it was last raised.
    pub raised: Option<Moment>,
    /// When it last returned to normal.
    pub cleared: Option<Moment>,
    /// Times raised since the service started.
    pub count: u64,
    /// Until when it is shelved (UTC, RFC 3339).
    #[schema(value_type = Option<String>)]
    pub shelved_until: Option<Utc>,
    /// Who acknowledged it, when the service knows.
    pub acked_by: Option<String>,
    /// When it was acknowledged.
    #[schema(value_type = Option<String>)]
    pub acked_at: Option<Utc>,
}

#[derive(Debug, Clone)]
struct Entry {
    def: AlarmDef,
    active: bool,
    acked: bool,
    message: Option<String>,
    raised: Option<Moment>,
    cleared: Option<Moment>,
    count: u64,
    shelved_until: Option<(Instant, SystemTime)>,
    acked_by: Option<String>,
    acked_at: Option<SystemTime>,
    /// A polled condition's debounce: when it was first and last present.
    first_seen: Option<Instant>,
    last_seen: Option<Instant>,
}

impl Entry {
    fn new(def: AlarmDef) -> Self {
        Entry {
            def,
            active: false,
            acked: true,
            message: None,
            raised: None,
            cleared: None,
            count: 0,
            shelved_until: None,
            acked_by: None,
            acked_at: None,
            first_seen: None,
            last_seen: None,
        }
    }

    fn normal(&self) -> bool {
        !self.active && self.acked && self.shelved_until.is_none()
    }

    fn state(&self) -> &'static str {
        match (self.shelved_until.is_some(), self.active, self.acked) {
            (true, _, _) => "shelved",
            (false, true, false) => "unack_active",
            (false, true, true) => "ack_active",
            (false, false, false) => "unack_rtn",
            (false, false, true) => "normal",
        }
    }

    fn view(&self) -> AlarmView {
        AlarmView {
            id: self.def.id,
            name: self.def.name,
            severity: self.def.severity.name(),
            state: self.state(),
            active: self.active,
            message: self.message.clone(),
            raised: self.raised,
            cleared: self.cleared,
            count: self.count,
            shelved_until: self.shelved_until.map(|(_, t)| Utc(t)),
            acked_by: self.acked_by.clone(),
            acked_at: self.acked_at.map(Utc),
        }
    }
}

/// The list.
#[derive(Debug, Default)]
pub struct AlarmList {
    entries: BTreeMap<&'static str, Entry>,
    changes: Vec<AlarmView>,
    /// The overall state last handed out with the changes.
    reported: Option<Overall>,
}

impl AlarmList {
    fn entry(&mut self, def: AlarmDef) -> &mut Entry {
        self.entries
            .entry(def.id)
            .or_insert_with(|| Entry::new(def))
    }

    fn changed(&mut self, id: &'static str) {
        if let Some(e) = self.entries.get(id) {
            let v = e.view();
            self.changes.push(v);
        }
    }

    /// The alarm's condition appeared (already debounced by its source).
    pub fn raise(&mut self, def: AlarmDef, at: Moment, message: Option<String>) {
        let e = self.entry(def);
        if e.active && message.is_none() {
            return;
        }
        if !e.active {
            e.count += 1;
            e.raised = Some(at);
            e.cleared = None;
        }
        e.active = true;
        e.acked = false;
        e.acked_by = None;
        e.acked_at = None;
        if message.is_some() {
            e.message = message;
        }
        self.changed(def.id);
    }

    /// The alarm's condition is gone (already debounced by its source).
    pub fn clear(&mut self, def: AlarmDef, at: Moment) {
        let e = self.entry(def);
        if !e.active {
            return;
        }
        e.active = false;
        e.cleared = Some(at);
        self.changed(def.id);
    }

    /// A condition with no duration (a rollback): raised and returned at once, so it
    /// stays listed until acknowledged.
    pub fn pulse(&mut self, def: AlarmDef, at: Moment, message: String) {
        self.raise(def, at, Some(message));
        self.clear(def, at);
        // One change for the pair.
        let n = self.changes.len();
        if n >= 2 {
            self.changes.remove(n - 2);
        }
    }

    /// A polled condition, present or not at `now`: raised once present for its raise
    /// delay, cleared once absent for its clear hold.
    pub fn condition(
        &mut self,
        def: AlarmDef,
        present: bool,
        now: Instant,
        at: Moment,
        message: Option<String>,
    ) {
        let e = self.entry(def);
        if present {
            e.first_seen.get_or_insert(now);
            e.last_seen = Some(now);
        }
        let since = |t: Option<Instant>| t.map(|t| now.saturating_duration_since(t));
        let delay = Duration::from_secs_f64(def.raise_delay_s);
        let hold = Duration::from_secs_f64(def.clear_hold_s);
        if e.active {
            if !present && since(e.last_seen).is_some_and(|d| d >= hold) {
                e.first_seen = None;
                self.clear(def, at);
            } else if present && message.is_some() && message != e.message {
                e.message = message;
                self.changed(def.id);
            }
        } else if present && since(e.first_seen).is_some_and(|d| d >= delay) {
            self.raise(def, at, message);
        } else if !present {
            e.first_seen = None;
        }
    }

    /// Acknowledges `id`; one returned to normal leaves the list.
    pub fn ack(&mut self, id: &str, by: Option<String>) -> Result<AlarmView, ListError> {
        let def = feedtrack_rt::alarms::find(id).ok_or_else(|| ListError::Unknown(id.into()))?;
        let e = self.entry(def);
        if e.acked {
            return Err(ListError::NothingToAcknowledge(id.into()));
        }
        e.acked = true;
        e.acked_by = by;
        e.acked_at = Some(SystemTime::now());
        self.changed(def.id);
        Ok(self.entries[def.id].view())
    }

    /// Shelves `id` for `duration` (the caller bounds it): kept out of the overall
    /// state until then.
    pub fn shelve(&mut self, id: &str, duration: Duration) -> Result<AlarmView, ListError> {
        let def = feedtrack_rt::alarms::find(id).ok_or_else(|| ListError::Unknown(id.into()))?;
        if def.severity == Severity::Fault {
            return Err(ListError::FaultNotShelvable(id.into()));
        }
        let e = self.entry(def);
        e.shelved_until = Some((Instant::now() + duration, SystemTime::now() + duration));
        self.changed(def.id);
        Ok(self.entries[def.id].view())
    }

    /// Unshelves `id`: an active alarm comes back unacknowledged.
    pub fn unshelve(&mut self, id: &str) -> Result<AlarmView, ListError> {
        let def = feedtrack_rt::alarms::find(id).ok_or_else(|| ListError::Unknown(id.into()))?;
        let e = self.entry(def);
        if e.shelved_until.is_none() {
            return Err(ListError::NotShelved(id.into()));
        }
        Self::unshelve_entry(e);
        self.changed(def.id);
        Ok(self.entries[def.id].view())
    }

    fn unshelve_entry(e: &mut Entry) {
        e.shelved_until = None;
        // What happened while shelved was not seen by anyone: an active alarm comes
        // back to be acknowledged, one that has gone returns to normal.
        e.acked = !e.active;
    }

    /// Shelves whose time is up end by themselves.
    pub fn expire_shelves(&mut self, now: Instant) {
        let due: Vec<&'static str> = self
            .entries
            .values()
            .filter(|e| e.shelved_until.is_some_and(|(t, _)| t <= now))
            .map(|e| e.def.id)
            .collect();
        for id in due {
            if let Some(e) = self.entries.get_mut(id) {
                Self::unshelve_entry(e);
            }
            self.changed(id);
        }
    }

    /// The changes since the last call, oldest first, and the overall state if it
    /// moved since then.
    pub fn take_changes(&mut self) -> (Vec<AlarmView>, Option<Overall>) {
        let overall = self.overall();
        let moved = (self.reported != Some(overall)).then_some(overall);
        self.reported = Some(overall);
        (std::mem::take(&mut self.changes), moved)
    }

    /// Every alarm not normal, most severe first, then newest.
    pub fn listed(&self) -> Vec<AlarmView> {
        let mut v: Vec<&Entry> = self.entries.values().filter(|e| !e.normal()).collect();
        v.sort_by(|a, b| {
            b.def
                .severity
                .cmp(&a.def.severity)
                .then_with(|| b.raised.map(|m| m.tick).cmp(&a.raised.map(|m| m.tick)))
        });
        v.into_iter().map(Entry::view).collect()
    }

    /// The overall state: the highest severity active and not shelved.
    pub fn overall(&self) -> Overall {
        self.entries
            .values()
            .filter(|e| e.active && e.shelved_until.is_none())
            .map(|e| Overall::of(e.def.severity))
            .max()
            .unwrap_or(Overall::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use feedtrack_rt::alarms::{ESTOP, GAINS_ROLLED_BACK, TELEMETRY_DROPPED, controller_alarm};

    fn at(tick: u64) -> Moment {
        Moment {
            utc: Utc(SystemTime::UNIX_EPOCH + Duration::from_secs(tick)),
            tick,
        }
    }

    fn state(l: &AlarmList, id: &str) -> &'static str {
        l.listed()
            .iter()
            .find(|v| v.id == id)
            .map_or("normal", |v| v.state)
    }

    #[test]
    fn the_isa_states_in_both_orders() {
        let mut l = AlarmList::default();
        let leg = controller_alarm(0);
        l.raise(leg, at(1), None);
        assert_eq!(state(&l, "leg_limited"), "unack_active");
        assert_eq!(l.overall(), Overall::Warning);
        l.ack("leg_limited", None).unwrap();
        assert_eq!(state(&l, "leg_limited"), "ack_active");
        l.clear(leg, at(2));
        assert_eq!(
            state(&l, "leg_limited"),
            "normal",
            "acked and cleared: gone"
        );
        assert_eq!(l.overall(), Overall::Ok);
        l.raise(leg, at(3), None);
        l.clear(leg, at(4));
        assert_eq!(state(&l, "leg_limited"), "unack_rtn");
        assert_eq!(
            l.overall(),
            Overall::Ok,
            "returned to normal rolls up to ok"
        );
        let v = l.ack("leg_limited", Some("ana".into())).unwrap();
        assert_eq!(v.count, 2);
        assert_eq!(state(&l, "leg_limited"), "normal");
        assert_eq!(
            l.ack("leg_limited", None),
            Err(ListError::NothingToAcknowledge("leg_limited".into()))
        );
        assert_eq!(
            l.ack("nonsense", None),
            Err(ListError::Unknown("nonsense".into()))
        );
    }

    #[test]
    fn a_shelved_alarm_leaves_the_overall_state_and_comes_back_unacknowledged() {
        let mut l = AlarmList::default();
        l.raise(TELEMETRY_DROPPED, at(1), None);
        l.ack("telemetry_dropped", None).unwrap();
        l.shelve("telemetry_dropped", Duration::from_millis(50))
            .unwrap();
        assert_eq!(state(&l, "telemetry_dropped"), "shelved");
        assert_eq!(l.overall(), Overall::Ok);
        l.expire_shelves(Instant::now());
        assert_eq!(state(&l, "telemetry_dropped"), "shelved", "not yet");
        l.expire_shelves(Instant::now() + Duration::from_secs(1));
        assert_eq!(state(&l, "telemetry_dropped"), "unack_active");
        assert_eq!(l.overall(), Overall::Warning);
        assert_eq!(
            l.unshelve("telemetry_dropped"),
            Err(ListError::NotShelved("telemetry_dropped".into()))
        );
    }

    #[test]
    fn faults_cannot_be_shelved_and_top_the_overall_state() {
        let mut l = AlarmList::default();
        l.raise(TELEMETRY_DROPPED, at(1), None);
        l.raise(ESTOP, at(2), None);
        assert_eq!(l.overall(), Overall::Fault);
        assert_eq!(
            l.shelve("estop", Duration::from_secs(10)),
            Err(ListError::FaultNotShelvable("estop".into()))
        );
        assert_eq!(l.listed()[0].id, "estop", "most severe first");
    }

    #[test]
    fn a_pulse_stays_listed_until_acknowledged() {
        let mut l = AlarmList::default();
        l.pulse(GAINS_ROLLED_BACK, at(5), "oscillation".into());
        assert_eq!(state(&l, "gains_rolled_back"), "unack_rtn");
        assert_eq!(l.take_changes().0.len(), 1);
        l.ack("gains_rolled_back", None).unwrap();
        assert!(l.listed().is_empty());
    }

    #[test]
    fn a_polled_condition_holds_before_clearing() {
        let mut l = AlarmList::default();
        let t0 = Instant::now();
        l.condition(TELEMETRY_DROPPED, true, t0, at(0), None);
        assert_eq!(state(&l, "telemetry_dropped"), "unack_active");
        l.condition(
            TELEMETRY_DROPPED,
            false,
            t0 + Duration::from_secs(4),
            at(1),
            None,
        );
        assert!(l.listed()[0].active, "within its 5 s hold");
        l.condition(
            TELEMETRY_DROPPED,
            false,
            t0 + Duration::from_secs(6),
            at(2),
            None,
        );
        assert_eq!(state(&l, "telemetry_dropped"), "unack_rtn");
    }

    #[test]
    fn utc_is_rfc3339() {
        let t = SystemTime::UNIX_EPOCH + Duration::from_millis(1_797_292_800_123);
        assert_eq!(rfc3339(t), "2026-12-15T00:00:00.123Z");
    }
}
