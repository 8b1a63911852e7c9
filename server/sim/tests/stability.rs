//! The loop's modes measured on the twin (`feedtrack_sim::stability`), checked against
//! what does not share its method: the spectrum of the cabin's free response (the
//! identified frequencies are its peaks), and the full run itself (a mode measured to
//! grow makes the run fault; a loop measured stable completes). Then the loop as it is:
//! stable on quasi-static catenaries, unstable on flexible cables at the same damping
//! and behind a few milliseconds more of measurement delay: the margin a damping design
//! starts from, measured.

use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::frames::Site;
use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::Calibration;
use feedtrack_sim::stability::{Loop, Probe, least_damped, modes_at};
use feedtrack_sim::{
    Batch, BatchTick, HourAngleObservation, Observation, PredictorKindName, RunSettings,
};
use nalgebra::Vector3;

/// The least share a mode must have to count (as `experiment stability` counts).
const MIN_SHARE: f64 = 0.05;

fn settings(wind_m_s: f64) -> RunSettings {
    RunSettings {
        observation: Observation::HourAngle(HourAngleObservation {
            declination_deg: 30.0,
            hour_angle_start_deg: -8.0,
            hour_angle_end_deg: 8.0,
            feed_speed_mm_s: Some(5.0),
        }),
        wind_m_s,
        seed: 1,
        predictor: PredictorKindName::Kalman,
        supervisor: true,
        settle_s: 5.0,
    }
}

/// The paper's track on `plant`, run to its start (the loop settled).
fn at_start(plant: &PlantConfig, wind_m_s: f64) -> Batch {
    let mut b = Batch::new(
        Site::fast_50m(),
        &ControllerConfig::fifty_metre_model(),
        plant,
        &settings(wind_m_s),
    )
    .expect("the paper's track starts");
    while b.t_s() < 0.0 {
        assert!(!matches!(b.tick(), BatchTick::Faulted(_)));
    }
    b
}

/// The least damped mode of the closed loop at the track's start.
fn least_damped_at_start(plant: &PlantConfig) -> (f64, f64) {
    let modes = modes_at(&at_start(plant, 1.2), &Probe::default(), Loop::Closed).unwrap();
    let m = least_damped(&modes, MIN_SHARE).expect("modes");
    (m.frequency_hz, m.damping_ratio)
}

/// Runs the loop on from the track's start for `seconds`: the fault's time, if any.
fn faults_within(plant: &PlantConfig, seconds: f64) -> Option<f64> {
    let mut b = at_start(plant, 1.2);
    while b.t_s() < seconds {
        let t = b.t_s();
        match b.tick() {
            BatchTick::Faulted(_) => return Some(t),
            BatchTick::Done => panic!("the track ends before {seconds} s"),
            BatchTick::Settling(_) | BatchTick::Tracking(_) => {}
        }
    }
    None
}

#[test]
fn the_identified_modes_are_the_peaks_of_the_free_responses_spectrum() {
    // The cabin on its cables with every command held, no calibration error, no wind.
    let mut plant = PlantConfig::fifty_metre_model();
    plant.calibration = Calibration::perfect();
    let b = at_start(&plant, 0.0);
    let modes = modes_at(&b, &Probe::default(), Loop::Open).unwrap();
    // The spectrum of a 30 s free response to one oblique kick, computed here, apart
    // from the identification.
    let (mut base, mut kicked) = (b.clone(), b.clone());
    kicked.plant_mut().displace_cabin(
        &Vector3::new(1e-3, 1e-3, 1e-3),
        &Vector3::new(1e-3, 2e-3, 0.5e-3),
    );
    let mut response = Vec::new();
    let dt = b.period_s();
    for _ in 0..(30.0 / dt) as usize {
        base.plant_mut().step(dt);
        kicked.plant_mut().step(dt);
        let (p, q) = (kicked.plant().cabin_true(), base.plant().cabin_true());
        let t = p.translation.vector - q.translation.vector;
        let r = (p.rotation * q.rotation.inverse()).scaled_axis();
        response.push([t.x, t.y, t.z, r.x, r.y, r.z]);
    }
    let power = |f: f64| -> f64 {
        (0..6)
            .map(|c| {
                let (mut re, mut im) = (0.0, 0.0);
                for (k, y) in response.iter().enumerate().skip(100) {
                    let w = std::f64::consts::TAU * f * k as f64 * dt;
                    re += y[c] * w.cos();
                    im += y[c] * w.sin();
                }
                re * re + im * im
            })
            .sum()
    };
    let spectrum: Vec<(f64, f64)> = (0..3750)
        .map(|i| 0.5 + 0.002 * i as f64)
        .map(|f| (f, power(f)))
        .collect();
    let top = spectrum.iter().map(|s| s.1).fold(0.0, f64::max);
    let peaks: Vec<f64> = spectrum
        .windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 > w[2].1 && w[1].1 > 0.05 * top)
        .map(|w| w[1].0)
        .collect();
    println!("spectrum's peaks {peaks:?} Hz");
    for m in modes.iter().filter(|m| m.share >= MIN_SHARE) {
        println!(
            "identified {:.4} Hz, damping {:+.2} %, share {:.2}",
            m.frequency_hz,
            m.damping_ratio * 100.0,
            m.share
        );
    }
    assert!(peaks.len() >= 3, "{peaks:?}");
    // A spectrum places a damped mode no better than its half-power half-width ζ·f once
    // its neighbours' skirts overlap it; only lightly damped modes make peaks at all.
    let lightly_damped: Vec<_> = modes
        .iter()
        .filter(|m| m.share >= MIN_SHARE && m.damping_ratio < 0.1)
        .collect();
    for f in &peaks {
        let nearest = lightly_damped
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap();
        let half_width = nearest.damping_ratio * nearest.frequency_hz;
        assert!(
            (nearest.frequency_hz - f).abs() < half_width,
            "the spectrum's peak at {f} Hz is outside the nearest lightly damped mode's \
             half-power band: {nearest:?}"
        );
    }
}

#[test]
fn a_mode_measured_to_grow_makes_the_run_fault_and_a_loop_measured_stable_completes() {
    // Measurement delay beyond the tracker's own latency: the margin's edge on the
    // default profile lies between 2 and 5 ms.
    let mut stable = PlantConfig::fifty_metre_model();
    stable.computers.measurement.delay_s = 0.002;
    let mut unstable = stable;
    unstable.computers.measurement.delay_s = 0.005;
    let (f_stable, zeta_stable) = least_damped_at_start(&stable);
    let (f_unstable, zeta_unstable) = least_damped_at_start(&unstable);
    println!(
        "2 ms: least damped {f_stable:.2} Hz at {:+.2} %; 5 ms: {f_unstable:.2} Hz at {:+.2} %",
        zeta_stable * 100.0,
        zeta_unstable * 100.0
    );
    assert!(zeta_stable > 0.02, "2 ms more: {zeta_stable}");
    assert!(zeta_unstable < 0.0, "5 ms more: {zeta_unstable}");
    let (fault_stable, fault_unstable) =
        (faults_within(&stable, 60.0), faults_within(&unstable, 60.0));
    println!("2 ms: fault at {fault_stable:?} s; 5 ms: fault at {fault_unstable:?} s");
    assert_eq!(fault_stable, None, "the stable loop completes 60 s");
    assert!(
        fault_unstable.is_some(),
        "the growing mode faults the run within 60 s"
    );
}

#[test]
fn the_loop_as_it_is_holds_on_catenaries_and_rings_up_on_flexible_cables_at_the_same_damping() {
    let catenaries = PlantConfig::fifty_metre_model();
    let mut chains = catenaries;
    chains.dynamics.cable_segments = 16;
    let mut damped_chains = chains;
    damped_chains.dynamics.cable_damping_s *= 2.0;
    let mut halved = catenaries;
    halved.dynamics.cable_damping_s *= 0.5;
    let cases = [
        ("catenaries, β = 5 ms", &catenaries),
        ("catenaries, β = 2.5 ms", &halved),
        ("chains of 16, β = 5 ms", &chains),
        ("chains of 16, β = 10 ms", &damped_chains),
    ];
    let least: Vec<(f64, f64)> = cases
        .iter()
        .map(|(name, plant)| {
            let (f, zeta) = least_damped_at_start(plant);
            println!("{name}: least damped {f:.2} Hz at {:+.2} %", zeta * 100.0);
            (f, zeta)
        })
        .collect();
    assert!(least[0].1 > 0.02, "catenaries: {:?}", least[0]);
    // Halving the cables' damping takes about half the margin on catenaries (to under
    // three quarters); it stays stable.
    assert!(
        least[1].1 > 0.0 && least[1].1 < 0.75 * least[0].1,
        "{:?}",
        least[1]
    );
    // On chains the same damping leaves a mode near 4.7 Hz growing: the loop rings up
    // until it faults (closed_loop.rs in the plant's tests runs it to the fault).
    assert!(least[2].1 < 0.0, "chains at β = 5 ms: {:?}", least[2]);
    assert!(least[2].0 > 3.0 && least[2].0 < 7.0, "{:?}", least[2]);
    // Twice the damping holds it, with less margin than the catenaries have.
    assert!(
        least[3].1 > 0.0 && least[3].1 < least[0].1,
        "{:?}",
        least[3]
    );
}
