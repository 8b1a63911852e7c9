//! `GET`/`PUT /gains` and `POST /gains/save` against the real binary: per-leg gains
//! reach the run and its telemetry, every kind of bad request is refused without effect,
//! and saved gains are what a restarted service loads.

use std::time::Duration;

use crate::common::{
    Server, get_value, paper_observation, post_json, put_raw, settings_of, wait_for_mode,
};
use serde_json::{Value, json};

/// Per-leg initial gains 0.1 … 0.6 with γ = 0 (so they hold), another δ for each
/// differentiator and another executive filter on leg 1.
fn per_leg(before: &Value) -> Value {
    let mut g = settings_of(before);
    g["gamma_per_s"] = json!(0.0);
    for k in 0..6 {
        g["initial"][k]["kp"] = json!(0.1 * (k + 1) as f64);
        g["initial"][k]["ki_per_s"] = json!(2.0 + k as f64);
    }
    g["executive"][0]["kp"] = json!(55.0);
    g["differentiator"]["length_delta_m_s2"] = json!(30.0);
    g["differentiator"]["rate_delta_m_s3"] = json!(300.0);
    g
}

fn close(a: &Value, b: f64) -> bool {
    a.as_f64().is_some_and(|a| (a - b).abs() < 1e-12)
}

#[tokio::test]
async fn per_leg_gains_reach_the_run_and_its_telemetry() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let before = get_value(&c, &server, "gains").await;
    assert_eq!(before["initial"].as_array().unwrap().len(), 6);
    assert_eq!(before["executive"][0]["kp"], 60.0, "Table I, leg 1");
    assert_eq!(before["executive"][5]["kd"], 200.0, "Table I, leg 6");
    assert_eq!(before["differentiator"]["rate_delta_m_s3"], 250.0);

    let change = per_leg(&before);
    let r = c
        .put(server.url("gains"))
        .json(&change)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let now = get_value(&c, &server, "gains").await;
    assert_eq!(settings_of(&now), change, "GET shows what was put");

    let (code, run) = post_json(&c, &server, "observations", Some(&paper_observation())).await;
    assert_eq!(code, 201, "{run}");
    let run_id = run["run_id"].as_u64().unwrap();
    wait_for_mode(&c, &server, "tracking", Duration::from_secs(10)).await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    let live = get_value(&c, &server, "gains").await;
    for k in 0..6 {
        assert!(
            close(&live["current"][k]["kp"], 0.1 * (k + 1) as f64),
            "{live}"
        );
        assert!(
            close(&live["current"][k]["ki_per_s"], 2.0 + k as f64),
            "{live}"
        );
    }
    let (code, _) = post_json(&c, &server, "observations/stop", None).await;
    assert_eq!(code, 200);
    wait_for_mode(&c, &server, "idle", Duration::from_secs(20)).await;
    // The run's last chunk is written when the run is closed.
    tokio::time::sleep(Duration::from_millis(500)).await;

    let csv = c
        .get(server.url(&format!("runs/{run_id}/telemetry.csv")))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let kp: Vec<usize> = (1..=6).map(|k| col(&format!("kp{k}"))).collect();
    let mut rows = 0;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields[kp[0]].is_empty() {
            continue; // a tick without a controller tick
        }
        rows += 1;
        for (k, &i) in kp.iter().enumerate() {
            let v: f64 = fields[i].parse().unwrap();
            // The column is quantised for storage: well below 1e-3 of a gain.
            assert!((v - 0.1 * (k + 1) as f64).abs() < 1e-3, "kp{} = {v}", k + 1);
        }
    }
    assert!(rows > 500, "only {rows} rows with gains");
}

#[tokio::test]
async fn bad_gains_are_refused_and_change_nothing() {
    let server = Server::start(&[]);
    let c = server.client();
    let before = get_value(&c, &server, "gains").await;
    let good = settings_of(&before);
    let with = |f: &dyn Fn(&mut Value)| {
        let mut g = good.clone();
        f(&mut g);
        g.to_string()
    };
    let cases: Vec<(&str, String, u16, &str)> = vec![
        (
            "NaN",
            good.to_string()
                .replacen("\"gamma_per_s\":0.5", "\"gamma_per_s\":NaN", 1),
            400,
            "",
        ),
        (
            "negative γ",
            with(&|g| g["gamma_per_s"] = json!(-0.1)),
            422,
            "gamma_per_s",
        ),
        (
            "negative initial",
            with(&|g| g["initial"][3]["ki_per_s"] = json!(-1.0)),
            422,
            "initial[3].ki_per_s",
        ),
        (
            "min above max",
            with(&|g| g["min"]["kp"] = json!(2.0)),
            422,
            "min.kp",
        ),
        (
            "initial above max",
            with(&|g| g["initial"][5]["kp"] = json!(1.5)),
            422,
            "initial[5].kp",
        ),
        (
            "executive kp zero",
            with(&|g| g["executive"][2]["kp"] = json!(0.0)),
            422,
            "executive[2].kp",
        ),
        (
            "negative executive kd",
            with(&|g| g["executive"][0]["kd"] = json!(-5.0)),
            422,
            "executive[0].kd",
        ),
        (
            "zero δ",
            with(&|g| g["differentiator"]["rate_delta_m_s3"] = json!(0.0)),
            422,
            "differentiator.rate_delta_m_s3",
        ),
        (
            "unknown field",
            with(&|g| g["nonsense"] = json!(1)),
            400,
            "nonsense",
        ),
        (
            "unknown field in a leg",
            with(&|g| g["initial"][0]["kq"] = json!(1)),
            400,
            "kq",
        ),
        (
            "five legs",
            with(&|g| {
                g["initial"].as_array_mut().unwrap().pop();
            }),
            400,
            "",
        ),
        (
            "seven legs",
            with(&|g| {
                let e = g["executive"][0].clone();
                g["executive"].as_array_mut().unwrap().push(e);
            }),
            400,
            "",
        ),
        (
            "one set for all legs",
            with(&|g| g["initial"] = g["initial"][0].clone()),
            400,
            "",
        ),
        (
            "missing field",
            with(&|g| {
                g.as_object_mut().unwrap().remove("differentiator");
            }),
            400,
            "differentiator",
        ),
        ("not JSON", "{\"enabled\": tru".to_string(), 400, ""),
    ];
    for (what, body, expected, field) in cases {
        let (code, answer) = put_raw(&c, &server, "gains", &body).await;
        assert_eq!(code, expected, "{what}: {answer}");
        let message = answer["error"].as_str().unwrap_or_default();
        assert!(
            message.contains(field),
            "{what}: {message:?} does not name {field}"
        );
        let after = get_value(&c, &server, "gains").await;
        assert_eq!(after, before, "{what} changed the gains");
    }
}

#[tokio::test]
async fn saved_gains_are_what_a_restarted_service_loads() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("field.toml");
    let original = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../profiles/sim-50m.toml"
    ))
    .unwrap();
    std::fs::write(&profile, &original).unwrap();
    let db = dir.path().join("runs.db");
    let args = [
        "--profile",
        profile.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ];

    let server = Server::start(&args);
    let c = server.client();
    let before = get_value(&c, &server, "gains").await;
    let change = per_leg(&before);
    let r = c
        .put(server.url("gains"))
        .json(&change)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(
        std::fs::read_to_string(&profile).unwrap(),
        original,
        "a PUT does not save"
    );
    // The profile in force shows the new gains at once, the rest as loaded.
    let in_force = get_value(&c, &server, "profile").await;
    assert_eq!(
        in_force["sim"]["actuators"]["kp"],
        json!([55.0, 60.0, 40.0, 40.0, 40.0, 40.0])
    );
    assert_eq!(in_force["name"], "sim-50m");
    let (code, saved) = post_json(&c, &server, "gains/save", None).await;
    assert_eq!(code, 200, "{saved}");
    assert_eq!(saved["profile_file"], profile.to_str().unwrap());
    server.terminate();

    let text = std::fs::read_to_string(&profile).unwrap();
    assert_ne!(text, original);
    assert!(
        text.contains("# K_D held at 0: docs/RESULTS.md"),
        "comments are kept"
    );
    assert!(
        text.contains("kp = [55.0, 60.0, 40.0, 40.0, 40.0, 40.0]"),
        "{text}"
    );
    let check = std::process::Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(["profile", "check", profile.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stdout)
    );

    let server = Server::start(&args);
    let after = get_value(&c, &server, "gains").await;
    assert_eq!(settings_of(&after), change);
}

#[tokio::test]
async fn the_built_in_profile_is_no_file_to_save_to() {
    let server = Server::start(&[]);
    let c = server.client();
    let (code, answer) = post_json(&c, &server, "gains/save", None).await;
    assert_eq!(code, 409);
    assert!(
        answer["error"].as_str().unwrap().contains("--profile"),
        "{answer}"
    );
}

#[tokio::test]
async fn a_profile_that_cannot_be_written_is_a_conflict() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("field.toml");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../profiles/sim-50m.toml"),
        &profile,
    )
    .unwrap();
    let server = Server::start(&["--profile", profile.to_str().unwrap()]);
    // The file goes away under the service.
    std::fs::remove_file(&profile).unwrap();
    let c = server.client();
    let (code, answer) = post_json(&c, &server, "gains/save", None).await;
    assert_eq!(code, 409, "{answer}");
    assert!(
        answer["error"].as_str().unwrap().contains("field.toml"),
        "{answer}"
    );
    assert!(!profile.exists());
}
