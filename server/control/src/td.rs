//! Han's nonlinear tracking differentiator (paper §3, Eqs. 5–8) and two of them in
//! series for value, velocity and acceleration of a sampled signal.
//!
//! The discrete differentiator follows a signal `r` with two states: `x1` tracks `r`
//! and `x2` tracks its derivative. Each sample
//! `x1 ← x1 + h·x2`, `x2 ← x2 + h·fst(x1 − r, x2, δ, h0)` (Eq. 5), where [`fst`] is the
//! time-optimal feedback of a double integrator whose acceleration is bounded by δ.
//!
//! Two deliberate departures from the paper, both argued in docs/CONTROL.md:
//! - the filter factor `h0` is its own parameter (h0 ≥ h). Near the signal, the
//!   differentiator is linear with a double pole at `1 − h/h0`: with `h0 = h` it is a
//!   two-step dead-beat difference that filters nothing, larger `h0` trades noise for lag;
//! - the states start on the first sample (`x1 = r`, `x2 = 0`) instead of at zero, so a
//!   leg that is 0.7 m long does not start with a 0.7 m transient.
//!
//! # Default parameters for a cabin leg sampled at 330 Hz
//! [`TdParams::cabin_leg`] and [`TdParams::cabin_leg_rate`] (SI: metres, m/s², m/s³) were
//! chosen by measurement (`cargo run --release --example td_noise`): 0.01 mm white
//! Gaussian noise at h = 1/330 s; "sway error" is the RMS velocity error, noise and lag
//! together, on a 20 mm, 0.2 Hz sinusoid carrying that noise.
//!
//! | h0 | velocity noise | acceleration noise (two in series) | lag behind a ramp | sway error |
//! | --- | --- | --- | --- | --- |
//! | backward difference | 4.66 mm/s | — | h/2 | — |
//! | h | 4.66 mm/s | 0.61 m/s² | h (3.0 ms) | 4.67 mm/s |
//! | 2h | 0.90 mm/s | 0.088 m/s² | 3h (9.1 ms) | 0.93 mm/s |
//! | 3h | 0.42 mm/s | 0.021 m/s² | 5h (15 ms) | 0.56 mm/s |
//! | 4h | 0.25 mm/s | 0.0089 m/s² | 7h (21 ms) | 0.57 mm/s |
//! | 5h | 0.17 mm/s | 0.0046 m/s² | 9h (27 ms) | 0.67 mm/s |
//! | 10h | 0.057 mm/s | 0.0007 m/s² | 19h (58 ms) | 1.32 mm/s |
//!
//! The default is **h0 = 4h** for both stages: the sway error is flat between 3h and 4h,
//! and 4h has less than half the acceleration noise of 3h (at 3h it is two thirds of the
//! sway's own 0.032 m/s² acceleration). In the linear region the value *and* the velocity
//! lag a ramp (respectively a constant acceleration) by `2·h0 − h`, 21 ms here: a
//! predictor should extrapolate from the measured sample with the estimated derivatives,
//! not from [`Derivatives::value`].
//!
//! Speed factors: δ = 25 m/s² for the length (the paper's 25 000 read as mm/s²) and
//! δ = 250 m/s³ for its rate. Both are far above what a swaying cabin does, so the
//! differentiators stay in their linear region (|x1 − r| below h0²·δ, 3.7 mm and 37 mm/s)
//! and only a glitch or a jump meets the bounds, which then cap the estimated
//! acceleration at 25 m/s² and its rate of change at 250 m/s³.

use thiserror::Error;

/// Why a tracking-differentiator parameter set or input sample was refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum TdError {
    /// The sampling step `h` (s) is not a finite positive number.
    #[error("sampling step h = {0} s must be finite and positive")]
    Step(f64),
    /// The filter factor `h0` (s) is not finite, or is smaller than the step `h` (s).
    #[error("filter factor h0 = {h0} s must be finite and at least the step h = {h} s")]
    FilterFactor {
        /// The refused filter factor (s).
        h0: f64,
        /// The sampling step it was compared with (s).
        h: f64,
    },
    /// The speed factor δ (signal units per s²) is not a finite positive number.
    #[error("speed factor delta = {0} must be finite and positive")]
    SpeedFactor(f64),
    /// The two differentiators of a [`SerialTd`] have different steps (s).
    #[error("serial differentiators need the same step, got {0} s and {1} s")]
    StepMismatch(f64, f64),
    /// An input sample is NaN or infinite; the state was left unchanged.
    #[error("input sample {0} is not finite")]
    Input(f64),
}

/// Han's `fst`: the bounded-acceleration, time-optimal feedback that drives the error
/// `x1` (signal units) and its rate `x2` (units/s) to zero (paper Eqs. 6–8, with the
/// linear-zone term `y/h0` where the paper prints `y/2`, which would make `a` jump at
/// `|y| = d0`).
///
/// `delta` is the acceleration bound (units/s²) and `h0` the filter factor (s). Returns an
/// acceleration (units/s²) of magnitude at most `delta`.
#[inline]
pub fn fst(x1: f64, x2: f64, delta: f64, h0: f64) -> f64 {
    let d = delta * h0;
    let d0 = h0 * d;
    let y = x1 + h0 * x2;
    let a = if y.abs() > d0 {
        let a0 = (d * d + 8.0 * delta * y.abs()).sqrt();
        x2 + 0.5 * (a0 - d) * y.signum()
    } else {
        x2 + y / h0
    };
    if a.abs() > d {
        -delta * a.signum()
    } else {
        -delta * a / d
    }
}

/// Validated parameters of one tracking differentiator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdParams {
    h: f64,
    h0: f64,
    delta: f64,
}

impl TdParams {
    /// Step `h` (s) between samples, filter factor `h0` (s, at least `h`) and speed factor
    /// `delta` (signal units per s²: m/s² for a length, m/s³ for a velocity).
    pub fn new(h: f64, h0: f64, delta: f64) -> Result<Self, TdError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(TdError::Step(h));
        }
        if !(h0.is_finite() && h0 >= h) {
            return Err(TdError::FilterFactor { h0, h });
        }
        if !(delta.is_finite() && delta > 0.0) {
            return Err(TdError::SpeedFactor(delta));
        }
        Ok(Self { h, h0, delta })
    }

    /// Default for a cabin leg length (m) at the laser tracker's 330 Hz: h = 1/330 s,
    /// h0 = 4h, δ = 25 m/s² (see the module documentation for the measurements).
    pub fn cabin_leg() -> Self {
        let h = 1.0 / 330.0;
        Self {
            h,
            h0: 4.0 * h,
            delta: 25.0,
        }
    }

    /// Default for the rate of a cabin leg (m/s) at 330 Hz, the second stage of a
    /// [`SerialTd`]: h = 1/330 s, h0 = 4h, δ = 250 m/s³.
    pub fn cabin_leg_rate() -> Self {
        let h = 1.0 / 330.0;
        Self {
            h,
            h0: 4.0 * h,
            delta: 250.0,
        }
    }

    /// Sampling step h (s).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Filter factor h0 (s).
    pub fn h0(&self) -> f64 {
        self.h0
    }

    /// Speed factor δ (signal units per s²).
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The same step and filter factor with another speed factor `delta`, validated as
    /// in [`TdParams::new`].
    pub fn with_delta(&self, delta: f64) -> Result<Self, TdError> {
        Self::new(self.h, self.h0, delta)
    }
}

/// One tracking differentiator (paper Eq. 5): follows a signal and its derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Td {
    params: TdParams,
    x1: f64,
    x2: f64,
    started: bool,
}

impl Td {
    /// A differentiator that takes its state from the first sample it is given.
    pub fn new(params: TdParams) -> Self {
        Self {
            params,
            x1: 0.0,
            x2: 0.0,
            started: false,
        }
    }

    /// A differentiator started from a given value (signal units) and rate (units/s);
    /// `with_state(p, 0.0, 0.0)` is the paper's zero start.
    pub fn with_state(params: TdParams, value: f64, rate: f64) -> Self {
        Self {
            params,
            x1: value,
            x2: rate,
            started: true,
        }
    }

    /// Feeds one sample `r` (signal units) and returns the new (value, rate) estimate in
    /// (units, units/s). The first sample only sets the state (value = `r`, rate = 0).
    /// A non-finite sample is refused and leaves the state as it was.
    #[inline]
    pub fn update(&mut self, r: f64) -> Result<(f64, f64), TdError> {
        if !r.is_finite() {
            return Err(TdError::Input(r));
        }
        if !self.started {
            self.x1 = r;
            self.x2 = 0.0;
            self.started = true;
        } else {
            let p = self.params;
            let accel = fst(self.x1 - r, self.x2, p.delta, p.h0);
            self.x1 += p.h * self.x2;
            self.x2 += p.h * accel;
        }
        Ok((self.x1, self.x2))
    }

    /// Forgets the state; the next sample starts it again.
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// Tracked value `x1` (signal units).
    pub fn value(&self) -> f64 {
        self.x1
    }

    /// Tracked derivative `x2` (signal units per s).
    pub fn rate(&self) -> f64 {
        self.x2
    }

    /// Whether a sample has set the state yet.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// The parameters.
    pub fn params(&self) -> TdParams {
        self.params
    }

    /// Changes the parameters and keeps the state (value and rate): a change of δ
    /// while running is bumpless.
    pub fn set_params(&mut self, params: TdParams) {
        self.params = params;
    }
}

/// Value, velocity and acceleration of a signal, in its units, units/s and units/s².
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derivatives {
    /// Tracked value (units).
    pub value: f64,
    /// First derivative (units/s).
    pub velocity: f64,
    /// Second derivative (units/s²).
    pub acceleration: f64,
}

/// Two tracking differentiators in series (paper §3): the first follows the signal, the
/// second follows the first one's rate, and its rate is the acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SerialTd {
    first: Td,
    second: Td,
}

impl SerialTd {
    /// `first` acts on the signal (δ in units/s²), `second` on its rate (δ in units/s³);
    /// both must have the same step h.
    pub fn new(first: TdParams, second: TdParams) -> Result<Self, TdError> {
        if first.h != second.h {
            return Err(TdError::StepMismatch(first.h, second.h));
        }
        Ok(Self {
            first: Td::new(first),
            second: Td::new(second),
        })
    }

    /// The defaults for a cabin leg length at 330 Hz ([`TdParams::cabin_leg`] and
    /// [`TdParams::cabin_leg_rate`]).
    pub fn cabin_leg() -> Self {
        Self {
            first: Td::new(TdParams::cabin_leg()),
            second: Td::new(TdParams::cabin_leg_rate()),
        }
    }

    /// Feeds one sample (units). The velocity is the first stage's rate (less lag than
    /// the second stage's value), the acceleration the second stage's rate. A non-finite
    /// sample is refused and leaves both stages unchanged.
    #[inline]
    pub fn update(&mut self, r: f64) -> Result<Derivatives, TdError> {
        let (value, velocity) = self.first.update(r)?;
        let (_, acceleration) = self.second.update(velocity)?;
        Ok(Derivatives {
            value,
            velocity,
            acceleration,
        })
    }

    /// The latest estimate without feeding a sample.
    pub fn estimate(&self) -> Derivatives {
        Derivatives {
            value: self.first.value(),
            velocity: self.first.rate(),
            acceleration: self.second.rate(),
        }
    }

    /// Forgets both states; the next sample starts them again.
    pub fn reset(&mut self) {
        self.first.reset();
        self.second.reset();
    }

    /// The first (signal) stage.
    pub fn first(&self) -> &Td {
        &self.first
    }

    /// The second (rate) stage.
    pub fn second(&self) -> &Td {
        &self.second
    }

    /// Changes both stages' parameters and keeps their state; both must have the same
    /// step h, or nothing changes.
    pub fn set_params(&mut self, first: TdParams, second: TdParams) -> Result<(), TdError> {
        if first.h != second.h {
            return Err(TdError::StepMismatch(first.h, second.h));
        }
        self.first.set_params(first);
        self.second.set_params(second);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
