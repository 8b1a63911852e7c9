//! Shared by the recorder tests: realistic telemetry from a short piece of the
//! paper's track on the simulated 50 m model.

use feedtrack_control::telemetry::{COLUMN_COUNT, TelemetrySample};
use feedtrack_profile::Profile;
use feedtrack_sim::{HourAngleObservation, Observation, PredictorKindName, RunSettings, run};

/// `seconds` of the paper's track (declination 30°, from H = −8° at 5 mm/s), every
/// tick at 1 kHz, with the simulator's truth filled in.
pub fn paper_track(seconds: f64) -> Vec<TelemetrySample> {
    let profile = Profile::default_sim();
    let controller = profile.controller_config().unwrap();
    let plant = profile.plant_config().unwrap();
    let settings = RunSettings {
        observation: Observation::HourAngle(HourAngleObservation {
            declination_deg: 30.0,
            hour_angle_start_deg: -8.0,
            hour_angle_end_deg: -7.8,
            feed_speed_mm_s: Some(5.0),
        }),
        wind_m_s: plant.wind.mean_speed_m_per_s,
        seed: 7,
        predictor: PredictorKindName::from_name(&profile.control.predictor).unwrap(),
        supervisor: true,
        settle_s: 1.0,
    };
    let mut samples = Vec::new();
    let wanted = (seconds * 1000.0).round() as usize;
    run(
        profile.site(),
        &controller,
        &plant,
        &settings,
        |s| {
            if samples.len() < wanted {
                samples.push(*s);
            }
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(samples.len(), wanted, "the track is shorter than asked");
    samples
}

/// The same telemetry as hardware would give it: no simulator truth.
pub fn as_hardware(samples: &[TelemetrySample]) -> Vec<TelemetrySample> {
    let unknown = feedtrack_control::telemetry::unknown_pose();
    samples
        .iter()
        .map(|s| TelemetrySample {
            feed_true: unknown,
            cabin_true: unknown,
            ..*s
        })
        .collect()
}

/// Asserts every known value of `got` is within half a step of `want` and every
/// unknown one stays unknown.
pub fn assert_within_steps(want: &[[f64; COLUMN_COUNT]], got: &[[f64; COLUMN_COUNT]]) {
    use feedtrack_control::telemetry::COLUMNS;
    use feedtrack_recorder::schema;
    assert_eq!(want.len(), got.len(), "row count");
    let steps = schema::steps();
    for (i, (a, b)) in want.iter().zip(got).enumerate() {
        for c in 0..COLUMNS.len() {
            if a[c].is_finite() {
                let tol = 0.5 * steps[c] * (1.0 + 1e-9) + a[c].abs() * 4.0 * f64::EPSILON;
                assert!(
                    (a[c] - b[c]).abs() <= tol,
                    "row {i}, {}: {} came back as {} (step {})",
                    COLUMNS[c],
                    a[c],
                    b[c],
                    steps[c]
                );
            } else {
                assert!(
                    b[c].is_nan(),
                    "row {i}, {}: unknown came back as {}",
                    COLUMNS[c],
                    b[c]
                );
            }
        }
    }
}

/// A run with nothing but its label, as the crash tests record them.
pub fn bare_run(label: &str) -> feedtrack_recorder::NewRun {
    feedtrack_recorder::NewRun {
        label: label.into(),
        parameters: serde_json::json!({}),
        profile: "sim-50m".into(),
        gains: serde_json::json!({}),
    }
}
