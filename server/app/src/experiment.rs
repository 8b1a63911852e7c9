//! `feedtrack experiment paper`: the paper's comparisons on one seeded plant — the full
//! system, the supervisor off, prediction off, and the paper's finite-difference
//! baseline — as a Markdown table and figures in the spirit of the paper's Figs. 12–17.

use std::fmt::Write as _;

use anyhow::Context;
use serde::Serialize;

use crate::args::ExperimentArgs;
use crate::simulate::{Observed, configs, hour_angle_observation, load_profile, run_observation};
use feedtrack_control::predictor::PredictorKind;
use feedtrack_profile::Profile;
use feedtrack_sim::metrics::Metrics;
use feedtrack_sim::report::{ErrorSeries, OutputDir, SPEC_POINTING_DEG, SPEC_POSITION_MM, Timing};
use feedtrack_sim::svg::{PALETTE, Plot, Reference, Series};
use feedtrack_sim::telemetry_file::{Format, TelemetryFile};
use feedtrack_sim::{Observation, Outcome, PredictorKindName, RunSettings, RunSummary};

/// One variant of the experiment.
#[derive(Debug, Clone, Copy)]
struct Variant {
    key: &'static str,
    label: &'static str,
    /// `None`: the profile's predictor.
    predictor: Option<PredictorKindName>,
    supervisor: bool,
}

/// The full system first: every other row is reported against it.
const VARIANTS: [Variant; 5] = [
    Variant {
        key: "full",
        label: "full system (profile's predictor, supervisor on)",
        predictor: None,
        supervisor: true,
    },
    Variant {
        key: "supervisor-off",
        label: "supervisor off",
        predictor: None,
        supervisor: false,
    },
    Variant {
        key: "prediction-off",
        label: "prediction off (latest measurement)",
        predictor: Some(PredictorKindName::None),
        supervisor: true,
    },
    Variant {
        key: "paper",
        label: "the paper's method (TD predictor, supervisor on)",
        predictor: Some(PredictorKindName::Paper),
        supervisor: true,
    },
    Variant {
        key: "finite-difference",
        label: "the paper's baseline predictor (finite differences)",
        predictor: Some(PredictorKindName::FiniteDifference),
        supervisor: true,
    },
];

struct VariantResult {
    variant: Variant,
    settings: RunSettings,
    summary: RunSummary,
    series: ErrorSeries,
    timing: Timing,
}

#[derive(Serialize)]
struct ResultRow<'a> {
    variant: &'a str,
    label: String,
    settings: RunSettings,
    #[serde(flatten)]
    summary: &'a RunSummary,
}

/// `timing.json`: how long the experiment and each variant took on this machine, apart
/// from `results.json` so that the results compare byte for byte.
#[derive(Serialize)]
struct ExperimentTiming<'a> {
    /// Variants run at a time.
    jobs: usize,
    /// Wall-clock time from the start to the results written (the figures follow), s.
    wall_s: f64,
    variants: Vec<VariantTiming<'a>>,
}

#[derive(Serialize)]
struct VariantTiming<'a> {
    variant: &'a str,
    #[serde(flatten)]
    timing: Timing,
}

/// The settings of `variant` under `profile`.
fn settings_of(
    profile: &Profile,
    args: &ExperimentArgs,
    variant: Variant,
) -> anyhow::Result<RunSettings> {
    let predictor = match variant.predictor {
        Some(p) => p,
        None => PredictorKindName::from_name(&profile.control.predictor)
            .ok_or_else(|| anyhow::anyhow!("unknown predictor {:?}", profile.control.predictor))?,
    };
    let (_, plant) = configs(profile)?;
    Ok(RunSettings {
        observation: Observation::HourAngle(hour_angle_observation(&args.track)),
        wind_m_s: args.track.wind_m_s.unwrap_or(plant.wind.mean_speed_m_per_s),
        seed: args.track.seed,
        predictor,
        supervisor: variant.supervisor,
        settle_s: args.track.settle_s,
    })
}

fn run_variant(
    profile: &Profile,
    args: &ExperimentArgs,
    variant: Variant,
    out: &std::sync::Mutex<OutputDir>,
) -> anyhow::Result<VariantResult> {
    let (controller, plant) = configs(profile)?;
    let settings = settings_of(profile, args, variant)?;
    let mut csv = if args.telemetry {
        let path = out
            .lock()
            .expect("no panic while staging")
            .stage(&format!("{}-telemetry.csv", variant.key));
        Some(TelemetryFile::create(Format::Csv, &path)?)
    } else {
        None
    };
    let Observed {
        summary,
        series,
        timing,
    } = run_observation(
        profile,
        (&controller, &plant),
        &settings,
        variant.key,
        csv.as_mut(),
    )
    .with_context(|| format!("variant {}", variant.key))?;
    if let Some(c) = csv {
        c.finish()?;
    }
    Ok(VariantResult {
        variant,
        settings,
        summary,
        series,
        timing,
    })
}

/// Runs the experiment.
pub fn run_paper(args: &ExperimentArgs) -> anyhow::Result<()> {
    let profile = load_profile(&args.track)?;
    // Refuse a bad track before touching the output folder.
    hour_angle_observation(&args.track).track(profile.site())?;
    let started = std::time::Instant::now();
    let out = std::sync::Mutex::new(OutputDir::create(&args.out)?);
    // As many variants at a time as there are cores (or `--jobs`), each thread taking
    // the next variant not yet started; the results keep the variants' order.
    let jobs = args
        .jobs
        .map_or_else(
            || std::thread::available_parallelism().map_or(1, |n| n.get()),
            |j| j as usize,
        )
        .clamp(1, VARIANTS.len());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: Vec<std::sync::Mutex<Option<anyhow::Result<VariantResult>>>> = VARIANTS
        .iter()
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(v) = VARIANTS.get(i) else { break };
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_variant(&profile, args, *v, &out)
                    }))
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("variant {} panicked", v.key)));
                    *done[i].lock().expect("a slot is written once") = Some(result);
                }
            });
        }
    });
    let mut results = Vec::new();
    for slot in done {
        let result = slot
            .into_inner()
            .expect("a slot is written once")
            .expect("every variant ran");
        results.push(result?);
    }
    let mut out = out.into_inner().expect("no panic while staging");
    let table = markdown_table(&profile, args, &results);
    out.write("results.md", table.as_bytes())?;
    let rows: Vec<ResultRow> = results
        .iter()
        .map(|r| ResultRow {
            variant: r.variant.key,
            label: label(r),
            settings: r.settings.clone(),
            summary: &r.summary,
        })
        .collect();
    out.write(
        "results.json",
        serde_json::to_string_pretty(&rows)?.as_bytes(),
    )?;
    let timing = ExperimentTiming {
        jobs,
        wall_s: started.elapsed().as_secs_f64(),
        variants: results
            .iter()
            .map(|r| VariantTiming {
                variant: r.variant.key,
                timing: r.timing,
            })
            .collect(),
    };
    out.write(
        "timing.json",
        serde_json::to_string_pretty(&timing)?.as_bytes(),
    )?;
    for (name, svg) in figures(&results) {
        out.write(name, svg.as_bytes())?;
    }
    out.commit()?;
    print!("{table}");
    println!("\nresults in {}", args.out.display());
    Ok(())
}

fn change(value: f64, reference: f64) -> String {
    if reference > 0.0 && value.is_finite() {
        format!("{:+.1}%", (value / reference - 1.0) * 100.0)
    } else {
        "–".into()
    }
}

fn outcome(o: &Outcome) -> String {
    match o {
        Outcome::Completed => "completed".into(),
        Outcome::Faulted { reason, t_s } => format!("faulted at {t_s:.1} s: {reason}"),
    }
}

/// A variant's label, naming the predictor where the profile chose it.
fn label(r: &VariantResult) -> String {
    match r.variant.predictor {
        Some(_) => r.variant.label.to_string(),
        None => format!(
            "{} ({} predictor, supervisor {})",
            if r.variant.supervisor {
                "full system"
            } else {
                "supervisor off"
            },
            PredictorKind::from(r.settings.predictor).name(),
            if r.variant.supervisor { "on" } else { "off" }
        ),
    }
}

fn markdown_table(profile: &Profile, args: &ExperimentArgs, results: &[VariantResult]) -> String {
    let obs = hour_angle_observation(&args.track);
    let mut s = String::new();
    let speed = match obs.feed_speed_mm_s {
        Some(v) => format!("{v} mm/s"),
        None => "sidereal rate".into(),
    };
    let _ = writeln!(
        s,
        "# feedtrack experiment paper\n\nProfile `{}`; declination {}°, hour angle {}° to {}° at {speed}; wind {} m/s; seed {}; {} s settling.\nErrors are the simulator's truth against the desired pose; \"meas.\" is the feed as the paper measured it (cabin measurement ∘ leg forward kinematics).\n",
        profile.name,
        obs.declination_deg,
        obs.hour_angle_start_deg,
        obs.hour_angle_end_deg,
        results[0].settings.wind_m_s,
        args.track.seed,
        args.track.settle_s
    );
    let _ = writeln!(
        s,
        "| variant | feed RMS [mm] | feed max [mm] | Δ feed RMS | feed meas. RMS [mm] | pointing RMS [deg] | pointing max [deg] | cabin RMS [mm] | cabin max [mm] | cabin pitch max [deg] | prediction RMS [mm] | outcome |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let reference = results[0].summary.metrics.feed_true_pos_err_mm.rms;
    for r in results {
        let m: &Metrics = &r.summary.metrics;
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.3} | {} | {:.3} | {:.4} | {:.4} | {:.1} | {:.1} | {:.3} | {:.4} | {} |",
            label(r),
            m.feed_true_pos_err_mm.rms,
            m.feed_true_pos_err_mm.max,
            change(m.feed_true_pos_err_mm.rms, reference),
            m.feed_meas_pos_err_mm.rms,
            m.feed_true_point_err_deg.rms,
            m.feed_true_point_err_deg.max,
            m.cabin_true_pos_err_mm.rms,
            m.cabin_true_pos_err_mm.max,
            m.cabin_true_point_err_deg.max,
            m.prediction_pos_err_mm.rms,
            outcome(&r.summary.outcome)
        );
    }
    let _ = writeln!(
        s,
        "\nSpecification: feed RMS position error < {SPEC_POSITION_MM} mm, pointing error < {SPEC_POINTING_DEG}°. The paper reports cabin Z error > 20 mm, feed Z error ≤ 2.5 mm, cabin pitch error up to 0.8°, feed 0.06°, and feed error up to 4.5 mm without the supervisor, whose RMS it lowers by 35.7%."
    );
    s
}

fn figures(results: &[VariantResult]) -> Vec<(&'static str, String)> {
    let full = &results[0].series;
    let curve = |name: &str, k: usize, e: &ErrorSeries, v: &[f64]| Series {
        name: name.into(),
        color: PALETTE[k],
        points: e.points(v),
    };
    let axis = |title: &str, i: usize| Plot {
        title: title.into(),
        x_label: "track time [s]".into(),
        y_label: "error [mm]".into(),
        series: vec![
            curve("cabin", 1, full, &full.cabin_xyz_mm[i]),
            curve("feed", 0, full, &full.feed_xyz_mm[i]),
        ],
        references: vec![],
    };
    let pitch = Plot {
        title: "Pointing error of cabin and feed (cf. paper Fig. 15)".into(),
        x_label: "track time [s]".into(),
        y_label: "error [deg]".into(),
        series: vec![
            curve("cabin", 1, full, &full.cabin_point_deg),
            curve("feed", 0, full, &full.feed_point_deg),
        ],
        references: vec![Reference {
            label: "spec 0.0667°".into(),
            y: SPEC_POINTING_DEG,
        }],
    };
    let supervision = Plot {
        title: "Feed position error with and without supervision (cf. paper Figs. 16–17)".into(),
        x_label: "track time [s]".into(),
        y_label: "error [mm]".into(),
        series: results
            .iter()
            .take(2)
            .enumerate()
            .map(|(k, r)| curve(r.variant.key, k, &r.series, &r.series.feed_mm))
            .collect(),
        references: vec![Reference {
            label: "spec 4 mm".into(),
            y: SPEC_POSITION_MM,
        }],
    };
    let prediction = Plot {
        title: "Feed position error by cabin predictor".into(),
        x_label: "track time [s]".into(),
        y_label: "error [mm]".into(),
        series: results
            .iter()
            .enumerate()
            .filter(|(_, r)| r.variant.supervisor)
            .map(|(k, r)| curve(r.variant.key, k, &r.series, &r.series.feed_mm))
            .collect(),
        references: vec![Reference {
            label: "spec 4 mm".into(),
            y: SPEC_POSITION_MM,
        }],
    };
    vec![
        (
            "fig12_error_x.svg",
            axis("Position error in X, cabin and feed (cf. paper Fig. 12)", 0).to_svg(),
        ),
        (
            "fig13_error_y.svg",
            axis("Position error in Y, cabin and feed (cf. paper Fig. 13)", 1).to_svg(),
        ),
        (
            "fig14_error_z.svg",
            axis("Position error in Z, cabin and feed (cf. paper Fig. 14)", 2).to_svg(),
        ),
        ("fig15_pointing.svg", pitch.to_svg()),
        ("fig16_17_supervision.svg", supervision.to_svg()),
        ("prediction.svg", prediction.to_svg()),
    ]
}
