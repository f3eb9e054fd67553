//! The page, embedded in the binary (no CDN, no files read at run time).

use axum::extract::Path;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

const INDEX: &str = include_str!("../web/index.html");

/// Files of the page besides `index.html`: name, MIME type, text.
const FILES: &[(&str, &str, &str)] = &[
    (
        "lab.css",
        "text/css; charset=utf-8",
        include_str!("../web/lab.css"),
    ),
    (
        "lab.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/lab.js"),
    ),
    (
        "stage.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/stage.js"),
    ),
    (
        "wall.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/wall.js"),
    ),
    (
        "cards.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/cards.js"),
    ),
    (
        "scene.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/scene.js"),
    ),
    (
        "history.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/history.js"),
    ),
    (
        "explain.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/explain.js"),
    ),
    (
        "export.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/export.js"),
    ),
    (
        "palettes.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/palettes.js"),
    ),
];

const CSP: &str = "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self'; \
                   connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'none'";

fn page(mime: &'static str, body: &'static str) -> Response {
    let mut r = (StatusCode::OK, body).into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CSP),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    r
}

/// `GET /`.
pub async fn index() -> Response {
    page("text/html; charset=utf-8", INDEX)
}

/// `GET /{file}`: the page's scripts and style sheet.
pub async fn file(Path(name): Path<String>) -> Response {
    match FILES.iter().find(|(n, _, _)| *n == name) {
        Some((_, mime, body)) => page(mime, body),
        None if name == "favicon.ico" => StatusCode::NO_CONTENT.into_response(),
        None => (
            StatusCode::NOT_FOUND,
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            "not found\n",
        )
            .into_response(),
    }
}
