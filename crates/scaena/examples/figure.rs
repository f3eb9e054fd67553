//! Render a preset and write its figure (development aid):
//! `cargo run --release -p scaena --example figure -- PRESET OUT.svg`
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(name), Some(out)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: figure PRESET OUT.svg");
        std::process::exit(2);
    };
    let Some(p) = scaena::presets::find(name) else {
        eprintln!("unknown preset {name}");
        std::process::exit(2);
    };
    let scene = match scaena::presets::load(p) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let a = scaena::analysis::analyse(&scene, &r);
    let svg = scaena::figures::scene_figure(&scene, &r, &a, &scene.name);
    if let Err(e) = std::fs::write(out, svg) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    for s in &a.surfaces {
        println!(
            "{}: E min {:.2} avg {:.2} max {:.2}; shadows {:?}; mixing {}; clipping {:?}",
            s.surface,
            s.illuminance.min,
            s.illuminance.avg,
            s.illuminance.max,
            s.shadows.sources_casting_shadows,
            s.colour_mixing.detected,
            s.clipping.flagged
        );
    }
    println!(
        "verdict physical {} {:?}",
        a.verdict.physical.m1, a.verdict.physical.paths
    );
}
