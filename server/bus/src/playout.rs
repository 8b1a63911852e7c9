//! When a node hands a leg command to its drives: at the step its tick falls due, a
//! fixed margin after the earliest such commands have been seen to arrive, not when it
//! happens to arrive.
//!
//! The drives derive velocity and acceleration feed-forward from successive set-points,
//! one per step. A bus delivers in bursts: after a node's step ran late, or the console
//! caught up after a stall, several commands wait at once. Taking the newest of them in
//! one step puts several ticks of motion into one period, a velocity and acceleration
//! spike that saturates the drive; under CPU load these kicks started limit cycles of a
//! leg that tripped the following-error interlock (docs/PERFORMANCE.md, "Device bus").
//! Played at their ticks, the drives see the console's command sequence as a built-in
//! plant does, a constant delay later; the console's lag compensation knows the delay
//! from the tick each reading answers.
//!
//! A command that is late is extrapolated from the two before it for a few ticks, so
//! the drives keep moving at the commanded velocity, within the stroke; past that the
//! drives hold the last set-point, and the console's link watchdog decides.
//!
//! Fixed size after construction: nothing here allocates per step.

use std::collections::VecDeque;

/// Commands kept waiting for their tick: far more than a margin of a few ticks needs.
pub const PENDING: usize = 256;

/// How much the arrival offset may rise per command heard, ticks: clocks of two
/// computers drift by tens of ppm, 100 ppm is 1e-4 ticks per tick.
const OFFSET_RISE_PER_COMMAND: f64 = 1e-4;

/// A leg command as the plant thread holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The console tick that computed it.
    pub tick: u64,
    /// Leg lengths, m.
    pub lengths_m: [f64; 6],
}

/// What a step hands to the drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Played {
    /// The set-points.
    pub command: Command,
    /// Whether they are an extrapolation to `command.tick` (the console's command of that
    /// tick was late).
    pub extrapolated: bool,
}

/// How a node plays its leg commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayoutConfig {
    /// The node's step and the console's tick, s (the profile's control period).
    pub period_s: f64,
    /// How long after the earliest arrivals a command is due, s.
    pub margin_s: f64,
    /// Late commands are extrapolated for at most this many ticks.
    pub max_extrapolate_ticks: u64,
    /// Stroke of the legs, m: an extrapolation stays within it.
    pub min_length_m: f64,
    /// See `min_length_m`.
    pub max_length_m: f64,
}

/// Counters of one node's playout.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlayoutStats {
    /// Commands played at their tick.
    pub played: u64,
    /// Steps whose command was late and extrapolated.
    pub extrapolated: u64,
    /// Steps that held the last set-point (no command yet, or late beyond the
    /// extrapolation).
    pub held: u64,
    /// Commands dropped because the pending queue was full.
    pub dropped: u64,
    /// Commands superseded by a newer one due at the same step (a step that came
    /// after its due time).
    pub skipped: u64,
}

/// The leg commands of one console, played at their ticks.
#[derive(Debug)]
pub struct Playout {
    config: PlayoutConfig,
    period_ns: f64,
    margin_ticks: f64,
    /// The earliest (arrival step − tick) seen, with a slow rise for clock drift.
    offset: Option<f64>,
    pending: VecDeque<Command>,
    last: Option<Command>,
    before_last: Option<Command>,
    /// Counters.
    pub stats: PlayoutStats,
}

impl Playout {
    /// An empty playout.
    pub fn new(config: PlayoutConfig) -> Playout {
        Playout {
            config,
            period_ns: config.period_s * 1e9,
            margin_ticks: config.margin_s / config.period_s,
            offset: None,
            pending: VecDeque::with_capacity(PENDING),
            last: None,
            before_last: None,
            stats: PlayoutStats::default(),
        }
    }

    /// A command heard at `heard_ns` on this node's clock, whose step 0 was due at
    /// `epoch_ns`. Commands come in tick order (the fresh gate drops the others).
    pub fn heard(&mut self, command: Command, heard_ns: u64, epoch_ns: u64) {
        let arrival_step = (heard_ns as f64 - epoch_ns as f64) / self.period_ns;
        let offset = arrival_step - command.tick as f64;
        self.offset = Some(match self.offset {
            Some(o) => (o + OFFSET_RISE_PER_COMMAND).min(offset),
            None => offset,
        });
        if self.pending.len() == PENDING {
            self.pending.pop_front();
            self.stats.dropped += 1;
        }
        self.pending.push_back(command);
    }

    /// A console that restarted counts its ticks from 0 again: forget everything.
    pub fn restart(&mut self) {
        self.offset = None;
        self.pending.clear();
        self.last = None;
        self.before_last = None;
    }

    /// The newest tick due at `step`, once a command has been heard.
    pub fn due(&self, step: u64) -> Option<u64> {
        let due = (step as f64 - self.offset? - self.margin_ticks).floor();
        (due >= 0.0).then_some(due as u64)
    }

    /// What the drives take at `step`; `None`: they hold the last set-point.
    pub fn step(&mut self, step: u64) -> Option<Played> {
        let Some(due) = self.due(step) else {
            self.stats.held += 1;
            return None;
        };
        let mut newest = None;
        while let Some(c) = self.pending.front().copied()
            && c.tick <= due
        {
            self.pending.pop_front();
            if newest.is_some() {
                self.stats.skipped += 1;
            }
            newest = Some(c);
        }
        if let Some(c) = newest {
            self.before_last = self.last.replace(c);
            self.stats.played += 1;
            return Some(Played {
                command: c,
                extrapolated: false,
            });
        }
        match self.extrapolate(due) {
            Some(command) => {
                self.stats.extrapolated += 1;
                Some(Played {
                    command,
                    extrapolated: true,
                })
            }
            None => {
                self.stats.held += 1;
                None
            }
        }
    }

    /// The last two commands' velocity carried on to `tick`, within the stroke.
    fn extrapolate(&self, tick: u64) -> Option<Command> {
        let (last, before) = (self.last?, self.before_last?);
        let ahead = tick.checked_sub(last.tick)?;
        if ahead == 0 || ahead > self.config.max_extrapolate_ticks || last.tick <= before.tick {
            return None;
        }
        let per_tick = 1.0 / (last.tick - before.tick) as f64;
        let (lo, hi) = (self.config.min_length_m, self.config.max_length_m);
        let lengths_m = std::array::from_fn(|i| {
            let v = (last.lengths_m[i] - before.lengths_m[i]) * per_tick;
            (last.lengths_m[i] + v * ahead as f64).clamp(lo, hi)
        });
        Some(Command { tick, lengths_m })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn config() -> PlayoutConfig {
        PlayoutConfig {
            period_s: 1e-3,
            margin_s: 1e-3,
            max_extrapolate_ticks: 5,
            min_length_m: 0.0,
            max_length_m: 1.0,
        }
    }

    /// A ramp of 1 µm per tick from 0.5 m.
    fn ramp(tick: u64) -> Command {
        Command {
            tick,
            lengths_m: [0.5 + tick as f64 * 1e-6; 6],
        }
    }

    #[test]
    fn a_burst_is_played_one_command_per_step_at_its_tick() {
        let mut p = Playout::new(config());
        let epoch = 1_000 * MS;
        // Ticks 0..10 are computed 0.3 ms into each step of the node's clock; the first
        // three arrive on time, the next seven together 8 ms late.
        for t in 0..3 {
            p.heard(ramp(t), epoch + t * MS + 300_000, epoch);
        }
        let mut played = Vec::new();
        for step in 0..12 {
            if step == 10 {
                for t in 3..10 {
                    p.heard(ramp(t), epoch + 10 * MS + 300_000, epoch);
                }
            }
            played.push(p.step(step));
        }
        // Due one margin after the earliest arrival: tick t at step t + 2 (0.3 ms plus
        // 1 ms, rounded up to a step).
        assert_eq!(played[0], None);
        assert_eq!(played[1], None);
        for (step, c) in played.iter().enumerate().take(5).skip(2) {
            let c = c.unwrap();
            assert_eq!(c.command, ramp(step as u64 - 2));
            assert!(!c.extrapolated);
        }
        // Ticks 3..7 were late: extrapolated along the ramp, exactly.
        for (step, c) in played.iter().enumerate().take(10).skip(5) {
            let c = c.unwrap();
            assert!(c.extrapolated, "step {step}");
            assert_eq!(c.command.tick, step as u64 - 2);
            for (a, b) in c
                .command
                .lengths_m
                .iter()
                .zip(ramp(step as u64 - 2).lengths_m)
            {
                assert!((a - b).abs() < 1e-12);
            }
        }
        // Then the burst: the command due now, the ones it supersedes skipped, not
        // played in one step each after their time.
        let c = played[10].unwrap();
        assert_eq!(c.command, ramp(8));
        assert!(!c.extrapolated);
        assert_eq!(played[11].unwrap().command, ramp(9));
        assert_eq!(p.stats.skipped, 5);
        assert_eq!(p.stats.extrapolated, 5);
    }

    #[test]
    fn a_step_that_runs_late_takes_the_commands_of_its_own_tick() {
        // The node stalled: steps 5..15 run back to back at 15 ms, but every command
        // arrived on time and waits; each late step takes its own tick's command.
        let mut p = Playout::new(config());
        let epoch = 0;
        for t in 0..14 {
            p.heard(ramp(t), t * MS + 100_000, epoch);
        }
        for step in 2..16 {
            let c = p.step(step).unwrap();
            assert_eq!(c.command, ramp(step - 2), "step {step}");
        }
        assert_eq!(p.stats.skipped, 0);
    }

    #[test]
    fn extrapolation_stops_after_its_horizon_and_at_the_stroke() {
        let mut c = config();
        c.max_length_m = 0.5 + 4.5e-6;
        let mut p = Playout::new(c);
        p.heard(ramp(0), 100_000, 0);
        p.heard(ramp(1), MS + 100_000, 0);
        assert!(p.step(1).is_none(), "nothing due yet");
        assert_eq!(p.step(2).unwrap().command, ramp(0));
        assert_eq!(p.step(3).unwrap().command, ramp(1));
        // Ticks 2..6 extrapolated, clamped to the stroke from tick 5 (4.5 µm above
        // 0.5 m); beyond five ticks the drives hold.
        let lengths: Vec<f64> = (4..=8)
            .map(|s| p.step(s).unwrap().command.lengths_m[0])
            .collect();
        assert!((lengths[0] - ramp(2).lengths_m[0]).abs() < 1e-12);
        assert!((lengths[2] - ramp(4).lengths_m[0]).abs() < 1e-12);
        assert_eq!(lengths[3], 0.5 + 4.5e-6);
        assert_eq!(lengths[4], 0.5 + 4.5e-6);
        assert_eq!(p.step(9), None);
        assert_eq!(p.stats.held, 2);
    }

    #[test]
    fn the_arrival_offset_follows_the_earliest_commands_and_a_restarted_console() {
        let mut p = Playout::new(config());
        // A late first command sets the offset; an earlier one lowers it at once.
        p.heard(ramp(0), 5 * MS, 0);
        assert_eq!(p.due(7), Some(1));
        p.heard(ramp(1), MS + 200_000, 0);
        assert_eq!(p.due(7), Some(5));
        // Late arrivals raise it only by the drift allowance.
        for t in 2..1002 {
            p.heard(ramp(t), (t + 30) * MS, 0);
        }
        assert_eq!(p.due(1007), Some(1005));
        // A new console starts from tick 0 at a later time.
        p.restart();
        assert_eq!(p.due(5000), None);
        p.heard(ramp(0), 4000 * MS, 0);
        assert_eq!(p.due(4002), Some(1));
        assert_eq!(p.step(4002).unwrap().command, ramp(0));
    }
}
