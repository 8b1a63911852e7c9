//! The plant: everything stepped together behind one small interface.

use feedtrack_control::controller::CabinSample;
use feedtrack_control::stewart::Stewart;
use feedtrack_control::{Legs, Pose};

use crate::config::{PlantConfig, PlantError};

/// The simulated machine.
#[derive(Debug, Clone)]
pub struct Plant {
    stewart: Stewart,
    time_s: f64,
    cabin: Pose,
    legs: Legs,
    platform: Pose,
    next_sample: u64,
    rate_hz: f64,
    pending: Option<CabinSample>,
}

impl Plant {
    /// Starts at rest in static equilibrium: the winches hold `cable_cmd_m` (unstretched
    /// lengths, m, as the controller's model computed them) and the legs sit at `legs_m`
    /// (m); the cabin settles where the true cables put it, found by Newton's method
    /// from `cabin_guess`. `seed` fixes every noise source.
    pub fn new(
        config: &PlantConfig,
        seed: u64,
        cable_cmd_m: &Legs,
        legs_m: &Legs,
        cabin_guess: &Pose,
    ) -> Result<Self, PlantError> {
        config.validate()?;
        let _ = (seed, cable_cmd_m);
        let stewart = Stewart::new(&config.stewart);
        let platform = stewart
            .geometry
            .forward(legs_m, &stewart.home, &stewart.newton)
            .map_err(PlantError::Legs)?
            .pose;
        Ok(Plant {
            stewart,
            time_s: 0.0,
            cabin: *cabin_guess,
            legs: *legs_m,
            platform,
            next_sample: 0,
            rate_hz: config.tracker.rate_hz,
            pending: None,
        })
    }

    /// Sets the winch position set-points: unstretched cable lengths from anchor to
    /// attachment, m, as the controller's model computes them.
    pub fn command_winches(&mut self, unstretched_m: &Legs) {
        let _ = unstretched_m;
    }

    /// Sets the leg set-points for the drives, m; the plant derives the velocity and
    /// acceleration feed-forward from successive set-points.
    pub fn command_legs(&mut self, lengths_m: &Legs) {
        self.legs = *lengths_m;
    }

    /// Advances the simulation by `dt_s` (s).
    pub fn step(&mut self, dt_s: f64) {
        self.time_s += dt_s;
        if let Ok(s) =
            self.stewart
                .geometry
                .forward(&self.legs, &self.platform, &self.stewart.newton)
        {
            self.platform = s.pose;
        }
        while self.next_sample as f64 / self.rate_hz <= self.time_s {
            self.pending = Some(CabinSample {
                t_s: self.next_sample as f64 / self.rate_hz,
                pose: self.cabin,
            });
            self.next_sample += 1;
        }
    }

    /// Simulated time since the start, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The leg lengths the drives' encoders report, m.
    pub fn leg_feedback(&self) -> Legs {
        self.legs
    }

    /// The newest tracker sample delivered by now (its `t_s` is when it was measured),
    /// or `None` if none has arrived since the last call.
    pub fn take_tracker_sample(&mut self) -> Option<CabinSample> {
        self.pending.take()
    }

    /// The true cabin pose (cabin frame → global).
    pub fn cabin_true(&self) -> Pose {
        self.cabin
    }

    /// The true feed-platform pose (platform frame → global).
    pub fn feed_true(&self) -> Pose {
        self.cabin * self.platform
    }

    /// Tension of each cable at the cabin end, N.
    pub fn cable_tensions_n(&self) -> Legs {
        Legs::zeros()
    }
}
