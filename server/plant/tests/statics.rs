//! The cabin at rest: it settles where the catenaries balance its weight, and without
//! damping its mechanical energy is conserved.

mod common;

use feedtrack_control::cable_robot::{CabinLoad, CableRobot, CableRobotGeometry};
use feedtrack_control::catenary::STANDARD_GRAVITY_M_PER_S2;
use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::WindConfig;
use nalgebra::{Point3, Vector3};

/// No wind, legs and winches still: nothing but cables and weight.
fn still() -> PlantConfig {
    let mut c = PlantConfig::fifty_metre_model();
    c.wind = WindConfig::calm();
    c.tracker = c.tracker.noiseless();
    c
}

#[test]
fn a_displaced_cabin_settles_where_the_control_crates_statics_balance_its_weight() {
    let config = still();
    let mut plant = common::plant(&config, 5);
    let start = plant.cabin_true();
    plant.displace_cabin(
        &Vector3::new(0.004, -0.003, 0.002),
        &Vector3::new(0.002, 0.0, -0.003),
    );
    let displaced = plant.mechanical_energy_j();
    let mut energy = Vec::new();
    for second in 0..40 {
        for _ in 0..1000 {
            plant.step(0.001);
        }
        // Sampled once the cabin is still: while it moves at ~10⁻⁴ m/s the energy of
        // the sagging cables as computed differs from the work of their forces by
        // ~10⁻⁴ J (seen on the two-ring attachments: 32807.52356 J at 14 s, below the
        // 32807.52363 J it settles at), which would hide the decay asked for here;
        // under 2·10⁻⁵ m/s (from about 24 s) it is ~10⁻⁶ J.
        if second % 5 == 4 && plant.cabin_velocity_m_per_s().norm() < 2e-5 {
            energy.push(plant.mechanical_energy_j());
        }
    }
    assert!(
        energy.len() >= 3,
        "the cabin settles within 30 s: {energy:?}"
    );
    assert!(
        energy[0] < displaced - 0.01,
        "the swing's energy is dissipated"
    );
    assert!(
        // Once settled, the catenaries' 1 nm tolerance leaves ~10⁻⁶ J of noise.
        energy.windows(2).all(|w| w[1] < w[0] + 2e-5),
        "energy decays: {energy:?}"
    );
    let settled = plant.cabin_true();
    let moved = (settled.translation.vector - start.translation.vector).norm();
    let turned = (settled.rotation.inverse() * start.rotation).angle();
    assert!(
        moved < 2e-6 && turned < 2e-6,
        "back to equilibrium: {moved} m, {turned} rad"
    );
    assert!(plant.cabin_velocity_m_per_s().norm() < 1e-5);

    // Independently: the control crate's statics of the true geometry and masses.
    let (mass_kg, centre) = plant.centre_of_mass();
    let robot = CableRobot {
        geometry: CableRobotGeometry {
            anchors_m: config.true_anchors(),
            attachments_m: config.true_attachments(),
        },
        cable: config.true_cable(),
        load: CabinLoad {
            cabin_mass_kg: mass_kg,
            cabin_centre_of_mass_m: centre,
            platform_mass_kg: 0.0,
            platform_centre_of_mass_m: Point3::origin(),
            gravity_m_per_s2: STANDARD_GRAVITY_M_PER_S2,
        },
        ..CableRobot::fifty_metre_model()
    };
    let cables = robot
        .cable_wrench(&settled, &plant.cable_unstretched_m(), None)
        .expect("the true cables solve");
    let residual = cables.wrench + robot.load.gravity_wrench(&settled);
    assert!(residual.amax() < 0.2, "wrench residual {residual}");
    let tensions = plant.cable_tensions_n();
    for k in 0..6 {
        let t = cables.catenaries[k].lower_end().magnitude_n();
        assert!(
            (t - tensions[k]).abs() < 0.05,
            "cable {k}: {t} vs {}",
            tensions[k]
        );
        assert!(t > 300.0 && t < 800.0, "about half a kilonewton: {t}");
    }
}

#[test]
fn without_damping_the_energy_of_a_swinging_cabin_is_conserved() {
    let mut config = still();
    config.dynamics.cable_damping_s = 0.0;
    config.calibration.tower_lead_m = 0.0;
    config.wind.air_density_kg_per_m3 = 0.0;
    let mut plant = common::plant(&config, 5);
    let rest = plant.mechanical_energy_j();
    plant.displace_cabin(
        &Vector3::new(0.005, 0.0, -0.003),
        &Vector3::new(0.0, 0.003, 0.0),
    );
    let e0 = plant.mechanical_energy_j();
    let swing = e0 - rest;
    assert!(swing > 0.3, "the displacement stores energy: {swing} J");
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        plant.step(0.001);
        worst = worst.max((plant.mechanical_energy_j() - e0).abs());
    }
    println!("swing energy {swing:.4} J, largest deviation {worst:.2e} J over 5 s");
    // Velocity Verlet's energy error oscillates at (ωh)²/8 ≈ 2·10⁻⁴ of the swing at the
    // 7 Hz mode; the rest is catenary tolerance.
    assert!(
        worst < 2e-3 * swing,
        "energy wandered by {worst} J of {swing} J"
    );
    assert!(
        plant.cabin_velocity_m_per_s().norm() > 1e-4,
        "and it still swings"
    );
}

#[test]
fn the_cabin_modes_are_the_documented_ones() {
    let plant = common::plant(&PlantConfig::fifty_metre_model(), 1);
    let f = plant.linear_modes_hz();
    println!("modes {f:?} Hz");
    assert!(f[0] > 1.0 && f[0] < 2.5, "lowest sway {f:?}");
    assert!(f[5] > 4.0 && f[5] < 12.0, "highest {f:?}");
}

/// `linear_modes_hz` solves the cabin's modes from the cables' stiffness matrix and the
/// composite's inertia; here the same frequencies come from the plant's own motion: the
/// change of the cabin's velocities over one step after a 10 µm (10 µrad) displacement
/// along each axis is a column of −M⁻¹K, and its eigenvalues are ω². Without tower
/// leads: a lead answers a step late (its tension is the last step's), so one step
/// cannot see it; the next test does.
#[test]
fn the_quasi_static_modes_are_those_of_the_plants_own_accelerations() {
    let mut config = still();
    config.calibration = feedtrack_plant::config::Calibration::perfect();
    let base = common::plant(&config, 1);
    let expected = base.linear_modes_hz();
    let (h, d) = (0.001, 1e-5);
    let mut after = base.clone();
    after.step(h);
    let (v0, w0) = (
        after.cabin_velocity_m_per_s(),
        after.cabin_angular_velocity_rad_per_s(),
    );
    let mut accelerations = nalgebra::Matrix6::zeros();
    for axis in 0..6 {
        let mut p = base.clone();
        let (mut t, mut r) = (Vector3::zeros(), Vector3::zeros());
        if axis < 3 {
            t[axis] = d;
        } else {
            r[axis - 3] = d;
        }
        p.displace_cabin(&t, &r);
        p.step(h);
        let dv = (p.cabin_velocity_m_per_s() - v0) / (h * d);
        let dw = (p.cabin_angular_velocity_rad_per_s() - w0) / (h * d);
        for k in 0..3 {
            accelerations[(k, axis)] = dv[k];
            accelerations[(k + 3, axis)] = dw[k];
        }
    }
    let mut measured: Vec<f64> = (-accelerations)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.max(0.0).sqrt() / std::f64::consts::TAU)
        .collect();
    measured.sort_by(f64::total_cmp);
    println!("quasi-static {expected:.4?} Hz, from one step's accelerations {measured:.4?} Hz");
    for (m, e) in measured.iter().zip(expected) {
        // One step of velocity Verlet with the cables' damping on the step's velocity
        // moves a frequency by some 10⁻⁴.
        assert!((m - e).abs() < 2e-3 * e, "{m} Hz against {e} Hz");
    }
}

/// With the calibrated 21 m leads down the towers, the cabin's heave (its vertical
/// ring-down after a 1 mm drop, the strongest line of 30 s of it) is at one of
/// `linear_modes_hz`'s modes: the leads' stretch under the anchor tension is a
/// compliance in series with every free span, which lowers the modes by 7–12 %.
#[test]
fn the_quasi_static_modes_count_the_tower_leads_in_series() {
    let config = still();
    assert!(config.calibration.tower_lead_m > 0.0);
    let mut plant = common::plant(&config, 1);
    let modes = plant.linear_modes_hz();
    let z0 = plant.cabin_true().translation.z;
    plant.displace_cabin(&Vector3::new(0.0, 0.0, -1e-3), &Vector3::zeros());
    let z: Vec<f64> = (0..30_000)
        .map(|_| {
            plant.step(0.001);
            plant.cabin_true().translation.z - z0
        })
        .collect();
    let heave = common::strongest_line_hz(&z, 1e-3, 0.5, 8.0);
    let nearest = modes
        .iter()
        .copied()
        .min_by(|a, b| (a - heave).abs().total_cmp(&(b - heave).abs()))
        .unwrap();
    println!("heave rings at {heave:.4} Hz; quasi-static modes {modes:.4?} Hz");
    assert!(
        (nearest - heave).abs() < 0.01 * heave,
        "heave {heave} Hz, nearest quasi-static mode {nearest} Hz"
    );
}
