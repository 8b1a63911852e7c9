//! Roles, tokens, the command lease and the audit log, against the real binary: every
//! mutating endpoint refused below its role (401 without a token, 403 with too low a
//! role) with nothing changed, the token CLI, the first start's sign-in URL, `--auth off`
//! and bind rules, hand-over of the lease, and audit rows.

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::common::{
    Server, client_with, fresh_db, get_value, paper_observation, settings_of, token_add,
    trade_sign_in_code, wait_for_mode,
};
use feedtrack_testkit::signin::sign_in_code;
use serde_json::{Value, json};

/// `method path` with `token` and an optional JSON body: status, `WWW-Authenticate`, body.
async fn call(
    s: &Server,
    token: Option<&str>,
    method: &str,
    path: &str,
    body: Option<&Value>,
) -> (u16, String, Value) {
    let c = client_with(token);
    let mut r = c.request(method.parse().unwrap(), s.url(path));
    if let Some(b) = body {
        r = r.json(b);
    }
    let response = r.send().await.unwrap();
    let code = response.status().as_u16();
    let challenge = response
        .headers()
        .get("www-authenticate")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    let text = response.text().await.unwrap();
    (
        code,
        challenge,
        serde_json::from_str(&text).unwrap_or(Value::Null),
    )
}

/// What a refused request must leave as it was.
async fn state_of(s: &Server) -> Value {
    let c = s.client();
    let status = get_value(&c, s, "status").await;
    let alarms: Vec<Value> = get_value(&c, s, "alarms").await["alarms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| json!([a["id"], a["acked_at"], a["shelved_until"]]))
        .collect();
    json!({
        "mode": status["mode"], "run_id": status["run_id"],
        "gains": settings_of(&get_value(&c, s, "gains").await),
        "runs": get_value(&c, s, "runs").await["total"],
        "lease": get_value(&c, s, "lease").await["holder"],
        "alarms": alarms,
        "faults": get_value(&c, s, "faults").await["faults"],
        "schedule": get_value(&c, s, "schedule").await,
    })
}

/// The role each mutating operation of the OpenAPI document needs, by `METHOD /path` as
/// the document writes it. The test takes the operations from the document the binary
/// serves, so an operation added there and missing here fails it until it is listed.
fn role_needed(operation: &str) -> Option<&'static str> {
    Some(match operation {
        // Its credential is the first start's code, not a token: tested by
        // `first_start_prints_a_one_time_code_…`.
        "POST /session/first-admin" => "anyone",
        "POST /estop" | "POST /downloads" => "viewer",
        "POST /observations"
        | "POST /observations/stop"
        | "POST /faults/reset"
        | "PUT /gains"
        | "POST /lease"
        | "DELETE /lease"
        | "POST /lease/grant"
        | "POST /alarms/{id}/ack"
        | "POST /alarms/{id}/shelve"
        | "POST /alarms/{id}/unshelve"
        | "POST /schedule"
        | "PUT /schedule/{id}"
        | "DELETE /schedule/{id}"
        | "POST /schedule/pause"
        | "POST /schedule/resume" => "operator",
        "POST /gains/save"
        | "POST /faults"
        | "DELETE /faults"
        | "DELETE /runs/{id}"
        | "DELETE /tokens/{name}" => "admin",
        _ => return None,
    })
}

/// The mutating operations of the served document, as `(METHOD, /path)`.
fn mutating_operations(doc: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for method in ["post", "put", "patch", "delete"] {
            if item.get(method).is_some() {
                out.push((method.to_ascii_uppercase(), path.clone()));
            }
        }
    }
    out
}

#[tokio::test]
async fn every_mutating_endpoint_is_refused_below_its_role_with_nothing_changed() {
    // Two requests without a valid token per endpoint, back to back: more than the
    // default rate limit lets through, which `flood` tests.
    let server = Server::start(&[
        "--sim-park",
        "paper-start",
        "--unauthenticated-burst",
        "1000",
    ]);
    let admin = server.token.clone().unwrap();
    let viewer = token_add(&server.db, "viewer", "a-viewer");
    let operator = token_add(&server.db, "operator", "an-operator");
    // A finished run, for the delete.
    let (code, _, started) = call(
        &server,
        Some(&admin),
        "POST",
        "observations",
        Some(&paper_observation()),
    )
    .await;
    assert_eq!(code, 201, "{started}");
    let run = started["run_id"].as_i64().unwrap();
    let (code, _, _) = call(&server, Some(&admin), "POST", "observations/stop", None).await;
    assert_eq!(code, 200);
    wait_for_mode(&server.client(), &server, "idle", Duration::from_secs(30)).await;
    // A queued schedule entry, for its edit and its removal.
    let (code, _, queued) = call(
        &server,
        Some(&admin),
        "POST",
        "schedule",
        Some(&json!({"start_utc": crate::common::utc_iso_in(3600), "observation": paper_observation()})),
    )
    .await;
    assert_eq!(code, 201, "{queued}");
    let entry = queued["id"].as_i64().unwrap();

    let mut gains = settings_of(&get_value(&server.client(), &server, "gains").await);
    gains["executive"][0]["kp"] = json!(55.0);
    // Bodies the endpoints would take, so a refusal is the guard's and not the parser's.
    let body_for = |method: &str, path: &str| -> Option<Value> {
        match (method, path) {
            ("POST", "/observations") => Some(paper_observation()),
            ("PUT", "/gains") => Some(gains.clone()),
            ("POST", "/faults") => Some(json!({"kind": "tracker_dropout", "duration_s": 1.0})),
            ("POST", "/alarms/{id}/shelve") => Some(json!({"duration_s": 600})),
            ("POST", "/schedule") | ("PUT", "/schedule/{id}") => Some(json!({
                "start_utc": "2099-01-01T00:00:00Z", "observation": paper_observation()})),
            _ => None,
        }
    };
    let doc = get_value(&server.client(), &server, "openapi.json").await;
    let operations = mutating_operations(&doc);
    let unlisted: Vec<String> = operations
        .iter()
        .map(|(m, p)| format!("{m} {p}"))
        .filter(|op| role_needed(op).is_none())
        .collect();
    assert!(
        unlisted.is_empty(),
        "mutating operations of the document with no role in this test: {unlisted:?}"
    );
    let mut cases: Vec<(String, String, Option<Value>, &str)> = operations
        .iter()
        .filter(|(method, path)| role_needed(&format!("{method} {path}")) != Some("anyone"))
        .map(|(method, path)| {
            let concrete = path
                .replace("/runs/{id}", &format!("/runs/{run}"))
                .replace("/alarms/{id}", "/alarms/leg_limited")
                .replace("/tokens/{name}", "/tokens/a-viewer")
                .replace("/schedule/{id}", &format!("/schedule/{entry}"));
            assert!(
                !concrete.contains('{'),
                "no value for the parameter of {path}"
            );
            (
                method.clone(),
                concrete.trim_start_matches('/').to_string(),
                body_for(method, path),
                role_needed(&format!("{method} {path}")).unwrap(),
            )
        })
        .collect();
    eprintln!("{} mutating operations in the document", cases.len());
    assert!(cases.len() >= 15, "{cases:?}");
    // Beyond the document: fault injection under any sub-path is the admins', and an
    // endpoint nobody listed is an operator command by default.
    cases.push((
        "POST".into(),
        "faults/tracker-dropout".into(),
        Some(paper_observation()),
        "admin",
    ));
    cases.push(("POST".into(), "some/new/endpoint".into(), None, "operator"));
    let before = state_of(&server).await;
    for (method, path, body, needed) in &cases {
        let (method, path, body) = (method.as_str(), path.as_str(), body.as_ref());
        let (code, challenge, answer) = call(&server, None, method, path, body).await;
        assert_eq!(code, 401, "{method} {path} without a token: {answer}");
        assert!(
            challenge.starts_with("Bearer"),
            "{method} {path}: {challenge:?}"
        );
        let (code, _, answer) = call(&server, Some("ft_not-a-token"), method, path, body).await;
        assert_eq!(code, 401, "{method} {path} with an unknown token: {answer}");
        let below = match *needed {
            "viewer" => None,
            "operator" => Some(&viewer),
            "admin" => Some(&operator),
            other => panic!("no role {other}"),
        };
        if let Some(below) = below {
            let (code, _, answer) = call(&server, Some(below), method, path, body).await;
            assert_eq!(code, 403, "{method} {path} below {needed}: {answer}");
            let reason = answer["error"].as_str().unwrap();
            assert!(
                reason.contains(&format!("needs the {needed} role")),
                "{reason}"
            );
        }
        assert_eq!(
            state_of(&server).await,
            before,
            "{method} {path} changed something"
        );
    }
    // Reads need a token too (the dashboard's health check does not).
    for path in [
        "status",
        "runs",
        "gains",
        "profile",
        "openapi.json",
        "session",
        "schedule",
    ] {
        assert_eq!(
            call(&server, None, "GET", path, None).await.0,
            401,
            "{path}"
        );
        assert_eq!(
            call(&server, Some(&viewer), "GET", path, None).await.0,
            200,
            "{path}"
        );
    }
    assert_eq!(call(&server, None, "GET", "health", None).await.0, 200);
    let metrics = reqwest::get(format!("{}metrics", server.root()))
        .await
        .unwrap();
    assert_eq!(metrics.status().as_u16(), 401);
    let metrics = client_with(Some(&viewer))
        .get(format!("{}metrics", server.root()))
        .send()
        .await
        .unwrap();
    assert_eq!(metrics.status().as_u16(), 200);
    // A download link carries a one-use ticket, not the token; only the stream takes the
    // token in its query (`revoke.rs`, `hosts.rs`), and a mutation never does.
    let anonymous = client_with(None);
    let ticket = |file: &'static str| {
        let viewer = viewer.clone();
        let server = &server;
        async move {
            let path = format!("/api/v1/runs/{run}/{file}");
            let (code, _, t) = call(
                server,
                Some(&viewer),
                "POST",
                "downloads",
                Some(&json!({ "path": path })),
            )
            .await;
            assert_eq!(code, 201, "{t}");
            assert!(!t["url"].as_str().unwrap().contains(&viewer), "{t}");
            format!(
                "{}{}",
                server.root().trim_end_matches('/'),
                t["url"].as_str().unwrap()
            )
        }
    };
    let csv_link = ticket("telemetry.csv").await;
    assert!(csv_link.contains("?ticket=ftd_"), "{csv_link}");
    let csv = anonymous.get(&csv_link).send().await.unwrap();
    assert_eq!(csv.status().as_u16(), 200);
    assert!(csv.text().await.unwrap().starts_with("t_s,"));
    let again = anonymous.get(&csv_link).send().await.unwrap();
    assert_eq!(again.status().as_u16(), 401, "a ticket works once");
    let parquet_link = ticket("telemetry.parquet").await;
    let parquet = anonymous.get(&parquet_link).send().await.unwrap();
    assert_eq!(parquet.status().as_u16(), 200);
    assert!(parquet.bytes().await.unwrap().starts_with(b"PAR1"));
    // A ticket opens its own file only.
    let elsewhere = ticket("telemetry.csv")
        .await
        .replace("telemetry.csv?", "telemetry.parquet?");
    assert_eq!(
        anonymous
            .get(&elsewhere)
            .send()
            .await
            .unwrap()
            .status()
            .as_u16(),
        401
    );
    let (code, _, why) = call(
        &server,
        Some(&viewer),
        "POST",
        "downloads",
        Some(&json!({ "path": "/api/v1/audit" })),
    )
    .await;
    assert_eq!(code, 422, "only downloads take a ticket: {why}");
    for path in [
        format!("runs/{run}/telemetry.csv?access_token={viewer}"),
        format!("runs?limit=5&access_token={viewer}"),
    ] {
        let refused = anonymous.get(server.url(&path)).send().await.unwrap();
        assert_eq!(
            refused.status().as_u16(),
            401,
            "the token in a link's URL: {path}"
        );
    }
    let refused = anonymous
        .get(server.url(&format!("runs/{run}/telemetry.parquet")))
        .send()
        .await
        .unwrap();
    assert_eq!(refused.status().as_u16(), 401, "no token, no file");
    let stop = anonymous
        .post(server.url(&format!("estop?access_token={admin}")))
        .send()
        .await
        .unwrap();
    assert_eq!(stop.status().as_u16(), 401);
    // The audit log is the admins'.
    assert_eq!(
        call(&server, Some(&operator), "GET", "audit", None).await.0,
        403
    );

    // E-stop: any signed-in user, no lease.
    let (code, _, answer) = call(&server, Some(&viewer), "POST", "estop", None).await;
    assert_eq!(code, 200, "{answer}");
    wait_for_mode(
        &server.client(),
        &server,
        "estopped",
        Duration::from_secs(5),
    )
    .await;
    assert_eq!(call(&server, None, "POST", "estop", None).await.0, 401);
}

/// The files of a SQLite database in WAL mode, read whole.
fn database_bytes(db: &std::path::Path) -> Vec<u8> {
    let mut all = Vec::new();
    for suffix in ["", "-wal", "-shm"] {
        if let Ok(mut f) = std::fs::File::open(format!("{}{suffix}", db.display())) {
            f.read_to_end(&mut all).unwrap();
        }
    }
    all
}

fn feedtrack(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args(args)
        .output()
        .unwrap()
}

#[tokio::test]
async fn token_cli_round_trip_revoked_tokens_refused_and_only_hashes_stored() {
    let db = fresh_db();
    let dbs = db.to_str().unwrap();
    let alice = token_add(&db, "operator", "alice");
    assert!(alice.starts_with("ft_") && alice.len() == 67, "{alice}");
    let dup = feedtrack(&[
        "token", "add", "--role", "viewer", "--name", "alice", "--db", dbs,
    ]);
    assert!(!dup.status.success());
    assert!(
        String::from_utf8_lossy(&dup.stderr).contains("already exists"),
        "{dup:?}"
    );
    let bad = feedtrack(&[
        "token",
        "add",
        "--role",
        "superuser",
        "--name",
        "bob",
        "--db",
        dbs,
    ]);
    assert!(!bad.status.success());
    let bad = String::from_utf8_lossy(&bad.stderr).to_string();
    assert!(bad.contains("superuser") && bad.contains("viewer"), "{bad}");

    let server = Server::start_with(&["--db", dbs], false);
    assert!(
        sign_in_code(&server.notice).is_none(),
        "tokens exist: no first admin: {}",
        server.notice
    );
    let (code, _, s) = call(&server, Some(&alice), "GET", "session", None).await;
    assert_eq!(code, 200);
    assert_eq!(s["name"], "alice");
    assert_eq!(s["role"], "operator");
    assert_eq!(s["may"]["command"], true);
    assert_eq!(s["may"]["administer"], false);

    let list = feedtrack(&["token", "list", "--db", dbs]);
    let list = String::from_utf8(list.stdout).unwrap();
    let row = list
        .lines()
        .find(|l| l.starts_with("alice "))
        .unwrap_or_else(|| panic!("{list}"));
    assert!(
        row.contains("operator") && row.trim_end().ends_with('-'),
        "{row}"
    );
    assert!(!list.contains(&alice), "the list never shows a token");

    let revoked = feedtrack(&["token", "revoke", "alice", "--db", dbs]);
    assert!(revoked.status.success(), "{revoked:?}");
    let (code, challenge, answer) = call(&server, Some(&alice), "GET", "status", None).await;
    assert_eq!(code, 401, "{answer}");
    assert!(challenge.contains("invalid_token"), "{challenge}");
    let again = feedtrack(&["token", "revoke", "alice", "--db", dbs]);
    assert!(!again.status.success());
    let list = String::from_utf8(feedtrack(&["token", "list", "--db", dbs]).stdout).unwrap();
    let row = list.lines().find(|l| l.starts_with("alice ")).unwrap();
    assert!(!row.trim_end().ends_with(" -"), "revoked has a date: {row}");

    server.terminate();
    let bytes = database_bytes(&db);
    assert!(bytes.len() > 4096);
    let admin_text = {
        let t = token_add(&db, "admin", "carol");
        assert!(
            !database_bytes(&db)
                .windows(t.len())
                .any(|w| w == t.as_bytes())
        );
        t
    };
    for t in [&alice, &admin_text] {
        assert!(
            !bytes.windows(t.len()).any(|w| w == t.as_bytes()),
            "{t} is in the database"
        );
    }
}

#[tokio::test]
async fn first_start_prints_a_one_time_code_that_makes_the_admin_once_and_a_second_start_none() {
    let db = fresh_db();
    let dbs = db.to_str().unwrap();
    // Restarted before anyone signed in: a new code, and the old one is dead.
    let early = Server::start_signed_out(&["--db", dbs]);
    let stale = sign_in_code(&early.notice)
        .unwrap_or_else(|| panic!("{}", early.notice))
        .to_string();
    early.terminate();

    let first = Server::start_signed_out(&["--db", dbs]);
    let notice = first.notice.clone();
    let at = notice.find("http://").unwrap_or_else(|| panic!("{notice}"));
    let url = notice[at..].split_whitespace().next().unwrap();
    assert!(
        url.starts_with(&format!("{}#sign-in=ftc_", first.root())),
        "{url}"
    );
    let code = sign_in_code(&notice).unwrap();
    assert_eq!(code.len(), 4 + 64, "{code}");
    assert_ne!(code, stale, "each start has its own code");
    assert!(!notice.contains("ft_"), "no token in the output: {notice}");

    let root = first.root();
    assert_eq!(trade_sign_in_code(&root, &stale).0, 403, "a restart's code");
    assert_eq!(trade_sign_in_code(&root, "ftc_0").0, 403);
    let (status, made) = trade_sign_in_code(&root, code);
    assert_eq!(status, 201, "{made}");
    assert_eq!(
        (made["name"].as_str(), made["role"].as_str()),
        (Some("first-admin"), Some("admin"))
    );
    let token = made["token"].as_str().unwrap().to_string();
    assert!(token.starts_with("ft_") && token.len() == 3 + 64, "{token}");
    let (code_again, again) = trade_sign_in_code(&root, code);
    assert_eq!(code_again, 409, "the code works once: {again}");
    assert!(
        again["error"]
            .as_str()
            .unwrap()
            .contains("feedtrack token add"),
        "{again}"
    );
    let (status, _, s) = call(&first, Some(&token), "GET", "session", None).await;
    assert_eq!(status, 200);
    assert_eq!(
        (s["name"].as_str(), s["role"].as_str(), s["auth"].as_bool()),
        (Some("first-admin"), Some("admin"), Some(true))
    );
    // The audit log has the four tries, and no code in them.
    let (status, _, page) = call(&first, Some(&token), "GET", "audit?limit=100", None).await;
    assert_eq!(status, 200, "{page}");
    let tries: Vec<&Value> = page["entries"]
        .as_array()
        .unwrap_or_else(|| panic!("{page}"))
        .iter()
        .filter(|r| r["path"] == "/api/v1/session/first-admin")
        .collect();
    let statuses: Vec<i64> = tries
        .iter()
        .map(|r| r["status"].as_i64().unwrap())
        .collect();
    assert_eq!(statuses.iter().filter(|s| **s == 403).count(), 2, "{page}");
    assert_eq!(statuses.iter().filter(|s| **s == 201).count(), 1, "{page}");
    assert_eq!(statuses.iter().filter(|s| **s == 409).count(), 1, "{page}");
    let text = page.to_string();
    assert!(!text.contains(code) && !text.contains(&stale), "{text}");
    first.terminate();

    // Tokens exist: no code, the way to make a token instead, the first admin kept.
    let second = Server::start_with(
        &[
            "--db",
            dbs,
            "--unauthenticated-burst",
            "3",
            "--unauthenticated-per-s",
            "0.1",
        ],
        false,
    );
    assert!(sign_in_code(&second.notice).is_none(), "{}", second.notice);
    assert!(
        second.notice.contains("feedtrack token add"),
        "{}",
        second.notice
    );
    let (status, _, s) = call(&second, Some(&token), "GET", "session", None).await;
    assert_eq!((status, s["name"].as_str()), (200, Some("first-admin")));
    let list = String::from_utf8(feedtrack(&["token", "list", "--db", dbs]).stdout).unwrap();
    assert_eq!(
        list.lines()
            .filter(|l| l.starts_with("first-admin "))
            .count(),
        1,
        "{list}"
    );
    // Codes cannot be tried at speed: the trade is rate-limited like every request
    // without a token (a burst of 3 here, then one each 10 s).
    let statuses: Vec<u16> = (0..8)
        .map(|_| trade_sign_in_code(&second.root(), code).0)
        .collect();
    assert_eq!(
        statuses.iter().filter(|s| **s == 429).count(),
        5,
        "{statuses:?}"
    );
    assert!(statuses[..3].iter().all(|s| *s == 409), "{statuses:?}");
}

#[tokio::test]
async fn auth_off_is_refused_beyond_loopback_and_announced_on_loopback() {
    let db = fresh_db();
    let refused = feedtrack(&[
        "serve",
        "--listen",
        "0.0.0.0:0",
        "--auth",
        "off",
        "--db",
        db.to_str().unwrap(),
    ]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("--auth off is allowed only on a loopback address"),
        "{err}"
    );
    assert!(!db.exists(), "refused before anything was opened");

    let server = Server::start(&["--auth", "off"]);
    assert!(server.token.is_none());
    assert!(server.notice.contains("AUTH OFF"), "{}", server.notice);
    let (code, _, s) = call(&server, None, "GET", "session", None).await;
    assert_eq!(code, 200);
    assert_eq!(s["auth"], false);
    assert_eq!(s["role"], "admin");
    assert_eq!(s["holds_lease"], true);
    let gains = settings_of(&get_value(&server.client(), &server, "gains").await);
    assert_eq!(
        call(&server, None, "PUT", "gains", Some(&gains)).await.0,
        200
    );
}

/// Starts `serve` on every interface with `extra`, and returns what it wrote on stderr
/// before it was stopped.
fn stderr_of_wide_bind(extra: &[&str]) -> String {
    let db = fresh_db();
    let mut child = Command::new(env!("CARGO_BIN_EXE_feedtrack"))
        .args([
            "serve",
            "--listen",
            "0.0.0.0:0",
            "--db",
            db.to_str().unwrap(),
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert!(line.contains("serving http://0.0.0.0:"), "{line}");
    out.read_line(&mut line).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    err
}

#[test]
fn a_wide_bind_without_tls_warns_loudly_unless_a_tls_proxy_is_declared() {
    let err = stderr_of_wide_bind(&[]);
    assert!(
        err.contains("WARNING") && err.contains("WITHOUT TLS"),
        "{err}"
    );
    let err = stderr_of_wide_bind(&["--tls-proxy"]);
    assert!(!err.contains("WITHOUT TLS"), "{err}");
}

#[tokio::test]
async fn the_lease_admits_one_console_hands_over_and_never_blocks_estop() {
    let server = Server::start_with(&[], false);
    let admin = server.token.clone().unwrap();
    let op1 = token_add(&server.db, "operator", "op1");
    let op2 = token_add(&server.db, "operator", "op2");
    let viewer = token_add(&server.db, "viewer", "watcher");
    let gains = settings_of(&get_value(&server.client(), &server, "gains").await);

    // Free: nobody may command until someone takes control.
    let (code, _, a) = call(&server, Some(&op1), "PUT", "gains", Some(&gains)).await;
    assert_eq!(code, 409, "{a}");
    assert!(
        a["error"]
            .as_str()
            .unwrap()
            .contains("nobody holds the command lease"),
        "{a}"
    );

    let (code, _, l) = call(&server, Some(&op1), "POST", "lease", None).await;
    assert_eq!((code, l["holder"].as_str()), (200, Some("op1")), "{l}");
    let (code, _, a) = call(&server, Some(&op2), "POST", "lease", None).await;
    assert_eq!(code, 409);
    assert!(a["error"].as_str().unwrap().contains("\"op1\""), "{a}");
    let (code, _, a) = call(&server, Some(&op2), "PUT", "gains", Some(&gains)).await;
    assert_eq!(code, 409);
    assert!(
        a["error"].as_str().unwrap().contains("held by \"op1\""),
        "{a}"
    );
    assert_eq!(
        call(&server, Some(&op1), "PUT", "gains", Some(&gains))
            .await
            .0,
        200
    );
    let l = call(&server, Some(&viewer), "GET", "lease", None).await.2;
    assert_eq!(
        (l["holder"].as_str(), l["requested_by"].as_str()),
        (Some("op1"), Some("op2"))
    );

    // Only the holder hands over.
    assert_eq!(
        call(&server, Some(&op2), "POST", "lease/grant", None)
            .await
            .0,
        409
    );
    let (code, _, l) = call(&server, Some(&op1), "POST", "lease/grant", None).await;
    assert_eq!((code, l["holder"].as_str()), (200, Some("op2")), "{l}");
    assert_eq!(
        call(&server, Some(&op1), "PUT", "gains", Some(&gains))
            .await
            .0,
        409
    );
    assert_eq!(
        call(&server, Some(&op2), "PUT", "gains", Some(&gains))
            .await
            .0,
        200
    );
    let s = call(&server, Some(&op2), "GET", "session", None).await.2;
    assert_eq!(s["holds_lease"], true);

    // E-stop needs no lease, from anyone signed in.
    assert_eq!(
        call(&server, Some(&viewer), "POST", "estop", None).await.0,
        200
    );
    wait_for_mode(
        &server.client(),
        &server,
        "estopped",
        Duration::from_secs(5),
    )
    .await;

    // Force is the admins'; release is the holder's.
    let (code, _, a) = call(
        &server,
        Some(&op1),
        "POST",
        "lease",
        Some(&json!({"force": true})),
    )
    .await;
    assert_eq!(code, 403, "{a}");
    let (code, _, l) = call(
        &server,
        Some(&admin),
        "POST",
        "lease",
        Some(&json!({"force": true})),
    )
    .await;
    assert_eq!(code, 200);
    assert!(
        l["holder"].as_str().unwrap().starts_with("first-admin"),
        "{l}"
    );
    assert_eq!(
        call(&server, Some(&op2), "DELETE", "lease", None).await.0,
        409
    );
    let (code, _, l) = call(&server, Some(&admin), "DELETE", "lease", None).await;
    assert_eq!((code, l["holder"].clone()), (200, Value::Null));
}

#[tokio::test]
async fn the_lease_lapses_without_activity_from_its_holder() {
    let server = Server::start_with(&["--lease-timeout-s", "1"], false);
    let op1 = token_add(&server.db, "operator", "op1");
    let op2 = token_add(&server.db, "operator", "op2");
    assert_eq!(
        call(&server, Some(&op1), "POST", "lease", None).await.0,
        200
    );
    assert_eq!(
        call(&server, Some(&op2), "POST", "lease", None).await.0,
        409
    );
    tokio::time::sleep(Duration::from_millis(1300)).await;
    let (code, _, l) = call(&server, Some(&op2), "POST", "lease", None).await;
    assert_eq!((code, l["holder"].as_str()), (200, Some("op2")), "{l}");
}

#[tokio::test]
async fn accepted_and_refused_commands_land_in_the_audit_log() {
    let t0 = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_millis() as i64;
    let server = Server::start(&[]);
    let admin = server.token.clone().unwrap();
    let viewer = token_add(&server.db, "viewer", "v1");
    let gains = settings_of(&get_value(&server.client(), &server, "gains").await);
    assert_eq!(
        call(&server, Some(&admin), "PUT", "gains", Some(&gains))
            .await
            .0,
        200
    );
    let obs = json!({"declination_deg": 30.0, "hour_angle_start_deg": -8.0, "hour_angle_end_deg": 8.0, "label": "audit me"});
    assert_eq!(
        call(&server, Some(&viewer), "POST", "observations", Some(&obs))
            .await
            .0,
        403
    );
    assert_eq!(call(&server, None, "POST", "estop", None).await.0, 401);
    // Reads are not audited.
    get_value(&server.client(), &server, "status").await;
    let t1 = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_millis() as i64;

    let (code, _, page) = call(&server, Some(&admin), "GET", "audit?limit=10", None).await;
    assert_eq!(code, 200, "{page}");
    // The helpers' own sign-in and POST /lease, then ours, newest first.
    assert_eq!(page["total"], 5, "{page}");
    let e = page["entries"].as_array().unwrap();
    assert_eq!(
        (
            e[4]["who"].as_str(),
            e[4]["path"].as_str(),
            e[4]["status"].as_i64(),
            e[4]["summary"].as_str()
        ),
        (
            Some("anonymous"),
            Some("/api/v1/session/first-admin"),
            Some(201),
            Some(r#"{"code":"(not kept)"}"#)
        )
    );
    let admin_name = e[3]["who"].as_str().unwrap();
    assert_eq!(
        (
            e[3]["method"].as_str(),
            e[3]["path"].as_str(),
            e[3]["status"].as_i64()
        ),
        (Some("POST"), Some("/api/v1/lease"), Some(200))
    );

    assert_eq!(e[2]["who"], admin_name);
    assert_eq!(e[2]["role"], "admin");
    assert_eq!(
        (e[2]["method"].as_str(), e[2]["path"].as_str()),
        (Some("PUT"), Some("/api/v1/gains"))
    );
    assert_eq!(e[2]["status"], 200);
    assert_eq!(e[2]["reason"], "");
    assert!(
        e[2]["summary"].as_str().unwrap().starts_with('{'),
        "{}",
        e[2]
    );

    assert_eq!(e[1]["who"], "v1");
    assert_eq!(e[1]["role"], "viewer");
    assert_eq!(
        (e[1]["method"].as_str(), e[1]["path"].as_str()),
        (Some("POST"), Some("/api/v1/observations"))
    );
    assert_eq!(e[1]["status"], 403);
    assert!(
        e[1]["reason"]
            .as_str()
            .unwrap()
            .contains("needs the operator role"),
        "{}",
        e[1]
    );
    assert!(
        e[1]["summary"]
            .as_str()
            .unwrap()
            .contains("\"label\":\"audit me\""),
        "{}",
        e[1]
    );

    assert_eq!(e[0]["who"], "anonymous");
    assert_eq!(e[0]["role"], Value::Null);
    assert_eq!(
        (e[0]["path"].as_str(), e[0]["status"].as_i64()),
        (Some("/api/v1/estop"), Some(401))
    );
    assert!(
        e[0]["reason"].as_str().unwrap().contains("bearer token"),
        "{}",
        e[0]
    );
    for row in e {
        let at = row["at_ms"].as_i64().unwrap();
        assert!((t0..=t1).contains(&at), "{row}: when");
    }
    assert_eq!(
        call(&server, Some(&admin), "GET", "audit?limit=0", None)
            .await
            .0,
        400
    );

    // The OpenAPI document declares the bearer scheme, and /health needs none.
    let doc = get_value(&server.client(), &server, "openapi.json").await;
    assert_eq!(
        doc["components"]["securitySchemes"]["bearer"]["scheme"],
        "bearer"
    );
    assert!(
        doc["security"][0]["bearer"].is_array(),
        "{}",
        doc["security"]
    );
    assert_eq!(doc["paths"]["/health"]["get"]["security"], json!([{}]));
}

#[tokio::test]
async fn a_method_no_endpoint_takes_is_a_405_for_anyone_and_changes_nothing() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let anonymous = reqwest::Client::new();
    for (client, who) in [(&anonymous, "anonymous"), (&server.client(), "admin")] {
        for path in ["estop", "observations", "faults", "alarms/estop/ack"] {
            let r = client
                .request(reqwest::Method::TRACE, server.url(path))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 405, "{who} TRACE {path}");
        }
    }
    let status = get_value(&server.client(), &server, "status").await;
    assert_eq!(status["mode"], "idle");
}
