//! The supervisory controller: an adaptive-interaction PID (AIPID) per leg, in joint
//! space (paper §5, Eqs. 20–22, Fig. 6).
//!
//! Each tick the supervisor receives, per leg, the planned length for *now* (what the leg
//! should be at now), the measured length now, and the planned length for the next tick.
//! It returns the revised command
//!
//! `command = plan_next + clamp(K_P·y1 + K_I·y2 + K_D·y3, ±max_correction)` (Eq. 20),
//!
//! with `y1 = e = plan_now − measured` the joint-space tracking error (m), `y2 = ∫e dt`
//! (m·s) and `y3 = de/dt` (m/s, low-pass filtered). Switched off, it returns `plan_next`
//! unchanged (plain feed-forward of the plan) and freezes the gains.
//!
//! # Gain adaptation and its normalisation
//! Eq. 22 adapts the gains along `dK_P = 2γ·e·y1`, `dK_I = 2γ·e·y2`, `dK_D = 2γ·e·y3`. Taken
//! raw it has no scale: the step grows with the square of the error, the three gains have
//! different units, and since `e·y1 = e² ≥ 0` K_P can only ever rise. Here, per tick of
//! `dt`, with a time scale `T` that makes the regressors commensurable,
//! `φ = (y1, y2/T, y3·T)` (all metres) and `N = ε + |φ|²` (m²):
//!
//! - `ΔK_P = 2γ·dt·e·y1 / N − σ·dt·(K_P − K_P0)`
//! - `ΔK_I = 2γ·dt·e·y2 / (T²·N) − σ·dt·(K_I − K_I0)`
//! - `ΔK_D = 2γ·dt·e·y3·T² / N − σ·dt·(K_D − K_D0)`
//!
//! This is Eq. 22 with each gain's rate scaled by a positive factor, so every gain still
//! moves in the direction the paper gives, but as a normalised gradient (NLMS): in the
//! scaled gains `(K_P, K_I·T, K_D/T)` a tick moves by less than `2γ·dt` whatever the size
//! of the error, and ε (m²) makes errors well below `√ε` adapt hardly at all. The leakage
//! σ (1/s) pulls the gains back to their initial values, so the ever-rising K_P settles
//! where the error's pull balances it instead of running into its clamp. Every gain is
//! then clamped to its configured range.
//!
//! Anti-windup: the integral is clamped to `±integral_limit` and does not grow while the
//! correction is held at `max_correction` in the direction of the error.

use crate::Legs;
use thiserror::Error;

/// Why an AIPID configuration or update was refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum AipidError {
    /// A configuration value is NaN or infinite.
    #[error("AIPID configuration value is not finite")]
    NonFinite,
    /// γ (1/s), ε (m²), the leakage (1/s), the integral limit (m·s), the derivative
    /// filter's time constant (s) or the maximum correction (m) is negative, or the time
    /// scale T (s) or ε is not positive.
    #[error("AIPID rates, limits and time constants must be non-negative (T and epsilon positive)")]
    Negative,
    /// A gain range is empty (min above max) or a leg's initial gain lies outside it.
    #[error("gain {gain} of leg {}: need min <= initial <= max", leg + 1)]
    GainRange {
        /// Leg index, 0-based.
        leg: usize,
        /// Which gain: "kp", "ki" or "kd".
        gain: &'static str,
    },
    /// The tick period (s) is not finite and positive.
    #[error("period {0} s must be finite and positive")]
    Period(f64),
    /// A planned or measured length of leg `leg` (0-based) is not finite.
    #[error("leg {leg}: input is not finite")]
    Input {
        /// Leg index, 0-based.
        leg: usize,
    },
}

/// The three PID gains of one leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Gains {
    /// Proportional gain (dimensionless, m of correction per m of error).
    pub kp: f64,
    /// Integral gain (1/s, m of correction per m·s of integrated error).
    pub ki: f64,
    /// Derivative gain (s, m of correction per m/s of error rate).
    pub kd: f64,
}

impl Gains {
    fn all(self) -> [(&'static str, f64); 3] {
        [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)]
    }
}

/// Configuration of the six-channel supervisor: the initial gains per leg, the rest
/// shared by the legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AipidConfig {
    /// Whether the supervisor revises the plan (off: plain feed-forward).
    pub enabled: bool,
    /// Gains of legs 1–6 at start, and the values the leakage pulls each leg towards.
    pub initial: [Gains; 6],
    /// Lower clamp of each gain.
    pub min: Gains,
    /// Upper clamp of each gain.
    pub max: Gains,
    /// Adaptation rate γ of Eq. 22 (1/s); 0 gives a fixed-gain PID.
    pub gamma: f64,
    /// Regulariser ε of the normalisation (m²).
    pub epsilon: f64,
    /// Time scale T that makes error, integral and rate commensurable (s).
    pub time_scale: f64,
    /// Leakage σ towards the initial gains (1/s).
    pub leakage: f64,
    /// Largest magnitude of the integrated error y2 (m·s).
    pub integral_limit: f64,
    /// Time constant of the first-order filter on the error rate y3 (s); 0 = unfiltered.
    pub derivative_time_constant: f64,
    /// Largest correction added to the plan per leg (m).
    pub max_correction: f64,
}

impl Default for AipidConfig {
    /// Defaults for a 1 kHz tick in front of leg servos that follow their command within a
    /// few tens of milliseconds: PI start (0.3, 5/s, 0 s), clamps (0..1, 0..30/s,
    /// 0..0 s: on the simulated field model the adaptation drives K_D to any upper clamp
    /// and the derivative of the noisy joint error then excites the cabin's sway —
    /// with 0.01 s a 0.75 mm burst at 308 s of the paper's track, with 0 s a maximum of
    /// 0.31 mm at the same RMS, `docs/RESULTS.md`), γ = 0.5/s, ε = (0.05 mm)², T = 0.1 s, σ = 0.05/s, integral limit
    /// 1 mm·s, derivative filter 5 ms, at most 5 mm of correction.
    fn default() -> Self {
        Self {
            enabled: true,
            initial: [Gains {
                kp: 0.3,
                ki: 5.0,
                kd: 0.0,
            }; 6],
            min: Gains {
                kp: 0.0,
                ki: 0.0,
                kd: 0.0,
            },
            max: Gains {
                kp: 1.0,
                ki: 30.0,
                kd: 0.0,
            },
            gamma: 0.5,
            epsilon: 0.05e-3 * 0.05e-3,
            time_scale: 0.1,
            leakage: 0.05,
            integral_limit: 1e-3,
            derivative_time_constant: 5e-3,
            max_correction: 5e-3,
        }
    }
}

impl AipidConfig {
    /// Checks every field; see [`AipidError`].
    pub fn validate(&self) -> Result<(), AipidError> {
        let scalars = [
            self.gamma,
            self.epsilon,
            self.time_scale,
            self.leakage,
            self.integral_limit,
            self.derivative_time_constant,
            self.max_correction,
        ];
        let finite = scalars.iter().all(|v| v.is_finite())
            && self
                .initial
                .iter()
                .chain([&self.min, &self.max])
                .all(|g| g.all().iter().all(|(_, v)| v.is_finite()));
        if !finite {
            return Err(AipidError::NonFinite);
        }
        if scalars.iter().any(|&v| v < 0.0) || self.time_scale <= 0.0 || self.epsilon <= 0.0 {
            return Err(AipidError::Negative);
        }
        for (leg, initial) in self.initial.iter().enumerate() {
            for ((gain, lo), ((_, init), (_, hi))) in self
                .min
                .all()
                .into_iter()
                .zip(initial.all().into_iter().zip(self.max.all()))
            {
                if !(lo <= init && init <= hi) {
                    return Err(AipidError::GainRange { leg, gain });
                }
            }
        }
        Ok(())
    }

    /// The same initial gains for every leg.
    pub fn set_initial_all(&mut self, gains: Gains) {
        self.initial = [gains; 6];
    }
}

/// One leg's AIPID state. The configuration is passed in, so six legs share one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aipid {
    gains: Gains,
    integral: f64,
    rate: f64,
    last_error: Option<f64>,
}

impl Aipid {
    /// A channel at `initial` gains with no history.
    pub fn new(initial: Gains) -> Self {
        Self {
            gains: initial,
            integral: 0.0,
            rate: 0.0,
            last_error: None,
        }
    }

    /// One tick (Eqs. 20 and 22): returns the command (m) for the next tick from the plan
    /// for now (m), the measured length now (m), the plan for the next tick (m) and the
    /// period `dt` (s). `init` is this leg's initial gains (what the leakage pulls
    /// towards). Inputs are assumed finite and `cfg` valid ([`Supervisor`] checks).
    #[inline]
    pub fn update(
        &mut self,
        cfg: &AipidConfig,
        init: &Gains,
        plan_now: f64,
        measured: f64,
        plan_next: f64,
        dt: f64,
    ) -> f64 {
        let e = plan_now - measured;
        let raw_rate = self.last_error.map_or(0.0, |last| (e - last) / dt);
        self.last_error = Some(e);
        if !cfg.enabled {
            // Bumpless return: nothing integrated, the rate filter follows the error.
            self.integral = 0.0;
            self.rate = raw_rate;
            return plan_next;
        }
        self.rate += dt / (cfg.derivative_time_constant + dt) * (raw_rate - self.rate);

        let g = self.gains;
        let limit = cfg.max_correction;
        let integral = (self.integral + e * dt).clamp(-cfg.integral_limit, cfg.integral_limit);
        let mut u = g.kp * e + g.ki * integral + g.kd * self.rate;
        if u.abs() > limit && u * e > 0.0 {
            u = g.kp * e + g.ki * self.integral + g.kd * self.rate;
        } else {
            self.integral = integral;
        }
        let (y1, y2, y3) = (e, self.integral, self.rate);

        let t = cfg.time_scale;
        let norm = cfg.epsilon + y1 * y1 + (y2 / t).powi(2) + (y3 * t).powi(2);
        let step = 2.0 * cfg.gamma * dt * e / norm;
        let leak = cfg.leakage * dt;
        let (lo, hi) = (cfg.min, cfg.max);
        self.gains = Gains {
            kp: (g.kp + step * y1 - leak * (g.kp - init.kp)).clamp(lo.kp, hi.kp),
            ki: (g.ki + step * y2 / (t * t) - leak * (g.ki - init.ki)).clamp(lo.ki, hi.ki),
            kd: (g.kd + step * y3 * t * t - leak * (g.kd - init.kd)).clamp(lo.kd, hi.kd),
        };
        plan_next + u.clamp(-limit, limit)
    }

    /// The present gains.
    pub fn gains(&self) -> Gains {
        self.gains
    }

    /// The integrated error y2 (m·s).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Keeps the state under a new configuration: the gains clamped into its ranges,
    /// the integral into its limit; the error history and rate filter unchanged.
    fn adopt(&mut self, cfg: &AipidConfig) {
        let (lo, hi) = (cfg.min, cfg.max);
        self.gains = Gains {
            kp: self.gains.kp.clamp(lo.kp, hi.kp),
            ki: self.gains.ki.clamp(lo.ki, hi.ki),
            kd: self.gains.kd.clamp(lo.kd, hi.kd),
        };
        self.integral = self.integral.clamp(-cfg.integral_limit, cfg.integral_limit);
    }
}

/// The six-channel AIPID supervisor of Fig. 6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    cfg: AipidConfig,
    legs: [Aipid; 6],
}

impl Supervisor {
    /// A supervisor with a validated configuration.
    pub fn new(cfg: AipidConfig) -> Result<Self, AipidError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            legs: cfg.initial.map(Aipid::new),
        })
    }

    /// One tick: the revised leg commands (m) for the next tick from the plan for now (m),
    /// the measured leg lengths now (m), the plan for the next tick (m) and the period (s).
    /// Off, returns `plan_next` exactly. Errors leave the state unchanged.
    pub fn update(
        &mut self,
        plan_now: &Legs,
        measured: &Legs,
        plan_next: &Legs,
        dt: f64,
    ) -> Result<Legs, AipidError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(AipidError::Period(dt));
        }
        for leg in 0..6 {
            if !(plan_now[leg].is_finite()
                && measured[leg].is_finite()
                && plan_next[leg].is_finite())
            {
                return Err(AipidError::Input { leg });
            }
        }
        let mut out = *plan_next;
        for (leg, channel) in self.legs.iter_mut().enumerate() {
            out[leg] = channel.update(
                &self.cfg,
                &self.cfg.initial[leg],
                plan_now[leg],
                measured[leg],
                plan_next[leg],
                dt,
            );
        }
        Ok(out)
    }

    /// Switches the supervisor on or off; gains are kept (frozen while off).
    pub fn set_enabled(&mut self, enabled: bool) {
        self.cfg.enabled = enabled;
    }

    /// Whether the supervisor revises the plan.
    pub fn is_enabled(&self) -> bool {
        self.cfg.enabled
    }

    /// The gains of the six legs (telemetry `kp1 … kd6`).
    pub fn gains(&self) -> [Gains; 6] {
        self.legs.map(|l| l.gains())
    }

    /// Returns every leg to the initial gains with no history.
    pub fn reset(&mut self) {
        self.legs = self.cfg.initial.map(Aipid::new);
    }

    /// Changes the configuration without restarting the adaptation: each leg keeps its
    /// adapted gains (clamped into the new ranges), its integral (clamped into the new
    /// limit) and its error history; the new initial gains are what the leakage pulls
    /// towards from now on. A configuration [`AipidConfig::validate`] refuses changes
    /// nothing. Does not allocate.
    pub fn set_config(&mut self, cfg: AipidConfig) -> Result<(), AipidError> {
        cfg.validate()?;
        self.cfg = cfg;
        for channel in &mut self.legs {
            channel.adopt(&cfg);
        }
        Ok(())
    }

    /// The configuration in use.
    pub fn config(&self) -> &AipidConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests;
