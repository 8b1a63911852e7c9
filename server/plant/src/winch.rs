//! The six winches: AC servo drives in position mode turning the drums through the
//! reducer.
//!
//! The winch driver turns each commanded unstretched length into encoder counts on the
//! *model* drum radius; the drive's position loop (gain `Kp`, with velocity
//! feed-forward of the command's own rate) asks its velocity loop (first order, time
//! constant `τ`) for a speed, limited to the motor's rated speed and to the cable
//! acceleration limit. The cable actually paid out is the drum angle times the *true*
//! pitch radius, which is where the drum-radius calibration error enters. The drive
//! sees its position only through the ×4-decoded encoder.

use feedtrack_control::cable_robot::CABLES;

use crate::config::WinchConfig;
use crate::faults::Effects;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Winches {
    config: WinchConfig,
    metres_per_count: f64,
    max_counts_per_s: f64,
    max_counts_per_s2: f64,
    true_metres_per_count: f64,
    /// Command at homing, m (the counts' zero).
    zero_command_m: [f64; CABLES],
    /// Total unstretched cable paid out from the drum at homing, m.
    zero_paid_m: [f64; CABLES],
    target_counts: [f64; CABLES],
    target_rate: [f64; CABLES],
    last_command_time_s: Option<f64>,
    /// Motor position in counts (continuous; the encoder reads its floor).
    position: [f64; CABLES],
    /// Motor speed, counts/s.
    speed: [f64; CABLES],
    /// Cable slipped off the drum (injected), m, positive paying out.
    slipped_m: [f64; CABLES],
}

impl Winches {
    /// Winches homed holding `command_m` (m), with `paid_m` (m) of unstretched cable
    /// then out between drum and cabin, and `drum_radius_ratio` = true / model.
    pub(crate) fn new(
        config: &WinchConfig,
        command_m: &[f64; CABLES],
        paid_m: &[f64; CABLES],
        drum_radius_ratio: f64,
    ) -> Self {
        let mpc = config.metres_per_count();
        Winches {
            config: *config,
            metres_per_count: mpc,
            max_counts_per_s: config.max_speed_m_per_s() / mpc,
            max_counts_per_s2: config.max_acceleration_m_per_s2 / mpc,
            true_metres_per_count: mpc * drum_radius_ratio,
            zero_command_m: *command_m,
            zero_paid_m: *paid_m,
            target_counts: [0.0; CABLES],
            target_rate: [0.0; CABLES],
            last_command_time_s: None,
            position: [0.0; CABLES],
            speed: [0.0; CABLES],
            slipped_m: [0.0; CABLES],
        }
    }

    /// A new set of position commands (m) at time `t_s`.
    pub(crate) fn command(&mut self, command_m: &[f64; CABLES], t_s: f64) {
        let interval = self
            .last_command_time_s
            .map(|last| t_s - last)
            .filter(|&d| d > 0.0);
        for k in 0..CABLES {
            // The pulse card sends whole pulses.
            let counts = ((command_m[k] - self.zero_command_m[k]) / self.metres_per_count).round();
            self.target_rate[k] = match interval {
                Some(d) => (counts - self.target_counts[k]) / d,
                None => 0.0,
            };
            self.target_counts[k] = counts;
        }
        self.last_command_time_s = Some(t_s);
    }

    /// Advances the drives by `h` (s), under the injected faults `effects`.
    pub(crate) fn step(&mut self, h: f64, effects: &Effects) {
        let c = &self.config;
        let lag = 1.0 - (-h / c.velocity_time_constant_s).exp();
        let max_dv = self.max_counts_per_s2 * h;
        for k in 0..CABLES {
            self.slipped_m[k] += effects.winch_slip_m_per_s[k] * h;
            if effects.winch_stopped[k] {
                self.speed[k] = 0.0;
                continue;
            }
            let measured = self.position[k].floor();
            let error = self.target_counts[k] - measured;
            // The proportional demand, capped by the speed from which the drive can
            // still brake to the target at its acceleration limit (no overshoot on
            // long moves).
            let braking = (2.0 * self.max_counts_per_s2 * error.abs()).sqrt();
            let feedback = error.signum() * (c.position_gain_per_s * error.abs()).min(braking);
            let wanted = (feedback + c.velocity_feed_forward * self.target_rate[k])
                .clamp(-self.max_counts_per_s, self.max_counts_per_s);
            let dv = ((wanted - self.speed[k]) * lag).clamp(-max_dv, max_dv);
            let v0 = self.speed[k];
            self.speed[k] = (v0 + dv).clamp(-self.max_counts_per_s, self.max_counts_per_s);
            self.position[k] += 0.5 * (v0 + self.speed[k]) * h;
        }
    }

    /// Unstretched cable paid out between drum and cabin, m.
    pub(crate) fn paid_out_m(&self) -> [f64; CABLES] {
        std::array::from_fn(|k| {
            self.zero_paid_m[k] + self.position[k] * self.true_metres_per_count + self.slipped_m[k]
        })
    }

    /// Cable speeds, m/s (true drum).
    pub(crate) fn speeds_m_per_s(&self) -> [f64; CABLES] {
        std::array::from_fn(|k| self.speed[k] * self.true_metres_per_count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_move_is_speed_limited_and_arrives_within_a_count() {
        let config = WinchConfig::fifty_metre_model();
        let mut w = Winches::new(&config, &[20.0; CABLES], &[40.0; CABLES], 1.0);
        let mut target = [20.0; CABLES];
        target[2] = 21.0;
        w.command(&target, 0.0);
        let mut top = 0.0f64;
        let mut furthest = 0.0f64;
        for _ in 0..4000 {
            w.step(1e-3, &Effects::default());
            top = top.max(w.speeds_m_per_s()[2].abs());
            furthest = furthest.max(w.paid_out_m()[2]);
        }
        // The 5 ms velocity loop lags the braking curve a little.
        assert!(furthest - 41.0 < 5e-4, "overshoot {} m", furthest - 41.0);
        let max = config.max_speed_m_per_s();
        assert!((max - 0.698).abs() < 1e-3, "{max}");
        assert!(
            top <= max * (1.0 + 1e-12) && top > 0.99 * max,
            "top speed {top}"
        );
        let paid = w.paid_out_m();
        assert!(
            (paid[2] - 41.0).abs() < 2.0 * config.metres_per_count(),
            "{}",
            paid[2] - 41.0
        );
        assert!((paid[0] - 40.0).abs() < 1e-12);
    }

    #[test]
    fn a_wrong_drum_radius_scales_the_move() {
        let config = WinchConfig::fifty_metre_model();
        let mut w = Winches::new(&config, &[20.0; CABLES], &[40.0; CABLES], 1.01);
        w.command(&[20.1; CABLES], 0.0);
        for _ in 0..3000 {
            w.step(1e-3, &Effects::default());
        }
        assert!((w.paid_out_m()[0] - 40.101).abs() < 1e-5);
    }
}
