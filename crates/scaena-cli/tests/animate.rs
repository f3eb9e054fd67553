//! `scaena animate`: frame k is a render of the scene at frame k's time
//! (the interpolated values written as a still scene), and a bad keyframe
//! writes nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "support/run.rs"]
mod run;

use run::scaena;

const WALK: &str = include_str!("../../../scenes/followspot_walk.toml");

#[test]
fn frame_k_is_a_render_of_the_interpolated_scene() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("walk.toml"), WALK).unwrap();
    // 5 frames over 4 s: t = 0, 1, 2, 3, 4. At t = 1 the singer is 2/3 of
    // the way from (-2, 0, 2.5) to (0, 0, 2.2).
    let o = scaena(
        d,
        &["animate", "walk.toml", "--frames", "5", "--out", "anim"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(d.join("anim/followspot_walk_frames.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6, "{csv}");
    assert!(csv.starts_with("frame,time_s,E_performer_lx,"), "{csv}");
    // The same scene, still, with frame 1's values written by hand.
    let x = -2.0 + 2.0 * (1.0 / 1.5);
    let z = 2.5 - 0.3 * (1.0 / 1.5);
    let still = WALK.split("# The walk:").next().unwrap();
    let still = still
        .replace(
            "position_m = [-2.0, 0.0, 2.5]",
            &format!("position_m = [{x:?}, 0.0, {z:?}]"),
        )
        .replace(
            "aim_at_m = [-2.0, 1.2, 2.5]",
            &format!("aim_at_m = [{x:?}, 1.2, {z:?}]"),
        );
    std::fs::write(d.join("still.toml"), still).unwrap();
    let o = scaena(
        d,
        &["render", "still.toml", "--formats", "png", "--out", "still"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for surface in ["wall", "floor"] {
        let frame =
            std::fs::read(d.join(format!("anim/followspot_walk_{surface}_0001.png"))).unwrap();
        let render = std::fs::read(d.join(format!("still/followspot_walk_{surface}.png"))).unwrap();
        assert!(
            frame == render,
            "frame 1 of the {surface} differs from the render at t = 1 s"
        );
        // And the performer has moved: frame 0 differs.
        let first =
            std::fs::read(d.join(format!("anim/followspot_walk_{surface}_0000.png"))).unwrap();
        assert!(first != frame);
    }
}

#[test]
fn a_bad_keyframe_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bad = WALK.replacen(
        "time_s = 1.5\noccluder = \"singer\"",
        "time_s = 1.5\noccluder = \"singr\"",
        1,
    );
    std::fs::write(d.join("bad.toml"), bad).unwrap();
    let o = scaena(d, &["animate", "bad.toml", "--fps", "2", "--out", "anim"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("keyframe[1].occluder") && err.contains("no occluder \"singr\""),
        "{err}"
    );
    assert!(!d.join("anim").exists());
    let o = scaena(d, &["animate", "bad.toml", "--frames", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Every frame of an APNG: (delay numerator, denominator, RGB pixels),
/// and the animation's frame count and plays.
#[allow(clippy::type_complexity)]
fn apng_frames(bytes: &[u8]) -> ((u32, u32), Vec<(u16, u16, Vec<u8>)>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut r = dec.read_info().unwrap();
    let actl = r
        .info()
        .animation_control
        .expect("an APNG has an acTL chunk");
    let mut out = Vec::new();
    for _ in 0..actl.num_frames {
        let mut buf = vec![0u8; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        let fc = r
            .info()
            .frame_control
            .expect("each frame has an fcTL chunk");
        out.push((fc.delay_num, fc.delay_den, buf));
    }
    ((actl.num_frames, actl.num_plays), out)
}

fn png_pixels(bytes: &[u8]) -> Vec<u8> {
    let mut r = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    assert!(
        r.info().animation_control.is_none(),
        "a still is a plain PNG"
    );
    let mut buf = vec![0u8; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    buf
}

#[test]
fn animate_writes_an_animated_png_per_surface_and_camera_with_the_frames_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = format!(
        "{WALK}\n[[camera]]\nlabel = \"stalls\"\nposition_m = [0.0, 1.6, -6.0]\nlook_at_m = [0.0, 1.2, 3.5]\nfov_deg = 30.0\nresolution = [48, 27]\n"
    );
    std::fs::write(d.join("walk.toml"), scene).unwrap();
    // 4 fps over 1 s: t = 0, 0.25, 0.5, 0.75, 1; a delay of exactly 1/4 s.
    let o = scaena(
        d,
        &[
            "animate",
            "walk.toml",
            "--fps",
            "4",
            "--seconds",
            "1",
            "--out",
            "anim",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for part in ["wall", "floor", "view_stalls"] {
        let bytes =
            std::fs::read(d.join(format!("anim/followspot_walk_{part}_animated.png"))).unwrap();
        let ((n, plays), frames) = apng_frames(&bytes);
        assert_eq!((n, plays), (5, 0), "{part}: 5 frames, looping");
        let mut distinct = std::collections::HashSet::new();
        for (k, (num, den, px)) in frames.iter().enumerate() {
            assert_eq!((*num, *den), (1, 4), "{part} frame {k}: 1/4 s");
            let still =
                std::fs::read(d.join(format!("anim/followspot_walk_{part}_{k:04}.png"))).unwrap();
            assert!(
                *px == png_pixels(&still),
                "{part} frame {k} differs from its still"
            );
            distinct.insert(px.clone());
        }
        assert!(
            distinct.len() > 1,
            "{part}: the singer moves, so do the frames"
        );
    }
    // The camera's frame 2 is the library's view of the scene at 0.5 s.
    let file =
        scaena::scene::parse_toml(&std::fs::read_to_string(d.join("walk.toml")).unwrap()).unwrap();
    let scene = scaena::scene::resolve_scene(&file, &scaena::scene::NoFiles).unwrap();
    let s: Vec<&str> = scene.sources.iter().map(|s| s.label.as_str()).collect();
    let oc: Vec<&str> = scene.occluders.iter().map(|o| o.label.as_str()).collect();
    let tl = scaena::view::keyframe::Timeline::of(&file, &s, &oc).unwrap();
    let at =
        scaena::scene::resolve_scene(&tl.file_at(&file, 0.5), &scaena::scene::NoFiles).unwrap();
    let view = scaena::view::render_view(&at, 0, &|_| {});
    let want = scaena::view::view_png(&view, at.settings.exposure).unwrap();
    let got = std::fs::read(d.join("anim/followspot_walk_view_stalls_0002.png")).unwrap();
    assert!(
        got == want,
        "the camera's frame at 0.5 s is the library's view"
    );
}
