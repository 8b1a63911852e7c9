//! Hardware profiles: one TOML file holds the site, the geometry, the limits, the
//! control rates and gains, and one driver per device role. Units are in the key names
//! (`_deg`, `_m`, `_ms`, …); inside the program everything is SI.
//!
//! Parsing is strict (unknown keys are errors, every key is required) and validation
//! reports every problem it finds with its key path, so `feedtrack profile check`
//! can list them all at once.

use std::fmt;
use std::path::Path;

use anyhow::Context;
use feedtrack_control::aipid::{AipidConfig, Gains};
use feedtrack_control::cable_robot::{CabinLoad, CableRobot, CableRobotGeometry};
use feedtrack_control::catenary::{ElasticCable, STANDARD_GRAVITY_M_PER_S2};
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::executive::{
    ASSUMED_FRICTION, ASSUMED_MASS, ServoGains, ServoScaling, matched_feed_forward,
};
use feedtrack_control::frames::Site;
use feedtrack_control::hexapod::HexapodGeometry;
use feedtrack_control::limits::LimitsConfig;
use feedtrack_control::predictor::{KalmanPredictorConfig, PaperPredictorConfig, PredictorKind};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_control::td::TdParams;
use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::{
    ActuatorConfig, CabinBody, Calibration, DynamicsConfig, Gust, PlatformBody, TrackerConfig,
    WinchConfig, WindConfig,
};
use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The built-in default profile: the paper's 50 m field model with simulated devices.
pub const DEFAULT_PROFILE_TOML: &str = include_str!("../../profiles/sim-50m.toml");

/// A hardware profile as written in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Short name, shown in reports and the dashboard.
    pub name: String,
    /// One line on what the profile describes.
    pub description: String,
    /// Where the telescope is.
    pub site: SiteSection,
    /// The Stewart platform under the cabin.
    pub stewart: StewartSection,
    /// The cable robot as the controller models it.
    pub cables: CablesSection,
    /// Masses the cables carry.
    pub cabin: CabinSection,
    /// Control rates, predictor and macro feedback.
    pub control: ControlSection,
    /// The paper's predictor's differentiators.
    pub predictor: PredictorSection,
    /// The AIPID supervisor.
    pub supervisor: SupervisorSection,
    /// Actuator limits.
    pub limits: LimitsSection,
    /// One driver per device role.
    pub drivers: DriversSection,
    /// The simulated plant; required when any driver is `sim`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimSection>,
}

/// `[site]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteSection {
    pub latitude_deg: f64,
    pub curvature_radius_m: f64,
    pub focal_ratio: f64,
}

/// `[stewart]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StewartSection {
    pub base_radius_m: f64,
    pub base_pair_spread_deg: f64,
    pub platform_radius_m: f64,
    pub platform_pair_spread_deg: f64,
    pub home_z_m: f64,
    pub stroke_m: f64,
    pub workspace_radius_m: f64,
}

/// `[cables]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CablesSection {
    pub tower_radius_m: f64,
    pub anchor_height_m: f64,
    pub attachment_ring_radius_m: f64,
    pub attachment_ring_height_m: f64,
    pub linear_density_kg_m: f64,
    pub modulus_gpa: f64,
    pub sag_compensation: bool,
    pub command_rate_hz: f64,
}

/// `[cabin]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CabinSection {
    pub mass_kg: f64,
    pub centre_of_mass_height_m: f64,
    pub platform_mass_kg: f64,
}

/// `[control]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    pub rate_hz: f64,
    pub predictor: String,
    pub extra_horizon_ms: f64,
    pub tracker_timeout_ms: f64,
    pub macro_gain_per_s: f64,
    pub macro_correction_limit_mm: f64,
}

/// `[predictor]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictorSection {
    pub suppositional_base_radius_m: f64,
    pub suppositional_base_height_m: f64,
    pub suppositional_base_pair_spread_deg: f64,
    pub suppositional_platform_radius_m: f64,
    pub suppositional_platform_pair_spread_deg: f64,
    pub kalman_measurement_sigma_um: f64,
    pub kalman_jerk_density_m2_s5: f64,
    pub tracker_rate_hz: f64,
    pub length_delta_m_s2: f64,
    pub length_filter_factor_samples: f64,
    pub rate_delta_m_s3: f64,
    pub rate_filter_factor_samples: f64,
    pub max_gap_ms: f64,
}

/// `[supervisor]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSection {
    pub enabled: bool,
    pub gamma_per_s: f64,
    pub initial: GainsSection,
    pub min: GainsSection,
    pub max: GainsSection,
    pub epsilon_mm: f64,
    pub time_scale_s: f64,
    pub leakage_per_s: f64,
    pub integral_limit_mm_s: f64,
    pub derivative_filter_ms: f64,
    pub max_correction_mm: f64,
}

/// A set of PID gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsSection {
    pub kp: f64,
    pub ki_per_s: f64,
    pub kd_s: f64,
}

/// `[limits]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    pub max_velocity_mm_s: f64,
    pub max_acceleration_m_s2: f64,
    pub stroke_fault_margin_mm: f64,
    pub workspace_margin_mm: f64,
}

/// `[drivers]`: which implementation serves each device role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriversSection {
    pub tracker: DriverSection,
    pub actuators: DriverSection,
    pub winches: DriverSection,
}

/// One driver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSection {
    /// `sim`: the built-in simulator.
    pub kind: String,
}

/// `[sim]`: the simulated plant. The cable and Stewart models are the controller's
/// (`[cables]`, `[stewart]`); `calibration` holds the only differences between them and
/// the simulated machine. Masses come from `[cabin]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    pub calibration: SimCalibrationSection,
    pub cabin: SimCabinSection,
    pub platform: SimPlatformSection,
    pub actuators: SimActuatorsSection,
    pub winches: SimWinchesSection,
    pub wind: SimWindSection,
    pub tracker: SimTrackerSection,
    pub dynamics: SimDynamicsSection,
}

/// `[sim.calibration]`: the true machine minus the controller's model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimCalibrationSection {
    pub cable_modulus_ratio: f64,
    pub cable_weight_ratio: f64,
    pub drum_radius_ratio: f64,
    pub cable_zero_offset_mm: [f64; 6],
    pub anchor_offset_mm: [[f64; 3]; 6],
    pub attachment_offset_mm: [[f64; 3]; 6],
    pub tower_lead_m: f64,
    pub stewart_base_offset_mm: [[f64; 3]; 6],
    pub stewart_platform_offset_mm: [[f64; 3]; 6],
}

/// `[sim.cabin]`: the cabin body's shape (its mass and centre of mass are `[cabin]`'s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimCabinSection {
    pub shell_radius_m: f64,
}

/// `[sim.platform]`: how the Stewart platform's mass (`cabin.platform_mass_kg`) is split:
/// the plate and feed, and six equal actuators sharing the rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimPlatformSection {
    pub plate_mass_kg: f64,
    pub plate_centre_of_mass_z_mm: f64,
    pub plate_radius_mm: f64,
}

/// `[sim.actuators]`: the Stewart actuators and their drives (the stroke is
/// `stewart.stroke_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimActuatorsSection {
    pub reflected_mass_kg: f64,
    pub viscous_friction_n_s_m: f64,
    pub coulomb_friction_n: f64,
    pub max_speed_mm_s: f64,
    pub encoder_counts_per_rev: f64,
    pub lead_mm: f64,
    pub lead_error_um: f64,
    pub kp: [f64; 6],
    pub ki: [f64; 6],
    pub kd: [f64; 6],
}

/// `[sim.winches]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimWinchesSection {
    pub drum_radius_mm: f64,
    pub gear_ratio: f64,
    pub encoder_lines_per_rev: f64,
    pub quadrature: f64,
    pub max_motor_rpm: f64,
    pub position_gain_per_s: f64,
    pub velocity_feed_forward: f64,
    pub velocity_time_constant_ms: f64,
    pub max_acceleration_m_s2: f64,
}

/// `[sim.wind]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimWindSection {
    pub mean_speed_m_s: f64,
    pub direction_towards_deg: f64,
    pub turbulence_intensity: f64,
    pub length_scale_m: f64,
    pub air_density_kg_m3: f64,
    pub cabin_drag_horizontal: f64,
    pub cabin_drag_vertical: f64,
    pub cable_drag: f64,
    pub cable_diameter_mm: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gust: Option<SimGustSection>,
}

/// `[sim.wind.gust]`: an optional 1 − cos gust along the mean direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimGustSection {
    pub start_s: f64,
    pub duration_s: f64,
    pub peak_m_s: f64,
}

/// `[sim.tracker]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimTrackerSection {
    pub rate_hz: f64,
    pub latency_ms: f64,
    pub station_m: [f64; 3],
    pub lateral_sigma_um_per_m: f64,
    pub range_sigma_um: f64,
    pub angle_sigma_urad: f64,
    pub dropout_probability: f64,
}

/// `[sim.dynamics]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimDynamicsSection {
    pub cable_damping_ms: f64,
    pub max_substep_ms: f64,
}

/// One problem found in a profile, with the key path it concerns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// Dotted key path, e.g. `stewart.stroke_m`.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl DriversSection {
    /// Whether any role is served by the built-in simulator.
    pub fn any_sim(&self) -> bool {
        [&self.tracker, &self.actuators, &self.winches]
            .iter()
            .any(|d| d.kind == "sim")
    }
}

/// Driver kinds this build knows.
pub const DRIVER_KINDS: [&str; 1] = ["sim"];

impl Profile {
    /// The built-in default profile.
    pub fn default_sim() -> Self {
        Self::parse(DEFAULT_PROFILE_TOML).expect("the built-in profile parses")
    }

    /// Parses TOML text; the error names the key and line of the first structural
    /// problem (unknown key, missing key, wrong type).
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        Ok(toml::from_str(text)?)
    }

    /// Reads and parses a profile file.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read profile {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("profile {}", path.display()))
    }

    /// Every semantic problem: ranges, signs, non-finite values, unknown names, and
    /// what the control core refuses.
    pub fn problems(&self) -> Vec<Problem> {
        let mut p = Checker::default();
        let s = &self.site;
        p.range("site.latitude_deg", s.latitude_deg, -90.0, 90.0);
        p.positive("site.curvature_radius_m", s.curvature_radius_m);
        p.range("site.focal_ratio", s.focal_ratio, 0.01, 0.99);
        let st = &self.stewart;
        p.positive("stewart.base_radius_m", st.base_radius_m);
        p.range(
            "stewart.base_pair_spread_deg",
            st.base_pair_spread_deg,
            0.1,
            119.9,
        );
        p.positive("stewart.platform_radius_m", st.platform_radius_m);
        p.range(
            "stewart.platform_pair_spread_deg",
            st.platform_pair_spread_deg,
            0.1,
            119.9,
        );
        p.range("stewart.home_z_m", st.home_z_m, -10.0, -0.01);
        p.positive("stewart.stroke_m", st.stroke_m);
        p.positive("stewart.workspace_radius_m", st.workspace_radius_m);
        let c = &self.cables;
        p.positive("cables.tower_radius_m", c.tower_radius_m);
        p.finite("cables.anchor_height_m", c.anchor_height_m);
        p.positive(
            "cables.attachment_ring_radius_m",
            c.attachment_ring_radius_m,
        );
        p.finite(
            "cables.attachment_ring_height_m",
            c.attachment_ring_height_m,
        );
        p.positive("cables.linear_density_kg_m", c.linear_density_kg_m);
        p.positive("cables.modulus_gpa", c.modulus_gpa);
        p.positive("cables.command_rate_hz", c.command_rate_hz);
        let cab = &self.cabin;
        p.positive("cabin.mass_kg", cab.mass_kg);
        p.finite("cabin.centre_of_mass_height_m", cab.centre_of_mass_height_m);
        p.non_negative("cabin.platform_mass_kg", cab.platform_mass_kg);
        let ctl = &self.control;
        p.range("control.rate_hz", ctl.rate_hz, 1.0, 20_000.0);
        if PredictorKind::from_name(&ctl.predictor).is_none() {
            p.push(
                "control.predictor",
                format!(
                    "unknown predictor {:?}; expected paper, finite-difference, none or kalman",
                    ctl.predictor
                ),
            );
        }
        p.non_negative("control.extra_horizon_ms", ctl.extra_horizon_ms);
        p.positive("control.tracker_timeout_ms", ctl.tracker_timeout_ms);
        p.non_negative("control.macro_gain_per_s", ctl.macro_gain_per_s);
        p.non_negative(
            "control.macro_correction_limit_mm",
            ctl.macro_correction_limit_mm,
        );
        if ctl.rate_hz.is_finite()
            && c.command_rate_hz.is_finite()
            && c.command_rate_hz > ctl.rate_hz
        {
            p.push(
                "cables.command_rate_hz",
                "must not exceed control.rate_hz".into(),
            );
        }
        let pr = &self.predictor;
        p.positive(
            "predictor.suppositional_base_radius_m",
            pr.suppositional_base_radius_m,
        );
        p.finite(
            "predictor.suppositional_base_height_m",
            pr.suppositional_base_height_m,
        );
        p.range(
            "predictor.suppositional_base_pair_spread_deg",
            pr.suppositional_base_pair_spread_deg,
            0.1,
            119.9,
        );
        p.positive(
            "predictor.suppositional_platform_radius_m",
            pr.suppositional_platform_radius_m,
        );
        p.range(
            "predictor.suppositional_platform_pair_spread_deg",
            pr.suppositional_platform_pair_spread_deg,
            0.1,
            119.9,
        );
        p.positive(
            "predictor.kalman_measurement_sigma_um",
            pr.kalman_measurement_sigma_um,
        );
        p.positive(
            "predictor.kalman_jerk_density_m2_s5",
            pr.kalman_jerk_density_m2_s5,
        );
        p.positive("predictor.tracker_rate_hz", pr.tracker_rate_hz);
        p.positive("predictor.length_delta_m_s2", pr.length_delta_m_s2);
        p.at_least(
            "predictor.length_filter_factor_samples",
            pr.length_filter_factor_samples,
            1.0,
        );
        p.positive("predictor.rate_delta_m_s3", pr.rate_delta_m_s3);
        p.at_least(
            "predictor.rate_filter_factor_samples",
            pr.rate_filter_factor_samples,
            1.0,
        );
        p.positive("predictor.max_gap_ms", pr.max_gap_ms);
        let sup = &self.supervisor;
        p.non_negative("supervisor.gamma_per_s", sup.gamma_per_s);
        for (name, g) in [("initial", sup.initial), ("min", sup.min), ("max", sup.max)] {
            p.finite(&format!("supervisor.{name}.kp"), g.kp);
            p.finite(&format!("supervisor.{name}.ki_per_s"), g.ki_per_s);
            p.finite(&format!("supervisor.{name}.kd_s"), g.kd_s);
        }
        for (key, lo, init, hi) in [
            ("kp", sup.min.kp, sup.initial.kp, sup.max.kp),
            (
                "ki_per_s",
                sup.min.ki_per_s,
                sup.initial.ki_per_s,
                sup.max.ki_per_s,
            ),
            ("kd_s", sup.min.kd_s, sup.initial.kd_s, sup.max.kd_s),
        ] {
            if !(lo <= init && init <= hi) {
                p.push(
                    &format!("supervisor.initial.{key}"),
                    format!("must lie within [supervisor.min.{key}, supervisor.max.{key}] = [{lo}, {hi}], is {init}"),
                );
            }
        }
        p.positive("supervisor.epsilon_mm", sup.epsilon_mm);
        p.positive("supervisor.time_scale_s", sup.time_scale_s);
        p.non_negative("supervisor.leakage_per_s", sup.leakage_per_s);
        p.non_negative("supervisor.integral_limit_mm_s", sup.integral_limit_mm_s);
        p.non_negative("supervisor.derivative_filter_ms", sup.derivative_filter_ms);
        p.non_negative("supervisor.max_correction_mm", sup.max_correction_mm);
        let lim = &self.limits;
        p.positive("limits.max_velocity_mm_s", lim.max_velocity_mm_s);
        p.positive("limits.max_acceleration_m_s2", lim.max_acceleration_m_s2);
        p.non_negative("limits.stroke_fault_margin_mm", lim.stroke_fault_margin_mm);
        p.non_negative("limits.workspace_margin_mm", lim.workspace_margin_mm);
        for (role, d) in [
            ("tracker", &self.drivers.tracker),
            ("actuators", &self.drivers.actuators),
            ("winches", &self.drivers.winches),
        ] {
            if !DRIVER_KINDS.contains(&d.kind.as_str()) {
                p.push(
                    &format!("drivers.{role}.kind"),
                    format!(
                        "unknown driver kind {:?}; this build has: {}",
                        d.kind,
                        DRIVER_KINDS.join(", ")
                    ),
                );
            }
        }
        match &self.sim {
            Some(sim) => self.sim_problems(sim, &mut p),
            None => {
                if self.drivers.any_sim() {
                    p.push(
                        "sim",
                        "missing: a sim driver is configured, so the [sim] section is required"
                            .into(),
                    );
                }
            }
        }
        // What the control core itself refuses, once the fields are individually sane.
        if p.problems.is_empty()
            && let Err(e) = self.controller_config()
        {
            p.push("(profile)", e.to_string());
        }
        // What the simulator refuses.
        if p.problems.is_empty()
            && self.sim.is_some()
            && let Err(e) = self.plant_config()
        {
            p.push("sim", format!("{e:#}"));
        }
        p.problems
    }

    fn sim_problems(&self, sim: &SimSection, p: &mut Checker) {
        let c = &sim.calibration;
        p.positive("sim.calibration.cable_modulus_ratio", c.cable_modulus_ratio);
        p.positive("sim.calibration.cable_weight_ratio", c.cable_weight_ratio);
        p.positive("sim.calibration.drum_radius_ratio", c.drum_radius_ratio);
        for (k, v) in c.cable_zero_offset_mm.iter().enumerate() {
            p.finite(&format!("sim.calibration.cable_zero_offset_mm[{k}]"), *v);
        }
        for (key, vs) in [
            ("anchor_offset_mm", &c.anchor_offset_mm),
            ("attachment_offset_mm", &c.attachment_offset_mm),
            ("stewart_base_offset_mm", &c.stewart_base_offset_mm),
            ("stewart_platform_offset_mm", &c.stewart_platform_offset_mm),
        ] {
            for (k, v) in vs.iter().enumerate() {
                for (i, x) in v.iter().enumerate() {
                    p.finite(&format!("sim.calibration.{key}[{k}][{i}]"), *x);
                }
            }
        }
        p.non_negative("sim.calibration.tower_lead_m", c.tower_lead_m);

        let cab = &sim.cabin;
        p.positive("sim.cabin.shell_radius_m", cab.shell_radius_m);
        let h = self.cabin.centre_of_mass_height_m;
        if cab.shell_radius_m.is_finite() && cab.shell_radius_m > 0.0 && h.is_finite() {
            let hi = 0.5 * cab.shell_radius_m;
            if !(0.0..hi).contains(&h) {
                p.push(
                    "cabin.centre_of_mass_height_m",
                    format!(
                        "the simulated cabin (a shell on a floor disc) needs it within [0, sim.cabin.shell_radius_m / 2) = [0, {hi}), is {h}"
                    ),
                );
            }
        }

        let pl = &sim.platform;
        p.positive("sim.platform.plate_mass_kg", pl.plate_mass_kg);
        let gross = self.cabin.platform_mass_kg;
        if pl.plate_mass_kg.is_finite() && gross.is_finite() && pl.plate_mass_kg > gross {
            p.push(
                "sim.platform.plate_mass_kg",
                format!(
                    "must not exceed cabin.platform_mass_kg = {gross} kg (the legs share the rest), is {}",
                    pl.plate_mass_kg
                ),
            );
        }
        p.finite(
            "sim.platform.plate_centre_of_mass_z_mm",
            pl.plate_centre_of_mass_z_mm,
        );
        p.non_negative("sim.platform.plate_radius_mm", pl.plate_radius_mm);

        let a = &sim.actuators;
        p.positive("sim.actuators.reflected_mass_kg", a.reflected_mass_kg);
        p.non_negative(
            "sim.actuators.viscous_friction_n_s_m",
            a.viscous_friction_n_s_m,
        );
        p.non_negative("sim.actuators.coulomb_friction_n", a.coulomb_friction_n);
        p.positive("sim.actuators.max_speed_mm_s", a.max_speed_mm_s);
        p.at_least(
            "sim.actuators.encoder_counts_per_rev",
            a.encoder_counts_per_rev,
            1.0,
        );
        p.positive("sim.actuators.lead_mm", a.lead_mm);
        p.non_negative("sim.actuators.lead_error_um", a.lead_error_um);
        for k in 0..6 {
            p.positive(&format!("sim.actuators.kp[{k}]"), a.kp[k]);
            p.non_negative(&format!("sim.actuators.ki[{k}]"), a.ki[k]);
            p.non_negative(&format!("sim.actuators.kd[{k}]"), a.kd[k]);
        }

        let w = &sim.winches;
        p.positive("sim.winches.drum_radius_mm", w.drum_radius_mm);
        p.positive("sim.winches.gear_ratio", w.gear_ratio);
        p.at_least(
            "sim.winches.encoder_lines_per_rev",
            w.encoder_lines_per_rev,
            1.0,
        );
        p.at_least("sim.winches.quadrature", w.quadrature, 1.0);
        p.positive("sim.winches.max_motor_rpm", w.max_motor_rpm);
        p.positive("sim.winches.position_gain_per_s", w.position_gain_per_s);
        p.range(
            "sim.winches.velocity_feed_forward",
            w.velocity_feed_forward,
            0.0,
            2.0,
        );
        p.positive(
            "sim.winches.velocity_time_constant_ms",
            w.velocity_time_constant_ms,
        );
        p.positive("sim.winches.max_acceleration_m_s2", w.max_acceleration_m_s2);

        let wi = &sim.wind;
        p.non_negative("sim.wind.mean_speed_m_s", wi.mean_speed_m_s);
        p.range(
            "sim.wind.direction_towards_deg",
            wi.direction_towards_deg,
            -360.0,
            360.0,
        );
        p.range(
            "sim.wind.turbulence_intensity",
            wi.turbulence_intensity,
            0.0,
            1.0,
        );
        p.positive("sim.wind.length_scale_m", wi.length_scale_m);
        p.non_negative("sim.wind.air_density_kg_m3", wi.air_density_kg_m3);
        p.non_negative("sim.wind.cabin_drag_horizontal", wi.cabin_drag_horizontal);
        p.non_negative("sim.wind.cabin_drag_vertical", wi.cabin_drag_vertical);
        p.non_negative("sim.wind.cable_drag", wi.cable_drag);
        p.non_negative("sim.wind.cable_diameter_mm", wi.cable_diameter_mm);
        if let Some(g) = &wi.gust {
            p.finite("sim.wind.gust.start_s", g.start_s);
            p.positive("sim.wind.gust.duration_s", g.duration_s);
            p.finite("sim.wind.gust.peak_m_s", g.peak_m_s);
        }

        let t = &sim.tracker;
        p.positive("sim.tracker.rate_hz", t.rate_hz);
        p.non_negative("sim.tracker.latency_ms", t.latency_ms);
        for (i, x) in t.station_m.iter().enumerate() {
            p.finite(&format!("sim.tracker.station_m[{i}]"), *x);
        }
        p.non_negative(
            "sim.tracker.lateral_sigma_um_per_m",
            t.lateral_sigma_um_per_m,
        );
        p.non_negative("sim.tracker.range_sigma_um", t.range_sigma_um);
        p.non_negative("sim.tracker.angle_sigma_urad", t.angle_sigma_urad);
        p.range(
            "sim.tracker.dropout_probability",
            t.dropout_probability,
            0.0,
            0.999,
        );

        let d = &sim.dynamics;
        p.non_negative("sim.dynamics.cable_damping_ms", d.cable_damping_ms);
        p.positive("sim.dynamics.max_substep_ms", d.max_substep_ms);
    }

    /// The simulated plant the profile describes: the controller's cable and Stewart
    /// models ([`Profile::controller_config`]) with `[sim]`'s calibration errors, the
    /// cabin and platform masses of `[cabin]`, and `[sim]`'s devices. Call after
    /// [`Profile::problems`] came back empty; it refuses what the simulator would.
    pub fn plant_config(&self) -> anyhow::Result<PlantConfig> {
        let sim = self
            .sim
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the profile has no [sim] section"))?;
        let controller = self.controller_config()?;
        let model = controller.cables;
        // Scalars are divided (correctly rounded: 13 µm gives the same number as
        // 0.013e-3), vectors scaled as `Calibration::fifty_metre_model` writes them, so
        // the shipped profile simulates the field model bit for bit.
        let mm = |v: [f64; 3]| Vector3::from(v) * 1e-3;
        let c = &sim.calibration;
        let calibration = Calibration {
            cable_modulus_ratio: c.cable_modulus_ratio,
            cable_weight_ratio: c.cable_weight_ratio,
            drum_radius_ratio: c.drum_radius_ratio,
            cable_zero_offset_m: c.cable_zero_offset_mm.map(|x| x / 1e3),
            anchor_offset_m: c.anchor_offset_mm.map(mm),
            attachment_offset_m: c.attachment_offset_mm.map(mm),
            tower_lead_m: c.tower_lead_m,
            stewart_base_offset_m: c.stewart_base_offset_mm.map(mm),
            stewart_platform_offset_m: c.stewart_platform_offset_mm.map(mm),
        };
        let cabin = CabinBody::shell_on_floor(
            self.cabin.mass_kg,
            sim.cabin.shell_radius_m,
            self.cabin.centre_of_mass_height_m,
        );
        let pl = &sim.platform;
        let plate_mass_kg = pl.plate_mass_kg;
        let plate_r2 = (pl.plate_radius_mm / 1e3).powi(2);
        let platform = PlatformBody {
            leg_mass_kg: (self.cabin.platform_mass_kg - plate_mass_kg) / 6.0,
            plate_mass_kg,
            plate_centre_of_mass_m: Point3::new(0.0, 0.0, pl.plate_centre_of_mass_z_mm / 1e3),
            // A uniform disc.
            plate_inertia_kg_m2: Matrix3::from_diagonal(&Vector3::new(
                0.25 * plate_mass_kg * plate_r2,
                0.25 * plate_mass_kg * plate_r2,
                0.5 * plate_mass_kg * plate_r2,
            )),
        };
        let a = &sim.actuators;
        let lead_m = a.lead_mm / 1e3;
        let counts_per_metre = a.encoder_counts_per_rev / lead_m;
        let scaling = ServoScaling {
            counts_per_metre,
            ..ServoScaling::default()
        };
        let (kvff, kaff) = matched_feed_forward(ASSUMED_MASS, ASSUMED_FRICTION, &scaling);
        let actuators = ActuatorConfig {
            reflected_mass_kg: a.reflected_mass_kg,
            viscous_friction_n_s_per_m: a.viscous_friction_n_s_m,
            coulomb_friction_n: a.coulomb_friction_n,
            stroke_m: self.stewart.stroke_m,
            max_speed_m_per_s: a.max_speed_mm_s / 1e3,
            counts_per_metre,
            lead_error_m: a.lead_error_um / 1e6,
            lead_m,
            scaling,
            gains: std::array::from_fn(|k| ServoGains {
                kp: a.kp[k],
                ki: a.ki[k],
                kd: a.kd[k],
                kvff,
                kaff,
            }),
        };
        let w = &sim.winches;
        let winches = WinchConfig {
            model_drum_radius_m: w.drum_radius_mm / 1e3,
            gear_ratio: w.gear_ratio,
            encoder_lines_per_rev: w.encoder_lines_per_rev,
            quadrature: w.quadrature,
            max_motor_rpm: w.max_motor_rpm,
            position_gain_per_s: w.position_gain_per_s,
            velocity_feed_forward: w.velocity_feed_forward,
            velocity_time_constant_s: w.velocity_time_constant_ms / 1e3,
            max_acceleration_m_per_s2: w.max_acceleration_m_s2,
        };
        let wi = &sim.wind;
        let r2 = sim.cabin.shell_radius_m.powi(2);
        let wind = WindConfig {
            mean_speed_m_per_s: wi.mean_speed_m_s,
            direction_rad: wi.direction_towards_deg.to_radians(),
            turbulence_intensity: wi.turbulence_intensity,
            length_scale_m: wi.length_scale_m,
            gust: wi.gust.map(|g| Gust {
                start_s: g.start_s,
                duration_s: g.duration_s,
                peak_m_per_s: g.peak_m_s,
            }),
            air_density_kg_per_m3: wi.air_density_kg_m3,
            cabin_drag_horizontal: wi.cabin_drag_horizontal,
            // The dome seen from the side is a half disc, from above a disc.
            cabin_area_horizontal_m2: std::f64::consts::PI * r2 / 2.0,
            cabin_drag_vertical: wi.cabin_drag_vertical,
            cabin_area_vertical_m2: std::f64::consts::PI * r2,
            cable_drag: wi.cable_drag,
            cable_diameter_m: wi.cable_diameter_mm / 1e3,
        };
        let t = &sim.tracker;
        let tracker = TrackerConfig {
            rate_hz: t.rate_hz,
            latency_s: t.latency_ms / 1e3,
            station_m: Point3::from(t.station_m),
            lateral_sigma_per_m: t.lateral_sigma_um_per_m / 1e6,
            range_sigma_m: t.range_sigma_um / 1e6,
            angle_sigma_rad: t.angle_sigma_urad / 1e6,
            dropout_probability: t.dropout_probability,
        };
        let d = &sim.dynamics;
        let dynamics = DynamicsConfig {
            cable_damping_s: d.cable_damping_ms / 1e3,
            max_substep_s: d.max_substep_ms / 1e3,
            ..DynamicsConfig::fifty_metre_model()
        };
        let plant = PlantConfig {
            gravity_m_per_s2: model.load.gravity_m_per_s2,
            model,
            calibration,
            cabin,
            stewart: controller.stewart,
            platform,
            actuators,
            winches,
            wind,
            tracker,
            dynamics,
        };
        plant.validate()?;
        Ok(plant)
    }

    /// The profile as the control core's configuration. Call after [`Profile::problems`]
    /// came back empty; it refuses what the core would.
    pub fn controller_config(&self) -> anyhow::Result<ControllerConfig> {
        let st = &self.stewart;
        let stewart = StewartConfig {
            base_radius_m: st.base_radius_m,
            base_pair_spread_rad: st.base_pair_spread_deg.to_radians(),
            platform_radius_m: st.platform_radius_m,
            platform_pair_spread_rad: st.platform_pair_spread_deg.to_radians(),
            home_z_m: st.home_z_m,
            stroke_m: st.stroke_m,
            workspace_radius_m: st.workspace_radius_m,
        };
        let home_length = Stewart::new(&stewart).home_length_m;
        let lim = &self.limits;
        let limits = LimitsConfig::new(
            home_length - st.stroke_m / 2.0,
            home_length + st.stroke_m / 2.0,
            lim.max_velocity_mm_s * 1e-3,
            lim.max_acceleration_m_s2,
            lim.stroke_fault_margin_mm * 1e-3,
        )
        .map_err(|e| anyhow::anyhow!("limits: {e}"))?;
        let c = &self.cables;
        let cables = CableRobot {
            geometry: CableRobotGeometry::crossed(
                c.tower_radius_m,
                c.anchor_height_m,
                c.attachment_ring_radius_m,
                c.attachment_ring_height_m,
            ),
            cable: ElasticCable::steel_wire_rope(
                c.linear_density_kg_m,
                c.modulus_gpa * 1e9,
                STANDARD_GRAVITY_M_PER_S2,
            ),
            load: CabinLoad {
                cabin_mass_kg: self.cabin.mass_kg,
                cabin_centre_of_mass_m: Point3::new(0.0, 0.0, self.cabin.centre_of_mass_height_m),
                platform_mass_kg: self.cabin.platform_mass_kg,
                platform_centre_of_mass_m: Point3::new(0.0, 0.0, st.home_z_m),
                gravity_m_per_s2: STANDARD_GRAVITY_M_PER_S2,
            },
            ..CableRobot::fifty_metre_model()
        };
        let pr = &self.predictor;
        let h = 1.0 / pr.tracker_rate_hz;
        let td = |delta, factor: f64| {
            TdParams::new(h, factor * h, delta).map_err(|e| anyhow::anyhow!("predictor: {e}"))
        };
        let mut geometry = HexapodGeometry::crossed_pairs(
            pr.suppositional_base_radius_m,
            0.0,
            pr.suppositional_base_pair_spread_deg.to_radians(),
            pr.suppositional_platform_radius_m,
            pr.suppositional_platform_pair_spread_deg.to_radians(),
        );
        for b in &mut geometry.base {
            b.z = pr.suppositional_base_height_m;
        }
        let paper_predictor = PaperPredictorConfig {
            geometry,
            length_td: td(pr.length_delta_m_s2, pr.length_filter_factor_samples)?,
            rate_td: td(pr.rate_delta_m_s3, pr.rate_filter_factor_samples)?,
            max_gap_s: pr.max_gap_ms * 1e-3,
            ..PaperPredictorConfig::default()
        };
        let kalman_predictor = KalmanPredictorConfig {
            geometry,
            measurement_sigma_m: pr.kalman_measurement_sigma_um / 1e6,
            jerk_density_m2_s5: pr.kalman_jerk_density_m2_s5,
            max_gap_s: pr.max_gap_ms * 1e-3,
            ..KalmanPredictorConfig::default()
        };
        let sup = &self.supervisor;
        let gains = |g: GainsSection| Gains {
            kp: g.kp,
            ki: g.ki_per_s,
            kd: g.kd_s,
        };
        let supervisor = AipidConfig {
            enabled: sup.enabled,
            initial: gains(sup.initial),
            min: gains(sup.min),
            max: gains(sup.max),
            gamma: sup.gamma_per_s,
            epsilon: (sup.epsilon_mm * 1e-3).powi(2),
            time_scale: sup.time_scale_s,
            leakage: sup.leakage_per_s,
            integral_limit: sup.integral_limit_mm_s * 1e-3,
            derivative_time_constant: sup.derivative_filter_ms * 1e-3,
            max_correction: sup.max_correction_mm * 1e-3,
        };
        supervisor
            .validate()
            .map_err(|e| anyhow::anyhow!("supervisor: {e}"))?;
        let ctl = &self.control;
        let predictor = PredictorKind::from_name(&ctl.predictor)
            .ok_or_else(|| anyhow::anyhow!("unknown predictor {:?}", ctl.predictor))?;
        Ok(ControllerConfig {
            period_s: 1.0 / ctl.rate_hz,
            stewart,
            predictor,
            paper_predictor,
            kalman_predictor,
            extra_horizon_s: ctl.extra_horizon_ms * 1e-3,
            supervisor,
            limits,
            workspace_margin_m: lim.workspace_margin_mm * 1e-3,
            cables,
            sag_compensation: c.sag_compensation,
            cable_decimation: (ctl.rate_hz / c.command_rate_hz).round().max(1.0) as u32,
            macro_gain_per_s: ctl.macro_gain_per_s,
            macro_correction_limit_m: ctl.macro_correction_limit_mm * 1e-3,
            tracker_timeout_s: ctl.tracker_timeout_ms * 1e-3,
        })
    }

    /// The site the profile describes.
    pub fn site(&self) -> Site {
        Site {
            latitude_rad: self.site.latitude_deg.to_radians(),
            curvature_radius_m: self.site.curvature_radius_m,
            focal_ratio: self.site.focal_ratio,
        }
    }
}

#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn push(&mut self, path: &str, message: String) {
        self.problems.push(Problem {
            path: path.to_string(),
            message,
        });
    }
    fn finite(&mut self, path: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.push(path, format!("must be a finite number, is {v}"));
            false
        }
    }
    fn positive(&mut self, path: &str, v: f64) {
        if self.finite(path, v) && v <= 0.0 {
            self.push(path, format!("must be positive, is {v}"));
        }
    }
    fn non_negative(&mut self, path: &str, v: f64) {
        if self.finite(path, v) && v < 0.0 {
            self.push(path, format!("must not be negative, is {v}"));
        }
    }
    fn at_least(&mut self, path: &str, v: f64, min: f64) {
        if self.finite(path, v) && v < min {
            self.push(path, format!("must be at least {min}, is {v}"));
        }
    }
    fn range(&mut self, path: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(path, v) && !(lo..=hi).contains(&v) {
            self.push(path, format!("must lie within [{lo}, {hi}], is {v}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_profile_is_the_control_cores_field_model() {
        let profile = Profile::default_sim();
        assert!(profile.problems().is_empty(), "{:?}", profile.problems());
        let f = profile.controller_config().unwrap();
        let b = ControllerConfig::fifty_metre_model();
        // Unit conversions (mm → m, deg → rad) may round the last bit.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-12);
        assert!(close(f.period_s, b.period_s));
        assert_eq!(f.predictor, b.predictor);
        assert!(close(
            f.stewart.base_pair_spread_rad,
            b.stewart.base_pair_spread_rad
        ));
        assert!(close(
            f.stewart.platform_pair_spread_rad,
            b.stewart.platform_pair_spread_rad
        ));
        assert_eq!(
            (
                f.stewart.base_radius_m,
                f.stewart.home_z_m,
                f.stewart.stroke_m
            ),
            (
                b.stewart.base_radius_m,
                b.stewart.home_z_m,
                b.stewart.stroke_m
            )
        );
        for (x, y) in [
            (f.limits.min_length(), b.limits.min_length()),
            (f.limits.max_length(), b.limits.max_length()),
            (f.limits.max_velocity(), b.limits.max_velocity()),
            (f.limits.max_acceleration(), b.limits.max_acceleration()),
            (f.limits.fault_margin(), b.limits.fault_margin()),
            (f.workspace_margin_m, b.workspace_margin_m),
            (f.macro_gain_per_s, b.macro_gain_per_s),
            (f.macro_correction_limit_m, b.macro_correction_limit_m),
            (f.tracker_timeout_s, b.tracker_timeout_s),
            (f.supervisor.epsilon, b.supervisor.epsilon),
            (f.supervisor.max_correction, b.supervisor.max_correction),
            (f.supervisor.integral_limit, b.supervisor.integral_limit),
            (
                f.supervisor.derivative_time_constant,
                b.supervisor.derivative_time_constant,
            ),
            (f.paper_predictor.max_gap_s, b.paper_predictor.max_gap_s),
            (
                f.paper_predictor.length_td.h0(),
                b.paper_predictor.length_td.h0(),
            ),
            (
                f.paper_predictor.rate_td.delta(),
                b.paper_predictor.rate_td.delta(),
            ),
        ] {
            assert!(close(x, y), "{x} vs {y}");
        }
        assert_eq!(f.cable_decimation, b.cable_decimation);
        assert_eq!(f.sag_compensation, b.sag_compensation);
        assert_eq!(f.cables.geometry, b.cables.geometry);
        assert!(close(
            f.cables.cable.axial_stiffness_n,
            b.cables.cable.axial_stiffness_n
        ));
        assert_eq!(f.cables.load, b.cables.load);
        assert_eq!(
            (
                f.supervisor.initial,
                f.supervisor.min,
                f.supervisor.max,
                f.supervisor.gamma
            ),
            (
                b.supervisor.initial,
                b.supervisor.min,
                b.supervisor.max,
                b.supervisor.gamma
            )
        );
        assert_eq!(f.paper_predictor.geometry, b.paper_predictor.geometry);
        assert_eq!(f.kalman_predictor.geometry, b.kalman_predictor.geometry);
        assert!(close(
            f.kalman_predictor.measurement_sigma_m,
            b.kalman_predictor.measurement_sigma_m
        ));
        assert!(close(
            f.kalman_predictor.jerk_density_m2_s5,
            b.kalman_predictor.jerk_density_m2_s5
        ));
        assert_eq!(profile.site(), Site::fast_50m());
    }

    /// Relative closeness for values that went through a unit conversion.
    fn close(x: f64, y: f64) -> bool {
        (x - y).abs() <= 1e-12 * y.abs().max(1e-12)
    }

    fn assert_close(name: &str, x: &[f64], y: &[f64]) {
        assert_eq!(x.len(), y.len(), "{name}");
        for (a, b) in x.iter().zip(y) {
            assert!(close(*a, *b), "{name}: {x:?} vs {y:?}");
        }
    }

    #[test]
    fn the_shipped_profile_is_the_simulators_field_model() {
        let profile = Profile::default_sim();
        let controller = profile.controller_config().unwrap();
        let f = profile.plant_config().unwrap();
        let b = PlantConfig::fifty_metre_model();
        // The plant's models are the controller's, exactly.
        assert_eq!(f.model, controller.cables);
        assert_eq!(f.stewart, controller.stewart);
        // Destructured so that a new field of the plant's configuration fails to compile
        // here until the profile maps it.
        let PlantConfig {
            model,
            calibration,
            cabin,
            stewart,
            platform,
            actuators,
            winches,
            wind,
            tracker,
            dynamics,
            gravity_m_per_s2,
        } = f;
        assert_eq!(model.geometry, b.model.geometry);
        assert_eq!(model.load, b.model.load);
        assert_close(
            "model.cable",
            &[
                model.cable.axial_stiffness_n,
                model.cable.weight_per_length_n_per_m,
            ],
            &[
                b.model.cable.axial_stiffness_n,
                b.model.cable.weight_per_length_n_per_m,
            ],
        );
        assert_eq!(
            CableRobot {
                cable: b.model.cable,
                ..model
            },
            b.model
        );
        assert_eq!(gravity_m_per_s2, b.gravity_m_per_s2);
        assert_close(
            "stewart",
            &[
                stewart.base_radius_m,
                stewart.base_pair_spread_rad,
                stewart.platform_radius_m,
                stewart.platform_pair_spread_rad,
                stewart.home_z_m,
                stewart.stroke_m,
                stewart.workspace_radius_m,
            ],
            &[
                b.stewart.base_radius_m,
                b.stewart.base_pair_spread_rad,
                b.stewart.platform_radius_m,
                b.stewart.platform_pair_spread_rad,
                b.stewart.home_z_m,
                b.stewart.stroke_m,
                b.stewart.workspace_radius_m,
            ],
        );

        let Calibration {
            cable_modulus_ratio,
            cable_weight_ratio,
            drum_radius_ratio,
            cable_zero_offset_m,
            anchor_offset_m,
            attachment_offset_m,
            tower_lead_m,
            stewart_base_offset_m,
            stewart_platform_offset_m,
        } = calibration;
        let bc = &b.calibration;
        assert_eq!(
            (
                cable_modulus_ratio,
                cable_weight_ratio,
                drum_radius_ratio,
                tower_lead_m
            ),
            (
                bc.cable_modulus_ratio,
                bc.cable_weight_ratio,
                bc.drum_radius_ratio,
                bc.tower_lead_m
            )
        );
        assert_close(
            "cable_zero_offset",
            &cable_zero_offset_m,
            &bc.cable_zero_offset_m,
        );
        let flat =
            |v: &[Vector3<f64>; 6]| v.iter().flat_map(|x| x.iter().copied()).collect::<Vec<_>>();
        for (name, x, y) in [
            ("anchor_offset", &anchor_offset_m, &bc.anchor_offset_m),
            (
                "attachment_offset",
                &attachment_offset_m,
                &bc.attachment_offset_m,
            ),
            (
                "stewart_base_offset",
                &stewart_base_offset_m,
                &bc.stewart_base_offset_m,
            ),
            (
                "stewart_platform_offset",
                &stewart_platform_offset_m,
                &bc.stewart_platform_offset_m,
            ),
        ] {
            assert_close(name, &flat(x), &flat(y));
        }

        let CabinBody {
            mass_kg,
            centre_of_mass_m,
            inertia_kg_m2,
        } = cabin;
        assert_eq!(mass_kg, b.cabin.mass_kg);
        assert_close(
            "cabin.centre_of_mass",
            centre_of_mass_m.coords.as_slice(),
            b.cabin.centre_of_mass_m.coords.as_slice(),
        );
        assert_close(
            "cabin.inertia",
            inertia_kg_m2.as_slice(),
            b.cabin.inertia_kg_m2.as_slice(),
        );

        let PlatformBody {
            leg_mass_kg,
            plate_mass_kg,
            plate_centre_of_mass_m,
            plate_inertia_kg_m2,
        } = platform;
        // Each leg's mass is what the plate leaves of the gross mass: arithmetic rounds.
        assert_eq!(plate_mass_kg, b.platform.plate_mass_kg);
        assert_close(
            "platform",
            &[leg_mass_kg, platform.gross_mass_kg()],
            &[b.platform.leg_mass_kg, b.platform.gross_mass_kg()],
        );
        assert_close(
            "platform.plate_centre_of_mass",
            plate_centre_of_mass_m.coords.as_slice(),
            b.platform.plate_centre_of_mass_m.coords.as_slice(),
        );
        assert_close(
            "platform.plate_inertia",
            plate_inertia_kg_m2.as_slice(),
            b.platform.plate_inertia_kg_m2.as_slice(),
        );

        let ActuatorConfig {
            reflected_mass_kg,
            viscous_friction_n_s_per_m,
            coulomb_friction_n,
            stroke_m,
            max_speed_m_per_s,
            counts_per_metre,
            lead_error_m,
            lead_m,
            scaling,
            gains,
        } = actuators;
        let ba = &b.actuators;
        assert_close(
            "actuators",
            &[
                reflected_mass_kg,
                viscous_friction_n_s_per_m,
                coulomb_friction_n,
                stroke_m,
                max_speed_m_per_s,
                counts_per_metre,
                lead_error_m,
                lead_m,
            ],
            &[
                ba.reflected_mass_kg,
                ba.viscous_friction_n_s_per_m,
                ba.coulomb_friction_n,
                ba.stroke_m,
                ba.max_speed_m_per_s,
                ba.counts_per_metre,
                ba.lead_error_m,
                ba.lead_m,
            ],
        );
        let ServoScaling {
            counts_per_metre,
            newtons_per_dac,
            period,
            output_gain,
            integrator_shift,
            integrator_limit,
        } = scaling;
        let bs = &ba.scaling;
        assert!(close(counts_per_metre, bs.counts_per_metre));
        assert_eq!(
            (
                newtons_per_dac,
                period,
                output_gain,
                integrator_shift,
                integrator_limit
            ),
            (
                bs.newtons_per_dac,
                bs.period,
                bs.output_gain,
                bs.integrator_shift,
                bs.integrator_limit
            )
        );
        for (g, h) in gains.iter().zip(&ba.gains) {
            let ServoGains {
                kp,
                ki,
                kd,
                kvff,
                kaff,
            } = *g;
            assert_eq!((kp, ki, kd), (h.kp, h.ki, h.kd));
            assert_close("feed-forward", &[kvff, kaff], &[h.kvff, h.kaff]);
        }

        let WinchConfig {
            model_drum_radius_m,
            gear_ratio,
            encoder_lines_per_rev,
            quadrature,
            max_motor_rpm,
            position_gain_per_s,
            velocity_feed_forward,
            velocity_time_constant_s,
            max_acceleration_m_per_s2,
        } = winches;
        let bw = &b.winches;
        assert_close(
            "winches",
            &[
                model_drum_radius_m,
                gear_ratio,
                encoder_lines_per_rev,
                quadrature,
                max_motor_rpm,
                position_gain_per_s,
                velocity_feed_forward,
                velocity_time_constant_s,
                max_acceleration_m_per_s2,
            ],
            &[
                bw.model_drum_radius_m,
                bw.gear_ratio,
                bw.encoder_lines_per_rev,
                bw.quadrature,
                bw.max_motor_rpm,
                bw.position_gain_per_s,
                bw.velocity_feed_forward,
                bw.velocity_time_constant_s,
                bw.max_acceleration_m_per_s2,
            ],
        );

        let WindConfig {
            mean_speed_m_per_s,
            direction_rad,
            turbulence_intensity,
            length_scale_m,
            gust,
            air_density_kg_per_m3,
            cabin_drag_horizontal,
            cabin_area_horizontal_m2,
            cabin_drag_vertical,
            cabin_area_vertical_m2,
            cable_drag,
            cable_diameter_m,
        } = wind;
        let bw = &b.wind;
        assert_eq!(gust, bw.gust);
        assert_eq!(direction_rad, bw.direction_rad);
        assert_close(
            "wind",
            &[
                mean_speed_m_per_s,
                turbulence_intensity,
                length_scale_m,
                air_density_kg_per_m3,
                cabin_drag_horizontal,
                cabin_area_horizontal_m2,
                cabin_drag_vertical,
                cabin_area_vertical_m2,
                cable_drag,
                cable_diameter_m,
            ],
            &[
                bw.mean_speed_m_per_s,
                bw.turbulence_intensity,
                bw.length_scale_m,
                bw.air_density_kg_per_m3,
                bw.cabin_drag_horizontal,
                bw.cabin_area_horizontal_m2,
                bw.cabin_drag_vertical,
                bw.cabin_area_vertical_m2,
                bw.cable_drag,
                bw.cable_diameter_m,
            ],
        );

        let TrackerConfig {
            rate_hz,
            latency_s,
            station_m,
            lateral_sigma_per_m,
            range_sigma_m,
            angle_sigma_rad,
            dropout_probability,
        } = tracker;
        let bt = &b.tracker;
        assert_eq!(station_m, bt.station_m);
        assert_close(
            "tracker",
            &[
                rate_hz,
                latency_s,
                lateral_sigma_per_m,
                range_sigma_m,
                angle_sigma_rad,
                dropout_probability,
            ],
            &[
                bt.rate_hz,
                bt.latency_s,
                bt.lateral_sigma_per_m,
                bt.range_sigma_m,
                bt.angle_sigma_rad,
                bt.dropout_probability,
            ],
        );

        let DynamicsConfig {
            cable_damping_s,
            max_substep_s,
            catenary,
        } = dynamics;
        assert_close(
            "dynamics",
            &[cable_damping_s, max_substep_s],
            &[b.dynamics.cable_damping_s, b.dynamics.max_substep_s],
        );
        assert_eq!(catenary, b.dynamics.catenary);
        // With the conversions as written the field model comes out bit for bit, so the
        // default runs are those of `PlantConfig::fifty_metre_model`.
        assert_eq!(f, b);
    }

    #[test]
    fn bad_sim_keys_are_named_by_their_path() {
        let mut p = Profile::default_sim();
        let sim = p.sim.as_mut().unwrap();
        sim.calibration.cable_modulus_ratio = 0.0;
        sim.calibration.anchor_offset_mm[2][1] = f64::INFINITY;
        sim.actuators.kd[4] = -1.0;
        sim.winches.velocity_time_constant_ms = f64::NAN;
        sim.wind.turbulence_intensity = 1.5;
        sim.tracker.dropout_probability = 1.0;
        sim.platform.plate_mass_kg = 40.0; // more than the whole 37.3 kg platform
        let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
        for key in [
            "sim.calibration.cable_modulus_ratio",
            "sim.calibration.anchor_offset_mm[2][1]",
            "sim.actuators.kd[4]",
            "sim.winches.velocity_time_constant_ms",
            "sim.wind.turbulence_intensity",
            "sim.tracker.dropout_probability",
            "sim.platform.plate_mass_kg",
        ] {
            assert!(
                paths.iter().any(|x| x == key),
                "{key} missing from {paths:?}"
            );
        }
        assert_eq!(paths.len(), 7, "{paths:?}");

        // A cabin centre of mass the shell-on-floor body cannot have.
        let mut p = Profile::default_sim();
        p.sim.as_mut().unwrap().cabin.shell_radius_m = 0.09;
        let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
        assert_eq!(paths, ["cabin.centre_of_mass_height_m"]);
    }

    #[test]
    fn a_sim_driver_needs_the_sim_section() {
        let text = DEFAULT_PROFILE_TOML;
        let cut = text.find("[sim.calibration]").unwrap();
        let mut p = Profile::parse(&text[..cut]).unwrap();
        assert_eq!(p.sim, None);
        let problems = p.problems();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].path, "sim");
        assert!(p.plant_config().is_err());
        // Without a sim driver the section is not needed (the kind is then unknown to
        // this build, which is a problem of its own).
        for d in [
            &mut p.drivers.tracker,
            &mut p.drivers.actuators,
            &mut p.drivers.winches,
        ] {
            d.kind = "network".into();
        }
        assert!(p.problems().iter().all(|x| x.path != "sim"));
        // A misspelt key inside [sim] is refused when parsing, with its name.
        let typo = text.replace(
            "max_substep_ms = 1.0",
            "max_substep_ms = 1.0\nmax_step_ms = 1.0",
        );
        let e = format!("{:#}", Profile::parse(&typo).unwrap_err());
        assert!(e.contains("max_step_ms"), "{e}");
    }

    #[test]
    fn every_problem_is_reported_not_just_the_first() {
        let mut p = Profile::default_sim();
        p.site.latitude_deg = 120.0;
        p.stewart.stroke_m = f64::NAN;
        p.supervisor.initial.kp = 5.0;
        p.limits.max_velocity_mm_s = -1.0;
        let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
        for key in [
            "site.latitude_deg",
            "stewart.stroke_m",
            "supervisor.initial.kp",
            "limits.max_velocity_mm_s",
        ] {
            assert!(
                paths.iter().any(|x| x == key),
                "{key} missing from {paths:?}"
            );
        }
    }
}
