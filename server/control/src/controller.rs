//! One control tick (docs/CONTROL.md, steps 2–8): predict the cabin, plan the feed, solve
//! the Stewart platform, supervise, shape, and command the cables.
//!
//! [`Controller::tick`] takes what the drivers read and returns what they must write
//! plus one [`TelemetrySample`]. It allocates nothing, takes no lock and does no I/O,
//! so the real-time loop can call it as it is.

use nalgebra::Vector3;

use crate::aipid::{AipidConfig, AipidError, Supervisor};
use crate::cable_robot::{CableRobot, SagStatics, Wrench};
use crate::conditions::{Alarms, Fault};
use crate::frames::axis_angle_between;
use crate::history::LegHistory;
use crate::interlocks::{InterlockConfig, Interlocks, LegSample};
use crate::limits::{LimitsConfig, Shaper};
use crate::predictor::{
    CabinPredictor, KalmanPredictorConfig, PaperPredictorConfig, Predictor, PredictorKind,
};
use crate::stewart::{Stewart, StewartConfig, StewartError};
use crate::telemetry::{TelemetrySample, unknown_pose};
use crate::trajectory::Track;
use crate::workspace::WorkspaceLimits;
use crate::{Legs, Pose};

/// Everything the controller needs to know about the machine and its tuning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Control period Δt, s.
    pub period_s: f64,
    /// Stewart platform dimensions.
    pub stewart: StewartConfig,
    /// Which cabin predictor runs.
    pub predictor: PredictorKind,
    /// Settings of the paper's predictor (used when `predictor` is `Paper`).
    pub paper_predictor: PaperPredictorConfig,
    /// Settings of the Kalman rival (used when `predictor` is `Kalman`).
    pub kalman_predictor: KalmanPredictorConfig,
    /// Added to the prediction horizon beyond one period, s: the transport delay from
    /// the actuators' command to their motion, when it is known.
    pub extra_horizon_s: f64,
    /// The adaptive-interaction supervisor (Eq. 22).
    pub supervisor: AipidConfig,
    /// Stroke, velocity and acceleration limits of the legs.
    pub limits: LimitsConfig,
    /// A desired platform pose up to this far (m) beyond the task-space sphere is
    /// clamped onto it with an alarm; farther is a fault.
    pub workspace_margin_m: f64,
    /// The cable robot model used for the winch commands.
    pub cables: CableRobot,
    /// Command unstretched lengths from the elastic catenary (true) or straight-line
    /// distances (false).
    pub sag_compensation: bool,
    /// The cable commands are recomputed every this many ticks (≥ 1) and held in
    /// between: the winches are slow next to the platform, and the sag-aware statics is
    /// the tick's most expensive part.
    pub cable_decimation: u32,
    /// Integral gain of the slow macro feedback from the tracker, 1/s (0 = off).
    pub macro_gain_per_s: f64,
    /// Largest position correction the macro feedback may add, m.
    pub macro_correction_limit_m: f64,
    /// A cabin measurement older than this is a fault, s.
    pub tracker_timeout_s: f64,
    /// Following-error, leg-speed and cable-tension levels.
    pub interlocks: InterlockConfig,
    /// What a planned pose must leave in hand: checked along a track before it starts
    /// ([`crate::workspace`]).
    pub workspace: WorkspaceLimits,
}

impl ControllerConfig {
    /// The paper's field model at 1 kHz: the default Stewart platform and cables, the
    /// leg-space Kalman predictor (it beats the paper's on the simulated field model:
    /// `docs/RESULTS.md`), the supervisor on with its default tuning, the paper's
    /// actuator limits with the stroke centred on the home leg length, sag
    /// compensation on and recomputed at 100 Hz, a macro feedback of 0.05/s limited to 50 mm, and a 20 ms
    /// tracker timeout (six missed 330 Hz samples).
    pub fn fifty_metre_model() -> Self {
        let stewart = StewartConfig::default();
        let home_length = Stewart::new(&stewart).home_length_m;
        ControllerConfig {
            period_s: 0.001,
            stewart,
            predictor: PredictorKind::Kalman,
            paper_predictor: PaperPredictorConfig::default(),
            kalman_predictor: KalmanPredictorConfig::default(),
            extra_horizon_s: 0.0,
            supervisor: AipidConfig::default(),
            limits: LimitsConfig::paper_actuator(home_length)
                .expect("the paper's actuator limits are valid"),
            workspace_margin_m: 0.005,
            cables: CableRobot::fifty_metre_model(),
            sag_compensation: true,
            cable_decimation: 10,
            macro_gain_per_s: 0.05,
            macro_correction_limit_m: 0.05,
            tracker_timeout_s: 0.02,
            interlocks: InterlockConfig::fifty_metre_model(),
            workspace: WorkspaceLimits::fifty_metre_model(),
        }
    }

    /// Leg length of the Stewart platform at home, m.
    pub fn home_leg_length_m(&self) -> f64 {
        Stewart::new(&self.stewart).home_length_m
    }
}

/// A cabin measurement with the time it was taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CabinSample {
    /// When the tracker took it, s, on the controller's clock.
    pub t_s: f64,
    /// The cabin pose, cabin frame → global.
    pub pose: Pose,
}

/// What the drivers read for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickInput {
    /// Time since the start of the track, s.
    pub t_s: f64,
    /// A new cabin sample if one arrived since the last tick.
    pub cabin: Option<CabinSample>,
    /// Measured leg lengths, m.
    pub legs: Legs,
    /// The simulator's true feed pose, or [`unknown_pose`].
    pub feed_true: Pose,
    /// The simulator's true cabin pose, or [`unknown_pose`].
    pub cabin_true: Pose,
    /// The cable tensions at the cabin, N, when a driver measures them.
    pub cable_tensions_n: Option<Legs>,
    /// How many ticks late `legs` answer the commands, beyond the one period a drive
    /// that reads back at once takes (0: the simulator or a local drive; a drive across
    /// a network adds its round trip). The supervisor and the following-error interlock
    /// compare `legs` with what was asked this many ticks earlier.
    pub legs_lag_ticks: u32,
    /// How many of the drives' own steps `legs` is newer than the last tick's reading:
    /// 1 for drives read every tick (the simulator, a local drive), 0 when no new
    /// reading came, more for the newest of a burst across a network. The leg-speed
    /// interlock divides the change by this many periods.
    pub legs_steps: u32,
}

/// Why a configuration was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The control period is not a positive finite number of seconds.
    #[error("control period {0} s is not positive")]
    Period(f64),
    /// A horizon, margin, gain, limit or timeout is negative or non-finite.
    #[error("{0} must be a non-negative finite number")]
    Negative(&'static str),
    /// The cable decimation is zero.
    #[error("cable_decimation must be at least 1")]
    CableDecimation,
    /// The supervisor's settings are invalid.
    #[error("supervisor: {0}")]
    Supervisor(AipidError),
    /// An interlock level is negative, non-finite or outside its fault level.
    #[error("interlocks.{0} is out of range")]
    Interlocks(&'static str),
    /// A workspace limit is non-finite or out of its range.
    #[error("workspace.{0} is out of range")]
    Workspace(&'static str),
}

/// Why a change of the tuning between ticks was refused; nothing changed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TuningError {
    /// The supervisor's settings are invalid.
    #[error("supervisor: {0}")]
    Supervisor(AipidError),
    /// The differentiators' parameters do not fit together.
    #[error("differentiator: {0}")]
    Differentiator(crate::td::TdError),
}

/// What the drivers must write after one tick, and what happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// Leg length commands, m.
    pub leg_cmd: Legs,
    /// Unstretched cable length commands, m.
    pub cable_cmd: Legs,
    /// Alarms raised this tick.
    pub alarms: Alarms,
    /// The fault that stopped this tick, if any; the commands then hold the last ones.
    pub fault: Option<Fault>,
    /// The tick's telemetry.
    pub telemetry: TelemetrySample,
}

/// The controller: its models, its filters' state and the last commands.
#[derive(Debug, Clone)]
pub struct Controller {
    config: ControllerConfig,
    track: Track,
    stewart: Stewart,
    predictor: CabinPredictor,
    supervisor: Supervisor,
    shaper: Shaper,
    interlocks: Interlocks,
    /// What the legs should measure now, planned last tick, m.
    last_plan: Option<Legs>,
    /// The shaped commands sent, newest last tick's, m.
    commands: LegHistory,
    cabin_meas: Option<Pose>,
    /// Last feed-platform pose from the leg feedback (cabin frame): the FK warm start.
    platform_meas: Pose,
    /// The feed-platform pose of the last leg commands (cabin frame): their FK's warm
    /// start.
    platform_cmd: Pose,
    macro_correction_m: Vector3<f64>,
    sag_warm: Option<SagStatics>,
    last_cable_cmd: Legs,
    /// Ticks since the cable commands were last recomputed.
    ticks_since_cables: u32,
}

impl Controller {
    /// A controller for `track`, starting with the legs at `legs` (m) and the cabin
    /// at the track's start.
    pub fn new(config: ControllerConfig, track: Track, legs: &Legs) -> Result<Self, ConfigError> {
        if !(config.period_s.is_finite() && config.period_s > 0.0) {
            return Err(ConfigError::Period(config.period_s));
        }
        for (name, value) in [
            ("extra_horizon_s", config.extra_horizon_s),
            ("workspace_margin_m", config.workspace_margin_m),
            ("macro_gain_per_s", config.macro_gain_per_s),
            ("macro_correction_limit_m", config.macro_correction_limit_m),
            ("tracker_timeout_s", config.tracker_timeout_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ConfigError::Negative(name));
            }
        }
        if config.cable_decimation == 0 {
            return Err(ConfigError::CableDecimation);
        }
        config
            .interlocks
            .validate()
            .map_err(ConfigError::Interlocks)?;
        config
            .workspace
            .validate()
            .map_err(ConfigError::Workspace)?;
        let supervisor = Supervisor::new(config.supervisor).map_err(ConfigError::Supervisor)?;
        let stewart = Stewart::new(&config.stewart);
        let start = track.nominal_cabin_pose_at(0.0, &stewart.home);
        // What the winches hold before the first good tick: the same lengths the tick
        // would command at the start, so a fault before then does not jerk them.
        let sag_warm = if config.sag_compensation {
            config
                .cables
                .sag_compensated(&start, &Wrench::zeros(), None)
                .ok()
        } else {
            None
        };
        let last_cable_cmd = sag_warm
            .map(|s| s.unstretched_m)
            .unwrap_or_else(|| config.cables.straight_lengths(&start));
        Ok(Controller {
            predictor: CabinPredictor::new(
                config.predictor,
                &config.paper_predictor,
                &config.kalman_predictor,
            ),
            supervisor,
            shaper: Shaper::new(config.limits, legs),
            interlocks: Interlocks::default(),
            last_plan: None,
            commands: LegHistory::default(),
            cabin_meas: None,
            platform_meas: stewart.home,
            platform_cmd: stewart.home,
            macro_correction_m: Vector3::zeros(),
            sag_warm,
            last_cable_cmd,
            ticks_since_cables: u32::MAX,
            config,
            track,
            stewart,
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The track being followed.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The Stewart platform model.
    pub fn stewart(&self) -> &Stewart {
        &self.stewart
    }

    /// The supervisor, for reading and changing its gains between ticks.
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }

    /// Changes the supervisor's configuration and the paper predictor's
    /// differentiators between ticks, keeping their state
    /// ([`Supervisor::set_config`], [`CabinPredictor::set_differentiators`]): both or
    /// neither. Does not allocate.
    pub fn set_tuning(
        &mut self,
        supervisor: crate::aipid::AipidConfig,
        length_td: crate::td::TdParams,
        rate_td: crate::td::TdParams,
    ) -> Result<(), TuningError> {
        supervisor.validate().map_err(TuningError::Supervisor)?;
        self.predictor
            .set_differentiators(length_td, rate_td)
            .map_err(TuningError::Differentiator)?;
        self.supervisor
            .set_config(supervisor)
            .map_err(TuningError::Supervisor)?;
        self.config.supervisor = supervisor;
        self.config.paper_predictor.length_td = length_td;
        self.config.paper_predictor.rate_td = rate_td;
        Ok(())
    }

    /// Runs one tick.
    pub fn tick(&mut self, input: &TickInput) -> TickOutput {
        let mut alarms = Alarms::empty();
        match self.step(input, &mut alarms) {
            Ok((leg_cmd, cable_cmd, telemetry)) => TickOutput {
                leg_cmd,
                cable_cmd,
                alarms,
                fault: None,
                telemetry,
            },
            Err(fault) => {
                let held = *self.shaper.command();
                TickOutput {
                    leg_cmd: held,
                    cable_cmd: self.last_cable_cmd,
                    alarms,
                    fault: Some(fault),
                    telemetry: self.fault_telemetry(input, &held),
                }
            }
        }
    }

    fn step(
        &mut self,
        input: &TickInput,
        alarms: &mut Alarms,
    ) -> Result<(Legs, Legs, TelemetrySample), Fault> {
        let dt = self.config.period_s;
        let t = input.t_s;
        let home = self.stewart.home;

        // 1. Read.
        if let Some(sample) = &input.cabin {
            match self.predictor.update(sample.t_s, &sample.pose) {
                Ok(()) => self.cabin_meas = Some(sample.pose),
                Err(_) => alarms.raise(Alarms::BAD_CABIN_SAMPLE),
            }
        }
        let (Some(cabin_meas), Some(t_sample)) =
            (self.cabin_meas, self.predictor.last_sample_time())
        else {
            return Err(Fault::NoCabinMeasurement);
        };
        let age_s = t - t_sample;
        if age_s > self.config.tracker_timeout_s {
            return Err(Fault::TrackerTimeout { age_s });
        }
        if !input.legs.iter().all(|l| l.is_finite()) {
            return Err(Fault::NonFiniteLegs);
        }
        // What the legs were told to be at now: the last shaped command.
        let lag = input.legs_lag_ticks as usize;
        let commanded = self.commands.ago(lag).unwrap_or(*self.shaper.command());
        self.interlocks.check(
            &self.config.interlocks,
            &commanded,
            &LegSample {
                lengths_m: input.legs,
                steps: input.legs_steps,
            },
            input.cable_tensions_n.as_ref(),
            dt,
            alarms,
        )?;

        // 2. Predict the cabin one period (plus the known delay) ahead.
        let t_next = t + dt + self.config.extra_horizon_s;
        let cabin_pred = match self.predictor.predict(t_next) {
            Ok(p) => p,
            Err(_) => {
                alarms.raise(Alarms::PREDICTION_FALLBACK);
                cabin_meas
            }
        };

        // 3. Desired feed pose at t + Δt, rolled with the predicted cabin (Eq. 2).
        let roll_reference = cabin_pred.rotation * Vector3::y();
        let feed_next = self
            .track
            .feed_pose_at(t + dt, &roll_reference)
            .map_err(|_| Fault::DesiredPose)?;

        // 4. Stewart inverse kinematics from the predicted cabin.
        let mut platform = cabin_pred.inverse() * feed_next;
        let offset = platform.translation.vector - home.translation.vector;
        let distance_m = offset.norm();
        let radius = self.stewart.workspace_radius_m;
        if distance_m.is_nan() || distance_m > radius + self.config.workspace_margin_m {
            return Err(Fault::Workspace { distance_m });
        }
        if distance_m > radius {
            platform.translation.vector = home.translation.vector + offset * (radius / distance_m);
            alarms.raise(Alarms::WORKSPACE_CLAMPED);
        }
        let plan_next = self.stewart.geometry.inverse(&platform);

        // 5. Supervisory control in joint space.
        // A reading `lag` ticks late answers the command of then; the commands sent
        // since carry corrections the legs have not shown yet. Fed back as they are, a
        // late reading makes the supervisor push again for what it already asked, and
        // a disturbance grows into a limit cycle of the leg (docs/PERFORMANCE.md,
        // "Device bus"). So the reading is carried forward by what is still on its way
        // (a Smith predictor whose model of a drive is that it follows its command) and
        // compared with the newest plan. With no lag this is the reading and the plan
        // of the last tick, as without a network.
        let newest = self.commands.ago(0).unwrap_or(*self.shaper.command());
        let measured = input.legs + (newest - commanded);
        let plan_then = self.last_plan.unwrap_or(input.legs);
        let revised = self
            .supervisor
            .update(&plan_then, &measured, &plan_next, dt)
            .map_err(Fault::Supervisor)?;
        self.last_plan = Some(plan_next);

        // 6. Command shaping.
        if !revised.iter().all(|l| l.is_finite()) {
            return Err(Fault::NonFiniteCommand);
        }
        let shaper_before = self.shaper;
        let shaped = self.shaper.shape(&revised, dt).map_err(Fault::Limits)?;
        if shaped.any_limited() {
            alarms.raise(Alarms::LEG_LIMITED);
        }
        // 6b. The pose the shaped commands put the platform in must be buildable: legs
        // clear of each other, joints inside their angles. Refused, the shaper forgets
        // the command and the last good one holds.
        if let Err(e) = self.check_commanded_pose(&shaped.command, alarms) {
            self.shaper = shaper_before;
            return Err(Fault::Buildability(e));
        }
        self.commands.push(shaped.command);

        // 8. Macro side: the nominal cabin pose, nudged by the slow tracker feedback.
        let cabin_des = self.track.nominal_cabin_pose_at(t, &home);
        let cabin_des_next = self.track.nominal_cabin_pose_at(t + dt, &home);
        let cable_cmd = self.cable_command(&cabin_des, &cabin_des_next, &cabin_meas, alarms)?;

        // 9. Telemetry: the feed as the paper measured it, cabin measurement composed
        // with the Stewart forward kinematics of the leg feedback. A measurement is
        // not refused for being at the edge of the task space: limits act on commands.
        let newton = &self.stewart.newton;
        let feed_meas =
            match self
                .stewart
                .geometry
                .forward(&input.legs, &self.platform_meas, newton)
            {
                Ok(solution) => {
                    self.platform_meas = solution.pose;
                    cabin_meas * solution.pose
                }
                Err(_) => {
                    alarms.raise(Alarms::FEED_MEASUREMENT_FAILED);
                    unknown_pose()
                }
            };
        let feed_des = self
            .track
            .feed_pose_at(t, &(cabin_meas.rotation * Vector3::y()))
            .map_err(|_| Fault::DesiredPose)?;
        let (kp, ki, kd) = gain_vectors(&self.supervisor);
        let (hour_angle_rad, ra_app_rad, dec_app_rad) = self.track.pointed_place_at(t);
        let telemetry = TelemetrySample {
            t_s: t,
            utc_unix_s: self.track.utc_unix_s_at(t),
            hour_angle_rad,
            ra_app_rad,
            dec_app_rad,
            feed_des,
            feed_meas,
            feed_true: input.feed_true,
            cabin_des,
            cabin_meas,
            cabin_pred,
            cabin_true: input.cabin_true,
            leg_cmd: shaped.command,
            leg_act: input.legs,
            cable_cmd,
            kp,
            ki,
            kd,
            feed_pos_err_m: (feed_meas.translation.vector - feed_des.translation.vector).norm(),
            feed_point_err_rad: axis_angle_between(&feed_meas, &feed_des),
            cabin_pos_err_m: (cabin_meas.translation.vector - cabin_des.translation.vector).norm(),
            cabin_point_err_rad: axis_angle_between(&cabin_meas, &cabin_des),
            loop_late_s: 0.0,
        };
        Ok((shaped.command, cable_cmd, telemetry))
    }

    /// Solves the platform pose of `legs` (warm from the last command's) and checks its
    /// clearance and joint angles, raising the early-warning alarms.
    fn check_commanded_pose(
        &mut self,
        legs: &Legs,
        alarms: &mut Alarms,
    ) -> Result<(), StewartError> {
        let s = &self.stewart;
        let pose = s
            .geometry
            .forward(legs, &self.platform_cmd, &s.newton)?
            .pose;
        let m = s.check_buildable(&pose)?;
        if m.gap_m < 2.0 * s.min_clearance_m {
            alarms.raise(Alarms::LEG_CLEARANCE_LOW);
        }
        if m.universal.1 > 0.9 * s.universal_joint_limit_rad
            || m.spherical.1 > 0.9 * s.spherical_joint_limit_rad
        {
            alarms.raise(Alarms::JOINT_NEAR_LIMIT);
        }
        self.platform_cmd = pose;
        Ok(())
    }

    fn cable_command(
        &mut self,
        cabin_des: &Pose,
        cabin_des_next: &Pose,
        cabin_meas: &Pose,
        alarms: &mut Alarms,
    ) -> Result<Legs, Fault> {
        let dt = self.config.period_s;
        let error = cabin_des.translation.vector - cabin_meas.translation.vector;
        // The feedback integrates every tick; only the (costly) lengths are decimated.
        self.macro_correction_m += error * (self.config.macro_gain_per_s * dt);
        let limit = self.config.macro_correction_limit_m;
        let size = self.macro_correction_m.norm();
        if size > limit {
            self.macro_correction_m *= limit / size;
            alarms.raise(Alarms::MACRO_CORRECTION_LIMITED);
        }
        self.ticks_since_cables = self.ticks_since_cables.saturating_add(1);
        if self.ticks_since_cables < self.config.cable_decimation {
            return Ok(self.last_cable_cmd);
        }
        self.ticks_since_cables = 0;
        let mut commanded = *cabin_des_next;
        commanded.translation.vector += self.macro_correction_m;
        let cables = &self.config.cables;
        let cmd = if self.config.sag_compensation {
            match cables.sag_compensated(&commanded, &Wrench::zeros(), self.sag_warm.as_ref()) {
                Ok(statics) => {
                    self.sag_warm = Some(statics);
                    statics.unstretched_m
                }
                Err(_) => {
                    alarms.raise(Alarms::SAG_FALLBACK);
                    self.sag_warm = None;
                    cables.straight_lengths(&commanded)
                }
            }
        } else {
            cables.straight_lengths(&commanded)
        };
        if !cmd.iter().all(|l| l.is_finite()) {
            return Err(Fault::NonFiniteCommand);
        }
        self.last_cable_cmd = cmd;
        Ok(cmd)
    }

    fn fault_telemetry(&self, input: &TickInput, held: &Legs) -> TelemetrySample {
        let nan = unknown_pose();
        let (kp, ki, kd) = gain_vectors(&self.supervisor);
        let (hour_angle_rad, ra_app_rad, dec_app_rad) = self.track.pointed_place_at(input.t_s);
        TelemetrySample {
            t_s: input.t_s,
            utc_unix_s: self.track.utc_unix_s_at(input.t_s),
            hour_angle_rad,
            ra_app_rad,
            dec_app_rad,
            feed_des: nan,
            feed_meas: nan,
            feed_true: input.feed_true,
            cabin_des: self
                .track
                .nominal_cabin_pose_at(input.t_s, &self.stewart.home),
            cabin_meas: self.cabin_meas.unwrap_or(nan),
            cabin_pred: nan,
            cabin_true: input.cabin_true,
            leg_cmd: *held,
            leg_act: input.legs,
            cable_cmd: self.last_cable_cmd,
            kp,
            ki,
            kd,
            feed_pos_err_m: f64::NAN,
            feed_point_err_rad: f64::NAN,
            cabin_pos_err_m: f64::NAN,
            cabin_point_err_rad: f64::NAN,
            loop_late_s: 0.0,
        }
    }
}

/// The supervisor's gains as three six-vectors (K_P, K_I in 1/s, K_D in s).
fn gain_vectors(supervisor: &Supervisor) -> (Legs, Legs, Legs) {
    let g = supervisor.gains();
    (
        Legs::from_fn(|i, _| g[i].kp),
        Legs::from_fn(|i, _| g[i].ki),
        Legs::from_fn(|i, _| g[i].kd),
    )
}
