//! A message is used only if it is newer than every one used before on its stream: a
//! duplicate, a reordered or a replayed one is dropped and counted, never taken as fresh.
//! A sender that restarts counts from 0 again; it is taken back only through
//! [`FreshGate::reset`], for a fault reset to call: a node that comes back is usable
//! again after a reset, not before.

/// The gate of one stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FreshGate {
    last: Option<u64>,
    /// Messages refused as stale or reordered.
    pub refused: u64,
    /// Messages that skipped ahead: the sequence numbers never seen (lost on the way).
    pub lost: u64,
}

impl FreshGate {
    /// Whether the message numbered `seq` is fresh; it is then the newest.
    pub fn admit(&mut self, seq: u64) -> bool {
        match self.last {
            Some(last) if seq <= last => {
                self.refused += 1;
                false
            }
            Some(last) => {
                self.lost += seq - last - 1;
                self.last = Some(seq);
                true
            }
            None => {
                self.last = Some(seq);
                true
            }
        }
    }

    /// Forgets the newest number: the next message is fresh whatever its number.
    pub fn reset(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::FreshGate;

    #[test]
    fn duplicates_and_reordered_messages_are_refused_and_gaps_counted() {
        let mut g = FreshGate::default();
        let admitted: Vec<u64> = [5, 6, 6, 8, 7, 9, 3, 12]
            .into_iter()
            .filter(|&s| g.admit(s))
            .collect();
        assert_eq!(admitted, [5, 6, 8, 9, 12]);
        assert_eq!(g.refused, 3); // 6 again, 7 after 8, 3
        assert_eq!(g.lost, 3); // 7 (as it was not there in time), 10, 11
    }

    #[test]
    fn a_restarted_sender_is_taken_back_only_after_a_reset() {
        let mut g = FreshGate::default();
        assert!(g.admit(1000));
        assert!(!g.admit(0), "a restart looks like a replay until reset");
        g.reset();
        assert!(g.admit(0));
        assert!(g.admit(1));
    }
}
