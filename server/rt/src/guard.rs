//! Guarded gain changes: after a [`super::Command::SetGains`] the loop watches the legs
//! for a window, and puts the previous gains back by itself if they track badly.
//!
//! Two measures, per leg, on the joint tracking error e = (the command sent at the last
//! tick) − (the length measured now), the drive's following error:
//! - **tracking**: the RMS of e;
//! - **oscillation**: the RMS of e after a first-order high-pass at
//!   `oscillation_cutoff_hz`, the power of the error above that frequency. The track
//!   moves the legs at a few mm/s, so a healthy drive's lag is slow and passes below
//!   the cutoff; a drive or supervisor ringing at its own frequency puts its whole
//!   amplitude above it.
//!
//! Both RMS are exponentially weighted with the time constant `averaging_s`, starting
//! from zero at the change (so a single noisy tick cannot trip them), and the largest
//! leg's is compared with its threshold every tick of the window. Plain arithmetic on
//! fixed arrays: nothing allocates.

use super::gain_set::GainSet;
use feedtrack_control::Legs;
pub use feedtrack_profile::GuardConfig;

/// Which measure passed its threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuardMeasure {
    /// RMS of the tracking error.
    TrackingRms,
    /// RMS of the tracking error above the cutoff.
    OscillationRms,
}

impl GuardMeasure {
    /// The API name.
    pub fn name(self) -> &'static str {
        match self {
            GuardMeasure::TrackingRms => "tracking_error_rms",
            GuardMeasure::OscillationRms => "oscillation_rms",
        }
    }
}

/// Why the guard rolled a change back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rollback {
    /// The gains put back.
    pub gains: GainSet,
    /// The measure that passed.
    pub measure: GuardMeasure,
    /// Its value, m.
    pub value_m: f64,
    /// Its threshold, m.
    pub threshold_m: f64,
    /// The leg (0-based) it was largest on.
    pub leg: usize,
    /// Seconds since the change.
    pub after_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Watch {
    previous: GainSet,
    since_s: f64,
    low_pass: Legs,
    mean_square: Legs,
    mean_square_high: Legs,
    primed: bool,
}

/// The guard: watching one change at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainGuard {
    cfg: GuardConfig,
    watch: Option<Watch>,
}

impl GainGuard {
    /// A guard watching nothing yet.
    pub fn new(cfg: GuardConfig) -> Self {
        GainGuard { cfg, watch: None }
    }

    /// Whether a change is being watched.
    pub fn watching(&self) -> bool {
        self.watch.is_some()
    }

    /// A change from `previous` took effect at `now_s`: watch it. A change during
    /// another's window is watched from now, but rolls back to what was in force before
    /// the first of them: the last gains that passed a watch. Rolling back to the one
    /// just before would restore the very gains under suspicion when an operator
    /// corrects a bad change while the legs still ring from it.
    pub fn arm(&mut self, previous: GainSet, now_s: f64) {
        if !self.cfg.enabled {
            return;
        }
        let known_good = self.watch.map_or(previous, |w| w.previous);
        self.watch = Some(Watch {
            previous: known_good,
            since_s: now_s,
            low_pass: Legs::zeros(),
            mean_square: Legs::zeros(),
            mean_square_high: Legs::zeros(),
            primed: false,
        });
    }

    /// Stops watching (the run ended by a fault or an E-stop: the legs are not the
    /// gains' to judge then).
    pub fn disarm(&mut self) {
        self.watch = None;
    }

    /// One tick: `commanded` is what was sent at the last tick, `measured` what the
    /// legs read now (m). Returns the rollback when a measure passes its threshold;
    /// the watch then ends, as it does at the end of the window.
    pub fn tick(
        &mut self,
        commanded: &Legs,
        measured: &Legs,
        now_s: f64,
        dt: f64,
    ) -> Option<Rollback> {
        let cfg = self.cfg;
        let w = self.watch.as_mut()?;
        let after_s = now_s - w.since_s;
        if after_s > cfg.window_s {
            self.watch = None;
            return None;
        }
        let error = commanded - measured;
        if error.iter().any(|e| !e.is_finite()) {
            // Non-finite legs are the loop's fault to latch, not a measure.
            return None;
        }
        if !w.primed {
            // The high-pass starts at the error as it is, so a steady lag is not a step.
            w.low_pass = error;
            w.primed = true;
        }
        let tau_c = 1.0 / (std::f64::consts::TAU * cfg.oscillation_cutoff_hz);
        let alpha = dt / (tau_c + dt);
        let beta = (dt / cfg.averaging_s).min(1.0);
        let mut worst = (0.0, 0usize, GuardMeasure::TrackingRms, cfg.error_rms_m);
        for i in 0..6 {
            w.low_pass[i] += alpha * (error[i] - w.low_pass[i]);
            let high = error[i] - w.low_pass[i];
            w.mean_square[i] += beta * (error[i] * error[i] - w.mean_square[i]);
            w.mean_square_high[i] += beta * (high * high - w.mean_square_high[i]);
            for (ms, measure, threshold) in [
                (w.mean_square[i], GuardMeasure::TrackingRms, cfg.error_rms_m),
                (
                    w.mean_square_high[i],
                    GuardMeasure::OscillationRms,
                    cfg.oscillation_rms_m,
                ),
            ] {
                let rms = ms.sqrt();
                if rms / threshold > worst.0 / worst.3 {
                    worst = (rms, i, measure, threshold);
                }
            }
        }
        let (value_m, leg, measure, threshold_m) = worst;
        if value_m > threshold_m {
            let gains = w.previous;
            self.watch = None;
            return Some(Rollback {
                gains,
                measure,
                value_m,
                threshold_m,
                leg,
                after_s,
            });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> GainSet {
        let config = feedtrack_control::controller::ControllerConfig::fifty_metre_model();
        GainSet::of(&config, GainSet::table_i_executive())
    }

    fn watch(error: impl Fn(f64) -> f64, seconds: f64) -> Option<Rollback> {
        let mut g = GainGuard::new(GuardConfig::default());
        g.arm(gains(), 0.0);
        let dt = 1e-3;
        let cmd = Legs::repeat(0.7);
        for k in 1..=(seconds / dt) as u64 {
            let t = k as f64 * dt;
            let measured = cmd - Legs::repeat(error(t));
            if let Some(r) = g.tick(&cmd, &measured, t, dt) {
                return Some(r);
            }
        }
        assert!(!g.watching(), "the window has ended");
        None
    }

    #[test]
    fn a_correction_during_a_watch_rolls_back_to_the_last_gains_that_passed_one() {
        let good = gains();
        let mut bad = good;
        bad.executive[0].kp *= 10.0;
        let mut corrected = good;
        corrected.executive[0].kp *= 1.1;
        let mut g = GainGuard::new(GuardConfig::default());
        g.arm(good, 0.0); // good → bad
        g.arm(bad, 0.5); // bad → corrected, while the legs still ring from bad
        let (dt, cmd) = (1e-3, Legs::repeat(0.7));
        let rollback = (501..3000)
            .find_map(|k| {
                let t = k as f64 * dt;
                let ring = Legs::repeat(0.3e-3 * (std::f64::consts::TAU * 20.0 * t).sin());
                g.tick(&cmd, &(cmd - ring), t, dt)
            })
            .expect("rolled back");
        assert_eq!(
            rollback.gains, good,
            "never back to the gains under suspicion"
        );

        // Once a change has passed its window, it is what the next one falls back to.
        let mut g = GainGuard::new(GuardConfig::default());
        g.arm(good, 0.0);
        let quiet = (1..6000).find_map(|k| g.tick(&cmd, &cmd, k as f64 * dt, dt));
        assert_eq!(quiet, None);
        g.arm(corrected, 6.0);
        let rollback = (6001..9000)
            .find_map(|k| {
                let t = k as f64 * dt;
                let ring = Legs::repeat(0.3e-3 * (std::f64::consts::TAU * 20.0 * t).sin());
                g.tick(&cmd, &(cmd - ring), t, dt)
            })
            .expect("rolled back");
        assert_eq!(rollback.gains, corrected);
    }

    #[test]
    fn a_steady_lag_and_encoder_noise_are_kept() {
        // 50 µm of lag and ±0.6 µm of quantisation at 1 kHz.
        let r = watch(|t| 50e-6 + 0.6e-6 * (t * 7919.0).sin().signum(), 6.0);
        assert_eq!(r, None);
    }

    #[test]
    fn a_ringing_leg_is_rolled_back_by_the_oscillation_measure() {
        // 0.3 mm at 20 Hz: small for the tracking RMS threshold, all above the cutoff.
        let r =
            watch(|t| 0.3e-3 * (std::f64::consts::TAU * 20.0 * t).sin(), 6.0).expect("rolled back");
        assert_eq!(r.measure, GuardMeasure::OscillationRms);
        assert!(r.value_m > r.threshold_m);
        assert!(r.after_s < 1.0, "after {} s", r.after_s);
        assert_eq!(r.gains, gains());
    }

    #[test]
    fn a_leg_falling_behind_is_rolled_back_by_the_tracking_measure() {
        // A lag growing at 1 mm/s: slow, so below the cutoff.
        let r = watch(|t| 1e-3 * t, 6.0).expect("rolled back");
        assert_eq!(r.measure, GuardMeasure::TrackingRms);
        assert!(r.after_s < 2.0, "after {} s", r.after_s);
    }

    #[test]
    fn trouble_after_the_window_is_not_the_change_s() {
        let r = watch(|t| if t > 5.5 { 5e-3 } else { 0.0 }, 6.0);
        assert_eq!(r, None);
    }
}
