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
    ActuatorConfig, CabinBody, Calibration, ComputerChainConfig, DynamicsConfig, Gust,
    MAX_CABLE_SEGMENTS, MAX_STAGE_DELAY_S, PlatformBody, StageConfig, TowerConfig, TrackerConfig,
    WinchConfig, WindConfig,
};
use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

mod control;
mod faults;
mod guard;
mod keys;
pub mod machine;
mod network;
mod save;
mod sim;
#[cfg(test)]
mod tests;
pub mod workspace_map;

use keys::{Checker, Keys, section};

pub use keys::Rule;

pub use faults::{FAULT_KINDS, FaultSpec, FaultSpecError, InterlocksSection};
pub use guard::{GainGuardSection, GuardConfig};
pub use network::{
    BusConfig, BusTls, ClockMode, NetworkSection, NetworkTlsSection, check_endpoint, tls_mismatch,
};
pub use save::{GainKeys, SaveError, edit_gains, save_gains};
pub use sim::*;

/// The built-in default profile: the paper's 50 m field model with simulated devices.
pub const DEFAULT_PROFILE_TOML: &str = include_str!("../../profiles/sim-50m.toml");

/// A hardware profile as written in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

section! {
    /// `[site]`
    pub struct SiteSection {
        pub latitude_deg: f64 => Within(-90.0, 90.0),
        /// Positive east. Not used by the hour-angle track; the sky's apparent places
        /// (`feedtrack-sky`) need it with the latitude and height.
        pub longitude_deg: f64 => Within(-180.0, 180.0),
        /// Above the WGS84 ellipsoid. Not used by the hour-angle track.
        pub height_m: f64 => Within(-500.0, 9000.0),
        pub curvature_radius_m: f64 => Positive,
        pub focal_ratio: f64 => Within(0.01, 0.99),
    }
}

section! {
    /// `[stewart]`
    pub struct StewartSection {
        pub base_radius_m: f64 => Positive,
        pub base_pair_spread_deg: f64 => Within(0.1, 119.9),
        pub platform_radius_m: f64 => Positive,
        pub platform_pair_spread_deg: f64 => Within(0.1, 119.9),
        /// One of [`Pairing::ALL`] by name.
        pub pairing: String => Any,
        pub home_z_m: f64 => Within(-10.0, -0.01),
        pub stroke_m: f64 => Positive,
        pub workspace_radius_m: f64 => Positive,
        pub task_tilt_deg: f64 => Within(0.0, 45.0),
        pub leg_diameter_mm: f64 => Positive,
        pub min_clearance_mm: f64 => NonNegative,
        pub universal_joint_limit_deg: f64 => Within(0.1, 90.0),
        pub spherical_joint_limit_deg: f64 => Within(0.1, 90.0),
    }
}

section! {
    /// `[cables]`
    pub struct CablesSection {
        pub tower_radius_m: f64 => Positive,
        pub anchor_height_m: f64 => Finite,
        /// Two rings of `[radius, height]`; each radius is also checked positive.
        pub attachment_rings_m: [[f64; 2]; 2] => Finite,
        pub diameter_mm: f64 => Positive,
        pub linear_density_kg_m: f64 => Positive,
        pub modulus_gpa: f64 => Positive,
        pub sag_compensation: bool => Any,
        /// At most `control.rate_hz`.
        pub command_rate_hz: f64 => Positive,
    }
}

section! {
    /// `[cabin]`
    pub struct CabinSection {
        pub mass_kg: f64 => Positive,
        pub centre_of_mass_height_m: f64 => Finite,
        pub platform_mass_kg: f64 => NonNegative,
        pub shell_radius_m: f64 => Positive,
    }
}

section! {
    /// `[tracker]`
    pub struct TrackerSection {
        pub station_m: [f64; 3] => Finite,
        pub rated_range_m: f64 => Positive,
    }
}

section! {
    /// `[workspace]`
    pub struct WorkspaceSection {
        pub min_tension_n: f64 => Positive,
        /// Above `min_tension_n`.
        pub max_tension_n: f64 => Finite,
        pub cable_clearance_mm: f64 => NonNegative,
        pub shared_attachment_angle_deg: f64 => Within(0.0, 180.0),
        pub shell_angle_deg: f64 => Within(0.0, 89.0),
        pub max_zenith_deg: f64 => Within(0.1, 89.0),
    }
}

section! {
    /// `[control]`
    pub struct ControlSection {
        pub rate_hz: f64 => Within(1.0, 20_000.0),
        /// `paper`, `finite-difference`, `none` or `kalman`.
        pub predictor: String => Any,
        pub extra_horizon_ms: f64 => NonNegative,
        pub tracker_timeout_ms: f64 => Positive,
        pub macro_gain_per_s: f64 => NonNegative,
        pub macro_correction_limit_mm: f64 => NonNegative,
    }
}

section! {
    /// `[predictor]`
    pub struct PredictorSection {
        pub suppositional_base_radius_m: f64 => Positive,
        pub suppositional_base_height_m: f64 => Finite,
        pub suppositional_base_pair_spread_deg: f64 => Within(0.1, 119.9),
        pub suppositional_platform_radius_m: f64 => Positive,
        pub suppositional_platform_pair_spread_deg: f64 => Within(0.1, 119.9),
        pub kalman_measurement_sigma_um: f64 => Positive,
        pub kalman_jerk_density_m2_s5: f64 => Positive,
        pub tracker_rate_hz: f64 => Positive,
        pub length_delta_m_s2: f64 => Positive,
        pub length_filter_factor_samples: f64 => AtLeast(1.0),
        pub rate_delta_m_s3: f64 => Positive,
        pub rate_filter_factor_samples: f64 => AtLeast(1.0),
        pub max_gap_ms: f64 => Positive,
    }
}

section! {
    /// `[supervisor]`
    pub struct SupervisorSection {
        pub enabled: bool => Any,
        pub gamma_per_s: f64 => NonNegative,
        /// One set for every leg, or six (legs 1–6), each within [`min`, `max`].
        pub initial: InitialGains => Any,
        /// At most `max`, gain by gain.
        pub min: GainsSection => Any,
        pub max: GainsSection => Any,
        pub epsilon_mm: f64 => Positive,
        pub time_scale_s: f64 => Positive,
        pub leakage_per_s: f64 => NonNegative,
        pub integral_limit_mm_s: f64 => NonNegative,
        pub derivative_filter_ms: f64 => NonNegative,
        pub max_correction_mm: f64 => NonNegative,
    }
}

section! {
    /// A set of PID gains.
    #[derive(Copy)]
    pub struct GainsSection {
        pub kp: f64 => NonNegative,
        pub ki_per_s: f64 => NonNegative,
        pub kd_s: f64 => NonNegative,
    }
}

/// `supervisor.initial`: one gains table for all six legs, or an array of six.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

/// One table for every leg is checked (and reported) once.
impl Keys for InitialGains {
    fn check_keys(&self, path: &str, rule: Rule, p: &mut Checker) {
        match self {
            InitialGains::All(g) => g.check_keys(path, rule, p),
            InitialGains::PerLeg(g) => g.check_keys(path, rule, p),
        }
    }
}

section! {
    /// `[limits]`
    pub struct LimitsSection {
        pub max_velocity_mm_s: f64 => Positive,
        pub max_acceleration_m_s2: f64 => Positive,
        pub stroke_fault_margin_mm: f64 => NonNegative,
        pub workspace_margin_mm: f64 => NonNegative,
    }
}

/// `[drivers]`: which implementation serves each device role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DriversSection {
    pub tracker: DriverSection,
    pub actuators: DriverSection,
    pub winches: DriverSection,
}

/// One driver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

    /// The folder its relative paths start from: the file's, or the working directory
    /// for a profile parsed from text.
    pub fn folder(&self) -> std::path::PathBuf {
        self.source
            .as_deref()
            .and_then(Path::parent)
            .map_or_else(|| ".".into(), Path::to_path_buf)
    }

    /// The device bus as `[network]` describes it; `endpoint` replaces its endpoint
    /// (the command line's `--bus`, refused if it does not go with `[network.tls]`).
    pub fn bus_config(&self, endpoint: Option<&str>) -> anyhow::Result<BusConfig> {
        let network = self
            .network
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("network: missing: the device bus needs it"))?;
        if let Some(e) = endpoint
            && let Some(problem) = tls_mismatch(e, network.tls.is_some())
        {
            anyhow::bail!("--bus {problem}");
        }
        Ok(network.config(endpoint, &self.folder(), self.control.rate_hz))
    }

    /// Every semantic problem: ranges, signs, non-finite values, unknown names, and
    /// what the control core refuses.
    pub fn problems(&self) -> Vec<Problem> {
        let mut p = Checker::default();
        self.site.check_keys("site", Rule::Any, &mut p);
        let st = &self.stewart;
        let stewart_start = p.problems.len();
        st.check_keys("stewart", Rule::Any, &mut p);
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
        c.check_keys("cables", Rule::Any, &mut p);
        for (i, [radius, _]) in c.attachment_rings_m.iter().enumerate() {
            if radius.is_finite() {
                p.positive(&format!("cables.attachment_rings_m[{i}][0]"), *radius);
            }
        }
        self.cabin.check_keys("cabin", Rule::Any, &mut p);
        self.tracker.check_keys("tracker", Rule::Any, &mut p);
        let ws = &self.workspace;
        ws.check_keys("workspace", Rule::Any, &mut p);
        if ws.max_tension_n.is_finite() && ws.max_tension_n <= ws.min_tension_n {
            p.push(
                "workspace.max_tension_n",
                format!(
                    "must exceed workspace.min_tension_n ({}), is {}",
                    ws.min_tension_n, ws.max_tension_n
                ),
            );
        }
        let ctl = &self.control;
        ctl.check_keys("control", Rule::Any, &mut p);
        if PredictorKind::from_name(&ctl.predictor).is_none() {
            p.push(
                "control.predictor",
                format!(
                    "unknown predictor {:?}; expected paper, finite-difference, none or kalman",
                    ctl.predictor
                ),
            );
        }
        if ctl.rate_hz.is_finite()
            && c.command_rate_hz.is_finite()
            && c.command_rate_hz > ctl.rate_hz
        {
            p.push(
                "cables.command_rate_hz",
                "must not exceed control.rate_hz".into(),
            );
        }
        self.predictor.check_keys("predictor", Rule::Any, &mut p);
        let sup = &self.supervisor;
        sup.check_keys("supervisor", Rule::Any, &mut p);
        gains_within_clamps(
            &sup.initial.per_leg(),
            &sup.min,
            &sup.max,
            |k| sup.initial.path(k),
            &mut p,
        );
        self.interlock_problems(&mut p);
        self.limits.check_keys("limits", Rule::Any, &mut p);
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
                "every role must have the same kind: the simulated roles share one plant, and \
                     a node on the bus can simulate any of them (`feedtrack node`)"
                    .into(),
            );
        }
        match &self.network {
            Some(n) => n.check(self.control.rate_hz, &self.folder(), &mut p),
            None => {
                if kinds.iter().any(|k| *k == "zenoh") {
                    p.push(
                        "network",
                        "missing: a zenoh driver is configured, so the [network] section is \
                     required"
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

/// The rules between the supervisor's gains: each clamp `supervisor.min` at most
/// `supervisor.max`, each leg's initial gains within them. `path(k)` names leg `k`'s
/// gains; one table for every leg (all six named alike) is reported once. A gain with a
/// bad number of its own (reported by its rule) is not compared.
pub(crate) fn gains_within_clamps(
    initial: &[GainsSection; 6],
    min: &GainsSection,
    max: &GainsSection,
    path: impl Fn(usize) -> String,
    p: &mut Checker,
) {
    let keys = |g: &GainsSection| [("kp", g.kp), ("ki_per_s", g.ki_per_s), ("kd_s", g.kd_s)];
    let reported = |p: &Checker, key: &str| p.problems.iter().any(|x| x.path == key);
    let mut ordered = [true; 3];
    for (i, ((key, lo), (_, hi))) in keys(min).into_iter().zip(keys(max)).enumerate() {
        let (lo_key, hi_key) = (
            format!("supervisor.min.{key}"),
            format!("supervisor.max.{key}"),
        );
        ordered[i] = !reported(p, &lo_key) && !reported(p, &hi_key) && lo <= hi;
        if lo > hi {
            p.push(&lo_key, format!("must not exceed {hi_key} ({lo} > {hi})"));
        }
    }
    let mut done = Vec::new();
    for (k, g) in initial.iter().enumerate() {
        let leg = path(k);
        if done.contains(&leg) {
            continue;
        }
        let bounds = keys(min).into_iter().zip(keys(g)).zip(keys(max));
        for (i, (((key, lo), (_, v)), (_, hi))) in bounds.enumerate() {
            let at = format!("{leg}.{key}");
            if ordered[i] && !reported(p, &at) && !(lo..=hi).contains(&v) {
                p.push(
                    &at,
                    format!("must lie within [supervisor.min.{key}, supervisor.max.{key}] = [{lo}, {hi}], is {v}"),
                );
            }
        }
        done.push(leg);
    }
}

impl Profile {
    /// The site the profile describes.
    pub fn site(&self) -> Site {
        Site {
            latitude_rad: self.site.latitude_deg.to_radians(),
            longitude_rad: self.site.longitude_deg.to_radians(),
            height_m: self.site.height_m,
            curvature_radius_m: self.site.curvature_radius_m,
            focal_ratio: self.site.focal_ratio,
        }
    }
}
