//! The field model's compliance and imperfections, each against its analytic reference:
//! tower tops that lean under their cables (`TowerConfig`), play and friction in the
//! Stewart legs and the drives' command grid (`ActuatorConfig`).

mod common;

use feedtrack_control::Legs;
use feedtrack_control::controller::ControllerConfig;
use feedtrack_control::stewart::Stewart;
use feedtrack_plant::config::{TowerConfig, WindConfig};
use feedtrack_plant::{Plant, PlantConfig};
use nalgebra::Vector3;

/// Tower tops of 100 kN/m with a 900 kg modal mass, 2 % of critical.
fn towers() -> TowerConfig {
    TowerConfig {
        top_stiffness_n_per_m: 1e5,
        top_mass_kg: 900.0,
        top_damping_ratio: 0.02,
    }
}

/// The encoder's zero of every leg: the home length, mid-stroke.
fn home_length_m() -> f64 {
    Stewart::new(&ControllerConfig::fifty_metre_model().stewart).home_length_m
}

fn assert_tops_balance_their_pulls(plant: &Plant, k_n_per_m: f64, tolerance_m: f64) {
    let pulls = plant.anchor_pulls_on_towers_n();
    for (j, d) in plant.anchor_displacements_m().iter().enumerate() {
        let expected = Vector3::new(pulls[j].x, pulls[j].y, 0.0) / k_n_per_m;
        println!(
            "tower {}: horizontal pull {:.1} N, top moved {:.4} mm (F/k {:.4} mm)",
            j + 1,
            expected.norm() * k_n_per_m,
            d.norm() * 1e3,
            expected.norm() * 1e3
        );
        assert!(d.norm() > 1e-3, "tower {j} hardly leans: {d}");
        assert_eq!(d.z, 0.0, "a tower top moves horizontally only");
        assert!(
            (d - expected).norm() < tolerance_m,
            "tower {j}: {d} against F/k = {expected}"
        );
    }
}

#[test]
fn a_tower_top_stands_off_by_its_horizontal_pull_over_its_stiffness() {
    // On catenaries the start is solved for it.
    let mut config = PlantConfig::fifty_metre_model();
    config.towers = towers();
    let plant = common::plant(&config, 1);
    assert_tops_balance_their_pulls(&plant, 1e5, 1e-8);
    // The anchors' lean lowers the cabin: the spans are longer than the survey's.
    let rigid = common::plant(&PlantConfig::fifty_metre_model(), 1);
    let dz = plant.cabin_true().translation.z - rigid.cabin_true().translation.z;
    println!("the cabin hangs {:.2} mm lower on the towers", -dz * 1e3);
    assert!(dz < -1e-3, "{dz} m");

    // On chains the start is the catenaries'; the tops ring down to the chains' own
    // pull, which differs from the catenaries' by the discretisation.
    config.dynamics.cable_segments = 16;
    config.wind = WindConfig::calm();
    config.towers.top_damping_ratio = 0.1;
    let mut plant = common::plant(&config, 1);
    for _ in 0..20_000 {
        plant.step(0.001);
    }
    assert_tops_balance_their_pulls(&plant, 1e5, 1e-6);
}

/// The cabin's heave after a 1 mm drop, undamped, 30 s, from its ring-down, Hz.
fn heave_ring_down_hz(config: &PlantConfig) -> f64 {
    let mut plant = common::plant(config, 1);
    plant.displace_cabin(&Vector3::new(0.0, 0.0, -1e-3), &Vector3::zeros());
    let z0 = plant.cabin_true().translation.z;
    let z: Vec<f64> = (0..30_000)
        .map(|_| {
            plant.step(0.001);
            plant.cabin_true().translation.z - z0
        })
        .collect();
    common::strongest_line_hz(&z, 1e-3, 0.5, 8.0)
}

/// The linear mode of `config`'s plant nearest `hz`, Hz.
fn nearest_mode_hz(config: &PlantConfig, hz: f64) -> f64 {
    let modes = common::plant(config, 1).linear_modes_hz();
    println!("modes {modes:.4?} Hz");
    modes
        .iter()
        .copied()
        .min_by(|a, b| (a - hz).abs().total_cmp(&(b - hz).abs()))
        .unwrap()
}

#[test]
fn the_cabins_heave_drops_as_its_cables_and_the_tower_tops_in_series_predict() {
    // Undamped, calm, noiseless.
    let mut config = PlantConfig::ideal();
    config.dynamics.cable_damping_s = 0.0;
    let rigid_rung = heave_ring_down_hz(&config);
    let rigid_mode = nearest_mode_hz(&config, rigid_rung);
    // Tops of 50 kN/m and 5 kg: their own mode (above 16 Hz) far above the heave,
    // heavy enough that their explicit coupling to the cables costs nothing
    // measurable (that error grows as the cable's stiffness · h² / mass).
    let (k, m) = (5e4, 5.0);
    config.towers = TowerConfig {
        top_stiffness_n_per_m: k,
        top_mass_kg: m,
        top_damping_ratio: 0.05,
    };
    let rung = heave_ring_down_hz(&config);
    // `linear_modes_hz` takes the tops as massless springs in series with the cables.
    // A top of mass m driven at ω answers as a massless spring of k − m·ω²: that is
    // the reference's stiffness.
    let mut massless = config;
    massless.towers.top_stiffness_n_per_m = k - m * (std::f64::consts::TAU * rung).powi(2);
    let mode = nearest_mode_hz(&massless, rung);
    println!(
        "heave: rigid {rigid_rung:.4} Hz (linear {rigid_mode:.4}), on 50 kN/m tops {rung:.4} Hz (linear, in series {mode:.4}): {:.2} % lower",
        (1.0 - rung / rigid_rung) * 100.0
    );
    // The time-domain ring-down (tops as masses, stepped with the cabin) against the
    // eigenvalues of the series stiffness: two computations of one physics.
    assert!((rigid_rung / rigid_mode - 1.0).abs() < 1e-3, "rigid");
    assert!((rung / mode - 1.0).abs() < 1e-3, "on the towers");
    // And the compliance is felt: a shift a hundred times the agreement.
    assert!(rung < rigid_rung * 0.9, "{rung} against {rigid_rung}");
}

/// An ideal plant whose legs are moved by the test: no lead error, so a leg's true
/// length is its motor position behind the play alone.
fn legs_plant(play_m: f64) -> (Plant, Legs) {
    let mut config = PlantConfig::ideal();
    config.actuators.lead_error_m = 0.0;
    config.actuators.joint_play_m = play_m;
    let (_, _, legs) = common::start();
    (common::plant(&config, 1), legs)
}

/// Moves leg 1 by `offset_m(t)` for `duration_s` at 1 kHz; (encoder, true length) of
/// leg 1 at every millisecond.
fn drive_leg_one(
    plant: &mut Plant,
    legs: &Legs,
    duration_s: f64,
    offset_m: impl Fn(f64) -> f64,
) -> Vec<(f64, f64)> {
    let steps = (duration_s * 1e3).round() as usize;
    (1..=steps)
        .map(|n| {
            let mut command = *legs;
            command[0] += offset_m(plant.time_s() + 1e-3);
            plant.command_legs(&command);
            plant.step(0.001);
            let _ = n;
            (plant.leg_feedback()[0], plant.leg_lengths_true_m()[0])
        })
        .collect()
}

#[test]
fn after_a_reversal_the_leg_stands_still_until_the_motor_has_taken_up_the_play() {
    let play = 50e-6;
    let (mut plant, legs) = legs_plant(play);
    // Out by 0.5 mm and back, at 0.5 mm/s.
    let ramp = |t: f64| 0.5e-3 * if t < 1.0 { t } else { 2.0 - t.min(2.0) };
    let trace = drive_leg_one(&mut plant, &legs, 2.5, ramp);
    let count = 0.005 / 8192.0;
    // Homed mid-play: the leg first moves once the motor has gone half the play.
    let (x0, y0) = (legs[0], legs[0]);
    let first = trace.iter().find(|(_, y)| *y > y0 + 1e-9).unwrap();
    let dead_out = first.0 - x0;
    // At the reversal the leg is the play's half behind; it next moves when the motor
    // has come back the whole play.
    let top = trace.iter().map(|p| p.0).fold(f64::MIN, f64::max);
    let turn = (0..trace.len())
        .max_by(|&a, &b| trace[a].1.total_cmp(&trace[b].1))
        .unwrap();
    let y_top = trace[turn].1;
    let back = trace[turn..]
        .iter()
        .find(|(_, y)| *y < y_top - 1e-9)
        .unwrap();
    let dead_back = top - back.0;
    println!(
        "play {:.1} µm: first move after {:.2} µm of motor travel, after the reversal {:.2} µm",
        play * 1e6,
        dead_out * 1e6,
        dead_back * 1e6
    );
    // Within two encoder counts (the encoder's floor, and a servo sample's travel).
    assert!((dead_out - 0.5 * play).abs() < 2.0 * count, "{dead_out}");
    assert!((dead_back - play).abs() < 2.0 * count, "{dead_back}");
    // The encoder, which the controller reads, saw the motor go the whole way: the
    // play is in the truth only.
    assert!((top - x0 - 0.5e-3).abs() < 2.0 * count, "{}", top - x0);
    assert!((y_top - x0 - (0.5e-3 - 0.5 * play)).abs() < 2.0 * count);
}

#[test]
fn a_slow_triangle_waves_hysteresis_loop_is_the_play_wide() {
    for play in [20e-6, 80e-6] {
        let (mut plant, legs) = legs_plant(play);
        // ±0.2 mm at 0.25 Hz, three periods; the first is left out.
        let triangle = |t: f64| {
            let phase = (t * 0.25).fract();
            0.2e-3
                * if phase < 0.5 {
                    4.0 * phase - 1.0
                } else {
                    3.0 - 4.0 * phase
                }
        };
        let trace = drive_leg_one(&mut plant, &legs, 12.0, triangle);
        let centre = legs[0];
        let (mut up, mut down) = (Vec::new(), Vec::new());
        for (n, w) in trace.windows(2).enumerate().skip(4000) {
            let (x, y) = w[1];
            if (x - centre).abs() > 0.1e-3 {
                continue;
            }
            let rising = triangle((n + 2) as f64 * 1e-3) > triangle((n + 1) as f64 * 1e-3);
            if rising { &mut up } else { &mut down }.push(x - y);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let width = mean(&up) - mean(&down);
        println!(
            "play {:.0} µm: loop {:.3} µm wide at mid-stroke ({} and {} samples)",
            play * 1e6,
            width * 1e6,
            up.len(),
            down.len()
        );
        assert!((width - play).abs() < 0.2e-6, "{width}");
    }
}

/// Mean thrust of each leg over `[from_s, to_s]` of a ramp of all legs at
/// `speed_m_per_s`, N.
fn ramp_thrust_n(config: &PlantConfig, speed_m_per_s: f64, from_s: f64, to_s: f64) -> Legs {
    let (_, _, legs) = common::start();
    let mut plant = common::plant(config, 1);
    let mut sum = Legs::zeros();
    let mut n = 0;
    while plant.time_s() < to_s - 1e-9 {
        let t = plant.time_s() + 1e-3;
        plant.command_legs(&legs.add_scalar(speed_m_per_s * t));
        plant.step(0.001);
        if plant.time_s() > from_s {
            sum += plant.leg_thrusts_n();
            n += 1;
        }
    }
    sum / n as f64
}

#[test]
fn joint_friction_costs_the_drive_its_dry_force_and_its_viscous_force_at_speed() {
    let (dry, viscous) = (20.0, 2000.0);
    let base = PlantConfig::ideal();
    let mut rubbing = base;
    rubbing.actuators.joint_coulomb_friction_n = dry;
    rubbing.actuators.joint_viscous_friction_n_s_per_m = viscous;
    for speed in [3e-3, -3e-3] {
        // 90 mm of a steady ramp: the drive's integrator has taken up the new friction
        // within the first 5 s; the mean over the next 25 s averages out the thrust's
        // dither on the encoder's counts (some 40 N per count through Table I's kp).
        let extra =
            ramp_thrust_n(&rubbing, speed, 5.0, 30.0) - ramp_thrust_n(&base, speed, 5.0, 30.0);
        let expected = dry * speed.signum() + viscous * speed;
        println!(
            "at {:+.0} mm/s the joints cost {:.2?} N (hand: {expected:+.2} N)",
            speed * 1e3,
            extra.as_slice()
        );
        for e in extra.iter() {
            assert!((e - expected).abs() < 1.0, "{e} N against {expected} N");
        }
    }
}

#[test]
fn every_leg_command_lands_on_the_drives_grid_within_half_a_step() {
    let reference = home_length_m();
    let count = 0.005 / 8192.0;
    for step in [count, 10e-6] {
        let mut config = PlantConfig::fifty_metre_model();
        config.actuators.command_step_m = step;
        let (_, _, legs) = common::start();
        let mut plant = common::plant(&config, 1);
        let mut worst: f64 = 0.0;
        for n in 0..500 {
            // Commands anywhere, off the grid by every fraction.
            let command =
                Legs::from_fn(|i, _| legs[i] + 1e-3 * ((n * 6 + i) as f64 * 0.618_034).sin());
            plant.command_legs(&command);
            plant.step(0.001);
            let held = plant.leg_commands_held_m();
            for i in 0..6 {
                let steps = (held[i] - reference) / step;
                assert!(
                    (steps - steps.round()).abs() < 1e-6,
                    "leg {i}: {steps} steps"
                );
                let error = held[i] - command[i];
                assert!(error.abs() <= 0.5 * step * (1.0 + 1e-9), "{error} m");
                worst = worst.max(error.abs());
            }
        }
        println!(
            "grid {:.4} µm: the largest rounding {:.4} µm",
            step * 1e6,
            worst * 1e6
        );
        assert!(worst > 0.45 * step, "the rounding is exercised");
    }
    // Without a grid the drives hold exactly what they were given.
    let (_, _, legs) = common::start();
    let mut plant = common::plant(&PlantConfig::fifty_metre_model(), 1);
    let command = legs.add_scalar(1.234_567e-4);
    plant.command_legs(&command);
    assert_eq!(plant.leg_commands_held_m(), command);
}

#[test]
fn the_controller_reads_the_encoder_grid_and_never_the_length_behind_the_play() {
    let play = 30e-6;
    let (mut plant, legs) = legs_plant(play);
    let cpm = 8192.0 / 0.005;
    let reference = home_length_m();
    let trace = drive_leg_one(&mut plant, &legs, 3.0, |t| 0.1e-3 * (2.0 * t).sin());
    let mut apart: f64 = 0.0;
    for (encoder, length) in &trace {
        let counts = (encoder - reference) * cpm;
        assert!((counts - counts.round()).abs() < 1e-6, "{counts} counts");
        apart = apart.max((encoder - length).abs());
        // The length is the motor position (within a count above the reading) behind
        // the play: at most half the play and a count from the reading.
        assert!((encoder - length).abs() <= 0.5 * play + 1.0 / cpm + 1e-12);
    }
    println!("encoder and true length up to {:.2} µm apart", apart * 1e6);
    assert!(apart > 0.45 * play, "the play shows in the truth");
}
