//! Who may call what: one small table, deny-by-default for mutations.
//!
//! The default, which covers every endpoint not listed:
//! - a safe method (GET, HEAD, OPTIONS) needs the **viewer** role;
//! - any other method needs the **operator** role *and the command lease*.
//!
//! So an endpoint added later is protected as an operator command without an edit here.
//! The exceptions below are checked in order; the first that matches wins.

use axum::http::Method;

use super::Role;

/// What a request needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Need {
    /// The lowest role that may call it; `None`: anyone, signed in or not.
    pub role: Option<Role>,
    /// Whether the caller must hold the command lease.
    pub lease: bool,
}

const OPEN: Need = Need {
    role: None,
    lease: false,
};
const VIEWER: Need = Need {
    role: Some(Role::Viewer),
    lease: false,
};
const OPERATOR_NO_LEASE: Need = Need {
    role: Some(Role::Operator),
    lease: false,
};
const COMMAND: Need = Need {
    role: Some(Role::Operator),
    lease: true,
};
const ADMIN: Need = Need {
    role: Some(Role::Admin),
    lease: false,
};

#[derive(Debug, Clone, Copy)]
enum Methods {
    Safe,
    Mutating,
    Only(&'static str),
}

/// `*` matches one path segment, a final `**` the rest (none or more).
const RULES: &[(Methods, &str, Need)] = &[
    // Load balancers and the dashboard's first request, before anyone signs in.
    (Methods::Safe, "/api/v1/health", OPEN),
    // The first start's sign-in, before any token exists (the code is its credential).
    (Methods::Only("POST"), "/api/v1/session/first-admin", OPEN),
    (Methods::Safe, "/api/v1/audit/**", ADMIN),
    // A download ticket opens a file a viewer may read anyway.
    (Methods::Only("POST"), "/api/v1/downloads", VIEWER),
    // E-stop is open to every signed-in user and never waits for the lease.
    (Methods::Only("POST"), "/api/v1/estop", VIEWER),
    // Taking, releasing and handing over the lease cannot need the lease.
    (Methods::Mutating, "/api/v1/lease/**", OPERATOR_NO_LEASE),
    // Listed before the admin rule for the rest of /faults (fault injection).
    (Methods::Only("POST"), "/api/v1/faults/reset", COMMAND),
    (Methods::Mutating, "/api/v1/faults/**", ADMIN),
    // Changing the profile on disk.
    (Methods::Mutating, "/api/v1/gains/save", ADMIN),
    (Methods::Mutating, "/api/v1/profile/**", ADMIN),
    (Methods::Only("DELETE"), "/api/v1/runs/**", ADMIN),
    (Methods::Mutating, "/api/v1/tokens/**", ADMIN),
];

/// Whether `method` changes nothing.
pub fn is_safe(method: &Method) -> bool {
    matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

fn path_matches(pattern: &str, path: &str) -> bool {
    let mut pattern = pattern.trim_matches('/').split('/');
    let mut path = path.trim_matches('/').split('/');
    loop {
        match (pattern.next(), path.next()) {
            (Some("**"), _) => return true,
            (Some("*"), Some(_)) => {}
            (Some(p), Some(s)) if p == s => {}
            (None, None) => return true,
            _ => return false,
        }
    }
}

/// What a request for `path` (the full path, e.g. `/api/v1/estop`) with `method` needs.
pub fn need(method: &Method, path: &str) -> Need {
    let safe = is_safe(method);
    for &(methods, pattern, need) in RULES {
        let method_matches = match methods {
            Methods::Safe => safe,
            Methods::Mutating => !safe,
            Methods::Only(m) => method.as_str() == m,
        };
        if method_matches && path_matches(pattern, path) {
            return need;
        }
    }
    if safe { VIEWER } else { COMMAND }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(method: &str, path: &str, role: Option<Role>, lease: bool) {
        let m = Method::from_bytes(method.as_bytes()).unwrap();
        assert_eq!(need(&m, path), Need { role, lease }, "{method} {path}");
    }

    #[test]
    fn the_table_and_its_defaults() {
        use Role::*;
        check("GET", "/api/v1/health", None, false);
        check("POST", "/api/v1/health", Some(Operator), true);
        check("POST", "/api/v1/session/first-admin", None, false);
        check("POST", "/api/v1/downloads", Some(Viewer), false);
        check("DELETE", "/api/v1/downloads", Some(Operator), true);
        check(
            "DELETE",
            "/api/v1/session/first-admin",
            Some(Operator),
            true,
        );
        check("GET", "/api/v1/status", Some(Viewer), false);
        check("GET", "/api/v1/stream", Some(Viewer), false);
        check("GET", "/metrics", Some(Viewer), false);
        check("GET", "/api/v1/openapi.json", Some(Viewer), false);
        check("GET", "/api/v1/audit", Some(Admin), false);
        check("POST", "/api/v1/estop", Some(Viewer), false);
        check("POST", "/api/v1/observations", Some(Operator), true);
        check("POST", "/api/v1/observations/stop", Some(Operator), true);
        check("PUT", "/api/v1/gains", Some(Operator), true);
        check("POST", "/api/v1/gains/save", Some(Admin), false);
        check("POST", "/api/v1/faults/reset", Some(Operator), true);
        check("POST", "/api/v1/faults", Some(Admin), false);
        check("POST", "/api/v1/faults/tracker-dropout", Some(Admin), false);
        check("DELETE", "/api/v1/faults/3", Some(Admin), false);
        check("DELETE", "/api/v1/runs/7", Some(Admin), false);
        check("GET", "/api/v1/runs/7", Some(Viewer), false);
        check("POST", "/api/v1/lease", Some(Operator), false);
        check("DELETE", "/api/v1/lease", Some(Operator), false);
        check("POST", "/api/v1/lease/grant", Some(Operator), false);
        // Endpoints nobody listed: alarms, and anything added later.
        check("POST", "/api/v1/alarms/3/ack", Some(Operator), true);
        check("GET", "/api/v1/schedule", Some(Viewer), false);
        check("POST", "/api/v1/schedule", Some(Operator), true);
        check("PUT", "/api/v1/schedule/4", Some(Operator), true);
        check("DELETE", "/api/v1/schedule/4", Some(Operator), true);
        check("POST", "/api/v1/schedule/resume", Some(Operator), true);
        check("PATCH", "/api/v1/anything/new", Some(Operator), true);
        // Near misses do not match.
        check("POST", "/api/v1/estop/extra", Some(Operator), true);
        check("POST", "/api/v1/gains/saved", Some(Operator), true);
    }
}
