//! The JSON API (documented in `API.md`).

use crate::error::ApiError;
use crate::limits::Limits;
use axum::body::Bytes;
use axum::extract::{Path, RawQuery, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use base64::Engine as _;
use scaena::exchange::SurfaceFrame;
use scaena::illuminance::{Method, SurfaceRender};
use scaena::scene::{NoFiles, Scene, SceneFile, Surface, parse_json, resolve_scene};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use tokio::sync::Semaphore;

/// Shared state of the server.
pub struct AppState {
    pub initial: SceneFile,
    pub limits: Limits,
    pub renders: Arc<Semaphore>,
    pub waiting: AtomicUsize,
}

impl AppState {
    #[must_use]
    pub fn new(initial: SceneFile, limits: Limits) -> Self {
        let renders = Arc::new(Semaphore::new(limits.max_concurrent_renders.max(1)));
        AppState {
            initial,
            limits,
            renders,
            waiting: AtomicUsize::new(0),
        }
    }
}

pub type Shared = Arc<AppState>;

fn json_response<T: Serialize>(value: &T) -> Response {
    match serde_json::to_vec(value) {
        Ok(v) => ([(header::CONTENT_TYPE, "application/json")], v).into_response(),
        Err(e) => ApiError::internal(format!("could not encode the answer: {e}")).into_response(),
    }
}

/// The body as UTF-8 text. (The guard has read it whole, within the size
/// limit and the body deadline.)
fn body_text(body: &[u8]) -> Result<&str, ApiError> {
    std::str::from_utf8(body).map_err(|e| {
        ApiError::bad_request(format!(
            "the request body is not UTF-8 text (byte {})",
            e.valid_up_to()
        ))
    })
}

fn parse_scene_json(text: &str) -> Result<SceneFile, ApiError> {
    if text.trim().is_empty() {
        return Err(ApiError::bad_request(
            "the request body is empty; send a scene as JSON",
        ));
    }
    parse_json(text).map_err(|e| ApiError::scene(&e))
}

fn resolve(file: &SceneFile) -> Result<Scene, ApiError> {
    resolve_scene(file, &NoFiles).map_err(|e| ApiError::scene(&e))
}

/// Options of a render request, from the query string.
#[derive(Debug, Clone, Copy)]
struct RenderOptions {
    floats: bool,
    png: bool,
    surface: Option<usize>,
    /// Float layers as raw float32 after a JSON header instead of base64.
    binary: bool,
}

fn flag(v: &str) -> Result<bool, ()> {
    match v {
        "1" | "true" | "yes" | "on" | "" => Ok(true),
        "0" | "false" | "no" | "off" => Ok(false),
        _ => Err(()),
    }
}

fn options(query: Option<&str>) -> Result<RenderOptions, ApiError> {
    let mut o = RenderOptions {
        floats: false,
        png: true,
        surface: None,
        binary: false,
    };
    for pair in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        let bad =
            || ApiError::bad_request(format!("query parameter {k}: \"{v}\" is not understood"));
        match k {
            "floats" => o.floats = flag(v).map_err(|()| bad())?,
            "png" => o.png = flag(v).map_err(|()| bad())?,
            "surface" => o.surface = Some(v.parse().map_err(|_| bad())?),
            "format" => {
                o.binary = match v {
                    "json" => false,
                    "binary" => true,
                    _ => return Err(bad()),
                }
            }
            _ => {
                return Err(ApiError::bad_request(format!(
                    "unknown query parameter \"{k}\"; allowed: floats, png, format, surface"
                )));
            }
        }
    }
    Ok(o)
}

/// A render slot: waits (bounded) for the semaphore.
async fn acquire(state: &AppState) -> Result<tokio::sync::OwnedSemaphorePermit, ApiError> {
    let busy = || {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "the server is busy rendering for other requests; try again",
        )
    };
    if let Ok(p) = state.renders.clone().try_acquire_owned() {
        return Ok(p);
    }
    if state.waiting.fetch_add(1, Ordering::SeqCst) >= state.limits.max_waiting_renders {
        state.waiting.fetch_sub(1, Ordering::SeqCst);
        return Err(busy());
    }
    let r = tokio::time::timeout(
        state.limits.queue_timeout(),
        state.renders.clone().acquire_owned(),
    )
    .await;
    state.waiting.fetch_sub(1, Ordering::SeqCst);
    match r {
        Ok(Ok(p)) => Ok(p),
        _ => Err(busy()),
    }
}

/// Run `f` on the blocking pool while holding a render slot; the slot is
/// released when `f` ends, even if the client has gone away.
async fn run_render<T: Send + 'static>(
    state: &AppState,
    f: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let permit = acquire(state).await?;
    let job = tokio::task::spawn_blocking(move || {
        let _slot = permit;
        f()
    });
    match job.await {
        Ok(r) => r,
        Err(_) => Err(ApiError::internal(
            "the render failed unexpectedly; the server is still running",
        )),
    }
}

/// A float array of the answer: base64 of little-endian float32 (JSON
/// answers), or where it starts in the float block (binary answers).
#[derive(Serialize)]
#[serde(untagged)]
enum Floats {
    Base64(String),
    Offset(usize),
}

/// Collects float arrays into the answer.
struct FloatSink {
    binary: bool,
    block: Vec<f32>,
}

impl FloatSink {
    fn put(&mut self, v: &[f32]) -> Floats {
        if self.binary {
            let at = self.block.len();
            self.block.extend_from_slice(v);
            Floats::Offset(at)
        } else {
            Floats::Base64(f32_base64(v))
        }
    }
}

#[derive(Serialize)]
struct LayerOut<'a> {
    source: usize,
    label: &'a str,
    colour_linear_rgb: [f64; 3],
    /// Row-major, row 0 at the top.
    unoccluded_f32: Floats,
    visibility_f32: Floats,
}

#[derive(Serialize)]
struct SurfaceOut<'a> {
    #[serde(flatten)]
    frame: SurfaceFrame<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    png_base64: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rgb_f32: Option<Floats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    layers: Option<Vec<LayerOut<'a>>>,
}

#[derive(Serialize)]
struct Timing {
    render_ms: f64,
    analysis_ms: f64,
    total_ms: f64,
}

#[derive(Serialize)]
struct RenderOut<'a> {
    scene: &'a str,
    units: &'static str,
    intensity_unit: &'static str,
    exposure: f64,
    timing: Timing,
    surfaces: Vec<SurfaceOut<'a>>,
    results: scaena::report::results::Results,
    /// What is valid but probably wrong (see `scaena::scene::warnings`).
    warnings: Vec<scaena::scene::SceneWarning>,
}

fn f32_base64(v: &[f32]) -> String {
    let mut bytes = Vec::with_capacity(v.len() * 4);
    for x in v {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn surface_out<'a>(
    scene: &'a Scene,
    s: &'a Surface,
    sr: &SurfaceRender,
    o: RenderOptions,
    sink: &mut FloatSink,
) -> Result<SurfaceOut<'a>, ApiError> {
    let png_base64 = if o.png {
        let png =
            scaena::encode::surface_png(sr, scene.settings.exposure).map_err(ApiError::internal)?;
        Some(base64::engine::general_purpose::STANDARD.encode(png))
    } else {
        None
    };
    let rgb_f32 = o.floats.then(|| sink.put(&sr.rgb));
    let layers = o.floats.then(|| {
        sr.layers
            .iter()
            .map(|l| {
                let src = &scene.sources[l.source];
                LayerOut {
                    source: l.source,
                    label: &src.label,
                    colour_linear_rgb: src.colour,
                    unoccluded_f32: sink.put(&l.unoccluded),
                    visibility_f32: sink.put(&l.visibility),
                }
            })
            .collect()
    });
    Ok(SurfaceOut {
        frame: SurfaceFrame::of(sr.surface, s),
        png_base64,
        rgb_f32,
        layers,
    })
}

fn render_json(scene: &Scene, o: RenderOptions) -> Result<Vec<u8>, ApiError> {
    let t0 = Instant::now();
    let render = scaena::illuminance::render(scene, Method::Fast, &|_| {});
    let t1 = Instant::now();
    let analysis = scaena::analysis::analyse(scene, &render);
    let results = scaena::report::results::results(scene, analysis);
    let t2 = Instant::now();
    let mut sink = FloatSink {
        binary: o.binary,
        block: Vec::new(),
    };
    let surfaces = render
        .surfaces
        .iter()
        .map(|sr| surface_out(scene, &scene.surfaces[sr.surface], sr, o, &mut sink))
        .collect::<Result<Vec<_>, _>>()?;
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    let out = RenderOut {
        scene: &scene.name,
        units: scene.settings.units.illuminance_label(),
        intensity_unit: scene.settings.units.intensity_label(),
        exposure: scene.settings.exposure,
        timing: Timing {
            render_ms: ms(t0, t1),
            analysis_ms: ms(t1, t2),
            total_ms: ms(t0, Instant::now()),
        },
        surfaces,
        results,
        warnings: scaena::scene::warnings(scene),
    };
    let header = serde_json::to_vec(&out)
        .map_err(|e| ApiError::internal(format!("could not encode the answer: {e}")))?;
    if !o.binary {
        return Ok(header);
    }
    // Binary: u32 LE header length, the JSON header, zero padding to a
    // multiple of 4 bytes, then the float32 LE block.
    let len =
        u32::try_from(header.len()).map_err(|_| ApiError::internal("answer header too large"))?;
    let start = (4 + header.len()).div_ceil(4) * 4;
    let mut bytes = Vec::with_capacity(start + 4 * sink.block.len());
    bytes.extend_from_slice(&len.to_le_bytes());
    bytes.extend_from_slice(&header);
    bytes.resize(start, 0);
    for x in &sink.block {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    Ok(bytes)
}

/// MIME type of binary render answers.
pub const BINARY_RENDER_MIME: &str = "application/vnd.scaena.render";

/// Parse, validate and cap-check the scene of a request (on the blocking
/// pool, inside a render slot: see [`run_render`]).
fn checked_scene(limits: &Limits, body: &[u8]) -> Result<Scene, ApiError> {
    let file = parse_scene_json(body_text(body)?)?;
    let scene = resolve(&file)?;
    limits.check(&scene)?;
    Ok(scene)
}

/// `POST /api/render`.
pub async fn render(State(state): State<Shared>, RawQuery(q): RawQuery, body: Bytes) -> Response {
    let result = async {
        let o = options(q.as_deref())?;
        if let Some(s) = o.surface {
            return Err(ApiError::bad_request(format!("surface={s}: /api/render returns every surface; surface is for /api/png")));
        }
        let limits = state.limits.clone();
        let bytes = run_render(&state, move || {
            let scene = checked_scene(&limits, &body)?;
            if o.floats {
                let pixels: usize = scene.surfaces.iter().map(Surface::pixel_count).sum();
                let layers = scene.enabled_sources().count();
                let bytes = pixels * (3 + 2 * layers) * 4;
                if bytes > 64 << 20 {
                    return Err(ApiError::too_large(None, format!("the float layers would be {} MiB; ask without floats=1 or lower the resolution", bytes >> 20)));
                }
            }
            render_json(&scene, o)
        })
        .await?;
        Ok((bytes, if o.binary { BINARY_RENDER_MIME } else { "application/json" }))
    }
    .await;
    match result {
        Ok((bytes, mime)) => ([(header::CONTENT_TYPE, mime)], bytes).into_response(),
        Err(e) => e.into_response(),
    }
}

/// `POST /api/png?surface=N`: the display PNG of one surface.
pub async fn png(State(state): State<Shared>, RawQuery(q): RawQuery, body: Bytes) -> Response {
    let result = async {
        let o = options(q.as_deref())?;
        let k = o.surface.unwrap_or(0);
        let limits = state.limits.clone();
        run_render(&state, move || {
            let scene = checked_scene(&limits, &body)?;
            if k >= scene.surfaces.len() {
                return Err(ApiError::bad_request(format!(
                    "surface={k}: the scene has {} surface(s)",
                    scene.surfaces.len()
                )));
            }
            let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
            let sr = render
                .surfaces
                .get(k)
                .ok_or_else(|| ApiError::internal("surface missing from the render"))?;
            scaena::encode::surface_png(sr, scene.settings.exposure).map_err(ApiError::internal)
        })
        .await
    }
    .await;
    match result {
        Ok(bytes) => ([(header::CONTENT_TYPE, "image/png")], bytes).into_response(),
        Err(e) => e.into_response(),
    }
}

/// `POST /api/figure?format=svg|md|html`: the scene's figure, the same SVG
/// as `scaena render` writes (library code, `scaena::figures`), or a short
/// report of the scene around it (Markdown, or one HTML file with the
/// figure inline): [`scaena::exchange::report`], which the page's engine
/// runs too (the offline file).
///
/// The query may also say what the images show, in the words of `scaena
/// render`'s figure options: `mode=false-colour|visibility|tonemapped`,
/// `source=INDEX`, `range=max|p99|VALUE`, `isolux=auto|off|50,100`
/// ([`scaena::exchange::FigureViewRequest`]).
pub async fn figure(State(state): State<Shared>, RawQuery(q): RawQuery, body: Bytes) -> Response {
    use scaena::exchange::FigureViewRequest;
    let q = q.unwrap_or_default();
    let (format, view) = match FigureViewRequest::from_query(&q) {
        Ok(x) => x,
        Err(e) => {
            return ApiError::bad_request(format!(
                "query \"{q}\" is not understood ({e}); allowed: format=svg|md|html, mode, source, range, isolux"
            ))
            .into_response();
        }
    };
    let result = async {
        let limits = state.limits.clone();
        run_render(&state, move || {
            let scene = checked_scene(&limits, &body)?;
            let view = view
                .resolve(&scene)
                .map_err(|e| ApiError::bad_request(e.error))?;
            let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
            let analysis = scaena::analysis::analyse(&scene, &render);
            Ok(scaena::exchange::report_in_view(
                &scene, &render, &analysis, format, &view,
            ))
        })
        .await
    }
    .await;
    match result {
        Ok(text) => ([(header::CONTENT_TYPE, format.mime())], text).into_response(),
        Err(e) => e.into_response(),
    }
}

/// `POST /api/export/toml`: the scene (JSON) as a TOML scene file.
pub async fn export_toml(State(state): State<Shared>, body: Bytes) -> Response {
    let result = run_render(&state, move || {
        let file = parse_scene_json(body_text(&body)?)?;
        scene_toml(&file)
    })
    .await;
    match result {
        Ok(t) => (
            [(header::CONTENT_TYPE, "application/toml; charset=utf-8")],
            t,
        )
            .into_response(),
        Err(e) => e.into_response(),
    }
}

/// A scene file as TOML text, with a header comment
/// ([`scaena::exchange::scene_toml`]).
///
/// # Errors
/// If the TOML encoder refuses the scene (it should not).
pub fn scene_toml(file: &SceneFile) -> Result<String, ApiError> {
    scaena::exchange::scene_toml(file).map_err(ApiError)
}

/// `POST /api/import`: a scene file (TOML or JSON text) → the scene as JSON,
/// validated. The format is `format=` when given, else guessed from the
/// first character (the content type, JSON or TOML, is not a format choice).
pub async fn import(State(state): State<Shared>, RawQuery(q): RawQuery, body: Bytes) -> Response {
    let result = run_render(&state, move || {
        let text = body_text(&body)?;
        let format = q.as_deref().and_then(|q| q.strip_prefix("format="));
        Ok(scaena::exchange::import(text, format)?)
    })
    .await;
    match result {
        Ok(i) => json_response(&i),
        Err(e) => e.into_response(),
    }
}

/// `GET /api/initial`: the scene the server was started with.
pub async fn initial(State(state): State<Shared>) -> Response {
    json_response(&state.initial)
}

use scaena::exchange::preset_out;

/// `GET /api/presets`: every built-in scene.
pub async fn presets() -> Response {
    match scaena::exchange::presets_out() {
        Ok(v) => json_response(&v),
        Err(e) => ApiError(e).into_response(),
    }
}

/// `GET /api/presets/{name}`: one built-in scene (the scene file as JSON).
pub async fn preset(Path(name): Path<String>) -> Response {
    match scaena::presets::find(&name) {
        Some(p) => match preset_out(p) {
            Ok(o) => json_response(&o.scene),
            Err(e) => ApiError(e).into_response(),
        },
        None => ApiError::not_found(format!(
            "no preset \"{name}\"; presets: {}",
            scaena::presets::names()
        ))
        .into_response(),
    }
}

#[derive(Serialize)]
struct Info<'a> {
    name: &'static str,
    version: &'static str,
    limits: &'a Limits,
    presets: Vec<&'static str>,
}

/// `GET /api/info`: version, limits and preset names.
pub async fn info(State(state): State<Shared>) -> Response {
    json_response(&Info {
        name: "SCAENA Lab",
        version: scaena::VERSION,
        limits: &state.limits,
        presets: scaena::presets::PRESETS.iter().map(|p| p.name).collect(),
    })
}

/// `GET /api/gels`: the library's named gels, in its order.
pub async fn gels() -> Response {
    json_response(&scaena::exchange::gels_out())
}

/// `GET /api/colours`: the colour names of scene files and the range of
/// colour temperatures.
pub async fn colours() -> Response {
    json_response(&scaena::exchange::colours_out())
}

/// Any other `/api/...` path.
pub async fn not_found_api() -> Response {
    ApiError::not_found("no such API endpoint; see API.md").into_response()
}
