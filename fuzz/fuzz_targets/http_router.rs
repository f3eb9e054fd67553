//! The Lab's router, in process: any method, path, headers and body get an
//! answer, never a 500, and every error answer is the JSON error. The input
//! is a request written out: `METHOD PATH` on the first line, `name: value`
//! header lines, an empty line, then the body.
#![no_main]

use axum::body::Body;
use axum::http::Request;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use tower::ServiceExt as _;

fn runtime() -> &'static tokio::runtime::Runtime {
    static RT: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RT.get_or_init(|| {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime")
    })
}

fn router() -> axum::Router {
    static R: OnceLock<axum::Router> = OnceLock::new();
    R.get_or_init(|| {
        let initial =
            scaena::scene::parse_toml(scaena::presets::PRESETS[0].toml).unwrap_or_default();
        // Small caps, so that a render takes milliseconds.
        let limits = scaena_server::Limits {
            max_pixels: 4096,
            max_subsources: 16,
            max_layer_pixels: 16_384,
            max_work: 2.0e5,
            max_concurrent_renders: 1,
            ..scaena_server::Limits::default()
        };
        scaena_server::router_with(initial, limits, scaena_server::HostPolicy::LoopbackOnly)
    })
    .clone()
}

fn request(data: &[u8]) -> Option<Request<Body>> {
    let split = data.windows(2).position(|w| w == b"\n\n");
    let (head, body) = match split {
        Some(i) => (&data[..i], &data[i + 2..]),
        None => (data, &[][..]),
    };
    let head = std::str::from_utf8(head).ok()?;
    let mut lines = head.lines();
    let (method, path) = lines.next()?.split_once(' ')?;
    let mut b = Request::builder().method(method).uri(path);
    for l in lines {
        let (k, v) = l.split_once(':')?;
        b = b.header(k.trim(), v.trim());
    }
    b.body(Body::from(body.to_vec())).ok()
}

fuzz_target!(|data: &[u8]| {
    let Some(req) = request(data) else {
        return;
    };
    runtime().block_on(async {
        let resp = router().oneshot(req).await.expect("infallible");
        let status = resp.status();
        assert!(status != 500, "500 for this request");
        assert_eq!(
            resp.headers()
                .get("x-content-type-options")
                .and_then(|v| v.to_str().ok()),
            Some("nosniff")
        );
        if status.is_client_error() || status.is_server_error() {
            let ct = resp.headers().get("content-type").cloned();
            let body = axum::body::to_bytes(resp.into_body(), usize::MAX)
                .await
                .expect("body");
            assert_eq!(
                ct.as_ref().and_then(|v| v.to_str().ok()),
                Some("application/json"),
                "{status}"
            );
            let v: serde_json::Value = serde_json::from_slice(&body).expect("JSON error body");
            assert_eq!(v["status"], status.as_u16());
        }
    });
});
