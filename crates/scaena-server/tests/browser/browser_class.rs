//! The Lab as a tool for a class, in real headless Chromium (issue 17):
//! one screen for cause and effect, drags that stay put, undo, picking
//! stacked items, reasons, messages at the fields, exports, and the
//! viewpoint convention. Same harness as `lab_page.rs` (chromedriver on a
//! free port; runs when Chromium and ChromeDriver are installed, or
//! `SCAENA_BROWSER_TESTS=1` makes a missing browser a failure).
//! Screenshots go to `target/lab-screenshots/class-*.png`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::*;
use fantoccini::actions::{InputSource, PointerAction};
use fantoccini::{Client, Locator};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

const DEADLINE: Duration = Duration::from_secs(420);

/// Set the viewport (not the window) to `w` × `h` CSS pixels.
async fn viewport(c: &Client, w: u32, h: u32) -> R<()> {
    c.set_window_size(w, h).await.map_err(|e| e.to_string())?;
    let inner = js(c, "return [innerWidth, innerHeight]").await?;
    let (iw, ih) = (
        inner[0].as_u64().unwrap_or(0) as u32,
        inner[1].as_u64().unwrap_or(0) as u32,
    );
    c.set_window_size(2 * w - iw, 2 * h - ih)
        .await
        .map_err(|e| e.to_string())?;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let inner = js(c, "return [innerWidth, innerHeight]").await?;
    ensure!(inner == json!([w, h]), "viewport {inner}, wanted {w} × {h}");
    Ok(())
}

/// Open preset `name` by choosing it (answering the page's question when it asks).
async fn open_preset(c: &Client, name: &str) -> R<()> {
    js(c, &format!("const e = document.getElementById('preset'); e.value = '{name}'; e.dispatchEvent(new Event('change', {{bubbles: true}})); return 1")).await?;
    tokio::time::sleep(Duration::from_millis(80)).await;
    js(c, "const d = document.getElementById('confirm'); if (d.open) document.getElementById('confirm-ok').click(); return 1").await?;
    let t0 = Instant::now();
    while lab(c, "lab.scene.name").await? != json!(name) {
        ensure!(
            t0.elapsed() < Duration::from_secs(10),
            "preset {name} did not open"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    idle(c).await
}

/// The boxes of the elements named by CSS selectors that are not wholly inside the viewport.
async fn outside(c: &Client, selectors: &[&str]) -> R<Vec<String>> {
    let v = js(
        c,
        &format!(
            "return {}.flatMap(s => {{ const e = document.querySelector(s); if (!e) return [s + ': missing'];
               const r = e.getBoundingClientRect();
               const ok = r.width > 20 && r.height > 20 && r.left >= -1 && r.top >= -1 && r.right <= innerWidth + 1 && r.bottom <= innerHeight + 1;
               return ok ? [] : [`${{s}}: ${{Math.round(r.left)}},${{Math.round(r.top)}} – ${{Math.round(r.right)}},${{Math.round(r.bottom)}} in ${{innerWidth}} × ${{innerHeight}}`]; }})",
            serde_json::to_string(selectors).unwrap()
        ),
    )
    .await?;
    Ok(v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default())
}

const ONE_SCREEN: &[&str] = &[
    "#wall-canvas",
    "#plan",
    "#side",
    "#verdicts .verdict:first-child",
    "#verdicts .verdict:last-child",
];

/// 17.1: the image, both stage views and the verdicts in one 1280 × 720 screen, also during a drag.
async fn one_screen(c: &Client) -> R<()> {
    viewport(c, 1280, 720).await?;
    open_preset(c, "note-b").await?;
    let out = outside(c, ONE_SCREEN).await?;
    ensure!(out.is_empty(), "not in the 1280 × 720 screen: {out:?}");
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let dest = view_point(c, "plan", 0.5, 0.5).await?;
    press_and_move(c, from, dest, 10).await?;
    let out = outside(c, ONE_SCREEN).await?;
    shot(c, "class-01-drag-1280x720.png").await?;
    release(c).await?;
    ensure!(out.is_empty(), "during a drag, not in the screen: {out:?}");
    // the inspector beside the stage shows the dragged light, with numeric fields
    let insp = js(c, "const card = document.querySelector('.inspector .card.selected'); const r = card.getBoundingClientRect(); return [card.dataset.item, r.top < innerHeight, r.left > document.getElementById('plan').getBoundingClientRect().right, card.querySelectorAll('input[type=number]').length]").await?;
    ensure!(
        insp[0] == json!("s0")
            && insp[1] == json!(true)
            && insp[2] == json!(true)
            && insp[3].as_u64().unwrap_or(0) >= 5,
        "inspector: {insp}"
    );
    // 900 px wide: the image stays in view during a plan drag
    viewport(c, 900, 720).await?;
    let from = view_point(c, "plan", 0.5, 0.5).await?;
    let dest = view_point(c, "plan", -1.5, 0.5).await?;
    press_and_move(c, from, dest, 10).await?;
    let out = outside(c, &["#wall-canvas", "#plan"]).await?;
    shot(c, "class-02-drag-900.png").await?;
    release(c).await?;
    ensure!(out.is_empty(), "at 900 px, during a drag: {out:?}");
    viewport(c, 1280, 720).await?;
    idle(c).await
}

/// 17.2: a drag past the edge stays at the edge; the camera does not move; zoom and fit.
async fn drags_stay_put(c: &Client) -> R<()> {
    open_preset(c, "note-b").await?;
    let cam0 = lab(c, "JSON.stringify(lab.views.plan.cam)").await?;
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let rect = js(c, "const r = document.getElementById('plan').getBoundingClientRect(); return [r.left, r.right]").await?;
    // 200 px past the plan's right edge, moving horizontally only
    let dest = ((rect[1].as_f64().unwrap() + 200.0f64).min(1270.0), from.1);
    drag(c, from, dest, 12, 16, 1).await?;
    idle(c).await?;
    let p = lab(c, "lab.scene.source[0].position_m").await?;
    let vis = lab(c, "lab.views.plan.visible()").await?;
    let x = p[0].as_f64().unwrap();
    println!(
        "key dragged past the right edge: {p}, plan shows x {} … {}",
        vis["h0"], vis["h1"]
    );
    ensure!(
        x < -1.5 && x >= vis["h0"].as_f64().unwrap() - 1e-9,
        "the key ran away: {p} (view {vis})"
    );
    ensure!(
        p[2] == json!(0.5),
        "z moved though the pointer moved only horizontally: {p}"
    );
    ensure!(
        lab(c, "JSON.stringify(lab.views.plan.cam)").await? == cam0,
        "the view changed during the drag"
    );
    // followspot: the whole scene fits when it loads (the spot is at z = −12 m)
    open_preset(c, "followspot").await?;
    let out = js(c, "const s = window.scaenaLab.scene; const v = window.scaenaLab.views; return s.source.flatMap(q => ['plan', 'side'].map(k => { const vis = v[k].visible(); const [h, w] = v[k].hv(q.position_m); return h >= vis.h0 && h <= vis.h1 && w >= vis.v0 && w <= vis.v1; }))").await?;
    ensure!(
        out.as_array()
            .is_some_and(|a| a.iter().all(|x| x == &json!(true))),
        "followspot's lights are not all in view: {out}"
    );
    shot(c, "class-03-followspot-fit.png").await?;
    // zoom buttons and fit
    let s0 = num(c, "lab.views.plan.cam.s").await?;
    js(
        c,
        "document.querySelector('[data-zoom=plan][data-by=\"1.25\"]').click(); return 1",
    )
    .await?;
    let s1 = num(c, "lab.views.plan.cam.s").await?;
    ensure!((s1 / s0 - 1.25).abs() < 1e-6, "zoom in: {s0} → {s1}");
    js(
        c,
        "document.querySelector('[data-zoom=plan][data-by=fit]').click(); return 1",
    )
    .await?;
    ensure!(
        (num(c, "lab.views.plan.cam.s").await? - s0).abs() < 1e-6,
        "fit did not restore the view"
    );
    // snapping to 0.1 m
    open_preset(c, "note-b").await?;
    js(c, "document.getElementById('snap').click(); return 1").await?;
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let dest = view_point(c, "plan", -0.737, 1.263).await?;
    drag(c, from, dest, 12, 16, 1).await?;
    idle(c).await?;
    js(c, "document.getElementById('snap').click(); return 1").await?;
    let p = lab(c, "lab.scene.source[0].position_m").await?;
    let on_grid = |v: &Value| {
        v.as_f64()
            .is_some_and(|x| ((x * 10.0).round() - x * 10.0).abs() < 1e-9)
    };
    ensure!(
        on_grid(&p[0]) && on_grid(&p[2]),
        "snapped drag ended off the 0.1 m grid: {p}"
    );
    Ok(())
}

/// 17.3: undo and redo, a drag is one step, reset asks and is undoable, the edited marker, Back.
async fn nothing_lost(c: &Client) -> R<()> {
    open_preset(c, "note-b").await?;
    let loaded = lab(c, "JSON.stringify(lab.scene)").await?;
    ensure!(
        lab(c, "document.getElementById('edited').hidden").await? == json!(true),
        "edited right after loading"
    );
    let steps0 = num(c, "lab.history.steps.length").await?;
    let from = view_point(c, "plan", -1.5, 0.5).await?;
    let dest = view_point(c, "plan", 1.0, 1.5).await?;
    drag(c, from, dest, 12, 16, 1).await?;
    idle(c).await?;
    let dragged = lab(c, "JSON.stringify(lab.scene)").await?;
    ensure!(dragged != loaded, "the drag changed nothing");
    ensure!(
        num(c, "lab.history.steps.length").await? == steps0 + 1.0,
        "a drag is not one step"
    );
    ensure!(
        lab(c, "document.getElementById('edited').hidden").await? == json!(false),
        "no edited marker after a drag"
    );
    // Ctrl+Z restores the exact scene, Ctrl+Shift+Z (and Ctrl+Y) redoes
    js(c, "document.body.dispatchEvent(new KeyboardEvent('keydown', {key: 'z', ctrlKey: true, bubbles: true})); return 1").await?;
    idle(c).await?;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == loaded,
        "undo after a drag did not restore the scene"
    );
    js(c, "document.body.dispatchEvent(new KeyboardEvent('keydown', {key: 'Z', ctrlKey: true, shiftKey: true, bubbles: true})); return 1").await?;
    idle(c).await?;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == dragged,
        "redo did not bring the drag back"
    );
    // reset asks first; "keep editing" keeps the scene; "go ahead" resets; undo brings the edits back
    js(c, "document.getElementById('reset').click(); return 1").await?;
    tokio::time::sleep(Duration::from_millis(100)).await;
    ensure!(
        js(c, "return document.getElementById('confirm').open").await? == json!(true),
        "reset did not ask"
    );
    shot(c, "class-04-reset-asks.png").await?;
    js(
        c,
        "document.getElementById('confirm-cancel').click(); return 1",
    )
    .await?;
    tokio::time::sleep(Duration::from_millis(100)).await;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == dragged,
        "cancelled reset changed the scene"
    );
    js(c, "document.getElementById('reset').click(); return 1").await?;
    tokio::time::sleep(Duration::from_millis(100)).await;
    js(c, "document.getElementById('confirm-ok').click(); return 1").await?;
    idle(c).await?;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == loaded,
        "reset did not reset"
    );
    js(c, "document.getElementById('undo').click(); return 1").await?;
    idle(c).await?;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == dragged,
        "undo after a reset did not restore the edited scene"
    );
    // at least 100 steps
    let edited_before = lab(c, "JSON.stringify(lab.scene)").await?;
    js(c, "const l = window.scaenaLab; for (let k = 0; k < 120; k++) { l.scene.source[1].position_m[0] = 1 + k / 100; l.history.commit(l.scene, 'test'); } return 1").await?;
    ensure!(
        num(c, "lab.history.steps.length").await? >= 100.0,
        "fewer than 100 steps kept"
    );
    for _ in 0..120 {
        js(c, "window.scaenaLab.undo(); return 1").await?;
    }
    idle(c).await?;
    ensure!(
        lab(c, "JSON.stringify(lab.scene)").await? == edited_before,
        "120 undos did not go back over 120 steps"
    );
    // the URL holds the scene with one browser-history entry per opened scene, not per move
    let len0 = num(c, "history.length").await?;
    let from = view_point(c, "plan", 1.5, 0.8).await?;
    let dest = view_point(c, "plan", 2.0, 1.0).await?;
    drag(c, from, dest, 12, 16, 1).await?;
    idle(c).await?;
    tokio::time::sleep(Duration::from_millis(400)).await;
    ensure!(
        num(c, "history.length").await? == len0,
        "a drag pushed browser-history entries"
    );
    let edited = lab(c, "JSON.stringify(lab.scene)").await?;
    open_preset(c, "note-a").await?;
    c.back().await.map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    while lab(c, "JSON.stringify(lab.scene)").await? != edited {
        ensure!(
            t0.elapsed() < Duration::from_secs(10),
            "Back did not bring the edited scene back"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    idle(c).await
}

/// 17.4: stacked items can each be picked and dragged.
async fn picking(c: &Client) -> R<()> {
    // cross-light: both aim points at the same spot
    open_preset(c, "cross-light").await?;
    js(c, "window.scaenaLab.select(null); return 1").await?;
    let a = lab(c, "lab.scene.source.map(s => s.aim_at_m)").await?;
    ensure!(a[0] == a[1], "cross-light's aims no longer coincide: {a}");
    let (ax, az) = (a[0][0].as_f64().unwrap(), a[0][2].as_f64().unwrap());
    let p = view_point(c, "plan", ax, az).await?;
    // hover: the item a press would take is highlighted with its name
    c.perform_actions(to(mouse(), p, 0))
        .await
        .map_err(|e| e.to_string())?;
    let tip = js(
        c,
        "return document.querySelector('#plan .hover-tip').textContent",
    )
    .await?;
    ensure!(
        tip.as_str()
            .is_some_and(|t| t.contains("aim of") && t.contains("click again")),
        "hover label: {tip}"
    );
    shot(c, "class-05-hover-stacked.png").await?;
    click_at(c, p).await?;
    let first = lab(c, "lab.selected").await?;
    click_at(c, p).await?;
    let second = lab(c, "lab.selected").await?;
    ensure!(
        first["type"] == json!("aim")
            && second["type"] == json!("aim")
            && first["index"] != second["index"],
        "clicking again did not cycle: {first} then {second}"
    );
    let k = second["index"].as_u64().unwrap();
    drag(c, p, view_point(c, "plan", ax - 1.0, az).await?, 12, 16, 1).await?;
    idle(c).await?;
    let a = lab(c, "lab.scene.source.map(s => s.aim_at_m)").await?;
    ensure!(
        (a[k as usize][0].as_f64().unwrap() - (ax - 1.0)).abs() < 0.05
            && a[1 - k as usize][0].as_f64() == Some(ax),
        "the second aim did not move alone: {a}"
    );
    // note-c: red and green coincide in the side view; pick green from the list, drag it
    open_preset(c, "note-c").await?;
    let s = lab(c, "lab.scene.source.map(s => s.position_m)").await?;
    ensure!(
        s[0][1] == s[1][1] && s[0][2] == s[1][2],
        "note-c: red and green no longer coincide in the side view: {s}"
    );
    js(
        c,
        "document.querySelector('[data-select=\"s1\"]').click(); return 1",
    )
    .await?;
    let (z, y) = (s[1][2].as_f64().unwrap(), s[1][1].as_f64().unwrap());
    drag(
        c,
        view_point(c, "side", z, y).await?,
        view_point(c, "side", z, y - 1.0).await?,
        12,
        16,
        1,
    )
    .await?;
    idle(c).await?;
    let s2 = lab(c, "lab.scene.source.map(s => s.position_m)").await?;
    ensure!(
        s2[0] == s[0] && (s2[1][1].as_f64().unwrap() - (y - 1.0)).abs() < 0.05,
        "dragging green moved the wrong light: {s} → {s2}"
    );
    // followspot: the singer's body under the spot's aim: click again takes the body
    open_preset(c, "followspot").await?;
    js(c, "window.scaenaLab.select(null); return 1").await?;
    let o = lab(c, "lab.scene.occluder[0].position_m").await?;
    let (ox, oz) = (o[0].as_f64().unwrap(), o[2].as_f64().unwrap());
    let hits = lab(c, &format!("lab.views.plan.itemsAt(...(() => {{ const [x, y] = lab.views.plan.toSvg([{ox}, {oz}]); return [x, y]; }})()).map(h => h.key)")).await?;
    println!("followspot, items at the singer: {hits}");
    let p = view_point(c, "plan", ox, oz).await?;
    let n = hits.as_array().map_or(0, Vec::len);
    for _ in 0..n {
        if lab(c, "lab.selected && lab.selected.type").await? == json!("occluder") {
            break;
        }
        click_at(c, p).await?;
    }
    ensure!(
        lab(c, "lab.selected && lab.selected.type").await? == json!("occluder"),
        "the singer cannot be picked: {hits}"
    );
    let aim0 = lab(
        c,
        "JSON.stringify(lab.scene.source.map(s => s.aim_at_m || null))",
    )
    .await?;
    drag(c, p, view_point(c, "plan", ox - 0.8, oz).await?, 12, 16, 1).await?;
    idle(c).await?;
    let o2 = lab(c, "lab.scene.occluder[0].position_m").await?;
    ensure!(
        (o2[0].as_f64().unwrap() - (ox - 0.8)).abs() < 0.05,
        "the singer did not move: {o2}"
    );
    ensure!(
        lab(
            c,
            "JSON.stringify(lab.scene.source.map(s => s.aim_at_m || null))"
        )
        .await?
            == aim0,
        "dragging the singer moved an aim"
    );
    Ok(())
}

/// 17.5: reasons in plain words, tooltips, help, "what to try".
async fn reasons(c: &Client) -> R<()> {
    open_preset(c, "note-a").await?;
    let t = js(c, "return document.getElementById('verdicts').textContent").await?;
    let t = t.as_str().unwrap_or("");
    ensure!(
        t.contains("shadows ≥ 1") && t.contains("fires on one white light"),
        "note-a's note-v0.1 reasons: {t}"
    );
    ensure!(
        js(
            c,
            "return document.querySelectorAll('#verdicts .help-mark[title]').length"
        )
        .await?
        .as_u64()
        .unwrap_or(0)
            >= 2,
        "no tooltips on the verdicts"
    );
    js(
        c,
        "document.getElementById('help-button').click(); return 1",
    )
    .await?;
    let help = js(c, "return document.getElementById('help').open && document.getElementById('help-list').textContent").await?;
    ensure!(
        help.as_str().is_some_and(|h| [
            "U0",
            "ε",
            "sub-sources",
            "penumbra",
            "Reinhard",
            "note-v0.1",
            "physical"
        ]
        .iter()
        .all(|w| h.contains(w))),
        "help panel: {help}"
    );
    shot(c, "class-06-help.png").await?;
    js(c, "document.getElementById('help').close(); return 1").await?;
    for p in scaena::presets::PRESETS {
        open_preset(c, p.name).await?;
        let t = js(c, "return document.getElementById('try').textContent").await?;
        ensure!(
            t.as_str()
                .is_some_and(|s| s.starts_with("Try:") && s.len() > 30),
            "{}: what to try: {t}",
            p.name
        );
    }
    let t = js(c, "return document.getElementById('try').textContent").await?;
    println!("cross-light, what to try: {t}");
    open_preset(c, "note-c").await?;
    let t = js(c, "return document.getElementById('try').textContent").await?;
    ensure!(
        t.as_str()
            .is_some_and(|s| s.contains("lower") && s.contains("floor")),
        "note-c: {t}"
    );
    Ok(())
}

/// 17.6: a bad value is marked at its field with its message; one set of limits; warnings.
async fn field_feedback(c: &Client) -> R<()> {
    open_preset(c, "note-b").await?;
    js(
        c,
        "document.querySelector('[data-select=\"s0\"]').click(); return 1",
    )
    .await?;
    let set = |f: &str, v: &str| {
        format!(
            "const e = document.querySelector('[data-item=\"s0\"] [data-f=\"{f}\"]'); e.value = '{v}'; e.dispatchEvent(new Event('input', {{bubbles: true}})); return 1"
        )
    };
    // the message sits right below its field, inside the inspector
    let at_field = "const m = document.querySelector('.field-msg.error'); if (!m) return null; const i = m.previousInput; const a = i.getBoundingClientRect(), b = m.getBoundingClientRect(); return [m.textContent, i.dataset.f, i.getAttribute('aria-invalid'), b.top - a.bottom, b.top < innerHeight, !!m.closest('.inspector')]";
    let cap = num(c, "lab.limits.max_subsources").await?;
    for n in ["5000", "2000"] {
        js(c, &set("subsources", n)).await?;
        idle(c).await?;
        let m = js(c, at_field).await?;
        println!("sub-sources {n}: {m}");
        ensure!(
            m[0].as_str()
                .is_some_and(|t| t.contains(&format!("1 to {cap}")))
                && m[1] == json!("subsources")
                && m[2] == json!("true")
                && m[3].as_f64().is_some_and(|d| (-2.0..40.0).contains(&d))
                && m[4] == json!(true)
                && m[5] == json!(true),
            "sub-sources {n}: {m}"
        );
    }
    ensure!(
        num(c, "lab.scene.source[0].subsources").await? == 16.0,
        "a refused value reached the scene"
    );
    let max = js(
        c,
        "return document.querySelector('[data-item=\"s0\"] [data-f=\"subsources\"]').max",
    )
    .await?;
    ensure!(
        max == json!(format!("{cap}")),
        "the field's max {max} is not the server's {cap}"
    );
    js(c, &set("subsources", "16")).await?;
    // a negative intensity is refused by the library, at the field
    js(c, &set("intensity", "-3")).await?;
    idle(c).await?;
    let m = js(c, at_field).await?;
    println!("intensity -3: {m}");
    ensure!(
        m[1] == json!("intensity") && m[0].as_str().is_some_and(|t| t.contains("between 0")),
        "negative intensity: {m}"
    );
    shot(c, "class-07-field-error.png").await?;
    js(c, &set("intensity", "8")).await?;
    idle(c).await?;
    ensure!(
        js(
            c,
            "return document.querySelectorAll('.field-msg.error').length"
        )
        .await?
            == json!(0),
        "the message stayed after the fix"
    );
    // behind the wall: accepted, with a visible warning
    js(c, &set("z", "6")).await?;
    idle(c).await?;
    let w = js(c, "const m = document.querySelector('.field-msg.warning'); return m && [m.textContent, m.getBoundingClientRect().top < innerHeight]").await?;
    ensure!(
        w[0].as_str().is_some_and(|t| t.contains("behind")) && w[1] == json!(true),
        "no warning for a light behind the wall: {w}"
    );
    ensure!(
        lab(c, "lab.lastError").await? == json!(null),
        "a light behind the wall was refused"
    );
    shot(c, "class-08-behind-wall.png").await?;
    js(c, &set("z", "0.5")).await?;
    idle(c).await?;
    // the converged sampling, ticked on the key's card: the engine renders
    // it (its results say so), the sub-sources field is off; unticked, the
    // note's 16 again
    let tick = |on: bool| {
        format!(
            "const e = document.querySelector('[data-item=\"s0\"] [data-f=\"sampling\"]'); e.checked = {on}; e.dispatchEvent(new Event('input', {{bubbles: true}})); e.dispatchEvent(new Event('change', {{bubbles: true}})); return 1"
        )
    };
    let state = "const lab = window.scaenaLab, s = lab.scene.source[0], f = document.querySelector('[data-item=\"s0\"] [data-f=\"subsources\"]'); return [s.sampling ?? null, s.subsources ?? null, f.disabled, lab.lastError, lab.renderedVersion === lab.version, lab.lastResults && lab.lastResults.sources[0].sampling]";
    js(c, &tick(true)).await?;
    idle(c).await?;
    let st = js(c, state).await?;
    println!("converged ticked: {st}");
    ensure!(
        st == json!(["converged", null, true, null, true, "converged"]),
        "converged ticked: {st}"
    );
    shot(c, "class-08b-converged.png").await?;
    js(c, &tick(false)).await?;
    idle(c).await?;
    let st = js(c, state).await?;
    ensure!(
        st == json!([null, 16, false, null, true, "note"]),
        "converged unticked: {st}"
    );
    // a scene from a file (here a link) whose key gives no sub-sources:
    // the engine's default, converged, and the card shows it ticked
    js(c, "const s = structuredClone(window.scaenaLab.scene); delete s.source[0].subsources; delete s.source[0].sampling; let b = ''; for (const x of new TextEncoder().encode(JSON.stringify(s))) b += String.fromCharCode(x); location.hash = '#scene=' + btoa(b).replace(/[+]/g, '-').replace(/[/]/g, '_').replace(/=+$/, ''); return 1").await?;
    idle(c).await?;
    let st = js(c, "const lab = window.scaenaLab, s = lab.scene.source[0], card = document.querySelector('[data-item=\"s0\"]'); return [s.sampling ?? null, s.subsources ?? null, card.querySelector('[data-f=\"subsources\"]').disabled, card.querySelector('[data-f=\"sampling\"]').checked, lab.renderedVersion === lab.version, lab.lastResults && lab.lastResults.sources[0].sampling]").await?;
    println!("no sub-sources given: {st}");
    ensure!(
        st == json!([null, null, true, true, true, "converged"]),
        "a soft light without sub-sources: {st}"
    );
    Ok(())
}

/// 17.7: exports of what is seen: view PNG, figure SVG/PNG, report Markdown/HTML.
async fn exports(c: &Client) -> R<()> {
    open_preset(c, "note-b").await?;
    js(c, "const e = document.getElementById('view-mode'); e.value = 'illuminance'; e.dispatchEvent(new Event('change')); return 1").await?;
    let v = c
        .execute_async(
            "const done = arguments[0]; const x = window.scaenaLab.exports; (async () => {
               const png = await x.viewPng('test'); const svg = await x.figure('svg'); const md = await x.figure('md'); const html = await x.figure('html');
               const text = typeof svg === 'string' ? svg : await svg.text();
               const fig = await x.svgToPng(text, 1);
               done([png.type, png.size, text.startsWith('<svg') && text.includes('Plan'), md.includes('# SCAENA'), html.includes('<svg'), fig.size]);
             })().catch(e => done(String(e)));",
            vec![],
        )
        .await
        .map_err(|e| e.to_string())?;
    println!("exports: {v}");
    ensure!(
        v[0] == json!("image/png")
            && v[1].as_u64().unwrap_or(0) > 5000
            && v[2] == json!(true)
            && v[3] == json!(true)
            && v[4] == json!(true)
            && v[5].as_u64().unwrap_or(0) > 5000,
        "exports: {v}"
    );
    // What is seen is what is exported: the figure in false colour, with
    // the colour bar at the top the page's legend shows, and isolux lines;
    // then with the scale's top at the 95th percentile.
    for range in ["max", "p95"] {
        js(c, &format!("const e = document.getElementById('range-mode'); e.value = '{range}'; e.dispatchEvent(new Event('change')); return 1")).await?;
        idle(c).await?;
        let v = c
            .execute_async(
                "const done = arguments[0]; const x = window.scaenaLab.exports; (async () => {
                   const svg = await x.figure('svg');
                   const legend = document.getElementById('legend').textContent;
                   const m = legend.match(/0 to ([0-9.]+)/);
                   const top = (svg.match(/class=\"colour-bar\" data-map=\"viridis\" data-top=\"([0-9.e-]+)\"/) || [])[1];
                   done([svg.includes('class=\"colour-bar\"'), (svg.match(/class=\"isolux\"/g) || []).length, m ? Number(m[1]) : null, top ? Number(top) : null,
                         svg.replace(/<[^>]*>/g, ' ').replace(/\\s+/g, ' ').includes('95th percentile'), svg.includes('Illuminance on')]);
                 })().catch(e => done(String(e)));",
                vec![],
            )
            .await
            .map_err(|e| e.to_string())?;
        println!("figure export in false colour, range {range}: {v}");
        ensure!(
            v[0] == json!(true)
                && v[1].as_u64().unwrap_or(0) >= 2
                && v[2].is_number()
                && v[2] == v[3]
                && v[4] == json!(range == "p95")
                && v[5] == json!(true),
            "the exported figure is not what the page shows (range {range}): {v}"
        );
    }
    js(c, "const e = document.getElementById('range-mode'); e.value = 'max'; e.dispatchEvent(new Event('change')); return 1").await?;
    js(c, "const e = document.getElementById('view-mode'); e.value = 'colour'; e.dispatchEvent(new Event('change')); return 1").await?;
    Ok(())
}

/// 17.8: readable views: the scale excludes a hot spot, controls only where they act, status messages over the layout.
async fn readable(c: &Client) -> R<()> {
    open_preset(c, "note-a-floor").await?;
    let shown = |id: &str| format!("!document.getElementById('{id}').hidden");
    js(c, "const e = document.getElementById('view-mode'); e.value = 'colour'; e.dispatchEvent(new Event('change')); return 1").await?;
    ensure!(
        js(
            c,
            &format!(
                "return [{}, {}]",
                shown("exposure-wrap"),
                shown("lock-wrap")
            )
        )
        .await?
            == json!([true, false]),
        "colour view controls"
    );
    js(c, "const e = document.getElementById('view-mode'); e.value = 'illuminance'; e.dispatchEvent(new Event('change')); return 1").await?;
    ensure!(
        js(
            c,
            &format!(
                "return [{}, {}]",
                shown("exposure-wrap"),
                shown("lock-wrap")
            )
        )
        .await?
            == json!([false, true]),
        "false-colour view controls"
    );
    let out = outside(c, ONE_SCREEN).await?;
    ensure!(
        out.is_empty(),
        "false colour at 1280 × 720: not in the screen: {out:?}"
    );
    let m0 = lab(c, "document.getElementById('legend').textContent").await?;
    js(c, "const e = document.getElementById('range-mode'); e.value = 'p95'; e.dispatchEvent(new Event('change')); return 1").await?;
    let m1 = lab(c, "document.getElementById('legend').textContent").await?;
    println!("scale: {m0}\n  → {m1}");
    ensure!(
        m1.as_str().is_some_and(|t| t.contains("top colour")),
        "the 95th percentile left no values above the scale: {m1}"
    );
    ensure!(
        !m1.as_str().unwrap_or("").contains("rel.."),
        "doubled unit: {m1}"
    );
    shot(c, "class-09-percentile-scale.png").await?;
    js(c, "const e = document.getElementById('range-mode'); e.value = 'max'; e.dispatchEvent(new Event('change')); return 1").await?;
    js(c, "const e = document.getElementById('view-mode'); e.value = 'colour'; e.dispatchEvent(new Event('change')); return 1").await?;
    // a status message does not move the layout
    let y0 = num(
        c,
        "document.getElementById('plan').getBoundingClientRect().top",
    )
    .await?;
    js(c, "window.scaenaLab.status('A message', 'info'); return 1").await?;
    ensure!(
        num(
            c,
            "document.getElementById('plan').getBoundingClientRect().top"
        )
        .await?
            == y0,
        "a status message moved the stage"
    );
    Ok(())
}

/// 17.9: the share of light is luminance-weighted; exported TOML is compact and reads back to the same scene.
async fn small_things(c: &Client) -> R<()> {
    open_preset(c, "note-c").await?;
    let toml = lab(c, "lab.exports.sceneToml(lab.scene)").await?;
    let toml = toml.as_str().unwrap_or("");
    println!("note-c as exported TOML ({} lines)", toml.lines().count());
    ensure!(
        !toml.contains("epsilon_m2")
            && !toml.contains("units = \"relative\"")
            && toml.contains("position_m = ["),
        "TOML not compact:\n{toml}"
    );
    let back = scaena::scene::parse_toml(toml)
        .map_err(|e| format!("the exported TOML does not read back: {e}\n{toml}"))?;
    let a =
        scaena::scene::resolve_scene(&back, &scaena::scene::NoFiles).map_err(|e| e.to_string())?;
    let mut orig =
        scaena::scene::parse_toml(scaena::presets::find("note-c").unwrap().toml).unwrap();
    // the Lab opens presets at 400 columns (every surface scaled alike)
    let cols = orig.surfaces.first().map_or(400, |f| f.resolution[0]);
    if cols < 400 {
        let k = 400.0 / cols as f64;
        for f in &mut orig.surfaces {
            f.resolution = f.resolution.map(|n| ((n as f64 * k).round() as u64).max(1));
        }
    }
    let b =
        scaena::scene::resolve_scene(&orig, &scaena::scene::NoFiles).map_err(|e| e.to_string())?;
    ensure!(
        format!("{a:?}") == format!("{b:?}"),
        "the compact TOML resolves to another scene"
    );
    // read-out shares: E-weighted (0.2126 R + 0.7152 G + 0.0722 B), summing to 100 %
    let canvas = c
        .find(Locator::Id("wall-canvas"))
        .await
        .map_err(|e| e.to_string())?;
    c.perform_actions(mouse().then(PointerAction::MoveToElement {
        element: canvas,
        duration: None,
        x: 0.0,
        y: 0.0,
    }))
    .await
    .map_err(|e| e.to_string())?;
    let shares = js(c, "return [...document.querySelectorAll('#readout tbody tr')].map(r => parseFloat(r.cells[4].textContent)).filter(x => x >= 0)").await?;
    let sum: f64 = shares
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_f64)
        .sum();
    ensure!(
        (sum - 100.0).abs() < 0.5,
        "shares {shares} do not add up to 100 %"
    );
    Ok(())
}

/// The viewpoint convention: a source at known x appears on the documented side of every view.
async fn viewpoint(c: &Client) -> R<()> {
    open_preset(c, "note-a").await?;
    // a light at stage right (+x), near the wall
    for (f, v) in [("x", "2.5"), ("y", "1.5"), ("z", "4")] {
        js(c, &format!("const e = document.querySelector('[data-item=\"s0\"] [data-f=\"{f}\"]'); e.value = '{v}'; e.dispatchEvent(new Event('input', {{bubbles: true}})); return 1")).await?;
    }
    idle(c).await?;
    // plan seen from above: +x to the LEFT of x = 0
    let (px, _) = view_point(c, "plan", 2.5, 4.0).await?;
    let (p0, _) = view_point(c, "plan", 0.0, 4.0).await?;
    let (_, yz5) = view_point(c, "plan", 0.0, 5.0).await?;
    let (_, yz0) = view_point(c, "plan", 0.0, 0.0).await?;
    ensure!(
        px < p0,
        "plan: x = +2.5 should be left of x = 0 ({px} vs {p0})"
    );
    ensure!(
        yz5 < yz0,
        "plan: the wall (z = 5) should be above the audience side (z = 0)"
    );
    // side view from stage left: +z to the right, y up
    let (sz4, sy) = view_point(c, "side", 4.0, 1.5).await?;
    let (sz0, sy0) = view_point(c, "side", 0.0, 0.0).await?;
    ensure!(sz4 > sz0 && sy < sy0, "side view: z to the right, y up");
    // the wall as the audience sees it: the bright spot of a light at +x is on the LEFT half of the image
    let side = js(c, "const s = window.scaenaLab.lastResponse.surfaces[0]; let best = 0, bi = 0; for (let i = 0; i < s.nx * s.ny; i++) { const y = s.rgb[3*i] + s.rgb[3*i+1] + s.rgb[3*i+2]; if (y > best) { best = y; bi = i; } } return [bi % s.nx, s.nx, s.u[0]]").await?;
    let (col, nx) = (side[0].as_f64().unwrap(), side[1].as_f64().unwrap());
    ensure!(
        col < nx / 2.0 && side[2].as_f64() == Some(-1.0),
        "wall: the light at +x should light the left of the image (column {col} of {nx}): {side}"
    );
    // and the read-out at the left edge of the image says x > 0
    let area = lab(c, "(() => { const r = document.getElementById('wall-canvas').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()").await?;
    let (l, t, h) = (
        area[0].as_f64().unwrap(),
        area[1].as_f64().unwrap(),
        area[3].as_f64().unwrap(),
    );
    c.perform_actions(to(mouse(), (l + 70.0, t + h / 2.0), 0))
        .await
        .map_err(|e| e.to_string())?;
    let r = js(c, "return document.querySelector('#readout b').textContent").await?;
    println!("read-out near the image's left edge: {r}");
    let x: f64 = r
        .as_str()
        .and_then(|s| s.split_whitespace().nth(2))
        .and_then(|s| s.parse().ok())
        .unwrap_or(f64::NAN);
    ensure!(
        x > 2.0,
        "the left of the wall image should be x ≈ +3 (stage right): {r}"
    );
    shot(c, "class-10-viewpoint.png").await?;
    Ok(())
}

/// Screenshots of every preset at 1280 × 720, 1400 × 900 and 900 px wide.
async fn every_preset(c: &Client) -> R<()> {
    for (w, h) in [(1280, 720), (1400, 900), (900, 800)] {
        viewport(c, w, h).await?;
        for p in scaena::presets::PRESETS {
            open_preset(c, p.name).await?;
            if w == 1280 {
                let out = outside(c, ONE_SCREEN).await?;
                ensure!(
                    out.is_empty(),
                    "{} at 1280 × 720: not in the screen: {out:?}",
                    p.name
                );
            }
            shot(c, &format!("class-preset-{}-{w}x{h}.png", p.name)).await?;
        }
    }
    viewport(c, 1280, 720).await
}

async fn all(c: &Client, url: &str) -> R<()> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;
    idle(c).await?;
    let steps: [(&str, _); 10] = [
        ("17.1 one screen", 0),
        ("17.2 drags stay put", 1),
        ("17.3 nothing lost", 2),
        ("17.4 picking", 3),
        ("17.5 reasons", 4),
        ("17.6 field feedback", 5),
        ("17.7 exports", 6),
        ("17.8 readable views", 7),
        ("17.9 small things", 8),
        ("viewpoint convention", 9),
    ];
    for (name, k) in steps {
        println!("— {name}");
        let r = match k {
            0 => one_screen(c).await,
            1 => drags_stay_put(c).await,
            2 => nothing_lost(c).await,
            3 => picking(c).await,
            4 => reasons(c).await,
            5 => field_feedback(c).await,
            6 => exports(c).await,
            7 => readable(c).await,
            8 => small_things(c).await,
            _ => viewpoint(c).await,
        };
        r.map_err(|e| format!("{name}: {e}"))?;
    }
    every_preset(c).await?;
    let errors = lab(c, "lab.jsErrors").await?;
    ensure!(errors == json!([]), "script errors: {errors}");
    Ok(())
}

#[test]
fn lab_for_a_class_in_headless_chromium() {
    if !enabled() {
        println!(
            "skipping the browser tests: they need {CHROMIUM} and {CHROMEDRIVER}; SCAENA_BROWSER_TESTS=1 makes them mandatory"
        );
        return;
    }
    let scene = scaena::scene::parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    run_served(
        scene,
        (1280, 720),
        DEADLINE,
        "class-99-failure.png",
        |c, url| Box::pin(all(c, url)),
    );
}
