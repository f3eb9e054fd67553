//! How a profile faces around its aim (LM-63 type C orientation), and how
//! a spot's beam angle shows on a flat surface.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::scene;
use glam::DVec3;

/// An LM-63 file with γ = 0, 45, 90° and one candela value per C plane
/// (the same at every γ).
fn ies(horizontal: &[f64], candela: &[f64]) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let rows: Vec<String> = candela.iter().map(|&c| list(&[c, c, c])).collect();
    format!(
        "IESNA:LM-63-2002\n[TEST] generated\nTILT=NONE\n1 -1 1 3 {} 1 2 0 0 0\n1 1 0\n0 45 90\n{}\n{}\n",
        horizontal.len(),
        list(horizontal),
        rows.join("\n")
    )
}

/// A downlight 3 m above a floor, aimed straight down: its C0 plane points
/// towards +z (the documented default for a vertical aim).
fn downlight(profile: &str) -> scaena::scene::Scene {
    scene(&format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [4.0, 4.0]\nresolution = [4, 4]\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 0.0]\nies_data = '''\n{profile}'''\n"
    ))
}

/// The intensity the LM-63 convention gives towards the floor point `p`
/// from the downlight, written without the library: C0 towards +z, C
/// counter-clockwise seen from above, so C90 towards +x, C180 towards −z,
/// C270 towards −x; `i_of_c` is the file's I(C) unfolded on the circle.
fn expected_e(p: DVec3, i_of_c: &dyn Fn(f64) -> f64) -> f64 {
    let d = p - DVec3::new(0.0, 3.0, 0.0);
    let c = d.x.atan2(d.z).to_degrees().rem_euclid(360.0);
    let r2 = d.length_squared();
    let cos_t = 3.0 / r2.sqrt();
    i_of_c(c) * cos_t / r2
}

/// E at four floor points 1 m from the foot in the C0, C90, C180, C270
/// directions, against the independent formula.
fn check(what: &str, horizontal: &[f64], candela: &[f64], i_of_c: &dyn Fn(f64) -> f64) {
    let s = downlight(&ies(horizontal, candela));
    let src = &s.sources[0];
    for p in [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.7, 0.0, 0.4),
    ] {
        let e = scaena::illuminance::point_illuminance(&s, src, p, DVec3::Y);
        let want = expected_e(p, i_of_c);
        assert!(
            (e - want).abs() <= 1e-9 * want.max(1.0),
            "{what}: at {p} E = {e}, LM-63 gives {want}"
        );
    }
}

/// Linear interpolation of (C, I) pairs that cover [0, 360].
fn interp(table: &[(f64, f64)]) -> impl Fn(f64) -> f64 + '_ {
    move |c: f64| {
        for w in table.windows(2) {
            let ((c0, i0), (c1, i1)) = (w[0], w[1]);
            if c >= c0 && c <= c1 {
                return i0 + (i1 - i0) * (c - c0) / (c1 - c0);
            }
        }
        table[0].1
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
    let text = include_str!("../../../scenes/ies/asymmetric_flood_360.ies");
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
