//! Each analysis rule on small synthetic images.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use common::{scene, wall};
use scaena::analysis::analyse_surface;
use scaena::illuminance::{SourceLayer, SurfaceRender, composite};
use scaena::scene::Scene;

const NX: usize = 20;
const NY: usize = 10;

/// Two sources of the given colours over a 2 m × 1 m wall (0.1 m pixels).
fn two_sources(c0: &str, c1: &str) -> Scene {
    scene(&format!(
        "schema = 1\n{}\n[[source]]\nlabel = \"a\"\nposition_m = [-1.0, 1.0, 1.0]\nintensity = 1.0\ncolour = {c0}\n[[source]]\nlabel = \"b\"\nposition_m = [1.0, 1.0, 1.0]\nintensity = 1.0\ncolour = {c1}\n",
        wall(5.0, 2.0, 1.0, 1.0, NX, NY)
    ))
}

/// A surface render from per-source (unoccluded, visibility) fields.
fn synth(scene: &Scene, layers: Vec<(Vec<f32>, Vec<f32>)>) -> SurfaceRender {
    let layers: Vec<SourceLayer> = layers
        .into_iter()
        .enumerate()
        .map(|(k, (u, v))| SourceLayer {
            source: k,
            unoccluded: u,
            visibility: v,
        })
        .collect();
    let rgb = composite(scene, NX * NY, &layers);
    SurfaceRender {
        surface: 0,
        nx: NX,
        ny: NY,
        layers,
        rgb,
    }
}

fn field(f: impl Fn(usize, usize) -> f32) -> Vec<f32> {
    (0..NX * NY).map(|i| f(i / NX, i % NX)).collect()
}

#[test]
fn one_warm_white_source_mixes_under_the_note_rule_but_not_physically() {
    let s = scene(&format!(
        "schema = 1\n{}\n[[source]]\nposition_m = [0.0, 1.0, 1.0]\nintensity = 1.0\ncolour = \"warm-white\"\n",
        wall(5.0, 2.0, 1.0, 1.0, NX, NY)
    ));
    let sr = synth(&s, vec![(field(|_, _| 0.5), field(|_, _| 1.0))]);
    let a = analyse_surface(&s, &s.surfaces[0], &sr);
    assert!(
        a.note_v0_1.mixing_detected,
        "warm white has all three channels ≥ 0.1"
    );
    assert!(!a.colour_mixing.detected);
    assert_eq!(a.criteria.physical.m1, "supported");
}

#[test]
fn two_colours_meeting_mix_two_equal_colours_do_not() {
    let rg = two_sources("\"red\"", "\"green\"");
    let both = synth(
        &rg,
        vec![
            (field(|_, _| 1.0), field(|_, _| 1.0)),
            (field(|_, _| 1.0), field(|_, _| 1.0)),
        ],
    );
    let a = analyse_surface(&rg, &rg.surfaces[0], &both);
    assert!(a.colour_mixing.detected);
    assert_eq!(a.colour_mixing.zones[0].hue_name, "yellow");
    assert_eq!(a.criteria.physical.paths, vec!["colour_mixing"]);
    // Same chromaticity: no mixing however much light.
    let ww = two_sources("\"white\"", "[0.5, 0.5, 0.5]");
    let both = synth(
        &ww,
        vec![
            (field(|_, _| 1.0), field(|_, _| 1.0)),
            (field(|_, _| 1.0), field(|_, _| 1.0)),
        ],
    );
    assert!(
        !analyse_surface(&ww, &ww.surfaces[0], &both)
            .colour_mixing
            .detected
    );
    // Red only reaches the left half: mixing only on the right half (1 m²... 0.5 m²).
    let half = synth(
        &rg,
        vec![
            (
                field(|_, _| 1.0),
                field(|_, c| if c < 10 { 1.0 } else { 0.0 }),
            ),
            (
                field(|_, _| 1.0),
                field(|_, c| if c < 10 { 0.0 } else { 1.0 }),
            ),
        ],
    );
    let a = analyse_surface(&rg, &rg.surfaces[0], &half);
    assert!(!a.colour_mixing.detected, "red and green never meet");
    // A faint second colour below the minimum share does not count.
    let faint = synth(
        &rg,
        vec![
            (field(|_, _| 1.0), field(|_, _| 1.0)),
            (field(|_, _| 0.05), field(|_, _| 1.0)),
        ],
    );
    assert!(
        !analyse_surface(&rg, &rg.surfaces[0], &faint)
            .colour_mixing
            .detected
    );
}

#[test]
fn shadow_regions_per_source_union_and_minimum_size() {
    let s = two_sources("\"white\"", "\"white\"");
    // Source a: a 4 × 4 hard shadow (0.16 m² ≥ 0.108) and a 2 × 2 speck (0.04 m²).
    let va = field(|r, c| {
        if (2..6).contains(&r) && (2..6).contains(&c) || (r < 2 && c >= 18) {
            0.0
        } else {
            1.0
        }
    });
    // Source b: a soft shadow: visibility ramps from 0 to 1 over columns 12..18, rows 0..10.
    let vb = field(|_, c| ((c as f32 - 12.0) / 6.0).clamp(0.0, 1.0));
    let sr = synth(&s, vec![(field(|_, _| 1.0), va), (field(|_, _| 1.0), vb)]);
    let a = analyse_surface(&s, &s.surfaces[0], &sr);
    let pa = &a.sources[0];
    assert_eq!(pa.shadow_regions.len(), 1);
    assert_eq!(pa.shadow_regions[0].pixels, 16);
    assert_eq!(pa.small_shadow_pixels, 4);
    assert!((pa.umbra_area_m2 - 0.2).abs() < 1e-9);
    assert_eq!(pa.penumbra_area_m2, 0.0);
    let pb = &a.sources[1];
    assert_eq!(pb.shadow_regions.len(), 1);
    assert!(pb.penumbra_area_m2 > 0.4, "{}", pb.penumbra_area_m2);
    assert!(pb.shadow_regions[0].touches_edge);
    assert_eq!(a.shadows.shadow_count, 2);
    assert_eq!(a.shadows.sources_casting_shadows, vec!["a", "b"]);
    assert_eq!(
        a.criteria.physical.paths,
        vec!["multiple_shadows", "penumbra"]
    );
    // The note's literal rule: union regions of ≥ 30 pixels.
    assert_eq!(
        a.note_v0_1.shadow_count, 1,
        "{:?}",
        a.note_v0_1.shadow_region_pixels
    );
}

#[test]
fn shadows_only_count_where_the_source_sends_light() {
    let s = two_sources("\"white\"", "\"white\"");
    // Source a is "blocked" everywhere but sends light only to column 0.
    let sr = synth(
        &s,
        vec![
            (
                field(|_, c| if c == 0 { 1.0 } else { 0.0 }),
                field(|_, _| 0.0),
            ),
            (field(|_, _| 1.0), field(|_, _| 1.0)),
        ],
    );
    let a = analyse_surface(&s, &s.surfaces[0], &sr);
    assert_eq!(
        a.sources[0].shadow_regions.len(),
        0,
        "10 px of 0.01 m² are below the minimum area"
    );
    assert_eq!(a.sources[0].lit_pixels, 10);
}

#[test]
fn the_note_penumbra_rule_counts_gradients_per_pixel_of_the_tonemapped_image() {
    let s = scene(&format!(
        "schema = 1\n{}\n[[source]]\nposition_m = [0.0, 1.0, 1.0]\nintensity = 1.0\n",
        wall(5.0, 2.0, 1.0, 1.0, NX, NY)
    ));
    // A hard edge: E = 1 left, 0 right → tonemapped 0.5 / 0 → gradient 0.25 next to it: above the band.
    let hard = synth(
        &s,
        vec![(
            field(|_, _| 1.0),
            field(|_, c| if c < 10 { 1.0 } else { 0.0 }),
        )],
    );
    let a = analyse_surface(&s, &s.surfaces[0], &hard);
    assert!((a.note_v0_1.max_gradient - 0.25).abs() < 1e-6);
    assert_eq!(a.note_v0_1.gradient_band_fraction, 0.0);
    // A smaller hard step: E 0.2 → tonemapped 0.1667, gradient 0.083 on 2 columns of 20: 10 % ≥ 2 %.
    let step = synth(
        &s,
        vec![(
            field(|_, _| 0.2),
            field(|_, c| if c < 10 { 1.0 } else { 0.0 }),
        )],
    );
    let a = analyse_surface(&s, &s.surfaces[0], &step);
    assert!((a.note_v0_1.gradient_band_fraction - 0.1).abs() < 1e-9);
    assert!(
        a.note_v0_1.penumbra_detected,
        "a hard edge triggers the note's penumbra rule"
    );
    assert!(!a.criteria.physical.penumbra, "but it has no penumbra");
    // A wide soft ramp: gradient ≤ 0.016 per pixel < 0.03: the note's rule misses it.
    let soft = synth(&s, vec![(field(|_, _| 0.3), field(|_, c| c as f32 / 19.0))]);
    let a = analyse_surface(&s, &s.surfaces[0], &soft);
    assert!(!a.note_v0_1.penumbra_detected);
    assert!(a.criteria.physical.penumbra);
}

#[test]
fn contrast_ratios_are_named_and_unbounded_over_black() {
    let s = scene(&format!(
        "schema = 1\n{}\n[[source]]\nposition_m = [0.0, 1.0, 1.0]\nintensity = 1.0\n",
        wall(5.0, 2.0, 1.0, 1.0, NX, NY)
    ));
    let sr = synth(
        &s,
        vec![(
            field(|_, c| 1.0 + c as f32),
            field(|r, c| if r < 5 && c < 5 { 0.0 } else { 1.0 }),
        )],
    );
    let a = analyse_surface(&s, &s.surfaces[0], &sr);
    assert_eq!(a.contrast.max_over_min, None, "umbra is black");
    assert_eq!(a.contrast.lit_over_shadow, None);
    let lit = a.contrast.lit_max_over_min.unwrap();
    assert!((lit - 20.0).abs() < 1e-4, "{lit}");
    assert_eq!(a.illuminance.min, 0.0);
    assert!((a.illuminance.max - 20.0).abs() < 1e-5);
    // Uniform light: U0 = 1, ratios 1.
    let flat = synth(&s, vec![(field(|_, _| 2.0), field(|_, _| 1.0))]);
    let a = analyse_surface(&s, &s.surfaces[0], &flat);
    assert!((a.contrast.uniformity_u0.unwrap() - 1.0).abs() < 1e-9);
    assert!((a.contrast.tonemapped_max_over_min.unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn the_literal_note_criterion_refutes_m1_with_a_single_shadow() {
    let a = scaena::presets::load(scaena::presets::find("note-a").unwrap()).unwrap();
    let r = common::render(&a);
    let an = scaena::analysis::analyse(&a, &r);
    assert_eq!(an.verdict.physical.m1, "supported");
    assert_eq!(an.verdict.note_v0_1.shadow_count, 1);
    assert!(
        an.verdict
            .note_v0_1
            .paths
            .contains(&"multiple_shadows".to_string())
    );
}

#[test]
fn a_zone_gives_its_range_of_colours_and_warm_white_is_not_yellow() {
    let load = |n: &str| scaena::presets::load(scaena::presets::find(n).unwrap()).unwrap();
    // Scenario C: the mean of the one zone is grey-white, but the wall runs
    // from pink to green.
    let c = load("note-c");
    let r = scaena::illuminance::render(&c, scaena::illuminance::Method::Fast, &|_| {});
    let a = scaena::analysis::analyse(&c, &r);
    let z = &a.surfaces[0].colour_mixing.zones[0];
    assert_eq!(z.hue_name, "white", "{z:?}");
    assert_ne!(z.colour_range_names[0], z.colour_range_names[1], "{z:?}");
    assert_ne!(z.colour_range[0], z.colour_range[1]);
    // Scenario A: one warm-white lamp.
    let a_scene = load("note-a");
    let r = scaena::illuminance::render(&a_scene, scaena::illuminance::Method::Fast, &|_| {});
    let a = scaena::analysis::analyse(&a_scene, &r);
    assert_eq!(a.surfaces[0].colour_mixing.zones[0].hue_name, "warm white");
}
