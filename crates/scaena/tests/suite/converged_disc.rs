//! The converged sampling of a soft disc (`sampling = "converged"`)
//! against closed forms:
//! exactly 1 with nothing in the way, the circular segment behind a
//! straight edge, the limit of the note's sub-sources as their number
//! grows; and the fast method's equality with the naive one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{refusal, scene, wall};
use glam::DVec3;
use scaena::illuminance::{Method, render_with};
use scaena::scene::{NoFiles, Scene, parse_toml, resolve_scene};

fn layer(s: &Scene, method: Method) -> Vec<f32> {
    render_with(s, method, true, &|_| {}).surfaces[0].layers[0]
        .visibility
        .clone()
}

fn soft(sampling: &str) -> String {
    format!(
        "[[source]]\nlabel = \"key\"\ntype = \"soft\"\nposition_m = [0.3, 2.0, 0.5]\nintensity = 4.0\ndiameter_m = 0.5\n{sampling}\n"
    )
}

#[test]
fn converged_is_the_default_and_the_note_stays_selectable() {
    // Converged when asked, and when neither `sampling` nor `subsources`
    // is given (a soft disc, a rectangular panel); the note's sub-sources
    // when either says so, and for a disc-shaped panel.
    use scaena::scene::Sampling::{Converged, Note};
    for (extra, want) in [
        ("sampling = \"converged\"", Converged),
        ("", Converged),
        ("sampling = \"note\"", Note),
        ("subsources = 16", Note),
        ("sampling = \"note\"\nsubsources = 64", Note),
    ] {
        let s = scene(&format!(
            "schema = 1\n{}{}",
            wall(5.0, 2.0, 1.0, 1.0, 4, 2),
            soft(extra)
        ));
        assert_eq!(s.sources[0].sampling, want, "{extra}");
    }
    let panel = |shape: &str| {
        scene(&format!(
            "schema = 1\n{}[[source]]\ntype = \"panel\"\nposition_m = [0.3, 2.0, 0.5]\nintensity = 4.0\npanel_size_m = [0.4, 0.3]\naim_at_m = [0.0, 1.0, 5.0]\n{shape}\n",
            wall(5.0, 2.0, 1.0, 1.0, 4, 2)
        ))
        .sources[0]
            .sampling
    };
    assert_eq!(panel(""), Converged);
    assert_eq!(panel("panel_shape = \"disc\""), Note);
    for (extra, field) in [
        (
            "sampling = \"converged\"\nsubsources = 16",
            "source[0].subsources",
        ),
        ("sampling = \"exact\"", "source[0].sampling"),
    ] {
        let e = refusal(&format!(
            "schema = 1\n{}{}",
            wall(5.0, 2.0, 1.0, 1.0, 4, 2),
            soft(extra)
        ));
        assert!(e.contains(field), "{extra}: {e}");
    }
    let f = parse_toml(&format!(
        "schema = 1\n{}[[source]]\ntype = \"point\"\nposition_m = [0.0, 2.0, 0.5]\nsampling = \"note\"\n",
        wall(5.0, 2.0, 1.0, 1.0, 4, 2)
    ))
    .unwrap();
    assert!(resolve_scene(&f, &NoFiles).is_err());
}

#[test]
fn nothing_in_the_way_gives_exactly_one() {
    // A sphere beside every line of sight: visibility exactly 1.
    let s = scene(&format!(
        "schema = 1\n{}[[occluder]]\nkind = \"sphere\"\ncentre_m = [2.5, 0.3, 2.5]\nradius_m = 0.2\n{}",
        wall(5.0, 2.0, 1.0, 1.0, 20, 10),
        soft("sampling = \"converged\"")
    ));
    for m in [Method::Naive, Method::Fast] {
        assert!(
            layer(&s, m)
                .iter()
                .all(|&v| v.to_bits() == 1.0f32.to_bits())
        );
    }
}

/// The hidden fraction of a unit disc beyond a chord at signed distance d
/// from its centre (the circular segment over π).
fn segment(d: f64) -> f64 {
    let d = d.clamp(-1.0, 1.0);
    (d.acos() - d * (1.0 - d * d).sqrt()) / std::f64::consts::PI
}

/// The visibility of the disc (centre s, radius r, facing p) behind a
/// half-plane occluder: the part of the disc on the far side of the
/// central projection of the edge line (through e0 along t) onto the
/// disc's plane, seen from p; `inside` a point of the occluder's side.
fn half_plane(p: DVec3, s: DVec3, r: f64, e0: DVec3, t: DVec3, inside: DVec3) -> f64 {
    let n = (s - p).normalize();
    let ds = (s - p).dot(n);
    let proj = |x: DVec3| p + (x - p) * (ds / (x - p).dot(n));
    let (a, b, c) = (proj(e0), proj(e0 + t), proj(inside));
    let dir = (b - a).normalize();
    // Distance from s to the projected edge, signed positive towards the
    // occluder's side.
    let normal_in_plane = n.cross(dir);
    let side = (c - a).dot(normal_in_plane).signum();
    let dist = (s - a).dot(normal_in_plane) * side;
    // The hidden part is the points x with (x − a)·ν·side > 0, i.e. beyond
    // the chord at distance −dist/r from the centre on that side.
    1.0 - segment(-dist / r)
}

#[test]
fn a_straight_edge_hides_the_circular_segment() {
    // A thin wall of a box, standing at z = 2.5 from x = −10 to x = 0.1
    // (a vertical edge) and from y = −10 to y = 1.9 (a horizontal edge:
    // parallel to the chords, the hardest case), lit by a disc of 0.5 m.
    let (sx, sy, sz, r) = (0.3, 2.0, 0.5, 0.25);
    for (edge, bx, by) in [("vertical", 0.1, 20.0), ("horizontal", 20.0, 1.9)] {
        let s = scene(&format!(
            "schema = 1\n{}[[occluder]]\nkind = \"box\"\nmin_m = [-10.0, -10.0, 2.5]\nmax_m = [{bx}, {by}, 2.5001]\n{}",
            wall(5.0, 1.6, 0.8, 1.7, 40, 20),
            soft("sampling = \"converged\"")
        ));
        let v = layer(&s, Method::Fast);
        let surf = &s.surfaces[0];
        let (mut worst, mut penumbra) = (0.0f64, 0);
        for row in 0..surf.ny {
            for col in 0..surf.nx {
                let p = surf.pixel_centre(row, col);
                let src = DVec3::new(sx, sy, sz);
                // The box's silhouette edge is its face nearer the wall or
                // the farther one, whichever hides more; 0.1 mm apart.
                let want = [2.5, 2.5001]
                    .iter()
                    .map(|&z| {
                        if edge == "vertical" {
                            half_plane(
                                p,
                                src,
                                r,
                                DVec3::new(bx, 0.0, z),
                                DVec3::Y,
                                DVec3::new(-5.0, 0.0, z),
                            )
                        } else {
                            half_plane(
                                p,
                                src,
                                r,
                                DVec3::new(0.0, by, z),
                                DVec3::X,
                                DVec3::new(0.0, -5.0, z),
                            )
                        }
                    })
                    .fold(1.0f64, f64::min);
                let got = f64::from(v[row * surf.nx + col]);
                if want > 0.001 && want < 0.999 {
                    penumbra += 1;
                }
                worst = worst.max((got - want).abs());
            }
        }
        assert!(penumbra > 100, "{edge}: {penumbra} penumbra pixels");
        // The two faces' silhouettes differ by ~1e-4 of the radius; the
        // method's own error is below 2e-4.
        assert!(worst < 1.0e-3, "{edge}: worst error {worst}");
    }
}

/// Scenario B's fill light (0.6 m) and the note's person, on a small wall.
fn person(sampling: &str) -> Scene {
    scene(&format!(
        "schema = 1\n{}\n[[occluder]]\nkind = \"person\"\nposition_m = [0.0, 0.0, 2.5]\n[[source]]\ntype = \"soft\"\ndiameter_m = 0.6\n{sampling}\nposition_m = [1.5, 2.0, 0.8]\nintensity = 3.0\n",
        wall(5.0, 6.0, 3.0, 1.5, 60, 30)
    ))
}

#[test]
fn sub_sources_converge_towards_the_converged_disc() {
    let exact = layer(&person("sampling = \"converged\""), Method::Fast);
    let pen: Vec<usize> = (0..exact.len())
        .filter(|&i| exact[i] > 0.01 && exact[i] < 0.99)
        .collect();
    assert!(pen.len() > 30, "{} penumbra pixels", pen.len());
    let worst = |n: usize| {
        let v = layer(&person(&format!("subsources = {n}")), Method::Fast);
        pen.iter()
            .map(|&i| f64::from((v[i] - exact[i]).abs()))
            .fold(0.0, f64::max)
    };
    let errors: Vec<f64> = [16, 256, 4096].iter().map(|&n| worst(n)).collect();
    assert!(errors[0] > 0.01, "{errors:?}");
    assert!(errors[1] < errors[0] && errors[2] < errors[1], "{errors:?}");
    // 4096 sunflower points: within about 1/√4096 of a step of the limit.
    assert!(errors[2] < 0.01, "{errors:?}");
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn same(what: &str, s: &Scene) {
    let naive = render_with(s, Method::Naive, false, &|_| {});
    for parallel in [true, false] {
        let fast = render_with(s, Method::Fast, parallel, &|_| {});
        for (a, b) in naive.surfaces.iter().zip(&fast.surfaces) {
            for (la, lb) in a.layers.iter().zip(&b.layers) {
                assert_eq!(bits(&la.unoccluded), bits(&lb.unoccluded), "{what}");
                assert_eq!(bits(&la.visibility), bits(&lb.visibility), "{what}");
            }
            assert_eq!(bits(&a.rgb), bits(&b.rgb), "{what}");
        }
    }
}

#[test]
fn fast_equals_naive_for_the_converged_disc() {
    same("person", &person("sampling = \"converged\""));
    same("person, note", &person("sampling = \"note\""));
    // Scenario B converged, with the person moved about, and on the floor.
    let floor = include_str!("../../../../scenes/note_b_floor.toml");
    for (name, text) in [
        ("note-b", scaena::presets::find("note-b").unwrap().toml),
        ("note-b floor", floor),
    ] {
        for k in 0..4 {
            let mut f = parse_toml(text).unwrap();
            f.apply_overrides(Some((80, 40)), None);
            for s in &mut f.sources {
                if s.kind.as_deref() == Some("soft") {
                    s.subsources = None;
                    s.sampling = Some("converged".into());
                }
            }
            let t = f64::from(k);
            if let Some(scaena::scene::file::OccluderFile::Person { position_m, .. }) =
                f.occluders.first_mut()
            {
                *position_m = [-1.0 + 0.6 * t, 0.0, 1.8 + 0.4 * t];
            }
            let s = resolve_scene(&f, &NoFiles).unwrap();
            same(&format!("{name} moved {k}"), &s);
        }
    }
    // A box, a sphere and a cylinder overlapping in front of a disc.
    let s = scene(&format!(
        "schema = 1\n{}[[occluder]]\nkind = \"box\"\nmin_m = [-0.4, 0.5, 2.0]\nmax_m = [0.1, 1.2, 2.6]\n[[occluder]]\nkind = \"sphere\"\ncentre_m = [0.2, 1.3, 2.4]\nradius_m = 0.3\n[[occluder]]\nkind = \"cylinder\"\nbase_m = [0.5, 0.0, 3.0]\nradius_m = 0.15\nheight_m = 1.4\n{}",
        wall(5.0, 3.0, 2.0, 1.0, 60, 40),
        soft("sampling = \"converged\"")
    ));
    same("box, sphere, cylinder", &s);
}

#[test]
fn results_name_the_sampling() {
    let text = |extra: &str| {
        let s = person(extra);
        let r = scaena::illuminance::render(&s, Method::Fast, &|_| {});
        let res = scaena::report::results::results(&s, scaena::analysis::analyse(&s, &r));
        serde_json::to_value(&res.wire).unwrap()
    };
    let v = text("sampling = \"converged\"");
    assert_eq!(v["sources"][0]["sampling"], "converged", "{v}");
    assert!(v["sources"][0].get("subsources").is_none(), "{v}");
    let v = text("subsources = 64");
    assert_eq!(v["sources"][0]["sampling"], "note", "{v}");
    assert_eq!(v["sources"][0]["subsources"], 64, "{v}");
}
