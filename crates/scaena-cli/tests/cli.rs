//! The real binary, run in a temporary directory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::path::Path;
use std::process::{Command, Output};
use support::files;

fn scaena(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scaena"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run scaena")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn reproduce_writes_the_notes_files_and_a_report() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(t.path(), &["reproduce", "--out", "repro"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = t.path().join("repro");
    assert_eq!(
        files(&out),
        [
            "buehnenlicht_A_single.svg",
            "buehnenlicht_B_3point.svg",
            "buehnenlicht_C_RGB.svg",
            "buehnenlicht_results.json",
            "report.html",
            "report.md"
        ]
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("buehnenlicht_results.json")).unwrap())
            .unwrap();
    assert_eq!(json["scenarios"].as_array().map(Vec::len), Some(3));
    assert_eq!(json["scenarios"][0]["physical"]["m1"], "supported");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("<svg") && !html.contains("http://")
            || html.contains("xmlns=\"http://www.w3.org/2000/svg\"")
    );
    assert!(
        !html.contains("<script src") && !html.contains("<link"),
        "self-contained"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Where SCAENA differs from the note"));
}

#[test]
fn render_writes_png_npy_csv_json_svg_with_the_documented_layout() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(
        t.path(),
        &[
            "render", "note-a", "--out", "o", "--size", "40x20", "--json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = t.path().join("o");
    assert_eq!(
        files(&out),
        [
            "note-a.svg",
            "note-a_results.json",
            "note-a_wall.csv",
            "note-a_wall.npy",
            "note-a_wall.png"
        ]
    );
    let stdout: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("--json prints the results");
    assert_eq!(
        stdout["surfaces"][0]["resolution"],
        serde_json::json!([40, 20])
    );
    let npy = std::fs::read(out.join("note-a_wall.npy")).unwrap();
    let hl = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let header = String::from_utf8_lossy(&npy[10..10 + hl]).into_owned();
    assert!(
        header.contains("'descr': '<f4'") && header.contains("'shape': (20, 40, 3)"),
        "{header}"
    );
    assert_eq!(npy.len(), 10 + hl + 20 * 40 * 3 * 4);
    // Row 0 is the top of the window; the first CSV line is its first pixel.
    let csv = std::fs::read_to_string(out.join("note-a_wall.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x_m,y_m,r,g,b"));
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(
        (first[0] + 2.925).abs() < 1e-9 && (first[1] - 2.925).abs() < 1e-9,
        "{first:?}"
    );
    let r0 = f32::from_le_bytes(npy[10 + hl..14 + hl].try_into().unwrap());
    assert!((f64::from(r0) - first[2]).abs() <= 1e-6 * first[2].abs().max(1e-9));
    assert_eq!(csv.lines().count(), 1 + 800);
    let png = std::fs::read(out.join("note-a_wall.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn subsources_override_applies_to_soft_sources() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(
        t.path(),
        &[
            "render",
            "note-b",
            "--out",
            "o",
            "--size",
            "20x10",
            "--subsources",
            "4",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["sources"][0]["subsources"], 4);
}

#[test]
fn check_accepts_good_and_names_what_is_wrong() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(t.path(), &["check", "note-c"]);
    assert!(o.status.success());
    assert!(text(&o.stdout).contains("OK"));
    std::fs::write(
        t.path().join("bad.toml"),
        "schema = 1\n[[source]]\nposition_m = [0, 1, 1]\nintensity = -3\n",
    )
    .unwrap();
    let o = scaena(t.path(), &["check", "bad.toml"]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("source[0].intensity"),
        "{e}"
    );
}

#[test]
fn bad_input_fails_with_location_and_writes_nothing() {
    let t = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &str)] = &[
        ("syntax.toml", "schema = 1\n[[source]\n", "syntax.toml:2:"),
        (
            "syntax.json",
            "{\"schema\": 1,\n \"source\": [ }",
            "syntax.json:2:",
        ),
        (
            "nan.toml",
            "schema = 1\n[[source]]\nposition_m = [0, nan, 1]\nintensity = 1\n",
            "source[0].position_m",
        ),
        (
            "huge.toml",
            "schema = 1\n[[surface]]\ncentre_m = [0,1.5,5]\nnormal = [0,0,-1]\nsize_m = [6,3]\nresolution = [1000000000, 1000000000]\n[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n",
            "resolution",
        ),
        (
            "unknown.toml",
            "schema = 1\nwall = 3\n[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n",
            "wall",
        ),
        (
            "inside.toml",
            "schema = 1\n[[occluder]]\nkind = \"person\"\nposition_m = [0, 0, 2.5]\n[[source]]\nposition_m = [0, 1, 2.5]\nintensity = 1\n",
            "inside occluder",
        ),
        ("binary.toml", "\u{0}\u{1}\u{2}", "binary.toml"),
        ("scene.yaml", "schema: 1", ".toml or .json"),
    ];
    for (name, content, expect) in cases {
        std::fs::write(t.path().join(name), content).unwrap();
        let o = scaena(t.path(), &["render", name, "--out", "out"]);
        assert!(!o.status.success(), "{name} accepted");
        assert_eq!(o.status.code(), Some(2));
        let e = text(&o.stderr);
        assert!(e.contains(expect), "{name}: {e}");
        assert!(!e.contains("panicked"), "{name}: {e}");
        assert!(!t.path().join("out").exists(), "{name}: output written");
    }
    let o = scaena(t.path(), &["render", "no-such-preset"]);
    assert!(text(&o.stderr).contains("note-a"), "lists the presets");
    let o = scaena(t.path(), &["render", "note-a", "--size", "10xA"]);
    assert!(!o.status.success() && text(&o.stderr).contains("--size"));
    let o = scaena(
        t.path(),
        &["render", "note-a", "--size", "0x10", "--out", "out"],
    );
    assert!(!o.status.success() && text(&o.stderr).contains("resolution"));
    assert!(!t.path().join("out").exists());
}

#[test]
fn help_has_examples_for_every_command() {
    let t = tempfile::tempdir().unwrap();
    for cmd in ["reproduce", "render", "check", "serve", "export-lab"] {
        let o = scaena(t.path(), &[cmd, "--help"]);
        assert!(o.status.success());
        assert!(text(&o.stdout).contains("Example"), "{cmd}");
    }
}

#[test]
fn serve_refuses_a_public_address_without_the_flag() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(
        t.path(),
        &["serve", "note-a", "--bind", "0.0.0.0", "--port", "0"],
    );
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--allow-remote"));
}

#[test]
fn ies_files_are_read_relative_to_the_scene_and_missing_ones_named() {
    let t = tempfile::tempdir().unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let o = scaena(
        t.path(),
        &["check", scenes.join("ies_wash.toml").to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let scene = std::fs::read_to_string(scenes.join("ies_wash.toml"))
        .unwrap()
        .replace("ies/asymmetric_wash.ies", "ies/missing.ies");
    std::fs::write(t.path().join("s.toml"), scene).unwrap();
    let o = scaena(t.path(), &["render", "s.toml", "--out", "o"]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("source[0].ies") && e.contains("missing.ies"),
        "{e}"
    );
    assert!(!t.path().join("o").exists());
}

#[test]
fn hostile_names_and_paths_leave_nothing_behind() {
    let t = tempfile::tempdir().unwrap();
    let long = "n".repeat(5000);
    std::fs::write(
        t.path().join("long.toml"),
        format!(
            "schema = 1\nname = \"{long}\"\n[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n"
        ),
    )
    .unwrap();
    let o = scaena(t.path(), &["render", "long.toml", "--out", "o"]);
    assert!(
        !o.status.success() && text(&o.stderr).contains("name"),
        "{}",
        text(&o.stderr)
    );
    assert!(!t.path().join("o").exists());
    // The output folder is a file: a clear error.
    std::fs::write(t.path().join("taken"), "x").unwrap();
    let o = scaena(t.path(), &["render", "note-a", "--out", "taken"]);
    assert!(
        !o.status.success() && text(&o.stderr).contains("taken"),
        "{}",
        text(&o.stderr)
    );
    // Deeply nested JSON is refused, not a stack overflow.
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    std::fs::write(t.path().join("deep.json"), deep).unwrap();
    let o = scaena(t.path(), &["check", "deep.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn export_lab_writes_one_offline_file_and_nothing_for_a_bad_scene() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(t.path(), &["export-lab", "note-c", "--out", "lab.html"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let html = std::fs::read_to_string(t.path().join("lab.html")).unwrap();
    assert!(html.contains("window.SCAENA_OFFLINE") && html.contains("\"note-c\""));
    assert!(html.contains("connect-src 'none'"));
    std::fs::write(t.path().join("bad.toml"), "schema = 1\n[[source]\n").unwrap();
    let o = scaena(t.path(), &["export-lab", "bad.toml", "--out", "bad.html"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("bad.toml:2"),
        "{}",
        text(&o.stderr)
    );
    assert!(!t.path().join("bad.html").exists());
}
