//! `feedtrack simulate`: one observation on the simulated plant, as fast as the CPU
//! allows, into an output folder.

use std::io::IsTerminal;

use anyhow::bail;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_plant::PlantConfig;
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::{FeedSpeed, ModeArg, PredictorArg, ScanAxisArg, SimulateArgs, Switch, TrackArgs};
use feedtrack_profile::Profile;
use feedtrack_sim::report::{ErrorSeries, OutputDir, Report, Timing, plots};
use feedtrack_sim::telemetry_file::{Format, TelemetryFile};
use feedtrack_sim::{
    HourAngleObservation, Observation, OnOffObservation, OtfObservation, Outcome,
    PredictorKindName, RunSettings, RunSummary, ScanAxisName, SourceMode, SourceObservation,
};
use feedtrack_sky::{Catalogue, UtcInstant};

/// A run that ended in a fault: its results are written, and the exit code says so.
#[derive(Debug, thiserror::Error)]
#[error("the run faulted at track time {t_s:.3} s: {reason} (results up to then in {out})")]
pub struct RunFaulted {
    /// The fault.
    pub reason: String,
    /// When, s.
    pub t_s: f64,
    /// The output folder.
    pub out: String,
}

/// Points kept per plot.
const PLOT_POINTS: u64 = 3000;

/// The profile named on the command line, or the built-in one, validated.
pub fn load_profile(args: &TrackArgs) -> anyhow::Result<Profile> {
    let profile = match &args.profile {
        Some(path) => Profile::load(path)?,
        None => Profile::default_sim(),
    };
    let problems = profile.problems();
    if let Some(first) = problems.first() {
        bail!(
            "profile {:?} is invalid ({} problem(s); `feedtrack profile check` lists them): {first}",
            profile.name,
            problems.len()
        );
    }
    Ok(profile)
}

/// The hour-angle observation the options describe.
pub fn hour_angle_observation(args: &TrackArgs) -> HourAngleObservation {
    HourAngleObservation {
        declination_deg: args.declination_deg,
        hour_angle_start_deg: args.hour_angle_start_deg,
        hour_angle_end_deg: args.hour_angle_end_deg,
        feed_speed_mm_s: match args.feed_speed_mm_s {
            FeedSpeed::MmPerS(v) => Some(v),
            FeedSpeed::Sidereal => None,
        },
    }
}

/// The observation `simulate`'s options describe, or which option is missing or out
/// of place.
pub fn observation(args: &SimulateArgs) -> anyhow::Result<Observation> {
    // The options of one source mode only, with their mode.
    let pattern_options = [
        ("--on-s", args.on_s.is_some(), SourceMode::OnOff),
        ("--off-s", args.off_s.is_some(), SourceMode::OnOff),
        ("--cycles", args.cycles.is_some(), SourceMode::OnOff),
        (
            "--offset-ra-arcmin",
            args.offset_ra_arcmin.is_some(),
            SourceMode::OnOff,
        ),
        (
            "--offset-dec-arcmin",
            args.offset_dec_arcmin.is_some(),
            SourceMode::OnOff,
        ),
        ("--scan-axis", args.scan_axis.is_some(), SourceMode::Otf),
        (
            "--row-length-arcmin",
            args.row_length_arcmin.is_some(),
            SourceMode::Otf,
        ),
        ("--rows", args.rows.is_some(), SourceMode::Otf),
        (
            "--row-spacing-arcmin",
            args.row_spacing_arcmin.is_some(),
            SourceMode::Otf,
        ),
        (
            "--scan-speed-arcmin-s",
            args.scan_speed_arcmin_s.is_some(),
            SourceMode::Otf,
        ),
    ];
    let mode = match args.mode {
        ModeArg::HourAngle => {
            let source_options = [
                ("--source", args.source.is_some()),
                ("--ra-deg", args.ra_deg.is_some()),
                ("--dec-deg", args.dec_deg.is_some()),
                ("--start-utc", args.start_utc.is_some()),
                ("--duration-s", args.duration_s.is_some()),
                ("--drift-utc", args.drift_utc.is_some()),
            ];
            let mut given = source_options
                .into_iter()
                .chain(pattern_options.map(|(flag, given, _)| (flag, given)));
            if let Some((flag, _)) = given.find(|(_, given)| *given) {
                bail!("{flag} is for --mode track, drift, on-off or otf, not hour-angle");
            }
            return Ok(Observation::HourAngle(hour_angle_observation(&args.track)));
        }
        ModeArg::Track => SourceMode::Track,
        ModeArg::Drift => SourceMode::Drift,
        ModeArg::OnOff => SourceMode::OnOff,
        ModeArg::Otf => SourceMode::Otf,
    };
    if mode != SourceMode::Drift && args.drift_utc.is_some() {
        bail!("--drift-utc is for --mode drift");
    }
    if let Some((flag, _, of)) = pattern_options
        .iter()
        .find(|(_, given, of)| *given && *of != mode)
    {
        bail!("{flag} is for --mode {}", of.name());
    }
    if matches!(mode, SourceMode::OnOff | SourceMode::Otf) && args.duration_s.is_some() {
        let lasts = if mode == SourceMode::OnOff {
            "its cycles: give --cycles, --on-s and --off-s"
        } else {
            "its map: give --rows, --row-length-arcmin and --scan-speed-arcmin-s"
        };
        bail!("--mode {} lasts {lasts}, not --duration-s", mode.name());
    }
    let need = |flag: &str, v: Option<f64>| {
        v.ok_or_else(|| anyhow::anyhow!("--mode {}: give {flag}", mode.name()))
    };
    let on_off = if mode == SourceMode::OnOff {
        Some(OnOffObservation {
            offset_ra_arcmin: args.offset_ra_arcmin.unwrap_or(0.0),
            offset_dec_arcmin: args.offset_dec_arcmin.unwrap_or(0.0),
            on_s: need("--on-s", args.on_s)?,
            off_s: need("--off-s", args.off_s)?,
            slew_s: args.slew_s,
            cycles: args
                .cycles
                .ok_or_else(|| anyhow::anyhow!("--mode on-off: give --cycles"))?,
        })
    } else {
        None
    };
    let otf = if mode == SourceMode::Otf {
        Some(OtfObservation {
            scan_axis: match args.scan_axis {
                Some(ScanAxisArg::Ra) => ScanAxisName::Ra,
                Some(ScanAxisArg::Dec) => ScanAxisName::Dec,
                None => bail!("--mode otf: give --scan-axis (ra or dec)"),
            },
            row_length_arcmin: need("--row-length-arcmin", args.row_length_arcmin)?,
            rows: args
                .rows
                .ok_or_else(|| anyhow::anyhow!("--mode otf: give --rows"))?,
            row_spacing_arcmin: args.row_spacing_arcmin.unwrap_or(0.0),
            scan_speed_arcmin_s: need("--scan-speed-arcmin-s", args.scan_speed_arcmin_s)?,
            turnaround_s: args.turnaround_s,
        })
    } else {
        None
    };
    let (source_name, ra_deg, dec_deg) = match (&args.source, args.ra_deg, args.dec_deg) {
        (Some(name), None, None) => {
            let entry = Catalogue::builtin().lookup(name)?;
            (
                Some(entry.name.clone()),
                entry.source.ra_deg(),
                entry.source.dec_deg(),
            )
        }
        (None, Some(ra), Some(dec)) => (None, ra, dec),
        _ => bail!(
            "--mode {}: give --source, or --ra-deg and --dec-deg",
            mode.name()
        ),
    };
    let start_utc = match args.start_utc.as_deref() {
        None => bail!(
            "--mode {}: give --start-utc (ISO 8601 UTC, or now)",
            mode.name()
        ),
        Some("now") => UtcInstant::now()?.to_iso(),
        Some(text) => text.to_string(),
    };
    let duration_s = match (&on_off, &otf, args.duration_s) {
        (Some(pattern), _, _) => pattern.duration_s(),
        (_, Some(map), _) => map.duration_s()?,
        (None, None, Some(d)) => d,
        (None, None, None) => bail!("--mode {}: give --duration-s", mode.name()),
    };
    Ok(Observation::Source(SourceObservation {
        mode,
        source_name,
        ra_deg,
        dec_deg,
        pm_ra_cosdec_mas_per_yr: 0.0,
        pm_dec_mas_per_yr: 0.0,
        start_utc,
        duration_s,
        drift_utc: args.drift_utc.clone(),
        on_off,
        otf,
        ut1_minus_utc_s: args.ut1_minus_utc_s,
    }))
}

/// The controller and plant configurations of a profile.
pub fn configs(profile: &Profile) -> anyhow::Result<(ControllerConfig, PlantConfig)> {
    Ok((profile.controller_config()?, profile.plant_config()?))
}

/// A progress bar on a terminal, nothing otherwise.
pub fn progress_bar(label: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed} (eta {eta})")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// One observation's results and how long it took.
pub struct Observed {
    /// The run's summary.
    pub summary: RunSummary,
    /// The plots' series.
    pub series: ErrorSeries,
    /// How long the run took on this machine.
    pub timing: Timing,
}

/// Runs one observation with a progress bar, keeping the plots' series and, if given,
/// writing every tick to `telemetry`.
pub fn run_observation(
    profile: &Profile,
    (controller, plant): (&ControllerConfig, &PlantConfig),
    settings: &RunSettings,
    label: &str,
    mut telemetry: Option<&mut TelemetryFile>,
) -> anyhow::Result<Observed> {
    let started = std::time::Instant::now();
    let track = settings.observation.track(profile.site())?;
    let ticks = (track.duration_s() / controller.period_s) as u64 + 1;
    let mut series = ErrorSeries::new(ticks, PLOT_POINTS);
    let bar = progress_bar(label);
    let summary = feedtrack_sim::run(
        profile.site(),
        controller,
        plant,
        settings,
        |s| {
            series.push(s);
            match telemetry.as_mut() {
                Some(c) => c.push(s.values()),
                None => Ok(()),
            }
        },
        |f| bar.set_position((f * 1000.0) as u64),
    )?;
    bar.finish_and_clear();
    series.finish();
    Ok(Observed {
        timing: Timing::of(summary.duration_s, started.elapsed()),
        summary,
        series,
    })
}

/// A run's settings: `observation` with the track options' wind, seed and settling,
/// and the predictor and supervisor the options choose, else the profile's.
pub fn run_settings(
    profile: &Profile,
    plant: &PlantConfig,
    track: &TrackArgs,
    observation: Observation,
    (predictor, supervisor): (Option<PredictorArg>, Option<Switch>),
) -> anyhow::Result<RunSettings> {
    Ok(RunSettings {
        observation,
        wind_m_s: track.wind_m_s.unwrap_or(plant.wind.mean_speed_m_per_s),
        seed: track.seed,
        predictor: match predictor {
            Some(p) => p.into(),
            None => PredictorKindName::from_name(&profile.control.predictor).ok_or_else(|| {
                anyhow::anyhow!("unknown predictor {:?}", profile.control.predictor)
            })?,
        },
        supervisor: match supervisor {
            Some(s) => s == Switch::On,
            None => profile.supervisor.enabled,
        },
        settle_s: track.settle_s,
    })
}

/// Runs the command.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let profile = load_profile(&args.track)?;
    let (controller, plant) = configs(&profile)?;
    let settings = run_settings(
        &profile,
        &plant,
        &args.track,
        observation(args)?,
        (args.predictor, args.supervisor),
    )?;
    // Refuse a bad track before touching the output folder.
    settings.observation.track(profile.site())?;
    let mut out = OutputDir::create(&args.out)?;
    let format = Format::from(args.format);
    let mut telemetry = TelemetryFile::create(format, &out.stage(format.file_name()))?;
    let Observed {
        summary,
        series,
        timing,
    } = run_observation(
        &profile,
        (&controller, &plant),
        &settings,
        "simulating",
        Some(&mut telemetry),
    )?;
    telemetry.finish()?;
    for (name, svg) in plots(&series) {
        out.write(name, svg.as_bytes())?;
    }
    let report = Report {
        profile: &profile.name,
        parameters: &settings,
        summary: &summary,
    };
    out.write(
        "report.json",
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    out.write(
        "timing.json",
        serde_json::to_string_pretty(&timing)?.as_bytes(),
    )?;
    out.commit()?;
    let m = &summary.metrics;
    if let Outcome::Faulted { reason, t_s } = &summary.outcome {
        return Err(RunFaulted {
            reason: reason.clone(),
            t_s: *t_s,
            out: args.out.display().to_string(),
        }
        .into());
    }
    println!(
        "{:?}: {} ticks in {:.1} s ({:.0}x real time); feed RMS {:.3} mm, max {:.3} mm, pointing RMS {:.4} deg; cabin RMS {:.1} mm; results in {}",
        summary.outcome,
        summary.ticks,
        timing.wall_s,
        timing.speed_vs_real_time,
        m.feed_true_pos_err_mm.rms,
        m.feed_true_pos_err_mm.max,
        m.feed_true_point_err_deg.rms,
        m.cabin_true_pos_err_mm.rms,
        args.out.display()
    );
    Ok(())
}
