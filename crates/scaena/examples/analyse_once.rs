//! The analysis of one render, repeated (development aid, for profiles):
//!
//! `cargo run --release -p scaena --example analyse_once -- note-b 800 400 64 20`
//!
//! Arguments: preset, width, height, sub-sources, how many times (the
//! median time is printed), and what to time: `analysis` (the default),
//! `csv`, `png` or `svg` (the figure, from a finished analysis).
use scaena::illuminance::{Method, render};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let num = |i: usize, d: u64| arg(i, "").parse::<u64>().unwrap_or(d);
    let Some(p) = scaena::presets::find(&arg(0, "note-b")) else {
        eprintln!("unknown preset; try {}", scaena::presets::names());
        return;
    };
    let Ok(mut file) = scaena::scene::parse_toml(p.toml) else {
        return;
    };
    file.apply_overrides(Some((num(1, 800), num(2, 400))), Some(num(3, 64)));
    let Ok(scene) = scaena::scene::resolve_scene(&file, &scaena::scene::NoFiles) else {
        return;
    };
    let r = render(&scene, Method::Fast, &|_| {});
    let what = arg(5, "analysis");
    let exposure = scene.settings.exposure;
    let pngs = || -> Vec<Vec<u8>> {
        r.surfaces
            .iter()
            .filter_map(|sr| scaena::encode::surface_png(sr, exposure).ok())
            .collect()
    };
    let done = scaena::report::results::results(&scene, scaena::analysis::analyse(&scene, &r));
    let png_bytes = pngs();
    let mut times = Vec::new();
    for _ in 0..num(4, 1).max(1) {
        let t = std::time::Instant::now();
        match what.as_str() {
            "csv" => {
                for sr in &r.surfaces {
                    let surface = &scene.surfaces[sr.surface];
                    let _ = scaena::encode::write_surface_csv(surface, sr, &mut std::io::sink());
                }
            }
            "png" => {
                std::hint::black_box(pngs());
            }
            "svg" => {
                std::hint::black_box(scaena::figures::scene_figure_with_pngs(
                    &scene,
                    &r,
                    &done.analysis,
                    &scene.name,
                    &png_bytes,
                ));
            }
            _ => {
                std::hint::black_box(scaena::analysis::analyse(&scene, &r));
            }
        }
        times.push(t.elapsed());
    }
    times.sort();
    let median = times[times.len() / 2].as_secs_f64() * 1e3;
    println!("{what} {median:.2} ms (median of {})", times.len());
}
