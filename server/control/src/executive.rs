//! The executive level: each actuator's digital PID filter with velocity and
//! acceleration feed-forward, as a motion controller runs it (paper §5, Table I).
//!
//! The paper's gains are those of a MEI SynqNet controller, whose filter takes the
//! position error in encoder counts and puts out DAC counts, with `kd` multiplying the
//! error's change over one servo sample. [`ServoScaling`] says how those units map to SI,
//! so that Table I can drive a simulated leg, and the output here is a thrust in newtons.
//!
//! # The filter, per servo sample
//! With `e` the position error (counts), `Δe` its change since the last sample, `Σe` the
//! error summed over samples, `v` and `a` the commanded velocity (counts/sample) and
//! acceleration (counts/sample²):
//!
//! `dac = g·(kp·e + kd·Δe + ki·Σe/2^s + kvff·v + kaff·a)`, saturated at ±32 767, and
//! `thrust = dac · 2670 N / 32 767`.
//!
//! # The scaling, and why
//! - encoder 8192 counts per 5 mm; DAC ±32 767 ↔ ±2670 N (the actuator's maximum thrust);
//! - servo period 0.5 ms (2 kHz);
//! - output gain g = 8 (a motion controller's output scale or shift), chosen so that on
//!   the assumed leg Table I gives well-damped poles: in the continuous approximation
//!   `ζ = (kd_si + b)/(2√(kp_si·m))` is 0.69, 0.55, 0.84, 0.67 for rows (60, 250),
//!   (60, 200), (40, 250), (40, 200), at 104 Hz and 85 Hz;
//! - integrator shift s = 8 (Σe/256), which puts the integrator's corner
//!   `ki/(2^s·kp·T)` at 13–20 rad/s, far below the loop's 530–650 rad/s, and a limit of
//!   20 % of full scale (534 N), enough for the leg's share of the platform weight;
//! - the assumed leg ([`ASSUMED_MASS`], [`ASSUMED_FRICTION`]): the actuator's motor inertia
//!   seen through the 5 mm screw lead is of order 150 kg, far above the 5.5 kg actuator and
//!   its share of the 37.3 kg platform; viscous friction 1000 N·s/m.
//!
//! The ratio kd/kp of Table I (3.3 to 6.3 samples) puts the PD zero below the closed
//! loop's natural frequency, and `kd·Δe` kicks on a step of the command: a bare 10 µm
//! step overshoots by 18–43 % (settling within 2 % in 5.5–9 ms) even with these damped
//! poles. Commands pass through [`crate::limits`] first, and a shaped 5 mm step with
//! feed-forward overshoots by less than 0.5 %. With the matched feed-forward a 5 mm/s ramp
//! or a 1 mm, 0.5 Hz sine is followed to well under 0.01 µm, on a 120 kg, 600 N·s/m leg to
//! 0.02–0.04 µm, without feed-forward to 0.05–0.12 µm: all far below one encoder count
//! (0.61 µm), which then dominates.

/// Effective mass of a leg (kg) the default scaling and feed-forward assume.
pub const ASSUMED_MASS: f64 = 150.0;

/// Viscous friction of a leg (N·s/m) the default feed-forward assumes.
pub const ASSUMED_FRICTION: f64 = 1000.0;

/// Full scale of the DAC output (counts).
pub const DAC_FULL_SCALE: f64 = 32_767.0;

/// How the motion controller's units map to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoScaling {
    /// Encoder counts per metre of leg travel (counts/m).
    pub counts_per_metre: f64,
    /// Thrust per DAC count (N/count).
    pub newtons_per_dac: f64,
    /// Servo sample period (s).
    pub period: f64,
    /// Output gain g applied to the filter sum (dimensionless).
    pub output_gain: f64,
    /// Integrator shift s: the error sum is divided by 2^s (dimensionless).
    pub integrator_shift: u8,
    /// Largest magnitude of the integrator's contribution to the output (DAC counts).
    pub integrator_limit: f64,
}

impl Default for ServoScaling {
    /// The scaling described in the module documentation.
    fn default() -> Self {
        Self {
            counts_per_metre: 8192.0 / 0.005,
            newtons_per_dac: 2670.0 / DAC_FULL_SCALE,
            period: 0.5e-3,
            output_gain: 8.0,
            integrator_shift: 8,
            integrator_limit: 0.2 * DAC_FULL_SCALE,
        }
    }
}

impl ServoScaling {
    /// Newtons of thrust per metre of error for a filter gain of 1 (N/m).
    pub fn stiffness_per_unit(&self) -> f64 {
        self.output_gain * self.newtons_per_dac * self.counts_per_metre
    }

    /// The thrust limit (N).
    pub fn max_thrust(&self) -> f64 {
        DAC_FULL_SCALE * self.newtons_per_dac
    }
}

/// Gains of one leg's filter, in the motion controller's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoGains {
    /// Proportional gain (DAC counts per count of error, before the output gain).
    pub kp: f64,
    /// Integral gain (DAC counts per 2^s counts·samples of summed error).
    pub ki: f64,
    /// Derivative gain (DAC counts per count of error change over one sample).
    pub kd: f64,
    /// Velocity feed-forward (DAC counts per count/sample of commanded velocity).
    pub kvff: f64,
    /// Acceleration feed-forward (DAC counts per count/sample² of commanded acceleration).
    pub kaff: f64,
}

/// The paper's Table I (kp, ki, kd) for legs 1 to 6.
pub const TABLE_I: [(f64, f64, f64); 6] = [
    (60.0, 100.0, 250.0),
    (60.0, 100.0, 200.0),
    (40.0, 100.0, 250.0),
    (40.0, 100.0, 200.0),
    (40.0, 100.0, 250.0),
    (40.0, 100.0, 200.0),
];

impl ServoGains {
    /// Table I's gains for leg `index` (0-based, 0..6), with feed-forward matched to the
    /// assumed leg under `scaling`. Panics if `index` is not below 6.
    pub fn table_i(index: usize, scaling: &ServoScaling) -> Self {
        let (kp, ki, kd) = TABLE_I[index];
        let (kvff, kaff) = matched_feed_forward(ASSUMED_MASS, ASSUMED_FRICTION, scaling);
        Self {
            kp,
            ki,
            kd,
            kvff,
            kaff,
        }
    }

    /// The same gains without feed-forward.
    pub fn without_feed_forward(self) -> Self {
        Self {
            kvff: 0.0,
            kaff: 0.0,
            ..self
        }
    }
}

/// Feed-forward gains (kvff, kaff) that supply the thrust a leg of `mass` (kg) with viscous
/// `friction` (N·s/m) needs to follow the command by itself, so the PID only corrects.
pub fn matched_feed_forward(mass: f64, friction: f64, scaling: &ServoScaling) -> (f64, f64) {
    let k = scaling.stiffness_per_unit();
    let t = scaling.period;
    (friction / (k * t), mass / (k * t * t))
}

/// One leg's executive servo filter. Cheap to copy, allocation-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecutiveServo {
    gains: ServoGains,
    scaling: ServoScaling,
    sum: f64,
    last_error: Option<f64>,
}

impl ExecutiveServo {
    /// A filter with the given gains and scaling, with an empty integrator.
    pub fn new(gains: ServoGains, scaling: ServoScaling) -> Self {
        Self {
            gains,
            scaling,
            sum: 0.0,
            last_error: None,
        }
    }

    /// Runs one servo sample and returns the thrust (N, within ± the thrust limit), from
    /// the commanded position (m), velocity (m/s) and acceleration (m/s²) and the measured
    /// position (m). The first sample after construction or [`reset`](Self::reset) has no
    /// error change to differentiate. The plant model quantises the encoder, not this filter.
    #[inline]
    pub fn update(
        &mut self,
        position: f64,
        velocity: f64,
        acceleration: f64,
        measured: f64,
    ) -> f64 {
        let s = &self.scaling;
        let g = &self.gains;
        let c = s.counts_per_metre;
        let e = (position - measured) * c;
        let de = self.last_error.map_or(0.0, |last| e - last);
        self.last_error = Some(e);

        let scale = 0.5f64.powi(s.integrator_shift as i32);
        // Anti-windup: the sum is held where its contribution meets the limit.
        if g.ki > 0.0 {
            let max_sum = s.integrator_limit / (s.output_gain * g.ki * scale);
            self.sum = (self.sum + e).clamp(-max_sum, max_sum);
        }
        let v = velocity * c * s.period;
        let a = acceleration * c * s.period * s.period;
        let filter = g.kp * e + g.kd * de + g.ki * self.sum * scale + g.kvff * v + g.kaff * a;
        let dac = (s.output_gain * filter).clamp(-DAC_FULL_SCALE, DAC_FULL_SCALE);
        dac * s.newtons_per_dac
    }

    /// Empties the integrator and forgets the last error (e.g. on enabling the drive).
    pub fn reset(&mut self) {
        self.sum = 0.0;
        self.last_error = None;
    }

    /// The gains in use.
    pub fn gains(&self) -> &ServoGains {
        &self.gains
    }

    /// Replaces the gains, keeping the integrator and error history.
    pub fn set_gains(&mut self, gains: ServoGains) {
        self.gains = gains;
    }

    /// The scaling in use.
    pub fn scaling(&self) -> &ServoScaling {
        &self.scaling
    }

    /// The integrator's present contribution to the thrust (N).
    pub fn integral_thrust(&self) -> f64 {
        let s = &self.scaling;
        s.output_gain
            * self.gains.ki
            * self.sum
            * 0.5f64.powi(s.integrator_shift as i32)
            * s.newtons_per_dac
    }
}

#[cfg(test)]
mod tests;
