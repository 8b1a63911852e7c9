//! Cross-site requests are refused. A browser lets any page it shows send a form POST
//! or open a WebSocket to the console on localhost, carrying no credentials but able to
//! stop an observation or E-stop the machine; it always says where such a request comes
//! from in `Origin`. A request with an `Origin` other than the console's own address
//! (its `Host`) is answered 403 before it reaches a handler. Scripts and tools send no
//! `Origin` and are unaffected; reads are refused too, so a foreign page cannot read
//! the stream either (the CORS headers that would allow it are never sent). Both headers
//! carry the attacker's name when the page's name resolves to the console (DNS
//! rebinding); [`super::host`] refuses such a `Host` before this check runs.

use axum::extract::Request;
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::ApiError;

/// Passes same-origin and origin-less requests; refuses the others.
pub async fn same_origin_only(request: Request, next: Next) -> Response {
    let headers = request.headers();
    if let Some(origin) = headers.get(header::ORIGIN) {
        let host = headers.get(header::HOST).and_then(|h| h.to_str().ok());
        let origin = origin.to_str().unwrap_or_default();
        if !same_origin(origin, host) {
            let reason = format!(
                "cross-origin request from {origin:?} refused: the console answers only pages it served"
            );
            return ApiError::Forbidden(reason).into_response();
        }
    }
    next.run(request).await
}

/// Whether `origin` (`scheme://host[:port]`) names the same host and port as `host`.
fn same_origin(origin: &str, host: Option<&str>) -> bool {
    let Some(host) = host else { return false };
    let Some((scheme, authority)) = origin.split_once("://") else {
        return false;
    };
    let default_port = match scheme {
        "http" => "80",
        "https" => "443",
        _ => return false,
    };
    let with_port = |a: &str| {
        if a.rsplit_once(':')
            .is_some_and(|(_, p)| p.chars().all(|c| c.is_ascii_digit()))
        {
            a.to_ascii_lowercase()
        } else {
            format!("{}:{default_port}", a.to_ascii_lowercase())
        }
    };
    with_port(authority) == with_port(host)
}

#[cfg(test)]
mod tests {
    use super::same_origin;

    #[test]
    fn only_the_consoles_own_address_is_its_origin() {
        assert!(same_origin("http://127.0.0.1:8080", Some("127.0.0.1:8080")));
        assert!(same_origin("http://LOCALHOST:8080", Some("localhost:8080")));
        assert!(same_origin("http://example.org", Some("example.org:80")));
        assert!(same_origin("https://example.org", Some("example.org")));
        assert!(!same_origin(
            "http://127.0.0.1:8081",
            Some("127.0.0.1:8080")
        ));
        assert!(!same_origin("http://evil.example", Some("127.0.0.1:8080")));
        assert!(!same_origin(
            "https://127.0.0.1:8080",
            Some("127.0.0.1:443")
        ));
        assert!(!same_origin("null", Some("127.0.0.1:8080")));
        assert!(!same_origin("http://127.0.0.1:8080", None));
        assert!(same_origin("http://[::1]:8080", Some("[::1]:8080")));
        assert!(!same_origin("http://[::1]", Some("[::1]:8080")));
    }
}
