//! # SCAENA in the page
//!
//! The `scaena` library compiled to `wasm32-unknown-unknown` for the Lab
//! page, which runs it in Web Workers (`web/engine.js`, `web/worker.js`).
//! The page and the module exchange bytes only: the page writes a request
//! into the module's input buffer ([`scaena_input`]), calls [`scaena_call`]
//! with an operation number, and reads the answer from the output buffer
//! ([`scaena_output_ptr`], [`scaena_output_len`]). No wasm-bindgen, no
//! imports: the module needs nothing from the page.
//!
//! Everything else is plain Rust in [`handle`], which native tests call
//! directly: the same scene-file schema, the same validation and messages
//! as `scaena check` and the server, and the same library calls as
//! `scaena render` (so the same numbers; see `tests/parity.rs`).
//!
//! ## Two workers, one render
//!
//! Rayon has no threads in a browser, so the page runs two workers, one per
//! core. A layer (one source on one surface) depends only on its source,
//! the occluders and the surface, so each worker renders the layers of its
//! share of the sources ([`Op::Render`] with `sources`: the others are
//! turned off for it), and the first worker adds the second's layers
//! ([`Op::Finish`]) and composites them in source order with
//! [`scaena::illuminance::composite`]: the same bits as one render of the
//! whole scene.

use scaena::exchange::{ColoursOut, GelOut, PresetOut, ReportFormat, WireError};
use scaena::illuminance::{Method, Render, SourceLayer, SurfaceRender};
use scaena::scene::{NoFiles, Scene, SceneFile, Source, parse_json, resolve_scene};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

mod sweep;
pub mod view;
mod wire;

pub use wire::{Binary, split_binary};

/// The operations of [`handle`] (the numbers [`scaena_call`] takes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Op {
    /// → JSON: version, limits, presets (with their scenes), gels, colours.
    Meta = 1,
    /// `{ text, format? }` → `{ format, scene, missing_files }` (as
    /// `POST /api/import`).
    Import = 2,
    /// A scene (JSON) → the scene as a TOML scene file.
    Toml = 3,
    /// `{ scene, sources?, keep? }` → binary: header and the float layers
    /// of the given sources (all enabled ones without `sources`). With
    /// `keep`, the module keeps them for [`Op::Finish`].
    ///
    /// `{ scene, whole: true, mirror?, layers? }` → binary: a whole frame in one
    /// answer (every layer, the RGB composite and the display RGBA; each
    /// row reversed with `mirror`, as the page shows a surface from its lit
    /// side), kept for [`Op::Analyse`]; with `layers: false` (a drag
    /// frame) the answer leaves the layers out (the module keeps them all
    /// the same) and its header says `without_layers`. Layers whose source, occluders,
    /// surface and ε equal the previous whole frame's are reused, not
    /// rendered again ([`render_cached`]): a drag of one light renders that
    /// light only.
    Render = 4,
    /// Binary: the layers another worker rendered for the kept scene (or
    /// nothing, when no other worker rendered a share) → binary: the whole
    /// surfaces' RGB and display RGBA (the layers are in the two shares'
    /// answers). The module keeps the whole render for [`Op::Analyse`].
    Finish = 5,
    /// → the results JSON of the render [`Op::Finish`] kept.
    Analyse = 6,
    /// `{ scene, surface }` → the display PNG of that surface.
    Png = 7,
    /// A scene (JSON) → the results JSON (render and analysis).
    Results = 8,
    /// `{ scene, format }` → the scene's figure (`svg`, as `scaena render`
    /// writes it) or its report (`md`, `html`): text, as `POST /api/figure`.
    Figure = 9,
    /// `{ scene, vary, measure, runs? }` → JSON: the runs `runs = [from,
    /// to)` of a one-field sweep (all without `runs`), measured with the
    /// law's prediction (`src/sweep.rs`).
    Sweep = 10,
    /// `{ scene, vary, measure, runs: [the answers' runs] }` → JSON `{ csv,
    /// svg, md }`: the sweep's table, plot and findings, as `scaena sweep`
    /// writes them.
    SweepFiles = 11,
}

impl Op {
    #[must_use]
    pub fn from_u32(n: u32) -> Option<Op> {
        Some(match n {
            1 => Op::Meta,
            2 => Op::Import,
            3 => Op::Toml,
            4 => Op::Render,
            5 => Op::Finish,
            6 => Op::Analyse,
            7 => Op::Png,
            8 => Op::Results,
            9 => Op::Figure,
            10 => Op::Sweep,
            11 => Op::SweepFiles,
            _ => return None,
        })
    }
}

/// An error answer: the same fields as the server's JSON errors
/// (`error` is the sentence `scaena check` prints; the library's
/// [`scaena::exchange::WireError`], which the server sends too).
pub type Failure = WireError;
pub use scaena::exchange::WireLocation;

/// What the page renders at most, per request: the numbers of the server's
/// default `Limits` (`scaena-server/src/limits.rs`; a test keeps them
/// equal), so the served page and the offline file refuse the same scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Limits {
    pub max_pixels: usize,
    pub max_subsources: usize,
    pub max_layer_pixels: usize,
}

/// The page's limits.
pub const LIMITS: Limits = Limits {
    max_pixels: 1_000_000,
    max_subsources: 1024,
    max_layer_pixels: 16_000_000,
};

pub(crate) fn check_limits(scene: &Scene) -> Result<(), Failure> {
    let pixels: usize = scene.surfaces.iter().map(|s| s.pixel_count()).sum();
    if pixels > LIMITS.max_pixels {
        let field = if scene.surfaces.len() == 1 {
            "surface[0].resolution"
        } else {
            "surface"
        };
        return Err(Failure::too_large(
            Some(field),
            format!(
                "{pixels} pixels is more than the Lab renders at once ({}); lower the resolution (the command line renders up to {} per surface)",
                LIMITS.max_pixels,
                scaena::scene::MAX_PIXELS_PER_SURFACE
            ),
        ));
    }
    let mut enabled = 0usize;
    for (i, s) in scene.sources.iter().enumerate() {
        let n = s.emitter.subsources();
        if n > LIMITS.max_subsources && !matches!(s.emitter, scaena::scene::Emitter::Point) {
            return Err(Failure::too_large(
                Some(&format!("source[{i}].subsources")),
                format!(
                    "{n} sub-sources is more than the Lab renders ({}); the command line takes up to {}",
                    LIMITS.max_subsources,
                    scaena::scene::MAX_SUBSOURCES
                ),
            ));
        }
        enabled += usize::from(s.enabled);
    }
    if pixels.saturating_mul(enabled) > LIMITS.max_layer_pixels {
        return Err(Failure::too_large(
            Some("source"),
            format!(
                "{pixels} pixels × {enabled} sources is more than the Lab holds at once ({}); lower the resolution or turn sources off",
                LIMITS.max_layer_pixels
            ),
        ));
    }
    Ok(())
}

fn text(input: &[u8]) -> Result<&str, Failure> {
    std::str::from_utf8(input).map_err(|e| {
        Failure::bad(format!(
            "the request is not UTF-8 text (byte {})",
            e.valid_up_to()
        ))
    })
}

fn scene_file_json(text: &str) -> Result<SceneFile, Failure> {
    if text.trim().is_empty() {
        return Err(Failure::bad("the scene is empty"));
    }
    parse_json(text).map_err(|e| Failure::scene(&e))
}

/// Parse a scene file given as a JSON value (syntax and types only).
pub(crate) fn file_of(value: &serde_json::Value) -> Result<SceneFile, Failure> {
    scene_file_json(&value.to_string())
}

/// Validate and limit-check a scene file.
pub(crate) fn checked_file(file: &SceneFile) -> Result<Scene, Failure> {
    let scene = resolve_scene(file, &NoFiles).map_err(|e| Failure::scene(&e))?;
    check_limits(&scene)?;
    Ok(scene)
}

/// Parse, validate and limit-check a scene given as a JSON value.
pub(crate) fn checked_scene(value: serde_json::Value) -> Result<Scene, Failure> {
    checked_file(&file_of(&value)?)
}

fn json<T: Serialize>(v: &T) -> Result<Vec<u8>, Failure> {
    serde_json::to_vec(v).map_err(|e| Failure::internal(format!("could not encode: {e}")))
}

fn request<T: for<'de> Deserialize<'de>>(input: &[u8]) -> Result<T, Failure> {
    serde_json::from_slice(input).map_err(|e| Failure::bad(format!("bad request: {e}")))
}

// ------------------------------------------------------------------ state

/// What the module keeps between calls (one worker, one thread).
#[derive(Default)]
struct State {
    /// The scene of the last [`Op::Render`] with `keep`, and its layers so far.
    pending: Option<(Scene, Vec<Vec<SourceLayer>>)>,
    /// The last whole render ([`Op::Finish`]), for [`Op::Analyse`].
    last: Option<(Scene, Render)>,
}

thread_local! {
    static STATE: RefCell<State> = RefCell::new(State::default());
}

// ------------------------------------------------------------------ operations

/// Run one operation. `Ok` bytes are the answer, `Err` an error answer.
///
/// # Errors
/// Bad input of any kind, with the library's messages.
pub fn handle(op: Op, input: &[u8]) -> Result<Vec<u8>, Failure> {
    match op {
        Op::Meta => json(&meta()?),
        Op::Import => {
            #[derive(Deserialize)]
            struct Req {
                text: String,
                #[serde(default)]
                format: Option<String>,
            }
            let r: Req = request(input)?;
            json(&scaena::exchange::import(&r.text, r.format.as_deref())?)
        }
        Op::Toml => {
            let file = scene_file_json(text(input)?)?;
            Ok(scaena::exchange::scene_toml(&file)?.into_bytes())
        }
        Op::Render => {
            #[derive(Deserialize)]
            struct Req {
                scene: serde_json::Value,
                #[serde(default)]
                sources: Option<Vec<usize>>,
                #[serde(default)]
                keep: bool,
                #[serde(default)]
                whole: bool,
                #[serde(default)]
                mirror: bool,
                #[serde(default = "yes")]
                layers: bool,
            }
            fn yes() -> bool {
                true
            }
            let r: Req = request(input)?;
            let scene = checked_scene(r.scene)?;
            if r.whole {
                return frame(scene, r.mirror, r.layers);
            }
            Ok(render_part(scene, r.sources.as_deref(), r.keep).to_bytes())
        }
        Op::Finish => finish(input).map(|b| b.to_bytes()),
        Op::Analyse => STATE.with(|s| {
            let s = s.borrow();
            let (scene, render) = s
                .last
                .as_ref()
                .ok_or_else(|| Failure::bad("nothing rendered yet"))?;
            json(&results(scene, render))
        }),
        Op::Png => {
            #[derive(Deserialize)]
            struct Req {
                scene: serde_json::Value,
                #[serde(default)]
                surface: usize,
            }
            let r: Req = request(input)?;
            let scene = checked_scene(r.scene)?;
            if r.surface >= scene.surfaces.len() {
                return Err(Failure::bad(format!(
                    "surface {}: the scene has {} surface(s)",
                    r.surface,
                    scene.surfaces.len()
                )));
            }
            let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
            let sr = &render.surfaces[r.surface];
            scaena::encode::surface_png(sr, scene.settings.exposure).map_err(Failure::internal)
        }
        Op::Results => {
            let scene = checked_scene(request(input)?)?;
            let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
            json(&results(&scene, &render))
        }
        Op::Figure => {
            #[derive(Deserialize)]
            struct Req {
                scene: serde_json::Value,
                #[serde(default)]
                format: String,
                /// What the images show (the Lab's current view); left
                /// out: the default figure.
                #[serde(default)]
                view: scaena::exchange::FigureViewRequest,
            }
            let r: Req = request(input)?;
            let format = ReportFormat::parse(&r.format)?;
            let scene = checked_scene(r.scene)?;
            let view = r.view.resolve(&scene)?;
            let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
            let analysis = scaena::analysis::analyse(&scene, &render);
            Ok(
                scaena::exchange::report_in_view(&scene, &render, &analysis, format, &view)
                    .into_bytes(),
            )
        }
        Op::Sweep => json(&sweep::runs(request(input)?)?),
        Op::SweepFiles => json(&sweep::files(request(input)?)?),
    }
}

/// The results JSON of a render, as `scaena render` writes it.
#[must_use]
pub fn results(scene: &Scene, render: &Render) -> scaena::report::results::Results {
    let analysis = scaena::analysis::analyse(scene, render);
    scaena::report::results::results(scene, analysis)
}

#[derive(Serialize)]
struct Meta {
    name: &'static str,
    version: &'static str,
    limits: Limits,
    presets: Vec<PresetOut>,
    gels: Vec<GelOut>,
    colours: ColoursOut,
}

fn meta() -> Result<Meta, Failure> {
    Ok(Meta {
        name: "SCAENA Lab",
        version: scaena::VERSION,
        limits: LIMITS,
        presets: scaena::exchange::presets_out()?,
        gels: scaena::exchange::gels_out(),
        colours: scaena::exchange::colours_out(),
    })
}

// ------------------------------------------------------------------ render

/// The float layers of `sources` (every enabled source without it).
/// Sources not listed are turned off for this render: each layer depends
/// only on its own source, the occluders and the surface, so a layer is the
/// same whichever others are rendered with it.
#[must_use]
pub fn render_sources(scene: &Scene, sources: Option<&[usize]>) -> Render {
    match sources {
        None => scaena::illuminance::render(scene, Method::Fast, &|_| {}),
        Some(list) => {
            let mut part = scene.clone();
            for (k, s) in part.sources.iter_mut().enumerate() {
                s.enabled = s.enabled && list.contains(&k);
            }
            scaena::illuminance::render(&part, Method::Fast, &|_| {})
        }
    }
}

fn render_part(scene: Scene, sources: Option<&[usize]>, keep: bool) -> Binary {
    let render = render_sources(&scene, sources);
    let out = wire::layers_out(&scene, &render, true, false);
    STATE.with(|s| {
        let mut s = s.borrow_mut();
        s.pending = keep.then(|| {
            let layers = render.surfaces.into_iter().map(|sr| sr.layers).collect();
            (scene, layers)
        });
    });
    out
}

/// Join layers rendered apart into whole surfaces: layers in source order,
/// then the RGB composite of the library (the same bits as one render).
///
/// # Errors
/// If the layers do not fit the scene (a wrong surface size or source).
pub fn join(scene: &Scene, parts: Vec<Vec<SourceLayer>>) -> Result<Render, Failure> {
    let mut surfaces = Vec::with_capacity(scene.surfaces.len());
    for (si, (surface, mut layers)) in scene.surfaces.iter().zip(parts).enumerate() {
        let n = surface.pixel_count();
        layers.sort_by_key(|l| l.source);
        let want: Vec<usize> = scene.enabled_sources().map(|(k, _)| k).collect();
        let have: Vec<usize> = layers.iter().map(|l| l.source).collect();
        if want != have
            || layers
                .iter()
                .any(|l| l.unoccluded.len() != n || l.visibility.len() != n)
        {
            return Err(Failure::bad(format!(
                "surface {si}: layers of sources {have:?} do not make the scene's {want:?}"
            )));
        }
        let rgb = scaena::illuminance::composite(scene, n, &layers);
        surfaces.push(SurfaceRender {
            surface: si,
            nx: surface.nx,
            ny: surface.ny,
            layers,
            rgb,
        });
    }
    Ok(Render { surfaces })
}

/// `x` and `y` equal to the bit: `==` and the same `Debug` text (which
/// tells −0.0 from 0.0, where `==` does not).
fn same<T: PartialEq + std::fmt::Debug>(x: &T, y: &T) -> bool {
    x == y && format!("{x:?}") == format!("{y:?}")
}

/// A source as far as its layers are concerned: the composite reads its
/// colour, people read its label; the layers read everything else.
fn layer_key(s: &Source) -> Source {
    let mut s = s.clone();
    s.label.clear();
    s.colour_description.clear();
    s.colour_temperature_k = None;
    s.colour = Default::default();
    s.enabled = true;
    s
}

/// Render `scene` whole, reusing the layers of `last` (the previous
/// render, of the scene given with it; the layers reused are moved out of
/// it, not copied) that cannot have changed: a layer
/// depends only on its source (not its colour), the occluders, its surface
/// and ε, so one taken from `last` has the bits a fresh render would give.
/// The others are rendered (only their sources turned on, only their
/// surface), and each surface is composited in source order
/// ([`join`]): the same bits as [`scaena::illuminance::render`] of the
/// whole scene (`tests/parity.rs`). Also returns how many layers were
/// rendered.
///
/// # Errors
/// Never for a scene the module accepted (validated and within the limits: the layers always fit).
pub fn render_cached(
    scene: &Scene,
    last: Option<(&Scene, &mut Render)>,
) -> Result<(Render, usize), Failure> {
    let wanted: Vec<usize> = scene.enabled_sources().map(|(k, _)| k).collect();
    let mut shared = last.filter(|(old, _)| {
        same(&old.occluders, &scene.occluders)
            && old.settings.epsilon_m2.to_bits() == scene.settings.epsilon_m2.to_bits()
    });
    let mut parts = Vec::with_capacity(scene.surfaces.len());
    let mut rendered = 0;
    for (si, surface) in scene.surfaces.iter().enumerate() {
        let mut old = shared.as_mut().and_then(|(old, render)| {
            let os = old.surfaces.get(si)?;
            let sr = render.surfaces.get_mut(si)?;
            same(os, surface).then_some((*old, sr))
        });
        let mut layers: Vec<SourceLayer> = Vec::with_capacity(wanted.len());
        let mut missing = Vec::new();
        for &k in &wanted {
            // a kept layer is moved out of the last render (no copy: a drag keeps most of them)
            let hit = old.as_mut().and_then(|(old, sr)| {
                let was = old.sources.get(k)?;
                if !same(&layer_key(was), &layer_key(&scene.sources[k])) {
                    return None;
                }
                let at = sr.layers.iter().position(|l| l.source == k)?;
                Some(sr.layers.swap_remove(at))
            });
            match hit {
                Some(l) => layers.push(l),
                None => missing.push(k),
            }
        }
        if !missing.is_empty() {
            let mut part = scene.clone();
            part.surfaces = vec![surface.clone()];
            for (k, s) in part.sources.iter_mut().enumerate() {
                s.enabled = s.enabled && missing.contains(&k);
            }
            let r = scaena::illuminance::render(&part, Method::Fast, &|_| {});
            rendered += missing.len();
            layers.extend(r.surfaces.into_iter().flat_map(|sr| sr.layers));
        }
        parts.push(layers);
    }
    Ok((join(scene, parts)?, rendered))
}

/// [`Op::Render`] with `whole`: the frame the page draws, from the layers
/// of the last whole render where they still hold.
fn frame(scene: Scene, mirror: bool, layers: bool) -> Result<Vec<u8>, Failure> {
    STATE.with(|s| {
        let mut s = s.borrow_mut();
        let mut last = s.last.take();
        let (render, rendered) = render_cached(&scene, last.as_mut().map(|(a, b)| (&*a, b)))?;
        drop(last);
        let mut out = wire::frame_out(&scene, &render, mirror, layers);
        if !layers {
            out.header["without_layers"] = true.into();
        }
        out.header["layers_rendered"] = rendered.into();
        s.pending = None;
        s.last = Some((scene, render));
        Ok(out.to_bytes())
    })
}

fn finish(input: &[u8]) -> Result<Binary, Failure> {
    // No input: no other worker rendered a share.
    let other = if input.is_empty() {
        None
    } else {
        Some(split_binary(input).map_err(Failure::bad)?)
    };
    STATE.with(|s| {
        let mut s = s.borrow_mut();
        let (scene, mut parts) = s
            .pending
            .take()
            .ok_or_else(|| Failure::bad("no render to finish"))?;
        if let Some(other) = &other {
            wire::add_layers(&scene, other, &mut parts).map_err(Failure::bad)?;
        }
        let render = join(&scene, parts)?;
        let out = wire::layers_out(&scene, &render, false, true);
        s.last = Some((scene, render));
        Ok(out)
    })
}

// ------------------------------------------------------------------ exports

thread_local! {
    static INPUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    static OUTPUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// A buffer of `len` bytes for the next request; the page writes the
/// request there (the pointer is valid until the next call of this).
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn scaena_input(len: usize) -> *mut u8 {
    INPUT.with(|b| {
        let mut b = b.borrow_mut();
        b.clear();
        b.resize(len, 0);
        b.as_mut_ptr()
    })
}

/// Run operation `op` on the request in the input buffer. 0: the output
/// holds the answer; 1: it holds an error (JSON, as the server's errors);
/// 2: no such operation.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn scaena_call(op: u32) -> u32 {
    call(Op::from_u32(op), handle)
}

/// What every export does with an operation: `None` (no such operation)
/// → 2; else the request is taken from the input buffer, the answer of
/// `handle` put in the output buffer, and 0 returned (1 with an error
/// answer, JSON).
pub(crate) fn call<O>(
    op: Option<O>,
    handle: impl FnOnce(O, &[u8]) -> Result<Vec<u8>, Failure>,
) -> u32 {
    let Some(op) = op else {
        return 2;
    };
    let input = INPUT.with(|b| std::mem::take(&mut *b.borrow_mut()));
    let (code, bytes) = match handle(op, &input) {
        Ok(b) => (0, b),
        Err(f) => (1, serde_json::to_vec(&f).unwrap_or_default()),
    };
    OUTPUT.with(|o| *o.borrow_mut() = bytes);
    code
}

/// Where the answer of the last call starts.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn scaena_output_ptr() -> *const u8 {
    OUTPUT.with(|o| o.borrow().as_ptr())
}

/// How many bytes the answer of the last call has.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn scaena_output_len() -> usize {
    OUTPUT.with(|o| o.borrow().len())
}
