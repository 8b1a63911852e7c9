//! The host allow-list against the real binary: a request or WebSocket upgrade whose
//! `Host` is not a name the console answers under (a DNS-rebinding page's) is refused
//! with 421 before the guard, with and without auth, changing nothing and writing
//! nothing to the database; `--allowed-host` adds a name, and a bad one is refused at
//! start.

use std::io::{Read, Write};
use std::time::Duration;

use crate::common::{Server, get_value, token_add};

/// `method path` sent on a plain socket with `Host: host` and `extra` header lines: the
/// status and what followed the head (read to the end, or only the head for a 101).
fn raw(server: &Server, method: &str, path: &str, host: &str, extra: &[&str]) -> (u16, String) {
    let authority = server.authority();
    let mut socket = std::net::TcpStream::connect(&authority).expect("the service accepts");
    socket
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut head = format!("{method} {path} HTTP/1.1\r\nHost: {host}\r\n");
    for line in extra {
        head.push_str(line);
        head.push_str("\r\n");
    }
    if !extra.iter().any(|l| l.starts_with("Upgrade")) {
        head.push_str("Content-Length: 0\r\nConnection: close\r\n");
    }
    head.push_str("\r\n");
    socket.write_all(head.as_bytes()).unwrap();
    let mut answer = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        let n = socket.read(&mut buf).unwrap_or(0);
        if n == 0 {
            break;
        }
        answer.extend_from_slice(&buf[..n]);
        if answer.starts_with(b"HTTP/1.1 101") && answer.windows(4).any(|w| w == b"\r\n\r\n") {
            break;
        }
    }
    let answer = String::from_utf8_lossy(&answer).to_string();
    let code = answer
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status in {answer:?}"));
    let body = answer
        .split_once("\r\n\r\n")
        .map_or("", |(_, b)| b)
        .to_string();
    (code, body)
}

/// The database's file and its write-ahead log, read whole (not the shared-memory index,
/// which readers write to).
fn written(db: &std::path::Path) -> Vec<u8> {
    let mut all = Vec::new();
    for suffix in ["", "-wal"] {
        if let Ok(mut f) = std::fs::File::open(format!("{}{suffix}", db.display())) {
            f.read_to_end(&mut all).unwrap();
        }
    }
    all
}

fn port_of(server: &Server) -> String {
    server
        .root()
        .trim_end_matches('/')
        .rsplit(':')
        .next()
        .unwrap()
        .to_string()
}

/// The request head of a WebSocket upgrade of the stream.
const UPGRADE: [&str; 4] = [
    "Upgrade: websocket",
    "Connection: Upgrade",
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
    "Sec-WebSocket-Version: 13",
];

#[tokio::test]
async fn a_foreign_host_is_refused_before_the_guard_and_writes_nothing() {
    let server = Server::start(&["--sim-park", "paper-start"]);
    let c = server.client();
    let port = port_of(&server);
    // A token never used yet: the guard would note its first use in the database.
    let fresh = token_add(&server.db, "admin", "rebinding-victim");
    let bearer = format!("Authorization: Bearer {fresh}");
    let audit_before = get_value(&c, &server, "audit?limit=1").await["total"].clone();
    let before = written(&server.db);
    let foreign = format!("evil.example:{port}");
    for (method, path) in [
        ("POST", "/api/v1/estop".to_string()),
        ("POST", "/api/v1/observations/stop".to_string()),
        ("GET", "/api/v1/status".to_string()),
        ("GET", "/api/v1/health".to_string()),
        ("GET", "/metrics".to_string()),
        ("GET", "/".to_string()),
    ] {
        let (code, body) = raw(&server, method, &path, &foreign, &[&bearer]);
        assert_eq!(code, 421, "{method} {path}: {body}");
        assert!(
            body.contains("evil.example") && body.contains("--allowed-host"),
            "{method} {path}: {body}"
        );
    }
    // The stream: an upgrade with the token in its query, as the dashboard opens it.
    let stream = format!("/api/v1/stream?access_token={fresh}");
    let (code, body) = raw(&server, "GET", &stream, &foreign, &UPGRADE);
    assert_eq!(code, 421, "the upgrade: {body}");
    // The same name in `Origin` too, as a rebinding page sends it: still refused.
    let origin = format!("Origin: http://evil.example:{port}");
    let (code, _) = raw(
        &server,
        "POST",
        "/api/v1/estop",
        &foreign,
        &[&bearer, &origin],
    );
    assert_eq!(code, 421);
    // A `Host` that is no host at all.
    let (code, _) = raw(
        &server,
        "POST",
        "/api/v1/estop",
        "127.0.0.1:80:80",
        &[&bearer],
    );
    assert_eq!(code, 421);
    assert!(
        written(&server.db) == before,
        "a refused host wrote to the database"
    );
    let status = get_value(&c, &server, "status").await;
    assert_eq!(status["mode"], "idle", "{status}");
    assert_eq!(
        get_value(&c, &server, "audit?limit=1").await["total"],
        audit_before
    );

    // The console's own names, whatever the port; the upgrade goes through.
    for host in [
        format!("localhost:{port}"),
        format!("127.0.0.1:{port}"),
        "LocalHost".to_string(),
    ] {
        let (code, body) = raw(&server, "GET", "/api/v1/health", &host, &[]);
        assert_eq!(code, 200, "{host}: {body}");
    }
    let (code, body) = raw(
        &server,
        "GET",
        &stream,
        &format!("localhost:{port}"),
        &UPGRADE,
    );
    assert_eq!(code, 101, "{body}");
    // The Dockerfile's health check, an HTTP/1.0 request without any `Host` (no browser
    // sends one without it).
    let authority = server.authority();
    let mut probe = std::net::TcpStream::connect(&authority).unwrap();
    probe
        .write_all(b"GET /api/v1/health HTTP/1.0\r\n\r\n")
        .unwrap();
    let mut answer = String::new();
    probe.read_to_string(&mut answer).unwrap();
    assert!(answer.contains("\"status\":\"ok\""), "{answer}");
    // The same request as the first refused one, from an allowed name, acts and is
    // audited: what the comparison above would have seen.
    let (code, body) = raw(
        &server,
        "POST",
        "/api/v1/estop",
        &format!("localhost:{port}"),
        &[&bearer],
    );
    assert_eq!(code, 200, "{body}");
    // Its audit row is queued before the answer and stored just after it.
    let mut polls = 0;
    while written(&server.db) == before {
        polls += 1;
        assert!(polls < 100, "an allowed host's E-stop was not audited");
        std::thread::sleep(Duration::from_millis(50));
    }
    crate::common::wait_for_mode(&c, &server, "estopped", Duration::from_secs(5)).await;
}

#[tokio::test]
async fn with_auth_off_a_foreign_host_still_cannot_command_and_allowed_hosts_extend_the_list() {
    let server = Server::start(&["--auth", "off", "--allowed-host", "Console.Example"]);
    let c = server.client();
    let port = port_of(&server);
    let before = written(&server.db);
    let (code, body) = raw(
        &server,
        "POST",
        "/api/v1/estop",
        &format!("evil.example:{port}"),
        &[],
    );
    assert_eq!(code, 421, "{body}");
    let (code, body) = raw(
        &server,
        "GET",
        "/api/v1/stream",
        &format!("evil.example:{port}"),
        &UPGRADE,
    );
    assert_eq!(code, 421, "{body}");
    // `GET /audit` waits for the audit rows queued before it: none may land after this.
    get_value(&c, &server, "audit?limit=1").await;
    assert!(
        written(&server.db) == before,
        "a refused host wrote to the database"
    );
    assert_eq!(get_value(&c, &server, "status").await["mode"], "idle");
    // The name given with --allowed-host, in any case and on any port, is answered.
    let (code, body) = raw(
        &server,
        "GET",
        "/api/v1/stream",
        "console.example",
        &UPGRADE,
    );
    assert_eq!(code, 101, "{body}");
    let (code, body) = raw(
        &server,
        "POST",
        "/api/v1/estop",
        &format!("CONSOLE.example:{port}"),
        &[],
    );
    assert_eq!(code, 200, "{body}");
    crate::common::wait_for_mode(&c, &server, "estopped", Duration::from_secs(5)).await;
}

#[test]
fn a_bad_allowed_host_is_refused_at_start_naming_it() {
    for (value, why) in [
        ("http://console.example", "is a URL"),
        ("console.example:8080", "has a port"),
        ("con sole", "is not a host name"),
    ] {
        let db = crate::common::fresh_db();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_feedtrack"))
            .args([
                "serve",
                "--listen",
                "127.0.0.1:0",
                "--allowed-host",
                value,
                "--db",
            ])
            .arg(&db)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--allowed-host") && err.contains(why),
            "{value}: {err}"
        );
        assert!(!db.exists(), "{value}: the database was created");
    }
}
