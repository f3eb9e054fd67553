//! SVG figures a teacher can put on a slide: the wall image with shadow
//! outlines and a metre scale; a plan (top view) and a side elevation of the
//! stage with the sources, the people and the surfaces, with rays to the
//! shadow edges; a brightness profile across a shadow edge; the verdicts.
//!
//! Every figure is one self-contained SVG string (the wall image is an
//! embedded PNG). Text uses the generic `sans-serif` family.
//!
//! One file per panel kind: `page` lays the panels out; `surface` draws
//! a receiving surface's image, `stage` the plan and the elevation (on the
//! views of `view`), `profile` the brightness profile, `verdict` the
//! verdicts; `palette` and `text` hold the colours and the text helpers
//! they share.

mod fit;
mod options;
mod page;
mod palette;
mod profile;
#[cfg(feature = "raster")]
pub mod raster;
mod stage;
mod surface;
mod text;
mod verdict;
mod view;

pub use fit::point_fit_figure;
pub use options::{
    FigureMode, FigureView, Isolux, MAX_ISOLUX_LEVELS, ScaleRange, nice_ceil, nice_step,
};
pub use page::{
    scene_figure, scene_figure_in_view, scene_figure_with_pngs, surface_figure,
    surface_figure_in_view,
};
pub use palette::{
    CIVIDIS, ColourMap, DASHES, INK_LUMINANCE, OKABE_ITO, SourceStyle, VIRIDIS, source_styles,
    source_swatch,
};
pub use profile::MAX_PROFILE_POINTS;
pub use surface::MAX_OUTLINE_SEGMENTS;
pub use text::{esc, fmt_num};

/// The most bytes [`scene_figure`] (and each of [`surface_figure`],
/// [`point_fit_figure`]) takes for `scene`: with S sources, O occluders
/// and, for each surface, P pixels in R rows,
///
/// ```text
/// 64 kB + 6 × 4096 (the description)
///   + 4 kB S + 2 kB O + 2 kB S O      plan and elevation: marks, labels, rays
///   + 16 · 1281 (S + 1)                the profile: ≤ 1281 points a line
///   + Σ surfaces [ 16 kB + 1 kB S      panel, ticks (≤ 13 a side), legend
///       + 4.1 P + 1.4 R + 1 kB         the embedded PNG, base64
///       + 2 × 26 × 40 000              lines: ≤ 40 000 segments, each
///                                      drawn twice (casing and line), the
///                                      shadow edges, the saturated zones
///                                      and the isolux lines together
///       + 16 kB + 32 × 320 ]           in a FigureView: colour bar,
///                                      caption, ≤ 32 isolux labels
/// ```
///
/// so linear in the pixels (the picture itself) and otherwise in the
/// numbers of items, whatever the [`FigureView`] (the same bound holds for
/// [`scene_figure_in_view`]); checked on a hostile scene in
/// `tests/suite/output_bounds.rs`.
#[must_use]
pub fn svg_size_bound(scene: &crate::scene::Scene) -> usize {
    let s = scene.sources.len();
    let o = scene.occluders.len();
    let fixed = 65_536 + 6 * crate::scene::MAX_DESCRIPTION_CHARS;
    let stage = 4096 * s + 2048 * o + 2048 * s * o;
    let profile = 16 * (MAX_PROFILE_POINTS + 1) * (s + 1);
    let surfaces: usize = scene
        .surfaces
        .iter()
        .map(|f| {
            let p = f.nx * f.ny;
            16_384
                + 1024 * s
                + (41 * p).div_ceil(10)
                + (14 * f.ny).div_ceil(10)
                + 1024
                + 2 * 26 * MAX_OUTLINE_SEGMENTS
                + 16_384
                + MAX_ISOLUX_LEVELS * 320
        })
        .sum();
    fixed + stage + profile + surfaces
}

#[cfg(test)]
mod tests {
    //! Figures as assertions: every source in its own colour, the documented
    //! viewpoint (a source at known x on the documented side of every
    //! view), the profile's two labelled axes.
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::illuminance::{Method, render};

    fn figure(name: &str) -> (crate::scene::Scene, String) {
        let scene = crate::presets::load(crate::presets::find(name).unwrap()).unwrap();
        let r = render(&scene, Method::Fast, &|_| {});
        let a = crate::analysis::analyse(&scene, &r);
        let svg = scene_figure(&scene, &r, &a, name);
        (scene, svg)
    }

    /// The number after `name="` in `elem`.
    fn attr(elem: &str, name: &str) -> Option<f64> {
        let key = format!(" {name}=\"");
        let i = elem.find(&key)? + key.len();
        let j = elem[i..].find('"')? + i;
        elem[i..j].parse().ok()
    }

    /// Every element of `svg` (text from one `<` to the next `>`) holding `mark`.
    fn elements<'a>(svg: &'a str, mark: &str) -> Vec<&'a str> {
        svg.match_indices(mark)
            .map(|(i, _)| {
                let a = svg[..i].rfind('<').unwrap();
                let b = svg[i..].find('>').unwrap() + i;
                &svg[a..=b]
            })
            .collect()
    }

    /// The part of the figure between two markers (or the end).
    fn section<'a>(svg: &'a str, from: &str, to: &str) -> &'a str {
        let a = svg.find(from).unwrap();
        let b = svg[a..].find(to).map_or(svg.len(), |b| a + b);
        &svg[a..b]
    }

    /// Page x of the tick labelled `m` metres in a part of the figure.
    fn tick_x(part: &str, class: &str, m: &str) -> f64 {
        let e = elements(part, &format!(r#"class="{class}" data-m="{m}""#));
        attr(e.first().expect("tick"), "x").unwrap()
    }

    const PRESETS: [&str; 5] = ["note-a", "note-b", "note-c", "cross-light", "followspot"];

    #[test]
    fn every_source_in_its_own_colour() {
        for name in PRESETS {
            let (scene, svg) = figure(name);
            let styles = source_styles(&scene);
            let enabled: Vec<usize> = scene.enabled_sources().map(|(i, _)| i).collect();
            for &i in &enabled {
                let st = &styles[i];
                // Its ink draws its marker, its legend line and its rays.
                assert!(
                    svg.contains(&format!(r#"data-source="{i}" cx"#))
                        || svg.contains(&format!(r#"data-source="{i}" x="#)),
                    "{name}: no marker for source {i}"
                );
                assert!(
                    svg.contains(&format!(r#"stroke="{}""#, st.ink)),
                    "{name}: source {i}'s ink {} unused",
                    st.ink
                );
                // Dark enough to read on white.
                let c = u32::from_str_radix(&st.ink[1..], 16).unwrap();
                let lin = |s: u32| crate::colour::srgb_decode(f64::from(s & 255) / 255.0);
                let l = 0.2126 * lin(c >> 16) + 0.7152 * lin(c >> 8) + 0.0722 * lin(c);
                assert!(
                    l <= INK_LUMINANCE + 0.01,
                    "{name}: ink {} too light",
                    st.ink
                );
            }
            for (a, &i) in enabled.iter().enumerate() {
                for &j in &enabled[a + 1..] {
                    assert!(
                        styles[i].ink != styles[j].ink || styles[i].dash != styles[j].dash,
                        "{name}: sources {i} and {j} look alike"
                    );
                    assert_ne!(styles[i].ink, styles[j].ink, "{name}: {i}, {j}");
                }
            }
            // No palette colour stands in for a source any more.
            for c in OKABE_ITO {
                assert!(!svg.contains(&format!(r#"stroke="{c}""#)), "{name}: {c}");
            }
        }
    }

    #[test]
    fn light_colours_are_darkened_and_red_stays_red() {
        let scene = crate::presets::load(crate::presets::find("note-c").unwrap()).unwrap();
        let styles = source_styles(&scene);
        let rgb = |s: &str| {
            let c = u32::from_str_radix(&s[1..], 16).unwrap();
            [(c >> 16) & 255, (c >> 8) & 255, c & 255]
        };
        // C's red, green and blue lamps: each ink keeps its hue.
        for (st, k) in styles.iter().zip([0, 1, 2]) {
            let c = rgb(&st.ink);
            assert!(c[k] > 100 && (0..3).all(|j| j == k || c[j] < 40), "{st:?}");
        }
        // Warm white (B's lamps) is darkened to a brown, three shades apart.
        let b = crate::presets::load(crate::presets::find("note-b").unwrap()).unwrap();
        let sb = source_styles(&b);
        let lum: Vec<u32> = sb.iter().map(|s| rgb(&s.ink).iter().sum()).collect();
        assert!(lum[0] > lum[1] && lum[1] > lum[2], "{sb:?}");
        for s in &sb {
            let c = rgb(&s.ink);
            assert!(c[0] > c[1] && c[1] > c[2], "warm: {s:?}");
        }
    }

    #[test]
    fn viewpoint_plan_from_above_wall_from_the_audience_elevation_from_stage_left() {
        for name in PRESETS {
            let (scene, svg) = figure(name);
            let wall = section(&svg, "SCAENA", "Plan, seen from above");
            let plan = section(&svg, "Plan, seen from above", "Side elevation");
            let side = section(
                &svg,
                "Side elevation, seen from stage left",
                "profile-title",
            );
            // Plan: +x (stage right) to the left, +z (upstage) up.
            let (x_plus, x_minus) = (tick_x(plan, "tick-a", "1"), tick_x(plan, "tick-a", "-1"));
            assert!(x_plus < x_minus, "{name}: plan has +x at the right");
            assert!(plan.contains("stage right") && plan.contains("audience"));
            let zero = tick_x(plan, "tick-a", "0");
            for (i, src) in scene.enabled_sources() {
                let e = elements(plan, &format!(r#"class="source" data-source="{i}""#));
                let e = e.first().expect("plan marker");
                let Some(cx) = attr(e, "cx") else { continue };
                if src.position_m.x > 0.3 {
                    assert!(cx < zero, "{name}: source {i} at x > 0 not on the left");
                } else if src.position_m.x < -0.3 {
                    assert!(cx > zero, "{name}: source {i} at x < 0 not on the right");
                }
                // Elevation from stage left: z grows to the right.
                let e = elements(side, &format!(r#"class="source" data-source="{i}""#));
                if let Some(cx) = e.first().and_then(|e| attr(e, "cx")) {
                    let z0 = tick_x(side, "tick-a", "0");
                    let z5 = tick_x(side, "tick-a", "5");
                    assert!(z0 < z5, "{name}: elevation has +z at the left");
                    let expect = z0 + (z5 - z0) * src.position_m.z / 5.0;
                    assert!((cx - expect).abs() < 2.0, "{name}: source {i} at {cx}");
                }
            }
            // The wall, as the audience sees it: +x to the left.
            assert!(wall.contains("seen from the audience"), "{name}");
            let (w_plus, w_minus) = (tick_x(wall, "tick-u", "2"), tick_x(wall, "tick-u", "-2"));
            assert!(w_plus < w_minus, "{name}: wall has +x at the right");
            assert!(wall.contains(r#"data-mirrored="true""#));
            let sl = elements(wall, r#"class="side-left""#);
            assert!(
                sl.len() == 1 && wall.contains("← stage right (+x)"),
                "{name}"
            );
        }
    }

    /// note-a's lamp hangs at stage left (x = −2): in the audience's view of
    /// the wall it is on the right, so the person's shadow falls on the
    /// wall's stage-right half, the left of the image.
    #[test]
    fn a_stage_left_lamp_throws_the_shadow_to_the_left_of_the_wall_image() {
        let (scene, svg) = figure("note-a");
        assert!(scene.sources[0].position_m.x < -1.0);
        let wall = section(&svg, "SCAENA", "Plan, seen from above");
        let centre = tick_x(wall, "tick-u", "0");
        let outline = elements(wall, r#"class="outline" data-source="0""#);
        let d = outline.first().expect("outline");
        let xs: Vec<f64> = d
            .split(['M', 'L'])
            .skip(1)
            .filter_map(|p| p.split(' ').next()?.parse().ok())
            .collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!(mean < centre, "shadow at page x {mean}, centre {centre}");
        // The cross-light: warm SL's shadow on the left, cold SR's on the right.
        let (scene, svg) = figure("cross-light");
        let wall = section(&svg, "SCAENA", "Plan, seen from above");
        let centre = tick_x(wall, "tick-u", "0");
        for (i, src) in scene.enabled_sources() {
            let Some(d) = elements(wall, &format!(r#"class="outline" data-source="{i}""#))
                .first()
                .copied()
            else {
                continue;
            };
            let xs: Vec<f64> = d
                .split(['M', 'L'])
                .skip(1)
                .filter_map(|p| p.split(' ').next()?.parse().ok())
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            if src.position_m.x < 0.0 {
                assert!(mean < centre, "{}: {mean} vs {centre}", src.label);
            } else {
                assert!(mean > centre, "{}: {mean} vs {centre}", src.label);
            }
        }
    }

    #[test]
    fn profile_has_two_labelled_axes_and_says_when_there_is_no_shadow() {
        for name in ["note-a", "note-c"] {
            let (_, svg) = figure(name);
            assert!(svg.contains(r#"class="axis-left""#) && svg.contains("illuminance E ("));
            assert!(svg.contains(r#"class="axis-right""#) && svg.contains("visibility v (0–1)"));
            let t = elements(&svg, r#"class="profile-title""#)[0];
            let after = &svg[svg.find(t).unwrap() + t.len()..];
            let title = &after[..after.find('<').unwrap()];
            if name == "note-c" {
                assert!(title.contains("no shadow region"), "{title}");
                assert!(!title.contains("edge at"), "{title}");
            } else {
                assert!(title.contains("across the largest shadow"), "{title}");
            }
        }
    }

    #[test]
    fn the_slide_image_has_whole_pixels_and_a_scale_bar() {
        let scene = crate::presets::load(crate::presets::find("note-a").unwrap()).unwrap();
        let r = render(&scene, Method::Fast, &|_| {});
        let sr = &r.surfaces[0];
        let png = crate::encode::surface_png(sr, scene.settings.exposure).unwrap();
        let svg = surface_figure(&scene, sr, &png, "note-a");
        let img = elements(&svg, r#"class="surface-image""#)[0];
        assert_eq!(attr(img, "width"), Some(1200.0)); // 100 columns × 12
        assert!(svg.contains("scale-bar") && svg.contains("1 m"));
        assert!(svg.contains("pixelated") && svg.contains("seen from the audience"));
    }
}
