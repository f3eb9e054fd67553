//! The audience view (scene cameras) and light in fog, against closed
//! forms: ρE/π on a wall (inverse square, cosine law) and against the wall
//! render, pixel ↔ ray geometry, a person's self-shadowing and one person
//! shadowing another against the exact segment test, single scattering
//! σ_s I / (4 d), the thread count, and bad cameras and media refused.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{scene, wall};
use glam::DVec3;
use scaena::occluder::segment_blocked;
use scaena::scene::{NoFiles, parse_toml, resolve_scene};
use scaena::view::trace::{Target, first_hit};
use scaena::view::{fog::henyey_greenstein, render_view};
use std::f64::consts::PI;

fn camera(pos: [f64; 3], look: [f64; 3], fov: f64, nx: usize, ny: usize) -> String {
    format!(
        "[[camera]]\nlabel = \"stalls\"\nposition_m = [{}, {}, {}]\nlook_at_m = [{}, {}, {}]\nfov_deg = {fov}\nresolution = [{nx}, {ny}]\n",
        pos[0], pos[1], pos[2], look[0], look[1], look[2]
    )
}

fn px(img: &scaena::view::ViewImage, row: usize, col: usize) -> [f64; 3] {
    let i = 3 * (row * img.nx + col);
    [0, 1, 2].map(|k| f64::from(img.rgb[i + k]))
}

#[test]
fn a_camera_facing_a_lit_wall_sees_rho_e_over_pi() {
    let text = format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}reflectance = 0.8\n[[source]]\nposition_m = [1.0, 2.0, 1.0]\nintensity = 10.0\n{}",
        wall(5.0, 6.0, 3.0, 1.5, 10, 5),
        camera([0.0, 1.5, -1.0], [0.0, 1.5, 5.0], 40.0, 64, 36)
    );
    let s = scene(&text);
    let img = render_view(&s, 0, &|_| {});
    let cam = &s.cameras[0];
    let src = DVec3::new(1.0, 2.0, 1.0);
    let mut seen = 0;
    for r in 0..cam.ny {
        for c in 0..cam.nx {
            let d = cam.ray(r, c);
            let t = (5.0 - cam.position_m.z) / d.z;
            let p = cam.position_m + t * d;
            let got = px(&img, r, c)[0];
            if p.x.abs() <= 3.0 && (p.y - 1.5).abs() <= 1.5 {
                // Inverse square and cosine law, by hand.
                let to = src - p;
                let r2 = to.length_squared();
                let cos = -to.z / r2.sqrt();
                let e = 10.0 * cos / r2;
                let want = 0.8 * e / PI;
                assert!(
                    (got - want).abs() <= 1e-5 * want,
                    "pixel ({r}, {c}): {got} vs ρE/π = {want}"
                );
                seen += 1;
            } else {
                assert_eq!(got, 0.0, "pixel ({r}, {c}) sees nothing");
            }
        }
    }
    assert!(seen > cam.nx * cam.ny / 2, "{seen}");
}

/// A camera on the wall's axis whose image is exactly the wall: its
/// pixel (r, c) looks at the centre of the wall's pixel (r, nx − 1 − c)
/// (the audience sees stage right on its left) — with the note's
/// sub-sources, a converged soft disc and a converged panel.
#[test]
fn the_audience_view_of_a_wall_is_the_wall_render_times_rho_over_pi() {
    for soft in [
        "type = \"soft\"\ndiameter_m = 0.4",
        "type = \"soft\"\ndiameter_m = 0.4\nsampling = \"converged\"",
        "type = \"panel\"\npanel_size_m = [0.6, 0.4]\naim_at_m = [0.0, 1.0, 2.5]\nsampling = \"converged\"",
    ] {
        audience_sees_the_wall_render(soft);
    }
}

fn audience_sees_the_wall_render(soft: &str) {
    let fov = 2.0 * (1.5f64 / 6.0).atan().to_degrees();
    let text = format!(
        "schema = 1\n{}reflectance = 0.7\n[[occluder]]\nkind = \"person\"\nposition_m = [-0.6, 0.0, 2.5]\n[[source]]\nposition_m = [-2.0, 3.0, 1.0]\nintensity = 10.0\n[[source]]\n{soft}\nposition_m = [1.5, 2.0, 0.8]\nintensity = 3.0\ncolour = \"red\"\n{}",
        wall(5.0, 6.0, 3.0, 1.5, 100, 50),
        camera([0.0, 1.5, -1.0], [0.0, 1.5, 5.0], fov, 100, 50)
    );
    let s = scene(&text);
    let wall_render = scaena::illuminance::render(&s, scaena::illuminance::Method::Naive, &|_| {});
    let e = &wall_render.surfaces[0].rgb;
    let img = render_view(&s, 0, &|_| {});
    let cam = &s.cameras[0];
    let (mut on_wall, mut person, mut shadowed) = (0, 0, 0);
    for r in 0..50 {
        for c in 0..100 {
            let hit = first_hit(&s, cam.position_m, cam.ray(r, c)).unwrap();
            let got = px(&img, r, c);
            match hit.target {
                Target::Surface { .. } => {
                    let j = 3 * (r * 100 + (99 - c));
                    let p = s.surfaces[0].pixel_centre(r, 99 - c);
                    assert!(
                        (hit.point - p).length() < 1e-9,
                        "{r} {c}: {:?} vs {p:?}",
                        hit.point
                    );
                    for k in 0..3 {
                        let want = 0.7 / PI * f64::from(e[j + k]);
                        assert!(
                            (got[k] - want).abs() <= 1e-5 * want.max(1e-6),
                            "{soft}: pixel ({r}, {c}) channel {k}: {} vs {want}",
                            got[k]
                        );
                    }
                    on_wall += 1;
                    if e[j + 1] < 0.2 * e.iter().skip(1).step_by(3).copied().fold(0.0, f32::max) {
                        shadowed += 1;
                    }
                }
                Target::Occluder { .. } => person += 1,
            }
        }
    }
    assert!(
        on_wall > 4000 && person > 100 && shadowed > 50,
        "{on_wall} {person} {shadowed}"
    );
}

/// A rear-projection screen seen from behind is the front image mirrored
/// and scaled by τ / ρ, and τ E / π of the wall render.
#[test]
fn a_screen_seen_from_behind_is_the_front_image_mirrored_and_scaled() {
    let fov = 2.0 * (1.5f64 / 6.0).atan().to_degrees();
    let text = format!(
        "schema = 1\n{}reflectance = 0.3\ntransmittance = 0.6\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 4.0]\n[[source]]\nposition_m = [-2.0, 3.0, 1.0]\nintensity = 10.0\n{}{}",
        wall(5.0, 6.0, 3.0, 1.5, 100, 50),
        camera([0.0, 1.5, -1.0], [0.0, 1.5, 5.0], fov, 100, 50),
        camera([0.0, 1.5, 11.0], [0.0, 1.5, 5.0], fov, 100, 50).replace("stalls", "behind")
    );
    let s = scene(&text);
    let front = render_view(&s, 0, &|_| {});
    let back = render_view(&s, 1, &|_| {});
    let wall_render = scaena::illuminance::render(&s, scaena::illuminance::Method::Naive, &|_| {});
    let behind = scaena::view::behind_image(&s, &wall_render.surfaces[0]).unwrap();
    let cam = &s.cameras[0];
    let (mut compared, mut dark) = (0, 0);
    for r in 0..50 {
        for c in 0..100 {
            let b = px(&back, r, c)[0];
            let want = f64::from(behind.rgb[3 * (r * 100 + c)]) / PI;
            assert!(
                (b - want).abs() <= 1e-5 * want.max(1e-9),
                "({r}, {c}): {b} vs τE/π {want}"
            );
            let hit = first_hit(&s, cam.position_m, cam.ray(r, 99 - c)).unwrap();
            if matches!(hit.target, Target::Surface { .. }) {
                let f = px(&front, r, 99 - c)[0];
                assert!(
                    (b - 0.6 / 0.3 * f).abs() <= 1e-5 * b.max(1e-9),
                    "({r}, {c}): {b} vs {f}"
                );
                compared += 1;
                if b == 0.0 {
                    dark += 1;
                }
            }
        }
    }
    // The person's shadow shows through the screen.
    assert!(compared > 4000 && dark > 50, "{compared} {dark}");
    let e = parse_toml(&text.replace("reflectance = 0.3\n", ""))
        .and_then(|f| resolve_scene(&f, &NoFiles))
        .unwrap_err();
    assert!(
        e.to_string().contains("surface[0].transmittance") && e.to_string().contains("at most 1"),
        "{e}"
    );
}

#[test]
fn pixels_and_rays_agree_and_a_point_projects_where_it_is_seen() {
    let s = scene(&format!(
        "schema = 1\n[[source]]\nposition_m = [0.0, 3.0, 1.0]\nintensity = 5.0\n{}",
        camera([0.5, 1.2, -6.0], [0.0, 1.5, 5.0], 35.0, 640, 360)
    ));
    let cam = &s.cameras[0];
    // The look-at point is at the image's centre.
    let (r, c) = cam.project(cam.look_at_m).unwrap();
    assert!(
        (r - 179.5).abs() < 1e-9 && (c - 319.5).abs() < 1e-9,
        "{r} {c}"
    );
    // Every pixel's ray projects back onto its own pixel centre.
    for (row, col) in [(0, 0), (0, 639), (359, 0), (359, 639), (100, 413)] {
        let p = cam.position_m + 7.3 * cam.ray(row, col);
        let (r, c) = cam.project(p).unwrap();
        assert!((r - row as f64).abs() < 1e-9 && (c - col as f64).abs() < 1e-9);
    }
    // A point at the top edge of the field of view, straight ahead:
    // tan(fov/2) above the axis at unit distance lands on row −½.
    let up = cam.position_m + cam.forward + (17.5f64.to_radians().tan()) * cam.up;
    let (r, c) = cam.project(up).unwrap();
    assert!(
        (r + 0.5).abs() < 1e-9 && (c - 319.5).abs() < 1e-9,
        "{r} {c}"
    );
    // Stage right (+x) is on the left of an audience camera's image.
    let (_, c_right) = cam.project(DVec3::new(2.0, 1.5, 3.0)).unwrap();
    let (_, c_left) = cam.project(DVec3::new(-2.0, 1.5, 3.0)).unwrap();
    assert!(c_right < 319.5 && c_left > 319.5, "{c_right} {c_left}");
    assert!(cam.project(DVec3::new(0.5, 1.2, -7.0)).is_none());
}

#[test]
fn a_lit_sphere_appears_at_its_projected_pixel() {
    let s = scene(&format!(
        "schema = 1\n[[occluder]]\nkind = \"sphere\"\ncentre_m = [1.0, 1.5, 2.0]\nradius_m = 0.2\nreflectance = 0.9\n[[source]]\nposition_m = [0.0, 1.5, -2.0]\nintensity = 10.0\n{}",
        camera([0.0, 1.5, -4.0], [0.0, 1.5, 5.0], 40.0, 160, 90)
    ));
    let cam = &s.cameras[0];
    let img = render_view(&s, 0, &|_| {});
    let (r, c) = cam.project(DVec3::new(1.0, 1.5, 2.0)).unwrap();
    let (r, c) = (r.round() as usize, c.round() as usize);
    assert!(c < 80, "+x on the left: {c}");
    assert!(px(&img, r, c)[0] > 0.0);
    // The sphere's near point, facing the source almost head-on.
    let p = first_hit(&s, cam.position_m, cam.ray(r, c)).unwrap();
    let to = DVec3::new(0.0, 1.5, -2.0) - p.point;
    let want = 0.9 / PI * 10.0 * to.normalize().dot(p.normal) / (to.length_squared() + 1e-4);
    assert!((px(&img, r, c)[0] - want).abs() < 1e-5 * want);
    // Far from it: the wall behind, lit by the same source.
    assert!(px(&img, 30, 110)[0] > 0.0);
}

/// A person lit from stage left: the body's far side is dark where the
/// cosine law or the exact segment test says so, and a second person in
/// the first one's shadow is dark where the segment to the source passes
/// through the first.
#[test]
fn people_shade_themselves_and_each_other_as_the_exact_segment_test_says() {
    let s = scene(&format!(
        "schema = 1\n[[occluder]]\nkind = \"person\"\nlabel = \"a\"\nposition_m = [-1.0, 0.0, 2.0]\n[[occluder]]\nkind = \"person\"\nlabel = \"b\"\nposition_m = [0.2, 0.0, 2.3]\n[[source]]\nposition_m = [-4.0, 1.6, 2.0]\nintensity = 10.0\n{}",
        camera([0.0, 1.3, -3.0], [-0.3, 1.0, 2.0], 40.0, 200, 120)
    ));
    let cam = &s.cameras[0];
    let img = render_view(&s, 0, &|_| {});
    let src = DVec3::new(-4.0, 1.6, 2.0);
    let (mut lit, mut self_dark, mut cast_dark) = (0, 0, 0);
    for r in 0..cam.ny {
        for c in 0..cam.nx {
            let Some(h) = first_hit(&s, cam.position_m, cam.ray(r, c)) else {
                continue;
            };
            let Target::Occluder { index } = h.target else {
                continue;
            };
            let p = h.point + 1e-9 * h.normal;
            let faces = (src - p).dot(h.normal) > 0.0;
            let blocked = segment_blocked(&s.occluders, p, src);
            let got = px(&img, r, c)[0];
            if faces && !blocked {
                assert!(got > 0.0, "({r}, {c}) on {index} should be lit");
                lit += 1;
            } else {
                assert_eq!(got, 0.0, "({r}, {c}) on {index} should be dark");
                if !faces {
                    self_dark += 1;
                } else if index == 1 {
                    cast_dark += 1;
                }
            }
        }
    }
    assert!(
        lit > 200 && self_dark > 200 && cast_dark > 50,
        "{lit} {self_dark} {cast_dark}"
    );
}

#[test]
fn the_view_does_not_depend_on_the_thread_count() {
    let text = format!(
        "schema = 1\n[settings]\nmedium = {{ scattering_per_m = 0.05, anisotropy = 0.3, samples = 16 }}\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 2.5]\n[[source]]\ntype = \"spot\"\nposition_m = [-2.0, 4.0, 1.0]\naim_at_m = [0.0, 1.0, 2.5]\nbeam_angle_deg = 20\nfield_angle_deg = 30\nintensity = 50.0\n[[source]]\ntype = \"soft\"\ndiameter_m = 0.3\nposition_m = [1.5, 2.0, 0.8]\nintensity = 3.0\n{}",
        camera([0.0, 1.4, -4.0], [0.0, 1.4, 5.0], 45.0, 96, 54)
    );
    let s = scene(&text);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| render_view(&s, 0, &|_| {}));
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| render_view(&s, 0, &|_| {}));
    assert_eq!(one, three);
}

/// One pixel looking along +x at height 2 through z = 0; the source 1 m
/// above the ray at x = 0; nothing in the way (the default wall at z = 5 is
/// parallel to the ray).
fn fog_scene(sigma_s: f64, camera_x: f64, extra: &str) -> scaena::scene::Scene {
    scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\nmedium = {{ scattering_per_m = {sigma_s}, absorption_per_m = 0.0, anisotropy = 0.0, samples = 8 }}\n{extra}[[source]]\nposition_m = [0.0, 3.0, 0.0]\nintensity = 10.0\n{}",
        camera([camera_x, 2.0, 0.0], [camera_x + 1.0, 2.0, 0.0], 1.0, 1, 1)
    ))
}

#[test]
fn fog_in_scattering_is_sigma_s_i_over_4d_for_a_ray_past_an_isotropic_source() {
    // σ_s I / (4 d) with d = 1, the ray running 5 km before the source:
    // the finite start leaves out atan(1 / 5000) / π of it.
    let s = fog_scene(1.0e-8, -5000.0, "");
    let img = render_view(&s, 0, &|_| {});
    let want = 1.0e-8 * 10.0 / 4.0;
    let got = px(&img, 0, 0)[0];
    assert!(
        (got - want).abs() < 1e-3 * want,
        "{got} vs σ_s I/(4d) = {want}"
    );
    // The exact value for a ray starting 2 m before the closest point:
    // σ_s I / (4π d) (π/2 + atan(2 / d)), with extinction negligible.
    let s = fog_scene(1.0e-7, -2.0, "");
    let want = 1.0e-7 * 10.0 / (4.0 * PI) * (PI / 2.0 + 2.0f64.atan());
    let got = px(&scaena::view::render_view(&s, 0, &|_| {}), 0, 0)[0];
    assert!((got - want).abs() < 1e-5 * want, "{got} vs {want}");
}

#[test]
fn an_occluder_cuts_its_shadow_out_of_the_beam() {
    let clear = px(&render_view(&fog_scene(0.01, -20.0, ""), 0, &|_| {}), 0, 0)[0];
    // A sphere just under the source hides the ray's nearest part.
    let shadowed = px(
        &render_view(
            &fog_scene(
                0.01,
                -20.0,
                "[[occluder]]\nkind = \"sphere\"\ncentre_m = [0.0, 2.6, 0.0]\nradius_m = 0.2\n",
            ),
            0,
            &|_| {},
        ),
        0,
        0,
    )[0];
    // Seen from the source, the sphere hides the directions within
    // asin(0.2 / 0.4) = 30° of straight down: a third of the ray's 180°
    // (the nodes are uniform in that angle), 2 of the 8 nodes.
    let gone = 1.0 - shadowed / clear;
    assert!((0.2..0.4).contains(&gone), "{clear} {shadowed} {gone}");
}

#[test]
fn the_henyey_greenstein_phase_integrates_to_one() {
    for g in [-0.9, 0.0, 0.3, 0.9] {
        let n = 200_000;
        let sum: f64 = (0..n)
            .map(|i| {
                let mu = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
                henyey_greenstein(g, mu) * 2.0 * PI * 2.0 / n as f64
            })
            .sum();
        assert!((sum - 1.0).abs() < 1e-3, "g = {g}: {sum}");
    }
}

fn refused(extra: &str, field: &str, words: &str) {
    let text = format!(
        "schema = 1\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 2.5]\n[[source]]\nposition_m = [0.0, 3.0, 1.0]\nintensity = 5.0\n{extra}"
    );
    let e = parse_toml(&text)
        .and_then(|f| resolve_scene(&f, &NoFiles))
        .expect_err(extra);
    let msg = e.to_string();
    assert!(msg.contains(field), "{extra}: {msg}");
    assert!(msg.contains(words), "{extra}: {msg}");
}

#[test]
fn bad_cameras_and_media_are_refused_with_messages() {
    let cam = |pos: &str, look: &str, fov: &str, res: &str| {
        format!(
            "[[camera]]\nposition_m = {pos}\nlook_at_m = {look}\nfov_deg = {fov}\nresolution = {res}\n"
        )
    };
    let ok = ("[0, 1.5, -4]", "[0, 1.5, 5]", "40", "[64, 36]");
    refused(
        &cam(ok.0, ok.1, "0", ok.3),
        "camera[0].fov_deg",
        "more than 0",
    );
    refused(
        &cam(ok.0, ok.1, "180", ok.3),
        "camera[0].fov_deg",
        "at most 170",
    );
    refused(
        &cam(ok.0, ok.0, ok.2, ok.3),
        "camera[0].look_at_m",
        "looks nowhere",
    );
    refused(
        &cam(ok.0, "[0, -3, -4]", ok.2, ok.3),
        "camera[0].look_at_m",
        "straight up or down",
    );
    refused(
        &cam(ok.0, ok.1, ok.2, "[0, 36]"),
        "camera[0].resolution[0]",
        "between 1 and 4096",
    );
    refused(
        &cam(ok.0, ok.1, ok.2, "[64, 5000]"),
        "camera[0].resolution[1]",
        "between 1 and 4096",
    );
    refused(
        &cam(ok.0, ok.1, ok.2, "[64]"),
        "camera[0].resolution",
        "needs 2",
    );
    refused(
        &cam("[0, 1, 2.5]", ok.1, ok.2, ok.3),
        "camera[0].position_m",
        "inside occluder",
    );
    refused(
        &cam("[0, 1, 2e5]", ok.1, ok.2, ok.3),
        "camera[0].position_m[2]",
        "outside the stage",
    );
    refused(
        &format!("{}zoom = 2\n", cam(ok.0, ok.1, ok.2, ok.3)),
        "zoom",
        "unknown field",
    );
    refused(
        &format!(
            "{}label = \"wall\"\n[[surface]]\nlabel = \"view_wall\"\ncentre_m = [0, 1.5, 5]\nnormal = [0, 0, -1]\nsize_m = [6, 3]\nresolution = [10, 5]\n",
            cam(ok.0, ok.1, ok.2, ok.3)
        ),
        "camera[0].label",
        "surface \"view_wall\"",
    );
    refused(
        &format!(
            "{}label = \"row 8\"\n{}label = \"Row_8\"\n",
            cam(ok.0, ok.1, ok.2, ok.3),
            cam(ok.0, ok.1, ok.2, ok.3)
        ),
        "camera[1].label",
        "same file name",
    );
    let medium = |m: &str| format!("[settings]\nmedium = {{ {m} }}\n");
    // [settings] must come before the arrays of tables: put it first.
    let refused_settings = |m: &str, field: &str, words: &str| {
        let text = format!(
            "schema = 1\n{}[[source]]\nposition_m = [0.0, 3.0, 1.0]\nintensity = 5.0\n",
            medium(m)
        );
        let e = parse_toml(&text)
            .and_then(|f| resolve_scene(&f, &NoFiles))
            .expect_err(m);
        let msg = e.to_string();
        assert!(msg.contains(field) && msg.contains(words), "{m}: {msg}");
    };
    refused_settings(
        "scattering_per_m = -0.1",
        "settings.medium.scattering_per_m",
        "between 0 and 10",
    );
    refused_settings(
        "scattering_per_m = 0.1, anisotropy = 1.0",
        "settings.medium.anisotropy",
        "-0.99",
    );
    refused_settings(
        "scattering_per_m = 0.1, absorption_per_m = inf",
        "settings.medium.absorption_per_m",
        "finite",
    );
    refused_settings(
        "scattering_per_m = 0.1, samples = 0",
        "settings.medium.samples",
        "between 1 and",
    );
    refused_settings(
        "absorption_per_m = 0.1",
        "scattering_per_m",
        "needs the field",
    );
    refused_settings(
        "scattering_per_m = 0.1, density = 2",
        "density",
        "unknown field",
    );
    refused(
        "[[occluder]]\nkind = \"box\"\nmin_m = [1, 0, 1]\nmax_m = [2, 1, 2]\nreflectance = 1.5\n",
        "occluder[1].reflectance",
        "between 0 and 1",
    );
}

/// The shipped scenes of the audience view resolve without warnings and
/// every camera sees light (at a small size, to stay quick).
#[test]
fn the_shipped_audience_scenes_resolve_and_their_cameras_see_light() {
    for (name, text) in [
        (
            "audience_view",
            include_str!("../../../../scenes/audience_view.toml"),
        ),
        (
            "fog_beams",
            include_str!("../../../../scenes/fog_beams.toml"),
        ),
        (
            "rear_screen",
            include_str!("../../../../scenes/rear_screen.toml"),
        ),
    ] {
        let mut f = parse_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!f.cameras.is_empty(), "{name}");
        for c in &mut f.cameras {
            c.resolution = [64, 36];
        }
        let s = resolve_scene(&f, &NoFiles).unwrap_or_else(|e| panic!("{name}: {e}"));
        let w = scaena::scene::warnings(&s);
        assert!(w.is_empty(), "{name}: {w:?}");
        for i in 0..s.cameras.len() {
            let img = render_view(&s, i, &|_| {});
            let lit = img.rgb.iter().filter(|&&x| x > 0.0).count();
            assert!(lit > img.rgb.len() / 10, "{name} camera {i}: {lit}");
        }
    }
}
