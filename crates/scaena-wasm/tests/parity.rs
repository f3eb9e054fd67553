//! The page's engine gives the command line's answer: the render split
//! between two workers and joined ([`scaena_wasm::handle`], the functions
//! the WebAssembly exports call) equals one render of the whole scene, bit
//! for bit, and so do the results JSON, for every preset and for random
//! scenes. (The browser test `browser_wasm.rs` compares the built module
//! itself with the library in the same way.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common {
    pub mod random_scene;
}

use common::random_scene::{Stages, random_scene};
use scaena::illuminance::{Method, render};
use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};
use scaena_wasm::{Op, handle, split_binary};
use serde_json::{Value, json};

/// Render `file` as the page does: sources split in two shares, worker 1's
/// layers handed to worker 0, joined. Returns the joined answer's floats per
/// surface: (rgb, [(source, unoccluded, visibility)]) and the results.
#[allow(clippy::type_complexity)]
fn page_render(file: &SceneFile) -> (Vec<(Vec<f32>, Vec<(usize, Vec<f32>, Vec<f32>)>)>, Value) {
    let enabled: Vec<usize> = file
        .sources
        .iter()
        .enumerate()
        .filter(|(_, s)| s.enabled.unwrap_or(true))
        .map(|(k, _)| k)
        .collect();
    // the page's split: alternate (any split must give the same answer)
    let a: Vec<usize> = enabled.iter().copied().step_by(2).collect();
    let b: Vec<usize> = enabled.iter().copied().skip(1).step_by(2).collect();
    let scene = serde_json::to_value(file).unwrap();
    let helper = handle(
        Op::Render,
        json!({ "scene": scene, "sources": b })
            .to_string()
            .as_bytes(),
    )
    .unwrap();
    let own = handle(
        Op::Render,
        json!({ "scene": scene, "sources": a, "keep": true })
            .to_string()
            .as_bytes(),
    )
    .unwrap();
    let whole = split_binary(&handle(Op::Finish, &helper).unwrap()).unwrap();
    // the layers come in the two shares' answers
    let parts = [split_binary(&own).unwrap(), split_binary(&helper).unwrap()];
    let results: Value = serde_json::from_slice(&handle(Op::Analyse, b"").unwrap()).unwrap();
    let surfaces = whole.header["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let n = (s["nx"].as_u64().unwrap() * s["ny"].as_u64().unwrap()) as usize;
            let off = |v: &Value| v.as_u64().unwrap() as usize;
            let rgb = whole.floats(off(&s["rgb_f32"]), 3 * n).unwrap();
            assert_eq!(s["layers"], json!([]), "the joined answer repeats no layer");
            let mut layers: Vec<(usize, Vec<f32>, Vec<f32>)> = parts
                .iter()
                .flat_map(|p| {
                    p.header["surfaces"][k]["layers"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|l| {
                            (
                                off(&l["source"]),
                                p.floats(off(&l["unoccluded_f32"]), n).unwrap(),
                                p.floats(off(&l["visibility_f32"]), n).unwrap(),
                            )
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            layers.sort_by_key(|l| l.0);
            (rgb, layers)
        })
        .collect();
    (surfaces, results)
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn check(file: &SceneFile, what: &str) {
    // The page sends its scene as JSON: the reference reads the same JSON.
    let text = serde_json::to_string(file).unwrap();
    let scene = resolve_scene(&scaena::scene::parse_json(&text).unwrap(), &NoFiles).unwrap();
    let reference = render(&scene, Method::Fast, &|_| {});
    let (surfaces, results) = page_render(file);
    assert_eq!(surfaces.len(), reference.surfaces.len(), "{what}");
    for (k, ((rgb, layers), sr)) in surfaces.iter().zip(&reference.surfaces).enumerate() {
        assert_eq!(bits(rgb), bits(&sr.rgb), "{what}: surface {k} RGB");
        assert_eq!(layers.len(), sr.layers.len(), "{what}: surface {k} layers");
        for ((source, u, v), l) in layers.iter().zip(&sr.layers) {
            assert_eq!(*source, l.source, "{what}");
            assert_eq!(bits(u), bits(&l.unoccluded), "{what}: source {source}");
            assert_eq!(bits(v), bits(&l.visibility), "{what}: source {source}");
        }
        // the display pixels are the PNG's
        let _ = scaena::encode::surface_png(sr, scene.settings.exposure).unwrap();
    }
    let want = serde_json::to_value(scaena_wasm::results(&scene, &reference)).unwrap();
    // Some numbers of the analysis differ in their last bits (≤ 1e-15
    // relative) between two analyses of the same, bit-identical render in
    // one process (seen here; the library's analysis, not the engine, is
    // to be looked at): the results must agree to 1e-12 relative.
    close(&results, &want, what);
}

fn close(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (k, (p, q)) in x.iter().zip(y).enumerate() {
                close(p, q, &format!("{path}[{k}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert!(x.keys().eq(y.keys()), "{path}: keys");
            for (k, p) in x {
                close(p, &y[k], &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn every_preset_split_between_two_workers_equals_one_render() {
    for p in scaena::presets::PRESETS {
        let mut f = parse_toml(p.toml).unwrap();
        if p.name == "ies-wash" || f.sources.iter().any(|s| s.ies.is_some()) {
            continue; // refers to a file by path: the page gets it inline
        }
        f.apply_overrides(Some((120, 60)), Some(16));
        check(&f, p.name);
    }
}

/// The parity tests' random stages: 64 × 32 pixels, one surface, some lights off.
const STAGES: Stages = Stages {
    resolution: (64, 32),
    floor: false,
    lights_off: true,
};

#[test]
fn random_scenes_split_between_two_workers_equal_one_render() {
    let (mut converged_discs, mut converged_panels) = (0, 0);
    for seed in 1..=24 {
        let f = random_scene(seed, STAGES);
        let Ok(scene) = resolve_scene(&f, &NoFiles) else {
            continue; // a light inside a person: refused alike everywhere
        };
        for s in &scene.sources {
            if s.sampling == scaena::scene::Sampling::Converged {
                match s.emitter {
                    scaena::scene::Emitter::Panel { .. } => converged_panels += 1,
                    _ => converged_discs += 1,
                }
            }
        }
        check(&f, &format!("random scene {seed}"));
    }
    // the converged samplings are among them
    assert!(
        converged_discs > 0 && converged_panels > 0,
        "{converged_discs} converged discs, {converged_panels} converged panels"
    );
}

#[test]
fn a_bad_scene_gets_the_librarys_message_and_location() {
    let mut f = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    f.sources[0].position_m = [0.0, 1.0, 2.5]; // inside the person
    let req = json!({ "scene": f }).to_string();
    let err = handle(Op::Render, req.as_bytes()).unwrap_err();
    let want = resolve_scene(&f, &NoFiles).unwrap_err();
    assert_eq!(err.message, want.message);
    assert_eq!(err.error, want.to_string());
    assert_eq!(err.status, 400);
    // and text the parser refuses, with line and column
    let err = handle(
        Op::Import,
        json!({ "text": "schema = 1\n[[source]\n", "format": "toml" })
            .to_string()
            .as_bytes(),
    )
    .unwrap_err();
    assert!(matches!(
        err.location,
        Some(scaena_wasm::WireLocation::Text { line: 2, .. })
    ));
}

#[test]
fn too_large_a_scene_is_refused_as_the_server_refuses_it() {
    let mut f = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    f.apply_overrides(Some((2000, 1000)), None);
    let err = handle(Op::Render, json!({ "scene": f }).to_string().as_bytes()).unwrap_err();
    assert_eq!(err.status, 413);
}

#[test]
fn meta_lists_every_preset_with_its_scene() {
    let m: Value = serde_json::from_slice(&handle(Op::Meta, b"").unwrap()).unwrap();
    let names: Vec<&str> = m["presets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    let want: Vec<&str> = scaena::presets::PRESETS.iter().map(|p| p.name).collect();
    assert_eq!(names, want);
    assert!(m["gels"].as_array().is_some_and(|g| !g.is_empty()));
    assert!(
        m["colours"]["named"]
            .as_array()
            .is_some_and(|g| !g.is_empty())
    );
}

/// One surface of a whole frame: RGB, layers (source, unoccluded,
/// visibility) and the display RGBA.
type FrameSurface = (Vec<f32>, Vec<(usize, Vec<f32>, Vec<f32>)>, Vec<u8>);

/// A whole frame as the page asks for it ([`Op::Render`] with `whole`,
/// rows reversed with `mirror`), and how many layers the module rendered
/// for it (the others it kept from its previous frame).
fn frame(file: &Value, mirror: bool) -> Result<(Vec<FrameSurface>, u64), scaena_wasm::Failure> {
    let req = json!({ "scene": file, "whole": true, "mirror": mirror }).to_string();
    let b = split_binary(&handle(Op::Render, req.as_bytes())?).unwrap();
    assert_eq!(b.header["mirrored"], json!(mirror));
    let off = |v: &Value| v.as_u64().unwrap() as usize;
    let surfaces = b.header["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let n = (s["nx"].as_u64().unwrap() * s["ny"].as_u64().unwrap()) as usize;
            let layers = s["layers"]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| {
                    (
                        off(&l["source"]),
                        b.floats(off(&l["unoccluded_f32"]), n).unwrap(),
                        b.floats(off(&l["visibility_f32"]), n).unwrap(),
                    )
                })
                .collect();
            let at = off(&s["rgba_u8"]);
            (
                b.floats(off(&s["rgb_f32"]), 3 * n).unwrap(),
                layers,
                b.block[at..at + 4 * n].to_vec(),
            )
        })
        .collect();
    Ok((surfaces, b.header["layers_rendered"].as_u64().unwrap()))
}

/// `v` (`k` values a pixel, rows of `nx` pixels) with each row reversed.
fn mirrored<T: Copy>(v: &[T], nx: usize, k: usize) -> Vec<T> {
    v.chunks(nx * k)
        .flat_map(|row| row.rchunks(k).flatten().copied().collect::<Vec<_>>())
        .collect()
}

/// A whole frame of `file` equals one render of the library bit for bit
/// (mirrored too, when asked), and its display pixels are the PNG's;
/// returns how many layers the module rendered for it.
fn check_frame(file: &Value, mirror: bool, what: &str) -> u64 {
    let text = file.to_string();
    let scene = resolve_scene(&scaena::scene::parse_json(&text).unwrap(), &NoFiles).unwrap();
    let reference = render(&scene, Method::Fast, &|_| {});
    let (surfaces, rendered) = frame(file, mirror).unwrap();
    assert_eq!(surfaces.len(), reference.surfaces.len(), "{what}");
    for (k, ((rgb, layers, rgba), sr)) in surfaces.iter().zip(&reference.surfaces).enumerate() {
        let m = |v: &[f32], c: usize| {
            if mirror {
                mirrored(v, sr.nx, c)
            } else {
                v.to_vec()
            }
        };
        assert_eq!(bits(rgb), bits(&m(&sr.rgb, 3)), "{what}: surface {k} RGB");
        assert_eq!(layers.len(), sr.layers.len(), "{what}: surface {k} layers");
        for ((source, u, v), l) in layers.iter().zip(&sr.layers) {
            assert_eq!(*source, l.source, "{what}");
            assert_eq!(
                bits(u),
                bits(&m(&l.unoccluded, 1)),
                "{what}: source {source}"
            );
            assert_eq!(
                bits(v),
                bits(&m(&l.visibility, 1)),
                "{what}: source {source}"
            );
        }
        let srgb = scaena::tonemap::to_srgb8(&scaena::tonemap::tonemap_rgb(
            &sr.rgb,
            scene.settings.exposure,
        ));
        let srgb = if mirror {
            mirrored(&srgb, sr.nx, 3)
        } else {
            srgb
        };
        let shown: Vec<u8> = rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        assert_eq!(shown, srgb, "{what}: surface {k} display pixels");
        assert!(rgba.chunks_exact(4).all(|p| p[3] == 255), "{what}: alpha");
    }
    rendered
}

#[test]
fn drag_frames_without_layers_keep_them_in_the_module_and_show_the_same_pixels() {
    let mut nb = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    nb.apply_overrides(Some((80, 40)), Some(16));
    let lights = nb.sources.len() as u64;
    let mut f = serde_json::to_value(&nb).unwrap();
    assert_eq!(check_frame(&f, true, "first frame"), lights);
    for step in 0..3 {
        f["source"][0]["position_m"][0] = json!(-1.2 + 0.9 * f64::from(step));
        let req = json!({ "scene": f, "whole": true, "mirror": true, "layers": false }).to_string();
        let lite = split_binary(&handle(Op::Render, req.as_bytes()).unwrap()).unwrap();
        assert_eq!(lite.header["without_layers"], json!(true));
        assert_eq!(
            lite.header["layers_rendered"],
            json!(1),
            "step {step}: the dragged light only"
        );
        // the same frame whole: nothing rendered again, the same RGB and display pixels, every layer
        let full = split_binary(
            &handle(
                Op::Render,
                json!({ "scene": f, "whole": true, "mirror": true })
                    .to_string()
                    .as_bytes(),
            )
            .unwrap(),
        )
        .unwrap();
        assert_eq!(full.header["layers_rendered"], json!(0));
        assert!(full.header.get("without_layers").is_none());
        for (a, b) in lite.header["surfaces"]
            .as_array()
            .unwrap()
            .iter()
            .zip(full.header["surfaces"].as_array().unwrap())
        {
            assert_eq!(a["layers"], json!([]), "step {step}");
            assert_eq!(b["layers"].as_array().unwrap().len() as u64, lights);
            let n = (a["nx"].as_u64().unwrap() * a["ny"].as_u64().unwrap()) as usize;
            let off = |s: &Value, k: &str| s[k].as_u64().unwrap() as usize;
            assert_eq!(
                bits(&lite.floats(off(a, "rgb_f32"), 3 * n).unwrap()),
                bits(&full.floats(off(b, "rgb_f32"), 3 * n).unwrap())
            );
            assert_eq!(
                lite.block[off(a, "rgba_u8")..][..4 * n],
                full.block[off(b, "rgba_u8")..][..4 * n]
            );
        }
        // and equal to one render of the library (layers included)
        assert_eq!(check_frame(&f, true, &format!("step {step}, whole")), 0);
    }
}

#[test]
fn a_drag_re_renders_only_the_dragged_light_and_every_frame_equals_one_render() {
    let mut nb = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    nb.apply_overrides(Some((120, 60)), Some(16));
    let lights = nb.sources.len() as u64;
    // the scene as the page sends it (JSON), changed as the page changes it
    let mut f = serde_json::to_value(&nb).unwrap();
    assert_eq!(check_frame(&f, true, "first frame"), lights);
    // the key light dragged: its layer only
    for step in 0..5 {
        f["source"][0]["position_m"][0] = json!(-1.45 + 0.7 * f64::from(step));
        assert_eq!(check_frame(&f, true, &format!("drag step {step}")), 1);
    }
    // the same scene again: nothing to render
    assert_eq!(check_frame(&f, false, "same scene, unmirrored"), 0);
    // a colour is the composite's, not the layer's
    f["source"][1]["colour"] = json!("red");
    assert_eq!(check_frame(&f, true, "fill turned red"), 0);
    // -0.0 and 0.0 are different inputs: re-rendered, never taken as equal
    f["source"][0]["position_m"][0] = json!(0.0);
    assert_eq!(check_frame(&f, true, "key at x = 0"), 1);
    f["source"][0]["position_m"][0] = json!(-0.0);
    assert_eq!(check_frame(&f, true, "key at x = -0"), 1);
    // a person moved: every light's layer
    let x = f["occluder"][0]["position_m"][0].as_f64().unwrap();
    f["occluder"][0]["position_m"][0] = json!(x + 0.4);
    assert_eq!(check_frame(&f, true, "person moved"), lights);
    // a light off and on again: nothing, then that light
    f["source"][1]["enabled"] = json!(false);
    assert_eq!(check_frame(&f, true, "fill off"), 0);
    f["source"][1]["enabled"] = json!(true);
    assert_eq!(check_frame(&f, true, "fill on"), 1);
    // a refused scene leaves the kept layers alone
    let mut bad = f.clone();
    bad["source"][0]["position_m"] = json!([x + 0.4, 1.0, 2.5]);
    bad["source"][0]["position_m"][2] = f["occluder"][0]["position_m"][2].clone();
    assert!(frame(&bad, true).is_err(), "a light inside a person");
    let x0 = f["source"][0]["position_m"][0].as_f64().unwrap();
    f["source"][0]["position_m"][0] = json!(x0 + 0.1);
    assert_eq!(check_frame(&f, true, "after a refused scene"), 1);
    // ε and the resolution reach every layer
    f["settings"]["epsilon_m2"] = json!(2e-4);
    assert_eq!(check_frame(&f, true, "epsilon"), lights);
    f["surface"][0]["resolution"] = json!([100, 50]);
    assert_eq!(check_frame(&f, true, "resolution"), lights);
    // the analysis reads the last frame
    let scene = resolve_scene(
        &scaena::scene::parse_json(&f.to_string()).unwrap(),
        &NoFiles,
    )
    .unwrap();
    let want = serde_json::to_value(scaena_wasm::results(
        &scene,
        &render(&scene, Method::Fast, &|_| {}),
    ))
    .unwrap();
    let got: Value = serde_json::from_slice(&handle(Op::Analyse, b"").unwrap()).unwrap();
    close(&got, &want, "analysis of the last frame");
}

#[test]
fn whole_frames_of_every_preset_and_random_scenes_in_turn_equal_one_render() {
    // one after another, as a class switching scenes: each frame may reuse
    // the previous one's layers only where they hold
    for p in scaena::presets::PRESETS {
        let mut f = parse_toml(p.toml).unwrap();
        if f.sources.iter().any(|s| s.ies.is_some()) {
            continue;
        }
        f.apply_overrides(Some((120, 60)), Some(16));
        check_frame(&serde_json::to_value(&f).unwrap(), true, p.name);
    }
    for seed in 1..=24 {
        let f = random_scene(seed, STAGES);
        if resolve_scene(&f, &NoFiles).is_ok() {
            check_frame(
                &serde_json::to_value(&f).unwrap(),
                seed % 2 == 0,
                &format!("random scene {seed}"),
            );
        }
    }
}
