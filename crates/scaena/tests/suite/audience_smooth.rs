//! Smooth keyframes (issue 20.4): `interpolation = "smooth"` is a monotone
//! cubic Hermite curve through the keys: exact at every key, C1 at the
//! keys, never outside two neighbouring keys' values, a line where the keys
//! lie on one; refused when a track's keyframes disagree. And an edit made
//! at time t carries to every time (`carry_edits`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common::{labels, singer, timeline};
use scaena::scene::file::OccluderFile;
use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};
use scaena::view::keyframe::{Interpolation, carry_edits, interpolate, interpolate_smooth};

const WALK: &str = include_str!("../../../../scenes/followspot_walk.toml");

/// Uneven times, a turn in x, a pause in y, a line in z.
const KEYS: [(f64, [f64; 3]); 5] = [
    (0.0, [-2.0, 0.0, 1.0]),
    (0.7, [0.5, 1.0, 1.7]),
    (2.0, [1.5, 1.0, 3.0]),
    (2.5, [-1.0, 1.0, 3.5]),
    (4.0, [3.0, 2.0, 5.0]),
];

#[test]
fn smooth_passes_through_every_key_and_holds_outside() {
    for (t, v) in KEYS {
        assert_eq!(interpolate_smooth(&KEYS, t), v, "t = {t}");
    }
    assert_eq!(interpolate_smooth(&KEYS, -1.0), KEYS[0].1);
    assert_eq!(interpolate_smooth(&KEYS, 9.0), KEYS[4].1);
}

/// Left and right derivatives of coordinate i at time t.
fn slopes(f: &dyn Fn(f64) -> [f64; 3], t: f64, i: usize) -> (f64, f64) {
    let h = 1e-6;
    ((f(t)[i] - f(t - h)[i]) / h, (f(t + h)[i] - f(t)[i]) / h)
}

#[test]
fn smooth_is_c1_at_the_keys_where_linear_is_not() {
    let smooth = |t| interpolate_smooth(&KEYS, t);
    let linear = |t| interpolate(&KEYS, t);
    let mut linear_kinks = 0;
    for (t, _) in &KEYS[1..4] {
        for i in 0..3 {
            let (l, r) = slopes(&smooth, *t, i);
            assert!(
                (l - r).abs() < 1e-4 * (1.0 + l.abs()),
                "t = {t}, coordinate {i}: {l} vs {r}"
            );
            let (l, r) = slopes(&linear, *t, i);
            linear_kinks += usize::from((l - r).abs() > 1e-3);
        }
    }
    // The test can tell: the same keys joined by straight lines have kinks.
    assert!(linear_kinks >= 4, "{linear_kinks}");
}

#[test]
fn smooth_never_overshoots_and_keeps_lines_and_pauses() {
    for k in 0..KEYS.len() - 1 {
        let ((t0, a), (t1, b)) = (KEYS[k], KEYS[k + 1]);
        for j in 0..=200 {
            let t = t0 + (t1 - t0) * f64::from(j) / 200.0;
            let v = interpolate_smooth(&KEYS, t);
            for i in 0..3 {
                assert!(
                    v[i] >= a[i].min(b[i]) && v[i] <= a[i].max(b[i]),
                    "t = {t}, coordinate {i}: {} outside [{}, {}]",
                    v[i],
                    a[i],
                    b[i]
                );
            }
            // z: the keys lie on the line z = 1 + t: so does the curve.
            assert!((v[2] - (1.0 + t)).abs() < 1e-12, "t = {t}: z = {}", v[2]);
            // y pauses at 1 from 0.7 s to 2.5 s.
            if (0.7..=2.5).contains(&t) {
                assert!((v[1] - 1.0).abs() < 1e-12, "t = {t}: y = {}", v[1]);
            }
        }
    }
    // It is not the linear curve where the keys turn.
    let (s, l) = (interpolate_smooth(&KEYS, 1.2), interpolate(&KEYS, 1.2));
    assert!((s[0] - l[0]).abs() > 1e-3, "{s:?} {l:?}");
}

fn smooth_walk() -> SceneFile {
    let text = WALK.replace(
        "occluder = \"singer\"\nposition_m",
        "occluder = \"singer\"\ninterpolation = \"smooth\"\nposition_m",
    );
    assert_eq!(text.matches("interpolation = \"smooth\"").count(), 4);
    parse_toml(&text).unwrap()
}

#[test]
fn a_smooth_walk_eases_in_and_out_and_the_spot_follows() {
    let file = smooth_walk();
    let tl = timeline(&file);
    assert_eq!(tl.tracks.len(), 1);
    assert_eq!(tl.tracks[0].interpolation, Interpolation::Smooth);
    let keys = tl.tracks[0].keys.clone();
    for t in [0.0, 0.3, 0.75, 1.5, 2.0, 3.1, 4.0] {
        let at = tl.file_at(&file, t);
        let p = singer(&at);
        assert_eq!(p, interpolate_smooth(&keys, t), "t = {t}");
        assert_eq!(at.sources[0].aim_at_m.unwrap(), [p[0], p[1] + 1.2, p[2]]);
        resolve_scene(&at, &NoFiles).unwrap();
    }
    // She slows down into the pause at 1.5 s: the last 0.1 s before it
    // covers less than a straight walk would.
    let near = |f: &dyn Fn(f64) -> [f64; 3]| f(1.5)[0] - f(1.4)[0];
    let smooth = near(&|t| singer(&tl.file_at(&file, t)));
    let linear = near(&|t| interpolate(&keys, t));
    assert!(smooth < 0.5 * linear, "{smooth} vs {linear}");
}

#[test]
fn a_bad_or_disagreeing_interpolation_is_refused() {
    let file = parse_toml(&WALK.replacen(
        "occluder = \"singer\"\nposition_m",
        "occluder = \"singer\"\ninterpolation = \"cubic\"\nposition_m",
        1,
    ))
    .unwrap();
    let e = resolve_scene(&file, &NoFiles).unwrap_err().to_string();
    assert!(
        e.contains("keyframe[0].interpolation") && e.contains("\"linear\" or \"smooth\""),
        "{e}"
    );
    let text = WALK
        .replacen(
            "occluder = \"singer\"\nposition_m",
            "occluder = \"singer\"\ninterpolation = \"smooth\"\nposition_m",
            1,
        )
        .replace(
            "time_s = 4.0\noccluder = \"singer\"",
            "time_s = 4.0\noccluder = \"singer\"\ninterpolation = \"linear\"",
        );
    let e = resolve_scene(&parse_toml(&text).unwrap(), &NoFiles)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("keyframe[3].interpolation") && e.contains("keyframe[0] makes this track"),
        "{e}"
    );
}

#[test]
fn an_edit_at_time_t_moves_the_item_at_every_time() {
    for file in [parse_toml(WALK).unwrap(), smooth_walk()] {
        let tl = timeline(&file);
        let t = 2.0;
        let mut edited = tl.file_at(&file, t);
        edited.keyframes = file.keyframes.clone();
        edited.follows = file.follows.clone();
        let (s, o) = labels(&file);
        let s: Vec<&str> = s.iter().map(String::as_str).collect();
        let o: Vec<&str> = o.iter().map(String::as_str).collect();
        // Unedited: nothing moves.
        let (same, moved) = carry_edits(&edited, t, &s, &o).unwrap();
        assert_eq!(moved, 0);
        assert_eq!(same, edited);
        // The singer dragged 0.5 m upstage and 0.25 m to stage right at 2 s.
        if let OccluderFile::Person { position_m, .. } = &mut edited.occluders[0] {
            position_m[0] += 0.25;
            position_m[2] += 0.5;
        }
        let (carried, moved) = carry_edits(&edited, t, &s, &o).unwrap();
        assert_eq!(moved, 1);
        let after = timeline(&carried);
        for u in [0.0, 0.6, 2.0, 3.3, 4.0] {
            let p = singer(&tl.file_at(&file, u));
            let q = singer(&after.file_at(&carried, u));
            assert!(
                (q[0] - p[0] - 0.25).abs() < 1e-12
                    && q[1] == p[1]
                    && (q[2] - p[2] - 0.5).abs() < 1e-12,
                "t = {u}: {p:?} → {q:?}"
            );
            // The spot still follows her.
            assert_eq!(
                after.file_at(&carried, u).sources[0].aim_at_m.unwrap(),
                [q[0], q[1] + 1.2, q[2]]
            );
        }
        // Carrying again changes nothing: the written value is now the track's.
        assert_eq!(carry_edits(&carried, t, &s, &o).unwrap().1, 0);
    }
}
