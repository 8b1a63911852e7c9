use super::*;

#[test]
fn the_shipped_profile_is_the_control_cores_field_model() {
    let profile = Profile::default_sim();
    assert!(profile.problems().is_empty(), "{:?}", profile.problems());
    let f = profile.controller_config().unwrap();
    let b = ControllerConfig::fifty_metre_model();
    // Unit conversions (mm → m, deg → rad) may round the last bit.
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-12);
    assert!(close(f.period_s, b.period_s));
    assert_eq!(f.predictor, b.predictor);
    assert!(close(
        f.stewart.base_pair_spread_rad,
        b.stewart.base_pair_spread_rad
    ));
    assert!(close(
        f.stewart.platform_pair_spread_rad,
        b.stewart.platform_pair_spread_rad
    ));
    assert_eq!(
        (
            f.stewart.base_radius_m,
            f.stewart.home_z_m,
            f.stewart.stroke_m
        ),
        (
            b.stewart.base_radius_m,
            b.stewart.home_z_m,
            b.stewart.stroke_m
        )
    );
    for (x, y) in [
        (f.limits.min_length(), b.limits.min_length()),
        (f.limits.max_length(), b.limits.max_length()),
        (f.limits.max_velocity(), b.limits.max_velocity()),
        (f.limits.max_acceleration(), b.limits.max_acceleration()),
        (f.limits.fault_margin(), b.limits.fault_margin()),
        (f.workspace_margin_m, b.workspace_margin_m),
        (f.macro_gain_per_s, b.macro_gain_per_s),
        (f.macro_correction_limit_m, b.macro_correction_limit_m),
        (f.tracker_timeout_s, b.tracker_timeout_s),
        (f.supervisor.epsilon, b.supervisor.epsilon),
        (f.supervisor.max_correction, b.supervisor.max_correction),
        (f.supervisor.integral_limit, b.supervisor.integral_limit),
        (
            f.supervisor.derivative_time_constant,
            b.supervisor.derivative_time_constant,
        ),
        (f.paper_predictor.max_gap_s, b.paper_predictor.max_gap_s),
        (
            f.paper_predictor.length_td.h0(),
            b.paper_predictor.length_td.h0(),
        ),
        (
            f.paper_predictor.rate_td.delta(),
            b.paper_predictor.rate_td.delta(),
        ),
    ] {
        assert!(close(x, y), "{x} vs {y}");
    }
    assert_eq!(f.cable_decimation, b.cable_decimation);
    assert_eq!(f.sag_compensation, b.sag_compensation);
    assert_eq!(f.cables.geometry, b.cables.geometry);
    assert!(close(
        f.cables.cable.axial_stiffness_n,
        b.cables.cable.axial_stiffness_n
    ));
    assert_eq!(f.cables.load, b.cables.load);
    assert_eq!(
        (
            f.supervisor.initial,
            f.supervisor.min,
            f.supervisor.max,
            f.supervisor.gamma
        ),
        (
            b.supervisor.initial,
            b.supervisor.min,
            b.supervisor.max,
            b.supervisor.gamma
        )
    );
    assert_eq!(f.paper_predictor.geometry, b.paper_predictor.geometry);
    assert_eq!(f.kalman_predictor.geometry, b.kalman_predictor.geometry);
    assert!(close(
        f.kalman_predictor.measurement_sigma_m,
        b.kalman_predictor.measurement_sigma_m
    ));
    assert!(close(
        f.kalman_predictor.jerk_density_m2_s5,
        b.kalman_predictor.jerk_density_m2_s5
    ));
    assert_eq!(f.stewart.pairing, b.stewart.pairing);
    for (x, y) in [
        (f.stewart.task_tilt_rad, b.stewart.task_tilt_rad),
        (f.stewart.leg_diameter_m, b.stewart.leg_diameter_m),
        (f.stewart.min_clearance_m, b.stewart.min_clearance_m),
        (
            f.stewart.universal_joint_limit_rad,
            b.stewart.universal_joint_limit_rad,
        ),
        (
            f.stewart.spherical_joint_limit_rad,
            b.stewart.spherical_joint_limit_rad,
        ),
        (f.workspace.min_tension_n, b.workspace.min_tension_n),
        (f.workspace.max_tension_n, b.workspace.max_tension_n),
        (f.workspace.cable_diameter_m, b.workspace.cable_diameter_m),
        (f.workspace.cable_clearance_m, b.workspace.cable_clearance_m),
        (
            f.workspace.shared_attachment_angle_rad,
            b.workspace.shared_attachment_angle_rad,
        ),
        (f.workspace.shell_radius_m, b.workspace.shell_radius_m),
        (f.workspace.shell_angle_rad, b.workspace.shell_angle_rad),
        (f.workspace.tracker_range_m, b.workspace.tracker_range_m),
        (f.workspace.max_zenith_rad, b.workspace.max_zenith_rad),
    ] {
        assert!(close(x, y), "{x} vs {y}");
    }
    assert_eq!(f.workspace.tracker_station_m, b.workspace.tracker_station_m);
    assert_eq!(profile.site(), Site::fast_50m());
}

/// Relative closeness for values that went through a unit conversion.
fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-12 * y.abs().max(1e-12)
}

fn assert_close(name: &str, x: &[f64], y: &[f64]) {
    assert_eq!(x.len(), y.len(), "{name}");
    for (a, b) in x.iter().zip(y) {
        assert!(close(*a, *b), "{name}: {x:?} vs {y:?}");
    }
}

#[test]
fn the_shipped_profile_is_the_simulators_field_model() {
    let profile = Profile::default_sim();
    let controller = profile.controller_config().unwrap();
    let f = profile.plant_config().unwrap();
    let b = PlantConfig::fifty_metre_model();
    // The plant's models are the controller's, exactly.
    assert_eq!(f.model, controller.cables);
    assert_eq!(f.stewart, controller.stewart);
    // Destructured so that a new field of the plant's configuration fails to compile
    // here until the profile maps it.
    let PlantConfig {
        model,
        calibration,
        cabin,
        stewart,
        platform,
        actuators,
        winches,
        wind,
        tracker,
        dynamics,
        faults,
        gravity_m_per_s2,
    } = f;
    assert_eq!(model.geometry, b.model.geometry);
    assert_eq!(model.load, b.model.load);
    assert_close(
        "model.cable",
        &[
            model.cable.axial_stiffness_n,
            model.cable.weight_per_length_n_per_m,
        ],
        &[
            b.model.cable.axial_stiffness_n,
            b.model.cable.weight_per_length_n_per_m,
        ],
    );
    assert_eq!(
        CableRobot {
            cable: b.model.cable,
            ..model
        },
        b.model
    );
    assert_eq!(gravity_m_per_s2, b.gravity_m_per_s2);
    // The shipped profile schedules no fault.
    assert_eq!(faults, b.faults);
    assert_close(
        "stewart",
        &[
            stewart.base_radius_m,
            stewart.base_pair_spread_rad,
            stewart.platform_radius_m,
            stewart.platform_pair_spread_rad,
            stewart.home_z_m,
            stewart.stroke_m,
            stewart.workspace_radius_m,
        ],
        &[
            b.stewart.base_radius_m,
            b.stewart.base_pair_spread_rad,
            b.stewart.platform_radius_m,
            b.stewart.platform_pair_spread_rad,
            b.stewart.home_z_m,
            b.stewart.stroke_m,
            b.stewart.workspace_radius_m,
        ],
    );

    let Calibration {
        cable_modulus_ratio,
        cable_weight_ratio,
        drum_radius_ratio,
        cable_zero_offset_m,
        anchor_offset_m,
        attachment_offset_m,
        tower_lead_m,
        stewart_base_offset_m,
        stewart_platform_offset_m,
    } = calibration;
    let bc = &b.calibration;
    assert_eq!(
        (
            cable_modulus_ratio,
            cable_weight_ratio,
            drum_radius_ratio,
            tower_lead_m
        ),
        (
            bc.cable_modulus_ratio,
            bc.cable_weight_ratio,
            bc.drum_radius_ratio,
            bc.tower_lead_m
        )
    );
    assert_close(
        "cable_zero_offset",
        &cable_zero_offset_m,
        &bc.cable_zero_offset_m,
    );
    let flat = |v: &[Vector3<f64>; 6]| v.iter().flat_map(|x| x.iter().copied()).collect::<Vec<_>>();
    for (name, x, y) in [
        ("anchor_offset", &anchor_offset_m, &bc.anchor_offset_m),
        (
            "attachment_offset",
            &attachment_offset_m,
            &bc.attachment_offset_m,
        ),
        (
            "stewart_base_offset",
            &stewart_base_offset_m,
            &bc.stewart_base_offset_m,
        ),
        (
            "stewart_platform_offset",
            &stewart_platform_offset_m,
            &bc.stewart_platform_offset_m,
        ),
    ] {
        assert_close(name, &flat(x), &flat(y));
    }

    let CabinBody {
        mass_kg,
        centre_of_mass_m,
        inertia_kg_m2,
    } = cabin;
    assert_eq!(mass_kg, b.cabin.mass_kg);
    assert_close(
        "cabin.centre_of_mass",
        centre_of_mass_m.coords.as_slice(),
        b.cabin.centre_of_mass_m.coords.as_slice(),
    );
    assert_close(
        "cabin.inertia",
        inertia_kg_m2.as_slice(),
        b.cabin.inertia_kg_m2.as_slice(),
    );

    let PlatformBody {
        leg_mass_kg,
        plate_mass_kg,
        plate_centre_of_mass_m,
        plate_inertia_kg_m2,
    } = platform;
    // Each leg's mass is what the plate leaves of the gross mass: arithmetic rounds.
    assert_eq!(plate_mass_kg, b.platform.plate_mass_kg);
    assert_close(
        "platform",
        &[leg_mass_kg, platform.gross_mass_kg()],
        &[b.platform.leg_mass_kg, b.platform.gross_mass_kg()],
    );
    assert_close(
        "platform.plate_centre_of_mass",
        plate_centre_of_mass_m.coords.as_slice(),
        b.platform.plate_centre_of_mass_m.coords.as_slice(),
    );
    assert_close(
        "platform.plate_inertia",
        plate_inertia_kg_m2.as_slice(),
        b.platform.plate_inertia_kg_m2.as_slice(),
    );

    let ActuatorConfig {
        reflected_mass_kg,
        viscous_friction_n_s_per_m,
        coulomb_friction_n,
        stroke_m,
        max_speed_m_per_s,
        counts_per_metre,
        lead_error_m,
        lead_m,
        scaling,
        gains,
    } = actuators;
    let ba = &b.actuators;
    assert_close(
        "actuators",
        &[
            reflected_mass_kg,
            viscous_friction_n_s_per_m,
            coulomb_friction_n,
            stroke_m,
            max_speed_m_per_s,
            counts_per_metre,
            lead_error_m,
            lead_m,
        ],
        &[
            ba.reflected_mass_kg,
            ba.viscous_friction_n_s_per_m,
            ba.coulomb_friction_n,
            ba.stroke_m,
            ba.max_speed_m_per_s,
            ba.counts_per_metre,
            ba.lead_error_m,
            ba.lead_m,
        ],
    );
    let ServoScaling {
        counts_per_metre,
        newtons_per_dac,
        period,
        output_gain,
        integrator_shift,
        integrator_limit,
    } = scaling;
    let bs = &ba.scaling;
    assert!(close(counts_per_metre, bs.counts_per_metre));
    assert_eq!(
        (
            newtons_per_dac,
            period,
            output_gain,
            integrator_shift,
            integrator_limit
        ),
        (
            bs.newtons_per_dac,
            bs.period,
            bs.output_gain,
            bs.integrator_shift,
            bs.integrator_limit
        )
    );
    for (g, h) in gains.iter().zip(&ba.gains) {
        let ServoGains {
            kp,
            ki,
            kd,
            kvff,
            kaff,
        } = *g;
        assert_eq!((kp, ki, kd), (h.kp, h.ki, h.kd));
        assert_close("feed-forward", &[kvff, kaff], &[h.kvff, h.kaff]);
    }

    let WinchConfig {
        model_drum_radius_m,
        gear_ratio,
        encoder_lines_per_rev,
        quadrature,
        max_motor_rpm,
        position_gain_per_s,
        velocity_feed_forward,
        velocity_time_constant_s,
        max_acceleration_m_per_s2,
    } = winches;
    let bw = &b.winches;
    assert_close(
        "winches",
        &[
            model_drum_radius_m,
            gear_ratio,
            encoder_lines_per_rev,
            quadrature,
            max_motor_rpm,
            position_gain_per_s,
            velocity_feed_forward,
            velocity_time_constant_s,
            max_acceleration_m_per_s2,
        ],
        &[
            bw.model_drum_radius_m,
            bw.gear_ratio,
            bw.encoder_lines_per_rev,
            bw.quadrature,
            bw.max_motor_rpm,
            bw.position_gain_per_s,
            bw.velocity_feed_forward,
            bw.velocity_time_constant_s,
            bw.max_acceleration_m_per_s2,
        ],
    );

    let WindConfig {
        mean_speed_m_per_s,
        direction_rad,
        turbulence_intensity,
        length_scale_m,
        gust,
        air_density_kg_per_m3,
        cabin_drag_horizontal,
        cabin_area_horizontal_m2,
        cabin_drag_vertical,
        cabin_area_vertical_m2,
        cable_drag,
        cable_diameter_m,
    } = wind;
    let bw = &b.wind;
    assert_eq!(gust, bw.gust);
    assert_eq!(direction_rad, bw.direction_rad);
    assert_close(
        "wind",
        &[
            mean_speed_m_per_s,
            turbulence_intensity,
            length_scale_m,
            air_density_kg_per_m3,
            cabin_drag_horizontal,
            cabin_area_horizontal_m2,
            cabin_drag_vertical,
            cabin_area_vertical_m2,
            cable_drag,
            cable_diameter_m,
        ],
        &[
            bw.mean_speed_m_per_s,
            bw.turbulence_intensity,
            bw.length_scale_m,
            bw.air_density_kg_per_m3,
            bw.cabin_drag_horizontal,
            bw.cabin_area_horizontal_m2,
            bw.cabin_drag_vertical,
            bw.cabin_area_vertical_m2,
            bw.cable_drag,
            bw.cable_diameter_m,
        ],
    );

    let TrackerConfig {
        rate_hz,
        latency_s,
        station_m,
        rated_range_m,
        lateral_sigma_per_m,
        range_sigma_m,
        angle_sigma_rad,
        dropout_probability,
    } = tracker;
    let bt = &b.tracker;
    assert_eq!(station_m, bt.station_m);
    assert_eq!(rated_range_m, bt.rated_range_m);
    assert_close(
        "tracker",
        &[
            rate_hz,
            latency_s,
            lateral_sigma_per_m,
            range_sigma_m,
            angle_sigma_rad,
            dropout_probability,
        ],
        &[
            bt.rate_hz,
            bt.latency_s,
            bt.lateral_sigma_per_m,
            bt.range_sigma_m,
            bt.angle_sigma_rad,
            bt.dropout_probability,
        ],
    );

    let DynamicsConfig {
        cable_damping_s,
        max_substep_s,
        catenary,
    } = dynamics;
    assert_close(
        "dynamics",
        &[cable_damping_s, max_substep_s],
        &[b.dynamics.cable_damping_s, b.dynamics.max_substep_s],
    );
    assert_eq!(catenary, b.dynamics.catenary);
    // With the conversions as written the field model comes out bit for bit, so the
    // default runs are those of `PlantConfig::fifty_metre_model`.
    assert_eq!(f, b);
}

#[test]
fn bad_sim_keys_are_named_by_their_path() {
    let mut p = Profile::default_sim();
    let sim = p.sim.as_mut().unwrap();
    sim.calibration.cable_modulus_ratio = 0.0;
    sim.calibration.anchor_offset_mm[2][1] = f64::INFINITY;
    sim.actuators.kd[4] = -1.0;
    sim.winches.velocity_time_constant_ms = f64::NAN;
    sim.wind.turbulence_intensity = 1.5;
    sim.tracker.dropout_probability = 1.0;
    sim.platform.plate_mass_kg = 40.0; // more than the whole 37.3 kg platform
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    for key in [
        "sim.calibration.cable_modulus_ratio",
        "sim.calibration.anchor_offset_mm[2][1]",
        "sim.actuators.kd[4]",
        "sim.winches.velocity_time_constant_ms",
        "sim.wind.turbulence_intensity",
        "sim.tracker.dropout_probability",
        "sim.platform.plate_mass_kg",
    ] {
        assert!(
            paths.iter().any(|x| x == key),
            "{key} missing from {paths:?}"
        );
    }
    assert_eq!(paths.len(), 7, "{paths:?}");

    // A cabin centre of mass the shell-on-floor body cannot have.
    let mut p = Profile::default_sim();
    p.cabin.shell_radius_m = 0.09;
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    assert_eq!(paths, ["cabin.centre_of_mass_height_m"]);
}

#[test]
fn the_shipped_interlocks_are_the_control_cores() {
    let f = Profile::default_sim()
        .controller_config()
        .unwrap()
        .interlocks;
    let b = feedtrack_control::interlocks::InterlockConfig::fifty_metre_model();
    for (x, y) in [
        (f.following_warning_m, b.following_warning_m),
        (f.following_limit_m, b.following_limit_m),
        (f.following_hold_s, b.following_hold_s),
        (f.leg_speed_warning_m_s, b.leg_speed_warning_m_s),
        (f.leg_speed_limit_m_s, b.leg_speed_limit_m_s),
        (f.leg_speed_hold_s, b.leg_speed_hold_s),
        (f.tension_warning_min_n, b.tension_warning_min_n),
        (f.tension_warning_max_n, b.tension_warning_max_n),
        (f.tension_limit_min_n, b.tension_limit_min_n),
        (f.tension_limit_max_n, b.tension_limit_max_n),
        (f.tension_hold_s, b.tension_hold_s),
    ] {
        assert!(close(x, y), "{x} vs {y}");
    }
}

#[test]
fn sim_faults_and_interlocks_are_checked_by_their_key_path() {
    let text = format!(
        "{DEFAULT_PROFILE_TOML}
[[sim.faults]]
kind = \"actuator_stall\"
start_s = 1.0
duration_s = 2.0
leg = 9

[[sim.faults]]
kind = \"tracker_dropout\"
duration_s = 1.0

[[sim.faults]]
kind = \"winch_stop\"
start_s = 1.0
duration_s = 2.0
speed_m_s = 0.1
"
    );
    let mut p = Profile::parse(&text).unwrap();
    p.interlocks.as_mut().unwrap().following_warning_mm = 5.0;
    let problems = p.problems();
    let paths: Vec<&str> = problems.iter().map(|x| x.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "interlocks.following_warning_mm",
            "sim.faults[0].leg",
            "sim.faults[1].start_s",
            "sim.faults[2].speed_m_s",
        ],
        "{problems:?}"
    );
    assert!(problems[1].message.contains("1 to 6"), "{}", problems[1]);
    assert!(
        problems[3]
            .message
            .contains("not a parameter of winch_stop")
    );

    let good = format!(
        "{DEFAULT_PROFILE_TOML}
[[sim.faults]]
kind = \"gust\"
start_s = 10.0
duration_s = 4.0
force_n = [0.0, 200.0, 0.0]
rise_s = 1.0
"
    );
    let p = Profile::parse(&good).unwrap();
    assert!(p.problems().is_empty(), "{:?}", p.problems());
    let table = p.plant_config().unwrap().faults;
    let faults: Vec<_> = table.iter().collect();
    assert_eq!(faults.len(), 1);
    assert_eq!((faults[0].start_s, faults[0].duration_s), (10.0, 4.0));
    assert_eq!(faults[0].kind.name(), "gust");
}

#[test]
fn a_sim_driver_needs_the_sim_section() {
    let text = DEFAULT_PROFILE_TOML;
    let cut = text.find("[sim.calibration]").unwrap();
    let mut p = Profile::parse(&text[..cut]).unwrap();
    assert_eq!(p.sim, None);
    let problems = p.problems();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].path, "sim");
    assert!(p.plant_config().is_err());
    // Without a sim driver the section is not needed (the kind is then unknown to
    // this build, which is a problem of its own).
    for d in [
        &mut p.drivers.tracker,
        &mut p.drivers.actuators,
        &mut p.drivers.winches,
    ] {
        d.kind = "network".into();
    }
    assert!(p.problems().iter().all(|x| x.path != "sim"));
    // A misspelt key inside [sim] is refused when parsing, with its name.
    let typo = text.replace(
        "max_substep_ms = 1.0",
        "max_substep_ms = 1.0\nmax_step_ms = 1.0",
    );
    let e = format!("{:#}", Profile::parse(&typo).unwrap_err());
    assert!(e.contains("max_step_ms"), "{e}");
}

#[test]
fn every_problem_is_reported_not_just_the_first() {
    let mut p = Profile::default_sim();
    p.site.latitude_deg = 120.0;
    p.stewart.stroke_m = f64::NAN;
    p.supervisor.initial = InitialGains::All(GainsSection {
        kp: 5.0,
        ki_per_s: 5.0,
        kd_s: 0.0,
    });
    p.limits.max_velocity_mm_s = -1.0;
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    for key in [
        "site.latitude_deg",
        "stewart.stroke_m",
        "supervisor.initial.kp",
        "limits.max_velocity_mm_s",
    ] {
        assert!(
            paths.iter().any(|x| x == key),
            "{key} missing from {paths:?}"
        );
    }
}

#[test]
fn initial_gains_are_one_table_or_six() {
    let six = DEFAULT_PROFILE_TOML.replace(
        "initial = { kp = 0.3, ki_per_s = 5.0, kd_s = 0.0 }",
        "initial = [\n  { kp = 0.1, ki_per_s = 5.0, kd_s = 0.0 },\n  { kp = 0.2, ki_per_s = 5.0, kd_s = 0.0 },\n  \
         { kp = 0.3, ki_per_s = 5.0, kd_s = 0.0 },\n  { kp = 0.4, ki_per_s = 5.0, kd_s = 0.0 },\n  \
         { kp = 0.5, ki_per_s = 5.0, kd_s = 0.0 },\n  { kp = 1.5, ki_per_s = 5.0, kd_s = 0.0 },\n]",
    );
    assert_ne!(six, DEFAULT_PROFILE_TOML);
    let p = Profile::parse(&six).unwrap();
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    assert_eq!(paths, ["supervisor.initial[5].kp"]);
    let fixed = six.replace("kp = 1.5", "kp = 0.6");
    let config = Profile::parse(&fixed).unwrap().controller_config().unwrap();
    let kp: Vec<f64> = config.supervisor.initial.iter().map(|g| g.kp).collect();
    assert_eq!(kp, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);

    let five = DEFAULT_PROFILE_TOML.replace(
        "initial = { kp = 0.3, ki_per_s = 5.0, kd_s = 0.0 }",
        "initial = [{ kp = 0.3, ki_per_s = 5.0, kd_s = 0.0 }]",
    );
    let e = format!("{:#}", Profile::parse(&five).unwrap_err());
    assert!(e.contains("array of six"), "{e}");
}

#[test]
fn the_bus_timings_are_checked_against_each_other_and_the_kept_commands() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../profiles/sim-50m-zenoh.toml"
    ))
    .unwrap();
    let p = Profile::parse(&text).unwrap();
    assert_eq!(p.problems(), vec![]);
    let network = p.network.clone().unwrap();
    assert_eq!(network.command_playout_ms, 1.0);
    let problem_paths = |n: NetworkSection| {
        let mut q = p.clone();
        q.network = Some(n);
        q.problems().into_iter().map(|x| x.path).collect::<Vec<_>>()
    };
    let mut late = network.clone();
    late.command_playout_ms = late.link_timeout_ms;
    assert_eq!(problem_paths(late), ["network.command_playout_ms"]);
    let mut negative = network.clone();
    negative.command_playout_ms = -0.5;
    assert_eq!(problem_paths(negative), ["network.command_playout_ms"]);
    let mut nan = network.clone();
    nan.command_playout_ms = f64::NAN;
    assert!(problem_paths(nan).contains(&"network.command_playout_ms".to_string()));
    // 256 commands kept at 1 kHz: a link may be silent for less than 256 ms.
    let mut long = network.clone();
    long.link_timeout_ms = 256.0;
    assert_eq!(problem_paths(long), ["network.link_timeout_ms"]);
    let mut fine = network;
    fine.link_timeout_ms = 255.0;
    assert_eq!(problem_paths(fine), Vec::<String>::new());
    // Absent, the playout is the default.
    let without = text.replace("command_playout_ms = 1.0", "");
    let q = Profile::parse(&without).unwrap();
    assert_eq!(q.network.unwrap().command_playout_ms, 1.0);
}
