//! Batch simulation: the controller against the simulated plant, as fast as the CPU
//! allows, with the same tick the real-time loop runs.
//!
//! The invariant of this crate: a run is a pure function of its profile, settings and
//! seed (the same `report.json` to the byte; the wall-clock time is apart, in
//! `timing.json`), and its files appear only when it ends ([`report::OutputDir`]). A
//! [`Batch`] is the controller and the plant ticking together; [`run`] drives one to the
//! track's end, [`stability`] copies one and measures the loop's modes ([`modal`]). It
//! links no async runtime, database, HTTP or bus; the recorder writes its CSV rows with
//! [`csv`] and its Parquet files with [`parquet`], the service its live metrics with
//! [`metrics`].

pub mod csv;
pub mod metrics;
pub mod modal;
pub mod parquet;
pub mod report;
mod rows_thread;
pub mod stability;
pub mod svg;
pub mod telemetry_file;

use anyhow::{Context, bail};
use feedtrack_control::cable_robot::Wrench;
use feedtrack_control::conditions::Fault;
use feedtrack_control::controller::{
    CabinSample, Controller, ControllerConfig, TickInput, TickOutput,
};
use feedtrack_control::predictor::PredictorKind;
use feedtrack_control::stewart::Stewart;
use feedtrack_control::telemetry::TelemetrySample;
use feedtrack_control::trajectory::{Track, TrackRate};
use feedtrack_control::{Legs, Pose};
use feedtrack_plant::{Plant, PlantConfig};
use feedtrack_sky::{EarthOrientation, IcrsSource, UtcInstant};
use serde::{Deserialize, Serialize};

use feedtrack_control::preflight;
use metrics::{Metrics, MetricsAccumulator, TickPoses};

/// What to observe, in the units of the command line and the API: a declination and an
/// hour-angle range (the paper's experiment), or a source on the real clock in one of
/// the observing modes. Written untagged, so a report of the first kind reads as it
/// always has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Observation {
    /// `hour-angle`: a declination followed over an hour-angle range.
    HourAngle(HourAngleObservation),
    /// `track` or `drift`: a source in the ICRS from a UTC start.
    Source(SourceObservation),
}

/// A declination followed from one hour angle to another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HourAngleObservation {
    /// Source declination, deg.
    pub declination_deg: f64,
    /// Hour angle at the start, deg (positive west).
    pub hour_angle_start_deg: f64,
    /// Hour angle at the end, deg.
    pub hour_angle_end_deg: f64,
    /// Feed speed along the focal surface, mm/s; `None` follows the source at the
    /// sidereal rate.
    pub feed_speed_mm_s: Option<f64>,
}

/// An observing mode of a source on the real clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SourceMode {
    /// Follow the source from the start for the duration.
    Track,
    /// Hold the feed where the source is at `drift_utc` and let the sky drift through.
    Drift,
    /// Follow the source and an offset position in turn (`on_off`).
    OnOff,
    /// Map about the source by a raster of rows scanned across it (`otf`).
    Otf,
}

/// Position switching of an `on-off` observation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OnOffObservation {
    /// The off position's offset in right ascension on the sky (Δα·cos δ), arcmin,
    /// positive east.
    #[serde(default)]
    pub offset_ra_arcmin: f64,
    /// The off position's offset in declination, arcmin, positive north.
    #[serde(default)]
    pub offset_dec_arcmin: f64,
    /// Time on the source per cycle, s.
    pub on_s: f64,
    /// Time on the off position per cycle, s.
    pub off_s: f64,
    /// Time of each move between them, s (default 10).
    #[serde(default = "OnOffObservation::default_slew_s")]
    pub slew_s: f64,
    /// Cycles: on, move, off, move back (1–10000).
    pub cycles: u32,
}

impl OnOffObservation {
    fn default_slew_s() -> f64 {
        10.0
    }

    /// What the sky crate takes.
    pub fn spec(&self) -> feedtrack_sky::OnOffSpec {
        feedtrack_sky::OnOffSpec {
            offset_ra_arcmin: self.offset_ra_arcmin,
            offset_dec_arcmin: self.offset_dec_arcmin,
            on_s: self.on_s,
            off_s: self.off_s,
            slew_s: self.slew_s,
            cycles: self.cycles,
        }
    }

    /// How long the whole pattern lasts, s.
    pub fn duration_s(&self) -> f64 {
        f64::from(self.cycles) * (self.on_s + self.off_s + 2.0 * self.slew_s)
    }
}

/// The axis an `otf` map's rows run along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ScanAxisName {
    /// Rows along right ascension, spaced in declination.
    Ra,
    /// Rows along declination, spaced in right ascension.
    Dec,
}

/// On-the-fly mapping of an `otf` observation: rows of `row_length_arcmin` along
/// `scan_axis`, `rows` of them `row_spacing_arcmin` apart, centred on the source, each
/// scanned at `scan_speed_arcmin_s`, back and forth; `turnaround_s` for the run-up from
/// rest, each turnaround and the run-out to rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OtfObservation {
    /// `ra` (rows along right ascension, Δα·cos δ) or `dec`.
    pub scan_axis: ScanAxisName,
    /// Length of each row on the sky, arcmin.
    pub row_length_arcmin: f64,
    /// Rows (1–1000).
    pub rows: u32,
    /// Distance between neighbouring rows on the sky, arcmin (default 0, for one row).
    #[serde(default)]
    pub row_spacing_arcmin: f64,
    /// Speed along a row on the sky, arcmin/s.
    pub scan_speed_arcmin_s: f64,
    /// Time of the run-up, of each turnaround and of the run-out, s (default 10).
    #[serde(default = "OtfObservation::default_turnaround_s")]
    pub turnaround_s: f64,
}

impl OtfObservation {
    fn default_turnaround_s() -> f64 {
        10.0
    }

    /// What the sky crate takes.
    pub fn spec(&self) -> feedtrack_sky::OtfSpec {
        feedtrack_sky::OtfSpec {
            scan_axis: match self.scan_axis {
                ScanAxisName::Ra => feedtrack_control::trajectory::ScanAxis::RightAscension,
                ScanAxisName::Dec => feedtrack_control::trajectory::ScanAxis::Declination,
            },
            row_length_arcmin: self.row_length_arcmin,
            rows: self.rows,
            row_spacing_arcmin: self.row_spacing_arcmin,
            scan_speed_arcmin_s: self.scan_speed_arcmin_s,
            turnaround_s: self.turnaround_s,
        }
    }

    /// How long the whole map lasts, s, or why it is no map.
    pub fn duration_s(&self) -> anyhow::Result<f64> {
        self.spec()
            .duration_s()
            .map_err(|e| anyhow::anyhow!("unusable otf observation: {e}"))
    }
}

impl SourceMode {
    /// Its API and command-line name.
    pub fn name(self) -> &'static str {
        match self {
            SourceMode::Track => "track",
            SourceMode::Drift => "drift",
            SourceMode::OnOff => "on-off",
            SourceMode::Otf => "otf",
        }
    }
}

/// A source observed from a UTC start: ICRS position at J2000.0, the mode, the times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SourceObservation {
    /// `track`, `drift`, `on-off` or `otf`.
    pub mode: SourceMode,
    /// The catalogue name it was given by, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_name: Option<String>,
    /// ICRS right ascension, deg, in [0, 360).
    pub ra_deg: f64,
    /// ICRS declination, deg, in [−90, 90].
    pub dec_deg: f64,
    /// Proper motion μα* = μα cos δ, mas per Julian year.
    #[serde(default)]
    pub pm_ra_cosdec_mas_per_yr: f64,
    /// Proper motion μδ, mas per Julian year.
    #[serde(default)]
    pub pm_dec_mas_per_yr: f64,
    /// Track time 0, ISO 8601 UTC with `Z`.
    pub start_utc: String,
    /// How long, s (`on-off` and `otf`: the pattern's whole length).
    pub duration_s: f64,
    /// `on-off`: the position switching.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_off: Option<OnOffObservation>,
    /// `otf`: the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub otf: Option<OtfObservation>,
    /// `drift`: when the source is where the feed is held, ISO 8601 UTC; default the
    /// middle of the hold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift_utc: Option<String>,
    /// UT1 − UTC, s, in [−1, 1] (IERS Bulletin A; 0: up to 13.5″ of hour angle off).
    #[serde(default)]
    pub ut1_minus_utc_s: f64,
}

impl HourAngleObservation {
    /// The track on `site`, or why there is none.
    pub fn track(&self, site: feedtrack_control::frames::Site) -> anyhow::Result<Track> {
        let rate = match self.feed_speed_mm_s {
            Some(v) => TrackRate::FeedSpeed(v * 1e-3),
            None => TrackRate::Sidereal,
        };
        Track::new(
            site,
            self.declination_deg.to_radians(),
            self.hour_angle_start_deg.to_radians(),
            self.hour_angle_end_deg.to_radians(),
            rate,
        )
        .map_err(|e| anyhow::anyhow!("unusable track: {e}"))
    }
}

/// Parses an ISO 8601 UTC instant, naming the field it came from.
fn utc(field: &str, text: &str) -> anyhow::Result<UtcInstant> {
    UtcInstant::parse_iso(text).map_err(|e| {
        anyhow::anyhow!(
            "{field} {text:?} is not an ISO 8601 UTC instant (YYYY-MM-DDTHH:MM:SSZ): {e}"
        )
    })
}

impl SourceObservation {
    /// Its UTC start.
    pub fn start(&self) -> anyhow::Result<UtcInstant> {
        utc("start_utc", &self.start_utc)
    }

    /// The track on `site` (its longitude and height too), its time 0 at the start.
    pub fn track(&self, site: feedtrack_control::frames::Site) -> anyhow::Result<Track> {
        let source = IcrsSource::from_deg(self.ra_deg, self.dec_deg)
            .and_then(|s| {
                s.with_proper_motion_mas_per_yr(
                    self.pm_ra_cosdec_mas_per_yr,
                    self.pm_dec_mas_per_yr,
                )
            })
            .map_err(|e| anyhow::anyhow!("unusable source: {e}"))?;
        let earth = EarthOrientation::new(self.ut1_minus_utc_s, 0.0, 0.0)
            .map_err(|e| anyhow::anyhow!("unusable Earth orientation: {e}"))?;
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            anyhow::bail!(
                "duration_s must be a positive number of seconds, got {}",
                self.duration_s
            );
        }
        let start = self.start()?;
        if self.mode != SourceMode::Drift && self.drift_utc.is_some() {
            anyhow::bail!("drift_utc is for mode drift only");
        }
        if (self.mode == SourceMode::OnOff) != self.on_off.is_some() {
            anyhow::bail!("on_off is for mode on-off, and mode on-off needs it");
        }
        if (self.mode == SourceMode::Otf) != self.otf.is_some() {
            anyhow::bail!("otf is for mode otf, and mode otf needs it");
        }
        let track = match self.mode {
            SourceMode::Track => {
                feedtrack_sky::source_track(site, &source, &earth, start, self.duration_s)
            }
            SourceMode::OnOff => {
                let on_off = self.on_off.as_ref().expect("checked above");
                if (on_off.duration_s() - self.duration_s).abs() > 1e-9 {
                    anyhow::bail!(
                        "duration_s of on-off is cycles × (on_s + off_s + 2·slew_s) = {} s, not {} s",
                        on_off.duration_s(),
                        self.duration_s
                    );
                }
                feedtrack_sky::on_off_track(site, &source, &earth, start, &on_off.spec())
            }
            SourceMode::Otf => {
                let otf = self.otf.as_ref().expect("checked above");
                let map_s = otf.duration_s()?;
                if (map_s - self.duration_s).abs() > 1e-9 {
                    anyhow::bail!(
                        "duration_s of otf is rows × (row_length_arcmin / scan_speed_arcmin_s + turnaround_s) + turnaround_s = {map_s} s, not {} s",
                        self.duration_s
                    );
                }
                feedtrack_sky::otf_track(site, &source, &earth, start, &otf.spec())
            }
            SourceMode::Drift => {
                let at = match &self.drift_utc {
                    Some(text) => utc("drift_utc", text)?,
                    None => start.plus_s(0.5 * self.duration_s),
                };
                feedtrack_sky::drift_track(site, &source, &earth, start, self.duration_s, at)
            }
        };
        track.map_err(|e| anyhow::anyhow!("unusable {} observation: {e}", self.mode.name()))
    }
}

impl Observation {
    /// The track on `site`, or why there is none.
    pub fn track(&self, site: feedtrack_control::frames::Site) -> anyhow::Result<Track> {
        match self {
            Observation::HourAngle(o) => o.track(site),
            Observation::Source(o) => o.track(site),
        }
    }

    /// The mode's name: `hour-angle`, `track`, `drift`, `on-off` or `otf`.
    pub fn mode_name(&self) -> &'static str {
        match self {
            Observation::HourAngle(_) => "hour-angle",
            Observation::Source(o) => o.mode.name(),
        }
    }
}

/// How a batch run is set up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// The track.
    pub observation: Observation,
    /// Mean wind speed, m/s.
    pub wind_m_s: f64,
    /// Seed of every noise source of the plant.
    pub seed: u64,
    /// Which cabin predictor.
    pub predictor: PredictorKindName,
    /// Whether the AIPID supervisor revises the plan.
    pub supervisor: bool,
    /// Time the loop runs at the track's start before the clock starts, s: the cabin
    /// settles on its cables and the platform takes up the cabin's offset.
    pub settle_s: f64,
}

/// A predictor by its profile/API name, serialisable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PredictorKindName {
    /// The paper's.
    Paper,
    /// The paper's baseline.
    FiniteDifference,
    /// None.
    None,
    /// The Kalman-filter rival.
    Kalman,
}

impl PredictorKindName {
    /// The variant of a profile or API name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match PredictorKind::from_name(name)? {
            PredictorKind::Paper => PredictorKindName::Paper,
            PredictorKind::FiniteDifference => PredictorKindName::FiniteDifference,
            PredictorKind::None => PredictorKindName::None,
            PredictorKind::Kalman => PredictorKindName::Kalman,
        })
    }
}

impl From<PredictorKindName> for PredictorKind {
    fn from(k: PredictorKindName) -> Self {
        match k {
            PredictorKindName::Paper => PredictorKind::Paper,
            PredictorKindName::FiniteDifference => PredictorKind::FiniteDifference,
            PredictorKindName::None => PredictorKind::None,
            PredictorKindName::Kalman => PredictorKind::Kalman,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The whole track was followed.
    Completed,
    /// The controller faulted; the reason and when.
    Faulted {
        /// The fault.
        reason: String,
        /// Track time of the fault, s.
        t_s: f64,
    },
}

/// What a run produced besides its telemetry: a function of the profile, the settings
/// and the seed alone, so two runs of one seed give the same summary to the bit. How
/// long the run took is the machine's, not the run's; its callers time it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// How it ended.
    pub outcome: Outcome,
    /// Control ticks on the track (settling excluded).
    pub ticks: u64,
    /// Ticks that missed their deadline (none in batch mode, which keeps no deadlines).
    pub late_ticks: u64,
    /// Ticks with any alarm raised.
    pub ticks_with_alarms: u64,
    /// Track duration, s.
    pub duration_s: f64,
    /// Error metrics.
    pub metrics: Metrics,
}

/// The run's configuration after the settings were applied to the profile's.
pub fn configure(
    base: &ControllerConfig,
    plant: &PlantConfig,
    settings: &RunSettings,
) -> (ControllerConfig, PlantConfig) {
    let mut controller = *base;
    controller.predictor = settings.predictor.into();
    controller.supervisor.enabled = settings.supervisor;
    let mut plant = *plant;
    plant.wind.mean_speed_m_per_s = settings.wind_m_s;
    (controller, plant)
}

/// The controller and the simulated plant of one observation, ticking together as
/// [`run`] ticks them: plant step, tracker sample, [`Controller::tick`], commands.
/// `Clone`, so a copy taken at any tick runs on exactly as the original would: two
/// copies, one of them disturbed, give the disturbance's response ([`stability`]).
#[derive(Debug, Clone)]
pub struct Batch {
    plant: Plant,
    controller: Controller,
    dt_s: f64,
    settle_ticks: u64,
    track_ticks: u64,
    /// The next tick's number, settling included.
    next_tick: u64,
}

/// What one [`Batch::tick`] did.
#[derive(Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "one tick's output, moved once per tick as the loop moves it; a box would allocate every tick"
)]
pub enum BatchTick {
    /// A tick of the settling before the track (its output is not a result). Its
    /// `fault` may be `NoCabinMeasurement`: before the tracker's first sample arrives
    /// (its latency) the plant holds its start, and that is not the run's fault.
    Settling(TickOutput),
    /// A tick on the track.
    Tracking(TickOutput),
    /// The controller faulted; the commands hold.
    Faulted(Fault),
    /// The track has been followed to its end.
    Done,
}

impl Batch {
    /// The controller and the plant at the start of `settings`' observation under the
    /// profile's `controller_config` and `plant_config`: checked (wind, the plant's
    /// configuration, preflight), the cables commanded with sag compensation for the
    /// track's start, the plant at rest there.
    pub fn new(
        site: feedtrack_control::frames::Site,
        controller_config: &ControllerConfig,
        plant_config: &PlantConfig,
        settings: &RunSettings,
    ) -> anyhow::Result<Self> {
        if !(settings.wind_m_s.is_finite() && settings.wind_m_s >= 0.0) {
            bail!(
                "wind speed must be a non-negative number of m/s, got {}",
                settings.wind_m_s
            );
        }
        let track = settings.observation.track(site)?;
        let (config, mut plant_config) = configure(controller_config, plant_config, settings);
        // The profile's faults are timed on the track's clock, which starts after settling.
        plant_config.faults = plant_config.faults.shifted(settings.settle_s.max(0.0));
        plant_config
            .validate()
            .map_err(|e| anyhow::anyhow!("plant configuration: {e}"))?;
        preflight::check(&track, &config, plant_config.winches.max_speed_m_per_s())
            .context("the track was refused")?;

        let stewart = Stewart::new(&config.stewart);
        let home_legs = stewart.geometry.inverse(&stewart.home);
        let start: Pose = track.nominal_cabin_pose_at(0.0, &stewart.home);
        let cables = config
            .cables
            .sag_compensated(&start, &Wrench::zeros(), None)
            .map_err(|e| anyhow::anyhow!("cable statics at the start: {e}"))?
            .unstretched_m;
        let plant = Plant::new(&plant_config, settings.seed, &cables, &home_legs, &start)
            .map_err(|e| anyhow::anyhow!("plant: {e}"))?;
        let controller = Controller::new(config, track, &home_legs)
            .map_err(|e| anyhow::anyhow!("controller: {e}"))?;
        let dt_s = config.period_s;
        Ok(Batch {
            plant,
            controller,
            dt_s,
            settle_ticks: (settings.settle_s / dt_s).round() as u64,
            track_ticks: (track.duration_s() / dt_s).floor() as u64 + 1,
            next_tick: 0,
        })
    }

    /// Ticks on the track, settling excluded.
    pub fn track_ticks(&self) -> u64 {
        self.track_ticks
    }

    /// The next tick's time on the track's clock, s (negative while settling).
    pub fn t_s(&self) -> f64 {
        // Time from tick counts, not a running sum, so a long run does not drift.
        self.next_tick as f64 * self.dt_s - self.settle_ticks as f64 * self.dt_s
    }

    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        self.dt_s
    }

    /// The simulated plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The simulated plant, to disturb.
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// One tick: the plant steps a period, the controller ticks on what it measures, and
    /// the plant is given the commands.
    pub fn tick(&mut self) -> BatchTick {
        if self.next_tick >= self.settle_ticks + self.track_ticks {
            return BatchTick::Done;
        }
        let t = self.t_s();
        let offset = self.settle_ticks as f64 * self.dt_s;
        let settling = self.next_tick < self.settle_ticks;
        self.next_tick += 1;
        let plant = &mut self.plant;
        plant.step(self.dt_s);
        let cabin = plant.take_tracker_sample().map(|s| CabinSample {
            t_s: s.t_s - offset,
            pose: s.pose,
        });
        let legs: Legs = plant.leg_feedback();
        let out = self.controller.tick(&TickInput {
            t_s: t,
            cabin,
            legs,
            feed_true: plant.feed_true(),
            cabin_true: plant.cabin_true(),
            cable_tensions_n: Some(plant.cable_tensions_n()),
            legs_lag_ticks: 0,
            legs_steps: 1,
        });
        if let Some(fault) = out.fault {
            // The tracker's first sample arrives after its latency: until then the
            // plant holds its start.
            if settling && fault == Fault::NoCabinMeasurement {
                return BatchTick::Settling(out);
            }
            return BatchTick::Faulted(fault);
        }
        plant.command_legs(&out.leg_cmd);
        plant.command_winches(&out.cable_cmd);
        if settling {
            BatchTick::Settling(out)
        } else {
            BatchTick::Tracking(out)
        }
    }
}

/// Runs one observation. `sink` sees every tick on the track (settling excluded) with
/// the true poses filled in; `progress` is told the fraction done now and then.
pub fn run(
    site: feedtrack_control::frames::Site,
    controller_config: &ControllerConfig,
    plant_config: &PlantConfig,
    settings: &RunSettings,
    mut sink: impl FnMut(&TelemetrySample) -> anyhow::Result<()>,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<RunSummary> {
    let mut batch = Batch::new(site, controller_config, plant_config, settings)?;
    let track_ticks = batch.track_ticks();
    let mut metrics = MetricsAccumulator::default();
    let mut previous_prediction: Option<Pose> = None;
    let mut summary = RunSummary {
        outcome: Outcome::Completed,
        ticks: 0,
        late_ticks: 0,
        ticks_with_alarms: 0,
        duration_s: batch.controller().track().duration_s(),
        metrics: Metrics::default(),
    };
    let report_every = (track_ticks / 200).max(1);
    loop {
        let t = batch.t_s();
        let out = match batch.tick() {
            BatchTick::Done => break,
            BatchTick::Faulted(fault) => {
                summary.outcome = Outcome::Faulted {
                    reason: fault.to_string(),
                    t_s: t,
                };
                break;
            }
            BatchTick::Settling(out) => {
                if out.fault.is_none() {
                    previous_prediction = Some(out.telemetry.cabin_pred);
                }
                continue;
            }
            BatchTick::Tracking(out) => out,
        };
        let s = &out.telemetry;
        metrics.add(&TickPoses {
            feed_des: &s.feed_des,
            feed_true: &s.feed_true,
            feed_meas: &s.feed_meas,
            cabin_des: &s.cabin_des,
            cabin_true: &s.cabin_true,
            previous_prediction: previous_prediction.as_ref(),
        });
        previous_prediction = Some(s.cabin_pred);
        summary.ticks += 1;
        if !out.alarms.is_empty() {
            summary.ticks_with_alarms += 1;
        }
        sink(s)?;
        if summary.ticks.is_multiple_of(report_every) {
            progress(summary.ticks as f64 / track_ticks as f64);
        }
    }
    summary.metrics = metrics.metrics();
    progress(1.0);
    Ok(summary)
}
