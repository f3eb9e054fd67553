//! `scaena animate`: frame k is a render of the scene at frame k's time
//! (the interpolated values written as a still scene), and a bad keyframe
//! writes nothing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

fn scaena(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scaena"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run scaena")
}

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
