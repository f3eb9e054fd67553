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
//! Runs like `browser.rs` (skipped without Chromium unless
//! `SCAENA_BROWSER_TESTS=1`). Screenshots: `target/lab-screenshots/wasm-*.png`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use base64::Engine as _;
use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
use fantoccini::{Client, ClientBuilder};
use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
const DEADLINE: Duration = Duration::from_secs(420);

type R<T> = Result<T, String>;

macro_rules! ensure {
    ($cond:expr, $($msg:tt)+) => {
        let ok: bool = $cond;
        if !ok {
            return Err(format!($($msg)+));
        }
    };
}

fn enabled() -> bool {
    match std::env::var("SCAENA_BROWSER_TESTS").as_deref() {
        Ok("1") => true,
        Ok(_) => false,
        Err(_) => Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists(),
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn screenshot_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let d = target.join("lab-screenshots");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// chromedriver in a process group of its own; dropping it ends the group.
struct Driver {
    child: Child,
    port: u16,
}

impl Driver {
    fn start() -> Driver {
        use std::os::unix::process::CommandExt;
        let port = free_port();
        let child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {CHROMEDRIVER}: {e}"));
        let d = Driver { child, port };
        let t0 = Instant::now();
        let http = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs(2))
            .build()
            .unwrap();
        loop {
            let ok = http
                .get(format!("http://127.0.0.1:{port}/status"))
                .send()
                .ok()
                .and_then(|r| r.json::<Value>().ok())
                .is_some_and(|v| v["value"]["ready"] == json!(true));
            if ok {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "chromedriver did not become ready"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        d
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let pid = self.child.id();
        let _ = Command::new("kill")
            .args(["-TERM", &pid.to_string()])
            .status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) && matches!(self.child.try_wait(), Ok(None)) {
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{pid}")])
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A browser session; `offline` sends every request to a dead proxy (port
/// 9 of loopback, where nothing listens), so the page cannot reach any
/// network even if it tried.
async fn connect(driver: &Driver, profile: &Path, offline: bool) -> Client {
    let mut args = vec![
        "--headless=new".to_string(),
        "--no-sandbox".into(),
        "--disable-gpu".into(),
        "--disable-background-networking".into(),
        "--disable-component-update".into(),
        "--disable-sync".into(),
        "--no-first-run".into(),
        "--disable-dev-shm-usage".into(),
        "--window-size=1440,1000".into(),
        "--force-device-scale-factor=1".into(),
        format!("--user-data-dir={}", profile.display()),
    ];
    if offline {
        args.push("--proxy-server=http://127.0.0.1:9".into());
        args.push("--proxy-bypass-list=<-loopback>".into());
        args.push("--allow-file-access-from-files".into());
    }
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({ "binary": CHROMIUM, "args": args }),
    );
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{}", driver.port))
        .await
        .expect("cannot open a chromedriver session")
}

async fn js(c: &Client, script: &str) -> R<Value> {
    c.execute(script, vec![])
        .await
        .map_err(|e| format!("script failed: {e}\n{script}"))
}

/// Run an async function body in the page (`return` its value).
async fn js_async(c: &Client, body: &str) -> R<Value> {
    let script = format!(
        "const done = arguments[0]; (async () => {{ {body} }})().then(done, (e) => done({{ error: String(e && e.message || e) }}));"
    );
    let v = c
        .execute_async(&script, vec![])
        .await
        .map_err(|e| format!("script failed: {e}\n{body}"))?;
    if let Some(e) = v.get("error") {
        return Err(format!("in the page: {e}"));
    }
    Ok(v)
}

async fn idle(c: &Client) -> R<()> {
    let v = c
        .execute_async(
            "const done = arguments[0]; window.scaenaLab.whenIdle().then(done);",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    ensure!(v == json!(true), "the page did not finish rendering");
    Ok(())
}

async fn wait_ready(c: &Client) -> R<()> {
    let t0 = Instant::now();
    loop {
        if js(c, "return !!(window.scaenaLab && window.scaenaLab.ready)").await? == json!(true) {
            return Ok(());
        }
        if t0.elapsed() > Duration::from_secs(40) {
            let st = js(c, "const s = document.getElementById('status'); return [s && s.textContent, window.scaenaLab && window.scaenaLab.jsErrors]").await?;
            return Err(format!("the Lab page did not become ready: {st}"));
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn shot(c: &Client, name: &str) -> R<()> {
    let png = c.screenshot().await.map_err(|e| e.to_string())?;
    let p = screenshot_dir().join(name);
    std::fs::write(&p, png).map_err(|e| e.to_string())?;
    println!("screenshot: {}", p.display());
    Ok(())
}

async fn view_point(c: &Client, view: &str, h: f64, v: f64) -> R<(f64, f64)> {
    let p = js(
        c,
        &format!("return window.scaenaLab.views.{view}.clientOf([{h}, {v}])"),
    )
    .await?;
    Ok((p[0].as_f64().ok_or("x")?, p[1].as_f64().ok_or("y")?))
}

/// Press at `from`, move in `steps` moves of `step_ms` to `to` and back
/// (`sweeps` times), release: a pointer drag at 1000 / `step_ms` moves a second.
async fn drag(
    c: &Client,
    from: (f64, f64),
    to: (f64, f64),
    steps: usize,
    step_ms: u64,
    sweeps: usize,
) -> R<()> {
    let mut m = MouseActions::new("mouse".into())
        .then(PointerAction::MoveTo {
            duration: None,
            x: from.0.round(),
            y: from.1.round(),
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        });
    for sweep in 0..sweeps {
        let (a, b) = if sweep % 2 == 0 {
            (from, to)
        } else {
            (to, from)
        };
        for i in 1..=steps {
            let t = i as f64 / steps as f64;
            m = m.then(PointerAction::MoveTo {
                duration: Some(Duration::from_millis(step_ms)),
                x: (a.0 + (b.0 - a.0) * t).round(),
                y: (a.1 + (b.1 - a.1) * t).round(),
            });
        }
    }
    m = m.then(PointerAction::Up {
        button: MOUSE_BUTTON_LEFT,
    });
    c.perform_actions(m).await.map_err(|e| e.to_string())?;
    c.release_actions().await.map_err(|e| e.to_string())?;
    Ok(())
}

async fn shadow_xs(c: &Client, light: &str) -> R<Vec<f64>> {
    let v = js(
        c,
        &format!(
            "return window.scaenaLab.lastResults.surfaces[0].sources.find(s => window.scaenaLab.lastResults.sources[s.source_index].label === '{light}').shadow_regions.map(r => r.centroid_xyz_m[0])"
        ),
    )
    .await?;
    Ok(v.as_array()
        .ok_or("no regions")?
        .iter()
        .filter_map(Value::as_f64)
        .collect())
}

fn link(base: &str, f: &SceneFile) -> String {
    let json = serde_json::to_string(f).unwrap();
    format!(
        "{base}#scene={}",
        base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(json)
    )
}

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

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// A random stage: people, maybe a sphere, one to four lights of random
/// kind, colour and size, on the note's wall (sometimes with a floor).
fn random_scene(seed: u64) -> SceneFile {
    let mut r = Lcg(seed);
    let mut t = String::from(
        "schema = 1\nname = \"random\"\n[[surface]]\nlabel = \"wall\"\ncentre_m = [0.0, 1.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [6.0, 3.0]\nresolution = [96, 48]\n",
    );
    if r.next() < 0.3 {
        t += "[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 2.5]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [6.0, 5.0]\nresolution = [48, 40]\n";
    }
    for _ in 0..(1 + (r.next() * 2.0) as usize) {
        t += &format!(
            "[[occluder]]\nkind = \"person\"\nposition_m = [{:.3}, 0.0, {:.3}]\n",
            r.range(-1.5, 1.5),
            r.range(1.5, 3.5)
        );
    }
    if r.next() < 0.5 {
        t += &format!(
            "[[occluder]]\nkind = \"sphere\"\ncentre_m = [{:.3}, {:.3}, {:.3}]\nradius_m = {:.3}\n",
            r.range(-2.0, 2.0),
            r.range(0.5, 2.5),
            r.range(3.0, 4.5),
            r.range(0.1, 0.4)
        );
    }
    let colours = ["warm-white", "red", "green", "blue", "white"];
    for k in 0..(1 + (r.next() * 4.0) as usize) {
        let soft = r.next() < 0.6;
        t += &format!(
            "[[source]]\nlabel = \"s{k}\"\ntype = \"{}\"\nposition_m = [{:.3}, {:.3}, {:.3}]\nintensity = {:.3}\ncolour = \"{}\"\n",
            if soft { "soft" } else { "point" },
            r.range(-3.0, 3.0),
            r.range(1.0, 4.0),
            r.range(-1.0, 1.0),
            r.range(1.0, 10.0),
            colours[(r.next() * colours.len() as f64) as usize % colours.len()]
        );
        if soft {
            t += &format!(
                "diameter_m = {:.3}\nsubsources = {}\n",
                r.range(0.1, 0.8),
                [4, 8, 16, 32][(r.next() * 4.0) as usize % 4]
            );
        }
    }
    parse_toml(&t).unwrap_or_else(|e| panic!("{e}\n{t}"))
}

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
        let f = random_scene(seed);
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
        let t0 = js(c, "return performance.now()")
            .await?
            .as_f64()
            .unwrap_or(0.0);
        let i0 = js(c, "return window.scaena.stats.imageTimings.length").await?;
        drag(c, from, to, 45, 16, 4).await?;
        let t1 = js(c, "return performance.now()")
            .await?
            .as_f64()
            .unwrap_or(0.0);
        idle(c).await?;
        let s = js(
            c,
            &format!(
                "const st = window.scaena.stats; const T = st.imageTimes, I = st.imageTimings.slice({i0});
                 const n = T.filter(t => t > {t0} && t <= {t1}).length;
                 const med = (a) => {{ const b = a.filter(Number.isFinite).sort((x, y) => x - y); return b.length ? b[Math.floor(b.length / 2)] : NaN; }};
                 const vs = I.map(x => x[4]);
                 return {{ n, lat: med(I.map(x => x[0])), p90: (() => {{ const b = I.map(x => x[0]).filter(Number.isFinite).sort((x, y) => x - y); return b[Math.floor(b.length * 0.9)]; }})(),
                   render: med(I.map(x => x[1])), join: med(I.map(x => x[2])), draw: med(I.map(x => x[3])),
                   ordered: vs.every((v, k) => k === 0 || v > vs[k - 1]), fin: st.finalAnalysisMs,
                   requests: st.requests }};"
            ),
        )
        .await?;
        let n = s["n"].as_f64().unwrap_or(0.0);
        let rate = n / ((t1 - t0) / 1000.0);
        ensure!(
            s["ordered"] == json!(true),
            "a stale state was drawn after a newer one"
        );
        let line = format!(
            "{label}: {rate:.1} images/s drawn during a 60 Hz drag ({n} in {:.2} s); pointer move to image on screen: median {:.0} ms, 90 % {:.0} ms; engine render median {:.1} ms + join {:.1} ms, drawing {:.1} ms; final analysis shown {:.0} ms after the last change",
            (t1 - t0) / 1000.0,
            s["lat"].as_f64().unwrap_or(f64::NAN),
            s["p90"].as_f64().unwrap_or(f64::NAN),
            s["render"].as_f64().unwrap_or(f64::NAN),
            s["join"].as_f64().unwrap_or(f64::NAN),
            s["draw"].as_f64().unwrap_or(f64::NAN),
            s["fin"].as_f64().unwrap_or(f64::NAN),
        );
        println!("sweep {attempt}: {line}");
        if best.as_ref().is_none_or(|(r, _)| rate > *r) {
            best = Some((rate, line));
        }
    }
    Ok(best.map(|(_, l)| l).unwrap_or_default())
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
