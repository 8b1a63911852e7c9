//! The cabin on lumped-mass chain cables (`[sim.dynamics] cable_segments`): it starts
//! at rest on them where the quasi-static catenaries hang it, to within the chains'
//! discretisation, moves as on the catenaries when the platform starts under it, and
//! without damping keeps its energy but for the integrator's own, negligible, loss.

mod common;

use feedtrack_plant::PlantConfig;
use feedtrack_plant::config::WindConfig;
use nalgebra::Vector3;

const SEGMENTS: usize = 16;

/// No wind, noiseless, legs and winches still.
fn still(segments: usize) -> PlantConfig {
    let mut c = PlantConfig::fifty_metre_model();
    c.wind = WindConfig::calm();
    c.tracker = c.tracker.noiseless();
    c.dynamics.cable_segments = segments;
    c
}

#[test]
fn on_chains_the_cabin_starts_where_the_catenaries_hang_it_and_moves_as_on_them() {
    let mut catenary = common::plant(&still(0), 1);
    let mut chain = common::plant(&still(SEGMENTS), 1);
    let (a, b) = (catenary.cabin_true(), chain.cabin_true());
    let offset = (a.translation.vector - b.translation.vector).norm();
    let tensions = (catenary.cable_tensions_n() - chain.cable_tensions_n()).amax();
    println!(
        "chains of {SEGMENTS} against catenaries: cabin {:.1} µm and {:.2} µrad apart, tensions within {tensions:.3} N",
        offset * 1e6,
        a.rotation.angle_to(&b.rotation) * 1e6
    );
    // A chain pulls ~1e-3 differently from its catenary (1/n², the chain's own test):
    // ~0.5 N on each ~500 N cable, against the cabin's softest stiffness, its sway at
    // ~1.7 Hz on 157 kg (18 kN/m), some 30 µm.
    assert!(offset > 0.0 && offset < 100e-6, "{offset} m");
    assert!(tensions < 1.0, "{tensions} N");
    // The drives settle under the platform's weight at the start and shake the cabin
    // by a fraction of a micron; on chains it starts as much at rest. A chain hung
    // without the cabin balanced on it would start the cabin swinging by tens of
    // microns.
    let (mut on_catenaries, mut on_chains) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        catenary.step(0.001);
        chain.step(0.001);
        let da = catenary.cabin_true().translation.vector - a.translation.vector;
        let db = chain.cabin_true().translation.vector - b.translation.vector;
        on_catenaries = on_catenaries.max(da.norm());
        on_chains = on_chains.max(db.norm());
    }
    println!(
        "over 2 s the cabin moves up to {:.3} µm on catenaries and {:.3} µm on chains",
        on_catenaries * 1e6,
        on_chains * 1e6
    );
    assert!(on_catenaries > 1e-7, "the start shakes the cabin");
    assert!(
        on_chains < 1.5 * on_catenaries,
        "{on_chains} m against {on_catenaries} m"
    );
}

#[test]
fn without_damping_a_cabin_swinging_on_chains_keeps_its_energy_but_for_a_negligible_numerical_loss()
{
    let mut config = still(SEGMENTS);
    config.dynamics.cable_damping_s = 0.0;
    config.calibration.tower_lead_m = 0.0;
    let mut plant = common::plant(&config, 5);
    for _ in 0..1000 {
        plant.step(0.001);
    }
    let rest = plant.mechanical_energy_j();
    plant.displace_cabin(
        &Vector3::new(0.005, 0.0, -0.003),
        &Vector3::new(0.0, 0.003, 0.0),
    );
    let e0 = plant.mechanical_energy_j();
    let swing = e0 - rest;
    assert!(swing > 0.3, "the displacement stores energy: {swing} J");
    let mut highest = f64::NEG_INFINITY;
    let seconds = 10.0;
    for _ in 0..(seconds * 1000.0) as usize {
        plant.step(0.001);
        highest = highest.max(plant.mechanical_energy_j() - e0);
    }
    let left = (plant.mechanical_energy_j() - rest) / swing;
    // As a damping ratio on the cabin's lowest mode, E = E0·exp(−2ζωt).
    let omega = plant.linear_modes_hz()[0] * std::f64::consts::TAU;
    let zeta = -left.ln() / (2.0 * omega * seconds);
    println!(
        "swing {swing:.4} J; {left:.4} of it left after {seconds} s (ζ = {zeta:.2e} on the {:.2} Hz mode); highest rise {highest:.2e} J",
        omega / std::f64::consts::TAU
    );
    assert!(
        highest < 1e-3 * swing,
        "the integrator adds no energy: {highest} J"
    );
    // Against the 2.5–9.6 % of critical the cables' damping gives the cabin's modes.
    assert!(zeta < 1e-3, "numerical damping ζ = {zeta}");
    assert!(
        plant.cabin_velocity_m_per_s().norm() > 1e-4,
        "and it still swings"
    );
}
