//! The plant: the parts stepped together behind one small interface.
//!
//! Time advances in servo samples of the Stewart drives (0.5 ms); the winches, the wind
//! and the cabin advance in steps of as many servo samples as fit in
//! [`DynamicsConfig::max_substep_s`](crate::config::DynamicsConfig) (two, by default).
//! Within one cabin step: the winches move and the free spans' unstretched lengths
//! follow; the drives run their samples against the platform loads of the last step;
//! the platform pose follows from the new leg lengths by forward kinematics; the cabin
//! takes one kick–drift–kick step; the tracker samples what happened.

use feedtrack_control::cable_robot::{CABLES, Wrench};
use feedtrack_control::controller::CabinSample;
use feedtrack_control::hexapod::{HexapodGeometry, NewtonSettings};
use feedtrack_control::stewart::Stewart;
use feedtrack_control::{Legs, Pose};
use nalgebra::{Matrix3, Matrix6, Point3, UnitQuaternion, Vector3, Vector6};

use crate::actuators::Drives;
use crate::cabin::{self, BodyState, Loads, MassProperties};
use crate::cable_chain::{ChainCable, ChainEnds, ChainProperties};
use crate::cables::{CableState, Cables};
use crate::config::{DynamicsConfig, PlantConfig, PlantError};
use crate::equilibrium;
use crate::faults::{Effects, EncoderFailure, FaultError, FaultTable, InjectedFault};
use crate::relay::Relay;
use crate::rng::Rng;
use crate::towers::Towers;
use crate::tracker::Tracker;
use crate::winch::Winches;
use crate::wind::Wind;

/// Centre of pressure of the cabin's dome in side wind, cabin frame, m: the centroid
/// `4r/3π` of its half-disc silhouette.
const CENTRE_OF_PRESSURE_M: Point3<f64> = Point3::new(0.0, 0.0, 0.212);

/// Forward kinematics of the true platform stops below this leg residual, m.
const FK_TOLERANCE_M: f64 = 1e-10;

/// The six cables as chains, on the heap: nodes and scratch of some tens of kB.
type Chains = Box<[ChainCable; CABLES]>;

/// The simulated machine.
#[derive(Debug, Clone)]
pub struct Plant {
    gravity: f64,
    dynamics: DynamicsConfig,
    servo_period_s: f64,
    servo_per_step: u64,
    ticks: u64,
    requested_s: f64,

    cables: Cables,
    /// The cables as lumped-mass chains when the profile asks for them; `cables` then
    /// only gives the start and the quasi-static stiffness of `linear_modes_hz`.
    chains: Option<Chains>,
    cable_state: CableState,
    free_unstretched_m: [f64; CABLES],
    tower_lead_m: f64,
    /// The towers' tops when they are compliant; `None`: rigid, the anchors fixed.
    towers: Option<Towers>,
    winches: Winches,

    fixed_mass: MassProperties,
    platform_mass: MassProperties,
    composite: MassProperties,
    inertia_inverse: Matrix3<f64>,
    body: BodyState,
    relative_force_n: Vector3<f64>,
    relative_moment_n_m: Vector3<f64>,

    geometry: HexapodGeometry,
    platform: Pose,
    jacobian_inverse: Matrix6<f64>,
    platform_centre_history: [Point3<f64>; 2],
    platform_rotation_previous: UnitQuaternion<f64>,
    platform_rate_previous: Vector3<f64>,
    platform_acceleration: Vector3<f64>,
    platform_angular_acceleration: Vector3<f64>,
    drives: Drives,
    leg_loads_n: Legs,

    wind: Wind,
    wind_on: bool,
    tracker: Tracker,

    /// The computers between the devices and the controller.
    measurement_relay: Relay<CabinSample>,
    leg_relay: Relay<Legs>,
    winch_relay: Relay<[f64; CABLES]>,

    faults: FaultTable,
    effects: Effects,
    /// What a frozen encoder keeps reporting, m.
    frozen_encoder_m: [Option<f64>; 6],
}

/// The true Stewart geometry: the model's with the joint errors.
fn true_geometry(config: &PlantConfig) -> HexapodGeometry {
    let mut g = Stewart::new(&config.stewart).geometry;
    for i in 0..6 {
        g.base[i] += config.calibration.stewart_base_offset_m[i];
        g.platform[i] += config.calibration.stewart_platform_offset_m[i];
    }
    g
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
        if config.tracker.latency_s > Tracker::max_latency_s(config.tracker.rate_hz) {
            return Err(PlantError::InvalidParameter("tracker latency_s"));
        }
        if !cable_cmd_m
            .iter()
            .chain(legs_m.iter())
            .all(|v| v.is_finite())
        {
            return Err(PlantError::InvalidParameter("starting commands"));
        }
        let g = config.gravity_m_per_s2;
        let stewart = Stewart::new(&config.stewart);
        let geometry = true_geometry(config);
        let drives = Drives::new(&config.actuators, legs_m, stewart.home_length_m);
        let platform = geometry
            .forward(&drives.lengths(), &stewart.home, &NewtonSettings::default())
            .map_err(PlantError::Legs)?
            .pose;
        let (_, jacobian) = geometry.inverse_with_jacobian(&platform);
        let jacobian_inverse = jacobian
            .try_inverse()
            .ok_or(PlantError::InvalidParameter("starting legs are singular"))?;

        let half_leg = 0.5 * config.platform.leg_mass_kg;
        let cabin_body = MassProperties {
            mass_kg: config.cabin.mass_kg,
            centre_m: config.cabin.centre_of_mass_m,
            inertia_kg_m2: config.cabin.inertia_kg_m2,
        };
        let fixed_mass = geometry.base.iter().fold(cabin_body, |m, &p| {
            m.combined(&MassProperties::point(half_leg, p))
        });
        let plate = MassProperties {
            mass_kg: config.platform.plate_mass_kg,
            centre_m: config.platform.plate_centre_of_mass_m,
            inertia_kg_m2: config.platform.plate_inertia_kg_m2,
        };
        let platform_mass = geometry.platform.iter().fold(plate, |m, &p| {
            m.combined(&MassProperties::point(half_leg, p))
        });
        let composite = fixed_mass.combined(&platform_mass.transformed(&platform));

        let mut cables = Cables::new(
            config.true_cable(),
            config.true_anchors(),
            config.true_attachments(),
            config.dynamics.catenary,
        );
        let free: [f64; CABLES] =
            std::array::from_fn(|k| cable_cmd_m[k] + config.calibration.cable_zero_offset_m[k]);
        let mut wind = Wind::new(&config.wind, Rng::new(seed, 1));
        let wind_on = config.wind.air_density_kg_per_m3 > 0.0;
        let steady_drag = wind.cabin_drag(&wind.mean(), &Vector3::zeros());
        let mut towers = config
            .towers
            .is_compliant()
            .then(|| Towers::new(&config.towers, config.true_anchors()));
        let (pose, cable_state, chains) = settle(
            config,
            &mut cables,
            towers.as_mut(),
            cabin_guess,
            &free,
            &composite,
            &wind,
            &steady_drag,
        )?;
        let ea = cables.cable.axial_stiffness_n;
        let lead = config.calibration.tower_lead_m;
        let paid: [f64; CABLES] =
            std::array::from_fn(|k| free[k] + lead / (1.0 + cable_state.anchor_tension_n[k] / ea));
        let command: [f64; CABLES] = std::array::from_fn(|k| cable_cmd_m[k]);
        let winches = Winches::new(
            &config.winches,
            &command,
            &paid,
            config.calibration.drum_radius_ratio,
        );
        wind.step(0.0);
        let servo_period_s = config.actuators.scaling.period;
        let servo_per_step =
            ((config.dynamics.max_substep_s / servo_period_s + 1e-9).floor() as u64).max(1);
        let centre = platform * platform_mass.centre_m;
        let inertia_inverse = composite
            .inertia_kg_m2
            .try_inverse()
            .ok_or(PlantError::InvalidParameter("cabin inertia"))?;
        let mut plant = Plant {
            gravity: g,
            dynamics: config.dynamics,
            servo_period_s,
            servo_per_step,
            ticks: 0,
            requested_s: 0.0,
            cables,
            chains,
            cable_state,
            free_unstretched_m: free,
            tower_lead_m: lead,
            towers,
            winches,
            fixed_mass,
            platform_mass,
            composite,
            inertia_inverse,
            body: BodyState::at_rest(pose),
            relative_force_n: Vector3::zeros(),
            relative_moment_n_m: Vector3::zeros(),
            geometry,
            platform,
            jacobian_inverse,
            platform_centre_history: [centre; 2],
            platform_rotation_previous: platform.rotation,
            platform_rate_previous: Vector3::zeros(),
            platform_acceleration: Vector3::zeros(),
            platform_angular_acceleration: Vector3::zeros(),
            drives,
            leg_loads_n: Legs::zeros(),
            wind,
            wind_on,
            tracker: Tracker::new(
                &config.tracker,
                Rng::new(seed, 2),
                Rng::new(seed, 3),
                Rng::new(seed, 4),
            ),
            measurement_relay: Relay::new(config.computers.measurement),
            leg_relay: Relay::new(config.computers.leg_commands),
            winch_relay: Relay::new(config.computers.winch_commands),
            faults: config.faults,
            effects: Effects::default(),
            frozen_encoder_m: [None; 6],
        };
        let (a, alpha) = plant.evaluate(0.0);
        cabin::kick(&mut plant.body, 0.0, a, alpha);
        plant.leg_loads_n = plant.platform_leg_loads();
        Ok(plant)
    }

    /// Sets the winch position set-points: unstretched cable lengths from anchor to
    /// attachment, m, as the controller's model computes them.
    pub fn command_winches(&mut self, unstretched_m: &Legs) {
        let c: [f64; CABLES] = std::array::from_fn(|k| unstretched_m[k]);
        if self.winch_relay.passes_through() {
            self.winches.command(&c, self.time_s());
        } else {
            self.winch_relay.push(self.time_s(), c);
        }
    }

    /// Sets the leg set-points for the drives, m: where each leg should be one command
    /// period from now. The drives derive velocity and acceleration feed-forward from
    /// successive set-points.
    pub fn command_legs(&mut self, lengths_m: &Legs) {
        if self.leg_relay.passes_through() {
            self.drives.command(lengths_m, self.time_s());
        } else {
            self.leg_relay.push(self.time_s(), *lengths_m);
        }
    }

    /// Advances the simulation by `dt_s` (s), in whole servo samples (0.5 ms); a `dt_s`
    /// that is not a multiple is carried over to the next call.
    pub fn step(&mut self, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        self.requested_s += dt_s;
        let due = (self.requested_s / self.servo_period_s + 1e-6).floor() as u64;
        while self.ticks < due {
            let n = self.servo_per_step.min(due - self.ticks);
            self.substep(n);
        }
    }

    fn substep(&mut self, servo_samples: u64) {
        let h = servo_samples as f64 * self.servo_period_s;
        let t0 = self.time_s();
        self.apply_faults(t0);
        let effects = self.effects;
        if self.towers.is_some() {
            let pulls = self.anchor_pulls_n();
            if let Some(towers) = self.towers.as_mut() {
                towers.step(h, &pulls);
                self.cables.anchors_m = towers.anchors_m();
            }
        }
        if let Some((at, c)) = self.winch_relay.take(t0) {
            self.winches.command(&c, at);
        }
        self.winches.step(h, &effects);
        let paid = self.winches.paid_out_m();
        let ea = self.cables.cable.axial_stiffness_n;
        let lead = self.tower_lead_m;
        for k in 0..CABLES {
            // The lead down the tower holds less unstretched cable as the anchor
            // tension stretches it; the tension is the last step's.
            let tb = self.cable_state.anchor_tension_n[k];
            self.free_unstretched_m[k] = match self.chains {
                None => paid[k] - lead / (1.0 + tb / ea),
                // A chain's anchor tension answers a change of its length within the
                // step, stiffly (its damping adds β/h times the elastic EA/L0), and
                // fed back a step late that would ring and grow. One Newton step on
                // `free = paid − lead/(1 + T(free)/EA)` with `T` linear in `free`
                // makes the exchange implicit; at rest it is the explicit balance.
                Some(_) => {
                    let free = self.free_unstretched_m[k];
                    let stiffness = ea / free * (1.0 + self.dynamics.cable_damping_s / h);
                    let stretch = 1.0 + tb / ea;
                    let residual = free - paid[k] + lead / stretch;
                    let slope = 1.0 + lead * stiffness / (ea * stretch * stretch);
                    free - residual / slope
                }
            };
        }
        self.wind.step(h);
        for j in 0..servo_samples {
            let t = (self.ticks + j) as f64 * self.servo_period_s;
            if let Some((at, legs)) = self.leg_relay.take(t) {
                self.drives.command(&legs, at);
            }
            self.drives
                .servo_sample(t, &self.leg_loads_n, &effects.stalled);
        }
        self.ticks += servo_samples;
        self.update_platform(h);

        let before = self.body.pose;
        cabin::kick_drift(&mut self.body, h);
        self.step_chains(h);
        let (a, alpha) = self.evaluate(self.time_s());
        cabin::kick(&mut self.body, h, a, alpha);
        self.leg_loads_n = self.platform_leg_loads();
        self.tracker
            .observe(t0, &before, self.time_s(), &self.body.pose, &effects);
        if !self.measurement_relay.passes_through()
            && let Some(sample) = self.tracker.take(self.time_s())
        {
            self.measurement_relay.push(self.time_s(), sample);
        }
    }

    /// The faults' effects for the step starting at `t_s`; a failing encoder freezes
    /// at the reading it had when it failed.
    fn apply_faults(&mut self, t_s: f64) {
        self.effects = self.faults.effects(t_s);
        let readings = self.drives.feedback();
        for i in 0..6 {
            self.frozen_encoder_m[i] = match self.effects.encoder[i] {
                Some(EncoderFailure::Frozen) => {
                    Some(self.frozen_encoder_m[i].unwrap_or(readings[i]))
                }
                _ => None,
            };
        }
    }

    /// Schedules `fault` (its times on the plant's clock): it acts from the first step
    /// that starts at or after its start. Allocates nothing.
    pub fn inject_fault(&mut self, fault: InjectedFault) -> Result<usize, FaultError> {
        self.faults.insert(fault, self.time_s())
    }

    /// Removes every injected fault; the devices behave from the next step on (a
    /// slipped cable stays where it slipped to).
    pub fn clear_faults(&mut self) {
        self.faults.clear();
    }

    /// The injected faults.
    pub fn faults(&self) -> &FaultTable {
        &self.faults
    }

    /// Platform pose from the true legs, its motion relative to the cabin, and the new
    /// composite mass.
    fn update_platform(&mut self, h: f64) {
        let lengths = self.drives.lengths();
        let mut pose = self.platform;
        for _ in 0..8 {
            let (current, jacobian) = self.geometry.inverse_with_jacobian(&pose);
            let residual = lengths - current;
            if residual.amax() < FK_TOLERANCE_M {
                break;
            }
            let Some(inverse) = jacobian.try_inverse() else {
                break;
            };
            self.jacobian_inverse = inverse;
            let step: Vector6<f64> = inverse * residual;
            pose.translation.vector += step.fixed_rows::<3>(0);
            pose.rotation =
                UnitQuaternion::from_scaled_axis(Vector3::from(step.fixed_rows::<3>(3)))
                    * pose.rotation;
        }
        self.platform = pose;
        let moved = self.platform_mass.transformed(&pose);
        let [older, old] = self.platform_centre_history;
        // Second difference, centred one step back: the relative acceleration lags by a
        // step, harmless against the ~20 Hz and slower content of the legs' motion.
        self.platform_acceleration =
            (moved.centre_m.coords - 2.0 * old.coords + older.coords) / (h * h);
        self.platform_centre_history = [old, moved.centre_m];
        let rate = (pose.rotation * self.platform_rotation_previous.inverse()).scaled_axis() / h;
        self.platform_angular_acceleration = (rate - self.platform_rate_previous) / h;
        self.platform_rate_previous = rate;
        self.platform_rotation_previous = pose.rotation;

        self.composite = self.fixed_mass.combined(&moved);
        if let Some(inv) = self.composite.inertia_kg_m2.try_inverse() {
            self.inertia_inverse = inv;
        }
        let q = self.body.pose.rotation;
        let f = q * (self.platform_acceleration * moved.mass_kg);
        let lever = q * (moved.centre_m - self.composite.centre_m);
        self.relative_force_n = f;
        self.relative_moment_n_m =
            lever.cross(&f) + q * (moved.inertia_kg_m2 * self.platform_angular_acceleration);
    }

    /// Steps the chain cables by `h` to the cabin's drifted pose, the winches' new
    /// lengths and the wind at the step's end.
    fn step_chains(&mut self, h: f64) {
        let Some(chains) = self.chains.as_deref_mut() else {
            return;
        };
        let pose = self.body.pose;
        let wind = if self.wind_on {
            self.wind.velocity(self.ticks as f64 * self.servo_period_s)
        } else {
            Vector3::zeros()
        };
        let anchor_velocities = self
            .towers
            .as_ref()
            .map_or([Vector3::zeros(); CABLES], Towers::velocities_m_per_s);
        for (k, chain) in chains.iter_mut().enumerate() {
            let p = pose * self.cables.attachments_m[k];
            let ends = ChainEnds {
                cabin_m: p,
                cabin_m_per_s: self.body.point_velocity(&p),
                anchor_m: self.cables.anchors_m[k],
                anchor_m_per_s: anchor_velocities[k],
            };
            chain.step(h, &ends, self.free_unstretched_m[k], &wind);
        }
    }

    /// The chains' pulls on the cabin at `pose`.
    fn chain_state(chains: &[ChainCable; CABLES], pose: &Pose) -> CableState {
        let origin = Point3::from(pose.translation.vector);
        let mut state = CableState::empty();
        for (k, chain) in chains.iter().enumerate() {
            let point = chain.nodes_m().next().unwrap_or(origin);
            let force = chain.force_on_cabin_n();
            state.add(k, &origin, &point, &force);
            state.slack[k] = chain.is_slack();
            state.cabin_end_tension_n[k] = force.norm();
            state.anchor_tension_n[k] = chain.force_on_anchor_n().norm();
        }
        state
    }

    /// Forces at the present state; returns the accelerations.
    fn evaluate(&mut self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let pose = self.body.pose;
        self.cable_state = match self.chains.as_deref() {
            Some(chains) => Self::chain_state(chains, &pose),
            None => self.cables.evaluate(&pose, &self.free_unstretched_m),
        };
        // A chain's damping and drag act inside it.
        let quasi_static = self.chains.is_none();
        let origin = Point3::from(pose.translation.vector);
        let mut wrench = self.cable_state.wrench;
        let add = |w: &mut Wrench, at: &Point3<f64>, f: &Vector3<f64>| {
            let m = (at - origin).cross(f);
            *w += Wrench::new(f.x, f.y, f.z, m.x, m.y, m.z);
        };
        let wind = self.wind.velocity(t_s);
        for k in 0..CABLES {
            let p = self.cable_state.points_m[k];
            if let Some(damping) = self.quasi_static_damping_n(k) {
                add(&mut wrench, &p, &damping);
            }
            if quasi_static && self.wind_on {
                let chord = self.cables.anchors_m[k] - p;
                add(
                    &mut wrench,
                    &p,
                    &self.wind.cable_drag_at_cabin(&wind, &chord),
                );
            }
        }
        if self.wind_on {
            let cp = pose * CENTRE_OF_PRESSURE_M;
            let drag = self.wind.cabin_drag(&wind, &self.body.point_velocity(&cp));
            add(&mut wrench, &cp, &drag);
        }
        let gust = self.faults.gust_force_n(t_s);
        if gust != Vector3::zeros() {
            add(&mut wrench, &(pose * CENTRE_OF_PRESSURE_M), &gust);
        }
        let centre = pose * self.composite.centre_m;
        let weight = Vector3::new(0.0, 0.0, -self.composite.mass_kg * self.gravity);
        add(&mut wrench, &centre, &weight);
        let loads = Loads {
            wrench,
            relative_force_n: self.relative_force_n,
            relative_moment_n_m: self.relative_moment_n_m,
        };
        cabin::accelerations(&self.composite, &self.inertia_inverse, &self.body, &loads)
    }

    /// The damping force of quasi-static cable `k` on the cabin, `β·K·v` on its
    /// attachment's velocity relative to its anchor's, N; `None` on chains, without
    /// damping or when the cable is slack.
    fn quasi_static_damping_n(&self, k: usize) -> Option<Vector3<f64>> {
        let beta = self.dynamics.cable_damping_s;
        if self.chains.is_some() || beta <= 0.0 || self.cable_state.slack[k] {
            return None;
        }
        let p = self.cable_state.points_m[k];
        let velocity = match &self.towers {
            None => self.body.point_velocity(&p),
            Some(towers) => self.body.point_velocity(&p) - towers.velocities_m_per_s()[k],
        };
        Some(self.cable_state.jacobians[k] * velocity * beta)
    }

    /// Each free span's pull on its anchor (the tower top), global, N: a chain's last
    /// segment; a catenary's force on the cabin turned round (its horizontal part is
    /// the same at both ends; the vertical part differs by the cable's weight, which
    /// the rigid column carries), with its damping.
    fn anchor_pulls_n(&self) -> [Vector3<f64>; CABLES] {
        match self.chains.as_deref() {
            Some(chains) => std::array::from_fn(|k| chains[k].force_on_anchor_n()),
            None => std::array::from_fn(|k| {
                -(self.cable_state.forces_n[k] + self.quasi_static_damping_n(k).unwrap_or_default())
            }),
        }
    }

    /// The axial force each leg must put on the feed platform (N, positive pushing):
    /// the platform's weight and inertia in the cabin frame through `J⁻ᵀ`.
    fn platform_leg_loads(&self) -> Legs {
        let q = self.body.pose.rotation;
        let moved = self.platform_mass.transformed(&self.platform);
        let centre = self.body.pose * moved.centre_m;
        let gravity = Vector3::new(0.0, 0.0, -self.gravity);
        let accel = q.inverse() * (self.body.point_acceleration(&centre) - gravity)
            + self.platform_acceleration;
        let force = accel * moved.mass_kg;
        let alpha = self.body.body_angular_acceleration + self.platform_angular_acceleration;
        let lever = moved.centre_m - Point3::from(self.platform.translation.vector);
        let moment = lever.cross(&force) + moved.inertia_kg_m2 * alpha;
        let wrench = Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        self.jacobian_inverse.transpose() * wrench
    }

    /// The Stewart drives' executive filter gains, legs 1–6.
    pub fn servo_gains(&self) -> [feedtrack_control::executive::ServoGains; 6] {
        self.drives.servo_gains()
    }

    /// Changes the Stewart drives' executive filter gains at once (from the next servo
    /// sample), as a drive takes new gains: integrators and error history are kept.
    pub fn set_servo_gains(&mut self, gains: &[feedtrack_control::executive::ServoGains; 6]) {
        self.drives.set_servo_gains(gains);
    }

    /// Simulated time since the start, s (whole servo samples).
    pub fn time_s(&self) -> f64 {
        self.ticks as f64 * self.servo_period_s
    }

    /// The leg lengths the drives' encoders report, m (8192 counts per 5 mm from the
    /// homing position at the stroke's centre).
    /// An injected encoder loss shows here: NaN, or the frozen reading.
    pub fn leg_feedback(&self) -> Legs {
        let mut legs = self.drives.feedback();
        for i in 0..6 {
            match self.effects.encoder[i] {
                Some(EncoderFailure::NotANumber) => legs[i] = f64::NAN,
                Some(EncoderFailure::Frozen) => {
                    legs[i] = self.frozen_encoder_m[i].unwrap_or(legs[i]);
                }
                None => {}
            }
        }
        legs
    }

    /// The newest tracker sample delivered by now (its `t_s` is when it was measured),
    /// or `None` if none has arrived since the last call.
    pub fn take_tracker_sample(&mut self) -> Option<CabinSample> {
        if self.measurement_relay.passes_through() {
            self.tracker.take(self.time_s())
        } else {
            self.measurement_relay.take(self.time_s()).map(|(_, s)| s)
        }
    }

    /// The true cabin pose (cabin frame → global).
    pub fn cabin_true(&self) -> Pose {
        self.body.pose
    }

    /// The true feed-platform pose (platform frame → global).
    pub fn feed_true(&self) -> Pose {
        self.body.pose * self.platform
    }

    /// Tension of each cable at the cabin end, N.
    pub fn cable_tensions_n(&self) -> Legs {
        Legs::from_fn(|k, _| self.cable_state.cabin_end_tension_n[k])
    }

    /// Tension of each cable at its anchor (the winch load), N.
    pub fn anchor_tensions_n(&self) -> Legs {
        Legs::from_fn(|k, _| self.cable_state.anchor_tension_n[k])
    }

    /// Each chain cable's nodes, global, m, from the cabin end to the anchor; `None`
    /// when the cables are quasi-static catenaries.
    pub fn cable_nodes_m(&self, cable: usize) -> Option<impl Iterator<Item = Point3<f64>> + '_> {
        self.chains.as_deref().map(|c| c[cable].nodes_m())
    }

    /// The true unstretched length of each free span (anchor to attachment), m.
    pub fn cable_unstretched_m(&self) -> Legs {
        Legs::from_fn(|k, _| self.free_unstretched_m[k])
    }

    /// Speed of each winch's cable, m/s (positive paying out).
    pub fn winch_speeds_m_per_s(&self) -> Legs {
        let v = self.winches.speeds_m_per_s();
        Legs::from_fn(|k, _| v[k])
    }

    /// Velocity of the cabin-frame origin, global, m/s.
    pub fn cabin_velocity_m_per_s(&self) -> Vector3<f64> {
        self.body.velocity_m_per_s
    }

    /// Angular velocity of the cabin, global axes, rad/s.
    pub fn cabin_angular_velocity_rad_per_s(&self) -> Vector3<f64> {
        self.body.angular_velocity()
    }

    /// Mass of cabin and Stewart platform together, kg, and their centre of mass in the
    /// cabin frame at the platform's present pose, m.
    pub fn centre_of_mass(&self) -> (f64, Point3<f64>) {
        (self.composite.mass_kg, self.composite.centre_m)
    }

    /// How far each tower top stands from where it stands unloaded, global, m (zero
    /// for rigid towers).
    pub fn anchor_displacements_m(&self) -> [Vector3<f64>; CABLES] {
        self.towers
            .as_ref()
            .map_or([Vector3::zeros(); CABLES], Towers::displacements_m)
    }

    /// Each free span's pull on its tower top at the last evaluation, global, N.
    pub fn anchor_pulls_on_towers_n(&self) -> [Vector3<f64>; CABLES] {
        self.anchor_pulls_n()
    }

    /// The command each Stewart drive holds, m: the last the controller gave it, after
    /// any stage of the chain of computers and the drives' command grid.
    pub fn leg_commands_held_m(&self) -> Legs {
        self.drives.held_command()
    }

    /// True joint-to-joint leg lengths, m (what the encoders cannot quite see).
    pub fn leg_lengths_true_m(&self) -> Legs {
        self.drives.lengths()
    }

    /// Leg speeds, m/s.
    pub fn leg_speeds_m_per_s(&self) -> Legs {
        self.drives.speeds()
    }

    /// Thrust of each drive at its last servo sample, N.
    pub fn leg_thrusts_n(&self) -> Legs {
        self.drives.thrusts()
    }

    /// Tracker samples taken and lost since the start.
    pub fn tracker_counts(&self) -> (u64, u64) {
        (self.tracker.taken, self.tracker.lost)
    }

    /// Kinetic plus gravitational energy of cabin and platform plus the cables' strain
    /// and own gravitational energy, J (heights from z = 0), with the strain energy of
    /// the leads down the towers. Conserved when damping and wind are off and winches
    /// and legs stand still.
    pub fn mechanical_energy_j(&self) -> f64 {
        let centre = self.body.pose * self.composite.centre_m;
        let ea = self.cables.cable.axial_stiffness_n;
        let leads: f64 = (0..CABLES)
            .map(|k| {
                let t = self.cable_state.anchor_tension_n[k];
                self.tower_lead_m / (1.0 + t / ea) * t * t / (2.0 * ea)
            })
            .sum();
        let cables = match self.chains.as_deref() {
            Some(chains) => chains
                .iter()
                .map(|c| c.kinetic_energy_j() + c.potential_energy_j())
                .sum(),
            None => self.cables.energy_j(&self.cable_state),
        };
        let towers = self.towers.as_ref().map_or(0.0, Towers::energy_j);
        cabin::kinetic_energy_j(&self.composite, &self.body)
            + self.composite.mass_kg * self.gravity * centre.z
            + cables
            + leads
            + towers
    }

    /// Natural frequencies of the cabin's small oscillations about its present pose, Hz,
    /// lowest first: the cables' stiffness (with the weight's, the towers' leads and
    /// tops in series) over the composite's inertia, undamped, legs locked.
    pub fn linear_modes_hz(&self) -> [f64; 6] {
        let pose = self.body.pose;
        let origin = Point3::from(pose.translation.vector);
        // Chains or not, the cabin's modes are those on the cables' quasi-static
        // stiffness: the catenaries through the same ends.
        let mut quasi_static = match self.chains {
            Some(_) => self
                .cables
                .clone()
                .evaluate(&pose, &self.free_unstretched_m),
            None => self.cable_state,
        };
        // The leads down the towers in series with the free spans (`free = paid −
        // lead/(1 + T/EA)` at every step).
        if self.tower_lead_m > 0.0 {
            for k in 0..CABLES {
                if let Some(j) = self.cables.jacobian_with_lead(
                    &quasi_static,
                    k,
                    self.free_unstretched_m[k],
                    self.tower_lead_m,
                ) {
                    quasi_static.jacobians[k] = j;
                }
            }
        }
        // Compliant towers as massless springs in series with their cables: the
        // cabin's modes where the towers' own are far above them.
        if let Some(towers) = &self.towers {
            for j in quasi_static.jacobians.iter_mut() {
                *j = towers.in_series(j);
            }
        }
        let mut stiffness = -crate::cables::wrench_jacobian(&quasi_static, &origin);
        let weight = Vector3::new(0.0, 0.0, -self.composite.mass_kg * self.gravity);
        let c = pose.rotation * self.composite.centre_m.coords;
        let gravity_block = crate::cables::skew(&weight) * crate::cables::skew(&c);
        let mut k33 = stiffness.fixed_view_mut::<3, 3>(3, 3);
        k33 -= gravity_block;
        // Spatial inertia about the cabin origin in global axes, for the twist
        // [velocity of the origin; angular velocity].
        let m = self.composite.mass_kg;
        let r = pose.rotation.to_rotation_matrix();
        let inertia = r.matrix() * self.composite.inertia_kg_m2 * r.matrix().transpose();
        let cx = crate::cables::skew(&c);
        let mut mass = Matrix6::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mass.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-cx * m));
        mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&(cx * m));
        mass.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(inertia - cx * cx * m));
        let stiffness = (stiffness + stiffness.transpose()) * 0.5;
        let Some(chol) = mass.cholesky() else {
            return [f64::NAN; 6];
        };
        let l_inv = chol.l().try_inverse().unwrap_or_else(Matrix6::zeros);
        let a = l_inv * stiffness * l_inv.transpose();
        let eig = ((a + a.transpose()) * 0.5).symmetric_eigenvalues();
        let mut f: [f64; 6] =
            std::array::from_fn(|i| eig[i].max(0.0).sqrt() / std::f64::consts::TAU);
        f.sort_by(f64::total_cmp);
        f
    }

    /// Moves the cabin by `translation_m` (m, global) and turns it by the rotation
    /// vector `rotation_rad` (rad, global) without changing anything else, for tests
    /// and what-if runs; the cables follow at the next step.
    pub fn displace_cabin(&mut self, translation_m: &Vector3<f64>, rotation_rad: &Vector3<f64>) {
        self.body.pose.translation.vector += translation_m;
        self.body.pose.rotation =
            UnitQuaternion::from_scaled_axis(*rotation_rad) * self.body.pose.rotation;
        // The warm starts are for the old spans; a jump of millimetres is outside them.
        self.cables.forget();
        let pose = self.body.pose;
        if let Some(chains) = self.chains.as_deref_mut() {
            for (k, chain) in chains.iter_mut().enumerate() {
                // A chain that cannot settle keeps its shifted shape and swings from
                // there; settling only fails for a jump that leaves a cable slack.
                let _ = chain.move_cabin_end(&(pose * self.cables.attachments_m[k]));
            }
        }
        let t = self.time_s();
        let (a, alpha) = self.evaluate(t);
        cabin::kick(&mut self.body, 0.0, a, alpha);
    }
}

/// The cabin at rest on its true cables, from `guess`: on the quasi-static catenaries,
/// or, when the profile asks for chains, on chains settled through the catenaries'
/// attachment points. A chain pulls a little differently from its catenary (by its
/// discretisation, of order 1/n², and the steady drag along it), so that difference is
/// added to each catenary's pull and the cabin balanced again, until the chains
/// themselves balance it.
#[allow(clippy::too_many_arguments, reason = "the start's parts, each once")]
fn settle(
    config: &PlantConfig,
    cables: &mut Cables,
    towers: Option<&mut Towers>,
    guess: &Pose,
    free: &[f64; CABLES],
    composite: &MassProperties,
    wind: &Wind,
    steady_drag: &Vector3<f64>,
) -> Result<(Pose, CableState, Option<Chains>), PlantError> {
    const ROUNDS: u32 = 10;
    let g = config.gravity_m_per_s2;
    fn extra<'a>(
        drag: &'a Vector3<f64>,
        offsets: &'a [Vector3<f64>; CABLES],
    ) -> equilibrium::Extra<'a> {
        equilibrium::Extra {
            force_n: drag,
            at_m: &CENTRE_OF_PRESSURE_M,
            cable_offsets_n: offsets,
        }
    }
    let mut offsets = [Vector3::zeros(); CABLES];
    let (mut pose, mut state) = equilibrium::solve(
        cables,
        guess,
        free,
        composite,
        g,
        &extra(steady_drag, &offsets),
    )?;
    if let Some(towers) = towers {
        // The tops lean under their cables' pull, which moves the anchors and so the
        // pull and the cabin: a Newton step on each top, the cabin balanced again,
        // until the tops move by less than a nanometre.
        const LEANS: u32 = 50;
        let mut moved = f64::INFINITY;
        for _ in 0..LEANS {
            let pulls: [Vector3<f64>; CABLES] = std::array::from_fn(|k| -state.forces_n[k]);
            moved = towers.lean(&pulls, &state.jacobians);
            cables.anchors_m = towers.anchors_m();
            (pose, state) = equilibrium::solve(
                cables,
                &pose,
                free,
                composite,
                g,
                &extra(steady_drag, &offsets),
            )?;
            if moved < 1e-9 {
                break;
            }
        }
        if moved >= 1e-9 {
            return Err(PlantError::NoEquilibrium {
                iterations: LEANS,
                residual: moved,
            });
        }
    }
    let segments = config.dynamics.cable_segments;
    if segments == 0 {
        return Ok((pose, state, None));
    }
    let w = &config.wind;
    let props = ChainProperties {
        axial_stiffness_n: cables.cable.axial_stiffness_n,
        mass_per_length_kg_per_m: cables.cable.weight_per_length_n_per_m / g,
        damping_s: config.dynamics.cable_damping_s,
        gravity_m_per_s2: g,
        drag_kg_per_m2: 0.5 * w.air_density_kg_per_m3 * w.cable_drag * w.cable_diameter_m,
    };
    let mean_wind = wind.mean();
    let mut residual = f64::INFINITY;
    for _ in 0..ROUNDS {
        let mut chains = Vec::with_capacity(CABLES);
        for k in 0..CABLES {
            let chain = ChainCable::at_rest(
                props,
                segments,
                &state.points_m[k],
                &cables.anchors_m[k],
                free[k],
                &mean_wind,
            )
            .map_err(PlantError::Chain)?;
            chains.push(chain);
        }
        let chains: Chains = chains
            .into_boxed_slice()
            .try_into()
            .expect("one chain per cable");
        let on_chains = Plant::chain_state(&chains, &pose);
        // `state`'s forces are the bare catenaries' at `pose`: with these offsets the
        // static wrench is the chains' own, plus the weight and the cabin's drag.
        offsets = std::array::from_fn(|k| on_chains.forces_n[k] - state.forces_n[k]);
        let (balance, _) = equilibrium::static_wrench(
            cables,
            &pose,
            free,
            composite,
            g,
            &extra(steady_drag, &offsets),
        );
        residual = balance.amax();
        if residual <= equilibrium::TOLERANCE {
            return Ok((pose, on_chains, Some(chains)));
        }
        // The solve's state has the offsets in its wrench only: its forces are the bare
        // catenaries' at the new pose, as the next round wants them.
        (pose, state) = equilibrium::solve(
            cables,
            &pose,
            free,
            composite,
            g,
            &extra(steady_drag, &offsets),
        )?;
    }
    Err(PlantError::NoEquilibrium {
        iterations: ROUNDS,
        residual,
    })
}
