//! The Lab's speed in a real browser: a benchmark that prints figures, not
//! a timed test (the machine is shared; nothing here fails on a number).
//!
//! Headless Chromium opens the offline file (`offline_page`, what `scaena
//! export-lab` writes) from `file://`, and the served page, and drags
//! note-b's key light across the plan with real mouse input at 60 moves a
//! second — `Input.dispatchMouseEvent` sent straight to Chromium's DevTools
//! socket on a steady clock ([`support::cdp_drag`]; chromedriver's actions
//! delivered only ≈ 32 moves a second) — at 400 × 200 and at 800 × 400 with
//! 16 sub-sources. For each it prints the pointer moves the page received
//! a second, the images drawn per second, the latency from a pointer move to
//! its image (median, 90 %, 99 %), where an image's time goes (the two
//! workers' renders, the join, the false-colour view in the worker, the
//! round trip to the engine, the wait for the frame, the drawing on the
//! main thread), and how long after the pointer's release the final
//! state's analysis is shown — in the colour view and in the false-colour
//! view; and at 400 × 200 in colour the same drag at 120 moves a second,
//! for the page's headroom above what a 60 Hz drag can show. Also written
//! to `target/lab-screenshots/lab-bench.txt` with the
//! machine's load, for docs/PERFORMANCE.md.
//!
//! Runs like the other browser tests (skipped without Chromium unless
//! `SCAENA_BROWSER_TESTS=1`):
//! `cargo test -p scaena-server --test browser_bench -- --nocapture`
//! (`SCAENA_BENCH_ONLY=text`: only the drags whose label contains it;
//! `SCAENA_BENCH_AB=n`: n rounds of drags with the images drawn in the
//! next animation frame, as they arrive — the page's way — and paced).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::*;
use fantoccini::Client;
use scaena::scene::parse_toml;
use serde_json::json;
use std::time::{Duration, Instant};

const DEADLINE: Duration = Duration::from_secs(600);

/// The key dragged across the plan (x −1.5 → 1.5 m) by real mouse input
/// at `hz`, `moves` a sweep: 2 sweeps first, so that the engine (V8
/// optimises the module as it runs) and the page warm up, then 4
/// measured; refused if a stale state was drawn after a newer one.
async fn warm_then_measure(c: &Client, hz: f64, moves: usize, label: &str) -> R<DragFigures> {
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let to = view_point(c, "plan", 1.5, 0.5).await?;
    let input = Input::Cdp { hz };
    measure_drag_with(c, from, to, moves, 2, input).await?;
    idle(c).await?;
    let s = measure_drag_with(c, from, to, moves, 4, input).await?;
    ensure!(
        s.ordered,
        "{label}: a stale state was drawn after a newer one"
    );
    Ok(s)
}

/// One measured drag: 4 sweeps of 45 moves across the plan at 60 moves a
/// second, sent as real mouse input through the DevTools protocol
/// ([`cdp_drag`]: chromedriver's WebDriver actions deliver only about 32
/// moves a second here, which bounded the earlier figures).
async fn bench_drag(c: &Client, label: &str) -> R<String> {
    let s = warm_then_measure(c, 60.0, 45, label).await?;
    let sent = s.sent.clone().unwrap_or_default();
    Ok(format!(
        "{label}: {:.1} images/s drawn ({} in {:.2} s of 60 Hz drag), {:.1} a second shown on screen ({} frames of the page showed a new image, of {:.0} frames, {:.1} frames a second; {} images drawn over before a frame); \
         pointer move → start of the frame showing its image: median {:.0} ms, 90 % {:.0} ms; the page received {} pointer moves, {:.1} a second, standing for {} with the ones coalesced into them, {} as they arrived (pointerrawupdate); \
         ({} sent through DevTools, {} deadlines skipped, Chromium's answer to a move median {:.1} ms, slowest {:.1} ms); \
         pointer move → image drawn: median {:.0} ms, 90 % {:.0} ms, 99 % {:.0} ms; \
         per image (medians): module render {:.1} ms ({} layer(s) rendered, the others kept), answer copied out {:.1} ms, view {:.1} ms ({} of {} views computed in the worker), \
         message to the worker {:.1} ms and back {:.1} ms, engine round trip {:.1} ms, wait for the frame {:.1} ms, drawing on the main thread {:.1} ms; \
         images by worker 0 / 1: {} / {}; final analysis shown {:.0} ms after the release",
        s.rate(),
        s.drawn,
        s.secs,
        s.shown_rate(),
        s.shown,
        s.frames,
        s.frame_rate(),
        s.never_shown,
        s.shown_p50,
        s.shown_p90,
        s.moves,
        s.move_rate(),
        s.coalesced,
        s.raw,
        sent.moves,
        sent.skipped,
        sent.ack_p50,
        sent.ack_max,
        s.p50,
        s.p90,
        s.p99,
        s.render,
        s.layers,
        s.copy,
        s.view,
        s.in_worker,
        s.images,
        s.to_worker,
        s.back,
        s.trip,
        s.wait,
        s.draw,
        s.by_worker[0],
        s.by_worker[1],
        s.after_release,
    ))
}

/// The page's headroom: the same drag with the mouse moving at 120 Hz
/// (4 sweeps of 90 moves, after 2 to warm up). A 60 Hz drag can show at
/// most one image a move, so its count is bounded by the input; this one
/// says how many images a second the page draws when the input asks for
/// more than 60 (the screen still shows at most one a frame).
async fn bench_headroom(c: &Client, label: &str) -> R<String> {
    let s = warm_then_measure(c, 120.0, 90, &format!("{label}, 120 Hz")).await?;
    Ok(format!(
        "{label}, 120 Hz drag (headroom): {:.1} images/s drawn ({} in {:.2} s; {:.0} moves a second reached the page as they arrived), {:.1} a second shown on screen ({:.1} frames a second); pointer move → image drawn: median {:.0} ms",
        s.rate(),
        s.drawn,
        s.secs,
        s.raw as f64 / s.secs,
        s.shown_rate(),
        s.frame_rate(),
        s.p50,
    ))
}

/// The drags of one page: colour view, then false colour, at the page's resolution.
async fn bench_page(c: &Client, url: &str, what: &str) -> R<Vec<String>> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    let res = js(
        c,
        "return window.scaenaLab.lastResults.surfaces[0].resolution",
    )
    .await?;
    let res = format!("{} x {} x 16", res[0], res[1]);
    let mut out = Vec::new();
    for (mode, view) in [
        ("colour", "colour view"),
        ("illuminance", "false colour + isolux"),
    ] {
        let label = format!("{what}, {res}, {view}");
        if !wanted(&label) {
            continue;
        }
        js(c, &format!("const m = document.getElementById('view-mode'); m.value = '{mode}'; m.dispatchEvent(new Event('change')); return 1")).await?;
        idle(c).await?;
        // SCAENA_BENCH_AB=n: n rounds of drags, images drawn in the next animation frame (the earlier way), as they
        // arrive (the page's way), and paced (as they arrive unless one waits for the next frame)
        let rounds: usize = std::env::var("SCAENA_BENCH_AB")
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        let runs: Vec<(&str, &str)> = if rounds == 0 {
            vec![("arrival", "")]
        } else {
            (0..rounds)
                .flat_map(|_| {
                    [
                        ("frame", ", drawn in the next frame"),
                        ("arrival", ", drawn as it arrives"),
                        ("paced", ", paced"),
                    ]
                })
                .collect()
        };
        for (drawing, how) in runs {
            js(
                c,
                &format!("window.scaenaLab.drawing = '{drawing}'; return 1"),
            )
            .await?;
            let line = bench_drag(c, &format!("{label}{how}")).await?;
            println!("{line}");
            out.push(line);
        }
        js(c, "window.scaenaLab.drawing = 'arrival'; return 1").await?;
        if mode == "colour" && res.starts_with("400 x 200") {
            let line = bench_headroom(c, &label).await?;
            println!("{line}");
            out.push(line);
        }
        shot(c, &format!("bench-{}-{mode}.png", res.replace(' ', ""))).await?;
    }
    let errors = js(c, "return window.scaenaLab.jsErrors").await?;
    ensure!(errors == json!([]), "script errors: {errors}");
    Ok(out)
}

/// `SCAENA_BENCH_ONLY=text` runs only the drags whose label contains it
/// (for example "offline file, 400 x 200 x 16, colour"), to look at one case.
fn wanted(label: &str) -> bool {
    std::env::var("SCAENA_BENCH_ONLY").map_or(true, |only| label.contains(&only))
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

#[test]
fn lab_drag_benchmark() {
    if !enabled() {
        println!("skipping the browser benchmark: it needs {CHROMIUM} and {CHROMEDRIVER}");
        return;
    }
    let note_b = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    let mut small = note_b.clone();
    small.apply_overrides(Some((400, 200)), Some(16));
    let mut big = note_b.clone();
    big.apply_overrides(Some((800, 400)), Some(16));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("scaena-lab.html");
    std::fs::write(&file, scaena_server::offline_page(&note_b).unwrap()).unwrap();
    let file_url = format!("file://{}", file.display());
    let server = scaena_server::start(scaena_server::ServerConfig {
        addr: std::net::IpAddr::from([127, 0, 0, 1]),
        port: 0,
        initial_scene: note_b,
    })
    .unwrap();
    let url = server.url();
    let before = load();
    let driver = Driver::start();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let t_start = Instant::now();
    let outcome: R<Vec<String>> = rt.block_on(async {
        let mut lines = Vec::new();
        // the offline file, every request sent to a dead proxy; then the served page
        for (offline, pages) in [
            (
                true,
                vec![
                    (link(&file_url, &small), "offline file"),
                    (link(&file_url, &big), "offline file"),
                ],
            ),
            (false, vec![(link(&url, &small), "served page")]),
        ] {
            let p = tempfile::tempdir().unwrap();
            let c = connect(&driver, p.path(), offline).await;
            let r = tokio::time::timeout(DEADLINE, async {
                let mut out = Vec::new();
                for (u, what) in &pages {
                    out.extend(bench_page(&c, u, what).await?);
                }
                Ok::<_, String>(out)
            })
            .await;
            let _ = tokio::time::timeout(Duration::from_secs(20), c.close()).await;
            match r {
                Ok(Ok(x)) => lines.extend(x),
                Ok(Err(e)) => return Err(e),
                Err(_) => return Err("the benchmark took too long".into()),
            }
        }
        Ok(lines)
    });
    drop(driver);
    server.stop();
    let lines = outcome.unwrap_or_else(|e| panic!("{e}"));
    let cores = std::thread::available_parallelism().map_or(0, std::num::NonZero::get);
    let text = format!(
        "{}\n(headless Chromium, {cores} cores; load average before {before}, after {}; {:.0} s)\n",
        lines.join("\n"),
        load(),
        t_start.elapsed().as_secs_f64()
    );
    print!("{text}");
    let _ = std::fs::write(screenshot_dir().join("lab-bench.txt"), text);
}
