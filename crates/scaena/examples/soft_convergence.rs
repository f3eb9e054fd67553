//! The error of a soft disc's visibility against time: the note's
//! sub-sources (16, 64, 256, 1024, 4096) and the converged sampling, on
//! scenario B's wall at 800 × 400 (both soft lights), fast method, all
//! threads. Errors are against the converged sampling, over the pixels in
//! a penumbra (0.001 < v < 0.999 in either); times are the median of 7
//! renders. The ratio to 16 sub-sources is the ratio of two medians over
//! five rounds that take 16 sub-sources and the converged sampling in
//! turns, after a warm-up of each.
//! With `panel`, both soft lights become square panels of the same size
//! aimed at the person (`type = "panel"`, a Lambertian rectangle) and the
//! converged sampling is the converged panel (`illuminance/panel.rs`).
//! The figures for docs/PERFORMANCE.md:
//!
//! `cargo run --release -p scaena --example soft_convergence [-- W H] [panel]`

#[allow(dead_code)] // common::converged only: this example builds its own scene
mod common;

use scaena::illuminance::{Method, Render, render_with};
use scaena::scene::{NoFiles, Scene, parse_toml, resolve_scene};
use std::time::Instant;

fn scene(w: u64, h: u64, subsources: Option<u64>, panels: bool) -> Scene {
    let p = scaena::presets::find("note-b").expect("note-b");
    let mut f = parse_toml(p.toml).expect("note-b parses");
    f.apply_overrides(Some((w, h)), subsources);
    if panels {
        for s in &mut f.sources {
            if s.kind.as_deref() == Some("soft") {
                s.kind = Some("panel".into());
                let d = s.diameter_m.take().expect("a soft light's diameter");
                s.panel_size_m = Some([d, d]);
                s.aim_at_m = Some([0.0, 1.2, 2.5]);
            }
        }
    }
    if subsources.is_none() {
        common::converged(&mut f);
    }
    resolve_scene(&f, &NoFiles).expect("note-b resolves")
}

/// One render, untimed: the threads started and the memory touched.
fn warm(s: &Scene) -> Render {
    render_with(s, Method::Fast, true, &|_| {})
}

fn timed(s: &Scene) -> (f64, Render) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..7 {
        let t = Instant::now();
        let r = render_with(s, Method::Fast, true, &|_| {});
        times.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], last.expect("rendered"))
}

fn main() {
    let panels = std::env::args().any(|a| a == "panel");
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (w, h) = (
        args.first().copied().unwrap_or(800),
        args.get(1).copied().unwrap_or(400),
    );
    // The ratio that matters, 16 sub-sources against converged, from
    // renders taken in turns after a warm-up of each (so that neither
    // pays for the threads' start or a quieter moment of the machine).
    let (s16, s_conv) = (scene(w, h, Some(16), panels), scene(w, h, None, panels));
    let _ = (warm(&s16), warm(&s_conv));
    let (mut t16s, mut convs) = (Vec::new(), Vec::new());
    let mut conv = None;
    for _ in 0..5 {
        t16s.push(timed(&s16).0);
        let (t, r) = timed(&s_conv);
        convs.push(t);
        conv = Some(r);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (t16, t_conv) = (median(&mut t16s), median(&mut convs));
    let conv = conv.expect("rendered");
    println!(
        "note-b wall {w} x {h}, key and fill{}; errors against the converged sampling over its penumbra",
        if panels { " as square panels" } else { "" }
    );
    println!("| sampling | fast ms | × 16 sub-sources | max error | 99th percentile | mean |");
    println!("|---|---:|---:|---:|---:|---:|");
    let row = |name: String, t: f64, r: &Render| {
        let mut errs = Vec::new();
        for (a, b) in conv.surfaces[0].layers.iter().zip(&r.surfaces[0].layers) {
            for (x, y) in a.visibility.iter().zip(&b.visibility) {
                let pen = |v: f32| v > 0.001 && v < 0.999;
                if pen(*x) || pen(*y) {
                    errs.push(f64::from((x - y).abs()));
                }
            }
        }
        errs.sort_by(f64::total_cmp);
        let n = errs.len().max(1);
        let max = errs.last().copied().unwrap_or(0.0);
        let p99 = errs.get(n * 99 / 100).copied().unwrap_or(max);
        let mean = errs.iter().sum::<f64>() / n as f64;
        println!(
            "| {name} | {t:.1} | {:.2} | {max:.4} | {p99:.4} | {mean:.5} |",
            t / t16
        );
    };
    for n in [16u64, 64, 256, 1024, 4096] {
        let (t, r) = timed(&scene(w, h, Some(n), panels));
        row(format!("note, {n} sub-sources"), t, &r);
    }
    row("converged".into(), t_conv, &conv);
}
