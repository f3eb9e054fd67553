//! Keyframes (issue 20.4): linear interpolation, exact at keyframes and
//! linear halfway, follows aimed at the interpolated person, and bad
//! keyframes refused with the field named.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common::{singer, timeline};
use scaena::scene::{NoFiles, parse_toml, resolve_scene};
use scaena::view::keyframe::interpolate;

const WALK: &str = include_str!("../../../../scenes/followspot_walk.toml");

#[test]
fn interpolation_is_exact_at_keyframes_and_linear_between() {
    let keys = [
        (1.0, [0.0, 0.0, 2.0]),
        (3.0, [4.0, 2.0, -2.0]),
        (5.0, [4.0, 2.0, 0.0]),
    ];
    assert_eq!(interpolate(&keys, 1.0), [0.0, 0.0, 2.0]);
    assert_eq!(interpolate(&keys, 3.0), [4.0, 2.0, -2.0]);
    assert_eq!(interpolate(&keys, 5.0), [4.0, 2.0, 0.0]);
    assert_eq!(interpolate(&keys, 2.0), [2.0, 1.0, 0.0]);
    assert_eq!(interpolate(&keys, 4.0), [4.0, 2.0, -1.0]);
    let q = interpolate(&keys, 1.5);
    assert!((q[0] - 1.0).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12 && (q[2] - 1.0).abs() < 1e-12);
    // Held before the first and after the last.
    assert_eq!(interpolate(&keys, 0.0), [0.0, 0.0, 2.0]);
    assert_eq!(interpolate(&keys, 9.0), [4.0, 2.0, 0.0]);
}

#[test]
fn the_walk_moves_the_singer_and_the_spot_follows() {
    let file = parse_toml(WALK).unwrap();
    let tl = timeline(&file);
    assert_eq!(tl.end_s(), 4.0);
    for (t, want) in [
        (0.0, [-2.0, 0.0, 2.5]),
        (0.75, [-1.0, 0.0, 2.35]),
        (1.5, [0.0, 0.0, 2.2]),
        (2.0, [0.0, 0.0, 2.2]),
        (3.25, [1.0, 0.0, 2.35]),
        (4.0, [2.0, 0.0, 2.5]),
    ] {
        let at = tl.file_at(&file, t);
        let p = singer(&at);
        for i in 0..3 {
            assert!((p[i] - want[i]).abs() < 1e-12, "t = {t}: {p:?} != {want:?}");
        }
        let aim = at.sources[0].aim_at_m.unwrap();
        assert_eq!(aim, [p[0], p[1] + 1.2, p[2]], "t = {t}: the spot follows");
        assert!(at.keyframes.is_empty() && at.follows.is_empty());
        // Each frame is a still scene that resolves.
        resolve_scene(&at, &NoFiles).unwrap();
    }
}

#[test]
fn source_keyframes_move_position_aim_and_intensity() {
    let text = "schema = 1\n[[source]]\nlabel = \"lamp\"\nposition_m = [0.0, 2.0, 0.0]\nintensity = 2.0\n\
        [[keyframe]]\ntime_s = 0.0\nsource = \"lamp\"\nintensity = 2.0\nposition_m = [0.0, 2.0, 0.0]\n\
        [[keyframe]]\ntime_s = 2.0\nsource = \"lamp\"\nintensity = 6.0\nposition_m = [2.0, 2.0, 0.0]\naim_at_m = [0.0, 0.0, 5.0]\n";
    let file = parse_toml(text).unwrap();
    let tl = timeline(&file);
    let mid = tl.file_at(&file, 1.0);
    assert_eq!(mid.sources[0].intensity, Some(4.0));
    assert_eq!(mid.sources[0].position_m, [1.0, 2.0, 0.0]);
    assert_eq!(mid.sources[0].aim_at_m, Some([0.0, 0.0, 5.0]));
    let scene = resolve_scene(&mid, &NoFiles).unwrap();
    assert_eq!(scene.sources[0].intensity, 4.0);
}

fn refused(extra: &str) -> String {
    let text = format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\n[[occluder]]\nkind = \"person\"\nlabel = \"singer\"\nposition_m = [0.0, 0.0, 2.5]\n\
         [[source]]\nlabel = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\nintensity = 1.0\n\
         [[source]]\nlabel = \"flux\"\ntype = \"spot\"\nposition_m = [1.0, 3.0, 0.0]\nflux_lm = 100.0\naim_at_m = [0.0, 0.0, 3.0]\nbeam_angle_deg = 20.0\nfield_angle_deg = 30.0\n{extra}"
    );
    let file = match parse_toml(&text) {
        Ok(f) => f,
        Err(e) => return e.to_string(),
    };
    resolve_scene(&file, &NoFiles)
        .expect_err("a bad keyframe is refused")
        .to_string()
}

#[test]
fn bad_keyframes_are_refused_naming_the_field() {
    for (extra, want) in [
        (
            "[[keyframe]]\ntime_s = -1.0\nsource = \"spot\"\nintensity = 1.0\n",
            "keyframe[0].time_s",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"nobody\"\nintensity = 1.0\n",
            "no source \"nobody\"; the sources are \"spot\", \"flux\"",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\noccluder = \"ghost\"\nposition_m = [0.0, 0.0, 1.0]\n",
            "no occluder \"ghost\"",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nintensity = 1.0\n",
            "name the item it moves",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\n",
            "moves nothing",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\noccluder = \"singer\"\naim_at_m = [0.0, 0.0, 1.0]\n",
            "keyframe[0].aim_at_m",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\nintensity = -2.0\n",
            "keyframe[0].intensity",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"flux\"\nintensity = 2.0\n",
            "flux_lm",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\nintensity = 2.0\n[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\nintensity = 3.0\n",
            "keyframe[0] already sets intensity",
        ),
        (
            "[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\nposition_m = [0.0, 1.0, 0.0]\nwobble = 1\n",
            "wobble",
        ),
        (
            "[[follow]]\nsource = \"spot\"\noccluder = \"nobody\"\n",
            "follow[0].occluder",
        ),
        (
            "[[follow]]\nsource = \"spot\"\noccluder = \"singer\"\n[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\naim_at_m = [0.0, 0.0, 1.0]\n",
            "its aim cannot also be keyframed",
        ),
    ] {
        let e = refused(extra);
        assert!(e.contains(want), "{extra}: {e}");
    }
}

#[test]
fn a_keyframe_point_has_exactly_three_numbers() {
    let e = refused(
        "[[keyframe]]\ntime_s = 1.0\nsource = \"spot\"\nposition_m = [0.0, 1.0, 0.0, 4.0]\n",
    );
    assert!(e.contains("needs 3 numbers, got 4"), "{e}");
}
