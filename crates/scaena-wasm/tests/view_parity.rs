//! The page's audience view is the command line's: the view export
//! ([`scaena_wasm::view::handle`], what the Lab's audience panel calls in
//! its worker) gives the pixels of the PNG `scaena render` writes for the
//! camera (the library's `render_view` and `view_png`), at the panel's
//! resolution; the default seat when a scene has no camera; the scene at a
//! time is the library's `Timeline`; an edit at a time carries to the
//! keyframes; bad requests are refused with a message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};
use scaena::view::keyframe::Timeline;
use scaena_wasm::split_binary;
use scaena_wasm::view::{ViewOp, default_seat, handle};
use serde_json::{Value, json};

const AUDIENCE: &str = include_str!("../../../scenes/audience_view.toml");
const WALK: &str = include_str!("../../../scenes/followspot_walk.toml");
const FOG: &str = include_str!("../../../scenes/fog_beams.toml");

/// The page's image: (header, RGB bytes without the alpha).
fn page_image(req: &Value) -> (Value, Vec<u8>) {
    let out = split_binary(&handle(ViewOp::Image, req.to_string().as_bytes()).unwrap()).unwrap();
    let c = &out.header["camera"];
    let n = (c["nx"].as_u64().unwrap() * c["ny"].as_u64().unwrap()) as usize;
    let at = out.header["rgba_u8"].as_u64().unwrap() as usize;
    let rgba = &out.block[at..at + 4 * n];
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255));
    let rgb = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (out.header.clone(), rgb)
}

/// The PNG `scaena render` writes for camera 0 of `file`.
fn library_png(file: &SceneFile) -> Vec<u8> {
    let scene = resolve_scene(file, &NoFiles).unwrap();
    let img = scaena::view::render_view(&scene, 0, &|_| {});
    scaena::view::view_png(&img, scene.settings.exposure).unwrap()
}

fn same_png(header: &Value, rgb: &[u8], want: &[u8]) -> bool {
    let c = &header["camera"];
    let got = scaena::encode::png_rgb8(
        rgb,
        c["nx"].as_u64().unwrap() as usize,
        c["ny"].as_u64().unwrap() as usize,
    )
    .unwrap();
    got == want
}

#[test]
fn the_panel_shows_the_cameras_png_at_its_resolution() {
    let file = parse_toml(AUDIENCE).unwrap();
    let (header, rgb) = page_image(&json!({ "scene": file, "columns": 320 }));
    assert_eq!(header["camera"]["label"], json!("stalls"));
    assert_eq!(
        (
            header["camera"]["nx"].clone(),
            header["camera"]["ny"].clone()
        ),
        (json!(320), json!(180))
    );
    assert_eq!(header["cameras"], json!(["stalls"]));
    assert_eq!(header["seat"], json!(false));
    let mut at320 = file.clone();
    at320.cameras[0].resolution = [320, 180];
    assert!(
        same_png(&header, &rgb, &library_png(&at320)),
        "the page's audience view differs from render_view + view_png"
    );
    // The image is not black: the wall and the performer are lit.
    assert!(rgb.iter().filter(|&&b| b > 40).count() > rgb.len() / 10);
}

#[test]
fn haze_at_a_small_size_is_the_librarys_too() {
    let file = parse_toml(FOG).unwrap();
    let (header, rgb) = page_image(&json!({ "scene": file, "columns": 80 }));
    assert_eq!(header["medium"], json!(true));
    let mut small = file.clone();
    let [nx, ny] = small.cameras[0].resolution;
    small.cameras[0].resolution = [80, (80.0 * ny as f64 / nx as f64).round() as u64];
    assert!(same_png(&header, &rgb, &library_png(&small)));
}

#[test]
fn a_scene_without_camera_is_seen_from_the_default_seat_which_moves() {
    let file = parse_toml(scaena::presets::find("note-b").unwrap().toml).unwrap();
    assert!(file.cameras.is_empty());
    let (header, rgb) = page_image(&json!({ "scene": file }));
    assert_eq!(header["seat"], json!(true));
    assert_eq!(header["camera"]["position_m"], json!([0.0, 1.2, -6.0]));
    assert_eq!(
        header["camera"]["look_at_m"],
        json!(file.surfaces[0].centre_m)
    );
    let mut seated = file.clone();
    seated.cameras = vec![default_seat(&file)];
    assert!(same_png(&header, &rgb, &library_png(&seated)));
    // Moved: another image, the library's from there.
    let seat = json!({ "position_m": [2.0, 1.5, -4.0], "look_at_m": [0.0, 1.0, 3.0] });
    let (h2, rgb2) = page_image(&json!({ "scene": file, "seat": seat, "columns": 160 }));
    assert!(rgb2 != rgb);
    let mut moved = seated.clone();
    moved.cameras[0].position_m = [2.0, 1.5, -4.0];
    moved.cameras[0].look_at_m = [0.0, 1.0, 3.0];
    moved.cameras[0].resolution = [160, 90];
    assert!(same_png(&h2, &rgb2, &library_png(&moved)));
}

#[test]
fn the_scene_at_a_time_is_the_timelines() {
    let file = parse_toml(WALK).unwrap();
    let scene = resolve_scene(&file, &NoFiles).unwrap();
    let s: Vec<&str> = scene.sources.iter().map(|s| s.label.as_str()).collect();
    let o: Vec<&str> = scene.occluders.iter().map(|o| o.label.as_str()).collect();
    let tl = Timeline::of(&file, &s, &o).unwrap();
    for t in [0.0, 1.0, 2.2, 3.7, 9.0] {
        let a: Value = serde_json::from_slice(
            &handle(
                ViewOp::At,
                json!({ "scene": file, "time_s": t }).to_string().as_bytes(),
            )
            .unwrap(),
        )
        .unwrap();
        let still = tl.file_at(&file, t);
        assert_eq!(a["end_s"], json!(4.0));
        assert_eq!(a["moving"], json!(true));
        assert_eq!(
            a["occluders"],
            json!([{ "index": 0, "occluder": still.occluders[0] }]),
            "t = {t}"
        );
        assert_eq!(a["sources"][0]["index"], json!(0));
        assert_eq!(
            a["sources"][0]["aim_at_m"],
            json!(still.sources[0].aim_at_m),
            "t = {t}"
        );
    }
}

#[test]
fn an_edit_at_a_time_shifts_the_keyframes() {
    let file = parse_toml(WALK).unwrap();
    let mut v = serde_json::to_value(&file).unwrap();
    // At t = 2 s the singer stands at (0, 0, 2.2); dragged to x = 0.5.
    v["occluder"][0]["position_m"] = json!([0.5, 0.0, 2.2]);
    let a: Value = serde_json::from_slice(
        &handle(
            ViewOp::Carry,
            json!({ "scene": v, "time_s": 2.0 }).to_string().as_bytes(),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(a["moved"], json!(1));
    let xs: Vec<f64> = a["keyframe"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["position_m"][0].as_f64().unwrap())
        .collect();
    assert_eq!(xs, vec![-1.5, 0.5, 0.5, 2.5]);
}

#[test]
fn bad_requests_are_refused_with_a_message() {
    let file = parse_toml(AUDIENCE).unwrap();
    for (op, req, want) in [
        (
            ViewOp::Image,
            json!({ "scene": file, "columns": 0 }),
            "columns",
        ),
        (
            ViewOp::Image,
            json!({ "scene": file, "columns": 100000 }),
            "columns",
        ),
        (
            ViewOp::Image,
            json!({ "scene": file, "camera": 3 }),
            "the scene has 1 camera",
        ),
        (
            ViewOp::Image,
            json!({ "scene": file, "seat": { "position_m": [0.0, 1.0, -5.0], "look_at_m": [0.0, 1.0, -5.0] } }),
            "looks nowhere",
        ),
        (
            ViewOp::Image,
            json!({ "scene": "nonsense" }),
            "must be a scene: a table of fields",
        ),
        (
            ViewOp::At,
            json!({ "scene": file, "time_s": -1.0 }),
            "time_s",
        ),
        (ViewOp::At, json!({ "scene": file }), "time_s"),
    ] {
        let e = handle(op, req.to_string().as_bytes()).unwrap_err();
        assert!(e.error.contains(want), "{req}: {}", e.error);
    }
    assert!(handle(ViewOp::Image, b"{").is_err());
}
