//! The converged sampling of a rectangular panel (`type = "panel"`,
//! `sampling = "converged"`) against closed forms: the light of a
//! Lambertian rectangle (the projected solid angle of a rectangle parallel
//! to the receiver), the part a tall pole hides (a strip of the panel, by
//! the same formula), the limit of the note's sub-sources as their number
//! grows; exactly 1 with nothing in the way, and the fast method's
//! equality with the naive one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{refusal, scene, wall};
use scaena::illuminance::{Method, Render, render_with};
use scaena::scene::{Sampling, Scene};

/// A panel of `w` × `h` at (x, y, 0.5) facing +z (towards the wall at z = 5).
fn panel(x: f64, y: f64, (w, h): (f64, f64), extra: &str) -> String {
    format!(
        "[[source]]\nlabel = \"box\"\ntype = \"panel\"\nposition_m = [{x}, {y}, 0.5]\naim_at_m = [{x}, {y}, 5.0]\npanel_size_m = [{w}, {h}]\nintensity = 6.0\n{extra}\n"
    )
}

/// The projected solid angle, seen from a point at distance D from a
/// parallel plane, of the rectangle [x0, x1] × [y0, y1] of that plane
/// (coordinates from the foot of the perpendicular): the corner formula
/// g(X, Y) = ½ [X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))],
/// odd in X and in Y, by inclusion and exclusion.
fn parallel_rect(d: f64, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> f64 {
    let g = |x: f64, y: f64| {
        let (x, y) = (x / d, y / d);
        let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
        0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
    };
    g(x1, y1) - g(x0, y1) - g(x1, y0) + g(x0, y0)
}

fn render(s: &Scene, method: Method, parallel: bool) -> Render {
    render_with(s, method, parallel, &|_| {})
}

#[test]
fn converged_panels_are_selectable_and_refused_where_they_do_not_apply() {
    let s = scene(&format!(
        "schema = 1\n{}{}",
        wall(5.0, 2.0, 1.0, 2.0, 4, 2),
        panel(0.0, 2.0, (1.0, 0.6), "sampling = \"converged\"")
    ));
    assert_eq!(s.sources[0].sampling, Sampling::Converged);
    for (extra, field, says) in [
        (
            "sampling = \"converged\"\nsubsources = 16",
            "source[0].subsources",
            "remove one",
        ),
        (
            "sampling = \"converged\"\npanel_shape = \"disc\"",
            "source[0].sampling",
            "disc-shaped panel",
        ),
    ] {
        let e = refusal(&format!(
            "schema = 1\n{}{}",
            wall(5.0, 2.0, 1.0, 2.0, 4, 2),
            panel(0.0, 2.0, (1.0, 0.6), extra)
        ));
        assert!(e.contains(field) && e.contains(says), "{extra}: {e}");
    }
}

/// A pole tall enough that every line of sight passes it between its
/// ends hides a vertical strip of the panel: v = 1 − Π(strip) / Π(panel),
/// and the unoccluded light is (I / A) Π(panel), in every pixel.
#[test]
fn a_pole_hides_a_strip_of_the_panel_as_the_closed_form_says() {
    let (w, h) = (1.0, 0.6);
    let (cx, cz, r) = (0.05, 2.5, 0.04);
    let s = scene(&format!(
        "schema = 1\n{}[[occluder]]\nkind = \"cylinder\"\nbase_m = [{cx}, -5.0, {cz}]\nradius_m = {r}\nheight_m = 20.0\n{}",
        wall(5.0, 2.4, 1.2, 2.0, 48, 24),
        panel(0.0, 2.0, (w, h), "sampling = \"converged\"")
    ));
    let surface = &s.surfaces[0];
    let out = render(&s, Method::Naive, false);
    let layer = &out.surfaces[0].layers[0];
    let (mut worst_v, mut worst_u, mut penumbra) = (0.0f64, 0.0f64, 0);
    for row in 0..surface.ny {
        for col in 0..surface.nx {
            let p = surface.pixel_centre(row, col);
            let d = p.z - 0.5;
            // The two vertical planes through p tangent to the pole, where
            // they cross the panel's plane z = 0.5.
            let (dx, dz) = (cx - p.x, cz - p.z);
            let l = dx.hypot(dz);
            let alpha = (r / l).asin();
            let base = dz.atan2(dx);
            let xs = [base - alpha, base + alpha].map(|t| p.x + (0.5 - p.z) / t.sin() * t.cos());
            let (x0, x1) = (
                xs[0].min(xs[1]).max(-w / 2.0),
                xs[0].max(xs[1]).min(w / 2.0),
            );
            let ys = (2.0 - h / 2.0 - p.y, 2.0 + h / 2.0 - p.y);
            let whole = parallel_rect(d, (-w / 2.0 - p.x, w / 2.0 - p.x), ys);
            let hidden = if x0 < x1 {
                parallel_rect(d, (x0 - p.x, x1 - p.x), ys)
            } else {
                0.0
            };
            let (want_u, want_v) = (6.0 / (w * h) * whole, 1.0 - hidden / whole);
            let i = row * surface.nx + col;
            let (u, v) = (
                f64::from(layer.unoccluded[i]),
                f64::from(layer.visibility[i]),
            );
            worst_u = worst_u.max((u - want_u).abs() / want_u);
            worst_v = worst_v.max((v - want_v).abs());
            if want_v > 1e-3 && want_v < 1.0 - 1e-3 {
                penumbra += 1;
            }
            if hidden == 0.0 {
                assert_eq!(v, 1.0, "pixel {row}, {col}: nothing hidden");
            }
        }
    }
    assert!(penumbra > 100, "{penumbra} pixels in the pole's penumbra");
    assert!(
        worst_u < 1e-6,
        "unoccluded light off by {worst_u} (relative)"
    );
    assert!(worst_v < 1e-5, "visibility off by {worst_v}");
}

/// A person in front of a panel: the note's sub-sources converge to the
/// converged panel as their number grows.
fn person_scene(extra: &str) -> Scene {
    scene(&format!(
        "schema = 1\n{}[[occluder]]\nkind = \"person\"\nposition_m = [0.2, 0.0, 2.5]\n{}",
        wall(5.0, 4.0, 2.5, 1.25, 64, 40),
        panel(-0.6, 1.6, (1.2, 0.8), extra)
    ))
}

fn light(r: &Render) -> Vec<f64> {
    let l = &r.surfaces[0].layers[0];
    l.unoccluded
        .iter()
        .zip(&l.visibility)
        .map(|(&u, &v)| f64::from(u) * f64::from(v))
        .collect()
}

#[test]
fn sub_sources_converge_to_the_converged_panel() {
    let conv = render(
        &person_scene("sampling = \"converged\""),
        Method::Fast,
        true,
    );
    let want = light(&conv);
    let vis = &conv.surfaces[0].layers[0].visibility;
    let penumbra = vis.iter().filter(|&&v| v > 0.01 && v < 0.99).count();
    assert!(penumbra > 300, "{penumbra} penumbra pixels");
    let top = want.iter().copied().fold(0.0, f64::max);
    let mut errors = Vec::new();
    for n in [16, 256, 4096] {
        let got = light(&render(
            &person_scene(&format!("subsources = {n}")),
            Method::Fast,
            true,
        ));
        let worst = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs() / top)
            .fold(0.0, f64::max);
        errors.push(worst);
    }
    assert!(
        errors[0] > errors[1] && errors[1] > errors[2],
        "errors against the converged panel at 16, 256, 4096: {errors:?}"
    );
    assert!(errors[2] < 0.01, "{errors:?}");
}

#[test]
fn fast_equals_naive_and_the_thread_count_changes_nothing() {
    let s = person_scene("sampling = \"converged\"");
    let naive = render(&s, Method::Naive, false);
    for (fast, what) in [
        (render(&s, Method::Fast, true), "parallel"),
        (render(&s, Method::Fast, false), "one thread"),
    ] {
        let (a, b) = (&naive.surfaces[0].layers[0], &fast.surfaces[0].layers[0]);
        for i in 0..a.visibility.len() {
            assert_eq!(
                a.visibility[i].to_bits(),
                b.visibility[i].to_bits(),
                "{what}: visibility of pixel {i}"
            );
            assert_eq!(
                a.unoccluded[i].to_bits(),
                b.unoccluded[i].to_bits(),
                "{what}: unoccluded light of pixel {i}"
            );
        }
    }
    // Unshadowed pixels see exactly 1; the panel is wider than the body,
    // so its shadow has no umbra, only a deep penumbra.
    let v = &naive.surfaces[0].layers[0].visibility;
    let ones = v.iter().filter(|&&x| x == 1.0).count();
    assert!(ones > v.len() / 4, "{ones} of {} pixels exactly 1", v.len());
    assert!(v.iter().any(|&x| x < 0.5));
}
