//! The real binary, run in a temporary directory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "support/run.rs"]
mod run;
mod support;

use run::scaena;
use std::path::Path;
use std::process::{Command, Output};
use support::files;

/// The JSON file at `path`, parsed.
fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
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
            "buehnenlicht_A_single.png",
            "buehnenlicht_A_single.svg",
            "buehnenlicht_A_single_point_fit.png",
            "buehnenlicht_A_single_point_fit.svg",
            "buehnenlicht_B_3point.png",
            "buehnenlicht_B_3point.svg",
            "buehnenlicht_B_3point_point_fit.png",
            "buehnenlicht_B_3point_point_fit.svg",
            "buehnenlicht_C_RGB.png",
            "buehnenlicht_C_RGB.svg",
            "buehnenlicht_C_RGB_point_fit.png",
            "buehnenlicht_C_RGB_point_fit.svg",
            "buehnenlicht_results.json",
            "report.html",
            "report.md"
        ]
    );
    let json = json_file(&out.join("buehnenlicht_results.json"));
    assert_eq!(json["scenarios"].as_array().map(Vec::len), Some(3));
    assert_eq!(json["scenarios"][0]["physical"]["m1"], "supported");
    // The best single point source is evidence in the physical verdict:
    // it explains A, and misses B and C.
    for (k, explains) in [(0, true), (1, false), (2, false)] {
        let fit = &json["scenarios"][k]["results"]["point_source_fit"][0];
        let missed = fit["missed_fraction"].as_f64().unwrap();
        assert_eq!(missed == 0.0, explains, "scenario {k}: {fit}");
        let ev = &json["scenarios"][k]["results"]["verdict"]["physical"]["evidence"][0];
        assert!(
            ev.as_str().unwrap().contains("best single point source"),
            "{ev}"
        );
    }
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
    assert!(md.contains("**The best single point source.**"));
}

#[test]
fn render_writes_png_npy_csv_json_svg_with_the_documented_layout() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(
        t.path(),
        &[
            "render",
            "note-a",
            "--out",
            "o",
            "--size",
            "40x20",
            "--json",
            "--formats",
            "png,npy,csv,json,svg",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = t.path().join("o");
    assert_eq!(
        files(&out),
        [
            "note-a.png",
            "note-a.svg",
            "note-a_results.json",
            "note-a_wall.csv",
            "note-a_wall.npy",
            "note-a_wall.png",
            "note-a_wall_point_fit.png",
            "note-a_wall_point_fit_residual.npy",
            "note-a_wall_slide.png"
        ]
    );
    // The best point source's residual: float32, H × W, the raw pixel
    // order; scene A is one point source, so it is (nearly) zero.
    let res = std::fs::read(out.join("note-a_wall_point_fit_residual.npy")).unwrap();
    let rl = u16::from_le_bytes([res[8], res[9]]) as usize;
    let rh = String::from_utf8_lossy(&res[10..10 + rl]).into_owned();
    assert!(rh.contains("'shape': (20, 40)"), "{rh}");
    assert_eq!(res.len(), 10 + rl + 20 * 40 * 4);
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

/// Run scaena, killing it (and failing) if it takes longer than a minute:
/// for inputs that used to hang.
fn scaena_bounded(dir: &Path, args: &[&str]) -> Output {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_scaena"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run scaena");
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            panic!("scaena {args:?} hung");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(ok.success(), "mkfifo");
}

#[cfg(unix)]
#[test]
fn ies_paths_to_devices_pipes_and_folders_are_refused_naming_the_field() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    mkfifo(&d.join("pipe.ies"));
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.ies")).unwrap();
    std::os::unix::fs::symlink("/dev/urandom", d.join("random.ies")).unwrap();
    std::fs::create_dir(d.join("folder.ies")).unwrap();
    // A regular file over the cap (sparse: costs no disk).
    let big = std::fs::File::create(d.join("big.ies")).unwrap();
    big.set_len(5 << 20).unwrap();
    let cases = [
        ("/dev/zero", "a character device"),
        ("/dev/urandom", "a character device"),
        ("zero.ies", "a character device"),
        ("random.ies", "a character device"),
        ("pipe.ies", "a named pipe"),
        ("folder.ies", "a folder"),
        ("big.ies", "larger than 4 MiB"),
    ];
    for (path, expect) in cases {
        std::fs::write(
            d.join("s.toml"),
            format!(
                "schema = 1\n[[source]]\ntype = \"spot\"\nposition_m = [0, 2, 1]\naim_at_m = [0, 1.5, 5]\nies = \"{path}\"\n"
            ),
        )
        .unwrap();
        for cmd in ["check", "render"] {
            let o = scaena_bounded(
                d,
                &[cmd, "s.toml", "--out", "o"][..if cmd == "check" { 2 } else { 4 }],
            );
            assert_eq!(o.status.code(), Some(2), "{cmd} {path}");
            let e = text(&o.stderr);
            assert!(
                e.contains("source[0].ies") && e.contains(expect),
                "{cmd} {path}: {e}"
            );
            assert!(!d.join("o").exists());
        }
    }
}

#[cfg(unix)]
#[test]
fn scene_paths_to_devices_pipes_and_folders_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    mkfifo(&d.join("pipe.toml"));
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.toml")).unwrap();
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    for (arg, expect) in [
        ("pipe.toml", "a named pipe"),
        ("zero.toml", "a character device"),
        ("/dev/zero", "a character device"),
        ("folder.toml", "a folder"),
    ] {
        let o = scaena_bounded(d, &["check", arg]);
        assert_eq!(o.status.code(), Some(2), "{arg}");
        let e = text(&o.stderr);
        assert!(e.contains(arg) && e.contains(expect), "{arg}: {e}");
    }
}

#[test]
fn a_missing_file_and_an_out_that_is_a_file_are_said_in_words() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(t.path(), &["check", "nonexist.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("file not found: nonexist.toml"),
        "{}",
        text(&o.stderr)
    );
    let o = scaena(t.path(), &["render", "scenes/nonexist.json"]);
    assert!(text(&o.stderr).contains("file not found: scenes/nonexist.json"));
    std::fs::write(t.path().join("taken"), "x").unwrap();
    let o = scaena(t.path(), &["render", "note-a", "--out", "taken"]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("--out taken: a file of that name exists"), "{e}");
    assert!(!e.contains("os error"), "{e}");
    assert_eq!(
        std::fs::read_to_string(t.path().join("taken")).unwrap(),
        "x"
    );
}

#[test]
fn render_writes_the_chosen_formats_and_a_summary_a_person_reads() {
    let t = tempfile::tempdir().unwrap();
    let o = scaena(t.path(), &["render", "note-a", "--size", "40x20"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The default folder; no CSV unless asked for.
    assert_eq!(
        files(&t.path().join("scaena-out")),
        [
            "note-a.png",
            "note-a.svg",
            "note-a_results.json",
            "note-a_wall.npy",
            "note-a_wall.png",
            "note-a_wall_point_fit.png",
            "note-a_wall_point_fit_residual.npy",
            "note-a_wall_slide.png"
        ]
    );
    let e = text(&o.stderr);
    assert!(
        e.contains("Evidence: the best single point source"),
        "the fit is evidence in the summary: {e}"
    );
    assert!(
        !e.contains("[]") && !e.contains("[\""),
        "no debug lists: {e}"
    );
    assert!(
        e.contains("M1") && e.contains("supported by the physical criteria"),
        "{e}"
    );
    assert!(e.contains("wall 40 × 20 px"), "{e}");
    assert!(
        e.contains("wrote 8 files to scaena-out: note-a.png, note-a.svg"),
        "{e}"
    );
    let o = scaena(
        t.path(),
        &[
            "render",
            "note-b",
            "--size",
            "40x20",
            "--out",
            "c",
            "--formats",
            "csv,json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        files(&t.path().join("c")),
        ["note-b_results.json", "note-b_wall.csv"]
    );
    let o = scaena(t.path(), &["render", "note-b", "--formats", "png,gif"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("gif"));
}

/// The names and contents of the files of `dir` (but for the marker).
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files(dir)
        .into_iter()
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap_or_default();
            (n, b)
        })
        .collect()
}

#[test]
fn a_folder_where_an_output_goes_fails_and_keeps_the_old_set() {
    let t = tempfile::tempdir().unwrap();
    let args = [
        "render",
        "note-a",
        "--size",
        "40x20",
        "--out",
        "o",
        "--formats",
        "png,npy,csv,json,svg",
    ];
    assert!(scaena(t.path(), &args).status.success());
    let out = t.path().join("o");
    std::fs::remove_file(out.join("note-a_wall.png")).unwrap();
    std::fs::create_dir(out.join("note-a_wall.png")).unwrap();
    let before = snapshot(&out);
    let mut other = args.to_vec();
    other[3] = "50x25";
    let o = scaena(t.path(), &other);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("note-a_wall.png") && e.contains("folder"), "{e}");
    assert_eq!(snapshot(&out), before, "the old set is intact");
    assert_eq!(files(t.path()), ["o"], "no temporaries");
}

#[cfg(unix)]
#[test]
fn planted_links_at_predictable_names_are_never_followed() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = d.join("o");
    std::fs::create_dir(&out).unwrap();
    // The names an attacker can guess: the outputs, the marker, and the
    // temporary names of earlier versions for the next process ids.
    let pid = Command::new("true").spawn().unwrap().id();
    let names = [
        "note-a.svg",
        "note-a_results.json",
        "note-a_wall.csv",
        "note-a_wall.npy",
        "note-a_wall.png",
    ];
    let mut planted = vec![out.join(".scaena-outputs")];
    for n in names {
        planted.push(out.join(n));
        planted.extend((pid..pid + 200).map(|p| out.join(format!(".{n}.{p}.tmp"))));
    }
    for p in &planted {
        std::os::unix::fs::symlink(&victim, p).unwrap();
    }
    let o = scaena(
        d,
        &[
            "render",
            "note-a",
            "--size",
            "40x20",
            "--out",
            "o",
            "--formats",
            "png,npy,csv,json,svg",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    for n in names {
        let m = std::fs::symlink_metadata(out.join(n)).unwrap();
        assert!(m.is_file(), "{n} is the new file");
    }
}

/// Kill renders at moments spread over their run: the folder always holds
/// the old set or the new set, whole, and the next run clears what the
/// killed ones left.
#[cfg(unix)]
#[test]
fn a_render_killed_at_any_moment_leaves_a_whole_set() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let render = |size: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_scaena"));
        c.args([
            "render",
            "note-b",
            "--size",
            size,
            "--out",
            "o",
            "--formats",
            "png,npy,csv,json,svg",
        ])
        .current_dir(d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
        c
    };
    // Which size the set in the folder has, checking that it is whole.
    let set_size = || -> (u64, u64) {
        let out = d.join("o");
        assert_eq!(
            files(&out),
            [
                "note-b.png",
                "note-b.svg",
                "note-b_results.json",
                "note-b_wall.csv",
                "note-b_wall.npy",
                "note-b_wall.png",
                "note-b_wall_point_fit.png",
                "note-b_wall_point_fit_residual.npy",
                "note-b_wall_slide.png"
            ]
        );
        let json = json_file(&out.join("note-b_results.json"));
        let res = &json["surfaces"][0]["resolution"];
        let (w, h) = (res[0].as_u64().unwrap(), res[1].as_u64().unwrap());
        let npy = std::fs::read(out.join("note-b_wall.npy")).unwrap();
        let hl = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert_eq!(
            npy.len() as u64,
            10 + hl as u64 + w * h * 12,
            "npy whole and of the same set"
        );
        let csv = std::fs::read(out.join("note-b_wall.csv")).unwrap();
        assert_eq!(
            csv.iter().filter(|&&b| b == b'\n').count() as u64,
            1 + w * h,
            "csv whole"
        );
        (w, h)
    };
    assert!(render("40x20").status().unwrap().success());
    assert_eq!(set_size(), (40, 20));
    // How long a full render of the new set takes.
    let start = std::time::Instant::now();
    assert!(render("400x200").status().unwrap().success());
    let full = start.elapsed();
    assert_eq!(set_size(), (400, 200));
    let mut sizes = std::collections::BTreeSet::new();
    for (i, size) in ["40x20", "400x200"].iter().cycle().take(10).enumerate() {
        let before = set_size();
        let mut child = render(size).spawn().unwrap();
        std::thread::sleep(full.mul_f64(i as f64 / 9.0 * 1.1));
        let _ = child.kill();
        let _ = child.wait();
        let after = set_size();
        let wanted = if *size == "40x20" {
            (40, 20)
        } else {
            (400, 200)
        };
        assert!(after == before || after == wanted, "{after:?}");
        sizes.insert(after);
    }
    // The next run leaves no temporaries of the killed ones.
    assert!(render("40x20").status().unwrap().success());
    assert_eq!(files(d), ["o"]);
    assert!(files(&d.join("o")).iter().all(|n| !n.contains("tmp")));
}

#[test]
fn the_readme_lists_every_command_and_the_default_folder_is_ignored() {
    let t = tempfile::tempdir().unwrap();
    let help = text(&scaena(t.path(), &["--help"]).stdout);
    let commands: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    assert!(commands.contains(&"bench"), "{help}");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let section = &readme[readme.find("## Commands").unwrap()..];
    for c in commands {
        assert!(
            section.contains(&format!("scaena {c}")),
            "README: scaena {c}"
        );
    }
    assert!(readme.starts_with(
        "# SCAENA\n\n```sh\ncargo run --release -- reproduce\ncargo test --workspace --release\n```\n"
    ));
    let ignored = std::fs::read_to_string(root.join(".gitignore")).unwrap();
    assert!(ignored.lines().any(|l| l.trim_matches('/') == "scaena-out"));
}

/// The crates the workspace's manifest compiles unoptimised (only the tests
/// use them) are none of them a dependency of what SCAENA ships (on this
/// host; the Lab's wasm engine is compared byte for byte by `build.sh
/// --check`), so no command, server or Lab engine runs unoptimised code.
#[test]
fn the_unoptimised_crates_are_the_tests_own() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    // The release profile's package tables that set opt-level 0.
    let mut unoptimised: Vec<&str> = Vec::new();
    let mut table = None;
    for l in manifest.lines().map(str::trim) {
        if l.starts_with('[') {
            table = l
                .strip_prefix("[profile.release.package.")
                .and_then(|n| n.strip_suffix(']'));
        } else if let Some(name) = table
            && l.replace(' ', "") == "opt-level=0"
        {
            unoptimised.push(name);
        }
    }
    assert!(unoptimised.contains(&"jsonschema"), "{unoptimised:?}");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--workspace", "--locked", "--edges", "normal,build"])
        .args(["--prefix", "none"])
        .current_dir(&root)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let tree = text(&out.stdout);
    let shipped: std::collections::BTreeSet<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(
        shipped.contains("scaena") && shipped.contains("glam"),
        "{tree}"
    );
    for name in unoptimised {
        assert!(
            !shipped.contains(name),
            "{name} is compiled unoptimised but SCAENA ships it"
        );
    }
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

/// 17.7: `render --figure-view` draws the figure and the slide in false
/// colour with isolux lines and a colour bar (the library's figure code,
/// the Lab's export's); a bad view is refused before any work, with
/// nothing written.
#[test]
fn render_draws_the_figure_in_the_view_asked_for_and_refuses_a_bad_one() {
    let t = tempfile::tempdir().unwrap();
    // note-b's figure at 60 × 30 with the figure options `view`, into `out`.
    let figure = |out: &str, view: &[&str]| {
        let mut args = vec!["render", "note-b", "--size", "60x30", "--formats", "svg"];
        args.extend_from_slice(view);
        args.extend_from_slice(&["--out", out]);
        let o = scaena(t.path(), &args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        std::fs::read_to_string(t.path().join(out).join("note-b.svg")).unwrap()
    };
    let svg = figure(
        "fc",
        &["--figure-view", "false-colour", "--figure-range", "p99"],
    );
    assert!(svg.contains(r#"class="colour-bar""#) && svg.contains(r#"class="isolux""#));
    // The caption may wrap: its words, without the markup between them.
    let words = |svg: &str| {
        let mut t = String::new();
        let mut tag = false;
        for ch in svg.chars() {
            match ch {
                '<' => {
                    tag = true;
                    t.push(' ');
                }
                '>' => tag = false,
                c if !tag => t.push(c),
                _ => {}
            }
        }
        t.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    assert!(words(&svg).contains("top at the 99th percentile"));
    let slide = std::fs::read_to_string(t.path().join("fc/note-b_wall_slide.svg"));
    // The slide is written as PNG only; its SVG is not kept.
    assert!(slide.is_err() || slide.unwrap().contains("colour-bar"));
    assert!(t.path().join("fc/note-b_wall_slide.png").exists());
    let svg = figure(
        "vis",
        &[
            "--figure-view",
            "visibility",
            "--figure-source",
            "key",
            "--isolux",
            "0.1,0.9",
        ],
    );
    assert!(
        svg.contains(r#"data-map="cividis""#) && words(&svg).contains("Lines at v = 0.1, 0.9.")
    );
    for (args, says) in [
        (&["--figure-view", "heat"][..], "--figure-view: \"heat\""),
        (&["--figure-view", "visibility"][..], "name its source"),
        (
            &["--figure-source", "nobody"][..],
            "--figure-source: no source \"nobody\"",
        ),
        (&["--figure-range", "p0"][..], "--figure-range"),
        (&["--isolux", "1,x"][..], "--isolux: \"x\""),
    ] {
        let mut all = vec!["render", "note-b", "--size", "20x10", "--out", "bad"];
        all.extend_from_slice(args);
        let o = scaena(t.path(), &all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            text(&o.stderr).contains(says),
            "{args:?}: {}",
            text(&o.stderr)
        );
        assert!(!t.path().join("bad").exists(), "{args:?} wrote something");
    }
    // `render --help` documents the options.
    let help = text(&scaena(t.path(), &["render", "--help"]).stdout);
    for opt in [
        "--figure-view",
        "--figure-source",
        "--figure-range",
        "--isolux",
    ] {
        assert!(help.contains(opt), "{opt}");
    }
}
