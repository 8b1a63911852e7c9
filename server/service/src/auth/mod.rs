//! Who may command the machine: roles, bearer tokens, the command lease, the audit log.
//!
//! One middleware ([`guard::guard`]) sits over `/api/v1` and `/metrics`: it finds the
//! caller from a bearer token, checks the rule table ([`rules`]: deny-by-default for
//! mutations), the command lease ([`lease`]) for operator commands, and writes every
//! mutating request with its answer into the audit log ([`audit`]) before it answers.
//! Tokens are stored only as hashes ([`tokens`]).
//!
//! Browsers cannot set headers on a WebSocket or a download link, so safe requests (GET)
//! may carry the token as the `access_token` query parameter instead (RFC 6750 §2.3);
//! mutations must use the `Authorization` header. The service never logs request URIs.

mod api;
pub mod audit;
pub mod guard;
pub mod lease;
pub mod rules;
pub mod tokens;

use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

use serde::Serialize;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions};

pub use api::router;
pub use lease::Lease;
pub use tokens::{TokenError, Tokens};

/// What a token lets its holder do; each role may do everything the one below may.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Reads status, the stream, runs, the profile, gains and metrics; E-stop.
    Viewer,
    /// Observations, gains, stop, fault reset, alarm acknowledgement (with the lease).
    Operator,
    /// Everything, plus profile changes, fault injection, deleting runs, the audit log.
    Admin,
}

impl Role {
    /// Its name in the API, the database and the command line.
    pub fn name(self) -> &'static str {
        match self {
            Role::Viewer => "viewer",
            Role::Operator => "operator",
            Role::Admin => "admin",
        }
    }

    /// The role called `name`.
    pub fn from_name(name: &str) -> Option<Role> {
        Some(match name {
            "viewer" => Role::Viewer,
            "operator" => Role::Operator,
            "admin" => Role::Admin,
            _ => return None,
        })
    }
}

/// Who made a request; in the request's extensions once the guard let it through.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Principal {
    /// The token's name (`local` when auth is off).
    pub name: String,
    /// Its role.
    pub role: Role,
}

/// The name requests carry when auth is off.
pub const AUTH_OFF_NAME: &str = "local";

/// Everything the guard and the auth endpoints share.
#[derive(Debug)]
pub struct Auth {
    /// Whether tokens are checked; off only on a loopback bind (`serve` refuses others).
    pub enabled: bool,
    /// The tokens table.
    pub tokens: Tokens,
    /// The command lease.
    pub lease: Lease,
    /// The audit log.
    pub audit: audit::Audit,
}

impl Auth {
    /// Auth over the database behind `pool`.
    pub fn new(pool: SqlitePool, enabled: bool, lease_timeout: Duration) -> Auth {
        Auth {
            enabled,
            tokens: Tokens::new(pool.clone()),
            lease: Lease::new(lease_timeout),
            audit: audit::Audit::new(pool),
        }
    }
}

/// Opens the run database for the `token` command: migrations applied, and nothing
/// else touched (unlike `Store::open`, it leaves a running run alone, so tokens can be
/// made while the service runs).
pub async fn open_db(path: &Path) -> anyhow::Result<SqlitePool> {
    use anyhow::Context;
    let connect = SqliteConnectOptions::from_str("sqlite:")?
        .filename(path)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .foreign_keys(true)
        .busy_timeout(Duration::from_secs(5));
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(connect)
        .await
        .with_context(|| format!("cannot open the database {}", path.display()))?;
    sqlx::migrate!("../../migrations")
        .run(&pool)
        .await
        .with_context(|| format!("cannot prepare the database {}", path.display()))?;
    Ok(pool)
}
