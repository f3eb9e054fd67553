//! How long an audience view takes (development aid; prints the figures
//! docs/PERFORMANCE.md quotes):
//!
//! `cargo run --release -p scaena --example audience_view_time -- 640 360 3`
//!
//! Arguments: camera width, height and how many renders (the median is
//! printed). Renders the shipped `scenes/fog_beams.toml` (three spots in
//! haze, 64 nodes per source per ray) and the same scene in clear air,
//! with every camera at the given size, on all threads and on one.
#[allow(dead_code)] // Args::scene: this example builds its own scene
mod common;

use scaena::scene::{NoFiles, parse_toml, resolve_scene};

const FOG: &str = include_str!("../../../scenes/fog_beams.toml");

fn main() {
    let args = common::Args::from_env();
    let (w, h, runs) = (args.num(0, 640), args.num(1, 360), args.num(2, 3));
    let Ok(mut file) = parse_toml(FOG) else {
        eprintln!("fog_beams.toml does not parse");
        return;
    };
    for c in &mut file.cameras {
        c.resolution = [w, h];
    }
    let fog = match resolve_scene(&file, &NoFiles) {
        Ok(s) => s,
        Err(e) => return eprintln!("{e}"),
    };
    let mut clear = fog.clone();
    clear.medium = None;
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build();
    for (what, scene) in [("haze", &fog), ("clear air", &clear)] {
        let (all, _) = common::median(runs, || scaena::view::render_view(scene, 0, &|_| {}));
        let single = one.as_ref().map(|pool| {
            pool.install(|| common::median(runs, || scaena::view::render_view(scene, 0, &|_| {})).0)
        });
        println!(
            "fog-beams {w} x {h}, {what}: {:.3} s on {} threads, {} on one (median of {runs})",
            all.as_secs_f64(),
            rayon::current_num_threads(),
            single.map_or("-".into(), |d| format!("{:.3} s", d.as_secs_f64()))
        );
    }
}
