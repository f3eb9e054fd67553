//! The fast renderer gives exactly the naive renderer's numbers: on every
//! preset, on hand-made hard cases and on random scenes, for any number of
//! threads. Bit-identical: every layer value and every RGB value has the
//! same bits.

use proptest::prelude::*;
use scaena::illuminance::{Method, Render, render_counted, render_with};
use scaena::scene::file::{OccluderFile, SourceFile, SurfaceFile};
use scaena::scene::{NoFiles, Scene, SceneFile, parse_toml, resolve_scene};

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Panics with the first differing value.
fn assert_same(what: &str, a: &Render, b: &Render) {
    assert_eq!(a.surfaces.len(), b.surfaces.len(), "{what}: surfaces");
    for (sa, sb) in a.surfaces.iter().zip(&b.surfaces) {
        assert_eq!(sa.layers.len(), sb.layers.len(), "{what}: layers");
        for (la, lb) in sa.layers.iter().zip(&sb.layers) {
            for (name, x, y) in [
                ("unoccluded", &la.unoccluded, &lb.unoccluded),
                ("visibility", &la.visibility, &lb.visibility),
            ] {
                if bits(x) != bits(y) {
                    let i = x
                        .iter()
                        .zip(y.iter())
                        .position(|(p, q)| p.to_bits() != q.to_bits())
                        .unwrap_or(0);
                    panic!(
                        "{what}: surface {} source {} {name} differs at pixel {i} (row {}, col {}): naive {} fast {}",
                        sa.surface,
                        la.source,
                        i / sa.nx,
                        i % sa.nx,
                        x[i],
                        y[i]
                    );
                }
            }
        }
        assert_eq!(bits(&sa.rgb), bits(&sb.rgb), "{what}: rgb");
    }
}

fn check(what: &str, scene: &Scene) {
    let naive = render_with(scene, Method::Naive, false, &|_| {});
    let fast = render_with(scene, Method::Fast, true, &|_| {});
    assert_same(what, &naive, &fast);
    let fast1 = render_with(scene, Method::Fast, false, &|_| {});
    assert_same(what, &naive, &fast1);
}

fn scene_of(file: &SceneFile) -> Scene {
    match resolve_scene(file, &NoFiles) {
        Ok(s) => s,
        Err(e) => panic!("scene does not resolve: {e}"),
    }
}

fn preset_file(name: &str) -> SceneFile {
    let p = scaena::presets::find(name).unwrap_or_else(|| panic!("preset {name}"));
    parse_toml(p.toml).unwrap_or_else(|e| panic!("preset {name}: {e}"))
}

#[test]
fn every_preset_at_its_own_size() {
    for p in scaena::presets::PRESETS {
        check(p.name, &scene_of(&preset_file(p.name)));
    }
}

#[test]
fn every_preset_with_many_subsources() {
    for p in scaena::presets::PRESETS {
        let mut f = preset_file(p.name);
        f.apply_overrides(Some((40, 20)), Some(97));
        check(p.name, &scene_of(&f));
    }
}

#[test]
fn result_does_not_depend_on_thread_count() {
    // Large enough for the layers to be rendered in parallel.
    let mut f = preset_file("note-b");
    f.apply_overrides(Some((256, 128)), Some(32));
    let scene = scene_of(&f);
    let runs: Vec<Render> = [1, 2, 3, 5]
        .iter()
        .map(|&n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap_or_else(|e| panic!("pool: {e}"));
            pool.install(|| render_with(&scene, Method::Fast, true, &|_| {}))
        })
        .collect();
    for r in &runs[1..] {
        assert_same("threads", &runs[0], r);
    }
}

/// Large enough for the parallel strips, with the exact reference.
#[test]
fn parallel_render_of_a_larger_wall() {
    let mut f = preset_file("note-b");
    f.apply_overrides(Some((256, 128)), Some(16));
    check("note-b 256x128x16", &scene_of(&f));
}

#[test]
fn counting_does_not_change_the_result() {
    let mut f = preset_file("note-b");
    f.apply_overrides(Some((40, 20)), Some(16));
    let scene = scene_of(&f);
    let (naive, ns) = render_counted(&scene, Method::Naive, false);
    let (fast, fs) = render_counted(&scene, Method::Fast, true);
    assert_same("counted", &naive, &fast);
    assert_same(
        "counted vs plain",
        &naive,
        &render_with(&scene, Method::Fast, true, &|_| {}),
    );
    assert_eq!(ns.pixel_sources, 40 * 20 * 3);
    assert_eq!(fs.pixel_sources, ns.pixel_sources);
    assert!(fs.segment_tests < ns.segment_tests, "{fs:?} vs {ns:?}");
}

/// Sources close to the plane, occluders beyond the sources, behind the
/// wall, through the wall, straddling a source's height, huge soft boxes,
/// panels facing away, spots.
#[test]
fn hard_cases() {
    let toml = r#"
schema = 1
name = "hard"
[[surface]]
label = "wall"
centre_m = [0.0, 1.5, 5.0]
normal = [0.0, 0.0, -1.0]
size_m = [6.0, 3.0]
resolution = [36, 18]
[[surface]]
label = "floor"
centre_m = [0.0, 0.0, 2.5]
normal = [0.0, 1.0, 0.0]
size_m = [6.0, 5.0]
resolution = [24, 20]
[[surface]]
label = "tilted"
centre_m = [-2.5, 1.5, 3.0]
normal = [1.0, 0.3, -0.4]
size_m = [3.0, 2.0]
resolution = [20, 14]
[[occluder]]
kind = "person"
position_m = [0.0, 0.0, 2.5]
[[occluder]]
kind = "sphere"
centre_m = [0.8, 1.0, 4.9]
radius_m = 0.3
[[occluder]]
kind = "box"
min_m = [-1.5, 0.0, 4.0]
max_m = [-1.0, 0.6, 5.5]
[[occluder]]
kind = "cylinder"
base_m = [1.5, 0.0, 6.0]
radius_m = 0.4
height_m = 2.0
[[occluder]]
kind = "sphere"
centre_m = [-0.5, 2.2, -1.2]
radius_m = 0.25
[[source]]
label = "grazing"
type = "soft"
position_m = [0.0, 1.5, 4.6]
diameter_m = 0.6
subsources = 24
intensity = 2.0
[[source]]
label = "huge"
type = "soft"
position_m = [0.5, 2.5, 1.0]
diameter_m = 2.5
subsources = 40
intensity = 3.0
[[source]]
label = "low"
type = "soft"
position_m = [-0.5, 2.2, -0.6]
diameter_m = 0.4
subsources = 12
intensity = 4.0
[[source]]
label = "panel"
type = "panel"
position_m = [1.0, 2.8, 1.2]
panel_size_m = [0.8, 0.5]
aim_at_m = [0.0, 1.0, 5.0]
subsources = 20
intensity = 5.0
[[source]]
label = "panel-disc"
type = "panel"
panel_shape = "disc"
position_m = [-1.0, 0.3, 3.0]
panel_size_m = [0.5, 0.5]
aim_at_m = [0.0, 0.0, 3.0]
subsources = 16
intensity = 5.0
[[source]]
label = "spot"
type = "spot"
position_m = [2.0, 3.0, 1.0]
aim_at_m = [0.0, 1.0, 5.0]
beam_angle_deg = 20.0
field_angle_deg = 35.0
intensity = 9.0
[[source]]
label = "soft-spot"
type = "soft"
diameter_m = 0.5
position_m = [-2.0, 3.0, 1.5]
aim_at_m = [0.0, 0.0, 3.0]
beam_angle_deg = 30.0
field_angle_deg = 60.0
intensity = 9.0
[[source]]
label = "behind"
position_m = [0.0, 1.0, 7.0]
intensity = 1.0
[[source]]
label = "near-floor"
type = "soft"
position_m = [2.0, 0.25, 2.0]
diameter_m = 0.4
intensity = 1.0
"#;
    let file = parse_toml(toml).unwrap_or_else(|e| panic!("{e}"));
    check("hard cases", &scene_of(&file));
}

// ---------------------------------------------------------------------------
// Random scenes.

fn surface_strategy() -> impl Strategy<Value = SurfaceFile> {
    (0usize..4, 6u64..22, 4u64..14, -0.6f64..0.6, -0.6f64..0.6).prop_map(|(kind, nx, ny, a, b)| {
        let (centre, normal, size) = match kind {
            0 => ([0.0, 1.5, 5.0], [0.0, 0.0, -1.0], [6.0, 3.0]),
            1 => ([0.0, 0.0, 2.5], [0.0, 1.0, 0.0], [6.0, 5.0]),
            2 => ([-3.0, 1.5, 2.5], [1.0, 0.0, 0.0], [5.0, 3.0]),
            _ => ([a, 1.5 + b, 5.0], [a, b, -1.0], [4.0, 2.5]),
        };
        SurfaceFile {
            label: Some(format!("s{kind}")),
            centre_m: centre,
            normal,
            u_axis: None,
            size_m: size,
            resolution: [nx, ny],
            reflectance: None,
            transmittance: None,
        }
    })
}

fn occluder_strategy() -> impl Strategy<Value = OccluderFile> {
    (
        0usize..4,
        -2.5f64..2.5,
        0.0f64..2.5,
        1.0f64..5.4,
        0.05f64..0.8,
        0.1f64..2.2,
    )
        .prop_map(|(kind, x, y, z, r, h)| match kind {
            0 => OccluderFile::Person {
                label: None,
                position_m: [x, 0.0, z],
                height_m: Some(1.2 + h / 2.0),
                body_radius_m: Some(0.1 + r / 3.0),
                head_radius_m: None,
                reflectance: None,
            },
            1 => OccluderFile::Cylinder {
                label: None,
                base_m: [x, y / 2.0, z],
                radius_m: r,
                height_m: h,
                reflectance: None,
            },
            2 => OccluderFile::Sphere {
                label: None,
                centre_m: [x, y, z],
                radius_m: r,
                reflectance: None,
            },
            _ => OccluderFile::Box {
                label: None,
                min_m: [x, y / 2.0, z],
                max_m: [x + r, y / 2.0 + h, z + r / 2.0],
                reflectance: None,
            },
        })
}

fn source_strategy() -> impl Strategy<Value = SourceFile> {
    (
        0usize..7,
        -3.0f64..3.0,
        0.1f64..4.0,
        -1.0f64..3.0,
        0.02f64..1.6,
        1u64..20,
        -1.0f64..1.0,
    )
        .prop_map(|(kind, x, y, z, d, n, aim)| {
            let mut s = SourceFile {
                position_m: [x, y, z],
                intensity: Some(1.0 + d),
                ..SourceFile::default()
            };
            match kind {
                0 => s.kind = Some("point".into()),
                1 => {
                    s.kind = Some("soft".into());
                    s.diameter_m = Some(d);
                    s.subsources = Some(n);
                }
                2 => {
                    s.kind = Some("panel".into());
                    s.panel_size_m = Some([d, d * (0.5 + aim.abs())]);
                    s.panel_shape = Some(if aim > 0.5 { "disc" } else { "rect" }.into());
                    s.aim_at_m = Some([aim, 1.0, 4.0]);
                    s.subsources = Some(n);
                }
                5 => {
                    // The converged disc (no sub-sources).
                    s.kind = Some("soft".into());
                    s.diameter_m = Some(d);
                    s.sampling = Some("converged".into());
                }
                6 => {
                    // The converged panel (no sub-sources).
                    s.kind = Some("panel".into());
                    s.panel_size_m = Some([d, d * (0.5 + aim.abs())]);
                    s.aim_at_m = Some([aim, 1.0, 4.0]);
                    s.sampling = Some("converged".into());
                }
                3 => {
                    s.kind = Some("spot".into());
                    s.aim_at_m = Some([aim * 2.0, 1.0, 5.0]);
                    s.beam_angle_deg = Some(25.0);
                    s.field_angle_deg = Some(50.0);
                }
                _ => {
                    s.kind = Some("soft".into());
                    s.diameter_m = Some(d);
                    s.subsources = Some(n);
                    s.aim_at_m = Some([aim * 2.0, 0.5, 4.0]);
                    s.beam_angle_deg = Some(40.0);
                    s.field_angle_deg = Some(70.0);
                }
            }
            s
        })
}

fn scene_strategy() -> impl Strategy<Value = SceneFile> {
    (
        prop::collection::vec(surface_strategy(), 1..3),
        prop::collection::vec(occluder_strategy(), 0..7),
        prop::collection::vec(source_strategy(), 1..4),
    )
        .prop_map(|(surfaces, occluders, sources)| {
            let sources = sources
                .into_iter()
                .enumerate()
                .map(|(i, mut s)| {
                    s.label = Some(format!("src{i}"));
                    s
                })
                .collect();
            SceneFile {
                schema: 1,
                name: Some("random".into()),
                surfaces,
                occluders,
                sources,
                ..SceneFile::default()
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes(file in scene_strategy()) {
        let scene = resolve_scene(&file, &NoFiles);
        prop_assume!(scene.is_ok());
        if let Ok(scene) = scene {
            check("random scene", &scene);
        }
    }
}

/// Scenes made of penumbrae, where the fast method classifies whole discs
/// at once (see the renderer's `silhouette` module): scenario B with the
/// person and the lights moved around, at 120 × 60 with 64 sub-sources,
/// and the presets with a floor, side light and a follow spot.
#[test]
fn penumbra_heavy_scenes() {
    let (mut batches, mut tiles) = (0, 0);
    for k in 0..8 {
        let mut f = preset_file("note-b");
        f.apply_overrides(Some((120, 60)), Some(64));
        let t = f64::from(k);
        if let Some(OccluderFile::Person { position_m, .. }) = f.occluders.first_mut() {
            *position_m = [-1.2 + 0.35 * t, 0.0, 1.6 + 0.3 * t];
        }
        for (i, s) in f.sources.iter_mut().enumerate() {
            let [x, y, z] = s.position_m;
            let di = i as f64;
            s.position_m = [x + 0.2 * (t - 4.0), y - 0.15 * t + 0.1 * di, z + 0.1 * t];
        }
        let scene = scene_of(&f);
        check(&format!("note-b moved {k}"), &scene);
        let st = render_counted(&scene, Method::Fast, true).1;
        batches += st.disc_batches;
        tiles += st.tile_batches;
    }
    // The scenes do exercise the whole-disc verdicts, for single pixels
    // and for tiles.
    eprintln!("{batches} whole-disc classifications of a pixel, {tiles} of a tile");
    assert!(
        batches > 500,
        "{batches} whole-disc classifications of a pixel"
    );
    assert!(tiles > 500, "{tiles} whole-disc classifications of a tile");
    for name in ["note-a-floor", "cross-light", "followspot"] {
        let mut f = preset_file(name);
        f.apply_overrides(Some((100, 60)), Some(64));
        check(name, &scene_of(&f));
    }
}
