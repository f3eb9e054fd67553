//! The physics against closed forms: inverse square, cosine law, similar
//! triangles, superposition, convergence.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use common::{render, scene, wall};
use glam::DVec3;

fn point_scene(pos: [f64; 3], i: f64, eps: f64, extra: &str) -> String {
    format!(
        "schema = 1\n[settings]\nepsilon_m2 = {eps}\n{}{extra}\n[[source]]\nlabel = \"s\"\nposition_m = [{}, {}, {}]\nintensity = {i}\n",
        wall(5.0, 6.0, 3.0, 1.5, 60, 30),
        pos[0],
        pos[1],
        pos[2]
    )
}

#[test]
fn point_source_gives_i_cos_over_r2_at_every_pixel() {
    let s = scene(&point_scene([-2.0, 3.0, 1.0], 10.0, 1e-4, ""));
    let r = render(&s);
    let sr = &r.surfaces[0];
    let surf = &s.surfaces[0];
    let src = DVec3::new(-2.0, 3.0, 1.0);
    for row in 0..surf.ny {
        for col in 0..surf.nx {
            let p = surf.pixel_centre(row, col);
            let d = src - p;
            let r2 = d.length_squared();
            let cos = d.dot(DVec3::new(0.0, 0.0, -1.0)) / r2.sqrt();
            let e = 10.0 * cos / (r2 + 1e-4);
            let i = row * surf.nx + col;
            let got = f64::from(sr.layers[0].unoccluded[i]);
            assert!(
                (got - e).abs() <= 1e-6 * e,
                "pixel {row},{col}: {got} vs {e}"
            );
            // White light: every channel equals E.
            for ch in 0..3 {
                assert!((f64::from(sr.rgb[3 * i + ch]) - e).abs() <= 1e-6 * e);
            }
            assert_eq!(sr.layers[0].visibility[i], 1.0);
        }
    }
}

#[test]
fn pixel_centres_follow_the_documented_convention() {
    let s = scene(&point_scene([0.0, 1.0, 1.0], 1.0, 0.0, ""));
    let w = &s.surfaces[0];
    // 60 × 30 over 6 × 3 m: pitch 0.1 m. Row 0 just below y = 3, column 0 just right of x = −3.
    let p = w.pixel_centre(0, 0);
    assert!((p.x + 2.95).abs() < 1e-12 && (p.y - 2.95).abs() < 1e-12 && (p.z - 5.0).abs() < 1e-12);
    let q = w.pixel_centre(29, 59);
    assert!((q.x - 2.95).abs() < 1e-12 && (q.y - 0.05).abs() < 1e-12);
}

#[test]
fn doubling_the_distance_quarters_the_illuminance() {
    // On the axis, cos θ = 1: E = I / r².
    let mk = |z: f64| {
        scene(&format!(
            "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[source]]\nposition_m = [0.05, 1.55, {z}]\nintensity = 7.0\n",
            wall(5.0, 0.2, 0.2, 1.5, 2, 2)
        ))
    };
    let e = |z: f64| {
        let s = mk(z);
        let r = render(&s);
        f64::from(r.surfaces[0].layers[0].unoccluded[1]) // pixel centre (0.05, 1.55)
    };
    let (e1, e2) = (e(4.0), e(3.0));
    assert!((e1 - 7.0).abs() < 1e-5, "{e1}");
    assert!((e2 / e1 - 0.25).abs() < 1e-6, "{}", e2 / e1);
}

#[test]
fn tilting_by_theta_scales_by_cos_theta() {
    // Same distance 2 m from the pixel (0.05, 1.55, 5), at angle θ off the normal.
    for theta_deg in [0.0f64, 30.0, 60.0, 80.0] {
        let t = theta_deg.to_radians();
        let p = [0.05 + 2.0 * t.sin(), 1.55, 5.0 - 2.0 * t.cos()];
        let s = scene(&format!(
            "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[source]]\nposition_m = [{}, {}, {}]\nintensity = 4.0\n",
            wall(5.0, 0.2, 0.2, 1.5, 2, 2),
            p[0],
            p[1],
            p[2]
        ));
        let e = f64::from(render(&s).surfaces[0].layers[0].unoccluded[1]);
        assert!(
            (e - 4.0 / 4.0 * t.cos()).abs() < 1e-6,
            "θ = {theta_deg}: {e}"
        );
    }
}

#[test]
fn source_behind_or_on_the_wall_gives_nothing_and_no_nan() {
    let s = scene(&point_scene([0.0, 1.5, 6.0], 10.0, 0.0, ""));
    let r = render(&s);
    assert!(r.surfaces[0].rgb.iter().all(|&x| x == 0.0));
    // Exactly on the plane is refused by validation (nothing it could light).
    let f = scaena::scene::parse_toml(&point_scene([0.0, 1.5, 5.0], 10.0, 0.0, "")).unwrap();
    let e = scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles).unwrap_err();
    assert!(e.to_string().contains("plane"), "{e}");
    // Grazing: a hair in front of the plane, far off to the side, ε = 0.
    let s = scene(&point_scene([10.0, 1.5, 4.999_999], 10.0, 0.0, ""));
    assert!(
        render(&s).surfaces[0]
            .rgb
            .iter()
            .all(|x| x.is_finite() && *x >= 0.0)
    );
}

#[test]
fn epsilon_bounds_the_illuminance_near_a_source() {
    let s = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.01\n{}\n[[source]]\nposition_m = [0.05, 1.55, 4.9999]\nintensity = 1.0\n",
        wall(5.0, 0.2, 0.2, 1.5, 2, 2)
    ));
    let e = f64::from(render(&s).surfaces[0].layers[0].unoccluded[1]);
    assert!((e - 1.0 / (1e-8 + 0.01)).abs() / e < 1e-5, "{e}");
}

#[test]
fn superposition_the_scene_equals_the_sum_of_its_single_source_scenes() {
    let all = scaena::presets::load(scaena::presets::find("note-c").unwrap()).unwrap();
    let full = render(&all);
    let mut sum = vec![0.0f64; full.surfaces[0].rgb.len()];
    for k in 0..all.sources.len() {
        let mut one = all.clone();
        for (j, s) in one.sources.iter_mut().enumerate() {
            s.enabled = j == k;
        }
        let r = render(&one);
        for (a, b) in sum.iter_mut().zip(&r.surfaces[0].rgb) {
            *a += f64::from(*b);
        }
    }
    for (a, b) in sum.iter().zip(&full.surfaces[0].rgb) {
        assert!(
            (a - f64::from(*b)).abs() <= 1e-6 * a.abs().max(1e-6),
            "{a} vs {b}"
        );
    }
}

#[test]
fn umbra_of_a_sphere_from_a_point_source_follows_similar_triangles() {
    // Source on the axis of the sphere, 2.5 m in front of it, wall 5 m away:
    // the shadow is a disc of radius D tan α with sin α = r / d.
    let (d, dd, r) = (2.5f64, 5.0f64, 0.4f64);
    let s = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"sphere\"\ncentre_m = [0.0, 1.5, {}]\nradius_m = {r}\n[[source]]\nposition_m = [0.0, 1.5, 0.0]\nintensity = 10.0\n",
        wall(dd, 4.0, 3.0, 1.5, 400, 300),
        d
    ));
    let out = render(&s);
    let sr = &out.surfaces[0];
    let alpha = (r / d).asin();
    let radius = dd * alpha.tan();
    let area_expected = std::f64::consts::PI * radius * radius;
    let px = s.surfaces[0].pixel_area_m2();
    let dark = sr.layers[0]
        .visibility
        .iter()
        .filter(|&&v| v == 0.0)
        .count() as f64
        * px;
    assert!(
        (dark - area_expected).abs() / area_expected < 0.01,
        "{dark} vs {area_expected}"
    );
    // Every pixel's visibility matches the exact cone test.
    let surf = &s.surfaces[0];
    for row in (0..surf.ny).step_by(7) {
        for col in (0..surf.nx).step_by(7) {
            let p = surf.pixel_centre(row, col);
            let inside = (p.x.powi(2) + (p.y - 1.5).powi(2)).sqrt() < radius;
            let v = sr.layers[0].visibility[row * surf.nx + col];
            let near = ((p.x.powi(2) + (p.y - 1.5).powi(2)).sqrt() - radius).abs() < 1e-3;
            if !near {
                assert_eq!(v == 0.0, inside, "pixel {row},{col}");
            }
        }
    }
    let a = scaena::analysis::analyse(&s, &out);
    assert_eq!(a.surfaces[0].sources[0].shadow_regions.len(), 1);
}

#[test]
fn penumbra_width_follows_similar_triangles() {
    // A soft disc (diameter s) behind a tall box edge: the penumbra on the wall
    // is w = s (D − d) / d wide (source on the axis, edge perpendicular to the rays).
    let (s_m, d, dd) = (0.4f64, 2.0f64, 5.0f64);
    let sc = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"box\"\nmin_m = [-10.0, -10.0, {}]\nmax_m = [0.0, 10.0, {}]\n[[source]]\ntype = \"soft\"\ndiameter_m = {s_m}\nsubsources = 1024\nposition_m = [0.0, 1.5, 0.0]\nintensity = 10.0\n",
        wall(dd, 3.0, 0.3, 1.5, 600, 6),
        d - 0.001,
        d
    ));
    let out = render(&sc);
    let sr = &out.surfaces[0];
    let surf = &sc.surfaces[0];
    let row = 3;
    let vis: Vec<f64> = (0..surf.nx)
        .map(|c| f64::from(sr.layers[0].visibility[row * surf.nx + c]))
        .collect();
    let xs: Vec<f64> = (0..surf.nx).map(|c| surf.pixel_centre(row, c).x).collect();
    let first = |pred: &dyn Fn(f64) -> bool| {
        xs.iter()
            .zip(&vis)
            .find(|(_, v)| pred(**v))
            .map(|(x, _)| *x)
            .unwrap()
    };
    let x_start = first(&|v| v > 0.0);
    let x_end = first(&|v| v >= 1.0);
    let measured = x_end - x_start;
    let expected = s_m * (dd - d) / d;
    assert!(
        (measured - expected).abs() < 0.02 + 2.0 * 3.0 / 600.0,
        "measured {measured}, expected {expected}"
    );
    // The analysis' own estimate agrees too.
    let a = scaena::analysis::analyse(&sc, &out);
    let w = a.surfaces[0].sources[0].penumbra_width.clone().unwrap();
    let src = &a.surfaces[0].sources[0];
    eprintln!(
        "pen {} edge {} {:?}",
        src.penumbra_area_m2, src.shadow_edge_length_m, w
    );
    assert!(
        (w.predicted_perpendicular_m - expected).abs() < 0.01,
        "{:?}",
        w
    );
    assert!(
        (w.measured_mean_m - w.predicted_band_m[0]).abs() < 0.03,
        "{:?}",
        w
    );
}

#[test]
fn soft_visibility_converges_to_the_exact_disc_visibility() {
    // Reference: the same disc with 4096 sub-sources. The mean error over the
    // penumbra must fall as N grows.
    let mk = |n: usize| {
        let sc = scene(&format!(
            "schema = 1\n{}\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 2.5]\n[[source]]\ntype = \"soft\"\ndiameter_m = 0.6\nsubsources = {n}\nposition_m = [1.5, 2.0, 0.8]\nintensity = 3.0\n",
            wall(5.0, 6.0, 3.0, 1.5, 60, 30)
        ));
        render(&sc).surfaces[0].layers[0].visibility.clone()
    };
    let reference = mk(4096);
    let pen: Vec<usize> = (0..reference.len())
        .filter(|&i| reference[i] > 0.01 && reference[i] < 0.99)
        .collect();
    assert!(
        pen.len() > 30,
        "the test needs a penumbra ({} pixels)",
        pen.len()
    );
    let err = |v: &[f32]| {
        pen.iter()
            .map(|&i| f64::from((v[i] - reference[i]).abs()))
            .sum::<f64>()
            / pen.len() as f64
    };
    let errors: Vec<f64> = [4, 16, 64, 256, 1024]
        .iter()
        .map(|&n| err(&mk(n)))
        .collect();
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "errors must fall: {errors:?}");
    }
    assert!(errors[4] < 0.01, "{errors:?}");
    assert!(errors[4] < errors[0] / 8.0, "{errors:?}");
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let s = scaena::presets::load(scaena::presets::find("note-b").unwrap()).unwrap();
    let one =
        scaena::illuminance::render_with(&s, scaena::illuminance::Method::Fast, false, &|_| {});
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let many = pool.install(|| render(&s));
    assert_eq!(one, many);
}

#[test]
fn a_point_source_casts_a_hard_shadow_a_soft_source_a_penumbra() {
    let a = scaena::presets::load(scaena::presets::find("note-a").unwrap()).unwrap();
    let r = render(&a);
    assert!(
        r.surfaces[0].layers[0]
            .visibility
            .iter()
            .all(|&v| v == 0.0 || v == 1.0)
    );
    let b = scaena::presets::load(scaena::presets::find("note-b").unwrap()).unwrap();
    let r = render(&b);
    let key = &r.surfaces[0].layers[0];
    assert!(key.visibility.iter().any(|&v| v > 0.0 && v < 1.0));
}

#[test]
fn an_edge_s_similar_triangles_take_the_source_across_the_grazing_plane() {
    // A soft disc high above the row where the edges are measured: the
    // rays to them fall steeply, but the planes that bound a pole's
    // penumbra are vertical (they hold the pole's side), so what counts is
    // the disc's horizontal extent square to the ray: its whole diameter.
    // In plan, with a the distance from the source to the tangent point
    // on the pole's circle and b to the edge on the wall, the band across
    // the ray is D (b − a)/a, and along the wall (z = 5) it is that over
    // |dz| of the ray's unit plan direction (to first order: SCAENA lands
    // the rays from the disc's two ends on the wall exactly, 0.3 % more
    // here). Converged, at 5 mm pixels, the band measured between v = 0.1
    // and 0.9 agrees with that prediction to 1 % (0.3 % here). Taking the
    // disc's diameter in the plane of the ray and the wall's u instead
    // (as before) made them too narrow by the cosine of the ray's slope
    // there (3 % on note-b's key, about 6 % here).
    let (d, r) = (0.4, 0.25);
    let (sx, sy, sz) = (-2.0, 3.5, 0.5);
    let (cx, cz) = (-1.0, 2.5);
    let s = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"cylinder\"\nbase_m = [{cx}, 0.0, {cz}]\nradius_m = {r}\nheight_m = 4.0\n[[source]]\nlabel = \"key\"\ntype = \"soft\"\ndiameter_m = {d}\nposition_m = [{sx}, {sy}, {sz}]\nintensity = 10.0\n",
        wall(5.0, 6.0, 1.0, 0.5, 1200, 20)
    ));
    let rendered = render(&s);
    let a = scaena::analysis::analyse(&s, &rendered);
    let w = a.surfaces[0].sources[0]
        .penumbra_width
        .as_ref()
        .expect("a penumbra");
    assert_eq!(w.edges.len(), 2, "{w:?}");
    for e in &w.edges {
        let [px, py, pz] = e.at_m;
        // The ray to the edge falls by more than 30° here.
        let run = ((px - sx).powi(2) + (pz - sz).powi(2)).sqrt();
        assert!((sy - py) / run > 0.55, "{e:?}");
        let sc2 = (cx - sx).powi(2) + (cz - sz).powi(2);
        let tangent = (sc2 - r * r).sqrt();
        let across = d * (run - tangent) / tangent;
        let along_wall = across / ((pz - sz) / run).abs();
        assert!((e.source_extent_m - d).abs() < 1e-9, "{e:?}");
        assert!(
            (e.predicted_on_surface_m - along_wall).abs() < 0.005 * along_wall,
            "{} edge: predicted {} m, similar triangles in plan {along_wall} m",
            e.side,
            e.predicted_on_surface_m
        );
        let measured = e.measured_band_m.expect("measured on the window");
        // The grazing point is the tangent point.
        let tangent_3d = tangent * e.d_surface_m / run;
        assert!((e.d_occluder_m - tangent_3d).abs() < 1e-6, "{e:?}");
        assert!(
            (measured - e.predicted_band_m).abs() < 0.01 * e.predicted_band_m,
            "{} edge: measured {measured} m, predicted {} m",
            e.side,
            e.predicted_band_m
        );
    }
}

#[test]
fn each_side_edge_of_a_shadow_gets_its_own_similar_triangles() {
    // A soft disc to the side of a tall pole in front of the wall: the
    // edge near the source and the far edge lie on rays of different
    // length and incidence, so their penumbrae differ. Each prediction
    // (similar triangles along its own ray, through the point where the
    // ray grazes the pole) matches the band measured across that edge.
    let s = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"cylinder\"\nbase_m = [-1.0, 0.0, 2.5]\nradius_m = 0.25\nheight_m = 4.0\n[[source]]\nlabel = \"key\"\ntype = \"soft\"\ndiameter_m = 0.3\nsubsources = 1024\nposition_m = [-2.0, 1.5, 0.5]\nintensity = 10.0\n",
        wall(5.0, 6.0, 3.0, 1.5, 600, 30)
    ));
    let r = render(&s);
    let a = scaena::analysis::analyse(&s, &r);
    let src = &a.surfaces[0].sources[0];
    let w = src.penumbra_width.as_ref().expect("a penumbra");
    assert_eq!(w.edges.len(), 2, "{w:?}");
    let (left, right) = (&w.edges[0], &w.edges[1]);
    assert_eq!((left.side, right.side), ("u_min", "u_max"));
    assert!(left.at_m[0] < right.at_m[0]);
    // The far edge's ray is longer and more oblique: a wider penumbra.
    assert!(
        right.predicted_on_surface_m > 1.2 * left.predicted_on_surface_m,
        "{w:?}"
    );
    for e in &w.edges {
        let measured = e.measured_band_m.expect("measured on the window");
        assert!(
            (measured - e.predicted_band_m).abs() < 0.04 * e.predicted_band_m + 0.01,
            "{} edge: measured {measured} m, predicted {} m",
            e.side,
            e.predicted_band_m
        );
    }
    // The one figure for the whole shadow cannot stand for both edges.
    let one = w.predicted_band_m[1];
    assert!(
        w.edges
            .iter()
            .any(|e| (e.predicted_band_m - one).abs() > 0.05 * one),
        "{w:?}"
    );
}
