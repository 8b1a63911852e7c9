//! A message is used only if it is newer than every one used before on its stream: a
//! duplicate, a reordered or a replayed one is dropped and counted, never taken as fresh.
//!
//! "Newer" is the pair (incarnation, sequence number). A sender that restarts has a
//! larger incarnation and counts from 0 again; the gate takes it only when its owner
//! allows restarts (the console allows them while no track runs, so a node that comes
//! back is usable after the fault reset, never in the middle of a run). A message of an
//! older incarnation is a replay and is always refused.
//!
//! A sequence number further ahead than its sender could have counted since the last
//! message taken ([`MAX_JUMP`] plus the bus's bound on a stream's rate per second
//! between them, by the receiver's clock) is refused too: otherwise one forged or
//! corrupt message with a huge number would make every genuine one after it look stale
//! and lock the sender out. The genuine stream goes on being taken.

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
    /// Further ahead than the sender could have counted: drop it, the stream unchanged.
    JumpRefused,
}

/// Sequence numbers a sender may skip at once however little time passed (messages
/// lost in a burst).
pub const MAX_JUMP: u64 = 64;

impl Admission {
    /// Whether the message may be used.
    pub fn is_fresh(self) -> bool {
        matches!(self, Admission::Fresh | Admission::Restarted)
    }
}

/// The gate of one stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreshGate {
    last: Option<(u64, u64)>,
    /// When the newest was taken, s on the receiver's clock.
    last_s: f64,
    /// Messages refused as stale, reordered or replayed.
    pub refused: u64,
    /// Messages of a restarted sender refused while restarts were not allowed.
    pub restart_refused: u64,
    /// Messages that skipped ahead: the sequence numbers never seen (lost on the way).
    pub lost: u64,
    /// Restarts of the sender taken.
    pub restarts: u64,
    /// Messages refused for a sequence number further ahead than possible.
    pub jump_refused: u64,
    /// No sender on the stream counts faster, messages a second.
    max_rate_hz: f64,
}

impl FreshGate {
    /// A gate that has taken nothing yet, for a stream whose sender counts at most
    /// `max_rate_hz` messages a second (`BusConfig::max_stream_rate_hz`).
    pub fn new(max_rate_hz: f64) -> Self {
        FreshGate {
            last: None,
            last_s: 0.0,
            refused: 0,
            restart_refused: 0,
            lost: 0,
            restarts: 0,
            jump_refused: 0,
            max_rate_hz,
        }
    }

    /// Admits or refuses the message numbered `seq` from the sender started at
    /// `incarnation`, heard at `now_s` (the receiver's clock, s); a fresh one is then the
    /// newest. `allow_restart`: whether a larger incarnation may be taken.
    pub fn admit(
        &mut self,
        incarnation: u64,
        seq: u64,
        now_s: f64,
        allow_restart: bool,
    ) -> Admission {
        match self.last {
            None => {
                self.take(incarnation, seq, now_s);
                Admission::Fresh
            }
            Some((inc, last)) if incarnation == inc => {
                if seq <= last {
                    self.refused += 1;
                    Admission::Stale
                } else if seq - last - 1 > self.max_skip(now_s) {
                    self.jump_refused += 1;
                    Admission::JumpRefused
                } else {
                    self.lost += seq - last - 1;
                    self.take(inc, seq, now_s);
                    Admission::Fresh
                }
            }
            Some((inc, _)) if incarnation > inc => {
                if allow_restart {
                    self.restarts += 1;
                    self.take(incarnation, seq, now_s);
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

    /// The newest message taken: its sender's incarnation and sequence number.
    pub fn newest(&self) -> Option<(u64, u64)> {
        self.last
    }

    fn take(&mut self, incarnation: u64, seq: u64, now_s: f64) {
        self.last = Some((incarnation, seq));
        self.last_s = now_s;
    }

    /// The most sequence numbers the sender can have skipped by `now_s`.
    fn max_skip(&self, now_s: f64) -> u64 {
        let elapsed_s = (now_s - self.last_s).max(0.0);
        // Saturating: a gate idle for ages lets its sender jump as far as it likes.
        MAX_JUMP.saturating_add((elapsed_s * self.max_rate_hz).min(u64::MAX as f64 / 2.0) as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::{Admission, FreshGate, MAX_JUMP};

    #[test]
    fn duplicates_and_reordered_messages_are_refused_and_gaps_counted() {
        let mut g = FreshGate::new(4000.0);
        let admitted: Vec<u64> = [5, 6, 6, 8, 7, 9, 3, 12]
            .into_iter()
            .filter(|&s| g.admit(1, s, 0.0, true).is_fresh())
            .collect();
        assert_eq!(admitted, [5, 6, 8, 9, 12]);
        assert_eq!(g.refused, 3); // 6 again, 7 after 8, 3
        assert_eq!(g.lost, 3); // 7 (as it was not there in time), 10, 11
    }

    #[test]
    fn a_restarted_sender_is_taken_only_when_restarts_are_allowed() {
        let mut g = FreshGate::new(4000.0);
        assert!(g.admit(100, 1000, 0.0, false).is_fresh());
        assert_eq!(g.admit(200, 0, 0.0, false), Admission::RestartRefused);
        assert_eq!(g.admit(200, 1, 0.0, false), Admission::RestartRefused);
        assert_eq!(g.restart_refused, 2);
        assert_eq!(g.admit(200, 2, 0.0, true), Admission::Restarted);
        assert_eq!(g.admit(200, 3, 0.0, false), Admission::Fresh);
        assert_eq!(g.restarts, 1);
    }

    #[test]
    fn an_older_incarnation_is_a_replay_even_when_restarts_are_allowed() {
        let mut g = FreshGate::new(4000.0);
        assert!(g.admit(200, 5, 0.0, true).is_fresh());
        assert_eq!(g.admit(100, 9_999, 0.0, true), Admission::Stale);
        assert_eq!(g.refused, 1);
        assert!(g.admit(200, 6, 0.0, true).is_fresh());
    }

    /// A forged or corrupt number far ahead is refused and the genuine stream goes on;
    /// a genuine stream that skips what it could have sent in a lull is taken. Without
    /// the bound the genuine messages after the forged one would all be stale.
    #[test]
    fn a_sequence_jump_beyond_what_the_sender_could_count_is_refused() {
        let mut g = FreshGate::new(4000.0);
        assert!(g.admit(7, 100, 10.0, false).is_fresh());
        assert_eq!(g.admit(7, 1_000_000, 10.001, false), Admission::JumpRefused);
        assert_eq!(
            g.admit(7, 101 + MAX_JUMP + 5, 10.001, false),
            Admission::JumpRefused
        );
        assert_eq!(g.jump_refused, 2);
        let genuine: Vec<u64> = (101..=110)
            .filter(|&s| g.admit(7, s, 10.002, false).is_fresh())
            .collect();
        assert_eq!(genuine, (101..=110).collect::<Vec<_>>());
        // A burst of MAX_JUMP lost at once is taken.
        assert!(g.admit(7, 110 + MAX_JUMP + 1, 10.002, false).is_fresh());
        assert_eq!(g.lost, MAX_JUMP);
        // Two seconds of silence at 4000 a second: up to 8000 more numbers may have gone
        // by.
        let last = 110 + MAX_JUMP + 1;
        assert!(g.admit(7, last + 7_000, 12.002, false).is_fresh());
        assert_eq!(g.jump_refused, 2);
    }

    /// The bound follows the stream's rate: a 10 kHz stream that lost a second's
    /// messages is taken by a gate for four times 10 kHz; a gate for 1 kHz's would lock
    /// that genuine stream out for good.
    #[test]
    fn the_jump_bound_scales_with_the_streams_rate() {
        for (max_rate_hz, taken) in [(40_000.0, true), (4000.0, false)] {
            let mut g = FreshGate::new(max_rate_hz);
            assert!(g.admit(1, 0, 0.0, false).is_fresh());
            let after_lull: Vec<bool> = (0..100)
                .map(|i| {
                    g.admit(1, 10_000 + i, 1.0 + i as f64 * 1e-4, false)
                        .is_fresh()
                })
                .collect();
            assert!(after_lull.iter().all(|&t| t == taken), "{max_rate_hz}");
        }
    }
}
