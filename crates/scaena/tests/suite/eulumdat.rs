//! EULUMDAT (`.ldt`) profiles: every symmetry indicator parses, an
//! asymmetric profile lights the floor on the side the (C, γ) convention
//! says (checked against I(γ, C)·cosθ/r² written without the library), and
//! an LDT file gives the same light as the equivalent IES file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use common::{downlight, downlight_e, interp};
use glam::DVec3;
use scaena::photometry::{HorizontalSymmetry, parse_ies, parse_ldt};
use scaena::scene::{FileLoader, parse_toml, resolve_scene};

/// A EULUMDAT file: γ = 0, 45, 90°, `mc` C-planes `dc` apart, the stored
/// planes' values (cd/klm, the same at every γ), one lamp set of `flux` lm.
fn ldt(isym: u8, mc: usize, stored: &[f64], flux: f64) -> String {
    let dc = 360.0 / mc as f64;
    let mut lines: Vec<String> = vec![
        "SCAENA test profile".into(),
        "3".into(),
        isym.to_string(),
        mc.to_string(),
        format!("{dc}"),
        "3".into(),
        "45".into(),
        "report 1".into(),
        "test luminaire".into(),
        "T-1".into(),
        "test.ldt".into(),
        "2026-12-17".into(),
    ];
    for v in ["200", "200", "100", "150", "150", "0", "0", "0", "0"] {
        lines.push(v.into());
    }
    for v in [
        "100",
        "80",
        "1",
        "0",
        "1",
        "1",
        "LED",
        &format!("{flux}"),
        "3200K",
        "90",
        "40",
    ] {
        lines.push(v.into());
    }
    for _ in 0..10 {
        lines.push("0.5".into());
    }
    for i in 0..mc {
        lines.push(format!("{}", i as f64 * dc));
    }
    for g in ["0", "45", "90"] {
        lines.push(g.into());
    }
    for &v in stored {
        for _ in 0..3 {
            lines.push(format!("{v}"));
        }
    }
    lines.join("\r\n") + "\r\n"
}

fn parsed(text: &str) -> scaena::photometry::IesProfile {
    parse_ldt(text).unwrap_or_else(|e| panic!("{e}"))
}

/// I at γ = 45° (in the table), azimuth `c` degrees.
fn at(p: &scaena::photometry::IesProfile, c: f64) -> f64 {
    p.intensity_cd(45f64.to_radians(), c.to_radians())
}

#[test]
fn every_symmetry_indicator_parses_and_unfolds() {
    // Isym 1: one plane; 2000 lm scales cd/klm by 2.
    let p = parsed(&ldt(1, 1, &[100.0], 2000.0));
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Rotational));
    for c in [0.0, 77.0, 300.0] {
        assert!((at(&p, c) - 200.0).abs() < 1e-9);
    }
    assert_eq!(p.keyword("LUMINAIRE"), Some("test luminaire"));

    // Isym 0: all 4 planes, C0 100, C90 400, C180 200, C270 50.
    let p = parsed(&ldt(0, 4, &[100.0, 400.0, 200.0, 50.0], 1000.0));
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Full));
    for (c, want) in [
        (0.0, 100.0),
        (90.0, 400.0),
        (180.0, 200.0),
        (270.0, 50.0),
        (315.0, 75.0),
    ] {
        assert!(
            (at(&p, c) - want).abs() < 1e-9,
            "Isym 0 C{c}: {}",
            at(&p, c)
        );
    }

    // Isym 2: C0…C180 stored (Mc = 4: C0, C90, C180), mirrored C ↦ 360 − C.
    let p = parsed(&ldt(2, 4, &[100.0, 400.0, 200.0], 1000.0));
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral));
    for (c, want) in [(0.0, 100.0), (90.0, 400.0), (180.0, 200.0), (270.0, 400.0)] {
        assert!(
            (at(&p, c) - want).abs() < 1e-9,
            "Isym 2 C{c}: {}",
            at(&p, c)
        );
    }

    // Isym 3: C270, C0, C90 stored (in that order), mirrored C ↦ 180 − C:
    // C180 takes C0's value.
    let p = parsed(&ldt(3, 4, &[50.0, 100.0, 400.0], 1000.0));
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral90To270));
    for (c, want) in [
        (0.0, 100.0),
        (90.0, 400.0),
        (180.0, 100.0),
        (270.0, 50.0),
        (315.0, 75.0),
    ] {
        assert!(
            (at(&p, c) - want).abs() < 1e-9,
            "Isym 3 C{c}: {}",
            at(&p, c)
        );
    }

    // Isym 4: C0…C90 stored (Mc = 8: C0, C45, C90).
    let p = parsed(&ldt(4, 8, &[100.0, 250.0, 400.0], 1000.0));
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Quadrant));
    for (c, want) in [
        (0.0, 100.0),
        (45.0, 250.0),
        (90.0, 400.0),
        (135.0, 250.0),
        (180.0, 100.0),
        (270.0, 400.0),
    ] {
        assert!(
            (at(&p, c) - want).abs() < 1e-9,
            "Isym 4 C{c}: {}",
            at(&p, c)
        );
    }
}

#[test]
fn malformed_files_are_refused_with_the_line() {
    let good = ldt(0, 4, &[100.0, 400.0, 200.0, 50.0], 1000.0);
    let lines: Vec<&str> = good.split("\r\n").collect();
    let with = |no: usize, text: &str| {
        let mut l = lines.clone();
        l[no - 1] = text;
        l.join("\n")
    };
    for (text, line, needle) in [
        (with(3, "7"), 3, "symmetry indicator"),
        (with(4, "x"), 4, "Mc"),
        (with(6, "1"), 6, "Ng"),
        (with(24, "-1"), 24, "conversion factor"),
        (with(29, "0"), 29, "lamp flux"),
        (with(29, "NaN"), 29, "lamp flux"),
        (with(45, "90"), 45, "C angles must increase"),
        (with(49, "190"), 49, "gamma angles"),
        (with(51, "-3"), 51, "intensities must be >= 0"),
        (lines[..35].join("\n"), 33, "direct ratios"),
        (format!("{good}7\n"), 62, "end of data"),
        (ldt(3, 6, &[1.0; 4], 1000.0), 4, "divisible by 4"),
        (ldt(2, 3, &[1.0; 2], 1000.0), 4, "even number"),
    ] {
        match parse_ldt(&text) {
            Ok(_) => panic!("accepted a file with {needle}"),
            Err(e) => {
                assert_eq!(e.line, line, "{e}");
                assert!(e.message.contains(needle), "{e}");
            }
        }
    }
}

fn check(what: &str, text: &str, table: &[(f64, f64)]) {
    let s = downlight(text);
    let i_of_c = interp(table);
    for p in [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.7, 0.0, 0.4),
        DVec3::new(-0.3, 0.0, -0.9),
    ] {
        let e = scaena::illuminance::point_illuminance(&s, &s.sources[0], p, DVec3::Y);
        let want = downlight_e(p, &i_of_c);
        assert!(
            (e - want).abs() <= 1e-9 * want.max(1.0),
            "{what}: at {p} E = {e}, the (C, γ) convention gives {want}"
        );
    }
}

#[test]
fn asymmetric_ldt_profiles_light_the_side_the_c_angles_say() {
    // Isym 0: brightest at C90, so the floor is brightest at +x.
    check(
        "Isym 0",
        &ldt(0, 4, &[200.0, 1000.0, 400.0, 100.0], 1000.0),
        &[
            (0.0, 200.0),
            (90.0, 1000.0),
            (180.0, 400.0),
            (270.0, 100.0),
            (360.0, 200.0),
        ],
    );
    // Isym 3: stored C270 100, C0 400, C90 1000; C180 mirrors C0.
    check(
        "Isym 3",
        &ldt(3, 4, &[100.0, 400.0, 1000.0], 1000.0),
        &[
            (0.0, 400.0),
            (90.0, 1000.0),
            (180.0, 400.0),
            (270.0, 100.0),
            (360.0, 400.0),
        ],
    );
    // Isym 2: C0 1000, C90 400, C180 100.
    check(
        "Isym 2",
        &ldt(2, 4, &[1000.0, 400.0, 100.0], 1000.0),
        &[
            (0.0, 1000.0),
            (90.0, 400.0),
            (180.0, 100.0),
            (270.0, 400.0),
            (360.0, 1000.0),
        ],
    );
    // Isym 4: C0 1000, C90 100.
    check(
        "Isym 4",
        &ldt(4, 4, &[1000.0, 100.0], 1000.0),
        &[
            (0.0, 1000.0),
            (90.0, 100.0),
            (180.0, 1000.0),
            (270.0, 100.0),
            (360.0, 1000.0),
        ],
    );
    // And the bright side is +x on a rendered floor, not just at points.
    let s = downlight(&ldt(0, 4, &[200.0, 1000.0, 400.0, 100.0], 1000.0));
    let r = common::render(&s);
    let e = &r.surfaces[0];
    let (nx, ny, y) = (e.nx, e.ny, e.illuminance());
    let row = ny / 2;
    let left = y[row * nx];
    let right = y[row * nx + nx - 1];
    assert!(right > 3.0 * left, "column 0 is −x: {left} vs +x {right}");
}

/// The same profile written as LM-63: γ = 0, 45, 90, C0…C360.
fn equivalent_ies() -> String {
    "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 5 1 2 0 0 0\n1 1 0\n0 45 90\n0 90 180 270 360\n\
     200 200 200\n1000 1000 1000\n400 400 400\n100 100 100\n200 200 200\n"
        .to_string()
}

#[test]
fn an_ldt_file_lights_the_stage_as_the_equivalent_ies_file() {
    let from_ldt = parsed(&ldt(0, 4, &[200.0, 1000.0, 400.0, 100.0], 1000.0));
    let from_ies = parse_ies(&equivalent_ies()).unwrap();
    assert_eq!(from_ldt.horizontal_deg, from_ies.horizontal_deg);
    assert_eq!(from_ldt.vertical_deg, from_ies.vertical_deg);
    assert_eq!(from_ldt.candela, from_ies.candela);
    assert!((from_ldt.flux_lm() - from_ies.flux_lm()).abs() < 1e-9 * from_ies.flux_lm());

    // Through the scene: an `ies` path ending in .ldt reads EULUMDAT.
    struct Files;
    impl FileLoader for Files {
        fn load(&self, path: &str) -> Result<String, String> {
            match path {
                "flood.LDT" => Ok(ldt(0, 4, &[200.0, 1000.0, 400.0, 100.0], 1000.0)),
                "flood.ies" => Ok(equivalent_ies()),
                _ => Err(format!("no file {path}")),
            }
        }
    }
    let scene_with = |path: &str| {
        let text = format!(
            "schema = 1\n[settings]\nunits = \"photometric\"\n{}[[source]]\nposition_m = [0.3, 4.0, 1.0]\naim_at_m = [0.0, 0.0, 4.0]\nies = \"{path}\"\n",
            common::wall(5.0, 6.0, 4.0, 2.0, 12, 8)
        );
        resolve_scene(&parse_toml(&text).unwrap(), &Files).unwrap_or_else(|e| panic!("{e}"))
    };
    let a = common::render(&scene_with("flood.LDT"));
    let b = common::render(&scene_with("flood.ies"));
    assert_eq!(a.surfaces[0].rgb, b.surfaces[0].rgb);

    // A broken .ldt names the field, the format, the file and the line.
    struct Broken;
    impl FileLoader for Broken {
        fn load(&self, _: &str) -> Result<String, String> {
            Ok(ldt(0, 4, &[200.0, 1000.0, 400.0, 100.0], 1000.0).replacen(
                "\r\n0\r\n",
                "\r\n9\r\n",
                1,
            ))
        }
    }
    let text = "schema = 1\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\nies = \"bad.ldt\"\n";
    let err = resolve_scene(&parse_toml(text).unwrap(), &Broken)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("source[0].ies: EULUMDAT profile \"bad.ldt\": line 3"),
        "{err}"
    );
    // Inline, the field is ies_data (IES, and EULUMDAT without a TILT= line).
    let broken = Broken.load("").unwrap();
    let inline = format!(
        "schema = 1\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\nies_data = {}\n",
        scaena::scene::quoted(&broken)
    );
    let err = resolve_scene(&parse_toml(&inline).unwrap(), &scaena::scene::NoFiles)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("source[0].ies_data: EULUMDAT profile (ies_data has no TILT= line"),
        "{err}"
    );
    let inline = "schema = 1\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\nies_data = \"IESNA:LM-63-2002\\nTILT=NONE\\n1 1000 1 2 1 1 2 0 0 0\\n\"\n";
    let err = resolve_scene(&parse_toml(inline).unwrap(), &scaena::scene::NoFiles)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("source[0].ies_data: IES profile: line"),
        "{err}"
    );
}

#[test]
fn the_shipped_ldt_example_parses_and_has_light() {
    let text = include_str!("../../../../scenes/ies/cyc_flood.ldt");
    let p = parsed(text);
    assert!(p.peak_cd() > 0.0);
    assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral90To270));
}

#[test]
fn the_shipped_ldt_scene_throws_its_c90_lobe_towards_stage_right() {
    struct Dir;
    impl FileLoader for Dir {
        fn load(&self, path: &str) -> Result<String, String> {
            std::fs::read_to_string(format!(
                "{}/../../scenes/{path}",
                env!("CARGO_MANIFEST_DIR")
            ))
            .map_err(|e| e.to_string())
        }
    }
    let text = include_str!("../../../../scenes/ldt_cyc.toml");
    let s = resolve_scene(&parse_toml(text).unwrap(), &Dir).unwrap_or_else(|e| panic!("{e}"));
    let src = &s.sources[0];
    let floor =
        |x: f64| scaena::illuminance::point_illuminance(&s, src, DVec3::new(x, 0.0, 2.0), DVec3::Y);
    // 4.5 m up, the lobe 35° off the axis: brightest near x = 3.15 m.
    assert!(
        floor(3.0) > 5.0 * floor(-3.0),
        "{} vs {}",
        floor(3.0),
        floor(-3.0)
    );
}
