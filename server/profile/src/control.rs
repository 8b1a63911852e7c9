//! The profile as the control core's configuration.

use super::*;

impl Profile {
    /// The `[stewart]` section as the control core's dimensions; `None` for an unknown
    /// pairing name.
    pub fn stewart_config(&self) -> Option<StewartConfig> {
        let st = &self.stewart;
        Some(StewartConfig {
            base_radius_m: st.base_radius_m,
            base_pair_spread_rad: st.base_pair_spread_deg.to_radians(),
            platform_radius_m: st.platform_radius_m,
            platform_pair_spread_rad: st.platform_pair_spread_deg.to_radians(),
            pairing: Pairing::from_name(&st.pairing)?,
            home_z_m: st.home_z_m,
            stroke_m: st.stroke_m,
            workspace_radius_m: st.workspace_radius_m,
            task_tilt_rad: st.task_tilt_deg.to_radians(),
            leg_diameter_m: st.leg_diameter_mm * 1e-3,
            min_clearance_m: st.min_clearance_mm * 1e-3,
            universal_joint_limit_rad: st.universal_joint_limit_deg.to_radians(),
            spherical_joint_limit_rad: st.spherical_joint_limit_deg.to_radians(),
        })
    }

    /// The `[workspace]` and `[tracker]` sections, with the cable's diameter and the
    /// cabin's shell, as the control core's workspace limits.
    pub fn workspace_limits(&self) -> WorkspaceLimits {
        let ws = &self.workspace;
        WorkspaceLimits {
            min_tension_n: ws.min_tension_n,
            max_tension_n: ws.max_tension_n,
            cable_diameter_m: self.cables.diameter_mm * 1e-3,
            cable_clearance_m: ws.cable_clearance_mm * 1e-3,
            shared_attachment_angle_rad: ws.shared_attachment_angle_deg.to_radians(),
            shell_radius_m: self.cabin.shell_radius_m,
            shell_angle_rad: ws.shell_angle_deg.to_radians(),
            tracker_station_m: Point3::from(self.tracker.station_m),
            tracker_range_m: self.tracker.rated_range_m,
            max_zenith_rad: ws.max_zenith_deg.to_radians(),
        }
    }

    /// The profile as the control core's configuration. Call after [`Profile::problems`]
    /// came back empty; it refuses what the core would.
    pub fn controller_config(&self) -> anyhow::Result<ControllerConfig> {
        let st = &self.stewart;
        let stewart = self
            .stewart_config()
            .ok_or_else(|| anyhow::anyhow!("unknown pairing {:?}", st.pairing))?;
        let home_length = Stewart::new(&stewart).home_length_m;
        let lim = &self.limits;
        let limits = LimitsConfig::new(
            home_length - st.stroke_m / 2.0,
            home_length + st.stroke_m / 2.0,
            lim.max_velocity_mm_s * 1e-3,
            lim.max_acceleration_m_s2,
            lim.stroke_fault_margin_mm * 1e-3,
        )
        .map_err(|e| anyhow::anyhow!("limits: {e}"))?;
        let c = &self.cables;
        let cables = CableRobot {
            geometry: CableRobotGeometry::crossed_rings(
                c.tower_radius_m,
                c.anchor_height_m,
                c.attachment_rings_m
                    .map(|[radius, height]| (radius, height)),
            ),
            cable: ElasticCable::steel_wire_rope(
                c.linear_density_kg_m,
                c.modulus_gpa * 1e9,
                STANDARD_GRAVITY_M_PER_S2,
            ),
            load: CabinLoad {
                cabin_mass_kg: self.cabin.mass_kg,
                cabin_centre_of_mass_m: Point3::new(0.0, 0.0, self.cabin.centre_of_mass_height_m),
                platform_mass_kg: self.cabin.platform_mass_kg,
                platform_centre_of_mass_m: Point3::new(0.0, 0.0, st.home_z_m),
                gravity_m_per_s2: STANDARD_GRAVITY_M_PER_S2,
            },
            ..CableRobot::fifty_metre_model()
        };
        let pr = &self.predictor;
        let h = 1.0 / pr.tracker_rate_hz;
        let td = |delta, factor: f64| {
            TdParams::new(h, factor * h, delta).map_err(|e| anyhow::anyhow!("predictor: {e}"))
        };
        let mut geometry = HexapodGeometry::crossed_pairs(
            pr.suppositional_base_radius_m,
            0.0,
            pr.suppositional_base_pair_spread_deg.to_radians(),
            pr.suppositional_platform_radius_m,
            pr.suppositional_platform_pair_spread_deg.to_radians(),
        );
        for b in &mut geometry.base {
            b.z = pr.suppositional_base_height_m;
        }
        let paper_predictor = PaperPredictorConfig {
            geometry,
            length_td: td(pr.length_delta_m_s2, pr.length_filter_factor_samples)?,
            rate_td: td(pr.rate_delta_m_s3, pr.rate_filter_factor_samples)?,
            max_gap_s: pr.max_gap_ms * 1e-3,
            ..PaperPredictorConfig::default()
        };
        let kalman_predictor = KalmanPredictorConfig {
            geometry,
            measurement_sigma_m: pr.kalman_measurement_sigma_um / 1e6,
            jerk_density_m2_s5: pr.kalman_jerk_density_m2_s5,
            max_gap_s: pr.max_gap_ms * 1e-3,
            ..KalmanPredictorConfig::default()
        };
        let sup = &self.supervisor;
        let gains = |g: GainsSection| Gains {
            kp: g.kp,
            ki: g.ki_per_s,
            kd: g.kd_s,
        };
        let supervisor = AipidConfig {
            enabled: sup.enabled,
            initial: sup.initial.per_leg().map(gains),
            min: gains(sup.min),
            max: gains(sup.max),
            gamma: sup.gamma_per_s,
            epsilon: (sup.epsilon_mm * 1e-3).powi(2),
            time_scale: sup.time_scale_s,
            leakage: sup.leakage_per_s,
            integral_limit: sup.integral_limit_mm_s * 1e-3,
            derivative_time_constant: sup.derivative_filter_ms * 1e-3,
            max_correction: sup.max_correction_mm * 1e-3,
        };
        supervisor
            .validate()
            .map_err(|e| anyhow::anyhow!("supervisor: {e}"))?;
        let ctl = &self.control;
        let predictor = PredictorKind::from_name(&ctl.predictor)
            .ok_or_else(|| anyhow::anyhow!("unknown predictor {:?}", ctl.predictor))?;
        Ok(ControllerConfig {
            period_s: 1.0 / ctl.rate_hz,
            stewart,
            predictor,
            paper_predictor,
            kalman_predictor,
            extra_horizon_s: ctl.extra_horizon_ms * 1e-3,
            supervisor,
            limits,
            workspace_margin_m: lim.workspace_margin_mm * 1e-3,
            cables,
            sag_compensation: c.sag_compensation,
            cable_decimation: (ctl.rate_hz / c.command_rate_hz).round().max(1.0) as u32,
            macro_gain_per_s: ctl.macro_gain_per_s,
            macro_correction_limit_m: ctl.macro_correction_limit_mm * 1e-3,
            tracker_timeout_s: ctl.tracker_timeout_ms * 1e-3,
            interlocks: self.interlock_config(),
            workspace: self.workspace_limits(),
        })
    }
}
