//! The observing modes `track`, `drift`, `on-off` and `otf` through the real binary:
//! `simulate` on a catalogue source at a given UTC start, and the console from `now`,
//! each run's telemetry read back — the hour angle advancing at the Earth's rate while
//! tracking, the feed standing still while drifting, the off position's offset, the
//! map's rows scanned at their speed on the sky — and every kind of bad input refused
//! with the field named.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use crate::common::{
    Server, get_value, post_json, ra_at_zenith_now_deg, telemetry_csv, temp_dir, utc_iso_in,
    wait_for_mode, wait_for_run_end,
};

fn feedtrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The Earth rotation angle's rate in deg/s (IAU 2000: 1.00273781191135448 turns per
/// UT1 day): a tracked source's hour angle grows at it but for arcseconds an hour.
const EARTH_RATE_DEG_S: f64 = 360.0 * 1.002_737_811_911_354_5 / 86_400.0;

/// The columns `names` of a telemetry CSV text, over the rows on the track: `t_s` from
/// 0 and every value known (a console's run also stores its approach, settling and
/// stop).
fn columns(text: &str, names: &[&str]) -> Vec<Vec<f64>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let index: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    let mut out = vec![Vec::new(); names.len()];
    let t = header.iter().position(|h| *h == "t_s").unwrap();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let values: Vec<Option<f64>> = index.iter().map(|&i| fields[i].parse().ok()).collect();
        // Before the track, and in the stop after it, the track's values are unknown.
        if fields[t].parse::<f64>().unwrap() < 0.0 || values.iter().any(Option::is_none) {
            continue;
        }
        for (c, v) in values.into_iter().enumerate() {
            out[c].push(v.unwrap());
        }
    }
    out
}

/// A telemetry CSV's `t_s` and `utc` (ISO 8601 text read as Unix seconds) over the rows
/// on the track (`t_s` from 0).
fn utc_column(text: &str) -> (Vec<f64>, Vec<f64>) {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, u) = (at("t_s"), at("utc"));
    let mut out = (Vec::new(), Vec::new());
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let t_s: f64 = fields[t].parse().unwrap();
        if t_s < 0.0 || fields[u].is_empty() {
            continue;
        }
        let instant = feedtrack_sky::UtcInstant::parse_iso(fields[u]).unwrap();
        out.0.push(t_s);
        out.1.push(instant.to_unix_s().unwrap());
    }
    out
}

/// The hour angle's rate over a run, deg/s, from its first and last rows.
fn hour_angle_rate_deg_s(t_s: &[f64], hour_angle_deg: &[f64]) -> f64 {
    let n = t_s.len() - 1;
    (hour_angle_deg[n] - hour_angle_deg[0]) / (t_s[n] - t_s[0])
}

/// The largest spread of each of the feed's desired position columns, m.
fn feed_des_spread_m(cols: &[Vec<f64>]) -> f64 {
    cols.iter()
        .map(|c| {
            let (lo, hi) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                });
            hi - lo
        })
        .fold(0.0, f64::max)
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// `simulate --mode MODE` on 3C 286 from 17:40 UTC on 2026-04-01 (it transits the 25° N
/// site at 106.856° E near 17:43), 2 s of settling, with `extra`: the output folder and
/// its `report.json`, after the run succeeded.
fn simulate_3c286(mode: &str, extra: &[&str]) -> (std::path::PathBuf, serde_json::Value) {
    let out = temp_dir(&format!("modes-{mode}"));
    let mut args = vec![
        "simulate",
        "--mode",
        mode,
        "--out",
        out.to_str().unwrap(),
        "--source",
        "3C 286",
        "--start-utc",
        "2026-04-01T17:40:00Z",
        "--settle-s",
        "2",
    ];
    args.extend_from_slice(extra);
    let o = feedtrack(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = serde_json::from_str(&read(&out, "report.json")).unwrap();
    (out, report)
}

/// The apparent declination of 3C 286 at the site at 17:40 UTC on 2026-04-01, rad (its
/// J2000 one less 8″ of precession a year since).
fn declination_3c286_rad() -> f64 {
    feedtrack_sky::apparent_place(
        &feedtrack_sky::IcrsSource::from_deg(202.784_533_8, 30.509_155_6).unwrap(),
        &feedtrack_sky::Observer::from_deg(106.856, 25.0, 1000.0).unwrap(),
        &feedtrack_sky::EarthOrientation::default(),
        feedtrack_sky::UtcInstant::parse_iso("2026-04-01T17:40:00Z").unwrap(),
    )
    .unwrap()
    .declination_rad
}

#[test]
fn simulate_tracks_and_drifts_a_catalogue_source_from_a_utc_start() {
    let (out, report) = simulate_3c286("track", &["--duration-s", "20"]);
    let observation = &report["parameters"]["observation"];
    assert_eq!(observation["mode"], "track", "{observation}");
    assert_eq!(observation["source_name"], "3C 286");
    assert_eq!(observation["start_utc"], "2026-04-01T17:40:00Z");
    let cols = columns(&read(&out, "telemetry.csv"), &["t_s", "hour_angle_deg"]);
    let rate = hour_angle_rate_deg_s(&cols[0], &cols[1]);
    assert!(
        (rate / EARTH_RATE_DEG_S - 1.0).abs() < 1e-4,
        "hour angle at {rate} deg/s"
    );
    // Three minutes before its transit, less the J2000 → 2026 precession of its RA.
    assert!(
        cols[1][0] < 0.0 && cols[1][0] > -2.0,
        "starts at H = {}°",
        cols[1][0]
    );
    // The apparent place pointed at against astropy 8.0.3's topocentric CIRS place of
    // 3C 286 at the site (SkyCoord(ICRS).transform_to(CIRS(obstime, location)), UT1 −
    // UTC 0, no polar motion: tools/sky_reference.py's setting) at 0 s and 20 s.
    let text = read(&out, "telemetry.csv");
    let place = columns(&text, &["t_s", "ra_app_deg", "dec_app_deg"]);
    let arcsec = |deg: f64| deg * 3600.0;
    for (t, ra, dec) in [
        (0.0, 202.758_328_827_531_53, 30.370_558_903_655_83),
        (20.0, 202.758_328_834_637_7, 30.370_558_976_632_925),
    ] {
        let k = place[0].iter().position(|x| (x - t).abs() < 5e-4).unwrap();
        assert!(
            arcsec((place[1][k] - ra).abs()) < 0.1,
            "RA at {t} s: {} against astropy's {ra}",
            place[1][k]
        );
        assert!(
            arcsec((place[2][k] - dec).abs()) < 0.1,
            "Dec at {t} s: {} against astropy's {dec}",
            place[2][k]
        );
    }
    // Each row's UTC is the track's clock: the start plus the row's track time.
    let start = feedtrack_sky::UtcInstant::parse_iso("2026-04-01T17:40:00Z")
        .unwrap()
        .to_unix_s()
        .unwrap();
    let (t_s, utc) = utc_column(&text);
    assert_eq!(t_s.len(), place[0].len());
    assert!(
        t_s.iter()
            .zip(&utc)
            .all(|(t, u)| (u - start - t).abs() < 1.5e-6),
        "utc is not the start plus t_s"
    );
    assert!(
        text.contains(",2026-04-01T17:40:00.000000Z,"),
        "no row at the start"
    );

    let (out, _) = simulate_3c286("drift", &["--duration-s", "20"]);
    let text = read(&out, "telemetry.csv");
    let held = columns(&text, &["feed_des_x_m", "feed_des_y_m", "feed_des_z_m"]);
    assert!(
        feed_des_spread_m(&held) < 1e-9,
        "the feed moved by {} m",
        feed_des_spread_m(&held)
    );
    let cols = columns(&text, &["hour_angle_deg"]);
    assert!(cols[0].iter().all(|h| *h == cols[0][0]));
    // Held still, the feed's right ascension grows with the Earth's rotation.
    let ra = columns(&text, &["t_s", "ra_app_deg"]);
    let rate = hour_angle_rate_deg_s(&ra[0], &ra[1]);
    assert!(
        (rate / EARTH_RATE_DEG_S - 1.0).abs() < 1e-6,
        "a held feed's RA moves at {rate} deg/s"
    );

    // On-off: 10 s on, 5 s move, 10 s 10′ east, 5 s back, twice: 60 s. In the off dwell
    // the hour angle is 10′ / cos δ below the source's.
    let (out, report) = simulate_3c286(
        "on-off",
        &[
            "--offset-ra-arcmin",
            "10",
            "--on-s",
            "10",
            "--off-s",
            "10",
            "--slew-s",
            "5",
            "--cycles",
            "2",
        ],
    );
    let observation = &report["parameters"]["observation"];
    assert_eq!(observation["mode"], "on-off", "{observation}");
    assert_eq!(observation["duration_s"], 60.0);
    let cols = columns(&read(&out, "telemetry.csv"), &["t_s", "hour_angle_deg"]);
    let at = |t: f64| {
        let k = cols[0].iter().position(|x| (x - t).abs() < 5e-4).unwrap();
        cols[1][k]
    };
    let off_by = at(20.0) - (at(5.0) + 15.0 * EARTH_RATE_DEG_S);
    // The offset in right ascension is taken at the source's apparent declination at
    // the start.
    let expected = -(10.0 / 60.0) / declination_3c286_rad().cos();
    assert!(
        (off_by - expected).abs() < 2e-4,
        "off by {off_by}° against {expected}°"
    );
    let back = at(35.0) - (at(5.0) + 30.0 * EARTH_RATE_DEG_S);
    assert!(back.abs() < 2e-5, "back on the source within {back}°");
}

/// Scan speeds along right ascension over the middles of the rows of an `otf` map in
/// rows of `row_s` after a run-up and turnarounds of `turn_s`, arcmin/s on the sky (east
/// positive), from a run's `t_s` and `hour_angle_deg`: the hour angle's rate less the
/// Earth's, times cos δ of each row.
fn row_speeds_arcmin_s(cols: &[Vec<f64>], rows: &[f64], row_s: f64, turn_s: f64) -> Vec<f64> {
    let at = |t: f64| {
        let k = cols[0].iter().position(|x| (x - t).abs() < 5e-4).unwrap();
        cols[1][k]
    };
    rows.iter()
        .enumerate()
        .map(|(k, dec_rad)| {
            let start = turn_s + k as f64 * (row_s + turn_s);
            let (a, b) = (start + 0.2 * row_s, start + 0.8 * row_s);
            let rate_deg_s = (at(b) - at(a)) / (b - a);
            -(rate_deg_s - EARTH_RATE_DEG_S) * 60.0 * dec_rad.cos()
        })
        .collect()
}

#[test]
fn simulate_maps_a_source_on_the_fly_row_by_row() {
    // Three rows of 10′ along right ascension 2′ apart at 1′/s, turnarounds of 4 s:
    // 4 + 3 × (10 + 4) = 46 s, on 3C 286 near its transit.
    let (out, report) = simulate_3c286(
        "otf",
        &[
            "--scan-axis",
            "ra",
            "--row-length-arcmin",
            "10",
            "--rows",
            "3",
            "--row-spacing-arcmin",
            "2",
            "--scan-speed-arcmin-s",
            "1",
            "--turnaround-s",
            "4",
        ],
    );
    let observation = &report["parameters"]["observation"];
    assert_eq!(observation["mode"], "otf", "{observation}");
    assert_eq!(observation["duration_s"], 46.0);
    assert_eq!(observation["otf"]["rows"], 3);
    assert_eq!(report["outcome"], "completed", "{}", report["outcome"]);
    let cols = columns(&read(&out, "telemetry.csv"), &["t_s", "hour_angle_deg"]);
    let dec = declination_3c286_rad();
    let row = |k: f64| dec + ((k - 1.0) * 2.0 / 60.0f64).to_radians();
    let speeds = row_speeds_arcmin_s(&cols, &[row(0.0), row(1.0), row(2.0)], 10.0, 4.0);
    // East, west, east, each at 1′/s on the sky at its own declination.
    for (k, (speed, expected)) in speeds.iter().zip([1.0, -1.0, 1.0]).enumerate() {
        assert!(
            (speed - expected).abs() < 1e-3,
            "row {k} at {speed}′/s, not {expected}′/s"
        );
    }
    // The feed tracked it: the run's feed errors stay those of a track.
    let feed_rms_mm = report["metrics"]["feed_true_pos_err_mm"]["rms"]
        .as_f64()
        .unwrap();
    assert!(feed_rms_mm < 1.0, "feed RMS {feed_rms_mm} mm");
}

#[test]
fn simulate_refuses_a_source_mode_without_what_it_needs_and_leaves_nothing() {
    // 3C 286 from 17:40 UTC on 2026-04-01, as most of the cases below observe it.
    const AT: [&str; 4] = ["--source", "3C 286", "--start-utc", "2026-04-01T17:40:00Z"];
    const ON_OFF: [&str; 4] = ["--on-s", "10", "--off-s", "10"];
    let track = |extra: &[&'static str]| [&["--mode", "track"][..], extra].concat();
    let on_off = |extra: &[&'static str]| [&["--mode", "on-off"][..], &AT, &ON_OFF, extra].concat();
    const MAP: [&str; 6] = [
        "--row-length-arcmin",
        "10",
        "--rows",
        "3",
        "--scan-speed-arcmin-s",
        "1",
    ];
    let otf = |extra: &[&'static str]| [&["--mode", "otf"][..], &AT, &MAP, extra].concat();
    for (args, named) in [
        (track(&AT), "--duration-s"),
        (
            track(&["--source", "3C 286", "--duration-s", "10"]),
            "--start-utc",
        ),
        (
            track(&["--ra-deg", "10", "--start-utc", "now", "--duration-s", "10"]),
            "--ra-deg and --dec-deg",
        ),
        (
            track(&[
                "--source",
                "3C 287",
                "--start-utc",
                "now",
                "--duration-s",
                "10",
            ]),
            "3C 286",
        ),
        (
            vec!["--source", "3C 286"],
            "--source is for --mode track, drift, on-off or otf",
        ),
        (
            on_off(&["--cycles", "2", "--duration-s", "40"]),
            "not --duration-s",
        ),
        (on_off(&[]), "--cycles"),
        (on_off(&["--cycles", "2"]), "the off position must differ"),
        (otf(&[]), "--scan-axis"),
        (otf(&["--scan-axis", "ra"]), "row spacing must be positive"),
        (
            otf(&[
                "--scan-axis",
                "dec",
                "--row-spacing-arcmin",
                "2",
                "--duration-s",
                "9",
            ]),
            "not --duration-s",
        ),
        (
            otf(&["--scan-axis", "ra", "--row-spacing-arcmin", "400"]),
            "more than 5°",
        ),
        (
            otf(&[
                "--scan-axis",
                "ra",
                "--row-spacing-arcmin",
                "2",
                "--cycles",
                "2",
            ]),
            "--cycles is for --mode on-off",
        ),
        (
            [on_off(&["--cycles", "2"]), vec!["--rows", "3"]].concat(),
            "--rows is for --mode otf",
        ),
        (
            [track(&AT), vec!["--duration-s", "10", "--cycles", "2"]].concat(),
            "--cycles is for --mode on-off",
        ),
        (
            [
                track(&AT),
                vec!["--duration-s", "10", "--drift-utc", "2026-04-01T17:40:05Z"],
            ]
            .concat(),
            "--drift-utc",
        ),
        (
            track(&[
                "--source",
                "3C 286",
                "--start-utc",
                "2026-13-01T00:00:00Z",
                "--duration-s",
                "10",
            ]),
            "start_utc",
        ),
        // 3C 286 is below the horizon of the site at 05:40 UTC.
        (
            track(&[
                "--source",
                "3C 286",
                "--start-utc",
                "2026-04-01T05:40:00Z",
                "--duration-s",
                "10",
            ]),
            "horizon",
        ),
    ] {
        let out = temp_dir("modes-bad");
        let mut all = vec!["simulate", "--out", out.to_str().unwrap()];
        all.extend_from_slice(&args);
        let o = feedtrack(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} ran");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
}

/// Waits for run `run` to end; its record.
async fn finished(c: &reqwest::Client, s: &Server, run: u64) -> serde_json::Value {
    wait_for_mode(c, s, "idle", Duration::from_secs(90)).await;
    wait_for_run_end(c, s, run, Duration::from_secs(30)).await
}

#[tokio::test]
async fn the_console_observes_a_source_from_now_in_every_mode() {
    let server = Server::start(&[]);
    let c = server.client();
    let source = serde_json::json!({"ra_deg": ra_at_zenith_now_deg(), "dec_deg": 25.0});

    let (code, body) = post_json(
        &c,
        &server,
        "observations",
        Some(&serde_json::json!({"mode": "track", "source": source, "duration_s": 12.0})),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let run = body["run_id"].as_u64().unwrap();
    let record = get_value(&c, &server, &format!("runs/{run}")).await;
    let parameters = &record["parameters"];
    assert_eq!(parameters["mode"], "track", "{parameters}");
    let start = parameters["source"]["start_utc"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(start.ends_with('Z'), "{start}");
    let record = finished(&c, &server, run).await;
    assert_eq!(record["outcome"], "completed", "{record}");
    let text = telemetry_csv(&server, run).await;
    // The console's clock when each tick ran is the track's clock of that tick: the
    // track starts at its UTC instant, not when the loop happens to be ready.
    let start_s = feedtrack_sky::UtcInstant::parse_iso(&start)
        .unwrap()
        .to_unix_s()
        .unwrap();
    let (t_s, utc) = utc_column(&text);
    let mut off_s: Vec<f64> = t_s
        .iter()
        .zip(&utc)
        .map(|(t, u)| (u - start_s - t).abs())
        .collect();
    off_s.sort_by(f64::total_cmp);
    assert!(t_s.len() > 11_000, "{} rows on the track", t_s.len());
    // The clock is read when the tick runs, so a late tick is off by its lateness: the
    // figures are printed, and the bound is a count — a clock of another meaning (the
    // run's start, the approach's) would put every row off by seconds.
    let (median, worst) = (off_s[off_s.len() / 2], off_s[off_s.len() - 1]);
    eprintln!("utc against the track's clock: median {median:.6} s, worst {worst:.6} s");
    let far = off_s.iter().filter(|o| **o > 0.01).count();
    assert!(
        far * 100 <= off_s.len(),
        "{far} of {} rows off the track's clock by more than 10 ms (median {median} s)",
        off_s.len()
    );
    let cols = columns(&text, &["t_s", "hour_angle_deg"]);
    let rate = hour_angle_rate_deg_s(&cols[0], &cols[1]);
    assert!(
        (rate / EARTH_RATE_DEG_S - 1.0).abs() < 1e-4,
        "hour angle at {rate} deg/s"
    );
    assert!(cols[0].last().unwrap() - cols[0][0] > 11.9);

    let (code, body) = post_json(
        &c,
        &server,
        "observations",
        Some(
            &serde_json::json!({"mode": "drift", "source": source, "duration_s": 8.0,
            "start_utc": "now", "label": "drift"}),
        ),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let run = body["run_id"].as_u64().unwrap();
    let record = finished(&c, &server, run).await;
    assert_eq!(record["outcome"], "completed", "{record}");
    assert_eq!(record["parameters"]["mode"], "drift");
    let held = columns(
        &telemetry_csv(&server, run).await,
        &["feed_des_x_m", "feed_des_y_m", "feed_des_z_m"],
    );
    assert!(
        feed_des_spread_m(&held) < 1e-9,
        "the feed moved by {} m",
        feed_des_spread_m(&held)
    );

    let (code, body) = post_json(
        &c,
        &server,
        "observations",
        Some(
            &serde_json::json!({"mode": "on-off", "source": source, "on_off":
            {"offset_dec_arcmin": 5.0, "on_s": 3.0, "off_s": 3.0, "slew_s": 3.0, "cycles": 1}}),
        ),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let run = body["run_id"].as_u64().unwrap();
    let record = finished(&c, &server, run).await;
    assert_eq!(record["outcome"], "completed", "{record}");
    assert_eq!(record["parameters"]["mode"], "on-off");
    assert_eq!(record["parameters"]["source"]["duration_s"], 12.0);

    // Two rows of 3′ along declination, 2′ apart, at 1′/s: 3 + 2 × (3 + 3) = 15 s.
    let map = serde_json::json!({"scan_axis": "dec", "row_length_arcmin": 3.0, "rows": 2,
        "row_spacing_arcmin": 2.0, "scan_speed_arcmin_s": 1.0, "turnaround_s": 3.0});
    let (code, body) = post_json(
        &c,
        &server,
        "observations",
        Some(&serde_json::json!({"mode": "otf", "source": source, "otf": map})),
    )
    .await;
    assert_eq!(code, 201, "{body}");
    let run = body["run_id"].as_u64().unwrap();
    let record = finished(&c, &server, run).await;
    assert_eq!(record["outcome"], "completed", "{record}");
    assert_eq!(record["parameters"]["mode"], "otf");
    assert_eq!(record["parameters"]["source"]["duration_s"], 15.0);
    assert_eq!(record["parameters"]["source"]["otf"]["scan_axis"], "dec");

    let soon = utc_iso_in(2);
    for (body, named) in [
        (
            serde_json::json!({"mode": "track", "source": source, "duration_s": 10.0, "start_utc": soon}),
            "too soon",
        ),
        (
            serde_json::json!({"mode": "track", "source": {"name": "3C 287"}, "duration_s": 10.0}),
            "3C 286",
        ),
        (
            serde_json::json!({"mode": "track", "source": source, "duration_s": 10.0, "declination_deg": 30.0}),
            "declination_deg",
        ),
        (
            serde_json::json!({"mode": "track", "source": source}),
            "duration_s",
        ),
        (
            serde_json::json!({"mode": "drift", "duration_s": 10.0}),
            "source",
        ),
        (
            serde_json::json!({"mode": "on-off", "source": source, "duration_s": 10.0,
                "on_off": {"offset_ra_arcmin": 5.0, "on_s": 3.0, "off_s": 3.0, "cycles": 1}}),
            "lasts its cycles",
        ),
        (
            serde_json::json!({"mode": "track", "source": source, "duration_s": 10.0,
                "on_off": {"offset_ra_arcmin": 5.0, "on_s": 3.0, "off_s": 3.0, "cycles": 1}}),
            "on_off is for mode on-off",
        ),
        (
            serde_json::json!({"mode": "otf", "source": source, "otf": map, "duration_s": 15.0}),
            "lasts its map",
        ),
        (
            serde_json::json!({"mode": "drift", "source": source, "otf": map, "duration_s": 15.0}),
            "otf is for mode otf",
        ),
        (
            serde_json::json!({"mode": "otf", "source": source, "duration_s": 15.0}),
            "mode otf needs otf",
        ),
        (
            serde_json::json!({"mode": "otf", "source": source,
                "otf": {"scan_axis": "dec", "row_length_arcmin": 3.0, "rows": 2, "scan_speed_arcmin_s": 1.0}}),
            "row spacing must be positive",
        ),
        (
            serde_json::json!({"mode": "track", "source": source, "duration_s": 10.0, "start_utc": "tomorrow"}),
            "start_utc",
        ),
        (
            serde_json::json!({"mode": "track", "source": {"ra_deg": 10.0}, "duration_s": 10.0}),
            "ra_deg and dec_deg",
        ),
        (
            serde_json::json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0,
                "hour_angle_end_deg": -7.9, "duration_s": 10.0}),
            "duration_s is for mode track, drift, on-off or otf",
        ),
        (
            serde_json::json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0}),
            "hour_angle_end_deg",
        ),
        // Below the horizon: the source opposite the zenith.
        (
            serde_json::json!({"mode": "track", "source": {"ra_deg": (ra_at_zenith_now_deg() + 180.0) % 360.0, "dec_deg": -25.0}, "duration_s": 10.0}),
            "horizon",
        ),
    ] {
        let (code, answer) = post_json(&c, &server, "observations", Some(&body)).await;
        assert_eq!(code, 422, "{body}: {answer}");
        let message = answer["error"].as_str().unwrap();
        assert!(message.contains(named), "{body}: {message}");
    }
    let (code, answer) = post_json(
        &c,
        &server,
        "observations",
        Some(&serde_json::json!({"mode": "scan", "source": source, "duration_s": 10.0})),
    )
    .await;
    assert!(code == 400 || code == 422, "{code} {answer}");
    assert!(
        answer["error"].as_str().unwrap().contains("mode"),
        "{answer}"
    );
    // Nothing refused left a run behind.
    let runs = get_value(&c, &server, "runs").await;
    assert_eq!(runs["total"], 4, "{runs}");
}

#[tokio::test]
async fn a_start_while_the_source_is_out_of_reach_is_refused_with_its_next_window() {
    let server = Server::start(&[]);
    let c = server.client();
    // Opposite the zenith now at +25°: below the horizon, and at the zenith some 12
    // sidereal hours on, today or tomorrow (UTC).
    let ra_deg = (ra_at_zenith_now_deg() + 180.0) % 360.0;
    let body = serde_json::json!({"mode": "track", "source": {"ra_deg": ra_deg, "dec_deg": 25.0},
        "duration_s": 600.0});
    let (code, answer) = post_json(&c, &server, "observations", Some(&body)).await;
    assert_eq!(code, 422, "{answer}");
    let message = answer["error"].as_str().unwrap();
    let (_, window) = message
        .split_once("the source is next inside the workspace for 600 s from ")
        .unwrap_or_else(|| panic!("no next window in {message:?}"));
    let (from, rest) = window.split_once(" to ").unwrap();
    let to = rest.trim_end_matches(" (UTC)");
    // The window is one of the console's visibility intervals of today or tomorrow,
    // whole (the start of a window is its first instant: the source is out of reach now).
    let day = |ahead_s: u64| utc_iso_in(ahead_s)[..10].to_string();
    let mut intervals = Vec::new();
    for date in [day(0), day(86_400)] {
        let v = get_value(
            &c,
            &server,
            &format!("visibility?ra_deg={ra_deg}&dec_deg=25&date={date}"),
        )
        .await;
        intervals.extend(v["intervals"].as_array().unwrap().iter().cloned());
    }
    let starts: Vec<&str> = intervals
        .iter()
        .map(|i| i["start_utc"].as_str().unwrap())
        .collect();
    let ends: Vec<&str> = intervals
        .iter()
        .map(|i| i["end_utc"].as_str().unwrap())
        .collect();
    assert!(
        starts.contains(&from),
        "{from} not a start of {intervals:?}"
    );
    assert!(ends.contains(&to), "{to} not an end of {intervals:?}");
    let at = |iso: &str| {
        feedtrack_sky::UtcInstant::parse_iso(iso)
            .unwrap()
            .to_unix_s()
            .unwrap()
    };
    let now = at(&utc_iso_in(0));
    assert!(at(from) > now + 3_600.0, "{from} is not hours ahead");
    assert!(at(to) - at(from) >= 600.0, "{from} – {to}");
    // Nothing was started.
    assert_eq!(get_value(&c, &server, "runs").await["total"], 0);
}
