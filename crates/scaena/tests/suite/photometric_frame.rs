//! How a profile faces around its aim (LM-63 type C orientation), and how
//! a spot's beam angle shows on a flat surface.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use common::{downlight, downlight_e, ies_profile, interp, scene};
use glam::DVec3;

/// E at four floor points 1 m from the foot in the C0, C90, C180, C270
/// directions, against the independent formula.
fn check(what: &str, horizontal: &[f64], candela: &[f64], i_of_c: &dyn Fn(f64) -> f64) {
    let s = downlight(&ies_profile(horizontal, candela));
    let src = &s.sources[0];
    for p in [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.7, 0.0, 0.4),
    ] {
        let e = scaena::illuminance::point_illuminance(&s, src, p, DVec3::Y);
        let want = downlight_e(p, i_of_c);
        assert!(
            (e - want).abs() <= 1e-9 * want.max(1.0),
            "{what}: at {p} E = {e}, LM-63 gives {want}"
        );
    }
}

#[test]
fn asymmetric_ies_profiles_follow_the_lm63_c_angle_convention() {
    // Full 0–360: no symmetry. C90 (the brightest) must land at +x.
    let full = [
        (0.0, 200.0),
        (90.0, 1000.0),
        (180.0, 400.0),
        (270.0, 100.0),
        (360.0, 200.0),
    ];
    check(
        "0–360",
        &[0.0, 90.0, 180.0, 270.0, 360.0],
        &[200.0, 1000.0, 400.0, 100.0, 200.0],
        &interp(&full),
    );
    // 90–270, mirrored about the 90–270 plane (C ↦ 180° − C): C0 takes
    // C180's value, C90 and C270 stay apart.
    let b90 = [
        (0.0, 400.0),
        (90.0, 1000.0),
        (180.0, 400.0),
        (270.0, 100.0),
        (360.0, 400.0),
    ];
    check(
        "90–270",
        &[90.0, 180.0, 270.0],
        &[1000.0, 400.0, 100.0],
        &interp(&b90),
    );
    // 0–180, mirrored about the 0–180 plane (C ↦ 360° − C).
    let b0 = [
        (0.0, 1000.0),
        (90.0, 400.0),
        (180.0, 100.0),
        (270.0, 400.0),
        (360.0, 1000.0),
    ];
    check(
        "0–180",
        &[0.0, 90.0, 180.0],
        &[1000.0, 400.0, 100.0],
        &interp(&b0),
    );
    // 0–90, one quadrant mirrored both ways.
    let q = [
        (0.0, 1000.0),
        (90.0, 100.0),
        (180.0, 1000.0),
        (270.0, 100.0),
        (360.0, 1000.0),
    ];
    check("0–90", &[0.0, 90.0], &[1000.0, 100.0], &interp(&q));
}

#[test]
fn a_spot_on_a_facing_wall_shows_its_half_edge_inside_the_beam_angle() {
    // A 40° beam (60° field) aimed straight at a plane 3 m away. The
    // intensity falls to half at 20° off the axis, but the illuminance
    // E = I(θ) cos θ / r² = I(θ) cos³θ / d² falls to half sooner.
    let s = scene(
        "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [4.0, 4.0]\nresolution = [4, 4]\n[[source]]\ntype = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 0.0]\nintensity = 900.0\nbeam_angle_deg = 40.0\nfield_angle_deg = 60.0\n",
    );
    let src = &s.sources[0];
    let e = |deg: f64| {
        let p = DVec3::new(3.0 * deg.to_radians().tan(), 0.0, 0.0);
        scaena::illuminance::point_illuminance(&s, src, p, DVec3::Y)
    };
    let intensity = |deg: f64| {
        let c = deg.to_radians().cos();
        e(deg) * (3.0 / c).powi(2) / c
    };
    assert!((intensity(20.0) / intensity(0.0) - 0.5).abs() < 1e-9);
    let (mut lo, mut hi) = (0.0f64, 30.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if e(mid) > 0.5 * e(0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let shown = 2.0 * lo;
    // The closed form: f(θ) cos³θ = 1/2 for the beam's exp(−(θ/a)^p)
    // through 50 % at 20° and 10 % at 30°, θ = 18.344°.
    let (b, f) = (20f64.to_radians(), 30f64.to_radians());
    let p = (10f64.ln() / 2f64.ln()).ln() / (f / b).ln();
    let a = b / 2f64.ln().powf(1.0 / p);
    let g = |t: f64| (-(t / a).powf(p)).exp() * t.cos().powi(3) - 0.5;
    let (mut l, mut h) = (0.0f64, b);
    for _ in 0..60 {
        let m = 0.5 * (l + h);
        if g(m) > 0.0 {
            l = m;
        } else {
            h = m;
        }
    }
    let closed = 2.0 * l.to_degrees();
    assert!((shown - closed).abs() < 1e-6, "{shown} vs {closed}");
    assert!(
        (shown - 36.7).abs() < 0.05,
        "a 40° beam shows {shown}° on the wall"
    );
}

#[test]
fn the_shipped_asymmetric_flood_throws_towards_c90_at_plus_x() {
    // scenes/ies/asymmetric_flood_360.ies: a full 0–360 file, brightest in
    // its C90 plane. As a downlight (C0 towards +z) C90 lies at +x.
    let text = include_str!("../../../../scenes/ies/asymmetric_flood_360.ies");
    let profile = scaena::photometry::ies::parse_ies(text).unwrap();
    assert_eq!(
        profile.symmetry(),
        Some(scaena::photometry::ies::HorizontalSymmetry::Full)
    );
    let s = downlight(text);
    let src = &s.sources[0];
    let at =
        |x: f64| scaena::illuminance::point_illuminance(&s, src, DVec3::new(x, 0.0, 0.0), DVec3::Y);
    assert!(at(1.0) > 1.5 * at(-1.0), "{} vs {}", at(1.0), at(-1.0));
}

// ------------------------------------------------------ the photometric frame

/// A smooth profile with no symmetry: γ every 10° to 90°, C every 30°,
/// I = 1000 cos γ (1 + 0.6 sin γ cos(C − 60°) + 0.3 sin²γ sin(2C − 40°))
/// cd: the same 1000 cd at γ = 0 in every plane (as a measured file has),
/// and 0 at 90°, where the table ends (so that only the frame can make the
/// image jump).
fn smooth_asymmetric() -> String {
    let gammas: Vec<f64> = (0..=9).map(|k| 10.0 * f64::from(k)).collect();
    let cs: Vec<f64> = (0..=12).map(|k| 30.0 * f64::from(k)).collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut text = format!(
        "IESNA:LM-63-2002\n[TEST] generated\nTILT=NONE\n1 -1 1 {} {} 1 2 0 0 0\n1 1 0\n{}\n{}\n",
        gammas.len(),
        cs.len(),
        list(&gammas),
        list(&cs)
    );
    for &c in &cs {
        let row: Vec<f64> = gammas
            .iter()
            .map(|&g| {
                let (g, c) = (g.to_radians(), c.to_radians());
                1000.0
                    * g.cos().max(0.0)
                    * (1.0
                        + 0.6 * g.sin() * (c - 60f64.to_radians()).cos()
                        + 0.3 * g.sin().powi(2) * (2.0 * c - 40f64.to_radians()).sin())
            })
            .collect();
        text += &list(&row);
        text.push('\n');
    }
    text
}

/// The fixture at (0, 3, 0) aimed along the unit direction `aim`.
fn aimed(profile: &str, aim: DVec3, extra: &str) -> scaena::scene::Scene {
    let t = DVec3::new(0.0, 3.0, 0.0) + aim;
    scene(&common::fixture_text(profile, t.to_array(), extra))
}

/// The direction `tilt` degrees from straight down towards azimuth
/// `azimuth` degrees (0 = +z, 90 = +x).
fn from_down(tilt: f64, azimuth: f64) -> DVec3 {
    let (t, a) = (tilt.to_radians(), azimuth.to_radians());
    DVec3::new(t.sin() * a.sin(), -t.cos(), t.sin() * a.cos())
}

/// What the fixture at (0, 3, 0) lays on a room around it: the floor and
/// four walls 5 m away, 11 × 11 points each.
fn room_image(s: &scaena::scene::Scene) -> Vec<f64> {
    let src = &s.sources[0];
    let mut out = Vec::new();
    let g = |k: i32| -5.0 + f64::from(k);
    for i in 0..11 {
        for j in 0..11 {
            let (a, b) = (g(i), g(j));
            let h = 3.0 + 0.5 * b;
            for (p, n) in [
                (DVec3::new(a, 0.0, b), DVec3::Y),
                (DVec3::new(a, h, 5.0), DVec3::NEG_Z),
                (DVec3::new(a, h, -5.0), DVec3::Z),
                (DVec3::new(5.0, h, a), DVec3::NEG_X),
                (DVec3::new(-5.0, h, a), DVec3::X),
            ] {
                out.push(scaena::illuminance::point_illuminance(s, src, p, n));
            }
        }
    }
    out
}

/// max |a − b| / max(a, b): the change of an image, relative to its peak.
fn change(a: &[f64], b: &[f64]) -> f64 {
    let peak = a.iter().chain(b).fold(0.0f64, |m, &v| m.max(v));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    worst / peak
}

/// How much the image may change (relative to its peak) per radian of aim
/// or roll. The geometry does not move, only the intensity: the profiles'
/// steepest slope is about 1.2 of their peak per radian (the wash's
/// cos^3.47 lobe: n cos^(n−1) d sin d at d = 32.5°), and at least 45° from
/// its singular aim (within 135° of +z) the default frame turns by at most
/// 1 + tan(135°/2) ≈ 3.4 radians per radian of aim: 1.2 × 3.4 ≈ 4.1, with
/// a margin. (The old frame turned 180° for a 0.2° step: about 300.)
const PER_RADIAN: f64 = 6.0;

fn assert_close_images(what: &str, profile: &str, a: (DVec3, f64), b: (DVec3, f64)) {
    let roll = |r: f64| format!("roll_deg = {r:?}\n");
    let ia = room_image(&aimed(profile, a.0, &roll(a.1)));
    let ib = room_image(&aimed(profile, b.0, &roll(b.1)));
    let step = a.0.angle_between(b.0) + (a.1 - b.1).to_radians().abs();
    let got = change(&ia, &ib);
    assert!(
        got <= PER_RADIAN * step + 1e-9,
        "{what}: aim {} roll {} → aim {} roll {} ({:.4}°) changes the image by {:.3} of its peak, more than {PER_RADIAN} × the step",
        a.0,
        a.1,
        b.0,
        b.1,
        step.to_degrees(),
        got
    );
}

#[test]
fn aims_across_straight_down_and_the_old_8_degree_switch_change_the_image_a_little() {
    let wash = include_str!("../../../../scenes/ies/asymmetric_wash.ies");
    let smooth = smooth_asymmetric();
    for (name, profile) in [("asymmetric_wash.ies", wash), ("0–360", smooth.as_str())] {
        for azimuth in [0.0, 37.0, 90.0, 180.0, 250.0] {
            // 0.1° one side of straight down to 0.1° the other side.
            assert_close_images(
                name,
                profile,
                (from_down(0.1, azimuth), 0.0),
                (from_down(0.1, azimuth + 180.0), 0.0),
            );
            // Straight down to 0.2° off.
            assert_close_images(
                name,
                profile,
                (from_down(0.0, 0.0), 0.0),
                (from_down(0.2, azimuth), 0.0),
            );
            // Where the frame used to switch (8.1° from vertical).
            assert_close_images(
                name,
                profile,
                (from_down(8.0, azimuth), 0.0),
                (from_down(8.2, azimuth), 0.0),
            );
        }
    }
}

#[test]
fn the_wash_floor_peak_does_not_jump_near_vertical() {
    // The case: before the continuous frame, a 0.2° change of aim
    // near vertical turned asymmetric_wash.ies by 180° and its floor peak
    // jumped 1.45 m.
    let wash = include_str!("../../../../scenes/ies/asymmetric_wash.ies");
    let peak = |aim: DVec3| {
        let s = aimed(wash, aim, "");
        let src = &s.sources[0];
        let mut best = (f64::NEG_INFINITY, DVec3::ZERO);
        for i in 0..=120 {
            for j in 0..=120 {
                let p = DVec3::new(-3.0 + 0.05 * f64::from(i), 0.0, -3.0 + 0.05 * f64::from(j));
                let e = scaena::illuminance::point_illuminance(&s, src, p, DVec3::Y);
                if e > best.0 {
                    best = (e, p);
                }
            }
        }
        best.1
    };
    for azimuth in [0.0, 90.0, 180.0, 270.0] {
        for (a, b) in [(8.0, 8.2), (0.1, -0.1)] {
            let (pa, pb) = (peak(from_down(a, azimuth)), peak(from_down(b, azimuth)));
            assert!(
                pa.distance(pb) < 0.08,
                "azimuth {azimuth}°, {a}° → {b}° from vertical: the peak moves from {pa} to {pb}"
            );
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Any aim at least 45° from the singular aim (straight at the
    /// audience), nudged by up to 0.5° of aim and 1° of roll: the image
    /// changes by at most a constant times the step.
    #[test]
    fn a_small_change_of_aim_or_roll_changes_the_image_a_little(
        tilt in 0.0f64..180.0,
        azimuth in 0.0f64..360.0,
        roll in -360.0f64..360.0,
        d_tilt in -0.5f64..0.5,
        d_azimuth in -0.5f64..0.5,
        d_roll in -1.0f64..1.0,
        which in 0usize..2,
    ) {
        let aim = from_down(tilt, azimuth);
        proptest::prop_assume!(aim.angle_between(DVec3::NEG_Z) > 45f64.to_radians());
        let moved = from_down(tilt + d_tilt, azimuth + d_azimuth);
        let wash = include_str!("../../../../scenes/ies/asymmetric_wash.ies");
        let smooth = smooth_asymmetric();
        let profile = if which == 0 { wash } else { smooth.as_str() };
        assert_close_images("random", profile, (aim, roll), (moved, (roll + d_roll).clamp(-360.0, 360.0)));
    }
}

/// The intensity the LM-63 convention gives towards the floor point `p`
/// from the downlight at (0, 3, 0) rolled by `roll` degrees, written
/// without the library: C0 turns from +z towards +x (counter-clockwise
/// seen from above, looking along the aim), C90 = C0 × aim.
fn rolled_downlight_e(p: DVec3, roll: f64, i_of_c: &dyn Fn(f64) -> f64) -> f64 {
    let r = roll.to_radians();
    let c0 = DVec3::new(r.sin(), 0.0, r.cos());
    let c90 = DVec3::new(r.cos(), 0.0, -r.sin());
    let d = p - DVec3::new(0.0, 3.0, 0.0);
    let c = d.dot(c90).atan2(d.dot(c0)).to_degrees().rem_euclid(360.0);
    let r2 = d.length_squared();
    i_of_c(c) * (3.0 / r2.sqrt()) / r2
}

#[test]
fn roll_turns_an_asymmetric_downlight_about_its_aim() {
    let table = [
        (0.0, 200.0),
        (90.0, 1000.0),
        (180.0, 400.0),
        (270.0, 100.0),
        (360.0, 200.0),
    ];
    let profile = ies_profile(
        &[0.0, 90.0, 180.0, 270.0, 360.0],
        &[200.0, 1000.0, 400.0, 100.0, 200.0],
    );
    let i_of_c = interp(&table);
    let points = [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.7, 0.0, 0.4),
        DVec3::new(-0.3, 0.0, -0.9),
    ];
    for roll in [0.0, 90.0, -45.0, 30.0, 180.0, 360.0] {
        let s = scene(&common::downlight_text(
            &profile,
            &format!("roll_deg = {roll:?}\n"),
        ));
        for p in points {
            let e = scaena::illuminance::point_illuminance(&s, &s.sources[0], p, DVec3::Y);
            let want = rolled_downlight_e(p, roll, &i_of_c);
            assert!(
                (e - want).abs() <= 1e-9 * want.max(1.0),
                "roll {roll}°: at {p} E = {e}, LM-63 gives {want}"
            );
        }
    }
    // Roll 90° turns the floor pattern by 90° counter-clockwise seen from
    // above: what lay at p now lies at p turned (+z → +x, +x → −z).
    let plain = downlight(&profile);
    let turned = scene(&common::downlight_text(&profile, "roll_deg = 90.0\n"));
    for p in points {
        let q = DVec3::new(p.z, 0.0, -p.x);
        let a = scaena::illuminance::point_illuminance(&plain, &plain.sources[0], p, DVec3::Y);
        let b = scaena::illuminance::point_illuminance(&turned, &turned.sources[0], q, DVec3::Y);
        assert!((a - b).abs() <= 1e-9 * a, "{p}: {a} vs {q}: {b}");
    }
    // The brightest plane, C90, lies at +x by default and at −z rolled 90°.
    let at = |s: &scaena::scene::Scene, p: DVec3| {
        scaena::illuminance::point_illuminance(s, &s.sources[0], p, DVec3::Y)
    };
    assert!(at(&plain, DVec3::X) > 2.0 * at(&plain, DVec3::NEG_Z));
    assert!(at(&turned, DVec3::NEG_Z) > 2.0 * at(&turned, DVec3::X));
}

#[test]
fn c0_towards_sets_the_frame_by_a_direction() {
    let profile = ies_profile(
        &[0.0, 90.0, 180.0, 270.0, 360.0],
        &[200.0, 1000.0, 400.0, 100.0, 200.0],
    );
    // C0 towards +x is roll 90° for a downlight.
    let by_roll = scene(&common::downlight_text(&profile, "roll_deg = 90.0\n"));
    let by_dir = scene(&common::downlight_text(
        &profile,
        "c0_towards = [1.0, 0.2, 0.0]\n",
    ));
    let c0 = |s: &scaena::scene::Scene| scaena::source::c0_of(&s.sources[0]).unwrap();
    assert!(c0(&by_roll).distance(DVec3::X) < 1e-12, "{}", c0(&by_roll));
    assert!(c0(&by_dir).distance(DVec3::X) < 1e-12, "{}", c0(&by_dir));
    // A side light tilted 45° down keeps C0 in the vertical plane through
    // its aim when asked for world up (the default turns it by its tilt).
    let side = aimed(
        &profile,
        from_down(45.0, 90.0),
        "c0_towards = [0.0, 1.0, 0.0]\n",
    );
    let up = c0(&side);
    assert!(up.z.abs() < 1e-12 && up.y > 0.7, "{up}");
    let default = aimed(&profile, from_down(45.0, 90.0), "");
    assert!((c0(&default).angle_between(up).to_degrees() - 45.0).abs() < 1e-9);
}

#[test]
fn the_default_frame_is_upright_for_horizontal_aims_and_upstage_for_downlights() {
    let profile = ies_profile(&[0.0, 90.0, 180.0], &[1000.0, 400.0, 100.0]);
    let c0 = |aim: DVec3| {
        let s = aimed(&profile, aim, "");
        scaena::source::c0_of(&s.sources[0]).unwrap()
    };
    for azimuth in [0.0, 45.0, 90.0, 135.0, 179.0, 181.0, 270.0, 359.0] {
        let a = c0(from_down(90.0, azimuth));
        assert!(
            a.distance(DVec3::Y) < 1e-12,
            "horizontal at {azimuth}°: {a}"
        );
    }
    assert!(c0(DVec3::NEG_Y).distance(DVec3::Z) < 1e-12);
    assert!(c0(DVec3::Y).distance(DVec3::NEG_Z) < 1e-12);
    // Fixtures aimed towards the stage (pan 0) keep world up projected.
    let foh = from_down(50.0, 0.0);
    let upright = (DVec3::Y - foh.y * foh).normalize();
    assert!(c0(foh).distance(upright) < 1e-12);
}

#[test]
fn panels_take_the_same_frame_for_their_width_and_height() {
    let panel = |aim: [f64; 3], extra: &str| {
        let s = scene(&format!(
            "schema = 1\n[[source]]\ntype = \"panel\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [{}, {}, {}]\npanel_size_m = [1.2, 0.4]\nintensity = 1.0\n{extra}",
            aim[0], aim[1], aim[2]
        ));
        match &s.sources[0].emitter {
            scaena::scene::Emitter::Panel { normal, up, .. } => (*normal, *up),
            e => panic!("{e:?}"),
        }
    };
    // Aimed sideways: upright (height along +y).
    let (_, up) = panel([3.0, 3.0, 0.5], "");
    assert!(up.distance(DVec3::Y) < 1e-12, "{up}");
    // Aimed down: height towards +z, width along x; rolled 90°, the
    // height lies along +x.
    let (n, up) = panel([0.0, 0.0, 0.0], "");
    assert!(up.distance(DVec3::Z) < 1e-12, "{up}");
    assert!(n.cross(up).distance(DVec3::NEG_X) < 1e-12);
    let (_, up) = panel([0.0, 0.0, 0.0], "roll_deg = 90.0\n");
    assert!(up.distance(DVec3::X) < 1e-12, "{up}");
    // Nudged 0.2° across vertical, the panel barely turns.
    let (_, a) = panel([0.005, 0.0, 0.0], "");
    let (_, b) = panel([-0.005, 0.0, 0.0], "");
    assert!(a.angle_between(b).to_degrees() < 0.5, "{a} {b}");
}

#[test]
fn roll_and_c0_towards_are_validated_with_the_field_named() {
    let profile = ies_profile(&[0.0, 90.0, 180.0], &[1000.0, 400.0, 100.0]);
    let err = |text: String| match scaena::scene::parse_toml(&text)
        .and_then(|f| scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles))
    {
        Ok(_) => panic!("accepted {text}"),
        Err(e) => e.to_string(),
    };
    for (extra, field, needle) in [
        ("roll_deg = 400.0\n", "source[0].roll_deg", "between"),
        ("roll_deg = -360.5\n", "source[0].roll_deg", "between"),
        ("roll_deg = nan\n", "source[0].roll_deg", "finite"),
        ("roll_deg = inf\n", "source[0].roll_deg", "finite"),
        (
            "roll_deg = 10.0\nc0_towards = [0.0, 1.0, 0.0]\n",
            "source[0].c0_towards",
            "not both",
        ),
        (
            "c0_towards = [0.0, -1.0, 0.0]\n",
            "source[0].c0_towards",
            "along the aim",
        ),
        (
            "c0_towards = [0.01, 1.0, 0.0]\n",
            "source[0].c0_towards",
            "along the aim",
        ),
        (
            "c0_towards = [0.0, 0.0, 0.0]\n",
            "source[0].c0_towards",
            "[0, 0, 0]",
        ),
        (
            "c0_towards = [0.0, nan, 1.0]\n",
            "source[0].c0_towards[1]",
            "finite",
        ),
    ] {
        let e = err(common::downlight_text(&profile, extra));
        assert!(e.contains(field) && e.contains(needle), "{extra}: {e}");
    }
    // Round beams have no frame to turn.
    for kind in [
        "type = \"spot\"\naim_at_m = [0.0, 0.0, 1.0]\nbeam_angle_deg = 20.0\nfield_angle_deg = 30.0\n",
        "type = \"soft\"\ndiameter_m = 0.3\n",
        "",
    ] {
        for extra in ["roll_deg = 5.0\n", "c0_towards = [0.0, 1.0, 0.0]\n"] {
            let e = err(format!(
                "schema = 1\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\nintensity = 1.0\n{kind}{extra}"
            ));
            let field = extra.split(' ').next().unwrap();
            assert!(
                e.contains(&format!("source[0].{field}")) && e.contains("only valid"),
                "{kind}{extra}: {e}"
            );
        }
    }
}

/// The C0 ticks of a scene's figure, in page order (plan first, then the
/// side elevation): (x1, y1, x2, y2) in px.
fn c0_ticks(s: &scaena::scene::Scene) -> Vec<[f64; 4]> {
    let r = common::render(s);
    let analysis = scaena::analysis::analyse(s, &r);
    let svg = scaena::figures::scene_figure(s, &r, &analysis, "frame");
    svg.match_indices("<line class=\"c0\"")
        .map(|(at, _)| {
            let tag = &svg[at..at + svg[at..].find('>').unwrap()];
            ["x1", "y1", "x2", "y2"].map(|k| {
                let from = tag.find(&format!(" {k}=\"")).unwrap() + k.len() + 3;
                let len = tag[from..].find('"').unwrap();
                tag[from..from + len].parse().unwrap()
            })
        })
        .collect()
}

#[test]
fn the_figure_draws_each_profiles_c0_where_it_points() {
    let profile = ies_profile(&[0.0, 90.0, 180.0], &[1000.0, 400.0, 100.0]);
    // A downlight: C0 towards +z, upstage: up the plan (audience at the
    // bottom) and to the right of the side elevation (seen from stage left).
    let ticks = c0_ticks(&downlight(&profile));
    assert_eq!(ticks.len(), 2, "{ticks:?}");
    let [x1, y1, x2, y2] = ticks[0];
    assert!(
        y2 < y1 - 10.0 && (x2 - x1).abs() < 0.2,
        "plan: {:?}",
        ticks[0]
    );
    let [x1, y1, x2, y2] = ticks[1];
    assert!(
        x2 > x1 + 10.0 && (y2 - y1).abs() < 0.2,
        "side: {:?}",
        ticks[1]
    );
    // Rolled 90°: C0 towards +x, stage right, which the plan draws to the
    // left; the side elevation looks along x and shows no tick.
    let ticks = c0_ticks(&scene(&common::downlight_text(
        &profile,
        "roll_deg = 90.0\n",
    )));
    assert_eq!(ticks.len(), 1, "{ticks:?}");
    let [x1, y1, x2, y2] = ticks[0];
    assert!(
        x2 < x1 - 10.0 && (y2 - y1).abs() < 0.2,
        "plan: {:?}",
        ticks[0]
    );
    // Spots and points have no frame, and no tick.
    let spot = scene(
        "schema = 1\n[[source]]\ntype = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 2.0]\nintensity = 5.0\nbeam_angle_deg = 20.0\nfield_angle_deg = 30.0\n",
    );
    assert!(c0_ticks(&spot).is_empty());
}

#[test]
fn the_labs_stage_views_draw_the_frame_the_library_resolves() {
    // The Lab draws C0 ticks and panel outlines from the scene file with
    // its own copy of the frame (crates/scaena-server/web/scene.js,
    // frameC0); it must agree with the library. Needs Node.js; skipped
    // with a message without it.
    if std::process::Command::new("node")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("skipped: node is not installed (the Lab's scene.js is not checked)");
        return;
    }
    let profile = ies_profile(&[0.0, 90.0, 180.0], &[1000.0, 400.0, 100.0]);
    let mut sources: Vec<serde_json::Value> = Vec::new();
    let mut want: Vec<DVec3> = Vec::new();
    let targets = [
        [0.0, 0.0, 0.0],
        [0.004, 0.0, -0.003],
        [2.0, 0.0, 1.0],
        [-3.0, 1.0, -2.0],
        [0.0, 0.5, -4.0],
        [4.0, 3.0, 0.0],
    ];
    for t in &targets {
        for (extra, field) in [
            ("", serde_json::json!({})),
            ("roll_deg = 37.5\n", serde_json::json!({ "roll_deg": 37.5 })),
            (
                "roll_deg = -120.0\n",
                serde_json::json!({ "roll_deg": -120.0 }),
            ),
            (
                "c0_towards = [0.2, 1.0, -0.1]\n",
                serde_json::json!({ "c0_towards": [0.2, 1.0, -0.1] }),
            ),
        ] {
            for panel in [false, true] {
                let s = if panel {
                    scene(&format!(
                        "schema = 1\n[[source]]\ntype = \"panel\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [{}, {}, {}]\npanel_size_m = [1.0, 0.5]\nintensity = 1.0\n{extra}",
                        t[0], t[1], t[2]
                    ))
                } else {
                    scene(&common::fixture_text(&profile, *t, extra))
                };
                want.push(scaena::source::c0_of(&s.sources[0]).unwrap());
                let mut js = serde_json::json!({ "position_m": [0.0, 3.0, 0.0], "aim_at_m": t });
                if panel {
                    js["type"] = "panel".into();
                    js["panel_size_m"] = serde_json::json!([1.0, 0.5]);
                } else {
                    js["ies_data"] = "IESNA:LM-63-2002".into();
                }
                for (key, v) in field.as_object().unwrap() {
                    js[key] = v.clone();
                }
                sources.push(js);
            }
        }
    }
    let module = format!(
        "{}/../scaena-server/web/scene.js",
        env!("CARGO_MANIFEST_DIR")
    );
    let script = format!(
        "import {{ frameC0 }} from {};\nconst sources = {};\nconsole.log(JSON.stringify(sources.map(frameC0)));\n",
        serde_json::to_string(&format!("file://{module}")).unwrap(),
        serde_json::Value::Array(sources)
    );
    let out = std::process::Command::new("node")
        .args(["--input-type=module", "-e", &script])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<[f64; 3]> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert!(
            DVec3::from_array(*g).distance(*w) < 1e-9,
            "case {i}: the Lab draws C0 {g:?}, the library resolves {w}"
        );
    }
}
