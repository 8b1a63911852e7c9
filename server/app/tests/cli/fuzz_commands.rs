//! The command decoders of the real binary under random bodies: `POST /observations` and
//! `PUT /gains` never answer 5xx, a refused body changes nothing, and an accepted one is
//! taken exactly as sent.

use crate::common::{Server, get_value, settings_of};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use serde_json::{Map, Value, json};
use std::time::Duration;

/// A JSON value of any type, numbers from the awkward ones.
fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e308),
            Just(-1e308),
            Just(5e-324),
            -1e4..1e4f64,
        ]
        .prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        "[a-zA-Z0-9 ]{0,8}".prop_map(Value::from),
    ];
    leaf.prop_recursive(3, 16, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::from),
            prop::collection::btree_map("[a-z_]{1,6}", inner, 0..3)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// A field value: usually plausible, sometimes anything.
fn field(
    plausible: impl Strategy<Value = Value> + 'static,
) -> impl Strategy<Value = Option<Value>> {
    prop_oneof![
        1 => Just(None),
        4 => plausible.prop_map(Some),
        2 => any_json().prop_map(Some),
    ]
}

fn observation() -> impl Strategy<Value = Value> {
    (
        // Plausible values near the paper's track, so some bodies are accepted.
        field((20.0..40.0f64).prop_map(Value::from)),
        field((-9.0..-7.0f64).prop_map(Value::from)),
        field((7.0..9.0f64).prop_map(Value::from)),
        field((1.0..8.0f64).prop_map(Value::from)),
        field(prop_oneof![
            Just(json!("kalman")),
            Just(json!("paper")),
            Just(json!("finite-difference")),
            Just(json!("none")),
            Just(json!("Kalman")),
        ]),
        field(any::<bool>().prop_map(Value::from)),
        field("[a-z ]{0,10}".prop_map(Value::from)),
        prop::option::weighted(0.1, any_json()),
    )
        .prop_map(
            |(dec, h0, h1, speed, predictor, supervisor, label, extra)| {
                let mut m = Map::new();
                let fields = [
                    ("declination_deg", dec),
                    ("hour_angle_start_deg", h0),
                    ("hour_angle_end_deg", h1),
                    ("feed_speed_mm_s", speed),
                    ("predictor", predictor),
                    ("supervisor", supervisor),
                    ("label", label),
                    ("unexpected", extra),
                ];
                for (k, v) in fields {
                    if let Some(v) = v {
                        m.insert(k.to_string(), v);
                    }
                }
                Value::Object(m)
            },
        )
}

/// Raw bodies that are not JSON objects at all.
fn raw_body() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("NaN".to_string()),
        Just("{\"declination_deg\": NaN}".to_string()),
        Just("[".repeat(5000)),
        Just("{\"declination_deg\": 30".to_string()),
        // A valid observation by position: serde reads structs from arrays too.
        Just("[30.0, -8.0, 8.0, 5.0, null, null, null]".to_string()),
        Just(String::new()),
        "\\PC{0,40}",
    ]
}

/// Every leaf of a JSON value as a JSON pointer.
fn leaves(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| leaves(x, format!("{at}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| leaves(x, format!("{at}/{i}"), out)),
        _ => out.push(at),
    }
}

#[derive(Debug, Clone)]
enum GainEdit {
    Set(Value),
    Scale(f64),
    Remove,
    Add(Value),
}

fn gain_edit() -> impl Strategy<Value = GainEdit> {
    prop_oneof![
        2 => any_json().prop_map(GainEdit::Set),
        3 => prop_oneof![Just(-1.0), Just(0.0), Just(0.5), Just(1.0), Just(1.5), Just(1e6)]
            .prop_map(GainEdit::Scale),
        1 => Just(GainEdit::Remove),
        1 => any_json().prop_map(GainEdit::Add),
    ]
}

fn apply(settings: &Value, edits: &[(prop::sample::Index, GainEdit)]) -> Value {
    let mut v = settings.clone();
    for (index, edit) in edits {
        let mut paths = Vec::new();
        leaves(&v, String::new(), &mut paths);
        if paths.is_empty() {
            break;
        }
        let path = index.get(&paths).clone();
        let (parent, key) = path.rsplit_once('/').unwrap();
        let Some(container) = v.pointer_mut(parent) else {
            continue;
        };
        match (edit, container) {
            (GainEdit::Set(x), c) => {
                if let Some(slot) = c.pointer_mut(&format!("/{key}")) {
                    *slot = x.clone();
                }
            }
            (GainEdit::Scale(k), c) => {
                if let Some(slot) = c.pointer_mut(&format!("/{key}"))
                    && let Some(x) = slot.as_f64()
                {
                    *slot = json!(x * k);
                }
            }
            (GainEdit::Remove, Value::Object(m)) => {
                m.remove(key);
            }
            (GainEdit::Remove, Value::Array(a)) => {
                a.pop();
            }
            (GainEdit::Add(x), Value::Object(m)) => {
                m.insert("unexpected".to_string(), x.clone());
            }
            _ => {}
        }
    }
    v
}

/// Whether two JSON values are equal, numbers to a few units in the last place: the API
/// speaks per-second units and the loop per-tick ones, and the conversion there and back
/// may move the last bit (0.3 × 1.5 is sent as 0.44999999999999996 and reads back 0.45).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs())
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(v, w)| same(v, w))
        }
        _ => a == b,
    }
}

/// The seed of both runners.
const SEED: u64 = 20_261_218;

fn check(ok: bool, what: String) -> Result<(), TestCaseError> {
    if ok {
        Ok(())
    } else {
        Err(TestCaseError::fail(what))
    }
}

#[test]
fn random_observation_bodies_are_refused_cleanly_or_taken_as_sent() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let mut runner = TestRunner::new(Config {
        cases: 300,
        failure_persistence: None,
        // Fixed, so the counts below are the same on every run: only a few percent of
        // these bodies are accepted, and a random seed would now and then draw none.
        rng_seed: RngSeed::Fixed(SEED),
        ..Config::default()
    });
    let accepted = std::cell::Cell::new(0);
    let strategy = prop_oneof![
        5 => observation().prop_map(|v| v.to_string()),
        1 => raw_body(),
    ];
    runner
        .run(&strategy, |body| {
            rt.block_on(async {
                let r = c
                    .post(server.url("observations"))
                    .header("content-type", "application/json")
                    .body(body.clone())
                    .send()
                    .await
                    .unwrap();
                let code = r.status().as_u16();
                let answer: Value = r.json().await.unwrap_or(Value::Null);
                check(
                    matches!(code, 201 | 400 | 413 | 422),
                    format!("{code} {answer} for {body}"),
                )?;
                if code == 201 {
                    accepted.set(accepted.get() + 1);
                    let id = answer["run_id"].as_i64().unwrap();
                    let run = get_value(&c, &server, &format!("runs/{id}")).await;
                    let sent: Value = serde_json::from_str(&body).unwrap();
                    for key in [
                        "declination_deg",
                        "hour_angle_start_deg",
                        "hour_angle_end_deg",
                    ] {
                        check(
                            same(&run["parameters"][key], &sent[key]),
                            format!(
                                "{key}: stored {} for sent {}",
                                run["parameters"][key], sent[key]
                            ),
                        )?;
                    }
                    let (code, _) =
                        crate::common::post_json(&c, &server, "observations/stop", None).await;
                    check(code == 200, format!("stop answered {code}"))?;
                    crate::common::wait_for_mode(&c, &server, "idle", Duration::from_secs(60))
                        .await;
                } else {
                    check(
                        answer["error"].as_str().is_some_and(|e| !e.is_empty()),
                        format!("{code} without a reason: {answer}"),
                    )?;
                    let status = get_value(&c, &server, "status").await;
                    check(
                        status["mode"] == "idle" && status["run_id"].is_null(),
                        format!("refused {body} yet the status is {status}"),
                    )?;
                }
                Ok(())
            })
        })
        .unwrap();
    eprintln!("{} of 300 observation bodies accepted", accepted.get());
    // Both answers were judged: a service that refused every body (or took every one)
    // would pass the checks above vacuously.
    assert!(
        (1..300).contains(&accepted.get()),
        "{} of 300 accepted",
        accepted.get()
    );
}

#[test]
fn random_gain_settings_are_refused_without_effect_or_taken_as_sent() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    // The gain guard off: in-range drive gains that make the legs ring would be rolled
    // back between a PUT and its check (serve_alarms_gains tests that).
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("unguarded.toml");
    let mut doc: toml_edit::DocumentMut = include_str!("../../../profiles/sim-50m.toml")
        .parse()
        .unwrap();
    doc["gain_guard"]["enabled"] = toml_edit::value(false);
    std::fs::write(&profile, doc.to_string()).unwrap();
    let server = Server::start(&["--profile", profile.to_str().unwrap()]);
    let c = server.client();
    let original = rt.block_on(async { settings_of(&get_value(&c, &server, "gains").await) });
    let mut runner = TestRunner::new(Config {
        cases: 300,
        failure_persistence: None,
        // Fixed, so the counts below are the same on every run: only a few percent of
        // these bodies are accepted, and a random seed would now and then draw none.
        rng_seed: RngSeed::Fixed(SEED),
        ..Config::default()
    });
    let accepted = std::cell::Cell::new(0);
    let strategy = prop::collection::vec((any::<prop::sample::Index>(), gain_edit()), 1..4);
    runner
        .run(&strategy, |edits| {
            let body = apply(&original, &edits);
            rt.block_on(async {
                let (code, answer) =
                    crate::common::put_raw(&c, &server, "gains", &body.to_string()).await;
                check(
                    matches!(code, 200 | 400 | 422),
                    format!("{code} {answer} for {body}"),
                )?;
                let now = settings_of(&get_value(&c, &server, "gains").await);
                if code == 200 {
                    accepted.set(accepted.get() + 1);
                    // Restored before judging, so a failing case leaves the next one a
                    // clean start while the runner shrinks it.
                    let (restored, _) =
                        crate::common::put_raw(&c, &server, "gains", &original.to_string()).await;
                    check(same(&now, &body), format!("sent {body}, in force {now}"))?;
                    check(restored == 200, format!("restoring answered {restored}"))?;
                } else {
                    check(
                        answer["error"].as_str().is_some_and(|e| !e.is_empty()),
                        format!("{code} without a reason: {answer}"),
                    )?;
                    check(
                        same(&now, &original),
                        format!("refused {body} yet in force {now}"),
                    )?;
                }
                Ok(())
            })
        })
        .unwrap();
    eprintln!("{} of 300 gain settings accepted", accepted.get());
    assert!(
        (1..300).contains(&accepted.get()),
        "{} of 300 accepted",
        accepted.get()
    );
}
