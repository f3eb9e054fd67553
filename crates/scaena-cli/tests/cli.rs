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
    for cmd in ["reproduce", "render", "check", "serve"] {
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

/// A small valid scene: the note's wall at 40 x 20 and what follows.
fn small_scene(rest: &str) -> String {
    format!(
        "schema = 1\n[[surface]]\nlabel = \"wall\"\ncentre_m = [0.0, 1.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nsize_m = [6.0, 3.0]\nresolution = [40, 20]\n{rest}"
    )
}

#[test]
fn errors_give_the_line_and_column_of_the_value_and_the_label() {
    let t = tempfile::tempdir().unwrap();
    let cases = [
        (
            "short_array.toml",
            small_scene("[[occluder]]\nkind = \"person\"\nlabel = \"actor\"\n\nposition_m = [0.0, 0.0]\n[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n"),
            "short_array.toml:12:14: occluder[0].position_m (label \"actor\"): needs 3 numbers, got 2",
        ),
        (
            "range.toml",
            small_scene("[[source]]\nlabel = \"key\"\nposition_m = [0, 1, 1]\nintensity = -3\n"),
            "range.toml:11:13: source[0].intensity (label \"key\"): must be between 0 and 1e9, got -3",
        ),
        (
            "long_list.toml",
            small_scene("[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n").replace("[40, 20]", "[40, 20, 1]"),
            "long_list.toml:7:14: surface[0].resolution (label \"wall\"): needs 2 whole numbers, got 3",
        ),
        (
            "range.json",
            "{\"schema\": 1,\n  \"source\": [{\"label\": \"k\", \"position_m\": [0, 1, 1], \"intensity\": 1e308}]}".to_string(),
            "range.json:2:67: source[0].intensity (label \"k\"): must be between 0 and 1e9, got 1e308",
        ),
        (
            "type.json",
            "{\"schema\": 1,\n  \"source\": [{\"position_m\": [0, 1, 1], \"intensity\": \"x\"}]}".to_string(),
            "type.json:2:53: source[0].intensity: must be a number, got the text \"x\"",
        ),
    ];
    for (name, content, expect) in cases {
        std::fs::write(t.path().join(name), &content).unwrap();
        let o = scaena(t.path(), &["check", name]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        let e = text(&o.stderr);
        assert_eq!(e.trim(), format!("error: {expect}"), "{name}");
    }
    // Not UTF-8: where.
    std::fs::write(
        t.path().join("latin1.toml"),
        b"schema = 1\nname = \"caf\xe9\"\n",
    )
    .unwrap();
    let o = scaena(t.path(), &["check", "latin1.toml"]);
    assert!(
        text(&o.stderr).contains("latin1.toml:2:12: this is not UTF-8 text"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn surfaces_whose_files_would_collide_are_refused_by_check() {
    let t = tempfile::tempdir().unwrap();
    let floor = |label: &str| {
        format!(
            "[[surface]]\nlabel = \"{label}\"\ncentre_m = [0.0, 0.0, 2.5]\nnormal = [0.0, 1.0, 0.0]\nsize_m = [6.0, 5.0]\nresolution = [30, 25]\n[[source]]\nposition_m = [0, 1, 1]\nintensity = 1\n"
        )
    };
    let cases = [
        ("same.toml", small_scene(&floor("wall")), "surface[1].label"),
        (
            "stem.toml",
            small_scene(&floor("a_b")).replace("label = \"wall\"", "label = \"a b\""),
            "same file name",
        ),
        (
            "long.toml",
            small_scene(&floor(&"f".repeat(300))),
            "at most 64 characters",
        ),
    ];
    for (name, content, expect) in cases {
        std::fs::write(t.path().join(name), &content).unwrap();
        for cmd in ["check", "render"] {
            let o = scaena(
                t.path(),
                &[cmd, name, "--out", "out"][..if cmd == "check" { 2 } else { 4 }],
            );
            assert_eq!(o.status.code(), Some(2), "{name}");
            let e = text(&o.stderr);
            assert!(
                e.contains(expect) && e.contains("surface[1].label"),
                "{name}: {e}"
            );
            assert!(!t.path().join("out").exists(), "{name}: output written");
        }
    }
}

#[test]
fn warnings_are_printed_and_deny_warnings_makes_them_errors() {
    let t = tempfile::tempdir().unwrap();
    let scene = small_scene(
        "[[source]]\nlabel = \"back\"\nposition_m = [0.0, 2.0, 5.5]\nintensity = 1\n\n[[source]]\nlabel = \"front\"\nposition_m = [0.0, 2.0, 1.0]\nintensity = 1\n",
    );
    std::fs::write(t.path().join("behind.toml"), scene).unwrap();
    let o = scaena(t.path(), &["check", "behind.toml"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let e = text(&o.stderr);
    assert!(
        e.contains("warning: behind.toml:10:14: source[0].position_m (label \"back\"): the source is 0.5 m behind surface \"wall\""),
        "{e}"
    );
    let o = scaena(t.path(), &["check", "behind.toml", "--deny-warnings"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--deny-warnings"),
        "{}",
        text(&o.stderr)
    );
    let o = scaena(
        t.path(),
        &["render", "behind.toml", "--out", "o", "--deny-warnings"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        !t.path().join("o").exists(),
        "written despite --deny-warnings"
    );
    let o = scaena(t.path(), &["render", "behind.toml", "--out", "o"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("warning: behind.toml:10:14"),
        "{}",
        text(&o.stderr)
    );
    // A scene without warnings prints none.
    let o = scaena(t.path(), &["check", "note-b", "--deny-warnings"]);
    assert!(
        o.status.success() && !text(&o.stderr).contains("warning"),
        "{}",
        text(&o.stderr)
    );
}
