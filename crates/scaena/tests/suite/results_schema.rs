//! The results JSON against its published schema (`docs/results.schema.json`):
//! every shipped scene's results (with the best single point source where
//! `render` fits it) validate; every coordinate field names its frame
//! (`_xyz_m` in the scene's, `_uv_m` in a surface's own); no `-0.0`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::{FileLoader, parse_toml, resolve_scene};
use serde_json::Value;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Dir(PathBuf);
impl FileLoader for Dir {
    fn load(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(self.0.join(path)).map_err(|e| e.to_string())
    }
}

fn schema() -> jsonschema::Validator {
    let text = std::fs::read_to_string(root().join("docs/results.schema.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    jsonschema::validator_for(&v).unwrap()
}

/// The results text of a scene file, at most 60 × 30 pixels a surface so
/// that the test stays quick; with the point-source fit when `fit`.
fn results_of(file: &str, fit: bool) -> String {
    let text = std::fs::read_to_string(root().join("scenes").join(file)).unwrap();
    let mut f = parse_toml(&text).unwrap();
    for s in &mut f.surfaces {
        s.resolution = [60, 30];
    }
    let scene = resolve_scene(&f, &Dir(root().join("scenes"))).unwrap();
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let mut res = scaena::report::results::results(&scene, scaena::analysis::analyse(&scene, &r));
    if fit {
        let fits = scaena::experiment::fit_scene(&scene, &r)
            .into_iter()
            .map(|(si, f)| (si, f, Some(format!("surface{si}_point_fit_residual.npy"))))
            .collect();
        res.add_point_fits(fits);
    }
    res.to_json().unwrap()
}

/// Every key ending in `_m` whose value is three numbers names the scene
/// frame (`_xyz_m`); every four- or two-number box or point on a surface
/// (`bounds`, `footprint`, `centre`) names the surface's (`_uv_m`).
fn frames_named(path: &str, v: &Value, bad: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                let p = format!("{path}.{k}");
                if let Value::Array(a) = x {
                    let numbers = !a.is_empty() && a.iter().all(Value::is_number);
                    if numbers && k.ends_with("_m") && a.len() == 3 && !k.ends_with("_xyz_m") {
                        bad.push(format!("{p}: three coordinates without _xyz_m"));
                    }
                    let surface_like = ["bounds", "footprint", "centre"]
                        .iter()
                        .any(|w| k.starts_with(w));
                    if numbers && surface_like && a.len() != 3 && !k.ends_with("_uv_m") {
                        bad.push(format!("{p}: surface coordinates without _uv_m"));
                    }
                }
                frames_named(&p, x, bad);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                frames_named(&format!("{path}[{i}]"), x, bad);
            }
        }
        _ => {}
    }
}

/// Whether some number in `v` is −0.0.
fn negative_zero(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()),
        Value::Array(a) => a.iter().any(negative_zero),
        Value::Object(o) => o.values().any(negative_zero),
        _ => false,
    }
}

#[test]
fn every_scene_s_results_validate_against_the_schema() {
    let validator = schema();
    let mut scenes: Vec<String> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .filter_map(|e| {
            let n = e.ok()?.file_name().into_string().ok()?;
            n.ends_with(".toml").then_some(n)
        })
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 9, "{scenes:?}");
    for name in &scenes {
        let fit = matches!(name.as_str(), "note_a.toml" | "note_c.toml");
        let text = results_of(name, fit);
        if let Some(dir) = std::env::var_os("SCAENA_DUMP_RESULTS") {
            std::fs::write(PathBuf::from(dir).join(format!("{name}.json")), &text).unwrap();
        }
        let v: Value = serde_json::from_str(&text).unwrap();
        assert!(!negative_zero(&v), "{name}: a -0.0 in the results");
        let errors: Vec<String> = validator
            .iter_errors(&v)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .take(5)
            .collect();
        assert!(errors.is_empty(), "{name}: {errors:#?}");
        let mut bad = Vec::new();
        frames_named("$", &v, &mut bad);
        assert!(bad.is_empty(), "{name}: {bad:#?}");
        if fit {
            assert!(
                v["point_source_fit"][0]["position_xyz_m"].is_array(),
                "{name}"
            );
            assert!(
                v["verdict"]["physical"]["evidence"][0]
                    .as_str()
                    .unwrap()
                    .starts_with("the best single point source"),
                "{name}"
            );
        }
    }
}

#[test]
fn the_schema_refuses_what_it_does_not_describe() {
    let validator = schema();
    let good: Value = serde_json::from_str(&results_of("note_a.toml", false)).unwrap();
    assert!(validator.is_valid(&good));
    // An unknown field, a label where an index belongs, a missing frame.
    let mut extra = good.clone();
    extra["surfaces"][0]["mystery"] = Value::from(1);
    assert!(!validator.is_valid(&extra));
    let mut label = good.clone();
    label["surfaces"][0]["geometry"][0]["source_index"] = Value::from("lamp");
    assert!(!validator.is_valid(&label));
    let mut frame = good;
    frame["surfaces"][0]
        .as_object_mut()
        .unwrap()
        .remove("uv_frame");
    assert!(!validator.is_valid(&frame));
}
