//! What every request passes before it reaches an endpoint, and what every
//! answer gets on its way out (see `API.md`, "Errors" and "Limits"):
//!
//! 1. the `Host` header must name the loopback interface (when the server
//!    is bound to it), against DNS rebinding: 403;
//! 2. a request other than `GET`/`HEAD` whose `Origin` header is present
//!    must come from the Lab's own address (`http://` + its `Host`), so a
//!    page of another site cannot make the Lab work: 403;
//! 3. a `POST` to an endpoint must say what it sends: `application/json`
//!    (or `application/toml` for `/api/import`), types a cross-site HTML
//!    form cannot send: 415;
//! 4. a body declared (`Content-Length`) over the size limit is refused at
//!    once, before `100 Continue`: 413;
//! 5. the body is read whole before the endpoint runs, within an absolute
//!    deadline ([`Limits::body_timeout_ms`], not restarted by each byte): 408;
//!    and within the size limit: 413;
//! 6. every answer carries `X-Content-Type-Options: nosniff`, and every
//!    error answer the JSON error body (the router's own 404 and 405 and
//!    its refusals of undecodable paths included).

use crate::conn::ConnInfo;
use crate::error::ApiError;
use crate::limits::Limits;
use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::net::IpAddr;
use std::sync::Arc;
use std::time::Duration;

/// Which `Host` headers the server answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HostPolicy {
    /// Only `localhost`, `127.x.x.x` and `[::1]` (with any port): a web page
    /// elsewhere cannot reach the Lab through DNS rebinding.
    LoopbackOnly,
    /// Any host (the Lab was bound to a non-loopback address on purpose).
    Any,
}

/// What the guard needs to know.
#[derive(Debug, Clone)]
pub struct Guard {
    pub hosts: HostPolicy,
    pub max_body_bytes: usize,
    pub body_timeout: Duration,
}

impl Guard {
    #[must_use]
    pub fn new(limits: &Limits, hosts: HostPolicy) -> Arc<Self> {
        Arc::new(Guard {
            hosts,
            max_body_bytes: limits.max_body_bytes,
            body_timeout: Duration::from_millis(limits.body_timeout_ms.max(1)),
        })
    }
}

pub fn is_loopback_host(host: &str) -> bool {
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':').map_or(host, |(h, _)| h)
    };
    name.eq_ignore_ascii_case("localhost")
        || name.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

fn header_str<'a>(h: &'a HeaderMap, name: &header::HeaderName) -> Option<&'a str> {
    h.get(name).and_then(|v| v.to_str().ok())
}

/// The media types a `POST` to `path` may carry, or `None` for a path that
/// is not an endpoint taking a body (the router answers it).
fn accepted_types(path: &str) -> Option<&'static [&'static str]> {
    match path {
        "/api/render" | "/api/png" | "/api/figure" | "/api/export/toml" => {
            Some(&["application/json"])
        }
        "/api/import" => Some(&["application/json", "application/toml"]),
        _ => None,
    }
}

/// The media type of a `Content-Type` value, without its parameters, in
/// lower case.
fn media_type(value: &str) -> String {
    value
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// Steps 1–4 of the module's doc: the refusals that need only the head.
fn check_head(g: &Guard, req: &Request) -> Result<(), ApiError> {
    let h = req.headers();
    let host = header_str(h, &header::HOST);
    if g.hosts == HostPolicy::LoopbackOnly && !host.is_some_and(is_loopback_host) {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "this Lab answers only requests addressed to localhost, 127.0.0.1 or [::1]",
        ));
    }
    let safe = matches!(*req.method(), Method::GET | Method::HEAD);
    if let Some(origin) = h.get(header::ORIGIN).filter(|_| !safe) {
        let own = host.map(|host| format!("http://{host}"));
        let same = origin
            .to_str()
            .ok()
            .zip(own.as_deref())
            .is_some_and(|(o, own)| o.eq_ignore_ascii_case(own));
        if !same {
            return Err(ApiError::new(
                StatusCode::FORBIDDEN,
                format!(
                    "requests from other sites are refused: Origin {} is not this Lab ({})",
                    String::from_utf8_lossy(origin.as_bytes()),
                    own.as_deref().unwrap_or("no Host header")
                ),
            ));
        }
    }
    let types = accepted_types(req.uri().path()).filter(|_| *req.method() == Method::POST);
    if let Some(types) = types {
        let given = header_str(h, &header::CONTENT_TYPE).map(media_type);
        if !given.as_deref().is_some_and(|t| types.contains(&t)) {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                format!(
                    "Content-Type {}: {} takes {}",
                    given
                        .as_deref()
                        .map_or("missing".to_string(), |t| format!("\"{t}\"")),
                    req.uri().path(),
                    types.join(" or ")
                ),
            ));
        }
    }
    if let Some(len) = header_str(h, &header::CONTENT_LENGTH) {
        let fits = matches!(len.trim().parse::<u64>(), Ok(n) if n <= g.max_body_bytes as u64);
        if !fits {
            return Err(body_too_large(g));
        }
    }
    Ok(())
}

fn body_too_large(g: &Guard) -> ApiError {
    ApiError::too_large(
        None,
        format!(
            "the request body is larger than this server accepts ({} MiB)",
            g.max_body_bytes >> 20
        ),
    )
}

/// Step 5: the whole body, within the deadline and the size limit.
async fn read_body(g: &Guard, body: Body, conn: Option<&ConnInfo>) -> Result<Bytes, ApiError> {
    if let Some(c) = conn {
        c.set_reading_body(true);
    }
    let r =
        tokio::time::timeout(g.body_timeout, axum::body::to_bytes(body, g.max_body_bytes)).await;
    if let Some(c) = conn {
        c.set_reading_body(false);
    }
    match r {
        Err(_) => Err(ApiError::new(
            StatusCode::REQUEST_TIMEOUT,
            format!(
                "the request body did not arrive within {} s",
                g.body_timeout.as_secs_f64()
            ),
        )),
        Ok(Ok(b)) => Ok(b),
        Ok(Err(e)) => {
            let over = std::error::Error::source(&e)
                .is_some_and(|s| s.is::<http_body_util::LengthLimitError>());
            if over {
                Err(body_too_large(g))
            } else {
                Err(ApiError::bad_request(format!(
                    "could not read the request body: {e}"
                )))
            }
        }
    }
}

/// The middleware (see the module's doc).
pub async fn guard(State(g): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let path = req.uri().path().to_string();
    let mut resp = match check_head(&g, &req) {
        Err(e) => {
            let mut r = e.into_response();
            // The body was not read: do not keep the connection for it.
            r.headers_mut()
                .insert(header::CONNECTION, HeaderValue::from_static("close"));
            r
        }
        Ok(()) => {
            let (parts, body) = req.into_parts();
            let conn = parts.extensions.get::<Arc<ConnInfo>>().cloned();
            match read_body(&g, body, conn.as_deref()).await {
                Ok(bytes) => {
                    next.run(Request::from_parts(parts, Body::from(bytes)))
                        .await
                }
                Err(e) => {
                    let mut r = e.into_response();
                    r.headers_mut()
                        .insert(header::CONNECTION, HeaderValue::from_static("close"));
                    r
                }
            }
        }
    };
    if (resp.status().is_client_error() || resp.status().is_server_error())
        && !is_json(resp.headers())
    {
        resp = json_error(resp, &method, &path).await;
    }
    resp.headers_mut().insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    resp
}

fn is_json(h: &HeaderMap) -> bool {
    header_str(h, &header::CONTENT_TYPE).is_some_and(|t| media_type(t) == "application/json")
}

/// An error answer of the router (empty or plain text) as the JSON error.
async fn json_error(resp: Response, method: &Method, path: &str) -> Response {
    let status = resp.status();
    let allow = header_str(resp.headers(), &header::ALLOW).map(str::to_string);
    let text = axum::body::to_bytes(resp.into_body(), 4096)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_string())
        .unwrap_or_default();
    let message = match status {
        StatusCode::METHOD_NOT_ALLOWED => format!(
            "{method} is not allowed on {path}; it takes {}",
            allow
                .as_deref()
                .unwrap_or(if accepted_types(path).is_some() {
                    "POST"
                } else {
                    "GET, HEAD"
                })
        ),
        StatusCode::NOT_FOUND if text.is_empty() => {
            format!("nothing at {path}; the API is under /api/, see API.md")
        }
        _ if text.is_empty() => status.canonical_reason().unwrap_or("error").to_lowercase(),
        _ => text,
    };
    let mut r = ApiError::new(status, message).into_response();
    if let Some(a) = allow.and_then(|a| HeaderValue::from_str(&a).ok()) {
        r.headers_mut().insert(header::ALLOW, a);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_hosts() {
        for h in [
            "localhost",
            "localhost:8135",
            "127.0.0.1:9",
            "127.1.2.3",
            "[::1]:80",
            "[::1]",
            "LOCALHOST:1",
        ] {
            assert!(is_loopback_host(h), "{h}");
        }
        for h in [
            "evil.example",
            "evil.example:8135",
            "10.0.0.1:80",
            "[::2]:1",
            "",
            "localhost.evil:1",
        ] {
            assert!(!is_loopback_host(h), "{h}");
        }
    }

    #[test]
    fn media_types_ignore_parameters_and_case() {
        assert_eq!(
            media_type("Application/JSON; charset=utf-8"),
            "application/json"
        );
        assert_eq!(media_type("text/plain"), "text/plain");
        assert_eq!(media_type(""), "");
    }
}
