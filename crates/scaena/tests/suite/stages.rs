//! Real-stage features against closed forms: spot flux, IES profiles,
//! floor shadows by similar triangles, superposition across surfaces.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;
use common::{render, scene};
use glam::DVec3;

fn floor(size: f64, n: usize) -> String {
    format!(
        "[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [{size}, {size}]\nresolution = [{n}, {n}]\n"
    )
}

#[test]
fn a_spot_delivers_its_lumens_to_the_floor_below() {
    // All of a narrow downward beam lands on the floor: ∫ E dA = Φ.
    for (beam, field) in [(10.0, 20.0), (20.0, 30.0)] {
        let s = scene(&format!(
            "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n{}\n[[source]]\ntype = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 0.0]\nflux_lm = 1000.0\nbeam_angle_deg = {beam}\nfield_angle_deg = {field}\n",
            floor(6.0, 600)
        ));
        let r = render(&s);
        let a = s.surfaces[0].pixel_area_m2();
        let flux: f64 = r.surfaces[0]
            .illuminance()
            .iter()
            .map(|&e| f64::from(e) * a)
            .sum();
        assert!(
            (flux - 1000.0).abs() < 5.0,
            "beam {beam}/{field}: {flux} lm"
        );
    }
}

#[test]
fn the_beam_falls_to_half_and_a_tenth_at_the_gdtf_angles() {
    let s = scene(&format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n{}\n[[source]]\ntype = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 0.0]\nintensity = 900.0\nbeam_angle_deg = 20.0\nfield_angle_deg = 40.0\n",
        floor(4.0, 4)
    ));
    let src = &s.sources[0];
    let n = DVec3::Y;
    let at = |deg: f64| {
        let d = 3.0 * deg.to_radians().tan();
        let p = DVec3::new(d, 0.0, 0.0);
        // E = I(θ) cos θ / r²  →  I(θ) = E r² / cos θ
        let e = scaena::illuminance::point_illuminance(&s, src, p, n);
        let r2 = 9.0 + d * d;
        e * r2 / (3.0 / r2.sqrt())
    };
    assert!((at(0.0) - 900.0).abs() < 1e-6);
    assert!((at(10.0) - 450.0).abs() < 1e-6, "{}", at(10.0));
    assert!((at(20.0) - 90.0).abs() < 1e-6, "{}", at(20.0));
}

#[test]
fn an_ies_source_gives_its_candela_at_nadir() {
    let ies = include_str!("../../../../scenes/ies/narrow_spot.ies");
    let profile = scaena::photometry::ies::parse_ies(ies).unwrap();
    let peak = profile.peak_cd();
    let text = format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n{}\n[[source]]\nposition_m = [0.05, 4.0, 0.05]\naim_at_m = [0.05, 0.0, 0.05]\nies_data = '''\n{ies}'''\n",
        floor(0.2, 2)
    );
    let s = scene(&text);
    let r = render(&s);
    let e = f64::from(r.surfaces[0].illuminance()[1]); // the pixel right under the source
    assert!(
        (e - peak / 16.0).abs() < 1e-3 * peak / 16.0,
        "{e} vs {}",
        peak / 16.0
    );
    // A malformed profile is refused with the line it stops at.
    let bad = text.replace("TILT=NONE", "TILT=INCLUDE");
    let f = scaena::scene::parse_toml(&bad).unwrap();
    let err = scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles).unwrap_err();
    assert!(
        err.to_string().contains("source[0].ies") && err.to_string().contains("line"),
        "{err}"
    );
}

#[test]
fn a_floor_shadow_follows_similar_triangles() {
    // A point source at height H above x = 0 and a sphere of radius r at
    // height h, horizontal distance d: the shadow's far edge on the floor
    // lies where the tangent ray lands. For a vertical pole (thin cylinder)
    // of height h at distance d: tip at d · H / (H − h).
    let (hh, h, d) = (4.0f64, 1.8f64, 1.0f64);
    let s = scene(&format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"cylinder\"\nbase_m = [{d}, 0.0, 0.0]\nradius_m = 0.02\nheight_m = {h}\n[[source]]\nposition_m = [0.0, {hh}, 0.0]\nintensity = 10.0\n",
        floor(6.0, 1200)
    ));
    let r = render(&s);
    let surf = &s.surfaces[0];
    let vis = &r.surfaces[0].layers[0].visibility;
    // Along the row through z = 0 (rows run along v = +z... row of z ≈ 0).
    let row = surf.ny / 2;
    let tip = (0..surf.nx)
        .filter(|&c| vis[row * surf.nx + c] == 0.0)
        .map(|c| surf.pixel_centre(row, c).x)
        .fold(f64::NEG_INFINITY, f64::max);
    let expected = (d + 0.02) * hh / (hh - h); // from the far edge of the pole top
    assert!(
        (tip - expected).abs() < 0.01,
        "tip at {tip}, similar triangles {expected}"
    );
}

#[test]
fn superposition_holds_on_every_surface() {
    let all = scaena::presets::load(scaena::presets::find("cross-light").unwrap()).unwrap();
    let mut small = all.clone();
    for s in &mut small.surfaces {
        s.nx /= 4;
        s.ny /= 4;
    }
    let full = render(&small);
    for (si, surf) in full.surfaces.iter().enumerate() {
        let mut sum = vec![0.0f64; surf.rgb.len()];
        for k in 0..small.sources.len() {
            let mut one = small.clone();
            for (j, s) in one.sources.iter_mut().enumerate() {
                s.enabled = j == k;
            }
            for (a, b) in sum.iter_mut().zip(&render(&one).surfaces[si].rgb) {
                *a += f64::from(*b);
            }
        }
        for (a, b) in sum.iter().zip(&surf.rgb) {
            assert!(
                (a - f64::from(*b)).abs() <= 1e-5 * a.abs().max(1e-3),
                "surface {si}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn colour_temperature_and_gels_reach_the_light() {
    let s = scene(
        "schema = 1\n[[source]]\nposition_m = [0.0, 1.5, 1.0]\nintensity = 1.0\ncolour = { cct_k = 2856 }\n[[source]]\nposition_m = [1.0, 1.5, 1.0]\nintensity = 1.0\ncolour = { cct_k = 3200 }\ngel = \"Full CTB\"\n",
    );
    let a = s.sources[0].colour;
    assert!(a[0] > a[1] && a[1] > a[2], "illuminant A is reddish: {a:?}");
    let xy = scaena::colour::planck::xyz_to_xy(scaena::colour::planck::linear_srgb_to_xyz(
        s.sources[1].colour,
    ));
    let d = scaena::colour::planck::cct_to_xy(5600.0);
    assert!(
        (xy[0] - d[0]).abs() < 0.005 && (xy[1] - d[1]).abs() < 0.005,
        "{xy:?} vs {d:?}"
    );
}

#[test]
fn photometric_luminance_is_rho_e_over_pi() {
    let s = scene(&format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\n{}\n[[source]]\nposition_m = [0.0, 2.0, 0.0]\nintensity = 400.0\n",
        floor(0.2, 2).replace(
            "resolution = [2, 2]",
            "resolution = [2, 2]\nreflectance = 0.5"
        )
    ));
    let r = render(&s);
    let a = scaena::analysis::analyse(&s, &r);
    let sa = &a.surfaces[0];
    assert_eq!(sa.illuminance_unit, "lx");
    assert_eq!(sa.luminance_unit, "cd/m²");
    assert!((sa.luminance.avg - 0.5 * sa.illuminance.avg / std::f64::consts::PI).abs() < 1e-9);
    assert!(
        (sa.illuminance.max - 400.0 / 4.0 * (2.0 / (4.0f64 + 0.005).sqrt()) * 4.0 / (4.005 + 1e-4))
            .abs()
            < 0.5
    );
}

#[test]
fn intensities_from_flux_or_an_ies_profile_are_capped_like_intensity() {
    let refused = |text: &str| {
        let f = scaena::scene::parse_toml(text).unwrap();
        scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles)
            .unwrap_err()
            .to_string()
    };
    // 1000 lm in a beam of 1e-100° was a peak of 1e207 cd: +inf in the
    // f32 layers and the .npy, null in the results.
    let spot = |beam: &str, field: &str| {
        format!(
            "schema = 1\n[settings]\nunits = \"photometric\"\n{}\n[[source]]\ntype = \"spot\"\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [0.0, 0.0, 0.0]\nflux_lm = 1000.0\nbeam_angle_deg = {beam}\nfield_angle_deg = {field}\n",
            floor(4.0, 8)
        )
    };
    let e = refused(&spot("1e-100", "2e-100"));
    assert!(
        e.contains("source[0].flux_lm") && e.contains("limit of 1e9"),
        "{e}"
    );
    // An IES profile at its file limit (1e20 cd) times a multiplier.
    let ies = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 45 90\n0\n1e20 5 0\n";
    let with = |extra: &str| {
        format!(
            "schema = 1\n[settings]\nunits = \"photometric\"\n{}\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\n{extra}ies_data = '''\n{ies}'''\n",
            floor(4.0, 8)
        )
    };
    let e = refused(&with("ies_multiplier = 1e6\n"));
    assert!(
        e.contains("source[0].ies_multiplier") && e.contains("1e9"),
        "{e}"
    );
    let e = refused(&with(""));
    assert!(
        e.contains("source[0].ies:") || e.contains("source[0].ies "),
        "{e}"
    );
    // At the limit everything rendered is finite.
    let ok = scene(&with("").replace("1e20 5 0", "1e9 5 0"));
    let r = render(&ok);
    assert!(r.surfaces[0].illuminance().iter().all(|e| e.is_finite()));
    let bright = scene(&spot("0.5", "1.0").replace("1000.0", "1.0"));
    assert!(bright.sources[0].intensity.is_finite() && bright.sources[0].intensity <= 1e9);
}

#[test]
fn task_areas_have_their_own_uniformity() {
    // A point source 3 m above a 4 m floor with a pole casting a shadow
    // near one corner: U0 over the floor is 0; a 1 m task area under the
    // lamp sees only I H / (H² + ρ²)^(3/2).
    let text = format!(
        "schema = 1\n[settings]\nepsilon_m2 = 0.0\n{}\n[[occluder]]\nkind = \"cylinder\"\nbase_m = [1.5, 0.0, 1.5]\nradius_m = 0.1\nheight_m = 2.0\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\nintensity = 9.0\n[[task_area]]\nlabel = \"centre\"\nsurface = \"floor\"\ncentre_uv_m = [0.0, 0.0]\nsize_m = [1.0, 1.0]\n[[task_area]]\nsurface = \"floor\"\ncentre_m = [0.0, 0.0, 0.0]\nsize_m = [1.0, 1.0]\nsurrounding_m = 0.0\n",
        floor(4.0, 80)
    );
    let s = scene(&text);
    let r = render(&s);
    let a = scaena::analysis::analyse(&s, &r);
    let sa = &a.surfaces[0];
    assert_eq!(sa.illuminance.min, 0.0, "the pole's shadow is on the floor");
    assert_eq!(sa.task_areas.len(), 2);
    let t = &sa.task_areas[0];
    assert_eq!(t.label, "centre");
    // 1 m at a 0.05 m pitch: 20 × 20 pixel centres, the farthest at
    // ρ² = 2 · 0.475².
    assert_eq!(t.pixels, 400);
    let e = |rho2: f64| 9.0 * 3.0 / (9.0 + rho2).powf(1.5);
    let (emin, emax) = (e(2.0 * 0.475 * 0.475), e(2.0 * 0.025 * 0.025));
    assert!((t.illuminance.min - emin).abs() < 1e-5 * emin, "{t:?}");
    assert!((t.illuminance.max - emax).abs() < 1e-5 * emax, "{t:?}");
    let u0 = t.illuminance.uniformity_u0.unwrap();
    assert!(
        u0 > 0.85 && (u0 - emin / t.illuminance.avg).abs() < 1e-6,
        "{t:?}"
    );
    // The surrounding band (0.5 m by default) holds the ring around it.
    let band = t.surrounding.as_ref().expect("a band");
    assert_eq!(band.pixels, 40 * 40 - 400);
    let band_min = e(2.0 * 0.975 * 0.975);
    assert!(
        (band.illuminance.min - band_min).abs() < 1e-5 * band_min,
        "{band:?}"
    );
    assert!(band.illuminance.max < t.illuminance.max);
    // Given as a world point it is the same area; without its band.
    let w = &sa.task_areas[1];
    assert_eq!(w.label, "task area 2");
    assert_eq!(w.illuminance, t.illuminance);
    assert!(w.surrounding.is_none());
    // Bad task areas name the field.
    let bad = |from: &str, to: &str, field: &str| {
        let f = scaena::scene::parse_toml(&text.replacen(from, to, 1)).unwrap();
        let e = scaena::scene::resolve_scene(&f, &scaena::scene::NoFiles)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{e}");
    };
    bad(
        "surface = \"floor\"",
        "surface = \"ceiling\"",
        "task_area[0].surface",
    );
    bad(
        "centre_m = [0.0, 0.0, 0.0]",
        "centre_m = [0.0, 0.5, 0.0]",
        "task_area[1].centre_m",
    );
    bad(
        "centre_uv_m = [0.0, 0.0]",
        "centre_uv_m = [9.0, 0.0]",
        "task_area[0].size_m",
    );
    bad(
        "size_m = [1.0, 1.0]",
        "size_m = [-1.0, 1.0]",
        "task_area[0].size_m",
    );
}

#[test]
fn the_followspot_preset_reports_the_dancers_area() {
    let p = scaena::presets::find("followspot").unwrap();
    let s = scaena::presets::load(p).unwrap();
    let r = render(&s);
    let a = scaena::analysis::analyse(&s, &r);
    let floor = a.surfaces.iter().find(|x| x.surface == "floor").unwrap();
    let t = &floor.task_areas[0];
    assert_eq!(t.label, "dancer's area");
    assert!(t.pixels > 0 && t.illuminance.avg > 0.0);
    let u0 = t.illuminance.uniformity_u0.unwrap();
    let whole = floor.illuminance.uniformity_u0.unwrap_or(0.0);
    eprintln!("dancer's area {t:?}; whole floor U0 {whole}");
    assert!(u0 > whole);
    let json = serde_json::to_string(&floor).unwrap();
    assert!(json.contains("\"task_areas\""));
}
