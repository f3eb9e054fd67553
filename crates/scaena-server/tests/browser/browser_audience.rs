//! The Lab's audience panel and time slider in real headless Chromium
//! (issue 20): the audience view of `scenes/audience_view.toml` renders,
//! a drag of a light changes it, and on `scenes/followspot_walk.toml` the
//! time slider moves the singer where the library's timeline puts her (and
//! her shadow on the wall with her), Play runs to the end, and a drag while
//! paused moves her at every time. Same harness as `lab_page.rs`; runs when
//! Chromium and ChromeDriver are installed (`SCAENA_BROWSER_TESTS=1` makes
//! a missing browser a failure). Screenshots:
//! `target/lab-screenshots/audience-*.png`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::*;
use fantoccini::{Client, Locator};
use scaena::scene::file::OccluderFile;
use scaena::scene::{NoFiles, parse_toml, resolve_scene};
use scaena::view::keyframe::Timeline;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

const DEADLINE: Duration = Duration::from_secs(300);
const AUDIENCE: &str = include_str!("../../../../scenes/audience_view.toml");
const WALK: &str = include_str!("../../../../scenes/followspot_walk.toml");

async fn drawn(c: &Client) -> R<()> {
    let v = c
        .execute_async(
            "const done = arguments[0]; window.scaenaLab.whenIdle().then(() => window.scaenaLab.audience.whenDrawn()).then(done);",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    ensure!(v == json!(true), "the audience view was not drawn");
    Ok(())
}

/// The audience canvas: [columns, rows, sum of its bytes, share of lit pixels].
async fn canvas(c: &Client) -> R<Value> {
    js(
        c,
        "const cv = document.getElementById('audience-canvas'); const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
         let sum = 0, lit = 0; for (let i = 0; i < d.length; i += 4) { sum += d[i] + d[i + 1] + d[i + 2]; if (d[i] + d[i + 1] + d[i + 2] > 90) lit++; }
         const r = cv.getBoundingClientRect();
         return [cv.width, cv.height, sum, lit / (d.length / 4), r.width, r.height, r.top >= 0 && r.bottom <= innerHeight + 400];",
    )
    .await
}

async fn panel(c: &Client) -> R<()> {
    drawn(c).await?;
    let h = lab(c, "lab.audience.header").await?;
    ensure!(h["camera"]["label"] == json!("stalls"), "camera: {h}");
    ensure!(h["seat"] == json!(false), "{h}");
    let cv = canvas(c).await?;
    ensure!(cv[0] == json!(320) && cv[1] == json!(180), "canvas {cv}");
    ensure!(
        cv[3].as_f64().unwrap_or(0.0) > 0.1,
        "the audience view is dark: {cv}"
    );
    ensure!(
        cv[4].as_f64().unwrap_or(0.0) > 200.0,
        "the panel is too small on the page: {cv}"
    );
    let note = c
        .find(Locator::Id("audience-note"))
        .await
        .map_err(|e| e.to_string())?
        .text()
        .await
        .map_err(|e| e.to_string())?;
    ensure!(note.contains("stage right (+x) on the left"), "{note}");
    c.find(Locator::Id("audience-panel"))
        .await
        .map_err(|e| e.to_string())?
        .click()
        .await
        .ok();
    js(
        c,
        "document.getElementById('audience-panel').scrollIntoView({ block: 'center' })",
    )
    .await?;
    shot(c, "audience-01-panel.png").await?;
    // A drag of the key light across the stage changes the audience image.
    js(c, "window.scrollTo(0, 0)").await?;
    let before = canvas(c).await?[2].clone();
    let images = num(c, "lab.audience.images").await?;
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let to = view_point(c, "plan", 0.8, 0.5).await?;
    drag(c, from, to, 10, 30, 1).await?;
    drawn(c).await?;
    let key = lab(c, "lab.scene.source[0].position_m[0]").await?;
    ensure!(
        key.as_f64().unwrap_or(-9.0) > 0.0,
        "the key light did not move: {key}"
    );
    let after = canvas(c).await?[2].clone();
    ensure!(
        after != before,
        "the audience view did not change with the drag ({before} → {after})"
    );
    ensure!(
        num(c, "lab.audience.images").await? > images,
        "no new audience image"
    );
    js(
        c,
        "document.getElementById('audience-panel').scrollIntoView({ block: 'center' })",
    )
    .await?;
    shot(c, "audience-02-after-drag.png").await?;
    js(c, "window.scrollTo(0, 0)").await?;
    Ok(())
}

/// The singer's position in the page's scene.
async fn singer(c: &Client) -> R<[f64; 3]> {
    let v = lab(c, "lab.scene.occluder[0].position_m").await?;
    let a: Vec<f64> = v
        .as_array()
        .ok_or("position")?
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    ensure!(a.len() == 3, "{v}");
    Ok([a[0], a[1], a[2]])
}

/// Set the slider (as a user would: value and an input event) and wait.
async fn slide(c: &Client, t: f64) -> R<()> {
    js(
        c,
        &format!("const s = document.getElementById('time-slider'); s.value = '{t}'; s.dispatchEvent(new Event('input', {{ bubbles: true }}));"),
    )
    .await?;
    tokio::time::sleep(Duration::from_millis(50)).await;
    drawn(c).await
}

async fn walk(c: &Client, url: &str) -> R<()> {
    let file = parse_toml(WALK).unwrap();
    // a fresh page (the edited scene of the first part asks nothing)
    c.goto("about:blank").await.map_err(|e| e.to_string())?;
    c.goto(&link(url, &file)).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    drawn(c).await?;
    let scene = resolve_scene(&file, &NoFiles).unwrap();
    let s: Vec<&str> = scene.sources.iter().map(|s| s.label.as_str()).collect();
    let o: Vec<&str> = scene.occluders.iter().map(|o| o.label.as_str()).collect();
    let tl = Timeline::of(&file, &s, &o).unwrap();
    let want = |t: f64| match &tl.file_at(&file, t).occluders[0] {
        OccluderFile::Person { position_m, .. } => *position_m,
        _ => unreachable!(),
    };
    ensure!(
        lab(c, "!document.getElementById('timeline').hidden").await? == json!(true),
        "no time slider for a scene with keyframes"
    );
    ensure!(
        lab(c, "document.getElementById('time-slider').max").await? == json!("4"),
        "slider max"
    );
    // No camera: the default seat.
    ensure!(
        lab(c, "lab.audience.header.seat").await? == json!(true),
        "the walk has no camera: the seat"
    );
    slide(c, 0.0).await?;
    ensure!(singer(c).await? == want(0.0), "t = 0");
    let shadow0 = shadow_xs(c, "follow-spot").await?;
    js(
        c,
        "document.getElementById('audience-panel').scrollIntoView({ block: 'center' })",
    )
    .await?;
    shot(c, "audience-03-walk-0s.png").await?;
    slide(c, 3.25).await?;
    let p = singer(c).await?;
    let w = want(3.25);
    ensure!(
        (0..3).all(|i| (p[i] - w[i]).abs() < 1e-12),
        "t = 3.25: the page has {p:?}, the timeline {w:?}"
    );
    let aim = lab(c, "lab.scene.source[0].aim_at_m").await?;
    let aim: Vec<f64> = aim
        .as_array()
        .ok_or("aim")?
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let follow = [w[0], w[1] + 1.2, w[2]];
    ensure!(
        aim.len() == 3 && (0..3).all(|i| (aim[i] - follow[i]).abs() < 1e-12),
        "the spot follows: {aim:?}"
    );
    let shadow3 = shadow_xs(c, "follow-spot").await?;
    ensure!(
        !shadow0.is_empty() && !shadow3.is_empty(),
        "shadows {shadow0:?} {shadow3:?}"
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    ensure!(
        mean(&shadow3) > mean(&shadow0) + 2.0,
        "the shadow moved with her towards +x: {shadow0:?} → {shadow3:?}"
    );
    js(
        c,
        "document.getElementById('audience-panel').scrollIntoView({ block: 'center' })",
    )
    .await?;
    shot(c, "audience-04-walk-3s.png").await?;
    // Play from 1 s: t advances in real time, times it cannot draw are skipped, it stops at the end.
    slide(c, 1.0).await?;
    c.find(Locator::Id("time-play"))
        .await
        .map_err(|e| e.to_string())?
        .click()
        .await
        .map_err(|e| e.to_string())?;
    tokio::time::sleep(Duration::from_millis(1200)).await;
    ensure!(
        lab(c, "lab.audience.playing").await? == json!(true),
        "playing"
    );
    let mid = num(c, "lab.audience.t").await?;
    ensure!(mid > 1.3 && mid < 3.0, "after 1.2 s of play t = {mid}");
    shot(c, "audience-05-playing.png").await?;
    let t0 = Instant::now();
    while lab(c, "lab.audience.playing").await? == json!(true) {
        ensure!(
            t0.elapsed() < Duration::from_secs(10),
            "play did not stop at the end"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    drawn(c).await?;
    ensure!(
        num(c, "lab.audience.t").await? == 4.0,
        "play ends at the last keyframe"
    );
    ensure!(singer(c).await? == want(4.0), "at the end");
    let played = lab(c, "lab.audience.playedTimes").await?;
    let n = played.as_array().map_or(0, Vec::len);
    ensure!(n >= 3, "play drew {n} times: {played}");
    // Paused at 2 s (she stands at (0, 0, 2.2)), drag her 1 m to +x: she is moved at every time.
    slide(c, 2.0).await?;
    ensure!(singer(c).await? == want(2.0), "t = 2");
    js(c, "window.scrollTo(0, 0)").await?;
    // select her first (the follow-spot's aim point is drawn on her)
    js(
        c,
        "document.querySelector('#item-list [data-select=\"o0\"]').click()",
    )
    .await?;
    let from = view_point(c, "plan", 0.0, 2.2).await?;
    let to = view_point(c, "plan", 1.0, 2.2).await?;
    drag(c, from, to, 8, 30, 1).await?;
    drawn(c).await?;
    let dx = singer(c).await?[0];
    ensure!(dx > 0.5, "the drag moved her to x = {dx}");
    ensure!(
        num(c, "lab.audience.carried").await? >= 1.0,
        "the keyframes were not carried"
    );
    let k0 = lab(c, "lab.scene.keyframe[0].position_m[0]")
        .await?
        .as_f64()
        .unwrap_or(f64::NAN);
    ensure!(
        (k0 - (-2.0 + dx)).abs() < 1e-9,
        "keyframe 0 at x = {k0}, not -2 + {dx}"
    );
    slide(c, 0.0).await?;
    let p = singer(c).await?;
    ensure!(
        (p[0] - (-2.0 + dx)).abs() < 1e-9,
        "at 0 s she starts moved too: {p:?}"
    );
    let note = lab(c, "document.getElementById('time-note').textContent").await?;
    ensure!(note.as_str().unwrap_or("").contains("every time"), "{note}");
    js(
        c,
        "document.getElementById('audience-panel').scrollIntoView({ block: 'center' })",
    )
    .await?;
    shot(c, "audience-06-dragged-at-2s.png").await?;
    Ok(())
}

async fn all(c: &Client, url: &str) -> R<()> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    println!("— the audience panel");
    panel(c).await.map_err(|e| format!("panel: {e}"))?;
    println!("— the time slider and play");
    walk(c, url).await.map_err(|e| format!("time: {e}"))?;
    let errors = lab(c, "lab.jsErrors").await?;
    ensure!(errors == json!([]), "script errors: {errors}");
    Ok(())
}

#[test]
fn audience_panel_and_time_slider_in_headless_chromium() {
    if !enabled() {
        println!(
            "skipping the browser tests: they need {CHROMIUM} and {CHROMEDRIVER}; SCAENA_BROWSER_TESTS=1 makes them mandatory"
        );
        return;
    }
    let scene = parse_toml(AUDIENCE).unwrap();
    run_served(
        scene,
        (1280, 900),
        DEADLINE,
        "audience-99-failure.png",
        |c, url| Box::pin(all(c, url)),
    );
}
