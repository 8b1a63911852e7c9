//! The chain of computers between the devices and the controller (`[sim.computers]`):
//! each stage hands on what it is given exactly its delay after the tick of its own
//! period that picks it up. Measured by twins: two plants alike in everything, one of
//! which is given a step; the first step at which they part is when the step arrived.

mod common;

use feedtrack_control::Legs;
use feedtrack_control::controller::{Controller, ControllerConfig};
use feedtrack_control::trajectory::Track;
use feedtrack_plant::config::{StageConfig, WindConfig};
use feedtrack_plant::{Plant, PlantConfig};
use nalgebra::Vector3;

const MS: f64 = 1e-3;

fn stage(period_ms: f64, delay_ms: f64) -> StageConfig {
    StageConfig {
        period_s: period_ms * MS,
        delay_s: delay_ms * MS,
    }
}

fn quiet() -> PlantConfig {
    let mut c = PlantConfig::fifty_metre_model();
    c.wind = WindConfig::calm();
    c
}

/// The 1 ms step at whose end the plant given `step` at `at_ms` first differs from its
/// twin, as `observe` sees them; both are commanded by `command` every step.
fn parting_step_ms(
    config: &PlantConfig,
    at_ms: u32,
    command: impl Fn(&mut Plant, bool),
    observe: impl Fn(&Plant) -> Legs,
) -> u32 {
    let mut twin = common::plant(config, 3);
    let mut stepped = twin.clone();
    for k in 0..at_ms + 400 {
        command(&mut twin, false);
        command(&mut stepped, k >= at_ms);
        twin.step(MS);
        stepped.step(MS);
        if observe(&twin) != observe(&stepped) {
            return k + 1;
        }
    }
    panic!("the step never arrived");
}

#[test]
fn a_leg_command_reaches_the_drives_its_stages_delay_after_the_pickup() {
    let (_, _, legs) = common::start();
    let command = |p: &mut Plant, step: bool| {
        p.command_legs(&legs.add_scalar(if step { 1e-3 } else { 0.0 }));
    };
    let observe = |p: &Plant| p.leg_lengths_true_m();
    let parting = |leg_stage| {
        let mut c = quiet();
        c.computers.leg_commands = leg_stage;
        parting_step_ms(&c, 103, command, observe)
    };
    let direct = parting(stage(0.0, 0.0));
    let delayed = parting(stage(0.0, 7.0));
    let ticked = parting(stage(10.0, 0.0));
    let both = parting(stage(10.0, 4.0));
    println!(
        "legs part at {direct} ms direct, {delayed} ms after 7 ms, {ticked} ms at a 10 ms period, {both} with 4 ms more"
    );
    assert_eq!(delayed - direct, 7);
    // Given at 103 ms, picked up at the 110 ms tick.
    assert_eq!(ticked - direct, 7);
    assert_eq!(both - ticked, 4);
}

#[test]
fn a_cable_command_reaches_the_winches_its_stages_delay_after_the_pickup() {
    let (_, cables, _) = common::start();
    let command = |p: &mut Plant, step: bool| {
        p.command_winches(&cables.add_scalar(if step { 1e-3 } else { 0.0 }));
    };
    let observe = |p: &Plant| p.cable_unstretched_m();
    let parting = |winch_stage| {
        let mut c = quiet();
        c.computers.winch_commands = winch_stage;
        parting_step_ms(&c, 200, command, observe)
    };
    let direct = parting(stage(0.0, 0.0));
    let delayed = parting(stage(0.0, 12.0));
    let ticked = parting(stage(50.0, 5.0));
    println!(
        "cables part at {direct} ms direct, {delayed} ms after 12 ms, {ticked} ms at a 50 ms period with 5 ms"
    );
    assert_eq!(delayed - direct, 12);
    // Given at 200 ms, a tick of a 50 ms period: picked up at once, 5 ms later.
    assert_eq!(ticked - direct, 5);
}

/// The samples a plant delivers over 600 ms, with the step at whose end each came.
fn deliveries(config: &PlantConfig) -> Vec<(u32, f64, [f64; 3])> {
    let mut p = common::plant(config, 9);
    let mut out = Vec::new();
    for k in 1..=600 {
        p.step(MS);
        if let Some(s) = p.take_tracker_sample() {
            let v = s.pose.translation.vector;
            out.push((k, s.t_s, [v.x, v.y, v.z]));
        }
    }
    out
}

#[test]
fn tracker_samples_arrive_as_measured_their_stages_delay_later() {
    let direct = deliveries(&PlantConfig::fifty_metre_model());
    let mut c = PlantConfig::fifty_metre_model();
    c.computers.measurement = stage(0.0, 5.0);
    let delayed = deliveries(&c);
    // The same samples, bit for bit, each 5 ms later.
    let shifted: Vec<_> = direct
        .iter()
        .map(|&(k, t, p)| (k + 5, t, p))
        .filter(|&(k, _, _)| k <= 600)
        .collect();
    assert_eq!(delayed, shifted);
    // A measuring computer on a 10 ms cycle passes on the newest it has at each tick:
    // a sample delivered at the end of step k is picked up at the next tick at or
    // after it, and taken 2 ms after that.
    c.computers.measurement = stage(10.0, 2.0);
    let ticked = deliveries(&c);
    assert!(ticked.len() > 50 && ticked.len() <= 61, "{}", ticked.len());
    for &(k, t, p) in &ticked {
        let (kd, _, _) = *direct
            .iter()
            .find(|d| d.1 == t && d.2 == p)
            .expect("every sample is one the tracker delivered");
        assert_eq!(k, kd.div_ceil(10) * 10 + 2, "sample of {t} s");
    }
}

#[test]
fn a_jump_of_the_cabin_reaches_the_controllers_prediction_after_the_tracker_and_the_measuring_stage()
 {
    // The controller ticking behind the chain: the first tick whose predicted cabin,
    // from which that tick's leg commands are made, differs between the twin runs is
    // the first with a sample taken after the jump. (The leg commands themselves part
    // a tick after the jump: the jump moves the legs, and the supervisor sees their
    // encoders at once.)
    let first_changed_prediction_ms = |measurement| {
        let mut c = quiet();
        c.computers.measurement = measurement;
        let track = Track::paper();
        let (pose, cables, legs) = common::start();
        let start = |_: ()| {
            let plant = Plant::new(&c, 4, &cables, &legs, &pose).expect("plant starts");
            let controller = Controller::new(ControllerConfig::fifty_metre_model(), track, &legs)
                .expect("controller starts");
            (plant, controller)
        };
        let (mut a, mut b) = (start(()), start(()));
        for k in 0..1500u32 {
            if k == 1000 {
                b.0.displace_cabin(&Vector3::new(0.0, 0.0, 1e-3), &Vector3::zeros());
            }
            let mut predictions = [None; 2];
            for (i, (plant, controller)) in [&mut a, &mut b].into_iter().enumerate() {
                plant.step(MS);
                let out = controller.tick(&common::tick_input(plant));
                if out.fault.is_none() {
                    plant.command_legs(&out.leg_cmd);
                    plant.command_winches(&out.cable_cmd);
                }
                predictions[i] = Some(out.telemetry.cabin_pred);
            }
            if k > 1000 && predictions[0] != predictions[1] {
                return k - 1000;
            }
        }
        panic!("the jump never reached the prediction");
    };
    let direct = first_changed_prediction_ms(stage(0.0, 0.0));
    let delayed = first_changed_prediction_ms(stage(0.0, 6.0));
    println!(
        "the jump reaches the prediction {direct} ms after it directly, {delayed} ms behind a 6 ms stage"
    );
    // The next 330 Hz sample after the jump (within 3.03 ms) plus the tracker's 2 ms.
    assert!((2..=6).contains(&direct), "{direct}");
    assert_eq!(delayed - direct, 6);
}
