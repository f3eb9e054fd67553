//! The page's isolux contours (`web/view.js`, `contourSegmentsAll`: the
//! lines the false-colour view draws on every image of a drag), in real
//! headless Chromium against closed forms: on a linear ramp the line of
//! level L is straight at the ramp's value L, on a paraboloid its ends lie
//! on the circle of radius √L, every level of one pass equals the level
//! alone, levels in any order give the same lines (ascending levels take
//! the banded pass, others look at every cell: the same segments on hard
//! fields too), and a cell with a NaN corner (a light that sends nothing
//! there) gives none; the false-colour palette rounds as Math.round. Same harness as
//! `lab_page.rs`; runs when Chromium and ChromeDriver are installed
//! (`SCAENA_BROWSER_TESTS=1` makes a missing browser a failure).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::support::*;
use fantoccini::Client;
use scaena::scene::parse_toml;
use serde_json::Value;
use std::time::Duration;

const NOTE_B: &str = include_str!("../../../../scenes/note_b.toml");

/// Runs `body` (JavaScript with `m`, the page's view module) in the page.
async fn with_view(c: &Client, body: &str) -> R<Value> {
    js_async(c, &format!("const m = await import('/view.js'); {body}")).await
}

async fn contours(c: &Client, url: &str) -> R<()> {
    c.goto(url).await.map_err(|e| e.to_string())?;
    wait_ready(c).await?;

    // A ramp f = column index (pixel centres at c + 0.5): the line of
    // level 7.3 is the vertical x = 7.8, from the first row's centre to
    // the last's, one segment per cell row.
    let v = with_view(
        c,
        "const nx = 20, ny = 10, f = new Float32Array(nx * ny);
         for (let r = 0; r < ny; r++) for (let k = 0; k < nx; k++) f[r * nx + k] = k;
         const s = m.contourSegments(f, nx, ny, 7.3);
         let worst = 0, len = 0;
         for (let i = 0; i < s.length; i += 4) {
           worst = Math.max(worst, Math.abs(s[i] - 7.8), Math.abs(s[i + 2] - 7.8));
           len += Math.hypot(s[i + 2] - s[i], s[i + 3] - s[i + 1]);
         }
         return [s.length / 4, worst, len];",
    )
    .await?;
    ensure!(v[0] == 9, "ramp: {v}");
    ensure!(v[1].as_f64().unwrap() < 1e-5, "ramp: {v}");
    ensure!((v[2].as_f64().unwrap() - 9.0).abs() < 1e-5, "ramp: {v}");

    // A paraboloid f = |x − c|²: the ends of the line of level L lie on
    // the circle of radius √L (linear interpolation of a quadratic along a
    // cell's side of 1 is off by at most f''/8 = 1/4 in f, about 1/(8 √L)
    // across the circle; allowed twice that); the line closes.
    let v = with_view(
        c,
        "const nx = 40, ny = 30, cx = 19.7, cy = 14.2, f = new Float64Array(nx * ny);
         for (let r = 0; r < ny; r++) for (let k = 0; k < nx; k++) f[r * nx + k] = (k + 0.5 - cx) ** 2 + (r + 0.5 - cy) ** 2;
         const out = [];
         for (const L of [9, 49, 100]) {
           const s = m.contourSegments(f, nx, ny, L);
           let worst = 0; const ends = new Map();
           for (let i = 0; i < s.length; i += 2) {
             worst = Math.max(worst, Math.abs(Math.hypot(s[i] - cx, s[i + 1] - cy) - Math.sqrt(L)));
             const key = s[i].toFixed(6) + ',' + s[i + 1].toFixed(6);
             ends.set(key, (ends.get(key) || 0) + 1);
           }
           const open = [...ends.values()].filter((n) => n % 2 === 1).length;
           out.push([L, s.length / 4, worst, open]);
         }
         return out;",
    )
    .await?;
    for row in v.as_array().unwrap() {
        let l = row[0].as_f64().unwrap();
        ensure!(
            row[1].as_f64().unwrap() > 4.0 * l.sqrt(),
            "paraboloid: {row}"
        );
        ensure!(
            row[2].as_f64().unwrap() <= 0.25 / l.sqrt(),
            "paraboloid: {row}"
        );
        ensure!(row[3] == 0, "the line of level {l} does not close: {row}");
    }

    // Every level of one pass equals the level alone, in any order of the
    // levels; NaN corners give no line.
    let v = with_view(
        c,
        "const nx = 33, ny = 21, f = new Float32Array(nx * ny);
         for (let r = 0; r < ny; r++) for (let k = 0; k < nx; k++)
           f[r * nx + k] = Math.sin(k * 0.37) * Math.cos(r * 0.29) * 10 + k * 0.2;
         const levels = [-6, -2.5, 0, 1, 3.3, 8];
         const all = m.contourSegmentsAll(f, nx, ny, levels);
         const shuffled = [3.3, -6, 8, 0, -2.5, 1];
         const other = m.contourSegmentsAll(f, nx, ny, shuffled);
         const same = (a, b) => a.length === b.length && a.every((x, i) => x === b[i]);
         const alone = levels.every((L, k) => same(all[k], m.contourSegments(f, nx, ny, L)));
         const order = shuffled.every((L, k) => same(other[k], all[levels.indexOf(L)]));
         const counts = all.map((s) => s.length / 4);
         const g = new Float32Array(4 * 4).fill(NaN);
         g[0] = 0; g[1] = 1; g[4] = 0; g[5] = 1;
         const nan = m.contourSegments(g, 4, 4, 0.5).length / 4;
         return [alone, order, counts, nan];",
    )
    .await?;
    ensure!(
        v[0] == true,
        "a level in one pass differs from the level alone: {v}"
    );
    ensure!(
        v[1] == true,
        "the order of the levels changes the lines: {v}"
    );
    ensure!(
        v[2].as_array()
            .unwrap()
            .iter()
            .all(|n| n.as_f64().unwrap() > 0.0),
        "a level without a line: {v}"
    );
    ensure!(v[3] == 1, "only the one cell without NaN has a line: {v}");

    // Ascending levels take the banded pass (a cell is looked at only when
    // its corners lie in different bands), other orders look at every
    // cell: the same segments on hard fields — NaN, ±∞, −0 and values
    // exactly on a level. And the false-colour palette's rounding
    // (`roundHalfUp`) is Math.round's, just below and at every half.
    let v = with_view(
        c,
        "let seed = 11; const rnd = () => ((seed = (seed * 1103515245 + 12345) >>> 0) / 2 ** 32);
         let cases = 0, differ = 0, segs = 0;
         for (let t = 0; t < 300; t++) {
           const nx = 2 + Math.floor(rnd() * 30), ny = 2 + Math.floor(rnd() * 20);
           const levels = [...new Set(Array.from({ length: 1 + Math.floor(rnd() * 6) }, () => Math.round(rnd() * 10) / 2 - 1))].sort((a, b) => a - b);
           const f = new Float32Array(nx * ny);
           for (let i = 0; i < f.length; i++) {
             const u = rnd();
             f[i] = u < 0.05 ? NaN : u < 0.08 ? Infinity : u < 0.1 ? -Infinity : u < 0.3 ? levels[Math.floor(rnd() * levels.length)] : u < 0.35 ? -0 : rnd() * 6 - 1.5;
           }
           const banded = m.contourSegmentsAll(f, nx, ny, levels);
           const rev = [...levels].reverse();
           const every = levels.length > 1 ? m.contourSegmentsAll(f, nx, ny, rev).reverse() : levels.map((L) => m.contourSegmentsAll(f, nx, ny, [L, L - 1])[0]);
           cases++;
           segs += banded.reduce((n, s) => n + s.length / 4, 0);
           if (JSON.stringify(banded) !== JSON.stringify(every)) differ++;
         }
         const below = (x) => { const a = new Float64Array([x]); const b = new BigInt64Array(a.buffer); b[0] -= 1n; return a[0]; };
         let rounding = 0, wrong = 0;
         for (let k = 0; k <= 256; k++) for (const h of [k, k + 0.5]) { let y = h; for (let j = 0; j < 40 && y > 0; j++, y = below(y)) { rounding++; if (m.roundHalfUp(y) !== Math.round(y)) wrong++; } }
         return [cases, differ, segs, rounding, wrong];",
    )
    .await?;
    ensure!(
        v[1] == 0 && v[2].as_f64().unwrap() > 1000.0,
        "the banded pass differs from looking at every cell: {v}"
    );
    ensure!(
        v[3].as_f64().unwrap() > 10_000.0 && v[4] == 0,
        "roundHalfUp differs from Math.round: {v}"
    );
    Ok(())
}

#[test]
fn the_pages_isolux_lines_match_closed_forms_in_headless_chromium() {
    if !enabled() {
        println!(
            "skipping the browser tests: they need {CHROMIUM} and {CHROMEDRIVER}; SCAENA_BROWSER_TESTS=1 makes them mandatory"
        );
        return;
    }
    let scene = parse_toml(NOTE_B).unwrap();
    run_served(
        scene,
        (1280, 900),
        Duration::from_secs(180),
        "view-99-failure.png",
        |c, url| Box::pin(contours(c, url)),
    );
}
