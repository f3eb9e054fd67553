//! Rendering and analysing small scenes: no panic, finite results. The
//! scene is a TOML file; its sizes are capped here (resolution, sub-sources,
//! solids, sources) so that each run takes milliseconds.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scaena::illuminance::Method;
use scaena::scene::Emitter;
use scaena_fuzz_common::OneProfile;

#[path = "common.rs"]
mod scaena_fuzz_common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut file) = scaena::scene::parse_toml(text) else {
        return;
    };
    file.apply_overrides(Some((24, 12)), Some(8));
    let Ok(scene) = scaena::scene::resolve_scene(&file, &OneProfile) else {
        return;
    };
    let pixels: usize = scene.surfaces.iter().map(|s| s.pixel_count()).sum();
    let solids: usize = scene.occluders.iter().map(|o| o.shapes.len()).sum();
    let samples: usize = scene
        .sources
        .iter()
        .map(|s| match s.emitter {
            Emitter::Point => 1,
            _ => s.emitter.subsources(),
        })
        .sum();
    if pixels > 4096 || solids > 32 || scene.sources.len() > 8 || samples > 64 {
        return;
    }
    let render = scaena::illuminance::render(&scene, Method::Fast, &|_| {});
    for s in &render.surfaces {
        assert!(s.rgb.iter().all(|x| x.is_finite()), "non-finite pixel");
    }
    let analysis = scaena::analysis::analyse(&scene, &render);
    let results = scaena::report::results::results(&scene, analysis);
    assert!(serde_json::to_string(&results).is_ok());
});
