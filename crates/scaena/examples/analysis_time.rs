//! Where the analysis spends its time (development aid):
//! `cargo run --release -p scaena --example analysis_time`
use std::time::Instant;
fn main() {
    let Some(p) = scaena::presets::find("note-b") else {
        return;
    };
    let Ok(mut file) = scaena::scene::parse_toml(p.toml) else {
        return;
    };
    file.apply_overrides(Some((800, 400)), Some(64));
    let Ok(scene) = scaena::scene::resolve_scene(&file, &scaena::scene::NoFiles) else {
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
