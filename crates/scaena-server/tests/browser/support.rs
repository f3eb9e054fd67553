//! What every browser test of the Lab shares: chromedriver and headless
//! Chromium started and stopped, a session (served or offline), scripts in
//! the page, waiting for it, screenshots, pointer drags, links.
//!
//! `main.rs` declares it first, so that its `ensure!` reaches every
//! module (not every module uses every item).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use base64::Engine as _;
use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
use fantoccini::{Client, ClientBuilder};
use scaena::scene::SceneFile;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard};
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

/// Held by the running [`Driver`]: one browser at a time in this binary.
static ONE_BROWSER: Mutex<()> = Mutex::new(());

/// chromedriver in a process group of its own; dropping it ends the group
/// and lets the next browser test start.
pub struct Driver {
    child: Child,
    pub port: u16,
    _turn: MutexGuard<'static, ()>,
}

impl Driver {
    pub fn start() -> Driver {
        use std::os::unix::process::CommandExt;
        // A test that failed with the lock held poisoned it; the next may
        // still run (its own browser is a new one).
        let turn = ONE_BROWSER
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let port = free_port();
        let child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {CHROMEDRIVER}: {e}"));
        let d = Driver {
            child,
            port,
            _turn: turn,
        };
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

/// The test's mouse (one pointer for every action chain).
pub fn mouse() -> MouseActions {
    MouseActions::new("mouse".into())
}

/// `m`, then a move to `p` taking `ms`.
pub fn to(m: MouseActions, p: (f64, f64), ms: u64) -> MouseActions {
    m.then(PointerAction::MoveTo {
        duration: Some(Duration::from_millis(ms)),
        x: p.0.round(),
        y: p.1.round(),
    })
}

/// Press at `from` and move in `steps` moves of `step_ms` to `dest` and
/// back (`sweeps` times), keeping the button down.
pub async fn press_and_sweep(
    c: &Client,
    from: (f64, f64),
    dest: (f64, f64),
    steps: usize,
    step_ms: u64,
    sweeps: usize,
) -> R<()> {
    let mut m = to(mouse(), from, 0).then(PointerAction::Down {
        button: MOUSE_BUTTON_LEFT,
    });
    for sweep in 0..sweeps {
        let (a, b) = if sweep % 2 == 0 {
            (from, dest)
        } else {
            (dest, from)
        };
        for i in 1..=steps {
            let t = i as f64 / steps as f64;
            m = to(m, (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t), step_ms);
        }
    }
    c.perform_actions(m).await.map_err(|e| e.to_string())
}

/// Press at `from` and move in `steps` steps of 16 ms to `dest`, keeping the button down.
pub async fn press_and_move(c: &Client, from: (f64, f64), dest: (f64, f64), steps: usize) -> R<()> {
    press_and_sweep(c, from, dest, steps, 16, 1).await
}

/// Let the button go.
pub async fn release(c: &Client) -> R<()> {
    c.perform_actions(mouse().then(PointerAction::Up {
        button: MOUSE_BUTTON_LEFT,
    }))
    .await
    .map_err(|e| e.to_string())?;
    c.release_actions().await.map_err(|e| e.to_string())
}

/// Press at `from`, move in `steps` moves of `step_ms` to `dest` and back
/// (`sweeps` times), release: a pointer drag at 1000 / `step_ms` moves a second.
pub async fn drag(
    c: &Client,
    from: (f64, f64),
    dest: (f64, f64),
    steps: usize,
    step_ms: u64,
    sweeps: usize,
) -> R<()> {
    press_and_sweep(c, from, dest, steps, step_ms, sweeps).await?;
    release(c).await
}

/// Press and release at `p`.
pub async fn click_at(c: &Client, p: (f64, f64)) -> R<()> {
    let m = to(mouse(), p, 0)
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(m).await.map_err(|e| e.to_string())?;
    c.release_actions().await.map_err(|e| e.to_string())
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

/// What one measured drag showed (`window.scaena.stats`; ms unless said).
#[derive(Debug, Clone, Default)]
pub struct DragFigures {
    /// Wall images drawn while the pointer moved (from the page's first
    /// pointer move of the drag to its last), and in how many seconds.
    pub drawn: f64,
    pub secs: f64,
    /// Images drawn in all (the drag and what it left to draw after).
    pub images: u64,
    /// Pointer move → its image drawn: median, 90 %, 99 %.
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    /// Medians per image: the module's render (the layers that changed,
    /// composite, tonemap), copying its answer out, the view (false colour,
    /// contours; in the worker), the message to the worker and back, the
    /// whole round trip, the wait for the animation frame, the drawing.
    pub render: f64,
    pub copy: f64,
    pub view: f64,
    pub to_worker: f64,
    pub back: f64,
    pub trip: f64,
    pub wait: f64,
    pub draw: f64,
    /// Views computed in the worker (of `images`).
    pub in_worker: u64,
    /// Images rendered by worker 0 and by worker 1.
    pub by_worker: [u64; 2],
    /// Median layers the module rendered per image (the others kept).
    pub layers: f64,
    /// The drawn versions only increase (no stale state drawn after a newer one).
    pub ordered: bool,
    /// From the pointer's release to the final state's analysis on screen,
    /// and from the last change to it.
    pub after_release: f64,
    pub final_analysis: f64,
    pub requests: u64,
    /// Pointer moves the page received during the drag (its own
    /// `pointermove` listener), and what the DevTools driver sent, if it drove it.
    pub moves: u64,
    /// The moves those pointer events stood for (with the ones Chromium
    /// coalesced into them: it hands the page one `pointermove` a frame).
    pub coalesced: u64,
    /// The moves as they arrived (`pointerrawupdate`, not held back to a frame).
    pub raw: u64,
    pub sent: Option<Sent>,
    /// The page's animation frames while the pointer moved, and the images
    /// they showed: an image drawn on the canvas is on screen with the next
    /// frame; one drawn over by a newer image before a frame never is.
    pub frames: f64,
    pub shown: f64,
    /// Pointer move → the start of the frame that showed its image: median, 90 %.
    pub shown_p50: f64,
    pub shown_p90: f64,
    /// Images of the drag drawn over before any frame showed them.
    pub never_shown: u64,
}

impl DragFigures {
    /// Images drawn a second while the pointer moved.
    pub fn rate(&self) -> f64 {
        self.drawn / self.secs
    }

    /// Pointer moves the page received a second during the drag.
    pub fn move_rate(&self) -> f64 {
        self.moves as f64 / self.secs
    }

    /// The page's frames a second while the pointer moved.
    pub fn frame_rate(&self) -> f64 {
        self.frames / self.secs
    }

    /// Images shown on screen (on a frame) a second while the pointer moved.
    pub fn shown_rate(&self) -> f64 {
        self.shown / self.secs
    }
}

/// What a drag driven through the DevTools protocol sent ([`cdp_drag`]).
#[derive(Debug, Clone, Default)]
pub struct Sent {
    /// Pointer moves sent, and the deadlines skipped because the sender
    /// itself was late (it never waits for an answer before the next move).
    pub moves: u64,
    pub skipped: u64,
    /// From the first move to the last (s).
    pub secs: f64,
    /// From sending an `Input.dispatchMouseEvent` to Chromium's answer
    /// (the renderer has handled the event): median and slowest (ms).
    pub ack_p50: f64,
    pub ack_max: f64,
}

/// The DevTools WebSocket of the session's page: Chromium's debugging
/// address from the capabilities chromedriver returned
/// (`goog:chromeOptions.debuggerAddress`), its first page target.
pub async fn page_socket(c: &Client) -> R<String> {
    let caps = c.capabilities().ok_or("no capabilities")?;
    let addr = caps
        .get("goog:chromeOptions")
        .and_then(|o| o.get("debuggerAddress"))
        .and_then(Value::as_str)
        .ok_or("chromedriver gave no debuggerAddress")?
        .to_string();
    let list: Value = reqwest::Client::new()
        .get(format!("http://{addr}/json/list"))
        .send()
        .await
        .map_err(|e| e.to_string())?
        .json()
        .await
        .map_err(|e| e.to_string())?;
    list.as_array()
        .and_then(|l| l.iter().find(|t| t["type"] == json!("page")))
        .and_then(|t| t["webSocketDebuggerUrl"].as_str())
        .map(str::to_string)
        .ok_or_else(|| format!("no page target at {addr}: {list}"))
}

/// A page's DevTools socket: the input events sent (when) and how long
/// each took to be answered (ms).
struct Devtools {
    ws: tungstenite::WebSocket<std::net::TcpStream>,
    sent_at: Vec<Instant>,
    acks: Vec<f64>,
}

impl Devtools {
    /// Send one mouse event (not waiting for its answer).
    fn send(&mut self, kind: &str, p: (f64, f64), buttons: u8) -> R<()> {
        let msg = json!({ "id": self.sent_at.len(), "method": "Input.dispatchMouseEvent", "params": {
            "type": kind, "x": p.0, "y": p.1, "button": "left", "buttons": buttons, "clickCount": 1, "pointerType": "mouse" } });
        self.sent_at.push(Instant::now());
        self.ws
            .send(tungstenite::Message::text(msg.to_string()))
            .map_err(|e| format!("{kind}: {e}"))
    }

    /// Read the answers that come until `until`.
    fn drain(&mut self, until: Instant) -> R<()> {
        loop {
            match self.ws.read() {
                Ok(tungstenite::Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).map_err(|e| e.to_string())?;
                    if let Some(e) = v.get("error") {
                        return Err(format!("Input.dispatchMouseEvent: {e}"));
                    }
                    if let Some(t0) = v["id"].as_u64().and_then(|i| self.sent_at.get(i as usize)) {
                        self.acks.push(t0.elapsed().as_secs_f64() * 1e3);
                    }
                }
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Err(e.to_string()),
            }
            if Instant::now() >= until {
                return Ok(());
            }
        }
    }
}

/// A real mouse drag at `hz` moves a second: input events sent straight to
/// Chromium through the DevTools protocol (`Input.dispatchMouseEvent` on
/// the page's own WebSocket — what a mouse produces: trusted pointer
/// events, hit tests, pointer capture): press at `from`, `steps` moves to
/// `dest` and back (`sweeps` times), release. Move k is sent at its own
/// deadline, first move + k / hz on a steady clock, without waiting for
/// the answer to the one before (a hand does not wait for the page either);
/// a deadline that passed while the sender itself was late is skipped, so
/// the drag keeps to the wall clock instead of stretching. (Through
/// chromedriver, `POST /session/{id}/goog/cdp/execute` answers only once
/// the renderer has handled the event: ≈ 45 ms a move here, ≈ 20 moves a
/// second, too slow for a 60 Hz drag.)
pub async fn cdp_drag(
    c: &Client,
    from: (f64, f64),
    dest: (f64, f64),
    steps: usize,
    hz: f64,
    sweeps: usize,
) -> R<Sent> {
    let url = page_socket(c).await?;
    tokio::task::spawn_blocking(move || {
        let host = url
            .strip_prefix("ws://")
            .and_then(|r| r.split('/').next())
            .ok_or("not a ws:// address")?
            .to_string();
        let tcp = std::net::TcpStream::connect(&host).map_err(|e| e.to_string())?;
        tcp.set_nodelay(true).map_err(|e| e.to_string())?;
        let (mut ws, _) = tungstenite::client(url.as_str(), tcp).map_err(|e| e.to_string())?;
        ws.get_mut()
            .set_read_timeout(Some(Duration::from_millis(1)))
            .map_err(|e| e.to_string())?;
        let mut ws = Devtools {
            ws,
            sent_at: Vec::new(),
            acks: Vec::new(),
        };
        let soon = |ms| Instant::now() + Duration::from_millis(ms);
        ws.send("mouseMoved", from, 0)?;
        ws.send("mousePressed", from, 1)?;
        ws.drain(soon(50))?;
        let n = steps * sweeps;
        let at = |k: usize| {
            let (sweep, i) = ((k - 1) / steps, (k - 1) % steps + 1);
            let (a, b) = if sweep % 2 == 0 {
                (from, dest)
            } else {
                (dest, from)
            };
            let t = i as f64 / steps as f64;
            (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
        };
        let period = Duration::from_secs_f64(1.0 / hz);
        let start = Instant::now();
        let (mut k, mut moves, mut skipped) = (1, 0, 0);
        while k <= n {
            let due = start + period * (k - 1) as u32;
            let now = Instant::now();
            if due > now {
                // sleep most of the wait, read answers meanwhile, then wait the last bit exactly
                if due - now > Duration::from_millis(3) {
                    ws.drain(due - Duration::from_millis(2))?;
                }
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            ws.send("mouseMoved", at(k), 1)?;
            moves += 1;
            // the next move is the one due now (those whose time passed are
            // skipped), never past the last one, which is always sent
            let due_now = (start.elapsed().as_secs_f64() * hz).floor() as usize + 1;
            let next = due_now.min(n).max(k + 1);
            skipped += next - k - 1;
            k = next;
        }
        let secs = start.elapsed().as_secs_f64();
        ws.send("mouseReleased", at(n), 0)?;
        // every answer, so that the release has been handled when this returns
        let end = soon(20_000);
        while ws.acks.len() < ws.sent_at.len() && Instant::now() < end {
            ws.drain(soon(5))?;
        }
        ensure!(
            ws.acks.len() >= ws.sent_at.len(),
            "Chromium answered {} of {} input events",
            ws.acks.len(),
            ws.sent_at.len()
        );
        let _ = ws.ws.close(None);
        let mut acks = ws.acks;
        acks.sort_by(f64::total_cmp);
        Ok(Sent {
            moves,
            skipped: skipped as u64,
            secs,
            ack_p50: acks.get(acks.len() / 2).copied().unwrap_or(f64::NAN),
            ack_max: acks.last().copied().unwrap_or(f64::NAN),
        })
    })
    .await
    .map_err(|e| e.to_string())?
}

/// How a measured drag is driven.
#[derive(Debug, Clone, Copy)]
pub enum Input {
    /// chromedriver's WebDriver actions (`step_ms` a move; chromedriver
    /// delivers them at its own pace).
    Actions { step_ms: u64 },
    /// DevTools input events at `hz` moves a second, on a steady clock.
    Cdp { hz: f64 },
}

/// Drag (as [`drag`]) and read what the page's stats show of it, once the
/// page is idle again.
pub async fn measure_drag(
    c: &Client,
    from: (f64, f64),
    to: (f64, f64),
    steps: usize,
    step_ms: u64,
    sweeps: usize,
) -> R<DragFigures> {
    measure_drag_with(c, from, to, steps, sweeps, Input::Actions { step_ms }).await
}

/// [`measure_drag`], driven by `input`.
pub async fn measure_drag_with(
    c: &Client,
    from: (f64, f64),
    to: (f64, f64),
    steps: usize,
    sweeps: usize,
    input: Input,
) -> R<DragFigures> {
    let now = "return performance.now()";
    let t0 = js(c, now).await?.as_f64().unwrap_or(0.0);
    let i0 = js(c, "return window.scaena.stats.imageTimings.length").await?;
    let m0 = js(c, "return window.scaena.stats.pointerMoves")
        .await?
        .as_u64()
        .unwrap_or(0);
    let k0 = js(c, "return window.scaena.stats.pointerMovesCoalesced")
        .await?
        .as_u64()
        .unwrap_or(0);
    let r0 = js(c, "return window.scaena.stats.pointerRawUpdates || 0")
        .await?
        .as_u64()
        .unwrap_or(0);
    let sent = match input {
        Input::Actions { step_ms } => {
            drag(c, from, to, steps, step_ms, sweeps).await?;
            None
        }
        Input::Cdp { hz } => Some(cdp_drag(c, from, to, steps, hz, sweeps).await?),
    };
    let t1 = js(c, now).await?.as_f64().unwrap_or(0.0);
    idle(c).await?;
    let s = js(
        c,
        &format!(
            "const st = window.scaena.stats; const T = st.imageTimes, I = st.imageTimings.filter((x, k) => x.length > 16 ? x[16] > {t0} : k >= {i0});
             const q = (a, p) => {{ const b = a.filter(Number.isFinite).sort((x, y) => x - y); return b.length ? b[Math.min(b.length - 1, Math.floor(b.length * p))] : null; }};
             const col = (k) => I.map(x => x[k]);
             const vs = col(4);
             // the drag as the page saw it: from its first pointer move to its last (or the test's own clock without moves)
             const M = st.pointerMoveTimes.filter(t => t > {t0} && t <= {t1});
             const a = M.length > 1 ? M[0] : {t0}, b = M.length > 1 ? M[M.length - 1] : {t1};
             const F = (st.frameTimes || []).filter(t => t > a && t <= b).length, S = (st.shownTimes || []).filter(t => t > a && t <= b).length;
             return {{ frames: F, shown: S, shownP50: q(col(14), 0.5), shownP90: q(col(14), 0.9), neverShown: I.filter(x => x[13] === false).length,
               drawn: T.filter(t => t > a && t <= b).length, images: I.length, moves: st.pointerMoves - {m0}, movesIn: M.length, dragMs: b - a,
               coalesced: st.pointerMovesCoalesced - {k0}, raw: (st.pointerRawUpdates || 0) - {r0},
               p50: q(col(0), 0.5), p90: q(col(0), 0.9), p99: q(col(0), 0.99),
               render: q(col(1), 0.5), copy: q(col(2), 0.5), draw: q(col(3), 0.5), view: q(col(5), 0.5),
               inWorker: I.filter(x => x[6]).length, trip: q(col(7), 0.5), wait: q(col(8), 0.5),
               byWorker: [0, 1].map(w => I.filter(x => x[9] === w).length), toWorker: q(col(10), 0.5), back: q(col(11), 0.5),
               layers: q(col(12), 0.5), ordered: vs.every((v, k) => k === 0 || v > vs[k - 1]),
               after: st.analysisAfterDragMs, fin: st.finalAnalysisMs, requests: st.requests }};"
        ),
    )
    .await?;
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let u = |v: &Value| v.as_u64().unwrap_or(0);
    Ok(DragFigures {
        drawn: f("drawn"),
        secs: f("dragMs") / 1000.0,
        moves: u(&s["moves"]),
        coalesced: u(&s["coalesced"]),
        raw: u(&s["raw"]),
        sent,
        frames: f("frames"),
        shown: f("shown"),
        shown_p50: f("shownP50"),
        shown_p90: f("shownP90"),
        never_shown: u(&s["neverShown"]),
        images: u(&s["images"]),
        p50: f("p50"),
        p90: f("p90"),
        p99: f("p99"),
        render: f("render"),
        copy: f("copy"),
        view: f("view"),
        to_worker: f("toWorker"),
        back: f("back"),
        trip: f("trip"),
        wait: f("wait"),
        draw: f("draw"),
        in_worker: u(&s["inWorker"]),
        by_worker: [u(&s["byWorker"][0]), u(&s["byWorker"][1])],
        layers: f("layers"),
        ordered: s["ordered"] == json!(true),
        after_release: f("after"),
        final_analysis: f("fin"),
        requests: u(&s["requests"]),
    })
}

/// The body of a browser test on the served Lab: the page's client and URL.
pub type Body =
    for<'a> fn(&'a Client, &'a str) -> std::pin::Pin<Box<dyn Future<Output = R<()>> + 'a>>;

/// One browser test on the served Lab: serves `scene`, opens Chromium at
/// `size` (pixels), runs `body` within `deadline`, saves the screenshot
/// `failure_shot` if it fails or times out, closes everything, and panics
/// with the failure's message.
pub fn run_served(
    scene: SceneFile,
    size: (u32, u32),
    deadline: Duration,
    failure_shot: &str,
    body: Body,
) {
    let server = scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: scene,
    })
    .unwrap();
    let url = server.url();
    let driver = Driver::start();
    let profile = tempfile::tempdir().unwrap();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let outcome = rt.block_on(async {
        let c = connect_sized(&driver, profile.path(), false, size).await;
        let r = tokio::time::timeout(deadline, body(&c, &url)).await;
        if r.is_err() || matches!(r, Ok(Err(_))) {
            let _ = shot(&c, failure_shot).await;
        }
        let _ = tokio::time::timeout(Duration::from_secs(20), c.close()).await;
        r
    });
    drop(driver);
    server.stop();
    match outcome {
        Ok(Ok(())) => {}
        Ok(Err(e)) => panic!("{e}"),
        Err(_) => panic!("the browser test took longer than {deadline:?}"),
    }
}
