//! The offset between a node's clock and the console's, estimated from pings as NTP
//! does: the console sends its clock `t0`, the node receives the ping at `t1` and
//! answers at `t2` (its clock), the answer arrives at `t3`. If the two directions take
//! equally long, the node's clock is ahead by `((t1 − t0) + (t2 − t3)) / 2`, within ±
//! half the round trip `(t3 − t0) − (t2 − t1)`. Of the last
//! [`WINDOW`] exchanges the one with the shortest round trip is the least disturbed by
//! queueing, so its offset is the estimate.

/// Exchanges the estimate is chosen from.
pub const WINDOW: usize = 16;

/// One ping exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Exchange {
    /// Round trip, ns.
    pub rtt_ns: u64,
    /// The node's clock minus the console's, ns.
    pub offset_ns: i64,
}

impl Exchange {
    /// The exchange of a ping sent at `t0`, received at `t1` and answered at `t2` (node
    /// clock), the answer received at `t3`; `None` when the times cannot be (a clock
    /// jump: an answer back before the ping left, or sent before it came).
    pub fn of(t0_ns: u64, t1_ns: u64, t2_ns: u64, t3_ns: u64) -> Option<Self> {
        let held = t2_ns.checked_sub(t1_ns)?;
        let rtt_ns = t3_ns.checked_sub(t0_ns)?.checked_sub(held)?;
        let sum = (t1_ns as i128 - t0_ns as i128) + (t2_ns as i128 - t3_ns as i128);
        let offset_ns = i64::try_from(sum / 2).ok()?;
        Some(Exchange { rtt_ns, offset_ns })
    }
}

/// The last [`WINDOW`] exchanges of one node.
#[derive(Debug, Clone, Default)]
pub struct OffsetEstimator {
    /// The node's incarnation the exchanges are with (0: none yet).
    pub incarnation: u64,
    ring: [Option<Exchange>; WINDOW],
    next: usize,
    /// Exchanges taken in all.
    pub count: u64,
}

impl OffsetEstimator {
    /// Adds an exchange.
    pub fn add(&mut self, e: Exchange) {
        self.ring[self.next] = Some(e);
        self.next = (self.next + 1) % WINDOW;
        self.count += 1;
    }

    /// The exchange with the shortest round trip of the window, if any.
    pub fn best(&self) -> Option<Exchange> {
        self.ring.iter().flatten().min_by_key(|e| e.rtt_ns).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_symmetric_path_gives_the_true_offset() {
        // The node's clock is 3 ms ahead; 150 µs each way; the node holds the ping
        // 80 µs before it answers, which must not count as path.
        let t0 = 1_000_000_000u64;
        let t1 = t0 + 150_000 + 3_000_000;
        let t2 = t1 + 80_000;
        let t3 = t0 + 300_000 + 80_000;
        let e = Exchange::of(t0, t1, t2, t3).unwrap();
        assert_eq!(e.rtt_ns, 300_000);
        assert_eq!(e.offset_ns, 3_000_000);
        // A node behind the console gives a negative offset.
        let t1 = t0 + 150_000 - 2_000_000;
        let e = Exchange::of(t0, t1, t1, t0 + 300_000).unwrap();
        assert_eq!(e.offset_ns, -2_000_000);
        assert_eq!(Exchange::of(t3, t1, t2, t0), None);
        assert_eq!(Exchange::of(t0, t2, t1, t3), None);
    }

    #[test]
    fn the_least_queued_exchange_wins_and_old_ones_leave_the_window() {
        let mut est = OffsetEstimator::default();
        // An answer that queued 5 ms on the way back reads 2.5 ms off.
        est.add(Exchange {
            rtt_ns: 5_300_000,
            offset_ns: -2_500_000,
        });
        est.add(Exchange {
            rtt_ns: 300_000,
            offset_ns: 10_000,
        });
        assert_eq!(est.best().unwrap().offset_ns, 10_000);
        for _ in 0..WINDOW {
            est.add(Exchange {
                rtt_ns: 400_000,
                offset_ns: 20_000,
            });
        }
        assert_eq!(est.best().unwrap().offset_ns, 20_000);
        assert_eq!(est.count, WINDOW as u64 + 2);
    }
}
