//! What the schedule does next: begin its next entry, wait, skip it, or pause. A pure
//! function of the clock, the entry and the machine, so that its rules are tested on a
//! test clock rather than by waiting for the real one.

/// The next queued entry, as the rules see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Next {
    /// Its id.
    pub id: i64,
    /// Its start, Unix ms: a source's track time 0, or when an hour-angle run begins.
    pub start_ms: i64,
    /// Whether its start is a source's track time 0, which the approach and settling
    /// must reach, or only when the run is to begin (`hour-angle`).
    pub clocked: bool,
    /// How long its approach and settling take from where the machine is now, ms (0
    /// while not known).
    pub lead_ms: i64,
}

/// The machine, as the schedule sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum Machine {
    /// Idle: ready for an observation.
    Free,
    /// Tracking or stopping, in run `run_id` (none: stopping after one).
    Busy { run_id: Option<u64> },
    /// E-stopped or faulted: the schedule must pause.
    Halted { why: String },
}

/// What to do now.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Nothing is due.
    Wait,
    /// Start the next entry's observation now.
    Begin,
    /// Skip the next entry, for the reason given.
    Skip(String),
    /// Pause the schedule, for the reason given.
    Pause(String),
}

/// How much earlier than its lead a clocked entry begins, ms: the runner looks twice a
/// second, and the start's own check wants its margin.
pub const BEGIN_EARLY_MS: i64 = 5_000;

/// The part of [`BEGIN_EARLY_MS`] the start itself needs (the command's way to the loop
/// and the track's preparation), ms: later than this before the lead, it cannot start on
/// time.
pub const START_MARGIN_MS: i64 = 1_000;

/// How late an hour-angle entry may still begin, ms: it has no clock to meet, but an
/// entry begun long after its time is not the observation that was planned.
pub const HOUR_ANGLE_GRACE_MS: i64 = 60_000;

impl Next {
    /// When it is to begin, Unix ms.
    pub fn begin_ms(&self) -> i64 {
        if self.clocked {
            self.start_ms - self.lead_ms - BEGIN_EARLY_MS
        } else {
            self.start_ms
        }
    }

    /// The last moment it can still begin, Unix ms.
    pub fn deadline_ms(&self) -> i64 {
        if self.clocked {
            self.start_ms - self.lead_ms - START_MARGIN_MS
        } else {
            self.start_ms + HOUR_ANGLE_GRACE_MS
        }
    }
}

/// The step at `now_ms` for the `next` queued entry (the earliest), the `machine`, and
/// the schedule's pause (its reason, when paused). A halt pauses a schedule that has an
/// entry queued; an empty one has nothing to hold.
pub fn step(now_ms: i64, next: Option<&Next>, machine: &Machine, paused: Option<&str>) -> Step {
    let Some(next) = next else {
        return Step::Wait;
    };
    if let (Machine::Halted { why }, None) = (machine, paused) {
        return Step::Pause(why.clone());
    }
    if now_ms < next.begin_ms() {
        return Step::Wait;
    }
    let late = now_ms > next.deadline_ms();
    if let Some(reason) = paused {
        return if late {
            Step::Skip(format!("the schedule was paused ({reason}) at its start"))
        } else {
            Step::Wait
        };
    }
    match machine {
        Machine::Halted { .. } => unreachable!("a halted machine pauses the schedule first"),
        Machine::Busy { run_id } if late => Step::Skip(match run_id {
            Some(run) => format!("the machine was busy with run {run} at its start"),
            None => "the machine was still stopping at its start".into(),
        }),
        Machine::Busy { .. } => Step::Wait,
        Machine::Free if late => Step::Skip(format!(
            "missed: it had to begin {:.1} s earlier to start on time (the console was not running or not free then)",
            (now_ms - next.deadline_ms()) as f64 / 1e3
        )),
        Machine::Free => Step::Begin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test clock: Unix ms from an arbitrary origin.
    const T0: i64 = 1_800_000_000_000;

    fn clocked(id: i64, start_ms: i64, lead_ms: i64) -> Next {
        Next {
            id,
            start_ms,
            clocked: true,
            lead_ms,
        }
    }

    #[test]
    fn a_clocked_entry_begins_its_lead_and_the_early_margin_before_its_start() {
        let next = clocked(1, T0 + 60_000, 20_000);
        let begin = T0 + 60_000 - 20_000 - BEGIN_EARLY_MS;
        assert_eq!(
            step(begin - 1, Some(&next), &Machine::Free, None),
            Step::Wait
        );
        assert_eq!(step(begin, Some(&next), &Machine::Free, None), Step::Begin);
        // Still in time up to the start's own margin before the lead.
        let deadline = T0 + 60_000 - 20_000 - START_MARGIN_MS;
        assert_eq!(
            step(deadline, Some(&next), &Machine::Free, None),
            Step::Begin
        );
        match step(deadline + 1, Some(&next), &Machine::Free, None) {
            Step::Skip(why) => assert!(why.starts_with("missed"), "{why}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_hour_angle_entry_begins_at_its_start_and_is_missed_after_the_grace() {
        let next = Next {
            id: 2,
            start_ms: T0,
            clocked: false,
            lead_ms: 30_000,
        };
        assert_eq!(step(T0 - 1, Some(&next), &Machine::Free, None), Step::Wait);
        assert_eq!(step(T0, Some(&next), &Machine::Free, None), Step::Begin);
        let last = T0 + HOUR_ANGLE_GRACE_MS;
        assert_eq!(step(last, Some(&next), &Machine::Free, None), Step::Begin);
        assert!(matches!(
            step(last + 1, Some(&next), &Machine::Free, None),
            Step::Skip(_)
        ));
    }

    #[test]
    fn a_busy_machine_holds_the_entry_until_its_deadline_then_skips_it_naming_the_run() {
        let next = clocked(3, T0 + 30_000, 10_000);
        let busy = Machine::Busy { run_id: Some(7) };
        assert_eq!(step(next.begin_ms(), Some(&next), &busy, None), Step::Wait);
        assert_eq!(
            step(next.deadline_ms(), Some(&next), &busy, None),
            Step::Wait
        );
        assert_eq!(
            step(next.deadline_ms() + 1, Some(&next), &busy, None),
            Step::Skip("the machine was busy with run 7 at its start".into())
        );
        // Freed before the deadline: it begins.
        assert_eq!(
            step(next.deadline_ms(), Some(&next), &Machine::Free, None),
            Step::Begin
        );
    }

    #[test]
    fn a_halt_pauses_the_schedule_and_a_paused_schedule_skips_what_comes_due() {
        let halted = Machine::Halted {
            why: "E-stop".into(),
        };
        // Long before the entry is due: the pause must not wait for its time.
        let next = clocked(4, T0 + 3_600_000, 10_000);
        assert_eq!(
            step(T0, Some(&next), &halted, None),
            Step::Pause("E-stop".into())
        );
        // An empty schedule has nothing to hold.
        assert_eq!(step(T0, None, &halted, None), Step::Wait);
        // Paused: held while it could still begin, skipped once it could not.
        for machine in [halted.clone(), Machine::Free] {
            assert_eq!(
                step(next.begin_ms(), Some(&next), &machine, Some("E-stop")),
                Step::Wait
            );
            assert_eq!(
                step(
                    next.deadline_ms() + 1,
                    Some(&next),
                    &machine,
                    Some("E-stop")
                ),
                Step::Skip("the schedule was paused (E-stop) at its start".into())
            );
        }
        // Nothing is due: a paused schedule waits.
        assert_eq!(step(T0, None, &Machine::Free, Some("E-stop")), Step::Wait);
    }

    #[test]
    fn entries_run_in_order_on_a_test_clock() {
        // Three entries, the runner's view of them stepped through a day on a test
        // clock: each begins at its own time, in order, and one that comes due while
        // the machine is still busy with the previous is skipped.
        let mut queue = vec![
            clocked(1, T0 + 100_000, 20_000),
            clocked(2, T0 + 200_000, 20_000),
            // Its start comes while entry 2's run (60 s of track) still runs.
            clocked(3, T0 + 250_000, 20_000),
            clocked(4, T0 + 400_000, 20_000),
        ];
        let run_s = 60_000;
        let mut running_until: Option<(i64, u64)> = None;
        let mut log = Vec::new();
        let mut run = 0u64;
        for now in (T0..T0 + 600_000).step_by(500) {
            let machine = match running_until {
                Some((until, id)) if now < until => Machine::Busy { run_id: Some(id) },
                _ => Machine::Free,
            };
            loop {
                match step(now, queue.first(), &machine, None) {
                    Step::Wait => break,
                    Step::Begin => {
                        let entry = queue.remove(0);
                        run += 1;
                        running_until = Some((entry.start_ms + run_s, run));
                        log.push((entry.id, "began", now));
                        break;
                    }
                    Step::Skip(_) => log.push((queue.remove(0).id, "skipped", now)),
                    Step::Pause(why) => panic!("paused: {why}"),
                }
            }
        }
        let begin = |e: Next| e.start_ms - e.lead_ms - BEGIN_EARLY_MS;
        assert_eq!(
            log,
            vec![
                (1, "began", begin(clocked(1, T0 + 100_000, 20_000))),
                (2, "began", begin(clocked(2, T0 + 200_000, 20_000))),
                (3, "skipped", T0 + 250_000 - 20_000 - START_MARGIN_MS + 500),
                (4, "began", begin(clocked(4, T0 + 400_000, 20_000))),
            ]
        );
    }
}
