//! How long the Lab's engine takes for one image of a drag, natively: the
//! same functions the page's WebAssembly module runs (`handle`, whole
//! frames, the kept layers), on note-b with its key light dragged across
//! the stage, so that the module's own time in the page (or in Node,
//! `crates/scaena-wasm/bench/frame_time.mjs`) can be set against it.
//!
//! ```sh
//! RAYON_NUM_THREADS=1 cargo run --release -p scaena-wasm --example frame_time -- 400 200 16
//! ```
//!
//! Prints the median of 60 frames for: the whole request as the page sends
//! it, a frame that renders every layer, and the steps of a drag frame
//! (reading and resolving the scene, rendering the key light's layer and
//! compositing, tonemapping; the rest is writing the answer).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::{NoFiles, parse_json, parse_toml, resolve_scene};
use scaena_wasm::{Op, handle, render_cached};
use serde_json::json;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("W H N: numbers"))
        .collect();
    let (w, h, n) = match args[..] {
        [w, h, n] => (w, h, n),
        [] => (400, 200, 16),
        _ => panic!("usage: frame_time [W H N]"),
    };
    let mut f = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    f.apply_overrides(Some((w, h)), Some(n));
    let mut v = serde_json::to_value(&f).unwrap();
    let frames = 60;
    let at = |k: usize| -1.5 + 3.0 * k as f64 / frames as f64;
    let ms = |t: Instant| t.elapsed().as_secs_f64() * 1e3;
    let (mut whole, mut cold, mut read, mut layers, mut tone) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for k in 0..frames {
        v["source"][0]["position_m"][0] = json!(at(k));
        let text = v.to_string();
        // the request as the page sends it (the module keeps the other layers)
        let req = format!(r#"{{"scene":{text},"whole":true,"mirror":true}}"#);
        let t = Instant::now();
        let out = handle(Op::Render, req.as_bytes()).unwrap();
        whole.push(ms(t));
        assert!(!out.is_empty());
        // its steps
        let t = Instant::now();
        let scene = resolve_scene(&parse_json(&text).unwrap(), &NoFiles).unwrap();
        read.push(ms(t));
        let t = Instant::now();
        let (r, _) = render_cached(&scene, last.as_mut().map(|(s, r)| (&*s, r))).unwrap();
        layers.push(ms(t));
        let t = Instant::now();
        for sr in &r.surfaces {
            let tm = scaena::tonemap::tonemap_rgb(&sr.rgb, scene.settings.exposure);
            std::hint::black_box(scaena::tonemap::to_srgb8(&tm));
        }
        tone.push(ms(t));
        // every layer, nothing kept
        let t = Instant::now();
        std::hint::black_box(render_cached(&scene, None).unwrap());
        cold.push(ms(t));
        last = Some((scene, r));
    }
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all cores".into());
    println!(
        "note-b {w} x {h} x {n}, key light dragged, {frames} frames, median (threads: {threads}):"
    );
    println!(
        "  drag frame as the page asks for it (handle, whole, mirrored): {:.2} ms",
        median(whole)
    );
    println!(
        "    reading and resolving the scene:                           {:.2} ms",
        median(read)
    );
    println!(
        "    the key light's layer + the composite (others kept):       {:.2} ms",
        median(layers)
    );
    println!(
        "    tonemap and sRGB:                                          {:.2} ms",
        median(tone)
    );
    println!(
        "  a frame with every layer rendered (nothing kept):            {:.2} ms",
        median(cold)
    );
}
