//! Golden snapshots of the results JSON of the note's three scenarios.
//!
//! Numbers compare with a relative tolerance of 1e-4 (plus 1e-9 absolute);
//! strings, booleans and array lengths exactly. On failure the differences
//! are written to `target/golden-diff/<name>.txt`. Regenerate with
//! `SCAENA_UPDATE_GOLDEN=1 cargo test -p scaena --test golden`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::path::PathBuf;

fn compare(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > 1e-9 + 1e-4 * x.abs().max(y.abs()) {
                out.push(format!("{path}: expected {x}, got {y}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                out.push(format!(
                    "{path}: expected {} items, got {}",
                    x.len(),
                    y.len()
                ));
            }
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                compare(&format!("{path}[{i}]"), p, q, out);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                match y.get(k) {
                    Some(w) => compare(&format!("{path}.{k}"), v, w, out),
                    None => out.push(format!("{path}.{k}: missing")),
                }
            }
            for k in y.keys().filter(|k| !x.contains_key(*k)) {
                out.push(format!("{path}.{k}: unexpected"));
            }
        }
        _ => {
            if a != b {
                out.push(format!("{path}: expected {a}, got {b}"));
            }
        }
    }
}

fn check(name: &str) {
    let p = scaena::presets::find(name).unwrap();
    let scene = scaena::presets::load(p).unwrap();
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let res = scaena::report::results::results(&scene, scaena::analysis::analyse(&scene, &r));
    let mut got = serde_json::to_value(&res).unwrap();
    got.as_object_mut().unwrap().remove("scaena_version");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.json"));
    if std::env::var_os("SCAENA_UPDATE_GOLDEN").is_some() {
        std::fs::write(&file, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
        return;
    }
    let want: Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap_or_else(|e| {
            panic!("{}: {e} (SCAENA_UPDATE_GOLDEN=1 writes it)", file.display())
        }))
        .unwrap();
    let mut diffs = Vec::new();
    compare("$", &want, &got, &mut diffs);
    if !diffs.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/golden-diff");
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join(format!("{name}.txt")), diffs.join("\n"));
        panic!("{name}: {} differences, first: {}", diffs.len(), diffs[0]);
    }
}

#[test]
fn note_a() {
    check("note-a");
}

#[test]
fn note_b() {
    check("note-b");
}

#[test]
fn note_c() {
    check("note-c");
}
