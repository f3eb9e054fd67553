//! Where the analysis spends its time, measure by measure (development
//! aid): `cargo run --release -p scaena --example analysis_time -- note-b 800 400 64`
//! (preset, width, height, sub-sources; those are the defaults).
// (Uses the scene of the shared arguments only, not their timing.)
#[allow(dead_code)]
mod common;

use std::time::Instant;

fn main() {
    let Some(scene) = common::Args::from_env().scene() else {
        return;
    };
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let sr = &r.surfaces[0];
    let surface = &scene.surfaces[0];
    let t = Instant::now();
    let tone = scaena::tonemap::Tonemapped {
        rgb: &sr.rgb,
        exposure: 1.0,
    };
    println!("tone {:?}", t.elapsed());
    let t = Instant::now();
    let per = scaena::analysis::shadows::per_source(&scene, surface, sr);
    println!("per_source {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::shadows::summarise(&scene, surface, sr, &per);
    println!("summarise {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::mixing::measure(&scene, surface, sr, &tone);
    println!("mixing {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::contrast::measure(&scene, sr);
    println!("contrast {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::contrast::clipping(&tone);
    println!("clipping {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::note::measure(&scene.criteria, sr, &tone);
    println!("note {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::analysis::geometry::explain(&scene, surface, &per);
    println!("geometry {:?}", t.elapsed());
    let t = Instant::now();
    let a = scaena::analysis::analyse(&scene, &r);
    println!("analyse total {:?}", t.elapsed());
    let t = Instant::now();
    let _ = scaena::figures::scene_figure(&scene, &r, &a, "x");
    println!("figure {:?}", t.elapsed());
}
