//! What crosses the network between the console and the device nodes (the paper's
//! measurement, macro and micro computers): the wire format in [`wire`], the gate that
//! keeps a stale or reordered message from being used as fresh in [`fresh`], the clock
//! offset estimate in [`clock`], when a node plays the leg commands in [`playout`], the
//! Zenoh session, keys and outbox in [`bus`], the console's drivers of devices on the
//! bus in [`zenoh_drivers`], and the device node (`feedtrack node`) in [`node`].
//!
//! This is the only crate of the workspace that links Zenoh, with the binary
//! (`tools/check-layers.py` keeps it so). Its threads never run the control law: they
//! decode into bounded lock-free queues the loop drains at its ticks, and publish what
//! the loop pushed into the outbox's.

use std::sync::Arc;

use feedtrack_profile::Profile;
use feedtrack_rt::drivers::DriverPlan;
use feedtrack_rt::{LoopConfig, RtHandle, SimOptions};

pub mod bus;
pub mod clock;
pub mod fresh;
pub mod node;
pub mod playout;
pub mod tls;
pub mod topic;
pub mod wire;
pub mod zenoh_drivers;

/// The drivers `profile` names: `sim` for every role, or `zenoh` for every role (the
/// devices on nodes across the bus). `options` sets the simulator; `bus_endpoint`
/// replaces the profile's `[network] console_endpoint`. A `zenoh` bus is opened here,
/// so a taken port is reported before the loop starts.
pub fn driver_plan(
    profile: &Profile,
    options: SimOptions,
    bus_endpoint: Option<&str>,
) -> anyhow::Result<DriverPlan> {
    let d = &profile.drivers;
    let kinds = (
        d.tracker.kind.as_str(),
        d.actuators.kind.as_str(),
        d.winches.kind.as_str(),
    );
    match kinds {
        ("sim", "sim", "sim") => feedtrack_rt::sim_drivers::plan(profile, options),
        ("zenoh", "zenoh", "zenoh") => {
            let setup = zenoh_drivers::ZenohSetup::open(&profile.bus_config(bus_endpoint)?)?;
            let bus: Arc<dyn feedtrack_rt::bus_report::BusMonitor> = setup.stats.clone();
            Ok(DriverPlan {
                factory: Box::new(move || setup.into_drivers()),
                bus: Some(bus),
            })
        }
        (t, a, w) => anyhow::bail!(
            "drivers: tracker {t:?}, actuators {a:?}, winches {w:?}: every role must be \"sim\" \
             or every role \"zenoh\""
        ),
    }
}

/// Spawns the console's loop on the drivers `profile` names ([`driver_plan`]).
pub fn spawn_loop(
    profile: &Profile,
    config: LoopConfig,
    options: SimOptions,
    bus_endpoint: Option<&str>,
) -> anyhow::Result<RtHandle> {
    RtHandle::spawn_planned(profile, config, || {
        driver_plan(profile, options, bus_endpoint)
    })
}
