//! Bad input of any kind gets a clear error that says where and what.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use scaena::scene::{Format, NoFiles, Spans, decode_text, parse_json, parse_toml, resolve_scene};
use scaena::{Location, SceneError};

const GOOD: &str = include_str!("../../../../scenes/note_b.toml");

fn resolve(text: &str) -> Result<scaena::scene::Scene, SceneError> {
    resolve_scene(&parse_toml(text)?, &NoFiles)
}

fn err(text: &str) -> SceneError {
    match resolve(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

fn replaced(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

#[test]
fn every_shipped_scene_resolves() {
    for p in scaena::presets::PRESETS {
        scaena::presets::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err("schema = 1\n[settings\nepsilon_m2 = 1\n");
    assert!(matches!(e.location, Location::Text { line: 2, .. }), "{e}");
    let bad = replaced("intensity = 8.0", "intensity = \"bright\"");
    let e = err(&bad);
    let (line, _) = e.line_column().unwrap_or_else(|| panic!("{e}"));
    assert_eq!(
        bad.lines().nth(line - 1).map(str::trim),
        Some("intensity = \"bright\"")
    );
}

#[test]
fn malformed_json_reports_line_and_column() {
    let e = parse_json("{\n  \"schema\": 1,\n  \"source\": [ {\"position_m\": [1, 2] } ]\n}")
        .unwrap_err();
    assert_eq!(e.line_column().map(|p| p.0), Some(3), "{e}");
    let e = parse_json("{\"schema\": 1, \"source\": [], \"nonsense\": true}").unwrap_err();
    assert!(e.message.contains("nonsense"), "{e}");
}

#[test]
fn unknown_fields_are_named() {
    let e = err(&replaced(
        "intensity = 8.0",
        "intensity = 8.0\nbrightness = 3",
    ));
    assert!(e.message.contains("brightness"), "{e}");
    let e = err(&replaced("kind = \"person\"", "kind = \"ghost\""));
    assert!(e.message.contains("ghost"), "{e}");
}

#[test]
fn impossible_values_name_the_field_and_what_is_allowed() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "intensity = 8.0",
            "intensity = -8.0",
            "source[0].intensity",
            "between 0",
        ),
        (
            "diameter_m = 0.3",
            "diameter_m = -0.3",
            "source[0].diameter_m",
            "more than 0 and at most 50 m",
        ),
        (
            "diameter_m = 0.3",
            "diameter_m = nan",
            "source[0].diameter_m",
            "finite",
        ),
        (
            "intensity = 8.0",
            "intensity = inf",
            "source[0].intensity",
            "finite",
        ),
        (
            "resolution = [100, 50]",
            "resolution = [0, 50]",
            "surface[0].resolution[0]",
            "between 1 and 4096",
        ),
        (
            "resolution = [100, 50]",
            "resolution = [100000, 50]",
            "surface[0].resolution[0]",
            "between 1 and 4096",
        ),
        (
            "resolution = [100, 50]",
            "resolution = [4096, 4096]\n",
            "",
            "",
        ),
        (
            "subsources = 16",
            "subsources = 0",
            "source[0].subsources",
            "between 1 and 4096",
        ),
        (
            "subsources = 16",
            "subsources = 1000000",
            "source[0].subsources",
            "between 1 and 4096",
        ),
        (
            "epsilon_m2 = 1e-4",
            "epsilon_m2 = -1",
            "settings.epsilon_m2",
            "between 0 and 1",
        ),
        (
            "position_m = [-1.5, 2.8, 0.5]",
            "position_m = [0.0, 1.0, 2.5]",
            "source[0].position_m",
            "occluder \"person\"",
        ),
        (
            "position_m = [-1.5, 2.8, 0.5]",
            "position_m = [0.0, 1.0, 5.0]",
            "source[0].position_m",
            "plane of surface",
        ),
        (
            "position_m = [-1.5, 2.8, 0.5]",
            "position_m = [1e12, 2.8, 0.5]",
            "source[0].position_m[0]",
            "outside the stage: each coordinate must be between -10000 and 10000 m",
        ),
        (
            "colour = \"warm-white\"",
            "colour = \"octarine\"",
            "source[0].colour",
            "unknown colour",
        ),
        (
            "colour = \"warm-white\"",
            "colour = [1.0, -1.0, 0.0]",
            "source[0].colour[1]",
            "between 0 and 1e6",
        ),
        (
            "colour = \"warm-white\"",
            "colour = { cct_k = 100 }",
            "source[0].colour.cct_k",
            "1000",
        ),
        (
            "type = \"soft\"",
            "type = \"laser\"",
            "source[0].type",
            "point, soft, panel, spot",
        ),
        (
            "normal = [0.0, 0.0, -1.0]",
            "normal = [0.0, 0.0, 0.0]",
            "surface[0].normal",
            "non-zero",
        ),
        (
            "size_m = [6.0, 3.0]",
            "size_m = [6.0, 0.0]",
            "surface[0].size_m[1]",
            "must be between 0.001 and 1000 m, got 0",
        ),
        (
            "size_m = [6.0, 3.0]",
            "size_m = [1e-30, 3.0]",
            "surface[0].size_m[0]",
            "must be between 0.001 and 1000 m, got 1e-30",
        ),
        ("schema = 1", "schema = 7", "schema", "schema 1"),
        (
            "label = \"fill\"",
            "label = \"key\"",
            "source[1].label",
            "unique",
        ),
    ];
    for (from, to, field, what) in cases {
        let text = replaced(from, to);
        if field.is_empty() {
            resolve(&text).unwrap_or_else(|e| panic!("{to}: {e}"));
            continue;
        }
        let e = err(&text);
        match &e.location {
            Location::Field(f) => assert_eq!(f, field, "{to}: {e}"),
            Location::Text { .. } => panic!("{to}: expected a field error, got {e}"),
        }
        assert!(e.message.contains(what), "{to}: {e}");
    }
}

#[test]
fn too_many_pixels_in_all_is_refused() {
    let mut text = String::from("schema = 1\n");
    for i in 0..3 {
        text.push_str(&format!("[[surface]]\ncentre_m = [0.0, 1.5, {}]\nnormal = [0.0, 0.0, -1.0]\nsize_m = [6.0, 3.0]\nresolution = [4096, 4096]\n", 5.0 + i as f64));
    }
    text.push_str("[[source]]\nposition_m = [0.0, 1.0, 1.0]\nintensity = 1.0\n");
    let e = err(&text);
    assert!(e.message.contains("limit"), "{e}");
}

#[test]
fn a_scene_without_sources_is_refused() {
    let e = err("schema = 1\n");
    assert!(e.to_string().contains("at least one"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// No text, however broken, makes parsing or resolving panic.
    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,200}") {
        let _ = resolve(&s);
        let _ = parse_json(&s);
    }

    /// Mutating one line of a good scene never panics: it resolves or says why.
    #[test]
    fn mutated_scene_never_panics(line in 0usize..60, junk in "[-0-9a-z\\[\\]=.,\" ]{0,20}") {
        let mut lines: Vec<String> = GOOD.lines().map(String::from).collect();
        let i = line % lines.len();
        lines[i] = junk;
        let _ = resolve(&lines.join("\n"));
    }

    /// Any numbers in the source fields resolve or give a field error.
    #[test]
    fn random_numbers_resolve_or_fail_cleanly(x in prop::num::f64::ANY, y in -1e6f64..1e6, n in 0u64..10_000) {
        let text = GOOD.replacen("intensity = 8.0", &format!("intensity = {x:?}"), 1)
            .replacen("diameter_m = 0.3", &format!("diameter_m = {y:?}"), 1)
            .replacen("subsources = 16", &format!("subsources = {n}"), 1);
        let text = text.replace("intensity = NaN", "intensity = nan");
        let _ = resolve(&text);
    }
}

#[test]
fn renders_that_would_exhaust_memory_or_time_are_refused() {
    let mut text = String::from(
        "schema = 1\n[[surface]]\ncentre_m = [0.0, 1.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nsize_m = [6.0, 3.0]\nresolution = [4096, 4096]\n",
    );
    for i in 0..8 {
        text.push_str(&format!(
            "[[source]]\nlabel = \"s{i}\"\nposition_m = [{}, 1.0, 1.0]\nintensity = 1.0\n",
            i as f64 * 0.1
        ));
    }
    let e = err(&text);
    assert!(e.message.contains("per-source pixels"), "{e}");
    let text = "schema = 1\n[[surface]]\ncentre_m = [0.0, 1.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nsize_m = [6.0, 3.0]\nresolution = [4096, 4096]\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 2.5]\n[[occluder]]\nkind = \"person\"\nposition_m = [1.0, 0.0, 2.5]\n[[source]]\ntype = \"soft\"\ndiameter_m = 0.3\nsubsources = 4096\nposition_m = [0.0, 1.0, 1.0]\nintensity = 1.0\n";
    let e = err(text);
    assert!(e.message.contains("occlusion tests"), "{e}");
}

/// The field path and message of a scene that must be refused.
fn field_err(text: &str) -> (String, String) {
    let e = err(text);
    match e.location {
        Location::Field(f) => (f, e.message),
        Location::Text { .. } => panic!("expected a field error, got {e}"),
    }
}

#[test]
fn labels_and_text_fields_have_length_limits() {
    let long = "x".repeat(300);
    let cases = [
        (
            replaced("label = \"wall\"", &format!("label = \"{long}\"")),
            "surface[0].label",
            "at most 64 characters, got 300",
        ),
        (
            replaced(
                "label = \"key\"",
                &format!("label = \"{}\"", "k".repeat(65)),
            ),
            "source[0].label",
            "at most 64 characters, got 65",
        ),
        (
            replaced("label = \"person\"", &format!("label = \"{long}\"")),
            "occluder[0].label",
            "at most 64 characters",
        ),
        (
            replaced("name = \"note-b\"", &format!("name = \"{long}\"")),
            "name",
            "at most 64 characters",
        ),
        (
            GOOD.lines()
                .map(|l| {
                    if l.starts_with("description = ") {
                        format!("description = \"{}\"", "d".repeat(4097))
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n"),
            "description",
            "at most 4096 characters, got 4097",
        ),
        (
            replaced(
                "type = \"soft\"",
                &format!("type = \"{}\"", "t".repeat(1000)),
            ),
            "source[0].type",
            "at most 256 characters",
        ),
        (
            replaced(
                "colour = \"warm-white\"",
                &format!("colour = \"{}\"", "c".repeat(1000)),
            ),
            "source[0].colour",
            "at most 256 characters",
        ),
        (
            replaced("label = \"wall\"", "label = \"a\\tb\""),
            "surface[0].label",
            "control characters",
        ),
    ];
    for (text, field, what) in cases {
        let (f, m) = field_err(&text);
        assert_eq!(f, field, "{m}");
        assert!(m.contains(what), "{f}: {m}");
        assert!(m.len() < 200, "the message quotes the whole value: {m}");
    }
    // 64 characters are fine, whatever they are.
    let ok = replaced(
        "label = \"wall\"",
        &format!("label = \"{}\"", "é".repeat(64)),
    );
    resolve(&ok).unwrap();
    // A long unknown word is quoted short.
    let (_, m) = field_err(&replaced(
        "type = \"soft\"",
        &format!("type = \"{}\"", "t".repeat(200)),
    ));
    assert!(m.contains("…") && m.len() < 200, "{m}");
}

/// The note's scene with a second surface of the given label.
fn with_second_surface(label: &str) -> String {
    replaced(
        "[[occluder]]",
        &format!(
            "[[surface]]\nlabel = \"{label}\"\ncentre_m = [0.0, 0.0, 2.5]\nnormal = [0.0, 1.0, 0.0]\nsize_m = [6.0, 5.0]\nresolution = [60, 50]\n\n[[occluder]]"
        ),
    )
}

#[test]
fn labels_that_collide_are_refused_naming_both_fields() {
    assert_eq!(scaena::scene::file_stem("a b/c.d"), "a_b_c_d");
    assert_eq!(scaena::scene::file_stem("wall-1_x"), "wall-1_x");
    resolve(&with_second_surface("floor")).unwrap();
    let (f, m) = field_err(&with_second_surface("wall"));
    assert_eq!(f, "surface[1].label");
    assert!(m.contains("surface[0]") && m.contains("unique"), "{m}");
    let text = with_second_surface("a_b").replacen("label = \"wall\"", "label = \"a b\"", 1);
    let (f, m) = field_err(&text);
    assert_eq!(f, "surface[1].label");
    assert!(
        m.contains("surface[0].label") && m.contains("same file name"),
        "{m}"
    );
    // Upper and lower case are one file on macOS and Windows.
    let (f, m) = field_err(&with_second_surface("WALL"));
    assert_eq!(f, "surface[1].label", "{m}");
    // Occluders are named by label in the results.
    let text = format!(
        "{GOOD}\n[[occluder]]\nkind = \"sphere\"\nlabel = \"person\"\ncentre_m = [2.0, 1.0, 3.0]\nradius_m = 0.2\n"
    );
    let (f, m) = field_err(&text);
    assert_eq!(f, "occluder[1].label");
    assert!(m.contains("occluder[0]"), "{m}");
}

#[test]
fn messages_state_both_ends_and_print_numbers_short() {
    let (f, m) = field_err(&replaced("intensity = 8.0", "intensity = 1e308"));
    assert_eq!(f, "source[0].intensity");
    assert_eq!(m, "must be between 0 and 1e9, got 1e308");
    let (_, m) = field_err(&replaced("diameter_m = 0.3", "diameter_m = 1e300"));
    assert_eq!(m, "must be more than 0 and at most 50 m, got 1e300");
    let (_, m) = field_err(&replaced("subsources = 16", "subsources = 0"));
    assert!(m.contains("between 1 and 4096"), "{m}");
    assert_eq!(scaena::scene::num(0.25), "0.25");
    assert_eq!(scaena::scene::num(-3.0), "-3");
    assert_eq!(scaena::scene::num(1e308), "1e308");
    assert_eq!(scaena::scene::num(2.5e-9), "2.5e-9");
}

#[test]
fn huge_and_tiny_normals_are_directions_and_zero_is_named() {
    for n in [
        "[0.0, 0.0, -1e-300]",
        "[0.0, 0.0, -5e-324]",
        "[0.0, 0.0, -1e308]",
        "[1e308, 0.0, -1e308]",
    ] {
        let s = resolve(&replaced(
            "normal = [0.0, 0.0, -1.0]",
            &format!("normal = {n}"),
        ))
        .unwrap_or_else(|e| panic!("{n}: {e}"));
        let len = s.surfaces[0].normal.length();
        assert!((len - 1.0).abs() < 1e-12, "{n}: {len}");
        assert!(s.surfaces[0].normal.z < 0.0, "{n}");
    }
    let (f, m) = field_err(&replaced(
        "normal = [0.0, 0.0, -1.0]",
        "normal = [0.0, 0.0, 0.0]",
    ));
    assert_eq!(f, "surface[0].normal");
    assert!(m.contains("[0, 0, 0]"), "{m}");
}

#[test]
fn a_disc_that_crosses_a_plane_is_not_on_it() {
    let (f, m) = field_err(&replaced(
        "position_m = [-1.5, 2.8, 0.5]",
        "position_m = [-1.5, 2.8, 4.9]",
    ));
    assert_eq!(f, "source[0].position_m");
    assert!(!m.contains("lies on the plane"), "{m}");
    assert!(
        m.contains("crosses its plane, 0.1 m away") && m.contains("0.15 m"),
        "{m}"
    );
    let (_, m) = field_err(&replaced(
        "position_m = [-1.5, 2.8, 0.5]",
        "position_m = [-1.5, 2.8, 5.0]",
    ));
    assert!(m.contains("lies on the plane"), "{m}");
}

#[test]
fn a_panel_facing_a_wall_may_stand_closer_than_its_size() {
    // A 0.8 × 0.5 m panel 0.2 m in front of the wall, facing it: no part of
    // it reaches the wall's plane. Turned edge-on it would, by half its
    // width, and is refused.
    let panel = |aim: &str| {
        replaced(
            "type = \"soft\"                 # the note's disc, turned to face each wall point\nposition_m = [-1.5, 2.8, 0.5]\nintensity = 8.0\ndiameter_m = 0.3\nsubsources = 16",
            &format!(
                "type = \"panel\"\nposition_m = [-1.5, 1.5, 4.8]\nintensity = 8.0\npanel_size_m = [0.8, 0.5]\naim_at_m = {aim}"
            ),
        )
    };
    resolve(&panel("[-1.5, 1.5, 5.0]")).unwrap_or_else(|e| panic!("{e}"));
    let (f, m) = field_err(&panel("[0.0, 1.5, 4.8]"));
    assert_eq!(f, "source[0].position_m");
    assert!(
        m.contains("reaches 0.4 m") && m.contains("crosses its plane, 0.2 m away"),
        "{m}"
    );
}

/// The 1-based column of `what` on line `line` of `text`, in characters.
fn column_of(text: &str, line: usize, what: &str) -> usize {
    let l = text.lines().nth(line - 1).unwrap_or_default();
    l[..l
        .find(what)
        .unwrap_or_else(|| panic!("{what} not on line {line}: {l}"))]
        .chars()
        .count()
        + 1
}

#[test]
fn errors_point_at_the_value_and_name_the_field_and_label() {
    // A short list inside an [[occluder]]: the value's own line and column,
    // the field and the occluder's label (not the table header).
    let bad = replaced("position_m = [0.0, 0.0, 2.5]", "position_m = [0.0, 0.0]");
    let e = parse_toml(&bad).unwrap_err();
    assert_eq!(e.field_path(), Some("occluder[0].position_m"), "{e}");
    assert_eq!(e.label.as_deref(), Some("person"), "{e}");
    let (line, column) = e.line_column().unwrap();
    assert_eq!(
        bad.lines().nth(line - 1).map(str::trim),
        Some("position_m = [0.0, 0.0]")
    );
    assert_eq!(column, column_of(&bad, line, "["));
    assert_eq!(e.message, "needs 3 numbers, got 2");
    // TOML lists of the wrong length are refused as in JSON.
    let e = parse_toml(&replaced(
        "resolution = [100, 50]",
        "resolution = [100, 50, 1]",
    ))
    .unwrap_err();
    assert_eq!(e.field_path(), Some("surface[0].resolution"), "{e}");
    assert_eq!(e.message, "needs 2 whole numbers, got 3");
    let e =
        parse_json(r#"{"schema": 1, "source": [{"position_m": [0, 1, 1, 4], "intensity": 1}]}"#)
            .unwrap_err();
    assert_eq!(e.field_path(), Some("source[0].position_m"), "{e}");
    // A range error found after parsing: the value's line and column and
    // the source's label.
    let text = replaced("intensity = 8.0", "intensity = -3.0");
    let e = Spans::of(&text, Format::Toml).locate(err(&text));
    assert_eq!(e.label.as_deref(), Some("key"));
    let (line, column) = e.line_column().unwrap();
    assert_eq!(
        text.lines().nth(line - 1).map(str::trim),
        Some("intensity = -3.0")
    );
    assert_eq!(column, column_of(&text, line, "-3.0"));
    assert_eq!(
        e.in_file("s.toml"),
        format!(
            "s.toml:{line}:{column}: source[0].intensity (label \"key\"): must be between 0 and 1e9, got -3"
        )
    );
    // The same in JSON, whose columns also start at 1.
    let json = "{\"schema\": 1,\n\"source\": [{\"label\": \"k\", \"position_m\": [0, 1, 1], \"intensity\": -3}]}";
    let e = Spans::of(json, Format::Json)
        .locate(resolve_scene(&parse_json(json).unwrap(), &NoFiles).unwrap_err());
    assert_eq!(e.line_column(), Some((2, column_of(json, 2, "-3"))), "{e}");
    assert_eq!(e.label.as_deref(), Some("k"));
    let e = parse_json("{\"schema\": 1,\n").unwrap_err();
    assert_eq!(e.line_column(), Some((2, 1)), "{e}");
    let e = parse_json("{\"schema\": 1,\n  \"source\": [{\"intensity\": \"x\"}]}").unwrap_err();
    assert_eq!(e.field_path(), Some("source[0].intensity"), "{e}");
    assert_eq!(
        e.line_column(),
        Some((
            2,
            column_of("x\n  \"source\": [{\"intensity\": \"x\"}]}", 2, "\"x\"")
        )),
        "{e}"
    );
}

#[test]
fn parser_messages_use_plain_words() {
    let cases = [
        (
            "intensity = 8.0",
            "intensity = \"bright\"",
            "must be a number",
        ),
        (
            "subsources = 16",
            "subsources = -1",
            "must be a whole number, 0 or more, got -1",
        ),
        (
            "resolution = [100, 50]",
            "resolution = [100.5, 50]",
            "whole number",
        ),
        ("schema = 1", "schema = 1.5", "whole number"),
        (
            "position_m = [0.0, 0.0, 2.5]",
            "position_m = 3",
            "list of 3 numbers",
        ),
        (
            "kind = \"person\"",
            "kind = \"ghost\"",
            "allowed: person, cylinder, sphere, box",
        ),
        (
            "intensity = 8.0",
            "intensity = 8.0\nbrightness = 3",
            "unknown field brightness; allowed: label,",
        ),
    ];
    for (from, to, what) in cases {
        let e = err(&replaced(from, to)).to_string();
        assert!(e.contains(what), "{to}: {e}");
        for jargon in [
            "f64",
            "u64",
            "u32",
            "i128",
            "invalid type",
            "invalid value",
            "`",
        ] {
            assert!(!e.contains(jargon), "{to}: {e}");
        }
    }
    let e =
        parse_json(r#"{"schema": 1, "source": [{"position_m": [0, 1, 1], "subsources": 2.5}]}"#)
            .unwrap_err()
            .to_string();
    assert!(e.contains("whole number") && !e.contains("u64"), "{e}");
}

#[test]
fn a_bom_is_accepted_and_bad_utf8_has_a_line_and_column() {
    let json =
        "\u{feff}{\"schema\": 1, \"source\": [{\"position_m\": [0, 1, 1], \"intensity\": 1}]}";
    parse_json(json).unwrap();
    parse_toml(&format!("\u{feff}{GOOD}")).unwrap();
    let e = decode_text(b"schema = 1\n# caf\xe9 \n").unwrap_err();
    assert_eq!(e.line_column(), Some((2, 6)), "{e}");
    assert!(
        e.message.contains("UTF-8") && e.message.contains("0xE9"),
        "{e}"
    );
    assert_eq!(decode_text("é".as_bytes()).unwrap(), "é");
}

fn warnings_of(text: &str) -> Vec<scaena::scene::SceneWarning> {
    scaena::scene::warnings(&resolve(text).unwrap_or_else(|e| panic!("{e}")))
}

#[test]
fn shipped_scenes_have_no_warnings() {
    for p in scaena::presets::PRESETS {
        let scene = scaena::presets::load(p).unwrap();
        let w = scaena::scene::warnings(&scene);
        let kinds: Vec<_> = w.iter().map(|w| (w.kind, w.field.as_str())).collect();
        // The note's scenario C has no shadow on the wall: its person's
        // shadows fall below the wall and beside it (the floor is not a
        // surface there). That is worth a warning.
        let expected: &[_] = if p.name == "note-c" {
            &[(scaena::scene::WarningKind::ShadowOffSurfaces, "occluder[0]")]
        } else {
            &[]
        };
        assert_eq!(kinds, expected, "{}: {w:?}", p.name);
    }
}

#[test]
fn a_colour_temperature_outside_the_srgb_gamut_is_warned_of_and_reported() {
    use scaena::scene::WarningKind;
    // Below about 1900 K the black body's blue is negative in sRGB: it is
    // clipped, and the rendered colour moves off the locus.
    let at = |k: f64| {
        replaced(
            "colour = \"warm-white\"",
            &format!("colour = {{ cct_k = {k} }}"),
        )
    };
    for (k, warned) in [
        (1000.0, true),
        (1500.0, true),
        (1895.0, true),
        (1905.0, false),
        (3200.0, false),
    ] {
        let w = warnings_of(&at(k));
        let kinds: Vec<_> = w.iter().map(|w| (w.kind, w.field.as_str())).collect();
        let expected: &[_] = if warned {
            &[(WarningKind::ColourOutsideGamut, "source[0].colour.cct_k")]
        } else {
            &[]
        };
        assert_eq!(kinds, expected, "{k} K: {w:?}");
    }
    let w = warnings_of(&at(1000.0));
    assert!(
        w[0].message.contains("x 0.6528, y 0.3445") && w[0].message.contains("blue is clipped"),
        "{}",
        w[0].message
    );
    // The results give the black body's own chromaticity (the reference:
    // colour-science, 1000 K: 0.652750698, 0.344461655) and the rendered one.
    let scene = resolve(&at(1000.0)).unwrap();
    let r = crate::common::render(&scene);
    let a = scaena::analysis::analyse(&scene, &r);
    let results = scaena::report::results::results(&scene, a);
    let key = &results.sources[0];
    assert_eq!(key.colour_temperature_k, Some(1000.0));
    let bb = key.black_body_xy.expect("a colour temperature");
    assert!(
        (bb[0] - 0.652_750_698).abs() < 1e-6 && (bb[1] - 0.344_461_655).abs() < 1e-6,
        "{bb:?}"
    );
    let xy = key.chromaticity_xy;
    let d = (xy[0] - bb[0]).hypot(xy[1] - bb[1]);
    assert!(d > 0.02 && d < 0.022, "{xy:?} against {bb:?}");
    // Inside the gamut the two agree to well within 1e-4.
    let scene = resolve(&at(3200.0)).unwrap();
    let r = crate::common::render(&scene);
    let a = scaena::analysis::analyse(&scene, &r);
    let results = scaena::report::results::results(&scene, a);
    let key = &results.sources[0];
    let (xy, bb) = (key.chromaticity_xy, key.black_body_xy.unwrap());
    assert!(
        (xy[0] - bb[0]).abs() < 1e-6 && (xy[1] - bb[1]).abs() < 1e-6,
        "{xy:?} against {bb:?}"
    );
}

#[test]
fn valid_but_probably_wrong_scenes_get_warnings() {
    use scaena::scene::WarningKind;
    assert!(warnings_of(GOOD).is_empty());
    // A source behind the wall sends it no light.
    let w = warnings_of(&replaced(
        "position_m = [0.5, 3.2, 4.0]",
        "position_m = [0.5, 3.2, 5.5]",
    ));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].kind, WarningKind::SourceBehindSurface);
    assert_eq!(
        (w[0].field.as_str(), w[0].label.as_str()),
        ("source[2].position_m", "back")
    );
    assert!(
        w[0].message.contains("0.5 m behind surface \"wall\""),
        "{}",
        w[0]
    );
    // Below the floor.
    let w = warnings_of(&replaced(
        "position_m = [0.5, 3.2, 4.0]",
        "position_m = [0.5, -0.5, 4.0]",
    ));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].kind, WarningKind::SourceBelowFloor);
    // A disabled source is not warned about.
    let w = warnings_of(&replaced(
        "position_m = [0.5, 3.2, 4.0]",
        "position_m = [0.5, 3.2, 5.5]\nenabled = false",
    ));
    assert!(w.is_empty(), "{w:?}");
    // A person partly inside the wall.
    let w = warnings_of(&replaced(
        "position_m = [0.0, 0.0, 2.5]",
        "position_m = [0.0, 0.0, 4.9]",
    ));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].kind, WarningKind::OccluderThroughSurface);
    assert_eq!(
        (w[0].field.as_str(), w[0].label.as_str()),
        ("occluder[0]", "person")
    );
    assert!(w[0].message.contains("0.15 m"), "{}", w[0]);
    // A person whose shadow falls beside the wall from every source.
    let w = warnings_of(&replaced(
        "position_m = [0.0, 0.0, 2.5]",
        "position_m = [9.0, 0.0, 2.5]",
    ));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].kind, WarningKind::ShadowOffSurfaces);
    // ... but not one whose shadow only partly leaves it.
    assert!(
        warnings_of(&replaced(
            "position_m = [0.0, 0.0, 2.5]",
            "position_m = [2.0, 0.0, 2.5]"
        ))
        .is_empty()
    );
    // Behind every source (nearer the audience than the lights): no shadow on the wall.
    let w = warnings_of(&replaced(
        "position_m = [0.0, 0.0, 2.5]",
        "position_m = [0.0, 0.0, -3.0]",
    ));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].kind, WarningKind::ShadowOffSurfaces);
    // Its line and column, as the command line prints it.
    let text = replaced(
        "position_m = [0.5, 3.2, 4.0]",
        "position_m = [0.5, 3.2, 5.5]",
    );
    let w = warnings_of(&text);
    let printed = w[0].in_file("s.toml", &Spans::of(&text, Format::Toml));
    let line = 1 + text
        .lines()
        .position(|l| l.contains("[0.5, 3.2, 5.5]"))
        .unwrap();
    assert!(
        printed.starts_with(&format!(
            "s.toml:{line}:14: source[2].position_m (label \"back\"): "
        )),
        "{printed}"
    );
}
