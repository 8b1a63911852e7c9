//! Hardware profiles: one TOML file holds the site, the geometry, the limits, the
//! control rates and gains, and one driver per device role. Units are in the key names
//! (`_deg`, `_m`, `_ms`, …); inside the program everything is SI.
//!
//! Parsing is strict (unknown keys are errors, every key is required) and validation
//! reports every problem it finds with its key path, so `feedtrack profile check`
//! can list them all at once.
//!
//! The invariant of this crate: a profile that validates maps onto configurations the
//! control and plant crates accept, and one that does not changes nothing (every load
//! and every save validates first). It links no async runtime, database, HTTP or bus;
//! [`machine`] and [`workspace_map`] describe the machine a profile defines.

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
use feedtrack_control::hexapod::Pairing;
use feedtrack_control::limits::LimitsConfig;
use feedtrack_control::predictor::{KalmanPredictorConfig, PaperPredictorConfig, PredictorKind};
use feedtrack_control::stewart::{Stewart, StewartConfig};
use feedtrack_control::td::TdParams;
use feedtrack_control::workspace::WorkspaceLimits;
use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::{
    ActuatorConfig, CabinBody, Calibration, DynamicsConfig, Gust, PlatformBody, TrackerConfig,
    WinchConfig, WindConfig,
};
use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

mod control;
mod faults;
mod guard;
pub mod machine;
mod network;
mod save;
mod sim;
#[cfg(test)]
mod tests;
pub mod workspace_map;

pub use faults::{FAULT_KINDS, FaultSpec, FaultSpecError, InterlocksSection};
pub use guard::{GainGuardSection, GuardConfig};
pub use network::{BusConfig, ClockMode, NetworkSection, check_endpoint};
pub use save::{GainKeys, SaveError, edit_gains, save_gains};
pub use sim::*;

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
    /// Masses the cables carry, and the cabin's shell.
    pub cabin: CabinSection,
    /// The laser tracker as an instrument: where it stands and how far it measures.
    pub tracker: TrackerSection,
    /// What a planned pose must leave in hand (the track preflight, the workspace map).
    pub workspace: WorkspaceSection,
    /// Control rates, predictor and macro feedback.
    pub control: ControlSection,
    /// The paper's predictor's differentiators.
    pub predictor: PredictorSection,
    /// The AIPID supervisor.
    pub supervisor: SupervisorSection,
    /// Actuator limits.
    pub limits: LimitsSection,
    /// How live gain changes are watched (optional; defaults without it).
    #[serde(default)]
    pub gain_guard: GainGuardSection,
    /// One driver per device role.
    pub drivers: DriversSection,
    /// Following-error, leg-speed and cable-tension levels; absent: the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interlocks: Option<InterlocksSection>,
    /// The device bus; required when any driver is `zenoh`, and by `feedtrack node`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkSection>,
    /// The simulated plant; required when any driver is `sim`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sim: Option<SimSection>,
    /// The file it was loaded from (`None`: parsed from text, e.g. the built-in one).
    /// Not a key of the file.
    #[serde(skip)]
    pub source: Option<std::path::PathBuf>,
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
    pub pairing: String,
    pub home_z_m: f64,
    pub stroke_m: f64,
    pub workspace_radius_m: f64,
    pub task_tilt_deg: f64,
    pub leg_diameter_mm: f64,
    pub min_clearance_mm: f64,
    pub universal_joint_limit_deg: f64,
    pub spherical_joint_limit_deg: f64,
}

/// `[cables]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CablesSection {
    pub tower_radius_m: f64,
    pub anchor_height_m: f64,
    pub attachment_rings_m: [[f64; 2]; 2],
    pub diameter_mm: f64,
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
    pub shell_radius_m: f64,
}

/// `[tracker]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackerSection {
    pub station_m: [f64; 3],
    pub rated_range_m: f64,
}

/// `[workspace]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSection {
    pub min_tension_n: f64,
    pub max_tension_n: f64,
    pub cable_clearance_mm: f64,
    pub shared_attachment_angle_deg: f64,
    pub shell_angle_deg: f64,
    pub max_zenith_deg: f64,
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
    /// One set for every leg, or six (legs 1–6).
    pub initial: InitialGains,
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

/// `supervisor.initial`: one gains table for all six legs, or an array of six.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "one gains table { kp, ki_per_s, kd_s } for every leg, or an array of six"
)]
pub enum InitialGains {
    /// The same gains for every leg.
    All(GainsSection),
    /// Legs 1–6.
    PerLeg([GainsSection; 6]),
}

impl InitialGains {
    /// The gains of legs 1–6.
    pub fn per_leg(&self) -> [GainsSection; 6] {
        match *self {
            InitialGains::All(g) => [g; 6],
            InitialGains::PerLeg(g) => g,
        }
    }

    /// The key path of leg `k`'s (0-based) gains in the file.
    fn path(&self, k: usize) -> String {
        match self {
            InitialGains::All(_) => "supervisor.initial".into(),
            InitialGains::PerLeg(_) => format!("supervisor.initial[{k}]"),
        }
    }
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
    /// `sim`: the built-in simulator; `zenoh`: a device node on the bus of
    /// `[network]`.
    pub kind: String,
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
pub const DRIVER_KINDS: [&str; 2] = ["sim", "zenoh"];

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
        let mut profile =
            Self::parse(&text).with_context(|| format!("profile {}", path.display()))?;
        profile.source = Some(path.to_path_buf());
        Ok(profile)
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
        let stewart_start = p.problems.len();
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
        let pairing = Pairing::from_name(&st.pairing);
        if pairing.is_none() {
            let names: Vec<&str> = Pairing::ALL.iter().map(|p| p.name()).collect();
            p.push(
                "stewart.pairing",
                format!(
                    "unknown pairing {:?}; expected one of {}",
                    st.pairing,
                    names.join(", ")
                ),
            );
        }
        p.range("stewart.home_z_m", st.home_z_m, -10.0, -0.01);
        p.positive("stewart.stroke_m", st.stroke_m);
        p.positive("stewart.workspace_radius_m", st.workspace_radius_m);
        p.range("stewart.task_tilt_deg", st.task_tilt_deg, 0.0, 45.0);
        p.positive("stewart.leg_diameter_mm", st.leg_diameter_mm);
        p.non_negative("stewart.min_clearance_mm", st.min_clearance_mm);
        p.range(
            "stewart.universal_joint_limit_deg",
            st.universal_joint_limit_deg,
            0.1,
            90.0,
        );
        p.range(
            "stewart.spherical_joint_limit_deg",
            st.spherical_joint_limit_deg,
            0.1,
            90.0,
        );
        // A layout whose legs collide, or whose joints bind, somewhere in its own task
        // space cannot be built: refused with the first pose that fails.
        if p.problems.len() == stewart_start
            && let Some(config) = self.stewart_config()
            && let Err(e) = Stewart::new(&config).check_task_space()
        {
            p.push(
                "stewart.pairing",
                format!(
                    "this layout cannot be built for its task space ({:.0} mm, {} deg of tilt): {e}",
                    st.workspace_radius_m * 1e3,
                    st.task_tilt_deg
                ),
            );
        }
        let c = &self.cables;
        p.positive("cables.tower_radius_m", c.tower_radius_m);
        p.finite("cables.anchor_height_m", c.anchor_height_m);
        for (i, [radius, height]) in c.attachment_rings_m.iter().enumerate() {
            p.positive(&format!("cables.attachment_rings_m[{i}][0]"), *radius);
            p.finite(&format!("cables.attachment_rings_m[{i}][1]"), *height);
        }
        p.positive("cables.diameter_mm", c.diameter_mm);
        p.positive("cables.linear_density_kg_m", c.linear_density_kg_m);
        p.positive("cables.modulus_gpa", c.modulus_gpa);
        p.positive("cables.command_rate_hz", c.command_rate_hz);
        let cab = &self.cabin;
        p.positive("cabin.mass_kg", cab.mass_kg);
        p.finite("cabin.centre_of_mass_height_m", cab.centre_of_mass_height_m);
        p.non_negative("cabin.platform_mass_kg", cab.platform_mass_kg);
        p.positive("cabin.shell_radius_m", cab.shell_radius_m);
        let tr = &self.tracker;
        for (i, x) in tr.station_m.iter().enumerate() {
            p.finite(&format!("tracker.station_m[{i}]"), *x);
        }
        p.positive("tracker.rated_range_m", tr.rated_range_m);
        let ws = &self.workspace;
        p.positive("workspace.min_tension_n", ws.min_tension_n);
        if p.finite("workspace.max_tension_n", ws.max_tension_n)
            && ws.max_tension_n <= ws.min_tension_n
        {
            p.push(
                "workspace.max_tension_n",
                format!(
                    "must exceed workspace.min_tension_n ({}), is {}",
                    ws.min_tension_n, ws.max_tension_n
                ),
            );
        }
        p.non_negative("workspace.cable_clearance_mm", ws.cable_clearance_mm);
        p.range(
            "workspace.shared_attachment_angle_deg",
            ws.shared_attachment_angle_deg,
            0.0,
            180.0,
        );
        p.range("workspace.shell_angle_deg", ws.shell_angle_deg, 0.0, 89.0);
        p.range("workspace.max_zenith_deg", ws.max_zenith_deg, 0.1, 89.0);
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
        let initial = sup.initial.per_leg();
        let mut sets: Vec<(String, GainsSection)> = vec![
            ("supervisor.min".into(), sup.min),
            ("supervisor.max".into(), sup.max),
        ];
        // One table for every leg is reported once.
        let legs = if matches!(sup.initial, InitialGains::All(_)) {
            1
        } else {
            6
        };
        for (k, g) in initial.iter().enumerate().take(legs) {
            sets.push((sup.initial.path(k), *g));
        }
        for (path, g) in &sets {
            p.finite(&format!("{path}.kp"), g.kp);
            p.finite(&format!("{path}.ki_per_s"), g.ki_per_s);
            p.finite(&format!("{path}.kd_s"), g.kd_s);
        }
        for (k, init) in initial.iter().enumerate().take(legs) {
            for (key, lo, init, hi) in [
                ("kp", sup.min.kp, init.kp, sup.max.kp),
                (
                    "ki_per_s",
                    sup.min.ki_per_s,
                    init.ki_per_s,
                    sup.max.ki_per_s,
                ),
                ("kd_s", sup.min.kd_s, init.kd_s, sup.max.kd_s),
            ] {
                if !(lo <= init && init <= hi) {
                    p.push(
                        &format!("{}.{key}", sup.initial.path(k)),
                        format!("must lie within [supervisor.min.{key}, supervisor.max.{key}] = [{lo}, {hi}], is {init}"),
                    );
                }
            }
        }
        p.positive("supervisor.epsilon_mm", sup.epsilon_mm);
        p.positive("supervisor.time_scale_s", sup.time_scale_s);
        p.non_negative("supervisor.leakage_per_s", sup.leakage_per_s);
        p.non_negative("supervisor.integral_limit_mm_s", sup.integral_limit_mm_s);
        p.non_negative("supervisor.derivative_filter_ms", sup.derivative_filter_ms);
        p.non_negative("supervisor.max_correction_mm", sup.max_correction_mm);
        self.interlock_problems(&mut p);
        let lim = &self.limits;
        p.positive("limits.max_velocity_mm_s", lim.max_velocity_mm_s);
        p.positive("limits.max_acceleration_m_s2", lim.max_acceleration_m_s2);
        p.non_negative("limits.stroke_fault_margin_mm", lim.stroke_fault_margin_mm);
        p.non_negative("limits.workspace_margin_mm", lim.workspace_margin_mm);
        self.gain_guard.check(&mut p, self.control.rate_hz);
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
        let kinds = [
            &self.drivers.tracker.kind,
            &self.drivers.actuators.kind,
            &self.drivers.winches.kind,
        ];
        if kinds.iter().all(|k| DRIVER_KINDS.contains(&k.as_str()))
            && kinds.iter().any(|k| *k != kinds[0])
        {
            p.push(
                "drivers",
                "every role must have the same kind: the simulated roles share one plant, and                  a node on the bus can simulate any of them (`feedtrack node`)"
                    .into(),
            );
        }
        match &self.network {
            Some(n) => n.check(self.control.rate_hz, &mut p),
            None => {
                if kinds.iter().any(|k| *k == "zenoh") {
                    p.push(
                        "network",
                        "missing: a zenoh driver is configured, so the [network] section is                          required"
                            .into(),
                    );
                }
            }
        }
        match &self.sim {
            Some(sim) => {
                self.sim_problems(sim, &mut p);
                self.sim_fault_problems(sim, &mut p);
            }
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
}

impl Profile {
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
