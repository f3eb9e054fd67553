//! Tests of the IES parser and of the candela evaluation.

use super::*;
use proptest::prelude::*;
use std::f64::consts::PI;

const NARROW_SPOT: &str = include_str!("../../../../../scenes/ies/narrow_spot.ies");
const WIDE_FLOOD: &str = include_str!("../../../../../scenes/ies/wide_flood.ies");
const ASYMMETRIC_WASH: &str = include_str!("../../../../../scenes/ies/asymmetric_wash.ies");

fn parse(text: &str) -> IesProfile {
    match parse_ies(text) {
        Ok(p) => p,
        Err(e) => panic!("unexpected parse error: {e}"),
    }
}

fn parse_err(text: &str) -> IesError {
    match parse_ies(text) {
        Ok(_) => panic!("expected a parse error"),
        Err(e) => e,
    }
}

/// Independent check: midpoint rule over (γ, C) using only
/// `intensity_cd`, `n` × `2n` cells.
fn brute_flux(p: &IesProfile, n: u32) -> f64 {
    let d_gamma = PI / f64::from(n);
    let d_c = 2.0 * PI / f64::from(2 * n);
    let mut total = 0.0;
    for i in 0..n {
        let gamma = (f64::from(i) + 0.5) * d_gamma;
        for j in 0..2 * n {
            let c = (f64::from(j) + 0.5) * d_c;
            total += p.intensity_cd(gamma, c) * gamma.sin() * d_gamma * d_c;
        }
    }
    total
}

/// Builds an IES file from parts.
fn ies(header: &str, vertical: &[f64], horizontal: &[f64], candela: &[Vec<f64>]) -> String {
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut s = String::from("IESNA:LM-63-2002\n[TEST] unit test\nTILT=NONE\n");
    s.push_str(header);
    s.push('\n');
    s.push_str(&join(vertical));
    s.push('\n');
    s.push_str(&join(horizontal));
    s.push('\n');
    for row in candela {
        s.push_str(&join(row));
        s.push('\n');
    }
    s
}

fn header_line(n_v: usize, n_h: usize) -> String {
    format!("1 -1 1 {n_v} {n_h} 1 2 0 0 0\n1 1 10")
}

/// Uniform 1000 cd over a 0–30° cone (rotationally symmetric).
fn uniform_cone() -> String {
    let vertical: Vec<f64> = (0..=6).map(|i| f64::from(i) * 5.0).collect();
    ies(&header_line(7, 1), &vertical, &[0.0], &[vec![1000.0; 7]])
}

#[test]
fn uniform_cone_flux_matches_closed_form() {
    let p = parse(&uniform_cone());
    let expected = 2.0 * PI * 1000.0 * (1.0 - 30f64.to_radians().cos());
    assert!(
        (p.flux_lm() / expected - 1.0).abs() < 1e-12,
        "{} vs {expected}",
        p.flux_lm()
    );
    assert!((brute_flux(&p, 720) / expected - 1.0).abs() < 0.005);
    assert_eq!(p.peak_cd(), 1000.0);
    assert_eq!(p.intensity_cd(10f64.to_radians(), 1.0), 1000.0);
    assert_eq!(p.intensity_cd(30f64.to_radians(), 0.0), 1000.0);
    assert_eq!(p.intensity_cd(30.01f64.to_radians(), 0.0), 0.0);
    assert_eq!(p.intensity_cd(PI, 0.0), 0.0);
}

#[test]
fn narrow_spot_example() {
    let p = parse(NARROW_SPOT);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Rotational));
    assert_eq!(p.header.standard.as_deref(), Some("IESNA:LM-63-2002"));
    assert_eq!(p.keyword("manufac"), Some("SCAENA examples"));
    assert!(p.keyword("TEST").is_some());
    assert!(p.keyword("LUMCAT").is_some());
    assert!(
        p.keyword("LUMINAIRE")
            .is_some_and(|v| v.to_lowercase().contains("synthetic"))
    );
    assert!((p.peak_cd() - 20000.0).abs() < 1e-9);
    assert!((p.intensity_cd(0.0, 0.0) - 20000.0).abs() < 1e-9);
    // Rotational symmetry: any azimuth gives the same value.
    let g = 7f64.to_radians();
    for c in [0.0, 1.0, 2.5, -4.0, 100.0] {
        assert_eq!(p.intensity_cd(g, c), p.intensity_cd(g, 0.0));
    }
    // I = I0 cos^n γ with 50 % at 10°: closed-form flux 2π I0 / (n + 1).
    let n = 0.5f64.ln() / 10f64.to_radians().cos().ln();
    let expected = 2.0 * PI * 20000.0 / (n + 1.0);
    assert!(
        (p.flux_lm() / expected - 1.0).abs() < 0.005,
        "{} vs {expected}",
        p.flux_lm()
    );
    let beam = p.full_angle_at_fraction_deg(0.5).expect("has a beam");
    assert!((beam - 20.0).abs() < 0.5, "beam {beam}");
}

#[test]
fn wide_flood_example() {
    let p = parse(WIDE_FLOOD);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Rotational));
    assert_eq!(p.header.candela_multiplier, 10.0);
    // The file stores I/10; the multiplier restores 4000 cd.
    assert!((p.peak_cd() - 4000.0).abs() < 1e-9);
    let n = 0.5f64.ln() / 30f64.to_radians().cos().ln();
    let expected = 2.0 * PI * 4000.0 / (n + 1.0);
    assert!(
        (p.flux_lm() / expected - 1.0).abs() < 0.005,
        "{} vs {expected}",
        p.flux_lm()
    );
    let beam = p.full_angle_at_fraction_deg(0.5).expect("has a beam");
    assert!((beam - 60.0).abs() < 0.5, "beam {beam}");
    // Upper hemisphere is dark.
    assert_eq!(p.intensity_cd(120f64.to_radians(), 0.3), 0.0);
}

#[test]
fn asymmetric_wash_example() {
    let p = parse(ASYMMETRIC_WASH);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral));
    assert_eq!(p.horizontal_deg.len(), 9);
    assert!(
        p.keyword("MORE").is_none(),
        "[MORE] is folded into the previous keyword"
    );
    assert!(p.keyword("OTHER").is_some_and(|v| v.contains('\n')));
    // Peak of the tilted lobe on the C0 side at γ = 15°.
    assert!((p.peak_cd() - 3000.0).abs() < 1e-9);
    assert!((p.intensity_cd(15f64.to_radians(), 0.0) - 3000.0).abs() < 1e-9);
    // Bilateral symmetry: C and 360° − C agree; C0 and C180 differ.
    for c_deg in [10.0, 45.0, 100.0, 170.0] {
        for g_deg in [5.0, 20.0, 47.0] {
            let a = p.intensity_cd(f64::to_radians(g_deg), f64::to_radians(c_deg));
            let b = p.intensity_cd(f64::to_radians(g_deg), f64::to_radians(360.0 - c_deg));
            assert!(
                (a - b).abs() < 1e-9 * a.max(1.0),
                "C = {c_deg}, γ = {g_deg}"
            );
        }
    }
    let toward = p.intensity_cd(40f64.to_radians(), 0.0);
    let away = p.intensity_cd(40f64.to_radians(), PI);
    assert!(toward > 2.0 * away, "{toward} vs {away}");
    // Negative gamma in the C0 plane is the C180 half-plane.
    let g = 30f64.to_radians();
    assert!((p.intensity_cd(-g, 0.0) - p.intensity_cd(g, PI)).abs() < 1e-9);
    // Flux agrees with an independent integration of the interpolant.
    let flux = p.flux_lm();
    let brute = brute_flux(&p, 720);
    assert!((flux / brute - 1.0).abs() < 0.005, "{flux} vs {brute}");
    // And with the analytic cos^n lobe it samples (22.5° C grid, 5° γ grid).
    let n = 0.5f64.ln() / 35f64.to_radians().cos().ln();
    let analytic = 2.0 * PI * 3000.0 / (n + 1.0);
    assert!(
        (flux / analytic - 1.0).abs() < 0.005,
        "{flux} vs {analytic}"
    );
}

/// A profile whose intensity depends on C, for the symmetry layouts.
fn c_dependent(horizontal: &[f64]) -> IesProfile {
    let vertical = [0.0, 30.0, 60.0, 90.0];
    let rows: Vec<Vec<f64>> = horizontal
        .iter()
        .map(|h| vec![100.0 + h, 80.0 + h, 40.0 + h, 0.0])
        .collect();
    parse(&ies(
        &header_line(4, horizontal.len()),
        &vertical,
        horizontal,
        &rows,
    ))
}

#[test]
fn quadrant_symmetry() {
    let p = c_dependent(&[0.0, 45.0, 90.0]);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Quadrant));
    let g = 30f64.to_radians();
    let at = |c_deg: f64| p.intensity_cd(g, c_deg.to_radians());
    assert!((at(30.0) - 110.0).abs() < 1e-9);
    for mirrored in [150.0, 210.0, 330.0, -30.0] {
        assert!((at(mirrored) - at(30.0)).abs() < 1e-9, "{mirrored}");
    }
    assert!((at(90.0) - 170.0).abs() < 1e-9);
    assert!((at(270.0) - 170.0).abs() < 1e-9);
    assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
}

#[test]
fn bilateral_90_to_270_symmetry() {
    let p = c_dependent(&[90.0, 180.0, 270.0]);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral90To270));
    let g = 0.0;
    let at = |c_deg: f64| p.intensity_cd(g, c_deg.to_radians());
    // C = 0 mirrors to 180, C = 45 to 135, C = 315 to 225.
    assert!((at(0.0) - 280.0).abs() < 1e-9);
    assert!((at(45.0) - at(135.0)).abs() < 1e-9);
    assert!((at(315.0) - at(225.0)).abs() < 1e-9);
    assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
}

#[test]
fn full_circle_wraps_round() {
    let p = c_dependent(&[0.0, 90.0, 180.0, 270.0]);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Full));
    let at = |c_deg: f64| p.intensity_cd(0.0, c_deg.to_radians());
    assert!((at(270.0) - 370.0).abs() < 1e-9);
    // Halfway between 270 (370 cd) and 360 ≡ 0 (100 cd).
    assert!((at(315.0) - 235.0).abs() < 1e-9);
    assert!((at(-45.0) - 235.0).abs() < 1e-9);
    assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
    let q = c_dependent(&[0.0, 120.0, 240.0, 360.0]);
    assert_eq!(q.symmetry(), Some(HorizontalSymmetry::Full));
    assert!((q.flux_lm() / brute_flux(&q, 720) - 1.0).abs() < 0.005);
}

#[test]
fn multiplier_and_ballast_factor_are_applied() {
    let text = ies(
        "1 1000 2.5 2 1 1 1 1 2 0.5\n0.8 1 100",
        &[0.0, 90.0],
        &[0.0],
        &[vec![10.0, 0.0]],
    );
    let p = parse(&text);
    assert!((p.peak_cd() - 20.0).abs() < 1e-12);
    assert_eq!(p.header.units_type, 1);
    assert!((p.header.width_m - 0.3048).abs() < 1e-12);
    assert!((p.header.length_m - 0.6096).abs() < 1e-12);
    assert_eq!(p.header.lumens_per_lamp, 1000.0);
    assert_eq!(p.header.input_watts, 100.0);
    assert_eq!(p.header.ballast_factor, 0.8);
}

#[test]
fn numbers_may_be_split_and_comma_separated() {
    let text = "TILT=NONE\r\n1,-1,1,3\r\n1 1 2 0 0 0 1\r\n1\r\n10 0,20,\r\n40 0\r\n5 ,5, 0\r\n";
    let p = parse(text);
    assert_eq!(p.header.standard, None);
    assert_eq!(p.vertical_deg, vec![0.0, 20.0, 40.0]);
    assert_eq!(p.candela, vec![vec![5.0, 5.0, 0.0]]);
    assert_eq!(p.header.input_watts, 10.0);
}

#[test]
fn lm63_1986_free_text_and_2019_standard_line() {
    let p =
        parse("Some lab\nSome luminaire\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 1\n");
    assert_eq!(p.keywords.len(), 2);
    assert_eq!(p.keywords.first().map(|k| k.0.as_str()), Some(""));
    let p = parse(
        "IES:LM-63-2019\n[TEST] x\n[MORE] y\nTILT = none\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 1\n",
    );
    assert_eq!(p.header.standard.as_deref(), Some("IES:LM-63-2019"));
    assert_eq!(p.keyword("test"), Some("x\ny"));
}

#[test]
fn malformed_inputs_give_line_numbers() {
    let good = uniform_cone();
    // Line 4 is the first numeric header line, 6 the vertical angles,
    // 7 the horizontal angles, 8 the candela values.
    let cases: Vec<(String, usize, &str)> = vec![
        (
            good.replace("TILT=NONE", "TILT=INCLUDE"),
            3,
            "TILT=INCLUDE is not supported",
        ),
        (
            good.replace("TILT=NONE", "TILT=lamp.tlt"),
            3,
            "only TILT=NONE",
        ),
        (good.replace("TILT=NONE\n", ""), 7, "expected a TILT= line"),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 7 x"),
            4,
            "expected number of horizontal angles (a number), found \"x\"",
        ),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 9 1"),
            7,
            "vertical angles must increase, found 0 after 30",
        ),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 7 2"),
            8,
            "horizontal angles must be between 0 and 360 degrees",
        ),
        (
            good.replace("1000 1000 1000 1000", "1000 1000 1000"),
            8,
            "expected 7 candela values for horizontal angle 0, found 6 numbers before end of file",
        ),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 5 1"),
            6,
            "horizontal angles must",
        ),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 10001 1"),
            4,
            "number of vertical angles must be a whole number from 2 to 10000",
        ),
        (
            good.replace("1 -1 1 7 1", "1 -1 1 7 20000"),
            4,
            "number of horizontal angles must be a whole number from 1 to 10000",
        ),
        (good.replace("1 -1 1 7 1 1", "1 -1 1 7 1 2"), 4, "type B"),
        (
            good.replace("1 -1 1 7 1 1 2", "1 -1 1 7 1 1 3"),
            4,
            "units type must be 1 (feet) or 2 (metres)",
        ),
        (
            good.replace("0 5 10", "0 10 5"),
            6,
            "vertical angles must increase",
        ),
        (
            good.replace("0 5 10", "0 NaN 10"),
            6,
            "vertical angles must be finite",
        ),
        (
            good.replace("1000 1000 1000", "1000 -3 1000"),
            8,
            "candela values must be finite and >= 0, found -3",
        ),
        (
            good.replace("1000 1000 1000", "1000 nan 1000"),
            8,
            "candela values must be finite and >= 0, found NaN",
        ),
        (
            good.replace("1000 1000 1000", "1000 inf 1000"),
            8,
            "candela values must be finite and >= 0, found inf",
        ),
        (
            good.replace("1000 1000 1000", "1000 1e400 1000"),
            8,
            "candela values must be finite",
        ),
        (
            good.replace("1000 1000 1000", "1000 1e25 1000"),
            8,
            "above the limit",
        ),
        (format!("{good}7\n"), 9, "expected end of data"),
        (
            good.replace("\n1 1 10\n", "\ninf 1 10\n"),
            5,
            "ballast factor must be a finite number",
        ),
    ];
    for (text, line, needle) in cases {
        let e = parse_err(&text);
        assert_eq!(e.line, line, "{e} (wanted line {line}: {needle})");
        assert!(e.to_string().contains(needle), "{e} (wanted {needle})");
        assert!(e.to_string().starts_with(&format!("line {line}: ")));
    }
}

#[test]
fn truncated_file_reports_count_found() {
    let good = uniform_cone();
    // Cut in the middle of the vertical angles (after "0 5 10").
    let cut = good.find("0 5 10").map_or(0, |i| i + 6);
    let e = parse_err(good.get(..cut).unwrap_or(""));
    assert_eq!(
        e.to_string(),
        "line 6: expected 7 vertical angles, found 3 numbers before end of file"
    );
    // Every prefix of the file is an error or (for the whole file) a success.
    for end in 0..good.len() {
        let prefix = good.get(..end).unwrap_or("");
        if let Ok(p) = parse_ies(prefix) {
            // Only possible when just the final digits/newline are cut.
            assert_eq!(p.vertical_deg.len(), 7);
        }
    }
}

#[test]
fn empty_and_garbage_inputs() {
    assert_eq!(parse_err("").line, 1);
    assert!(parse_err("").message.contains("TILT"));
    assert!(
        parse_err("TILT=NONE")
            .message
            .contains("expected number of lamps, found end of file")
    );
    assert!(
        parse_err("\u{feff}TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n")
            .message
            .contains("candela")
    );
    let huge = format!(
        "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 {}\n",
        "9".repeat(400)
    );
    assert!(parse_err(&huge).message.contains("finite"));
    let long_token = format!(
        "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 {}\n",
        "x".repeat(400)
    );
    assert!(parse_err(&long_token).to_string().len() < 200);
}

#[test]
fn intensity_handles_odd_angles() {
    let p = parse(ASYMMETRIC_WASH);
    for (g, c) in [
        (f64::NAN, 0.0),
        (0.0, f64::INFINITY),
        (f64::MAX, 1.0),
        (1.0, -f64::MAX),
        (-1e-300, -1e-300),
        (7.0 * PI, 3.0),
    ] {
        let v = p.intensity_cd(g, c);
        assert!(v.is_finite() && v >= 0.0, "({g}, {c}) -> {v}");
    }
    assert_eq!(p.intensity_cd(f64::NAN, 0.0), 0.0);
    // γ = 2π + x is the same direction as x.
    let a = p.intensity_cd(0.3, 0.2);
    let b = p.intensity_cd(0.3 + 2.0 * PI, 0.2);
    assert!((a - b).abs() < 1e-6 * a);
}

#[test]
fn edited_profiles_do_not_panic() {
    let mut p = parse(ASYMMETRIC_WASH);
    p.candela.truncate(2);
    if let Some(row) = p.candela.first_mut() {
        row.truncate(3);
    }
    let _ = p.intensity_cd(0.5, 2.0);
    let _ = p.flux_lm();
    p.horizontal_deg = vec![10.0, 20.0];
    assert_eq!(p.symmetry(), None);
    assert_eq!(p.intensity_cd(0.5, 2.0), 0.0);
    assert_eq!(p.flux_lm(), 0.0);
    p.vertical_deg.clear();
    p.horizontal_deg.clear();
    p.candela.clear();
    assert_eq!(p.peak_cd(), 0.0);
    assert_eq!(p.intensity_cd(0.0, 0.0), 0.0);
    assert_eq!(p.angle_at_fraction_deg(0.0, 0.5), None);
}

fn check_profile(p: &IesProfile) {
    let peak = p.peak_cd();
    for (g, c) in [(0.0, 0.0), (0.3, 1.0), (1.5, 4.0), (3.0, -2.0), (-0.7, 9.0)] {
        let v = p.intensity_cd(g, c);
        assert!(v.is_finite() && v >= 0.0 && v <= peak * (1.0 + 1e-12) + 1e-300);
    }
    let flux = p.flux_lm();
    assert!(flux.is_finite() && flux >= -1e-9 * peak.max(1.0));
    let _ = p.full_angle_at_fraction_deg(0.5);
}

#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, char),
    Delete(usize, usize),
    Insert(usize, String),
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    let interesting = prop::sample::select(vec![
        "0", "-", "-1", ",", " ", "\n", "nan", "inf", "1e999", "99999", "10001", "x", "[", "]",
        "TILT=", "INCLUDE", ".", "e", "\r", "\u{feff}", "é", "180", "360", "0.0",
    ]);
    prop_oneof![
        (any::<usize>(), any::<char>()).prop_map(|(i, c)| Edit::Replace(i, c)),
        (any::<usize>(), 0usize..40).prop_map(|(i, n)| Edit::Delete(i, n)),
        (any::<usize>(), interesting).prop_map(|(i, s)| Edit::Insert(i, s.to_string())),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for e in edits {
        let len = chars.len().max(1);
        match e {
            Edit::Replace(i, c) => {
                if let Some(slot) = chars.get_mut(i % len) {
                    *slot = *c;
                }
            }
            Edit::Delete(i, n) => {
                let start = (i % len).min(chars.len());
                let end = (start + n).min(chars.len());
                chars.drain(start..end);
            }
            Edit::Insert(i, s) => {
                let at = (i % len).min(chars.len());
                for (k, c) in s.chars().enumerate() {
                    chars.insert(at + k, c);
                }
            }
        }
    }
    chars.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_strings_never_panic(s in ".{0,400}") {
        if let Ok(p) = parse_ies(&s) {
            check_profile(&p);
        }
    }

    #[test]
    fn random_numeric_soup_never_panics(s in "(TILT=NONE\n)?[0-9 ,.\\-e\n]{0,300}") {
        if let Ok(p) = parse_ies(&s) {
            check_profile(&p);
        }
    }

    #[test]
    fn mutated_valid_files_never_panic(
        which in 0usize..4,
        edits in prop::collection::vec(edit_strategy(), 1..6),
    ) {
        let base = match which {
            0 => NARROW_SPOT.to_string(),
            1 => WIDE_FLOOD.to_string(),
            2 => ASYMMETRIC_WASH.to_string(),
            _ => uniform_cone(),
        };
        let text = apply(&base, &edits);
        match parse_ies(&text) {
            Ok(p) => check_profile(&p),
            Err(e) => prop_assert!(e.line >= 1 && e.line <= text.split('\n').count().max(1)),
        }
    }

    #[test]
    fn intensity_is_finite_for_any_direction(g in any::<f64>(), c in any::<f64>()) {
        let p = parse(ASYMMETRIC_WASH);
        let v = p.intensity_cd(g, c);
        prop_assert!(v.is_finite() && v >= 0.0);
    }
}

#[test]
fn huge_and_tiny_values_are_printed_short_in_errors() {
    // (Rust prints 1e300 as 301 digits; the messages use scene::num.)
    let text = ies(
        "1 -1 -1e300 2 1 1 2 0 0 0\n1 1 10",
        &[0.0, 10.0],
        &[0.0],
        &[vec![1.0, 1.0]],
    );
    let e = parse_err(&text).to_string();
    assert!(e.contains("found -1e300") && e.len() < 200, "{e}");
}
