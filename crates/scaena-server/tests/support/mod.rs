//! What every browser test of the Lab shares: chromedriver and headless
//! Chromium started and stopped, a session (served or offline), scripts in
//! the page, waiting for it, screenshots, pointer drags, links.
//!
//! Each test file includes it with `mod support;` (not every file uses
//! every item).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use base64::Engine as _;
use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
use fantoccini::{Client, ClientBuilder};
use scaena::scene::SceneFile;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub const CHROMIUM: &str = "/usr/bin/chromium";
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
pub type R<T> = Result<T, String>;

macro_rules! ensure {
    ($cond:expr, $($msg:tt)+) => {
        let ok: bool = $cond;
        if !ok {
            return Err(format!($($msg)+));
        }
    };
}

pub fn enabled() -> bool {
    match std::env::var("SCAENA_BROWSER_TESTS").as_deref() {
        Ok("1") => true,
        Ok(_) => false,
        Err(_) => Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists(),
    }
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

pub fn screenshot_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    let d = target.join("lab-screenshots");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// chromedriver in a process group of its own; dropping it ends the group.
pub struct Driver {
    child: Child,
    pub port: u16,
}

impl Driver {
    pub fn start() -> Driver {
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
pub async fn connect(driver: &Driver, profile: &Path, offline: bool) -> Client {
    connect_sized(driver, profile, offline, (1440, 1000)).await
}

/// A browser session with a window of `size` CSS pixels.
pub async fn connect_sized(
    driver: &Driver,
    profile: &Path,
    offline: bool,
    size: (u32, u32),
) -> Client {
    let mut args = vec![
        "--headless=new".to_string(),
        "--no-sandbox".into(),
        "--disable-gpu".into(),
        "--disable-background-networking".into(),
        "--disable-component-update".into(),
        "--disable-sync".into(),
        "--no-first-run".into(),
        "--disable-dev-shm-usage".into(),
        format!("--window-size={},{}", size.0, size.1),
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

pub async fn js(c: &Client, script: &str) -> R<Value> {
    c.execute(script, vec![])
        .await
        .map_err(|e| format!("script failed: {e}\n{script}"))
}

/// Run an async function body in the page (`return` its value).
pub async fn js_async(c: &Client, body: &str) -> R<Value> {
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

pub async fn idle(c: &Client) -> R<()> {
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

pub async fn wait_ready(c: &Client) -> R<()> {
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

pub async fn shot(c: &Client, name: &str) -> R<()> {
    let png = c.screenshot().await.map_err(|e| e.to_string())?;
    let p = screenshot_dir().join(name);
    std::fs::write(&p, png).map_err(|e| e.to_string())?;
    println!("screenshot: {}", p.display());
    Ok(())
}

pub async fn view_point(c: &Client, view: &str, h: f64, v: f64) -> R<(f64, f64)> {
    let p = js(
        c,
        &format!("return window.scaenaLab.views.{view}.clientOf([{h}, {v}])"),
    )
    .await?;
    Ok((p[0].as_f64().ok_or("x")?, p[1].as_f64().ok_or("y")?))
}

/// Press at `from`, move in `steps` moves of `step_ms` to `to` and back
/// (`sweeps` times), release: a pointer drag at 1000 / `step_ms` moves a second.
pub async fn drag(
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

pub async fn shadow_xs(c: &Client, light: &str) -> R<Vec<f64>> {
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

pub fn link(base: &str, f: &SceneFile) -> String {
    let json = serde_json::to_string(f).unwrap();
    format!(
        "{base}#scene={}",
        base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(json)
    )
}

/// `window.scaenaLab` expression → JSON.
pub async fn lab(c: &Client, expr: &str) -> R<Value> {
    js(c, &format!("const lab = window.scaenaLab; return {expr}")).await
}

/// `window.scaenaLab` expression → a number.
pub async fn num(c: &Client, expr: &str) -> R<f64> {
    let v = lab(c, expr).await?;
    v.as_f64()
        .ok_or_else(|| format!("{expr} is not a number: {v}"))
}
