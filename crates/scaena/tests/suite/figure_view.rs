//! The figure's views (issue 17.7, "export what you see"): false colour
//! with isolux lines and a colour bar, one light alone, one light's
//! visibility — drawn by the library for `scaena render --figure-view` and
//! the Lab's export alike.
//!
//! The isolux lines are vector paths over the image: on a point-source
//! wall the line at level E lies where I cos θ / (r² + ε) = E, within a
//! pixel, in the figure's own coordinates (read off its ticks and image
//! box), which follow the one viewpoint convention (the wall seen from the
//! audience: +x to the left).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use scaena::figures::{
    ColourMap, FigureMode, FigureView, Isolux, ScaleRange, scene_figure, scene_figure_in_view,
    surface_figure_in_view,
};

/// The number after `name="` in `elem`.
fn attr(elem: &str, name: &str) -> Option<f64> {
    attr_str(elem, name)?.parse().ok()
}

fn attr_str<'a>(elem: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = elem.find(&key)? + key.len();
    let j = elem[i..].find('"')? + i;
    Some(&elem[i..j])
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

/// The figure's text without its markup (a tag reads as a space), so
/// that a sentence wrapped over two lines is found whole.
fn plain(svg: &str) -> String {
    let mut out = String::new();
    let mut tag = false;
    for ch in svg.chars() {
        match ch {
            '<' => {
                tag = true;
                out.push(' ');
            }
            '>' => tag = false,
            c if !tag => out.push(c),
            _ => {}
        }
    }
    out.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The points of an SVG path made of `M x y L x y` pieces.
fn points(d: &str) -> Vec<(f64, f64)> {
    d.split(['M', 'L'])
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut it = p.split(' ').map(|v| v.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect()
}

/// A point source `I` cd at (x, 1.5, 3) in front of a 6 × 3 m wall at z = 5
/// (120 × 60 pixels, 5 cm each), photometric.
fn point_scene(x: f64, i: f64) -> scaena::scene::Scene {
    point_scene_at(x, 3.0, i)
}

/// [`point_scene`] with the lamp at z.
fn point_scene_at(x: f64, z: f64, i: f64) -> scaena::scene::Scene {
    common::scene(&format!(
        "schema = 1\nname = \"point\"\n[settings]\nunits = \"photometric\"\n{}\n[[source]]\nlabel = \"lamp\"\nposition_m = [{x}, 1.5, {z}]\nintensity = {i}\n",
        common::wall(5.0, 6.0, 3.0, 1.5, 120, 60)
    ))
}

fn figure(scene: &scaena::scene::Scene, view: &FigureView) -> String {
    let r = common::render(scene);
    let a = scaena::analysis::analyse(scene, &r);
    assert!(view.check(scene).is_ok(), "{:?}", view.check(scene));
    scene_figure_in_view(scene, &r, &a, &scene.name, &[], view)
}

fn false_colour() -> FigureView {
    FigureView {
        mode: FigureMode::FalseColour,
        ..FigureView::default()
    }
}

#[test]
fn isolux_lines_lie_where_the_inverse_square_and_cosine_laws_put_them() {
    let (x_src, intensity, d, eps) = (1.0, 100.0, 2.0, 1e-4);
    let scene = point_scene(x_src, intensity);
    let svg = figure(&scene, &false_colour());
    // The page's metres: the u ticks give x (and the wall's mirroring),
    // the image box gives y (0 at its bottom, 3 m at its top).
    let tick = |m: &str| {
        let e = elements(&svg, &format!(r#"class="tick-u" data-m="{m}""#));
        attr(e[0], "x").unwrap()
    };
    let (x0p, x1p) = (tick("0"), tick("1"));
    let per_m = x1p - x0p;
    assert!(
        per_m < 0.0,
        "the wall is seen from the audience: +x to the left"
    );
    let img = elements(&svg, r#"class="surface-image""#)[0];
    let (iy, ih) = (attr(img, "y").unwrap(), attr(img, "height").unwrap());
    let to_world = |(px, py): (f64, f64)| ((px - x0p) / per_m, 3.0 * (iy + ih - py) / ih);
    // E on the wall at distance ρ from the foot of the source.
    let e_at = |rho: f64| {
        let r2 = rho * rho + d * d;
        intensity * (d / r2.sqrt()) / (r2 + eps)
    };
    let radius = |level: f64| {
        let (mut lo, mut hi) = (0.0, 20.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if e_at(mid) > level {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    };
    let lines = elements(&svg, r#"class="isolux""#);
    // Max 25 lx: the scale runs to 25, lines every 5 lx.
    let levels: Vec<f64> = lines
        .iter()
        .map(|e| attr(e, "data-level").unwrap())
        .collect();
    assert_eq!(levels, vec![5.0, 10.0, 15.0, 20.0], "{levels:?}");
    let pitch = 0.05;
    for (e, level) in lines.iter().zip(&levels) {
        let want = radius(*level);
        let pts = points(attr_str(e, "d").unwrap());
        assert!(pts.len() > 20, "level {level}: {} points", pts.len());
        let mut worst = 0.0f64;
        for p in pts {
            let (x, y) = to_world(p);
            let rho = (x - x_src).hypot(y - 1.5);
            worst = worst.max((rho - want).abs());
        }
        println!("isolux {level} lx: radius {want:.3} m, worst miss {worst:.4} m");
        assert!(worst < pitch, "level {level}: off by {worst} m");
    }
    // The lamp at x = +1 (stage right): its circles are centred left of
    // the wall's middle on the page.
    let first = points(attr_str(lines[3], "d").unwrap());
    let mean = first.iter().map(|p| p.0).sum::<f64>() / first.len() as f64;
    assert!(mean < x0p, "circle centre at page x {mean}, middle {x0p}");
}

#[test]
fn the_false_colour_figure_has_a_colour_bar_with_unit_and_range_and_labelled_lines() {
    let scene = point_scene(1.0, 100.0);
    let svg = figure(&scene, &false_colour());
    let bar = elements(&svg, r#"class="colour-bar""#);
    assert_eq!(bar.len(), 1);
    assert_eq!(attr_str(bar[0], "data-map"), Some("viridis"));
    assert_eq!(attr(bar[0], "data-top"), Some(25.0));
    assert!(
        svg.contains("Illuminance E, lx (viridis, 0 to 25 lx)."),
        "caption"
    );
    assert!(svg.contains("Isolux lines every 5 lx."));
    assert!(svg.contains(">25<") || svg.contains(">25</text>"));
    assert!(svg.contains("Illuminance on \"wall\", seen from the audience"));
    // Every viridis sample is a stop of the bar's gradient.
    for hex in ColourMap::Viridis.samples() {
        assert!(svg.contains(&format!("stop-color=\"#{hex}\"")), "{hex}");
    }
    // No shadow edges or source legend in false colour; labels that do
    // not overlap.
    assert!(!svg.contains(r#"class="outline""#));
    let boxes: Vec<[f64; 4]> = svg
        .match_indices(r#"class="isolux-label""#)
        .map(|(at, _)| {
            let rest = &svg[at..];
            let rect = &rest[rest.find("<rect").unwrap()..];
            let rect = &rect[..rect.find('>').unwrap()];
            let (x, y) = (attr(rect, "x").unwrap(), attr(rect, "y").unwrap());
            let (w, h) = (attr(rect, "width").unwrap(), attr(rect, "height").unwrap());
            [x, y, x + w, y + h]
        })
        .collect();
    assert!(boxes.len() >= 3, "{} labels", boxes.len());
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            let apart = a[2] <= b[0] || b[2] <= a[0] || a[3] <= b[1] || b[3] <= a[1];
            assert!(apart, "labels overlap: {a:?} {b:?}");
        }
    }
    // The figure still draws as PNG.
    #[cfg(feature = "raster")]
    {
        let png = scaena::figures::raster::svg_to_png(&svg, 1.0).unwrap();
        assert!(png.len() > 10_000);
    }
}

#[test]
fn the_default_view_is_the_figure_as_it_was() {
    let scene = point_scene(1.0, 100.0);
    let r = common::render(&scene);
    let a = scaena::analysis::analyse(&scene, &r);
    let old = scene_figure(&scene, &r, &a, "point");
    let new = scene_figure_in_view(&scene, &r, &a, "point", &[], &FigureView::default());
    assert_eq!(old, new);
    assert!(FigureView::default().is_default());
    assert!(!old.contains("colour-bar") && !old.contains("class=\"isolux\""));
    assert!(old.contains("(Reinhard; lines: shadow edges, v = 0.5)"));
}

#[test]
fn a_percentile_or_a_manual_top_leaves_a_hot_spot_out_and_says_so() {
    // A close lamp makes a hot spot in the middle.
    let scene = point_scene_at(0.0, 4.5, 100.0);
    let max = figure(&scene, &false_colour());
    let p90 = figure(
        &scene,
        &FigureView {
            range: ScaleRange::Percentile(90.0),
            ..false_colour()
        },
    );
    let top = |svg: &str| attr(elements(svg, r#"class="colour-bar""#)[0], "data-top").unwrap();
    // 400 lx under the lamp; nine pixels in ten get less than 80 lx.
    assert_eq!(top(&max), 400.0);
    assert_eq!(top(&p90), 80.0);
    let t = plain(&p90);
    // (up to 397 lx: the brightest pixel centre is 2.5 cm off the foot)
    assert!(
        t.contains("Values above 80 (up to 397) are drawn in the top colour."),
        "{t}"
    );
    assert!(plain(&p90).contains("top at the 90th percentile"));
    assert!(!plain(&max).contains("top colour"));
    let manual = figure(
        &scene,
        &FigureView {
            range: ScaleRange::Manual(7.0),
            isolux: Isolux::Levels(vec![2.0, 4.0, 6.0]),
            ..false_colour()
        },
    );
    // 7 is rounded up to 8, as the Lab does.
    assert_eq!(top(&manual), 8.0);
    let levels: Vec<f64> = elements(&manual, r#"class="isolux""#)
        .iter()
        .map(|e| attr(e, "data-level").unwrap())
        .collect();
    assert_eq!(levels, vec![2.0, 4.0, 6.0]);
    assert!(plain(&manual).contains("Isolux lines at 2, 4, 6 lx."));
    let off = figure(
        &scene,
        &FigureView {
            isolux: Isolux::Off,
            ..false_colour()
        },
    );
    assert!(!off.contains(r#"class="isolux""#) && off.contains("colour-bar"));
}

#[test]
fn one_light_alone_and_its_visibility_map() {
    let scene = common::scene(include_str!("../../../../scenes/note_b.toml"));
    let key = FigureView::source_named(&scene, "key").unwrap();
    let alone = figure(
        &scene,
        &FigureView {
            source: Some(key),
            ..false_colour()
        },
    );
    assert!(alone.contains("E of &#8220;key&#8221; alone on \"wall\""));
    assert!(plain(&alone).contains("Illuminance E of “key” alone, rel."));
    let vis = figure(
        &scene,
        &FigureView {
            mode: FigureMode::Visibility,
            source: Some(key),
            ..FigureView::default()
        },
    );
    let bar = elements(&vis, r#"class="colour-bar""#)[0];
    assert_eq!(attr_str(bar, "data-map"), Some("cividis"));
    let levels: Vec<f64> = elements(&vis, r#"class="isolux""#)
        .iter()
        .map(|e| attr(e, "data-level").unwrap())
        .collect();
    // The person's shadow: lines at the umbra, shadow and penumbra
    // thresholds of the criteria.
    let cr = &scene.criteria;
    assert_eq!(
        levels,
        vec![
            cr.umbra_visibility,
            cr.shadow_visibility,
            cr.penumbra_visibility
        ]
    );
    assert!(plain(&vis).contains("Lines at v = 0.02, 0.5, 0.98."));
    // Tonemapped light of one source: its shadow edge only.
    let tone = figure(
        &scene,
        &FigureView {
            source: Some(key),
            ..FigureView::default()
        },
    );
    let outlines = elements(&tone, r#"class="outline""#);
    assert!(!outlines.is_empty());
    assert!(
        outlines
            .iter()
            .all(|e| e.contains(&format!(r#"data-source="{key}""#)))
    );
    assert!(tone.contains("&#8220;key&#8221; alone on"));
    // The slide figure in the same view.
    let r = common::render(&scene);
    let slide = surface_figure_in_view(&scene, &r.surfaces[0], &[], "b", &false_colour());
    assert!(slide.contains("colour-bar") && slide.contains(r#"class="isolux""#));
}

#[test]
fn views_that_do_not_fit_the_scene_are_refused_with_what_is_wrong() {
    let scene = point_scene(0.0, 10.0);
    let vis = FigureView {
        mode: FigureMode::Visibility,
        ..FigureView::default()
    };
    assert!(vis.check(&scene).unwrap_err().contains("name its source"));
    let far = FigureView {
        source: Some(3),
        ..FigureView::default()
    };
    assert!(far.check(&scene).unwrap_err().contains("1 source(s)"));
    assert!(
        FigureView::source_named(&scene, "nope")
            .unwrap_err()
            .contains("\"lamp\"")
    );
    assert_eq!(FigureView::source_named(&scene, "0"), Ok(0));
}

/// The colour maps live in the library; the Lab's page holds a copy
/// (`web/palettes.js`), which must be the same samples.
#[test]
fn the_labs_palettes_are_the_librarys() {
    let js = include_str!("../../../scaena-server/web/palettes.js");
    for (name, map) in [
        ("VIRIDIS", ColourMap::Viridis),
        ("CIVIDIS", ColourMap::Cividis),
    ] {
        let start = js.find(&format!("const {name} = [")).expect(name);
        let body = &js[start..start + js[start..].find("];").unwrap()];
        let samples: Vec<&str> = body.split('"').skip(1).step_by(2).collect();
        assert_eq!(samples, map.samples().to_vec(), "{name}");
    }
    // The look-up table is the page's `table`: its ends are the samples'.
    let lut = ColourMap::Viridis.lut();
    assert_eq!(lut[0], [0x44, 0x01, 0x54]);
    assert_eq!(lut[255], [0xfd, 0xe7, 0x25]);
}
