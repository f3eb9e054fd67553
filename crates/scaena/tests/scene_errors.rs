//! Bad input of any kind gets a clear error that says where and what.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use scaena::scene::{NoFiles, parse_json, parse_toml, resolve_scene};
use scaena::{Location, SceneError};

const GOOD: &str = include_str!("../../../scenes/note_b.toml");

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
    match e.location {
        Location::Text { line, .. } => assert_eq!(
            bad.lines().nth(line - 1).map(str::trim),
            Some("intensity = \"bright\"")
        ),
        _ => panic!("{e}"),
    }
}

#[test]
fn malformed_json_reports_line_and_column() {
    let e = parse_json("{\n  \"schema\": 1,\n  \"source\": [ {\"position_m\": [1, 2] } ]\n}")
        .unwrap_err();
    assert!(matches!(e.location, Location::Text { line: 3, .. }), "{e}");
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
            "> 0",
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
            "source[0].position_m",
            "outside the stage",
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
            ">= 0",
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
            "> 0",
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
