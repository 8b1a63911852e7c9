use super::*;

/// Where two `{:#?}` renderings of one configuration type differ: every number compared
/// to a relative 1e-12 (a unit conversion such as mm → m or deg → rad may round the last
/// bit), everything else exactly. Each difference is named by its field path, so one
/// loop over every key replaces a comparison written field by field, and a field added
/// to a configuration is compared without anyone listing it.
fn model_differences(ours: &str, theirs: &str) -> Vec<String> {
    let (a, b): (Vec<&str>, Vec<&str>) = (ours.lines().collect(), theirs.lines().collect());
    // The open structs, lists and tuples above the current line: each one's name and
    // how many unnamed items (list elements) it has shown.
    let mut open: Vec<(String, usize)> = Vec::new();
    let mut differences = Vec::new();
    for (x, y) in a.iter().zip(&b) {
        let line = x.trim();
        if line.starts_with(['}', ']', ')']) {
            open.pop();
        }
        let named = line
            .split_once(": ")
            .filter(|(n, _)| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
        let name = match (named, open.last_mut()) {
            (Some((n, _)), _) => n.to_string(),
            (None, Some((_, items))) if !line.starts_with(['}', ']', ')']) => {
                *items += 1;
                format!("[{}]", *items - 1)
            }
            _ => String::new(),
        };
        let path = || {
            let mut names: Vec<&str> = open.iter().skip(1).map(|(n, _)| n.as_str()).collect();
            names.push(&name);
            names.join(".").replace(".[", "[")
        };
        let (tx, ty) = (debug_tokens(x), debug_tokens(y));
        let same = tx.len() == ty.len()
            && tx.iter().zip(&ty).all(|(p, q)| match (p, q) {
                (DebugToken::Number(p), DebugToken::Number(q)) => {
                    p == q || (p - q).abs() <= 1e-12 * p.abs().max(q.abs())
                }
                _ => p == q,
            });
        if !same {
            let value = |l: &str| {
                let l = l.trim();
                named
                    .and_then(|(n, _)| l.strip_prefix(n)?.strip_prefix(": "))
                    .unwrap_or(l)
                    .to_string()
            };
            differences.push(format!("{}: {} against {}", path(), value(x), value(y)));
            if a.len() != b.len() {
                // Past a change of shape (an option set on one side only) the lines
                // no longer pair up: the first difference is the one that names it.
                differences.push(format!(
                    "the two differ in shape from here ({} against {} lines)",
                    a.len(),
                    b.len()
                ));
                return differences;
            }
        }
        if line.ends_with(['{', '[', '(']) {
            open.push((name, 0));
        }
    }
    if a.len() != b.len() {
        differences.push(format!("one has {} lines, the other {}", a.len(), b.len()));
    }
    differences
}

#[derive(Debug, PartialEq)]
enum DebugToken<'a> {
    Number(f64),
    Text(&'a str),
}

/// A line of `Debug` output split into numbers and the text between them. A digit run
/// inside a name (`leg_2`, `kp1`) is text.
fn debug_tokens(line: &str) -> Vec<DebugToken<'_>> {
    let bytes = line.as_bytes();
    let is_name = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut tokens = Vec::new();
    let (mut i, mut text) = (0, 0);
    while i < bytes.len() {
        let starts_number =
            (bytes[i].is_ascii_digit() || bytes[i] == b'-') && (i == 0 || !is_name(bytes[i - 1]));
        let end = if starts_number {
            let mut j = i + 1;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || matches!(bytes[j], b'.' | b'e' | b'E')
                    || (matches!(bytes[j], b'-' | b'+') && matches!(bytes[j - 1], b'e' | b'E')))
            {
                j += 1;
            }
            line[i..j].parse::<f64>().ok().map(|v| (j, v))
        } else {
            None
        };
        match end {
            Some((j, v)) => {
                if text < i {
                    tokens.push(DebugToken::Text(&line[text..i]));
                }
                tokens.push(DebugToken::Number(v));
                i = j;
                text = j;
            }
            None => i += 1,
        }
    }
    if text < bytes.len() {
        tokens.push(DebugToken::Text(&line[text..]));
    }
    tokens
}

#[test]
fn model_differences_finds_a_changed_number_a_changed_name_and_a_changed_shape() {
    #[derive(Debug)]
    #[expect(dead_code, reason = "read only through Debug")]
    struct Leg {
        kp1: f64,
        mode: &'static str,
        offsets: [f64; 2],
    }
    let base = Leg {
        kp1: 0.5,
        mode: "paper",
        offsets: [1e-5, -2.0],
    };
    let same = format!("{base:#?}");
    assert!(model_differences(&same, &same).is_empty());
    // The last bit of a converted unit is not a difference; a part in 1e9 is.
    let rounded = format!(
        "{:#?}",
        Leg {
            offsets: [1e-5 * (1.0 + 1e-15), -2.0],
            ..base
        }
    );
    assert!(model_differences(&rounded, &same).is_empty());
    let off = format!(
        "{:#?}",
        Leg {
            offsets: [1e-5, -2.000_000_002],
            ..base
        }
    );
    assert_eq!(model_differences(&off, &same).len(), 1);
    assert!(
        model_differences(&off, &same)[0].starts_with("offsets[1]: "),
        "{:?}",
        model_differences(&off, &same)
    );
    let renamed = format!(
        "{:#?}",
        Leg {
            mode: "kalman",
            ..base
        }
    );
    assert_eq!(model_differences(&renamed, &same).len(), 1);
    let kp = format!("{:#?}", Leg { kp1: 0.6, ..base });
    assert!(model_differences(&kp, &same)[0].contains("kp1"));
    assert!(
        !model_differences(&format!("{:#?}", Some(1.0)), &format!("{:#?}", None::<f64>)).is_empty()
    );
    // A leaf two lists and a struct down is named by its whole path, each name once.
    #[derive(Debug)]
    #[expect(dead_code, reason = "read only through Debug")]
    struct Drives {
        legs: [Leg; 2],
    }
    let drives = |kp1| Drives {
        legs: [
            Leg { kp1: 0.5, ..base },
            Leg {
                kp1,
                offsets: [1e-5, -2.0],
                ..base
            },
        ],
    };
    let nested = model_differences(
        &format!("{:#?}", drives(0.7)),
        &format!("{:#?}", drives(0.5)),
    );
    assert_eq!(nested, ["legs[1].kp1: 0.7, against 0.5,"]);
    // A difference of shape is named where it starts.
    #[derive(Debug)]
    #[expect(dead_code, reason = "read only through Debug")]
    struct Wind {
        gust: Option<[f64; 2]>,
        speed: f64,
    }
    let shape = model_differences(
        &format!(
            "{:#?}",
            Wind {
                gust: Some([1.0, 2.0]),
                speed: 1.0
            }
        ),
        &format!(
            "{:#?}",
            Wind {
                gust: None,
                speed: 1.0
            }
        ),
    );
    assert!(shape[0].starts_with("gust: "), "{shape:?}");
}

/// Every key of the shipped profile against the control and plant crates' own field
/// model, so the default runs are those of `fifty_metre_model()`.
#[test]
fn the_shipped_profile_is_the_field_model_of_the_control_and_plant_crates() {
    let profile = Profile::default_sim();
    assert!(profile.problems().is_empty(), "{:?}", profile.problems());
    let controller = profile.controller_config().unwrap();
    let plant = profile.plant_config().unwrap();
    // The plant's models are the controller's, exactly.
    assert_eq!(plant.model, controller.cables);
    assert_eq!(plant.stewart, controller.stewart);
    assert_eq!(profile.site(), Site::fast_50m());
    let mut differences = model_differences(
        &format!("{controller:#?}"),
        &format!("{:#?}", ControllerConfig::fifty_metre_model()),
    );
    differences.extend(model_differences(
        &format!("{plant:#?}"),
        &format!("{:#?}", PlantConfig::fifty_metre_model()),
    ));
    assert!(differences.is_empty(), "{}", differences.join("\n"));
    // With the conversions as written the plant comes out bit for bit, so the default
    // runs are those of the field model exactly.
    assert_eq!(plant, PlantConfig::fifty_metre_model());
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
fn the_computer_stages_reach_the_plant_and_a_delay_past_their_queue_is_refused() {
    let mut p = Profile::default_sim();
    let c = &mut p.sim.as_mut().unwrap().computers;
    c.leg_command_delay_ms = 3.0;
    c.winch_command_period_ms = 50.0;
    c.measurement_period_ms = -1.0;
    c.measurement_delay_ms = 300.0;
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    assert_eq!(
        paths,
        [
            "sim.computers.measurement_period_ms",
            "sim.computers.measurement_delay_ms"
        ]
    );
    let c = &mut p.sim.as_mut().unwrap().computers;
    c.measurement_period_ms = 10.0;
    c.measurement_delay_ms = 250.0;
    assert!(p.problems().is_empty(), "{:?}", p.problems());
    let chain = p.plant_config().unwrap().computers;
    assert_eq!(chain.leg_commands.delay_s, 3e-3);
    assert_eq!(chain.winch_commands.period_s, 0.05);
    assert_eq!(chain.measurement.delay_s, 0.25);
    assert_eq!(chain.measurement.period_s, 0.01);
}

#[test]
fn the_cable_model_is_catenaries_or_chains_of_two_segments_and_more() {
    let with = |segments: f64| {
        let mut p = Profile::default_sim();
        p.sim.as_mut().unwrap().dynamics.cable_segments = segments;
        p
    };
    for bad in [1.0, 257.0, 16.5] {
        let problems = with(bad).problems();
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].path, "sim.dynamics.cable_segments");
        println!("{bad}: {}", problems[0].message);
    }
    for good in [0, 2, 16, 256] {
        let p = with(f64::from(good));
        assert!(p.problems().is_empty(), "{good}: {:?}", p.problems());
        assert_eq!(
            p.plant_config().unwrap().dynamics.cable_segments,
            good as usize
        );
    }
    // Written as an integer or as a float (as `GET /profile` gives it), it parses alike.
    let text = DEFAULT_PROFILE_TOML.replace("cable_segments = 0 ", "cable_segments = 16.0 ");
    let p = Profile::parse(&text).unwrap();
    assert_eq!(p.plant_config().unwrap().dynamics.cable_segments, 16);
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
    p.site.longitude_deg = 190.0;
    p.site.height_m = f64::NAN;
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
        "site.longitude_deg",
        "site.height_m",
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

/// A TLS bus needs a `tls/` endpoint and readable files, each problem by its key; the
/// files are found beside the profile, and a plain endpoint with `[network.tls]` (or a
/// TLS one without it, also from `--bus`) is refused.
#[test]
fn a_tls_bus_needs_its_files_beside_the_profile_and_a_tls_endpoint() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../profiles/sim-50m-zenoh.toml"
    ))
    .unwrap();
    let endpoint = p_endpoint(&text);
    let tls_text = text.replace(&endpoint, "quic/127.0.0.1:7447")
        + "\n[network.tls]\nca_certificate = \"ids/ca.pem\"\ncertificate = \"ids/plant.pem\"\n\
           private_key = \"ids/plant.key\"\n";
    let path = dir.path().join("profile.toml");
    std::fs::write(&path, &tls_text).unwrap();
    let paths = |p: &Profile| p.problems().into_iter().map(|x| x.path).collect::<Vec<_>>();
    let p = Profile::load(&path).unwrap();
    assert_eq!(
        paths(&p),
        [
            "network.tls.ca_certificate",
            "network.tls.certificate",
            "network.tls.private_key"
        ]
    );
    let e = p.problems()[1].to_string();
    assert!(
        e.contains(&dir.path().join("ids/plant.pem").display().to_string()),
        "{e}"
    );
    std::fs::create_dir(dir.path().join("ids")).unwrap();
    for f in ["ca.pem", "plant.pem", "plant.key"] {
        std::fs::write(dir.path().join("ids").join(f), "").unwrap();
    }
    assert_eq!(paths(&p), Vec::<String>::new());
    let bus = p.bus_config(None).unwrap();
    assert_eq!(
        bus.tls.unwrap().certificate,
        dir.path().join("ids/plant.pem")
    );
    let e = p
        .bus_config(Some("tcp/127.0.0.1:7447"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be quic/HOST:PORT"), "{e}");
    let mut plain = p.clone();
    plain.network.as_mut().unwrap().console_endpoint = "tcp/127.0.0.1:7447".into();
    assert_eq!(paths(&plain), ["network.console_endpoint"]);
    let q = Profile::parse(&text).unwrap();
    assert!(q.bus_config(None).unwrap().tls.is_none());
    let e = q
        .bus_config(Some("quic/10.0.0.1:7447"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no [network.tls] section"), "{e}");
}

fn p_endpoint(text: &str) -> String {
    let p = Profile::parse(text).unwrap();
    p.network.unwrap().console_endpoint
}

#[test]
fn the_imperfections_reach_the_plant_and_bad_values_are_refused_by_their_path() {
    let mut p = Profile::default_sim();
    let sim = p.sim.as_mut().unwrap();
    sim.actuators.joint_play_um = f64::NAN;
    sim.actuators.joint_coulomb_friction_n = -1.0;
    sim.actuators.joint_viscous_friction_n_s_m = f64::INFINITY;
    sim.actuators.command_step_um = -0.5;
    sim.towers.top_stiffness_kn_per_m = -100.0;
    sim.towers.top_mass_kg = 0.0;
    sim.towers.top_damping_ratio = 1.0;
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    assert_eq!(
        paths,
        [
            "sim.actuators.joint_play_um",
            "sim.actuators.joint_coulomb_friction_n",
            "sim.actuators.joint_viscous_friction_n_s_m",
            "sim.actuators.command_step_um",
            "sim.towers.top_stiffness_kn_per_m",
            "sim.towers.top_mass_kg",
            "sim.towers.top_damping_ratio",
        ]
    );
    let sim = p.sim.as_mut().unwrap();
    sim.actuators.joint_play_um = 20.0;
    sim.actuators.joint_coulomb_friction_n = 10.0;
    sim.actuators.joint_viscous_friction_n_s_m = 200.0;
    sim.actuators.command_step_um = 5000.0 / 8192.0;
    sim.towers.top_stiffness_kn_per_m = 100.0;
    sim.towers.top_mass_kg = 900.0;
    sim.towers.top_damping_ratio = 0.02;
    assert!(p.problems().is_empty(), "{:?}", p.problems());
    let plant = p.plant_config().unwrap();
    assert_eq!(plant.actuators.joint_play_m, 20e-6);
    assert_eq!(plant.actuators.joint_coulomb_friction_n, 10.0);
    assert_eq!(plant.actuators.joint_viscous_friction_n_s_per_m, 200.0);
    assert!(
        (plant.actuators.command_step_m * plant.actuators.counts_per_metre - 1.0).abs() < 1e-12
    );
    assert_eq!(plant.towers.top_stiffness_n_per_m, 1e5);
    assert_eq!(plant.towers.top_mass_kg, 900.0);

    // From the text: a NaN play is refused with its path.
    let text = DEFAULT_PROFILE_TOML.replace("joint_play_um = 0.0 ", "joint_play_um = nan ");
    let p = Profile::parse(&text).unwrap();
    let paths: Vec<String> = p.problems().into_iter().map(|x| x.path).collect();
    assert_eq!(paths, ["sim.actuators.joint_play_um"]);
}

#[test]
fn the_shipped_profile_leaves_every_imperfection_off() {
    let plant = Profile::default_sim().plant_config().unwrap();
    let a = plant.actuators;
    assert_eq!(
        [
            a.joint_play_m,
            a.joint_coulomb_friction_n,
            a.joint_viscous_friction_n_s_per_m,
            a.command_step_m
        ],
        [0.0; 4]
    );
    assert!(!plant.towers.is_compliant());
}
