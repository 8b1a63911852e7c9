//! A message is used only if it is newer than every one used before on its stream: a
//! duplicate, a reordered or a replayed one is dropped and counted, never taken as fresh.
//!
//! "Newer" is the pair (incarnation, sequence number). A sender that restarts has a
//! larger incarnation and counts from 0 again; the gate takes it only when its owner
//! allows restarts (the console allows them while no track runs, so a node that comes
//! back is usable after the fault reset, never in the middle of a run). A message of an
//! older incarnation is a replay and is always refused.

/// What the gate made of one message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admission {
    /// Newer than everything before: use it.
    Fresh,
    /// The first message of a restarted sender, taken (restarts were allowed).
    Restarted,
    /// A duplicate, reordered or replayed message: drop it.
    Stale,
    /// A restarted sender while restarts are not allowed: drop it; the sender is alive.
    RestartRefused,
}

impl Admission {
    /// Whether the message may be used.
    pub fn is_fresh(self) -> bool {
        matches!(self, Admission::Fresh | Admission::Restarted)
    }
}

/// The gate of one stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FreshGate {
    last: Option<(u64, u64)>,
    /// Messages refused as stale, reordered or replayed.
    pub refused: u64,
    /// Messages of a restarted sender refused while restarts were not allowed.
    pub restart_refused: u64,
    /// Messages that skipped ahead: the sequence numbers never seen (lost on the way).
    pub lost: u64,
    /// Restarts of the sender taken.
    pub restarts: u64,
}

impl FreshGate {
    /// Admits or refuses the message numbered `seq` from the sender started at
    /// `incarnation`; a fresh one is then the newest. `allow_restart`: whether a larger
    /// incarnation may be taken.
    pub fn admit(&mut self, incarnation: u64, seq: u64, allow_restart: bool) -> Admission {
        match self.last {
            None => {
                self.last = Some((incarnation, seq));
                Admission::Fresh
            }
            Some((inc, last)) if incarnation == inc => {
                if seq <= last {
                    self.refused += 1;
                    Admission::Stale
                } else {
                    self.lost += seq - last - 1;
                    self.last = Some((inc, seq));
                    Admission::Fresh
                }
            }
            Some((inc, _)) if incarnation > inc => {
                if allow_restart {
                    self.restarts += 1;
                    self.last = Some((incarnation, seq));
                    Admission::Restarted
                } else {
                    self.restart_refused += 1;
                    Admission::RestartRefused
                }
            }
            Some(_) => {
                self.refused += 1;
                Admission::Stale
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Admission, FreshGate};

    #[test]
    fn duplicates_and_reordered_messages_are_refused_and_gaps_counted() {
        let mut g = FreshGate::default();
        let admitted: Vec<u64> = [5, 6, 6, 8, 7, 9, 3, 12]
            .into_iter()
            .filter(|&s| g.admit(1, s, true).is_fresh())
            .collect();
        assert_eq!(admitted, [5, 6, 8, 9, 12]);
        assert_eq!(g.refused, 3); // 6 again, 7 after 8, 3
        assert_eq!(g.lost, 3); // 7 (as it was not there in time), 10, 11
    }

    #[test]
    fn a_restarted_sender_is_taken_only_when_restarts_are_allowed() {
        let mut g = FreshGate::default();
        assert!(g.admit(100, 1000, false).is_fresh());
        assert_eq!(g.admit(200, 0, false), Admission::RestartRefused);
        assert_eq!(g.admit(200, 1, false), Admission::RestartRefused);
        assert_eq!(g.restart_refused, 2);
        assert_eq!(g.admit(200, 2, true), Admission::Restarted);
        assert_eq!(g.admit(200, 3, false), Admission::Fresh);
        assert_eq!(g.restarts, 1);
    }

    #[test]
    fn an_older_incarnation_is_a_replay_even_when_restarts_are_allowed() {
        let mut g = FreshGate::default();
        assert!(g.admit(200, 5, true).is_fresh());
        assert_eq!(g.admit(100, 9_999, true), Admission::Stale);
        assert_eq!(g.refused, 1);
        assert!(g.admit(200, 6, true).is_fresh());
    }
}
