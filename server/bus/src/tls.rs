//! The bus's identities: mutual TLS with one certificate authority per machine, and
//! access control by the certificate's common name.
//!
//! A node's certificate names the roles it may serve (`tracker`, `actuators+winches`,
//! `tracker+actuators+winches` for a whole simulated plant): the authority's signature
//! vouches for them, so the console needs no list of its nodes. The console is the
//! router every message passes, and it lets a node publish only its roles' streams and
//! subscribe only to what its roles are sent ([`access_control`]); everything else is
//! refused by Zenoh and counted (`GET /bus`, `acl_refused`). A connection whose
//! certificate the authority did not sign is refused in the handshake.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::Context;
use feedtrack_profile::BusTls;
use feedtrack_rt::drivers::Role;
use serde_json::{Value, json};

use crate::topic::Topic;

/// The console's common name; it serves no role.
pub const CONSOLE_NAME: &str = "feedtrack console";

/// The common name of a node certificate for `roles` (in the order of [`Role::ALL`]).
pub fn common_name(roles: &[Role]) -> String {
    Role::ALL
        .iter()
        .filter(|r| roles.contains(r))
        .map(|r| r.name())
        .collect::<Vec<_>>()
        .join("+")
}

/// The roles a node certificate's common name grants (`None`: not a node's name).
pub fn roles_of(name: &str) -> Option<Vec<Role>> {
    let mut roles = Vec::new();
    for word in name.split('+') {
        let role = Role::ALL.into_iter().find(|r| r.name() == word)?;
        if roles.contains(&role) {
            return None;
        }
        roles.push(role);
    }
    (common_name(&roles) == name).then_some(roles)
}

/// Every node name: one per non-empty set of roles.
fn all_node_names() -> Vec<(String, Vec<Role>)> {
    (1u8..8)
        .map(|bits| {
            let roles: Vec<Role> = Role::ALL
                .into_iter()
                .enumerate()
                .filter(|(i, _)| bits & (1 << i) != 0)
                .map(|(_, r)| r)
                .collect();
            (common_name(&roles), roles)
        })
        .collect()
}

/// The common name of the PEM certificate at `path`.
pub fn certificate_name(path: &Path) -> anyhow::Result<String> {
    let text = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (_, pem) = x509_parser::pem::parse_x509_pem(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a PEM certificate: {e}", path.display()))?;
    let cert = pem
        .parse_x509()
        .map_err(|e| anyhow::anyhow!("{}: not an X.509 certificate: {e}", path.display()))?;
    let name = cert
        .subject()
        .iter_common_name()
        .next()
        .and_then(|cn| cn.as_str().ok())
        .ok_or_else(|| anyhow::anyhow!("{}: the certificate has no common name", path.display()))?;
    Ok(name.to_string())
}

/// Refuses a node whose certificate does not grant every role it would serve: the
/// console's access control would drop its messages, so it is said at start instead.
pub fn check_node_identity(tls: &BusTls, roles: &[Role]) -> anyhow::Result<()> {
    let name = certificate_name(&tls.certificate)?;
    let granted = roles_of(&name).ok_or_else(|| {
        anyhow::anyhow!(
            "network.tls.certificate {}: its common name {name:?} names no node roles \
             (expected e.g. \"tracker\" or \"actuators+winches\"; `feedtrack cert` makes them)",
            tls.certificate.display()
        )
    })?;
    let missing: Vec<&str> = roles
        .iter()
        .filter(|r| !granted.contains(r))
        .map(|r| r.name())
        .collect();
    if !missing.is_empty() {
        anyhow::bail!(
            "network.tls.certificate {} is for {name:?}: it does not grant {} (the console \
             would refuse those streams)",
            tls.certificate.display(),
            missing.join(", ")
        );
    }
    Ok(())
}

/// What a role's node publishes.
fn outputs(role: Role) -> Vec<Topic> {
    let mut topics = match role {
        Role::Tracker => vec![Topic::Cabin],
        Role::Actuators => vec![Topic::Legs, Topic::GainsInForce],
        Role::Winches => vec![Topic::Winches],
    };
    topics.push(Topic::Pong(role));
    topics
}

/// What a role's node is sent.
fn inputs(role: Role) -> Vec<Topic> {
    let mut topics = match role {
        Role::Tracker => vec![Topic::Laser],
        Role::Actuators => vec![Topic::LegCommands, Topic::SetGains],
        Role::Winches => vec![Topic::CableCommands],
    };
    topics.push(Topic::Ping);
    topics
}

/// The console's access control: by default nothing; a node may put only its roles'
/// streams and subscribe only to what its roles are sent (and the router may pass it
/// only those); a node that serves the actuators or the winches (a simulated plant
/// without the tracker) may send the laser head's samples to a tracker node.
pub fn access_control(prefix: &str) -> Value {
    let keys = |topics: &[Topic]| -> Vec<String> { topics.iter().map(|t| t.key(prefix)).collect() };
    let names = all_node_names();
    let holders = |f: &dyn Fn(&[Role]) -> bool| -> Vec<String> {
        names
            .iter()
            .filter(|(_, roles)| f(roles))
            .map(|(n, _)| n.clone())
            .collect()
    };
    let mut subjects = Vec::new();
    let mut rules = Vec::new();
    let mut policies = Vec::new();
    let mut grant =
        |subject: &str, names: Vec<String>, sends: Vec<String>, is_sent: Vec<String>| {
            subjects.push(json!({"id": subject, "cert_common_names": names}));
            let ids = [
                ("put", "ingress", &sends),
                ("declare_subscriber", "egress", &sends),
                ("declare_subscriber", "ingress", &is_sent),
                ("put", "egress", &is_sent),
            ]
            .map(|(message, flow, key_exprs)| {
                let id = format!("{subject}-{message}-{flow}");
                rules.push(json!({"id": id, "messages": [message], "flows": [flow],
                "permission": "allow", "key_exprs": key_exprs}));
                id
            });
            policies.push(json!({"rules": ids, "subjects": [subject]}));
        };
    for role in Role::ALL {
        grant(
            role.name(),
            holders(&|roles| roles.contains(&role)),
            keys(&outputs(role)),
            keys(&inputs(role)),
        );
    }
    grant(
        "laser-source",
        holders(&|roles| roles.iter().any(|r| *r != Role::Tracker)),
        keys(&[Topic::Laser]),
        keys(&[Topic::Ping]),
    );
    json!({
        "enabled": true,
        "default_permission": "deny",
        "subjects": subjects,
        "rules": rules,
        "policies": policies,
    })
}

fn json_path(p: &Path) -> String {
    Value::String(p.display().to_string()).to_string()
}

/// Mutual TLS with this computer's `certificate` and `private_key` keys (the listening
/// or the connecting end's) set to its own files.
fn mutual_tls(
    tls: &BusTls,
    [certificate, private_key]: [&'static str; 2],
) -> Vec<(&'static str, String)> {
    vec![
        (
            "transport/link/tls/root_ca_certificate",
            json_path(&tls.ca_certificate),
        ),
        ("transport/link/tls/enable_mtls", "true".into()),
        (certificate, json_path(&tls.certificate)),
        (private_key, json_path(&tls.private_key)),
    ]
}

/// The console's Zenoh settings: mutual TLS on its listening endpoint, and the access
/// control.
pub fn console_settings(tls: &BusTls, prefix: &str) -> Vec<(&'static str, String)> {
    let mut settings = mutual_tls(
        tls,
        [
            "transport/link/tls/listen_certificate",
            "transport/link/tls/listen_private_key",
        ],
    );
    settings.extend([
        ("access_control", access_control(prefix).to_string()),
        // The access control's refusals are counted in Zenoh's statistics, which the
        // console reads from its own admin space; the access control lets no node
        // query it.
        ("adminspace/enabled", "true".into()),
        ("adminspace/permissions/read", "true".into()),
    ]);
    settings
}

/// A node's Zenoh settings: mutual TLS to the console, whose certificate must name the
/// host connected to.
pub fn node_settings(tls: &BusTls) -> Vec<(&'static str, String)> {
    let mut settings = mutual_tls(
        tls,
        [
            "transport/link/tls/connect_certificate",
            "transport/link/tls/connect_private_key",
        ],
    );
    settings.push(("transport/link/tls/verify_name_on_connect", "true".into()));
    settings
}

/// Messages the console's access control refused, from its Zenoh statistics (the
/// OpenMetrics text of its admin space): the sum of the counts of messages received and
/// dropped whose reason is the access control.
pub fn refused_in_metrics(text: &str) -> u64 {
    text.lines()
        .filter(|l| {
            l.starts_with("zenoh_rx_network_message_dropped_payload_bytes_count{")
                && l.contains("reason=\"access-control\"")
        })
        .filter_map(|l| l.rsplit(' ').next()?.trim().parse::<f64>().ok())
        .map(|n| n as u64)
        .sum()
}

/// Messages the access control of the console's `session` has refused so far, from its
/// admin space (`None`: no answer, e.g. the session is closing).
pub fn refused_by_access_control(session: &zenoh::Session) -> Option<u64> {
    use zenoh::Wait;
    // Every transport, those of nodes gone since included: a refused publisher that
    // disconnects stays counted.
    let selector = format!(
        "@/{}/router/metrics?disconnected=true;per_link=false;per_key=false;\
         descriptors=false;compression=false",
        session.zid()
    );
    let replies = session
        .get(selector)
        .timeout(std::time::Duration::from_millis(500))
        .wait()
        .ok()?;
    let mut refused = None;
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            let text = String::from_utf8_lossy(&sample.payload().to_bytes()).into_owned();
            *refused.get_or_insert(0) += refused_in_metrics(&text);
        }
    }
    refused
}

/// Connections refused in the QUIC handshake since the process started (a foreign or
/// missing certificate, a name that does not match), as Zenoh reports them: a warning
/// of its QUIC acceptor, which [`HandshakeFailures`] counts.
static HANDSHAKES_FAILED: AtomicU64 = AtomicU64::new(0);

/// The count of [`HANDSHAKES_FAILED`].
pub fn handshakes_failed() -> u64 {
    HANDSHAKES_FAILED.load(Ordering::Relaxed)
}

/// A logging layer that counts the QUIC acceptor's failed handshakes: Zenoh 1.10 has no
/// counter of its own for them, only this warning. Give it [`is_handshake_failure`] as
/// its filter, so no other event reaches it, whatever the log's own filter lets through.
pub struct HandshakeFailures;

/// Whether an event is the QUIC acceptor's warning of a failed connection.
pub fn is_handshake_failure(m: &tracing::Metadata<'_>) -> bool {
    *m.level() == tracing::Level::WARN && m.target().starts_with("zenoh_link_commons::quic")
}

impl<S: tracing::Subscriber> tracing_subscriber::Layer<S> for HandshakeFailures {
    fn on_event(&self, event: &tracing::Event<'_>, _: tracing_subscriber::layer::Context<'_, S>) {
        struct Message(bool);
        impl tracing::field::Visit for Message {
            fn record_debug(&mut self, f: &tracing::field::Field, v: &dyn std::fmt::Debug) {
                if f.name() == "message" {
                    self.0 |= format!("{v:?}").contains("acceptor failed");
                }
            }
        }
        let mut m = Message(false);
        event.record(&mut m);
        if m.0 {
            HANDSHAKES_FAILED.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The files `feedtrack cert` wrote.
#[derive(Debug, Default)]
pub struct Made {
    /// Each file's path, and whether it already existed and was kept.
    pub files: Vec<(PathBuf, bool)>,
}

/// Makes a machine's bus identities in `dir`: the authority (`ca.pem`, `ca.key`; kept
/// and reused when they exist, so nodes can be added later), the console's
/// (`console.pem`, `console.key`, valid for `console_hosts`: the names and addresses
/// nodes connect to) and one per node (`NAME.pem`, `NAME.key`, granting its roles).
/// Keys are written readable by their owner only. An existing console or node file is
/// never overwritten.
pub fn make(
    dir: &Path,
    console_hosts: &[String],
    nodes: &[(String, Vec<Role>)],
) -> anyhow::Result<Made> {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer,
        KeyPair, KeyUsagePurpose,
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot make {}", dir.display()))?;
    let mut made = Made::default();
    let ca_pem = dir.join("ca.pem");
    let ca_key = dir.join("ca.key");
    let issuer = if ca_pem.exists() || ca_key.exists() {
        let key = KeyPair::from_pem(&read(&ca_key)?)
            .map_err(|e| anyhow::anyhow!("{}: {e}", ca_key.display()))?;
        made.files
            .extend([(ca_pem.clone(), true), (ca_key.clone(), true)]);
        Issuer::from_ca_cert_pem(&read(&ca_pem)?, key)
            .map_err(|e| anyhow::anyhow!("{}: {e}", ca_pem.display()))?
    } else {
        let key = KeyPair::generate()?;
        let mut params = CertificateParams::new(Vec::<String>::new())?;
        params
            .distinguished_name
            .push(DnType::CommonName, "feedtrack bus authority");
        params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
        params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
        let cert = params.self_signed(&key)?;
        write_new(&ca_pem, &cert.pem(), false)?;
        write_new(&ca_key, &key.serialize_pem(), true)?;
        made.files.extend([(ca_pem, false), (ca_key, false)]);
        Issuer::new(params, key)
    };
    let mut leaf =
        |file: &str, name: &str, hosts: Vec<String>, server: bool| -> anyhow::Result<()> {
            let (pem, key_path) = (
                dir.join(format!("{file}.pem")),
                dir.join(format!("{file}.key")),
            );
            if pem.exists() || key_path.exists() {
                made.files.extend([(pem, true), (key_path, true)]);
                return Ok(());
            }
            let key = KeyPair::generate()?;
            let mut params = CertificateParams::new(hosts)?;
            params.distinguished_name.push(DnType::CommonName, name);
            params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
            params.extended_key_usages = if server {
                vec![
                    ExtendedKeyUsagePurpose::ServerAuth,
                    ExtendedKeyUsagePurpose::ClientAuth,
                ]
            } else {
                vec![ExtendedKeyUsagePurpose::ClientAuth]
            };
            let cert = params.signed_by(&key, &issuer)?;
            write_new(&pem, &cert.pem(), false)?;
            write_new(&key_path, &key.serialize_pem(), true)?;
            made.files.extend([(pem, false), (key_path, false)]);
            Ok(())
        };
    if !console_hosts.is_empty() {
        leaf("console", CONSOLE_NAME, console_hosts.to_vec(), true)?;
    }
    for (file, roles) in nodes {
        leaf(file, &common_name(roles), Vec::new(), false)?;
    }
    Ok(made)
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Writes a file that must not exist yet; a key readable by its owner only.
fn write_new(path: &Path, text: &str, secret: bool) -> anyhow::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(if secret { 0o600 } else { 0o644 })
        .open(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    f.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_node_name_grants_exactly_its_roles_and_nothing_else_is_a_node() {
        for (name, roles) in all_node_names() {
            assert_eq!(roles_of(&name), Some(roles.clone()), "{name}");
        }
        assert_eq!(all_node_names().len(), 7);
        assert_eq!(
            common_name(&[Role::Winches, Role::Actuators]),
            "actuators+winches"
        );
        for not_a_node in [
            CONSOLE_NAME,
            "",
            "tracker+",
            "winches+actuators",
            "tracker+tracker",
            "laser",
            "Tracker",
        ] {
            assert_eq!(roles_of(not_a_node), None, "{not_a_node:?}");
        }
    }

    /// Every topic a role's node publishes is one the console lets it put, and no other
    /// role's; so the tracker's certificate cannot put leg readings.
    #[test]
    fn the_access_control_grants_each_role_its_own_streams_only() {
        let acl = access_control("ft");
        // The strings of `field` in the entry of list `list` whose id is `id`.
        let strings = |list: &str, id: &str, field: &str| -> Vec<String> {
            acl[list]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["id"] == id)
                .unwrap_or_else(|| panic!("no {list} {id}"))[field]
                .as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_str().unwrap().to_string())
                .collect()
        };
        let rule = |id: &str| strings("rules", id, "key_exprs");
        let subject = |id: &str| strings("subjects", id, "cert_common_names");
        assert_eq!(
            rule("tracker-put-ingress"),
            ["ft/tracker/cabin", "ft/tracker/pong"]
        );
        assert_eq!(
            rule("actuators-put-ingress"),
            [
                "ft/actuators/legs",
                "ft/actuators/gains",
                "ft/actuators/pong"
            ]
        );
        assert_eq!(
            rule("actuators-declare_subscriber-ingress"),
            [
                "ft/actuators/command",
                "ft/actuators/set-gains",
                "ft/console/ping"
            ]
        );
        assert_eq!(rule("laser-source-put-ingress"), ["ft/sim/laser"]);
        assert_eq!(
            subject("tracker"),
            [
                "tracker",
                "tracker+actuators",
                "tracker+winches",
                "tracker+actuators+winches"
            ]
        );
        assert!(!subject("laser-source").contains(&"tracker".to_string()));
        assert_eq!(acl["default_permission"], "deny");
        // The whole of it is a configuration Zenoh takes.
        let mut c = zenoh::Config::default();
        c.insert_json5("access_control", &acl.to_string())
            .expect("zenoh takes the access control");
    }

    #[test]
    fn refusals_are_read_from_the_dropped_message_counts_of_the_access_control() {
        // As Zenoh 1.10 writes them (labels shortened).
        let text = "\
zenoh_rx_network_message_dropped_payload_bytes_bucket{local_id=\"a\",le=\"+Inf\",priority=\"data\",message=\"put\",protocol=\"\",reason=\"access-control\"} 100
zenoh_rx_network_message_dropped_payload_bytes_count{local_id=\"a\",priority=\"data\",message=\"put\",protocol=\"\",reason=\"access-control\"} 7
zenoh_rx_network_message_dropped_payload_bytes_sum{local_id=\"a\",priority=\"data\",message=\"put\",protocol=\"\",reason=\"access-control\"} 700
zenoh_rx_network_message_dropped_payload_bytes_count{local_id=\"a\",priority=\"control\",message=\"declare\",protocol=\"\",reason=\"access-control\"} 2
zenoh_rx_network_message_dropped_payload_bytes_count{local_id=\"a\",priority=\"data\",message=\"put\",protocol=\"\",reason=\"low-pass\"} 5
zenoh_tx_network_message_dropped_payload_bytes_count{local_id=\"a\",priority=\"data\",message=\"put\",protocol=\"\",reason=\"access-control\"} 3
# EOF
";
        assert_eq!(refused_in_metrics(text), 9);
        assert_eq!(refused_in_metrics(""), 0);
    }

    #[test]
    fn the_quic_acceptors_failures_are_counted_and_nothing_else() {
        use tracing_subscriber::prelude::*;
        let subscriber = tracing_subscriber::registry().with(
            HandshakeFailures
                .with_filter(tracing_subscriber::filter::filter_fn(is_handshake_failure)),
        );
        let before = handshakes_failed();
        tracing::subscriber::with_default(subscriber, || {
            let reason = "invalid peer certificate: BadSignature";
            tracing::warn!(target: "zenoh_link_commons::quic::unicast", "QUIC acceptor failed: {reason}");
            tracing::warn!(target: "zenoh_link_commons::quic::unicast", "QUIC acceptor failed: {reason}");
            tracing::info!(target: "zenoh_link_commons::quic::unicast", "QUIC acceptor failed: {reason}");
            tracing::warn!(target: "zenoh_link_commons::quic::unicast", "something else");
            tracing::warn!(target: "zenoh_link_tls::unicast", "QUIC acceptor failed: {reason}");
        });
        assert_eq!(handshakes_failed() - before, 2);
    }

    #[test]
    fn made_identities_name_their_roles_and_an_existing_authority_is_reused() {
        let dir = tempfile::tempdir().unwrap();
        let hosts = vec!["127.0.0.1".to_string(), "console.lan".to_string()];
        let nodes = vec![
            ("plant".to_string(), Role::ALL.to_vec()),
            ("drives".to_string(), vec![Role::Winches, Role::Actuators]),
        ];
        let made = make(dir.path(), &hosts, &nodes).unwrap();
        assert!(made.files.iter().all(|(_, kept)| !kept));
        assert_eq!(made.files.len(), 8);
        let name = |f: &str| certificate_name(&dir.path().join(f)).unwrap();
        assert_eq!(name("console.pem"), CONSOLE_NAME);
        assert_eq!(name("plant.pem"), "tracker+actuators+winches");
        assert_eq!(name("drives.pem"), "actuators+winches");
        use std::os::unix::fs::PermissionsExt;
        for key in ["ca.key", "console.key", "plant.key", "drives.key"] {
            let mode = std::fs::metadata(dir.path().join(key))
                .unwrap()
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600, "{key}");
        }
        // OpenSSL, independently: each leaf verifies against the authority for its
        // purpose, and the console's names the hosts.
        let openssl = |args: &[&str]| {
            let out = std::process::Command::new("openssl")
                .args(args)
                .current_dir(dir.path())
                .output()
                .expect("openssl runs (Debian's openssl package)");
            (
                out.status.success(),
                String::from_utf8_lossy(&out.stdout).to_string(),
            )
        };
        for (file, purpose) in [
            ("console.pem", "sslserver"),
            ("console.pem", "sslclient"),
            ("plant.pem", "sslclient"),
            ("drives.pem", "sslclient"),
        ] {
            let (ok, out) = openssl(&["verify", "-CAfile", "ca.pem", "-purpose", purpose, file]);
            assert!(ok, "{file} {purpose}: {out}");
        }
        let (ok, _) = openssl(&[
            "verify",
            "-CAfile",
            "ca.pem",
            "-purpose",
            "sslserver",
            "plant.pem",
        ]);
        assert!(!ok, "a node's certificate is no server's");
        let (_, san) = openssl(&[
            "x509",
            "-in",
            "console.pem",
            "-noout",
            "-ext",
            "subjectAltName",
        ]);
        assert!(
            san.contains("IP Address:127.0.0.1") && san.contains("DNS:console.lan"),
            "{san}"
        );
        let other = tempfile::tempdir().unwrap();
        make(other.path(), &[], &[("plant".into(), Role::ALL.to_vec())]).unwrap();
        let (ok, _) = openssl(&[
            "verify",
            "-CAfile",
            "ca.pem",
            other.path().join("plant.pem").to_str().unwrap(),
        ]);
        assert!(!ok, "another authority's certificate does not verify");
        let ca = std::fs::read(dir.path().join("ca.pem")).unwrap();
        // A node added later is signed by the same authority; nothing is overwritten.
        let more = make(
            dir.path(),
            &[],
            &[("tracker-1".into(), vec![Role::Tracker])],
        )
        .unwrap();
        assert_eq!(std::fs::read(dir.path().join("ca.pem")).unwrap(), ca);
        assert_eq!(
            more.files.iter().filter(|(_, kept)| !kept).count(),
            2,
            "{more:?}"
        );
        let tls = |f: &str| BusTls {
            ca_certificate: dir.path().join("ca.pem"),
            certificate: dir.path().join(format!("{f}.pem")),
            private_key: dir.path().join(format!("{f}.key")),
        };
        check_node_identity(&tls("tracker-1"), &[Role::Tracker]).unwrap();
        let e = check_node_identity(&tls("drives"), &[Role::Tracker, Role::Winches])
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not grant tracker"), "{e}");
        let e = check_node_identity(&tls("console"), &[Role::Tracker])
            .unwrap_err()
            .to_string();
        assert!(e.contains("names no node roles"), "{e}");
    }
}
