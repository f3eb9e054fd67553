//! The page, embedded in the binary (no CDN, no files read at run time),
//! and the same page as one offline file ([`offline_page`]).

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
    (
        "view.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/view.js"),
    ),
    (
        "experiment.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/experiment.js"),
    ),
    (
        "engine.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/engine.js"),
    ),
    (
        "worker.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/worker.js"),
    ),
    (
        "audience.js",
        "text/javascript; charset=utf-8",
        include_str!("../web/audience.js"),
    ),
];

/// The engine: the `scaena` library compiled to WebAssembly
/// (`crates/scaena-wasm/build.sh` rebuilds it; `.ci/run` checks it is
/// up to date).
pub const ENGINE_WASM: &[u8] = include_bytes!("../web/scaena.wasm");

// 'wasm-unsafe-eval': the page (and its workers) compile the engine's
// WebAssembly; nothing else is evaluated.
const CSP: &str = "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self' 'wasm-unsafe-eval'; \
                   connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'none'";

fn page(mime: &'static str, body: impl IntoResponse) -> Response {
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
        Some((_, mime, body)) => page(mime, *body),
        None if name == "scaena.wasm" => page("application/wasm", ENGINE_WASM),
        None if name == "favicon.ico" => StatusCode::NO_CONTENT.into_response(),
        None => (
            StatusCode::NOT_FOUND,
            [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
            "not found\n",
        )
            .into_response(),
    }
}

/// The policy of the offline file: scripts only from the file itself (and
/// the Blob URLs it makes of its own modules and worker), the engine's
/// WebAssembly, and no network at all (`connect-src 'none'`, no other
/// origin for anything).
const OFFLINE_CSP: &str = "default-src 'none'; script-src 'unsafe-inline' blob: 'wasm-unsafe-eval'; \
                           worker-src blob:; style-src 'unsafe-inline'; img-src data: blob:; connect-src 'none'; \
                           font-src 'none'; object-src 'none'; base-uri 'none'; form-action 'none'";

/// Text of a page file by name (`lab.js`, …).
fn file_text(name: &str) -> Option<&'static str> {
    FILES
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, _, t)| *t)
}

/// Text safe inside a `<script>` element: JSON with `</` and `<!--`
/// written as escapes.
fn script_json(text: &str) -> String {
    // A JSON string is valid JavaScript; "<\/" is the same string as "</".
    serde_json::to_string(text)
        .unwrap_or_else(|_| "\"\"".to_string())
        .replace("</", "<\\/")
        .replace("<!--", "<\\!--")
}

/// Where `tag` (e.g. `<link rel="stylesheet" href="`) occurs in `html`:
/// the tag's start, end (after its `>`) and the file name in its quotes.
fn find_tag<'a>(html: &'a str, tag: &str, from: usize) -> Option<(usize, usize, &'a str)> {
    let start = from + html.get(from..)?.find(tag)?;
    let rest = &html[start + tag.len()..];
    let q = rest.find('"')?;
    let name = rest[..q].trim_start_matches('/').trim_start_matches("./");
    let close = rest.find('>')?;
    let mut end = start + tag.len() + close + 1;
    if tag.starts_with("<script") {
        let after = html.get(end..)?;
        end += after.find("</script>")? + "</script>".len();
    }
    Some((start, end, name))
}

/// The loader of the offline file: each ES module of the page becomes a
/// Blob URL of its text, with its `./x.js` imports pointing at the Blob
/// URLs of those (made first), then the page's main module is imported.
const OFFLINE_LOADER: &str = r#"(() => {
  const files = window.SCAENA_OFFLINE.files, urls = {};
  const spec = /((?:from|import)\s*)(["'])\.\/([\w.-]+\.js)\2/g;
  const url = (name, stack) => {
    if (urls[name]) return urls[name];
    if (stack.includes(name)) throw new Error(`modules import each other: ${[...stack, name].join(" → ")}`);
    const src = files[name];
    if (src == null) throw new Error(`no module ${name} in this file`);
    const text = src.replace(spec, (m, head, q, dep) => `${head}${q}${url(dep, [...stack, name])}${q}`);
    return (urls[name] = URL.createObjectURL(new Blob([text], { type: "text/javascript" })));
  };
  // A module script runs after the document is parsed: so does this one.
  const start = () => import(url(window.SCAENA_OFFLINE.main, [])).catch((e) => {
    const s = document.getElementById("status");
    if (s) { s.textContent = `Could not start: ${e.message}`; s.className = "status error"; }
  });
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start, { once: true });
  else start();
})();"#;

/// The Lab as one self-contained HTML file that opens from `file://`
/// with no server and no network: the page, its style sheets and scripts,
/// the engine's worker and WebAssembly (base64) inside, starting with
/// `initial`. The same page the server serves.
///
/// # Errors
/// If `index.html` refers to a file the page does not have.
pub fn offline_page(initial: &scaena::scene::SceneFile) -> Result<String, String> {
    use base64::Engine as _;
    let mut html = INDEX.to_string();
    // Style sheets inline.
    while let Some((a, b, name)) = find_tag(&html, "<link rel=\"stylesheet\" href=\"", 0) {
        let css = file_text(name).ok_or_else(|| format!("index.html: no style sheet {name}"))?;
        html.replace_range(
            a..b,
            &format!("<style>\n{}\n</style>", css.replace("</", "<\\/")),
        );
    }
    // The main module, loaded through Blob URLs.
    let (a, b, main) = find_tag(&html, "<script type=\"module\" src=\"", 0)
        .ok_or("index.html: no <script type=\"module\" src=…>")?;
    let main = main.to_string();
    if find_tag(&html, "<script type=\"module\" src=\"", b).is_some() {
        return Err("index.html: more than one module script".into());
    }
    let mut files = String::from("{");
    for (name, _, text) in FILES.iter().filter(|(n, _, _)| n.ends_with(".js")) {
        files.push_str(&format!("{}:{},", script_json(name), script_json(text)));
    }
    let wasm = base64::engine::general_purpose::STANDARD.encode(ENGINE_WASM);
    files.push_str(&format!("\"scaena.wasm\":\"{wasm}\"}}"));
    let scene = serde_json::to_string(initial)
        .map_err(|e| format!("could not write the scene: {e}"))?
        .replace("</", "<\\/")
        .replace("<!--", "<\\!--");
    let script = format!(
        "<script>\nwindow.SCAENA_OFFLINE = {{ main: {}, initial: {scene}, files: {files} }};\n{OFFLINE_LOADER}\n</script>",
        script_json(&main)
    );
    html.replace_range(a..b, &script);
    // The policy first in <head>, so it covers everything after it.
    let head = html.find("<head>").ok_or("index.html: no <head>")? + "<head>".len();
    html.insert_str(
        head,
        &format!("\n<meta http-equiv=\"Content-Security-Policy\" content=\"{OFFLINE_CSP}\">"),
    );
    Ok(html)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offline_page_holds_every_script_style_and_the_engine() {
        let scene =
            scaena::scene::parse_toml(scaena::presets::find("note-a").map_or("", |p| p.toml))
                .unwrap_or_default();
        let html = offline_page(&scene).unwrap_or_default();
        assert!(html.contains("window.SCAENA_OFFLINE"));
        assert!(html.contains("connect-src 'none'"));
        assert!(!html.contains("<link rel=\"stylesheet\""));
        assert!(!html.contains("src=\"/"), "a file is still referred to");
        for link in ["src=\"http", "href=\"http", "url(http", "fetch(\"http"] {
            assert!(!html.contains(link), "a link elsewhere: {link}");
        }
        for (name, _, _) in FILES {
            if name.ends_with(".js") {
                assert!(html.contains(&format!("\"{name}\":")), "{name} missing");
            }
        }
        // one </script> for each <script>: no script text closes its element early
        assert_eq!(
            html.matches("<script").count(),
            html.matches("</script>").count()
        );
        assert!(html.len() > ENGINE_WASM.len());
    }

    #[test]
    fn script_text_cannot_close_its_element() {
        assert_eq!(script_json("a</script>b"), "\"a<\\/script>b\"");
        assert_eq!(script_json("<!--"), "\"<\\!--\"");
    }
}
