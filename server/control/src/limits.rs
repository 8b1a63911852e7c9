//! Command shaping of the six leg commands to the actuators' stroke, velocity and
//! acceleration (docs/CONTROL.md, one control tick, step 6).
//!
//! Each tick a new target per leg comes in; the shaper returns the command for the next
//! tick. A target the actuator can follow (within stroke, and reachable from the last
//! command with at most the maximum velocity and acceleration) passes through unchanged
//! with no flags. Otherwise the command moves towards the target as fast as the limits
//! allow and brakes in time to arrive without overshoot, with a flag per limit that shaped
//! it. A target beyond the stroke by more than a margin cannot be met safely: that is a
//! fault, and the shaper keeps its state so the caller can hold the last command.
//!
//! Velocities are those of the commands themselves, `(command − previous command) / dt`,
//! so the limits hold exactly for what the drive receives.

use crate::Legs;
use thiserror::Error;

/// Why a limits configuration or a shaping request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum LimitsError {
    /// A configuration value is NaN or infinite.
    #[error("limits configuration value is not finite")]
    NonFinite,
    /// The stroke's minimum length (m) is not below its maximum (m).
    #[error("stroke minimum {min} m is not below maximum {max} m")]
    Stroke {
        /// Minimum leg length (m).
        min: f64,
        /// Maximum leg length (m).
        max: f64,
    },
    /// The maximum velocity (m/s) or acceleration (m/s²) is not positive, or the fault
    /// margin (m) is negative.
    #[error("velocity and acceleration limits must be positive and the margin non-negative")]
    Bound,
    /// The period (s) is not finite and positive.
    #[error("period {0} s must be finite and positive")]
    Period(f64),
    /// Leg `leg` (0-based) was given a NaN or infinite target.
    #[error("leg {leg}: target is not finite")]
    NonFiniteTarget {
        /// Leg index, 0-based.
        leg: usize,
    },
    /// Leg `leg` (0-based) was given a target (m) beyond the stroke by more than the
    /// fault margin: it cannot be met safely.
    #[error("leg {leg}: target {target} m is beyond the stroke by more than the margin")]
    BeyondStroke {
        /// Leg index, 0-based.
        leg: usize,
        /// The refused target length (m).
        target: f64,
    },
}

/// Actuator limits, shared by the six legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitsConfig {
    min_length: f64,
    max_length: f64,
    max_velocity: f64,
    max_acceleration: f64,
    fault_margin: f64,
}

impl LimitsConfig {
    /// Stroke `[min_length, max_length]` (m), maximum velocity (m/s), maximum acceleration
    /// (m/s²), and how far (m) beyond the stroke a target may lie before it is a fault
    /// rather than clamped.
    pub fn new(
        min_length: f64,
        max_length: f64,
        max_velocity: f64,
        max_acceleration: f64,
        fault_margin: f64,
    ) -> Result<Self, LimitsError> {
        let all = [
            min_length,
            max_length,
            max_velocity,
            max_acceleration,
            fault_margin,
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err(LimitsError::NonFinite);
        }
        if min_length >= max_length {
            return Err(LimitsError::Stroke {
                min: min_length,
                max: max_length,
            });
        }
        if max_velocity <= 0.0 || max_acceleration <= 0.0 || fault_margin < 0.0 {
            return Err(LimitsError::Bound);
        }
        Ok(Self {
            min_length,
            max_length,
            max_velocity,
            max_acceleration,
            fault_margin,
        })
    }

    /// The paper's actuator (254 mm stroke, 0.305 m/s, 7.7 m/s²) with its stroke centred on
    /// `mid_length` (m) and a 5 mm fault margin. Where the stroke really lies relative to
    /// the joint-to-joint leg length belongs to the hardware profile.
    pub fn paper_actuator(mid_length: f64) -> Result<Self, LimitsError> {
        Self::new(mid_length - 0.127, mid_length + 0.127, 0.305, 7.7, 0.005)
    }

    /// Shortest allowed leg length (m).
    pub fn min_length(&self) -> f64 {
        self.min_length
    }

    /// Longest allowed leg length (m).
    pub fn max_length(&self) -> f64 {
        self.max_length
    }

    /// Maximum leg velocity (m/s).
    pub fn max_velocity(&self) -> f64 {
        self.max_velocity
    }

    /// Maximum leg acceleration (m/s²).
    pub fn max_acceleration(&self) -> f64 {
        self.max_acceleration
    }

    /// Distance beyond the stroke (m) up to which a target is clamped instead of refused.
    pub fn fault_margin(&self) -> f64 {
        self.fault_margin
    }
}

/// Which limits shaped one leg's command (a small set of bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct LimitFlags(u8);

impl LimitFlags {
    /// No limit was active: the target passed through unchanged.
    pub const NONE: Self = Self(0);
    /// The target was outside the stroke, or the command braked to stay inside it.
    pub const STROKE: Self = Self(1);
    /// The command's velocity was held at the maximum velocity.
    pub const VELOCITY: Self = Self(2);
    /// The command's acceleration was held at the maximum, including braking in time.
    pub const ACCELERATION: Self = Self(4);

    /// Whether every flag of `other` is set.
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether no flag is set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The raw bits (1 stroke, 2 velocity, 4 acceleration), e.g. for telemetry.
    pub fn bits(self) -> u8 {
        self.0
    }
}

impl std::ops::BitOr for LimitFlags {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

impl std::ops::BitOrAssign for LimitFlags {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// One leg's shaped command (m), its velocity (m/s) and the limits that shaped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegStep {
    /// Command for the next tick (m).
    pub command: f64,
    /// `(command − previous command) / dt` (m/s).
    pub velocity: f64,
    /// Limits that changed the command away from the target.
    pub flags: LimitFlags,
}

/// Largest speed (m/s) for one step of `dt` (s) after which a stop is still possible,
/// decelerating at `accel` (m/s²), without passing a point `dist` (m) ahead.
///
/// A speed that falls by `accel·dt` per step from `v` covers at most
/// `(v + accel·dt/2)² / (2·accel)` before it stops, whatever the phase of the steps; so
/// the bound is `√(2·accel·dist) − accel·dt/2`. It keeps itself reachable: from a speed on
/// the bound, the bound one step later is exactly `accel·dt` lower, and it never exceeds
/// `dist / dt`, so a step on it cannot pass the point. Close to the point, landing on it
/// exactly is also allowed when the speed can be shed in the next step.
#[inline]
fn step_speed(dist: f64, accel: f64, dt: f64) -> f64 {
    let dist = dist.max(0.0);
    let braking = ((2.0 * accel * dist).sqrt() - 0.5 * accel * dt).max(0.0);
    braking.max((dist / dt).min(accel * dt))
}

/// Shapes one leg: from the previous command `prev` (m) and its velocity `prev_velocity`
/// (m/s), towards `target` (m) for the next tick, `dt` (s) later. `target_velocity` (m/s)
/// is the target's own speed, used so that a moving target is met without lag; pass 0
/// for a target that is meant to stop there. The caller checks the fault margin.
pub fn shape_leg(
    cfg: &LimitsConfig,
    prev: f64,
    prev_velocity: f64,
    target: f64,
    target_velocity: f64,
    dt: f64,
) -> LegStep {
    let (amax, vmax) = (cfg.max_acceleration, cfg.max_velocity);
    let dv = amax * dt;
    let x = target.clamp(cfg.min_length, cfg.max_length);
    let mut flags = if x != target {
        LimitFlags::STROKE
    } else {
        LimitFlags::NONE
    };
    let up = step_speed(cfg.max_length - prev, amax, dt);
    let down = -step_speed(prev - cfg.min_length, amax, dt);

    let direct = (x - prev) / dt;
    // Passing through also needs the target's own speed to be matchable next tick,
    // or a target that stops would be met with speed to spare and overshot.
    // A relative tolerance keeps rounding from flagging a target that is exactly on a limit.
    let tol = 1e-9 * vmax;
    if direct.abs() <= vmax + tol
        && (direct - prev_velocity).abs() <= dv + tol
        && (direct - target_velocity).abs() <= dv + tol
        && (down - tol..=up + tol).contains(&direct)
    {
        return LegStep {
            command: x,
            velocity: direct,
            flags,
        };
    }

    // Seen from the target moving at its own speed, the gap left after this step must
    // still be stoppable, so the approach brakes in time and does not overshoot.
    let gap = x - prev - target_velocity * dt;
    let wanted = target_velocity + gap.signum() * step_speed(gap.abs(), amax, dt);
    let mut v = wanted.clamp(prev_velocity - dv, prev_velocity + dv);
    if v != wanted {
        flags |= LimitFlags::ACCELERATION;
    }
    if v.abs() > vmax {
        flags |= LimitFlags::VELOCITY;
        v = v.clamp(-vmax, vmax);
    }
    if v > up || v < down {
        flags |= LimitFlags::STROKE;
        v = v.clamp(down, up);
    }
    if flags.is_empty() {
        // Braking on the stopping curve is the acceleration limit at work.
        flags = LimitFlags::ACCELERATION;
    }
    let command = (prev + v * dt).clamp(cfg.min_length, cfg.max_length);
    LegStep {
        command,
        velocity: (command - prev) / dt,
        flags,
    }
}

/// The six shaped commands of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaped {
    /// Commands for the next tick (m).
    pub command: Legs,
    /// Their velocities (m/s).
    pub velocity: Legs,
    /// Per leg, the limits that shaped its command.
    pub flags: [LimitFlags; 6],
}

impl Shaped {
    /// Whether any leg was limited (an alarm, not a fault).
    pub fn any_limited(&self) -> bool {
        self.flags.iter().any(|f| !f.is_empty())
    }
}

/// Six-leg command shaper that remembers the last command, its velocity and the last
/// target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaper {
    cfg: LimitsConfig,
    command: Legs,
    velocity: Legs,
    last_target: Legs,
    target_velocity: Legs,
}

impl Shaper {
    /// A shaper at rest at `start` (m), usually the measured leg lengths.
    pub fn new(cfg: LimitsConfig, start: &Legs) -> Self {
        Self {
            cfg,
            command: *start,
            velocity: Legs::zeros(),
            last_target: *start,
            target_velocity: Legs::zeros(),
        }
    }

    /// Shapes the targets (m) for the next tick, `dt` (s) after the last one. Errors leave
    /// the state unchanged so the caller can hold [`Shaper::command`].
    pub fn shape(&mut self, target: &Legs, dt: f64) -> Result<Shaped, LimitsError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LimitsError::Period(dt));
        }
        let c = &self.cfg;
        for (leg, &t) in target.iter().enumerate() {
            if !t.is_finite() {
                return Err(LimitsError::NonFiniteTarget { leg });
            }
            if t < c.min_length - c.fault_margin || t > c.max_length + c.fault_margin {
                return Err(LimitsError::BeyondStroke { leg, target: t });
            }
        }
        let mut out = Shaped {
            command: self.command,
            velocity: self.velocity,
            flags: [LimitFlags::NONE; 6],
        };
        for i in 0..6 {
            // A target velocity is trusted only if the target's own motion is feasible;
            // a jump in the target (a step) is approached as a stop, not chased.
            let raw = (target[i] - self.last_target[i]) / dt;
            let feasible = raw.abs() <= c.max_velocity
                && (raw - self.target_velocity[i]).abs() <= c.max_acceleration * dt;
            let u = if feasible { raw } else { 0.0 };
            let s = shape_leg(c, self.command[i], self.velocity[i], target[i], u, dt);
            out.command[i] = s.command;
            out.velocity[i] = s.velocity;
            out.flags[i] = s.flags;
            self.target_velocity[i] = raw;
        }
        self.last_target = *target;
        self.command = out.command;
        self.velocity = out.velocity;
        Ok(out)
    }

    /// Restarts at rest at `start` (m), e.g. after a fault or an E-stop.
    pub fn reset(&mut self, start: &Legs) {
        *self = Self::new(self.cfg, start);
    }

    /// The last command (m).
    pub fn command(&self) -> &Legs {
        &self.command
    }

    /// The last command's velocity (m/s).
    pub fn velocity(&self) -> &Legs {
        &self.velocity
    }

    /// The limits in use.
    pub fn config(&self) -> &LimitsConfig {
        &self.cfg
    }
}

#[cfg(test)]
mod tests;
