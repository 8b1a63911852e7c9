//! The one clock of every real-time loop in the program — the console's control loop and
//! a device node's plant thread: absolute deadlines at a fixed period, how late each
//! tick woke, and how many were more than a period late.
//!
//! Deadline k is `start + k·period`, computed from the tick count, so an overrun does not
//! shift the deadlines after it: a late loop runs its ticks back to back until it has
//! caught up, because the controller's filters and the simulated plant assume one period
//! a tick. Nothing here allocates or locks.

use std::time::{Duration, Instant};

use crate::realtime_thread::wait_until;

/// A loop's deadlines and their lateness so far.
#[derive(Debug, Clone)]
pub struct Ticker {
    start: Instant,
    period_ns: u64,
    spin: Duration,
    next: u64,
    missed: u64,
    max_late_ns: u64,
}

/// One tick, as [`Ticker::wait`] began it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Its index: 0, 1, 2, … without a gap.
    pub index: u64,
    /// When the thread woke for it.
    pub woke: Instant,
    /// How late it woke after its deadline, ns.
    pub late_ns: u64,
    /// Whether that was more than one period.
    pub missed: bool,
}

impl Ticker {
    /// Deadlines every `period_ns` from one period after now; each wait sleeps until
    /// `spin` before its deadline and spins the rest.
    pub fn new(period_ns: u64, spin: Duration) -> Self {
        Ticker {
            start: Instant::now() + Duration::from_nanos(period_ns),
            period_ns,
            spin,
            next: 0,
            missed: 0,
            max_late_ns: 0,
        }
    }

    /// The period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Waits for the next tick's deadline (returns at once when it has passed).
    pub fn wait(&mut self) -> Tick {
        let index = self.next;
        let deadline = self.start + Duration::from_nanos(self.period_ns.saturating_mul(index));
        wait_until(deadline, self.spin);
        let woke = Instant::now();
        let late_ns = woke.saturating_duration_since(deadline).as_nanos() as u64;
        let missed = late_ns > self.period_ns;
        self.missed += u64::from(missed);
        self.max_late_ns = self.max_late_ns.max(late_ns);
        self.next += 1;
        Tick {
            index,
            woke,
            late_ns,
            missed,
        }
    }

    /// Ticks begun so far.
    pub fn ticks(&self) -> u64 {
        self.next
    }

    /// Ticks that woke more than one period late.
    pub fn missed_deadlines(&self) -> u64 {
        self.missed
    }

    /// The latest any tick woke, ns.
    pub fn max_late_ns(&self) -> u64 {
        self.max_late_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_NS: u64 = 1_000_000;

    #[test]
    fn ticks_are_numbered_without_a_gap_and_none_is_early() {
        let mut t = Ticker::new(PERIOD_NS, Duration::from_micros(200));
        let first = t.wait();
        for expected in 1..20 {
            let tick = t.wait();
            assert_eq!(tick.index, expected);
            // Deadline k is k periods after the first one: never woken before it.
            let since_first = tick.woke.duration_since(first.woke).as_nanos() as u64;
            assert!(
                since_first + first.late_ns >= expected * PERIOD_NS,
                "tick {expected} woke {since_first} ns after tick 0"
            );
        }
        assert_eq!(t.ticks(), 20);
    }

    #[test]
    fn an_overrun_is_caught_up_tick_by_tick_and_counted() {
        let mut t = Ticker::new(PERIOD_NS, Duration::ZERO);
        t.wait();
        // A stall of ten periods: the deadlines after it do not move, so the ticks due
        // in it run back to back, each woken late by whole periods.
        std::thread::sleep(Duration::from_nanos(10 * PERIOD_NS));
        let late: Vec<Tick> = (0..8).map(|_| t.wait()).collect();
        assert_eq!(
            late.iter().map(|k| k.index).collect::<Vec<_>>(),
            (1..9).collect::<Vec<_>>()
        );
        assert!(late.iter().all(|k| k.missed), "{late:?}");
        // Each was due one period after the one before and woke no earlier than the one
        // before it, so each is a period less late (up to the time a wait takes).
        assert!(late[0].late_ns >= 8 * PERIOD_NS, "{late:?}");
        assert!(t.missed_deadlines() >= 8);
        assert!(t.max_late_ns() >= late[0].late_ns);
    }
}
