//! Sweeps and the best single point source against closed forms.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::DVec3;
use scaena::experiment::fit::fit_point_source_from;
use scaena::experiment::measure::{Cell, Measure};
use scaena::experiment::sweep::{self, SweepFile, SweepResult, SweepSpec, Vary, fit_power};
use scaena::experiment::{FieldPath, fit_point_source, plot};
use scaena::illuminance::{Method, render};
use scaena::scene::{NoFiles, SceneFile, parse_toml, resolve_scene};

fn preset_file(name: &str) -> SceneFile {
    parse_toml(scaena::presets::find(name).unwrap().toml).unwrap()
}

fn sweep_of(file: &SceneFile, varies: &[&str], measures: &str, zip: bool) -> SweepResult {
    let varies = varies.iter().map(|v| Vary::parse(v).unwrap()).collect();
    let spec = SweepSpec::new(
        "test".into(),
        String::new(),
        varies,
        zip,
        Measure::parse_list(measures).unwrap(),
    )
    .unwrap();
    let planned = sweep::plan(file, &NoFiles, &spec).unwrap();
    sweep::run(file, planned, &spec, &|| {}).unwrap()
}

#[test]
fn inverse_square_exponent_is_minus_two() {
    // The lamp moves along the wall's normal through (−2, 3): cos θ = 1,
    // r = 5 − z; ε = 1e-4 m² is negligible against r² ≥ 0.25 m².
    let r = sweep_of(
        &preset_file("note-a"),
        &["source.lamp.position_m.z=1:4.5:8"],
        "E:wall:-2,3",
        false,
    );
    let pts: Vec<(f64, f64)> = r
        .runs
        .iter()
        .map(|run| {
            (
                run.distance_m[0].unwrap(),
                run.readings[0].value.number().unwrap(),
            )
        })
        .collect();
    let f = fit_power(&pts).unwrap();
    assert!((f.slope + 2.0).abs() < 1e-3, "exponent {}", f.slope);
    // Each run against the closed form I cos θ / (r² + ε) × Y(warm white).
    let scene = resolve_scene(&preset_file("note-a"), &NoFiles).unwrap();
    let y = scaena::colour::luminance(scene.sources[0].colour);
    for (d, e) in &pts {
        let closed = 10.0 * y / (d * d + 1e-4);
        assert!((e - closed).abs() / closed < 1e-6, "r {d}: {e} vs {closed}");
    }
    assert!(
        r.markdown().contains("E ∝ r^k with k = -1.9998"),
        "{}",
        r.markdown()
    );
}

#[test]
fn point_illuminance_follows_the_cosine_law_off_axis() {
    // E:wall:1,1 from the lamp at (−2, 3, z): I cos θ / (r² + ε) × Y.
    let r = sweep_of(
        &preset_file("note-a"),
        &["source.lamp.position_m.z=1:3:3"],
        "E:wall:1,1",
        false,
    );
    let scene = resolve_scene(&preset_file("note-a"), &NoFiles).unwrap();
    let y = scaena::colour::luminance(scene.sources[0].colour);
    for run in &r.runs {
        let s = DVec3::new(-2.0, 3.0, run.values[0]);
        let p = DVec3::new(1.0, 1.0, 5.0);
        let d = s - p;
        let cos = -d.z / d.length(); // the wall's normal is −z
        let closed = 10.0 * y * cos / (d.length_squared() + 1e-4);
        let e = run.readings[0].value.number().unwrap();
        assert!(
            cos > 0.0 && (e - closed).abs() / closed.abs() < 1e-6,
            "{e} vs {closed}"
        );
        let law = run.readings[0]
            .predicted
            .as_ref()
            .unwrap()
            .number()
            .unwrap();
        let want = 10.0 * y * cos / d.length_squared();
        assert!((law - want).abs() / law < 1e-9, "law {law} vs {want}");
    }
}

fn sphere_scene(diameter: f64) -> SceneFile {
    parse_toml(&format!(
        r#"
schema = 1
name = "sphere"
[[surface]]
label = "wall"
centre_m = [0.0, 1.5, 5.0]
normal = [0.0, 0.0, -1.0]
u_axis = [1.0, 0.0, 0.0]
size_m = [3.0, 3.0]
resolution = [240, 240]
[[occluder]]
kind = "sphere"
label = "ball"
centre_m = [0.0, 1.5, 2.5]
radius_m = 0.3
[[source]]
label = "box"
type = "soft"
position_m = [0.0, 1.5, 0.0]
intensity = 10.0
diameter_m = {diameter}
subsources = 256
"#
    ))
    .unwrap()
}

#[test]
fn penumbra_width_of_a_sphere_follows_similar_triangles() {
    let r = sweep_of(
        &sphere_scene(0.2),
        &["source.box.diameter_m=0.1:0.5:5"],
        "penumbra_width:box",
        false,
    );
    for run in &r.runs {
        let measured = run.readings[0].value.number().unwrap();
        let predicted = run.readings[0]
            .predicted
            .as_ref()
            .unwrap()
            .number()
            .unwrap();
        // Similar triangles: w = s (5 − d) / d, d the distance to the sphere's
        // silhouette (≈ 2.5 m), times the band fraction of a disc.
        assert!(
            (measured - predicted).abs() / predicted < 0.1,
            "s {}: measured {measured} predicted {predicted}",
            run.values[0]
        );
    }
    // Proportional to s.
    let pts: Vec<(f64, f64)> = r
        .runs
        .iter()
        .map(|run| (run.values[0], run.readings[0].value.number().unwrap()))
        .collect();
    let f = sweep::fit_line(&pts).unwrap();
    assert!(f.intercept.abs() < 0.02, "{f:?}");
}

#[test]
fn csv_has_the_varied_fields_then_the_measures_with_units() {
    let r = sweep_of(
        &preset_file("note-b"),
        &[
            "source.key.diameter_m=0.1:0.3:2",
            "source.fill.intensity=1:3:2",
        ],
        "E:wall:0,2.5,shadow_area:key,U0,verdict",
        false,
    );
    let csv = r.csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "source.key.diameter_m,source.fill.intensity,\"E:wall:0,2.5 [rel.]\",\"E:wall:0,2.5 predicted [rel.]\",\
         shadow_area:key [m²],shadow_area:key predicted [m²],U0,verdict"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4, "a 2 × 2 grid");
    assert!(rows[0].starts_with("0.1,1,"), "{}", rows[0]);
    assert!(
        rows[1].starts_with("0.1,3,"),
        "the last field varies fastest: {}",
        rows[1]
    );
    assert!(rows.iter().all(|r| r.ends_with(",refuted")));
    // One panel per measure in the plot.
    let svg = plot::svg(&r);
    assert_eq!(svg.matches("class=\"panel\"").count(), 4);
    assert!(svg.contains("class=\"predicted\""));
}

#[test]
fn zipped_fields_move_together() {
    let r = sweep_of(
        &preset_file("note-c"),
        &[
            "source.red.position_m.y=2.5:1:4",
            "source.green.position_m.y=2.5:1:4",
        ],
        "shadows",
        true,
    );
    assert_eq!(r.runs.len(), 4);
    assert!(r.runs.iter().all(|run| run.values[0] == run.values[1]));
}

#[test]
fn bad_paths_and_ranges_are_refused() {
    let file = preset_file("note-b");
    let set = |p: &str| {
        FieldPath::parse(p)
            .and_then(|p| p.set(&file, 1.0))
            .unwrap_err()
            .0
    };
    let m = set("source.nokey.diameter_m");
    assert!(
        m.contains("key ([0])") && m.contains("fill ([1])") && m.contains("back ([2])"),
        "{m}"
    );
    let m = set("source[7].intensity");
    assert!(m.contains("no source [7]"), "{m}");
    let m = set("source.key.diametre_m");
    assert!(
        m.contains("no such field") && m.contains("diameter_m"),
        "{m}"
    );
    let m = set("lamp.key.x");
    assert!(
        m.contains("starts with source, occluder, surface, settings or analysis"),
        "{m}"
    );
    let m = set("source.key.position_m.w");
    assert!(
        m.contains("no such field") || m.contains("not inside a table"),
        "{m}"
    );
    let m = set("source.key.position_m[3]");
    assert!(m.contains("component 3 of a list of 3"), "{m}");
    let m = set("source.key");
    assert!(m.contains("name a field"), "{m}");
    let whole = FieldPath::parse("source.key.subsources")
        .unwrap()
        .set(&file, 2.5)
        .unwrap_err()
        .0;
    assert!(whole.contains("whole numbers"), "{whole}");
    for (v, want) in [
        ("source.key.diameter_m", "PATH=START:END:STEPS"),
        ("source.key.diameter_m=0:1", "PATH=START:END:STEPS"),
        ("source.key.diameter_m=0:x:3", "END `x` is not a number"),
        ("source.key.diameter_m=0:1:0", "between 1 and 1000"),
        ("source.key.diameter_m=0:1:5000", "between 1 and 1000"),
        (
            "source.key.diameter_m=0:1:2.5",
            "whole number between 1 and 1000",
        ),
    ] {
        let e = Vary::parse(v).unwrap_err().0;
        assert!(e.contains(want), "{v}: {e}");
    }
    // A value the resolver refuses names the run.
    let spec = SweepSpec::new(
        "t".into(),
        String::new(),
        vec![Vary::parse("source.key.intensity=1:-5:2").unwrap()],
        false,
        Measure::parse_list("U0").unwrap(),
    )
    .unwrap();
    let e = sweep::plan(&file, &NoFiles, &spec).unwrap_err().0;
    assert!(
        e.contains("source.key.intensity = -5") && e.contains("intensity"),
        "{e}"
    );
    // Measures.
    for (m, want) in [
        ("E:wall", "E takes a surface and a point"),
        (
            "E:floor:0,1",
            "no surface 'floor'; the surfaces are wall ([0])",
        ),
        ("penumbra_width", "name the source"),
        ("contrast:sharpness", "the contrast ratios are"),
        ("brightness", "unknown measure"),
    ] {
        let parsed = Measure::parse_list(m);
        let e = match parsed {
            Err(e) => e.0,
            Ok(ms) => {
                let scene = resolve_scene(&file, &NoFiles).unwrap();
                ms[0].check(&scene).unwrap_err().0
            }
        };
        assert!(e.contains(want), "{m}: {e}");
    }
    // Too many runs.
    let e = SweepSpec::new(
        "t".into(),
        String::new(),
        vec![
            Vary::parse("source.key.intensity=1:2:1000").unwrap(),
            Vary::parse("source.fill.intensity=1:2:1000").unwrap(),
        ],
        false,
        Measure::parse_list("U0").unwrap(),
    )
    .unwrap_err()
    .0;
    assert!(e.contains("between 1 and 10000 runs"), "{e}");
}

#[test]
fn the_lesson_files_parse_and_name_real_fields() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(SweepFile::looks_like(&text), "{}", path.display());
        let f = SweepFile::parse(&text).unwrap();
        let spec = f.spec().unwrap();
        assert!(!f.description.clone().unwrap_or_default().is_empty());
        let mut scene = f.apply_set(&preset_file(&f.scene)).unwrap();
        scene.apply_overrides(f.size.map(|[w, h]| (w, h)), f.subsources);
        sweep::plan(&scene, &NoFiles, &spec).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert_eq!(n, 5);
}

#[test]
fn sweeps_do_not_depend_on_the_thread_count() {
    let file = preset_file("note-b");
    let a = sweep_of(
        &file,
        &["source.key.diameter_m=0.1:0.5:3"],
        "penumbra_width:key,Eavg",
        false,
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| {
        sweep_of(
            &file,
            &["source.key.diameter_m=0.1:0.5:3"],
            "penumbra_width:key,Eavg",
            false,
        )
    });
    assert_eq!(a.csv(), b.csv());
}

#[test]
fn fit_recovers_a_point_source() {
    let scene = resolve_scene(&preset_file("note-a"), &NoFiles).unwrap();
    let r = render(&scene, Method::Fast, &|_| {});
    let truth = scene.sources[0].position_m;
    let y = scaena::colour::luminance(scene.sources[0].colour) * scene.sources[0].intensity;
    let f = fit_point_source(&scene, 0, &r, false).unwrap();
    let p = DVec3::from_array(f.position_m);
    assert!((p - truth).length() < 1e-6, "{p} vs {truth}");
    assert!((f.intensity - y).abs() / y < 1e-6, "{} vs {y}", f.intensity);
    assert!(f.missed_fraction == 0.0 && f.rms_relative < 1e-6, "{f:?}");
    // From a start 0.3 m off, the search finds it again.
    let start = [truth + DVec3::new(0.2, -0.15, 0.15)];
    let g = fit_point_source_from(&scene, 0, &r, true, Some(&start)).unwrap();
    let q = DVec3::from_array(g.position_m);
    assert!((q - truth).length() < 1e-4, "{q} vs {truth}");
    let c = g.colour_linear_rgb.unwrap();
    let want = scene.sources[0].colour;
    let yw = scaena::colour::luminance(want);
    for k in 0..3 {
        assert!((c[k] - want[k] / yw).abs() < 1e-4, "{c:?} vs {want:?}");
    }
}

#[test]
fn no_single_point_source_explains_scenarios_b_and_c() {
    for (name, colour) in [("note-b", false), ("note-c", true)] {
        let scene = resolve_scene(&preset_file(name), &NoFiles).unwrap();
        let r = render(&scene, Method::Fast, &|_| {});
        let f = fit_point_source(&scene, 0, &r, colour).unwrap();
        assert!(f.missed_fraction > 0.05, "{name}: {f:?}");
        assert!(f.worst_relative > 0.2, "{name}: {f:?}");
        assert_eq!(f.residual.len(), 100 * 50);
        assert!(f.evidence().contains("misses by more than 5 %"));
    }
    let _ = Cell::Empty;
}
