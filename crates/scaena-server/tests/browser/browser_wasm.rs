//! The Lab with its engine in the page (the scaena library as WebAssembly
//! in Web Workers), in real headless Chromium through chromedriver:
//!
//! - the served page renders through the engine; its images and results
//!   equal the library's (the command line's) for every preset and for
//!   random scenes;
//! - the drag benchmark: images drawn per second during a 60 Hz pointer
//!   drag of note-b's key light at 400 × 200 and 800 × 400 (16 sub-sources),
//!   latency from pointer move to image, the final analysis after the drag
//!   — printed and written to `target/lab-screenshots/wasm-drag-rate.txt`,
//!   figures, not assertions (the machine is shared);
//! - the offline file (`offline_page`, what `scaena export-lab` writes),
//!   opened from `file://` with the server stopped and every network
//!   request sent to a dead proxy: it renders, a drag moves the shadow as
//!   physics says, export/import and the URL state work.
//!
//! Runs like `lab_page.rs` (skipped without Chromium unless
//! `SCAENA_BROWSER_TESTS=1`). Screenshots: `target/lab-screenshots/wasm-*.png`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

// the random stages of the engine's own parity tests (one generator for both)
#[path = "../../../scaena-wasm/tests/common/random_scene.rs"]
mod random_scene;

use crate::support::*;
use base64::Engine as _;
use fantoccini::Client;
use random_scene::{Stages, random_scene};
use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};
use serde_json::{Value, json};
use std::path::Path;
use std::time::{Duration, Instant};

const DEADLINE: Duration = Duration::from_secs(420);

// ------------------------------------------------------------------ parity

/// How two float arrays differ: values not bit-identical, largest relative
/// difference.
#[derive(Default, Debug, Clone)]
struct Diff {
    values: usize,
    differ: usize,
    max_rel: f64,
    /// The first few places that differ (results JSON).
    places: Vec<String>,
}

impl Diff {
    fn floats(&mut self, a: &[f32], b: &[f32]) {
        self.values += a.len();
        for (x, y) in a.iter().zip(b) {
            if x.to_bits() != y.to_bits() {
                self.differ += 1;
                let (x, y) = (f64::from(*x), f64::from(*y));
                let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-30);
                self.max_rel = self.max_rel.max(rel);
            }
        }
    }
    /// Numbers of two JSON documents (same shape required).
    fn json(&mut self, a: &Value, b: &Value, path: &str) -> R<()> {
        match (a, b) {
            (Value::Number(x), Value::Number(y)) => {
                self.values += 1;
                let (x, y) = (x.as_f64().unwrap_or(0.0), y.as_f64().unwrap_or(0.0));
                if x.to_bits() != y.to_bits() {
                    self.differ += 1;
                    let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-30);
                    self.max_rel = self.max_rel.max(rel);
                    if self.places.len() < 4 {
                        self.places.push(format!("{path}: {x:e} vs {y:e}"));
                    }
                }
            }
            (Value::Array(x), Value::Array(y)) => {
                ensure!(
                    x.len() == y.len(),
                    "{path}: {} vs {} items",
                    x.len(),
                    y.len()
                );
                for (k, (p, q)) in x.iter().zip(y).enumerate() {
                    self.json(p, q, &format!("{path}[{k}]"))?;
                }
            }
            (Value::Object(x), Value::Object(y)) => {
                ensure!(
                    x.keys().eq(y.keys()),
                    "{path}: keys differ: {:?} vs {:?}",
                    x.keys().collect::<Vec<_>>(),
                    y.keys().collect::<Vec<_>>()
                );
                for (k, p) in x {
                    self.json(p, &y[k], &format!("{path}.{k}"))?;
                }
            }
            _ => {
                ensure!(a == b, "{path}: {a} vs {b}");
            }
        }
        Ok(())
    }
}

fn f32s(b64: &Value) -> Vec<f32> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64.as_str().unwrap_or(""))
        .unwrap_or_default();
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// The engine in the page renders and analyses `f`; the floats (base64)
/// and the results come back. Call only while the page is idle.
async fn page_render(c: &Client, f: &SceneFile, v: u64) -> R<Value> {
    let text = serde_json::to_string(f).unwrap();
    js_async(
        c,
        &format!(
            "const text = {text:?};
             const lab = window.scaenaLab;
             const r = await lab.engine.render({v}, text, JSON.parse(text));
             const b64 = (a) => {{ const u = new Uint8Array(a.buffer, a.byteOffset, a.byteLength); let s = '';
               for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode(...u.subarray(i, i + 0x8000)); return btoa(s); }};
             const surfaces = lab.surfacesOf(r.answer);
             const {{ v: av, results }} = await lab.engine.analyse();
             return {{ av, results, surfaces: surfaces.map(s => ({{ rgb: b64(s.rgb), rgba: b64(s.rgba),
               layers: s.layers.map(l => ({{ source: l.source, u: b64(l.unoccluded), vis: b64(l.visibility) }})) }})) }};"
        ),
    )
    .await
}

/// The page's engine against the library for one scene: (floats, results) diffs.
async fn compare(c: &Client, f: &SceneFile, v: u64) -> R<(Diff, Diff)> {
    let scene = resolve_scene(f, &NoFiles).map_err(|e| e.to_string())?;
    let reference = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let got = page_render(c, f, v).await?;
    ensure!(
        got["av"] == json!(v),
        "analysed version {} for {v}",
        got["av"]
    );
    let mut floats = Diff::default();
    let surfaces = got["surfaces"].as_array().ok_or("no surfaces")?;
    ensure!(
        surfaces.len() == reference.surfaces.len(),
        "{} surfaces",
        surfaces.len()
    );
    for (s, sr) in surfaces.iter().zip(&reference.surfaces) {
        floats.floats(&f32s(&s["rgb"]), &sr.rgb);
        let layers = s["layers"].as_array().ok_or("no layers")?;
        ensure!(layers.len() == sr.layers.len(), "layers");
        for (l, want) in layers.iter().zip(&sr.layers) {
            ensure!(l["source"] == json!(want.source), "layer order");
            floats.floats(&f32s(&l["u"]), &want.unoccluded);
            floats.floats(&f32s(&l["vis"]), &want.visibility);
        }
        // the display pixels are the command line's PNG pixels
        let rgba = base64::engine::general_purpose::STANDARD
            .decode(s["rgba"].as_str().unwrap_or(""))
            .unwrap_or_default();
        let srgb = scaena::tonemap::to_srgb8(&scaena::tonemap::tonemap_rgb(
            &sr.rgb,
            scene.settings.exposure,
        ));
        let rgb: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        ensure!(rgb == srgb, "display pixels differ from the PNG's");
    }
    let want = serde_json::to_value(scaena::report::results::results(
        &scene,
        scaena::analysis::analyse(&scene, &reference),
    ))
    .unwrap();
    let mut results = Diff::default();
    results.json(&got["results"], &want, "results")?;
    Ok((floats, results))
}

/// The page's random stages: 96 × 48 pixels, sometimes a floor, every light on.
const STAGES: Stages = Stages {
    resolution: (96, 48),
    floor: true,
    lights_off: false,
};

async fn parity(c: &Client) -> R<String> {
    let mut scenes: Vec<(String, SceneFile)> = Vec::new();
    for p in scaena::presets::PRESETS {
        let mut f = parse_toml(p.toml).map_err(|e| e.to_string())?;
        if f.sources.iter().any(|s| s.ies.is_some()) {
            continue;
        }
        f.apply_overrides(Some((160, 80)), None);
        scenes.push((p.name.to_string(), f));
    }
    for seed in 1..=12u64 {
        let f = random_scene(seed, STAGES);
        if resolve_scene(&f, &NoFiles).is_ok() {
            scenes.push((format!("random {seed}"), f));
        }
    }
    let (mut floats, mut results) = (Diff::default(), Diff::default());
    for (k, (name, f)) in scenes.iter().enumerate() {
        let (a, b) = compare(c, f, 1_000_000 + k as u64)
            .await
            .map_err(|e| format!("{name}: {e}"))?;
        println!(
            "parity {name}: {} of {} floats differ (max rel. {:.1e}); results {} of {} numbers differ (max rel. {:.1e}) {:?}",
            a.differ, a.values, a.max_rel, b.differ, b.values, b.max_rel, b.places
        );
        ensure!(
            a.max_rel <= 1e-6 && b.max_rel <= 1e-6,
            "{name}: the page's engine differs from the library by more than 1e-6 relative"
        );
        floats.values += a.values;
        floats.differ += a.differ;
        floats.max_rel = floats.max_rel.max(a.max_rel);
        results.values += b.values;
        results.differ += b.differ;
        results.max_rel = results.max_rel.max(b.max_rel);
        if results.places.len() < 8 {
            results
                .places
                .extend(b.places.iter().take(2).map(|p| format!("{name}: {p}")));
        }
    }
    println!(
        "results numbers that differ, for example: {:#?}",
        results.places
    );
    Ok(format!(
        "{} scenes ({} presets and random ones): {} of {} floats differ (max rel. {:.1e}), {} of {} numbers of the results differ (max rel. {:.1e})",
        scenes.len(),
        scenes
            .iter()
            .filter(|(n, _)| !n.starts_with("random"))
            .count(),
        floats.differ,
        floats.values,
        floats.max_rel,
        results.differ,
        results.values,
        results.max_rel
    ))
}

// ------------------------------------------------------------------ drag benchmark

/// One sweep of drags at 60 moves a second: (images/s, median latency ms,
/// median render ms, final analysis ms, images drawn, versions in order).
async fn drag_rate(c: &Client, label: &str) -> R<String> {
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let to = view_point(c, "plan", 1.5, 0.5).await?;
    let mut best: Option<(f64, String)> = None;
    for attempt in 1..=2 {
        let lite = num(c, "window.scaena.stats.imagesWithoutLayers").await?;
        let s = measure_drag_with(c, from, to, 45, 4, Input::Cdp { hz: 60.0 }).await?;
        let rate = s.rate();
        ensure!(s.ordered, "a stale state was drawn after a newer one");
        // drag frames leave the light layers out; the final state has them all again
        let lite = num(c, "window.scaena.stats.imagesWithoutLayers").await? - lite;
        ensure!(lite > 0.0, "no drag frame came without its layers");
        let whole = lab(c, "[lab.lastResponse.withoutLayers, lab.lastResponse.surfaces.map(s => s.layers.length), lab.scene.source.filter(s => s.enabled !== false).length, lab.renderedVersion === lab.version]").await?;
        ensure!(
            whole[0] == json!(false)
                && whole[1]
                    .as_array()
                    .is_some_and(|l| l.iter().all(|n| *n == whole[2]))
                && whole[3] == json!(true),
            "after the drag the page does not have every layer of the final state: {whole}"
        );

        let line = format!(
            "{label}: {rate:.1} images/s drawn during a 60 Hz drag ({} in {:.2} s, {} pointer moves received, {lite} images without layers), {:.1} a second shown on screen ({:.1} frames a second); pointer move to image drawn: median {:.0} ms, 90 % {:.0} ms; to the frame showing it: median {:.0} ms; engine render median {:.1} ms + answer copied out {:.1} ms, drawing {:.1} ms; final analysis shown {:.0} ms after the last change",
            s.drawn,
            s.secs,
            s.moves,
            s.shown_rate(),
            s.frame_rate(),
            s.p50,
            s.p90,
            s.shown_p50,
            s.render,
            s.copy,
            s.draw,
            s.final_analysis,
        );
        println!("sweep {attempt}: {line}");
        if best.as_ref().is_none_or(|(r, _)| rate > *r) {
            best = Some((rate, line));
        }
    }
    analysis_is_final(c, from, to).await?;
    Ok(best.map(|(_, l)| l).unwrap_or_default())
}

/// After a drag that ends away from where it began: the analysis on show is
/// the final state's (rendered as a drag frame and analysed before it is
/// rendered whole), equal to a fresh render and analysis of the scene (to
/// 1e-9 relative: see "Same answer as the command line" in
/// docs/PERFORMANCE.md), for the scene shown.
async fn analysis_is_final(c: &Client, from: (f64, f64), to: (f64, f64)) -> R<()> {
    for (a, b) in [(from, to), (to, from)] {
        cdp_drag(c, a, b, 45, 60.0, 1).await?;
        idle(c).await?;
        let same = js_async(
            c,
            "const lab = window.scaenaLab; const fresh = await lab.engine.results(JSON.stringify(lab.scene));
             let worst = 0, at = '';
             const walk = (a, b, p) => {
               if (typeof a === 'number' && typeof b === 'number') {
                 const d = a === b ? 0 : Math.abs(a - b) / Math.max(Math.abs(a), Math.abs(b));
                 if (!(d <= worst)) { worst = d; at = p; }
                 return d <= 1e-9;
               }
               if (a && b && typeof a === 'object' && typeof b === 'object') {
                 const ka = Object.keys(a), kb = Object.keys(b);
                 return ka.length === kb.length && ka.map((k) => walk(a[k], b[k], p + '.' + k)).every(Boolean);
               }
               return a === b;
             };
             return [walk(lab.lastResults, fresh, ''), worst, at, lab.analysedVersion === lab.version,
               JSON.stringify(lab.resultsScene) === JSON.stringify(lab.scene)];",
        )
        .await?;
        ensure!(
            same[0] == json!(true) && same[3] == json!(true) && same[4] == json!(true),
            "after the drag the analysis shown is not the final state's: {same}"
        );
    }
    Ok(())
}

// ------------------------------------------------------------------ scenarios

async fn served(c: &Client, url: &str) -> R<Vec<String>> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    shot(c, "wasm-01-served-note-b-400x200.png").await?;
    let info = js(c, "const l = window.scaenaLab; return [l.engine.workers.length, l.engine.offline, l.lastResults.surfaces[0].resolution, !!document.getElementById('live-rate'), typeof window.scaena.stats.rate]").await?;
    println!("served page: [workers, offline, resolution, live rate shown, stats] = {info}");
    ensure!(
        info[1] == json!(false) && info[2] == json!([400, 200]) && info[3] == json!(true),
        "served page: {info}"
    );
    let mut figures = vec![parity(c).await?];
    println!("{}", figures[0]);
    // the page's own scene again
    c.goto("about:blank").await.map_err(|e| e.to_string())?;
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    figures.push(drag_rate(c, "note-b 400 x 200 x 16 (served page)").await?);
    shot(c, "wasm-02-served-after-drag.png").await?;
    let mut big = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    big.apply_overrides(Some((800, 400)), Some(16));
    c.goto("about:blank").await.map_err(|e| e.to_string())?;
    c.goto(&link(url, &big)).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    figures.push(drag_rate(c, "note-b 800 x 400 x 16 (served page)").await?);
    shot(c, "wasm-03-served-800x400.png").await?;
    let errors = js(c, "return window.scaenaLab.jsErrors").await?;
    ensure!(errors == json!([]), "script errors: {errors}");
    Ok(figures)
}

async fn offline(c: &Client, file: &Path) -> R<Vec<String>> {
    let url = format!("file://{}", file.display());
    c.goto(&url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    shot(c, "wasm-10-offline-note-b.png").await?;
    let info = js(c, "const l = window.scaenaLab; return [l.engine.workers.length, l.engine.offline, l.lastResults.surfaces[0].resolution, location.protocol]").await?;
    println!("offline file: [workers, offline, resolution, protocol] = {info}");
    ensure!(
        info[1] == json!(true) && info[2] == json!([400, 200]) && info[3] == json!("file:"),
        "offline file: {info}"
    );
    // No request left the page: every resource it loaded is a blob or data URL.
    let res = js(c, "return performance.getEntriesByType('resource').map(e => e.name).filter(n => !/^(blob|data):/.test(n))").await?;
    ensure!(res == json!([]), "the offline file fetched {res}");
    let mut figures = vec![drag_rate(c, "note-b 400 x 200 x 16 (offline file)").await?];
    // note-b: the key light at x = -1.5 throws its shadow right of centre;
    // dragged to x = +1.5 it throws it to the left (similar triangles).
    let before = shadow_xs(c, "key").await?;
    ensure!(
        !before.is_empty() && before.iter().all(|&x| x > 0.0),
        "key shadow should be right of centre: {before:?}"
    );
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let to = view_point(c, "plan", 1.5, 0.5).await?;
    drag(c, from, to, 30, 16, 1).await?;
    idle(c).await?;
    let pos = js(c, "return window.scaenaLab.scene.source[0].position_m").await?;
    ensure!(
        (pos[0].as_f64().unwrap_or(f64::NAN) - 1.5).abs() < 0.05,
        "key should be at x = 1.5: {pos}"
    );
    let after = shadow_xs(c, "key").await?;
    println!("offline: key shadow centroid x {before:?} -> {after:?}");
    ensure!(
        !after.is_empty() && after.iter().all(|&x| x < 0.0),
        "key shadow should now be left of centre: {after:?}"
    );
    shot(c, "wasm-11-offline-key-dragged.png").await?;
    // Export as TOML and import it again: the same scene.
    let round = js_async(
        c,
        "const lab = window.scaenaLab; const before = JSON.stringify(lab.scene);
         const toml = await lab.engine.toml(before);
         const back = await lab.engine.importText(toml, 'toml');
         return [toml.startsWith('# SCAENA scene'), JSON.stringify(back.scene) === before, back.format];",
    )
    .await?;
    ensure!(
        round == json!([true, true, "toml"]),
        "TOML round trip: {round}"
    );
    // Import by drop: note-c mixes colours.
    let toml = scaena::presets::find("note-c").unwrap().toml;
    js(
        c,
        &format!(
            "const dt = new DataTransfer(); dt.items.add(new File([{}], 'note_c.toml', {{type: 'text/plain'}}));
             for (const t of ['dragenter', 'dragover', 'drop']) window.dispatchEvent(new DragEvent(t, {{dataTransfer: dt, bubbles: true, cancelable: true}}));
             return 1",
            serde_json::to_string(toml).unwrap()
        ),
    )
    .await?;
    let t0 = Instant::now();
    while js(c, "return window.scaenaLab.scene.name").await? != json!("note-c") {
        // the Lab asks before a file replaces unsaved edits: say yes
        js(
            c,
            "const d = document.getElementById('confirm'); if (d && d.open) document.getElementById('confirm-ok').click(); return 1",
        )
        .await?;
        ensure!(
            t0.elapsed() < Duration::from_secs(10),
            "the dropped scene was not opened"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    idle(c).await?;
    let paths = js(
        c,
        "return window.scaenaLab.lastResults.verdict.physical.paths",
    )
    .await?;
    ensure!(
        paths
            .as_array()
            .is_some_and(|a| a.contains(&json!("colour_mixing"))),
        "note-c should mix colours: {paths}"
    );
    shot(c, "wasm-12-offline-note-c-imported.png").await?;
    // The PNG and results exports work offline.
    let ex = js_async(
        c,
        "const lab = window.scaenaLab; const t = JSON.stringify(lab.scene);
         const png = await lab.engine.png(t, 0); const res = await lab.engine.results(t);
         return [png.type, png.size > 100, res.scene];",
    )
    .await?;
    ensure!(ex == json!(["image/png", true, "note-c"]), "exports: {ex}");
    figures.push(figure_exports(c).await?);
    figures.push(experiment_panel(c).await?);
    // A bad scene gets the library's message.
    js(c, "const card = document.querySelector('[data-item=\"s0\"]'); for (const [f, v] of [['x', 0], ['z', 2.5], ['y', 1]]) { const e = card.querySelector(`[data-f=\"${f}\"]`); e.value = String(v); e.dispatchEvent(new Event('input', {bubbles: true})); } return 1").await?;
    idle(c).await?;
    let st = js(c, "return document.getElementById('status').textContent").await?;
    ensure!(
        st.as_str()
            .is_some_and(|s| s.contains("source[0].position_m")),
        "status after a light inside a person: {st}"
    );
    // The URL keeps the scene: reopening the file with it shows the same scene.
    js(c, "const card = document.querySelector('[data-item=\"s0\"]'); for (const [f, v] of [['x', -2], ['z', 1], ['y', 2.5]]) { const e = card.querySelector(`[data-f=\"${f}\"]`); e.value = String(v); e.dispatchEvent(new Event('input', {bubbles: true})); } return 1").await?;
    idle(c).await?;
    tokio::time::sleep(Duration::from_millis(400)).await;
    let href = js(c, "return location.href").await?;
    let href = href.as_str().unwrap_or("").to_string();
    ensure!(
        href.starts_with("file://") && href.contains("#scene="),
        "URL: {href}"
    );
    let before = js(c, "return JSON.stringify(window.scaenaLab.scene)").await?;
    c.goto("about:blank").await.map_err(|e| e.to_string())?;
    c.goto(&href).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    let after = js(c, "return JSON.stringify(window.scaenaLab.scene)").await?;
    ensure!(before == after, "the link did not reproduce the scene");
    shot(c, "wasm-13-offline-from-link.png").await?;
    let res = js(c, "return performance.getEntriesByType('resource').map(e => e.name).filter(n => !/^(blob|data):/.test(n))").await?;
    ensure!(res == json!([]), "the offline file fetched {res}");
    let errors = js(c, "return window.scaenaLab.jsErrors").await?;
    ensure!(errors == json!([]), "script errors: {errors}");
    figures.push("offline file: renders, drag moves the key's shadow from right to left, TOML export/import, drop import, PNG and results export, errors, URL state".into());
    Ok(figures)
}

/// Click an export button and catch what it downloads: [type, size, text
/// (for text types)] of each blob the page makes a download of.
async fn downloads_of(c: &Client, button: &str, mime: &str) -> R<Value> {
    js_async(
        c,
        &format!(
            "const made = []; const orig = URL.createObjectURL;
             URL.createObjectURL = (b) => {{ if (b instanceof Blob) made.push(b); return orig.call(URL, b); }};
             const clicks = HTMLAnchorElement.prototype.click;
             HTMLAnchorElement.prototype.click = function () {{}};
             try {{
               document.getElementById('export-menu').open = true;
               document.getElementById('{button}').click();
               const t0 = performance.now();
               while (!made.some(b => b.type === '{mime}') && performance.now() - t0 < 30000) await new Promise(r => setTimeout(r, 50));
               await new Promise(r => setTimeout(r, 50));
             }} finally {{ URL.createObjectURL = orig; HTMLAnchorElement.prototype.click = clicks; }}
             const st = document.getElementById('status').textContent;
             return {{ status: st, blobs: await Promise.all(made.map(async b => [b.type, b.size, /^(text|image\\/svg)/.test(b.type) ? await b.text() : ''])) }};"
        ),
    )
    .await
}

/// The figure and report exports in the offline file (no server): the
/// library's figure SVG and report from the page's engine, the figure as
/// PNG rasterised in the page.
async fn figure_exports(c: &Client) -> R<String> {
    let mut seen = Vec::new();
    for (button, mime, mark, least) in [
        ("export-figure-svg", "image/svg+xml", "<svg", 1000),
        (
            "export-report-md",
            "text/markdown",
            "Physical criteria: M1",
            200,
        ),
        ("export-report-html", "text/html", "<svg", 1000),
        ("export-figure-png", "image/png", "", 1000),
    ] {
        let d = downloads_of(c, button, mime).await?;
        let blobs = d["blobs"].as_array().cloned().unwrap_or_default();
        let last = blobs.last().cloned().unwrap_or(Value::Null);
        ensure!(
            last[0].as_str() == Some(mime) && last[1].as_u64().unwrap_or(0) > least,
            "{button} in the offline file: {} (status: {})",
            serde_json::to_string(
                &blobs
                    .iter()
                    .map(|b| (b[0].clone(), b[1].clone()))
                    .collect::<Vec<_>>()
            )
            .unwrap_or_default(),
            d["status"]
        );
        ensure!(
            last[2].as_str().is_some_and(|t| t.contains(mark)),
            "{button}: the text lacks {mark}"
        );
        seen.push(format!("{button} {} bytes", last[1]));
    }
    // The same figure as the command line: the library's SVG for the same scene.
    let scene = js(c, "return JSON.stringify(window.scaenaLab.scene)").await?;
    let file =
        scaena::scene::parse_json(scene.as_str().unwrap_or("")).map_err(|e| e.to_string())?;
    let sc = resolve_scene(&file, &NoFiles).map_err(|e| e.to_string())?;
    let r = scaena::illuminance::render(&sc, scaena::illuminance::Method::Fast, &|_| {});
    let a = scaena::analysis::analyse(&sc, &r);
    let lib = scaena::exchange::report(&sc, &r, &a, scaena::exchange::ReportFormat::Svg);
    let page = js_async(
        c,
        "const l = window.scaenaLab; return await l.engine.figure(JSON.stringify(l.scene), 'svg');",
    )
    .await?;
    ensure!(
        page.as_str() == Some(lib.as_str()),
        "the page's figure differs from the library's ({} vs {} bytes)",
        page.as_str().map_or(0, str::len),
        lib.len()
    );
    Ok(format!(
        "offline figure and report exports from the page's engine: {}; the SVG equals the library's",
        seen.join(", ")
    ))
}

/// The Experiment panel in the offline file: the first light moved away
/// from the wall, the illuminance at a point measured with the inverse-square
/// and cosine law's prediction, plotted, exported; the numbers equal the
/// library's sweep of the same scene.
async fn experiment_panel(c: &Client) -> R<String> {
    js(
        c,
        "const set = (id, v) => { const e = document.getElementById(id); e.value = String(v); e.dispatchEvent(new Event('change', {bubbles: true})); };
         set('exp-field', 'source[0].position_m.z');
         set('exp-start', 1); set('exp-end', -1); set('exp-steps', 5);
         set('exp-measure', document.querySelector('#exp-measure option[value^=\"E:\"]').value);
         set('exp-point', '-2.5,2.8');
         document.getElementById('exp-run').click(); return 1",
    )
    .await?;
    let t0 = Instant::now();
    loop {
        let done = js(c, "const r = window.scaenaLab.experiment.result; return !!(r && r.done === r.total && !document.getElementById('exp-csv').disabled)").await?;
        if done == json!(true) {
            break;
        }
        let st = js(
            c,
            "return document.getElementById('exp-status').textContent",
        )
        .await?;
        ensure!(
            t0.elapsed() < Duration::from_secs(120),
            "the sweep did not finish: {st}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    js(
        c,
        "document.getElementById('experiment-h').scrollIntoView(); return 1",
    )
    .await?;
    shot(c, "wasm-14-offline-experiment.png").await?;
    js(c, "window.scrollTo(0, 0); return 1").await?;
    let r = js(c, "return window.scaenaLab.experiment.result").await?;
    let runs = r["runs"].as_array().cloned().unwrap_or_default();
    ensure!(runs.len() == 5, "5 runs: {r}");
    let e: Vec<f64> = runs
        .iter()
        .filter_map(|x| x["readings"][0]["value"].as_f64())
        .collect();
    let p: Vec<f64> = runs
        .iter()
        .filter_map(|x| x["readings"][0]["predicted"].as_f64())
        .collect();
    ensure!(
        e.len() == 5 && p.len() == 5,
        "measured {e:?}, predicted {p:?}"
    );
    ensure!(
        e.windows(2).all(|w| w[1] < w[0]),
        "E should fall as the key moves away from the wall: {e:?}"
    );
    // The library's own sweep of the same scene: the same readings.
    let scene = js(
        c,
        "return JSON.stringify(window.scaenaLab.experiment.result.req.scene)",
    )
    .await?;
    let measure = r["req"]["measure"].as_str().unwrap_or("").to_string();
    let file =
        scaena::scene::parse_json(scene.as_str().unwrap_or("")).map_err(|e| e.to_string())?;
    let spec = scaena::experiment::SweepSpec::new(
        String::new(),
        String::new(),
        vec![scaena::experiment::Vary::parse("source[0].position_m.z=1:-1:5").map_err(|e| e.0)?],
        false,
        scaena::experiment::Measure::parse_list(&measure).map_err(|e| e.0)?,
    )
    .map_err(|e| e.0)?;
    let planned = scaena::experiment::sweep::plan(&file, &NoFiles, &spec).map_err(|e| e.0)?;
    let lib = scaena::experiment::sweep::run(&file, planned, &spec, &|| {}).map_err(|e| e.0)?;
    for (k, run) in lib.runs.iter().enumerate() {
        let want = run.readings[0].value.number().unwrap_or(f64::NAN);
        let pred = run.readings[0]
            .predicted
            .as_ref()
            .and_then(scaena::experiment::measure::Cell::number)
            .unwrap_or(f64::NAN);
        ensure!(
            (e[k] - want).abs() <= 1e-6 * want.abs() && (p[k] - pred).abs() <= 1e-9 * pred.abs(),
            "run {k}: the page measured {} (predicted {}), the library {want} ({pred})",
            e[k],
            p[k]
        );
    }
    let worst = e
        .iter()
        .zip(&p)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max);
    // The CSV and the plot, as `scaena sweep` writes them.
    let csv = downloads_of(c, "exp-csv", "text/csv").await?;
    let text = csv["blobs"]
        .as_array()
        .and_then(|b| b.last())
        .map_or(&Value::Null, |b| &b[2])
        .as_str()
        .unwrap_or("")
        .to_string();
    ensure!(
        text.lines().count() == 6 && text.starts_with("source[0].position_m.z,"),
        "the CSV: {text}"
    );
    let svg = downloads_of(c, "exp-svg", "image/svg+xml").await?;
    ensure!(
        svg["blobs"]
            .as_array()
            .and_then(|b| b.last())
            .is_some_and(|b| b[2].as_str().is_some_and(|t| t.contains("<svg"))),
        "the plot: {svg}"
    );
    Ok(format!(
        "offline Experiment panel: source[0] z 1 → −1 m, E at (−2.5, 2.8) {e:.4?}, the law's {p:.4?} (largest difference {:.2} %), equal to the library's sweep; CSV and SVG exported",
        100.0 * worst
    ))
}

/// The page's engine refuses the same scenes as the server: its limits are
/// the server's default ones.
#[test]
fn the_engine_limits_are_the_servers() {
    let server = scaena_server::Limits::default();
    let page = scaena_wasm::LIMITS;
    assert_eq!(
        (page.max_pixels, page.max_subsources, page.max_layer_pixels),
        (
            server.max_pixels,
            server.max_subsources,
            server.max_layer_pixels
        )
    );
}

/// The served page's engine files: the module with its MIME type, and a
/// policy that lets the page compile it.
#[test]
fn the_server_serves_the_engine() {
    let scene = parse_toml(scaena::presets::find("note-a").unwrap().toml).unwrap();
    let server = scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: scene,
    })
    .unwrap();
    let http = reqwest::blocking::Client::new();
    let r = http
        .get(format!("{}scaena.wasm", server.url()))
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/wasm");
    let csp = r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_string();
    assert!(csp.contains("'wasm-unsafe-eval'"), "{csp}");
    let bytes = r.bytes().unwrap();
    assert_eq!(&bytes[..4], b"\0asm");
    for f in ["engine.js", "worker.js"] {
        let r = http.get(format!("{}{f}", server.url())).send().unwrap();
        assert_eq!(r.status(), 200, "{f}");
    }
    server.stop();
}

#[test]
fn lab_engine_in_the_page_served_and_offline() {
    let scene = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    let html = scaena_server::offline_page(&scene).unwrap();
    // the file `scaena export-lab note-b` writes, as an artefact beside the screenshots
    let _ = std::fs::write(screenshot_dir().join("scaena-lab.html"), &html);
    if !enabled() {
        println!(
            "skipping the browser tests: they need {CHROMIUM} and {CHROMEDRIVER}; SCAENA_BROWSER_TESTS=1 makes them mandatory"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("scaena-lab.html");
    std::fs::write(&file, &html).unwrap();
    let server = scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: scene,
    })
    .unwrap();
    let url = server.url();
    let driver = Driver::start();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let t_start = Instant::now();
    let mut server = Some(server);
    let outcome = rt.block_on(async {
        let p1 = tempfile::tempdir().unwrap();
        let c = connect(&driver, p1.path(), false).await;
        let r = tokio::time::timeout(DEADLINE, served(&c, &url)).await;
        if !matches!(r, Ok(Ok(_))) {
            let _ = shot(&c, "wasm-99-served-failure.png").await;
        }
        let _ = tokio::time::timeout(Duration::from_secs(20), c.close()).await;
        let mut figures = match r {
            Ok(Ok(f)) => f,
            Ok(Err(e)) => return Err(e),
            Err(_) => return Err("the served page took too long".into()),
        };
        // No server from here on: the offline file must not need one.
        if let Some(s) = server.take() {
            s.stop();
        }
        let p2 = tempfile::tempdir().unwrap();
        let c = connect(&driver, p2.path(), true).await;
        let r = tokio::time::timeout(DEADLINE, offline(&c, &file)).await;
        if !matches!(r, Ok(Ok(_))) {
            let _ = shot(&c, "wasm-99-offline-failure.png").await;
        }
        let _ = tokio::time::timeout(Duration::from_secs(20), c.close()).await;
        match r {
            Ok(Ok(f)) => figures.extend(f),
            Ok(Err(e)) => return Err(e),
            Err(_) => return Err("the offline file took too long".into()),
        }
        Ok(figures)
    });
    drop(driver);
    if let Some(s) = server.take() {
        s.stop();
    }
    match outcome {
        Ok(figures) => {
            let cores = std::thread::available_parallelism().map_or(0, std::num::NonZero::get);
            let text = format!(
                "{}\n(machine: {cores} cores; test took {:.0} s)\n",
                figures.join("\n"),
                t_start.elapsed().as_secs_f64()
            );
            print!("{text}");
            let _ = std::fs::write(screenshot_dir().join("wasm-drag-rate.txt"), text);
        }
        Err(e) => panic!("{e}"),
    }
}
