//! Every output's size is bounded by a documented function of the scene's
//! size (issue 14.1): the results JSON by `report::results::size_bound`,
//! each figure by `figures::svg_size_bound`; labels are named once and
//! referred to by index. Checked on a hostile scene: many surfaces ×
//! sources × occluders, every label 64 characters, the longest
//! description.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::{MAX_DESCRIPTION_CHARS, MAX_LABEL_CHARS, NoFiles, parse_toml, resolve_scene};
use std::fmt::Write;

/// A label of exactly 64 characters, unique by `kind` and `i`.
fn label(kind: char, i: usize) -> String {
    let head = format!("{kind}{i:03}-");
    let mut s = head.clone();
    while s.chars().count() < MAX_LABEL_CHARS {
        s.push(if s.len() % 2 == 0 { 'é' } else { 'x' });
    }
    s
}

/// `f` surfaces facing the stage one behind the other, `s` point and soft
/// sources in front, `o` spheres between them.
fn hostile(f: usize, s: usize, o: usize) -> String {
    let mut t = String::new();
    let description: String = "\"quoted\" \\ "
        .chars()
        .cycle()
        .take(MAX_DESCRIPTION_CHARS)
        .collect();
    let _ = writeln!(
        t,
        "schema = 1\nname = \"hostile\"\ndescription = {:?}\n",
        description
    );
    for i in 0..f {
        let _ = writeln!(
            t,
            "[[surface]]\nlabel = {:?}\ncentre_m = [0.0, 1.5, {}]\nnormal = [0.0, 0.0, -1.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [6.0, 3.0]\nresolution = [24, 12]\n",
            label('F', i),
            5.0 + i as f64 * 0.01
        );
    }
    for i in 0..o {
        let x = -2.0 + 4.0 * i as f64 / o.max(1) as f64;
        let _ = writeln!(
            t,
            "[[occluder]]\nkind = \"sphere\"\nlabel = {:?}\ncentre_m = [{x}, 1.5, 3.0]\nradius_m = 0.1\n",
            label('O', i)
        );
    }
    for i in 0..s {
        let x = -2.5 + 5.0 * i as f64 / s.max(1) as f64;
        let soft = if i % 2 == 0 {
            "type = \"soft\"\ndiameter_m = 0.2\nsubsources = 4\n"
        } else {
            ""
        };
        let _ = writeln!(
            t,
            "[[source]]\nlabel = {:?}\n{soft}position_m = [{x}, 2.5, 0.5]\nintensity = 5.0\ncolour = [{}, 0.5, {}]\n",
            label('S', i),
            (i % 3) as f64 / 2.0,
            ((i + 1) % 3) as f64 / 2.0
        );
    }
    t
}

#[test]
fn results_and_figures_stay_within_their_bounds_on_a_hostile_scene() {
    let (f, s, o) = (6, 12, 12);
    let text = hostile(f, s, o);
    let file = parse_toml(&text).unwrap_or_else(|e| panic!("{e}"));
    let scene = resolve_scene(&file, &NoFiles).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (
            scene.surfaces.len(),
            scene.sources.len(),
            scene.occluders.len()
        ),
        (f, s, o)
    );
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let analysis = scaena::analysis::analyse(&scene, &r);
    let svg = scaena::figures::scene_figure(&scene, &r, &analysis, "hostile");
    // The same bound in every view: false colour, visibility, one light,
    // with the most isolux levels there may be.
    {
        use scaena::figures::{FigureMode, FigureView, Isolux, MAX_ISOLUX_LEVELS};
        let emax = r.surfaces[0]
            .illuminance()
            .iter()
            .copied()
            .fold(0.0f32, f32::max);
        let levels = |top: f64| {
            Isolux::Levels(
                (1..=MAX_ISOLUX_LEVELS)
                    .map(|k| top * k as f64 / (MAX_ISOLUX_LEVELS + 1) as f64)
                    .collect(),
            )
        };
        let views = [
            FigureView {
                mode: FigureMode::FalseColour,
                isolux: levels(f64::from(emax)),
                ..FigureView::default()
            },
            FigureView {
                mode: FigureMode::FalseColour,
                source: Some(1),
                ..FigureView::default()
            },
            FigureView {
                mode: FigureMode::Visibility,
                source: Some(0),
                isolux: levels(1.0),
                ..FigureView::default()
            },
            FigureView {
                source: Some(2),
                isolux: levels(f64::from(emax)),
                ..FigureView::default()
            },
        ];
        for view in &views {
            view.check(&scene).unwrap();
            let svg =
                scaena::figures::scene_figure_in_view(&scene, &r, &analysis, "hostile", &[], view);
            println!("figure in {view:?}: {} bytes", svg.len());
            assert!(svg.contains("isolux"), "{view:?}");
            assert!(
                svg.len() <= scaena::figures::svg_size_bound(&scene),
                "{view:?}"
            );
        }
    }
    let results = scaena::report::results::results(&scene, analysis);
    let json = results.to_json().unwrap();
    let bound = scaena::report::results::size_bound(&scene);
    println!(
        "results: {} bytes, bound {bound}; figure: {} bytes, bound {}; scene file {} bytes",
        json.len(),
        svg.len(),
        scaena::figures::svg_size_bound(&scene),
        text.len()
    );
    assert!(
        json.len() <= bound,
        "results {} > bound {bound}",
        json.len()
    );
    assert!(svg.len() <= scaena::figures::svg_size_bound(&scene));
    // Each label is named once in the results; repeated places use indices.
    let labels = (0..f)
        .map(|i| label('F', i))
        .chain((0..s).map(|i| label('S', i)))
        .chain((0..o).map(|i| label('O', i)));
    for l in labels {
        assert_eq!(
            json.matches(&l).count(),
            1,
            "{l} is repeated in the results"
        );
    }
    // The bound is of the scene's size, not its pixels: quadrupling the
    // pixels leaves it, and a second render at 48 × 24 stays within it.
    let mut big = file.clone();
    for x in &mut big.surfaces {
        x.resolution = [48, 24];
    }
    let big = resolve_scene(&big, &NoFiles).unwrap();
    assert_eq!(scaena::report::results::size_bound(&big), bound);
    let rb = scaena::illuminance::render(&big, scaena::illuminance::Method::Fast, &|_| {});
    let jb = scaena::report::results::results(&big, scaena::analysis::analyse(&big, &rb))
        .to_json()
        .unwrap();
    assert!(jb.len() <= bound, "{} > {bound}", jb.len());
}

#[test]
fn long_lists_are_cut_with_their_count_beside_them() {
    // Many occluders make many shadow regions: the results list at most
    // MAX_LISTED of them and give the count.
    let mut t = String::from(
        "schema = 1\nname = \"speckles\"\n[[surface]]\nlabel = \"wall\"\ncentre_m = [0.0, 7.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [30.0, 15.0]\nresolution = [150, 75]\n[[source]]\nlabel = \"lamp\"\nposition_m = [0.0, 7.5, -20.0]\nintensity = 10.0\n",
    );
    for i in 0..80 {
        let (x, y) = (-13.5 + 3.0 * (i % 10) as f64, 1.0 + 1.8 * (i / 10) as f64);
        let _ = writeln!(
            t,
            "[[occluder]]\nkind = \"sphere\"\nlabel = \"s{i}\"\ncentre_m = [{x}, {y}, 4.5]\nradius_m = 0.5\n"
        );
    }
    let scene = resolve_scene(&parse_toml(&t).unwrap(), &NoFiles).unwrap();
    let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
    let a = scaena::analysis::analyse(&scene, &r);
    let total = a.surfaces[0].sources[0].shadow_regions.len();
    assert!(total > scaena::report::results::MAX_LISTED, "{total}");
    let v: serde_json::Value = serde_json::from_str(
        &scaena::report::results::results(&scene, a)
            .to_json()
            .unwrap(),
    )
    .unwrap();
    let src = &v["surfaces"][0]["sources"][0];
    assert_eq!(
        src["shadow_regions"].as_array().unwrap().len(),
        scaena::report::results::MAX_LISTED
    );
    assert_eq!(src["shadow_region_count"], total);
}
