//! The analysis of one render, repeated (development aid, for profiles):
//!
//! `cargo run --release -p scaena --example analyse_once -- note-b 800 400 64 20`
//!
//! Arguments: preset, width, height, sub-sources, how many times (the
//! median time is printed), and what to time: `analysis` (the default),
//! `csv`, `png` or `svg` (the figure, from a finished analysis).
mod common;

use scaena::illuminance::{Method, render};

fn main() {
    let args = common::Args::from_env();
    let Some(scene) = args.scene() else {
        return;
    };
    let r = render(&scene, Method::Fast, &|_| {});
    let what = args.text(5, "analysis");
    let exposure = scene.settings.exposure;
    let pngs = || -> Vec<Vec<u8>> {
        r.surfaces
            .iter()
            .filter_map(|sr| scaena::encode::surface_png(sr, exposure).ok())
            .collect()
    };
    let done = scaena::report::results::results(&scene, scaena::analysis::analyse(&scene, &r));
    let png_bytes = pngs();
    let runs = args.num(4, 1).max(1);
    let (median, ()) = common::median(runs, || match what.as_str() {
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
    });
    println!(
        "{what} {:.2} ms (median of {runs})",
        median.as_secs_f64() * 1e3
    );
}
