//! `feedtrack experiment stability`: the cabin's modes along a track, with the loop open
//! and closed, measured on the simulated machine of a profile (`feedtrack_sim::stability`),
//! written as `stability.md`, `stability.json`, `stability.svg` and `timing.json`.

use std::fmt::Write;

use anyhow::{Context, bail};
use feedtrack_profile::Profile;
use feedtrack_sim::modal::Mode;
use feedtrack_sim::report::OutputDir;
use feedtrack_sim::stability::{Probe, TrackPoint, along_track, least_damped};
use feedtrack_sim::svg::{PALETTE, Plot, Reference, Series};
use feedtrack_sim::{Batch, Observation, RunSettings};
use serde::Serialize;

use crate::args::StabilityArgs;
use crate::simulate::{configs, hour_angle_observation, load_profile, progress_bar, run_settings};

/// Modes below this share of the largest are left out of the table and the least
/// damped: the realisation's fit of what is not a mode of the loop.
pub const MIN_SHARE: f64 = 0.05;

/// `stability.json`.
#[derive(Serialize)]
struct StabilityReport<'a> {
    profile: &'a str,
    parameters: &'a RunSettings,
    probe: Probe,
    /// Modes below this share are left out of `least_damped`.
    min_share: f64,
    points: Vec<PointReport<'a>>,
}

#[derive(Serialize)]
struct PointReport<'a> {
    #[serde(flatten)]
    point: &'a TrackPoint,
    least_damped_open_loop: Option<Mode>,
    least_damped_closed_loop: Option<Mode>,
}

/// `timing.json`: how long the survey took on this machine.
#[derive(Serialize)]
struct SurveyTiming {
    /// Wall-clock time from the start to the last point's modes, s.
    wall_s: f64,
}

/// Runs the command.
pub fn run(args: &StabilityArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    if !(1..=200).contains(&args.points) {
        bail!("--points must be 1 to 200, got {}", args.points);
    }
    let profile = load_profile(&args.track)?;
    let (controller, plant) = configs(&profile)?;
    let settings = run_settings(
        &profile,
        &plant,
        &args.track,
        Observation::HourAngle(hour_angle_observation(&args.track)),
        (args.predictor, args.supervisor),
    )?;
    let track = settings.observation.track(profile.site())?;
    let (start_deg, end_deg) = (
        track.hour_angle_start_rad().to_degrees(),
        track.hour_angle_end_rad().to_degrees(),
    );
    if end_deg <= start_deg {
        bail!(
            "the stability survey follows a rising hour angle: the track's end must be west of its start"
        );
    }
    let probe = Probe {
        window_s: args.window_s,
        ..Probe::default()
    };
    // The points: evenly over the track, the last one window and margin before its end
    // so every response fits on the track.
    let span_deg = end_deg - start_deg;
    let rate_deg_s = span_deg / track.duration_s();
    let last_deg = end_deg - (probe.window_s + 1.0) * rate_deg_s;
    if last_deg <= start_deg {
        bail!(
            "the track ({:.0} s) is too short for a {} s response window",
            track.duration_s(),
            probe.window_s
        );
    }
    let at_deg: Vec<f64> = (0..args.points)
        .map(|i| match args.points {
            1 => start_deg,
            n => start_deg + (last_deg - start_deg) * i as f64 / (n - 1) as f64,
        })
        .collect();
    let batch = Batch::new(profile.site(), &controller, &plant, &settings)?;
    let mut out = OutputDir::create(&args.out)?;
    let bar = progress_bar("stability");
    let points = along_track(batch, &at_deg, &probe, |n| {
        bar.set_position((n * 1000 / at_deg.len()) as u64)
    })
    .context("the stability survey")?;
    bar.finish_and_clear();
    let timing = SurveyTiming {
        wall_s: started.elapsed().as_secs_f64(),
    };
    let report = StabilityReport {
        profile: &profile.name,
        parameters: &settings,
        probe,
        min_share: MIN_SHARE,
        points: points
            .iter()
            .map(|p| PointReport {
                point: p,
                least_damped_open_loop: least_damped(&p.open_loop, MIN_SHARE),
                least_damped_closed_loop: least_damped(&p.closed_loop, MIN_SHARE),
            })
            .collect(),
    };
    let table = markdown(&profile, &report);
    out.write("stability.md", table.as_bytes())?;
    out.write(
        "stability.json",
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    out.write("stability.svg", figure(&report).to_svg().as_bytes())?;
    out.write(
        "timing.json",
        serde_json::to_string_pretty(&timing)?.as_bytes(),
    )?;
    out.commit()?;
    print!("{table}");
    println!("\nresults in {}", args.out.display());
    Ok(())
}

/// `f Hz (ζ %)` of a mode.
fn mode_text(m: &Mode) -> String {
    format!(
        "{:.2} Hz ({:+.1} %)",
        m.frequency_hz,
        m.damping_ratio * 100.0
    )
}

fn markdown(profile: &Profile, report: &StabilityReport) -> String {
    let mut t = String::new();
    let probe = &report.probe;
    let _ = writeln!(
        t,
        "# The cabin's modes along the track, profile {}\n\n\
         Identified from the cabin's responses to kicks of {} mm and {} mrad, {} s each \
         sampled every {} ms, by a {}-state realisation; modes with at least {:.0} % of \
         the largest one's share. Damping in % of critical; negative: the mode grows.\n",
        profile.name,
        probe.translation_m * 1e3,
        probe.rotation_rad * 1e3,
        probe.window_s,
        probe.sample_s * 1e3,
        probe.order,
        MIN_SHARE * 100.0
    );
    let _ = writeln!(
        t,
        "| hour angle | least damped, loop open | least damped, loop closed | modes, loop closed |"
    );
    let _ = writeln!(t, "| --- | --- | --- | --- |");
    for p in &report.points {
        let closed: Vec<String> = p
            .point
            .closed_loop
            .iter()
            .filter(|m| m.share >= MIN_SHARE)
            .map(mode_text)
            .collect();
        let _ = writeln!(
            t,
            "| {:+.2}° | {} | {} | {} |",
            p.point.hour_angle_deg,
            p.least_damped_open_loop
                .as_ref()
                .map_or("—".into(), mode_text),
            p.least_damped_closed_loop
                .as_ref()
                .map_or("—".into(), mode_text),
            closed.join(", ")
        );
    }
    t
}

fn figure(report: &StabilityReport) -> Plot {
    let curve = |name: &str, color: usize, pick: fn(&PointReport) -> Option<Mode>| Series {
        name: name.into(),
        color: PALETTE[color],
        points: report
            .points
            .iter()
            .map(|p| {
                (
                    p.point.hour_angle_deg,
                    pick(p).map_or(f64::NAN, |m| m.damping_ratio * 100.0),
                )
            })
            .collect(),
    };
    Plot {
        title: "Damping of the least damped mode along the track".into(),
        x_label: "hour angle [deg]".into(),
        y_label: "damping [% of critical]".into(),
        series: vec![
            curve("loop open", 1, |p| p.least_damped_open_loop),
            curve("loop closed", 0, |p| p.least_damped_closed_loop),
        ],
        references: vec![Reference {
            label: "unstable below".into(),
            y: 0.0,
        }],
    }
}
