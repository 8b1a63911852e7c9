//! Requests are answered only under the console's own host names. A web page on an
//! attacker's name can have that name resolve to the console's address (DNS
//! rebinding): the browser then treats the console as the page's own origin, sends
//! `Origin` and `Host` both with the attacker's name (so [`super::origin`]'s comparison
//! passes) and lets the page read the answers. What the browser cannot change is that
//! name in `Host`, so a request whose `Host` is not on the allow-list is answered 421
//! before anything else looks at it: before the auth guard (no token lookup, no audit
//! row, no write to the database) and before any handler or WebSocket upgrade. This holds
//! with `--auth off` too, where it is the only thing between such a page and the machine.
//!
//! The list is `localhost`, `127.0.0.1`, `[::1]`, the host of `--listen`, and every
//! `--allowed-host`. Names are compared without their port (a rebinding page is on the
//! console's port already) and case-insensitively. A request without any `Host` (an
//! HTTP/1.0 health probe) is let through: a browser always sends one.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::ApiError;

/// The host names the console answers under.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowedHosts {
    names: Vec<String>,
}

/// The names every console answers under, whatever it listens on.
const LOCAL_NAMES: [&str; 3] = ["localhost", "127.0.0.1", "[::1]"];

impl AllowedHosts {
    /// The local names, the host of `listen`, and `extra` (each as [`parse_name`] gives it).
    pub fn new(listen: SocketAddr, extra: &[String]) -> Self {
        let mut names: Vec<String> = LOCAL_NAMES.iter().map(|n| n.to_string()).collect();
        names.push(ip_name(listen.ip()));
        names.extend(extra.iter().cloned());
        let mut seen = std::collections::BTreeSet::new();
        names.retain(|n| seen.insert(n.clone()));
        AllowedHosts { names }
    }

    /// The names, the defaults first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Whether a `Host` header's value (`name[:port]`) names an allowed host.
    pub fn allows(&self, host: &str) -> bool {
        name_of(host).is_some_and(|name| self.names.contains(&name))
    }
}

/// An IP address as it stands in a `Host` header: IPv6 in brackets.
fn ip_name(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

/// The host name of a `Host` header's value, without its port, in lower case; `None`
/// for something that is not `name[:port]`.
fn name_of(host: &str) -> Option<String> {
    let host = host.trim();
    let name = if host.starts_with('[') {
        let end = host.find(']')?;
        let rest = &host[end + 1..];
        if !(rest.is_empty() || rest.strip_prefix(':').is_some_and(is_port)) {
            return None;
        }
        &host[..=end]
    } else {
        match host.split_once(':') {
            Some((name, port)) if is_port(port) => name,
            Some(_) => return None,
            None => host,
        }
    };
    (!name.is_empty()).then(|| name.to_ascii_lowercase())
}

fn is_port(s: &str) -> bool {
    !s.is_empty() && s.len() <= 5 && s.chars().all(|c| c.is_ascii_digit())
}

/// An `--allowed-host` value: a host name or an IP address (IPv6 with or without its
/// brackets), without a scheme, port or path, in the form the list compares.
pub fn parse_name(value: &str) -> Result<String, String> {
    let v = value.trim();
    if v.is_empty() {
        return Err("an empty host name".into());
    }
    if v.contains("://") || v.contains('/') {
        return Err(format!(
            "{value:?} is a URL: give the host name alone (e.g. console.example.org)"
        ));
    }
    if let Ok(ip) = v.trim_matches(['[', ']']).parse::<IpAddr>() {
        return Ok(ip_name(ip));
    }
    if v.contains(':') {
        return Err(format!(
            "{value:?} has a port: give the host name alone (ports are not compared)"
        ));
    }
    if !v
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.' || c == '_')
    {
        return Err(format!(
            "{value:?} is not a host name (letters, digits, '-', '.' and '_' only)"
        ));
    }
    Ok(v.to_ascii_lowercase())
}

/// Passes requests whose `Host` (and the authority of an absolute request target) is on
/// the list; answers the others 421 with the name refused.
pub async fn allowed_hosts_only(
    State(allowed): State<Arc<AllowedHosts>>,
    request: Request,
    next: Next,
) -> Response {
    let header = request
        .headers()
        .get(header::HOST)
        .map(|h| h.to_str().unwrap_or("\u{fffd}").to_string());
    let authority = request.uri().authority().map(|a| a.as_str().to_string());
    for host in header.iter().chain(authority.iter()) {
        if !allowed.allows(host) {
            return ApiError::Misdirected(format!(
                "host {host:?} is not one this console answers under ({}); \
                 start it with --allowed-host NAME to add a name it is reached by",
                allowed.names().join(", ")
            ))
            .into_response();
        }
    }
    next.run(request).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_local_names_the_listen_host_and_the_extra_names_are_allowed_whatever_the_port() {
        let listen: SocketAddr = "10.0.0.1:8080".parse().unwrap();
        let hosts = AllowedHosts::new(listen, &[parse_name("Console.Example.org").unwrap()]);
        for ok in [
            "localhost:8080",
            "LOCALHOST",
            "127.0.0.1:9",
            "[::1]:8080",
            "[::1]",
            "10.0.0.1:8080",
            "console.example.org",
            "console.example.org:443",
        ] {
            assert!(hosts.allows(ok), "{ok}");
        }
        for refused in [
            "evil.example:8080",
            "evil.example",
            "localhost.evil.example",
            "127.0.0.2:8080",
            "10.0.0.1:8080:1",
            "[::1]x",
            "::1",
            "",
            ":8080",
            "localhost:http",
        ] {
            assert!(!hosts.allows(refused), "{refused}");
        }
    }

    #[test]
    fn an_ipv6_listen_address_is_allowed_in_brackets() {
        let hosts = AllowedHosts::new("[::]:8080".parse().unwrap(), &[]);
        assert!(hosts.allows("[::]:8080"));
        assert_eq!(hosts.names(), ["localhost", "127.0.0.1", "[::1]", "[::]"]);
        let loopback = AllowedHosts::new("127.0.0.1:8080".parse().unwrap(), &[]);
        assert_eq!(loopback.names(), ["localhost", "127.0.0.1", "[::1]"]);
    }

    #[test]
    fn allowed_host_values_are_names_or_addresses_without_port_or_scheme() {
        assert_eq!(
            parse_name("Console.example.org").unwrap(),
            "console.example.org"
        );
        assert_eq!(parse_name("192.168.1.10").unwrap(), "192.168.1.10");
        assert_eq!(parse_name("fe80::1").unwrap(), "[fe80::1]");
        assert_eq!(parse_name("[fe80::1]").unwrap(), "[fe80::1]");
        for (bad, why) in [
            ("", "empty"),
            ("console:8080", "port"),
            ("http://console", "URL"),
            ("console/api", "URL"),
            ("con sole", "not a host name"),
        ] {
            let e = parse_name(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}
