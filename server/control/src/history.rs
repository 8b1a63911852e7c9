//! The last few ticks' leg plans and commands, so leg lengths that come back late (a
//! drive across a network) are compared with what was asked of the legs when they
//! were read, not with what is asked now. Fixed size; no allocation.

use crate::Legs;

/// Ticks of history kept: 256 ms at 1 kHz, beyond the longest silence a device link's
/// watchdog lets a run live through (a profile's `link_timeout_ms` is checked against
/// it).
pub const HISTORY_TICKS: usize = 256;

/// The last [`HISTORY_TICKS`] values of one leg vector, newest first.
#[derive(Debug, Clone, PartialEq)]
pub struct LegHistory {
    ring: [Legs; HISTORY_TICKS],
    newest: usize,
    len: usize,
}

impl Default for LegHistory {
    fn default() -> Self {
        LegHistory {
            ring: [Legs::zeros(); HISTORY_TICKS],
            newest: 0,
            len: 0,
        }
    }
}

impl LegHistory {
    /// Adds this tick's value.
    pub fn push(&mut self, v: Legs) {
        self.newest = (self.newest + 1) % HISTORY_TICKS;
        self.ring[self.newest] = v;
        self.len = (self.len + 1).min(HISTORY_TICKS);
    }

    /// The value pushed `ticks` pushes ago (0: the newest), or the oldest kept when
    /// fewer are kept; `None` when empty.
    pub fn ago(&self, ticks: usize) -> Option<Legs> {
        if self.len == 0 {
            return None;
        }
        let n = ticks.min(self.len - 1);
        Some(self.ring[(self.newest + HISTORY_TICKS - n) % HISTORY_TICKS])
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_by_age_and_the_oldest_stands_in_for_older() {
        let mut h = LegHistory::default();
        assert_eq!(h.ago(0), None);
        for i in 0..(HISTORY_TICKS + 10) {
            h.push(Legs::repeat(i as f64));
        }
        let newest = (HISTORY_TICKS + 9) as f64;
        assert_eq!(h.ago(0), Some(Legs::repeat(newest)));
        assert_eq!(h.ago(3), Some(Legs::repeat(newest - 3.0)));
        let oldest = Legs::repeat(newest - (HISTORY_TICKS - 1) as f64);
        assert_eq!(h.ago(HISTORY_TICKS - 1), Some(oldest));
        assert_eq!(h.ago(10_000), Some(oldest));
        h.clear();
        h.push(Legs::repeat(7.0));
        assert_eq!(h.ago(5), Some(Legs::repeat(7.0)));
    }
}
