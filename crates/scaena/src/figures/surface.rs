//! The image of one receiving surface: the tonemapped light with each
//! source's shadow outline, the display's saturated zones, metre ticks, a
//! scale bar and the legend of the sources.
//!
//! A surface is drawn as seen from its lit side (the side its normal points
//! to): up on the page is the surface's v axis, right on the page is
//! v × n. For the note's wall (n = −z) that is the audience's view, +x (stage
//! right) to the left: the raw PNG (column 0 = smallest u) is mirrored
//! where u points to the page's left. [`Facing`] works this out;
//! `tests::viewpoint` in `figures/mod.rs` checks it on every figure.

use super::options::{FigureMode, FigureView, Isolux, Shown, shown};
use super::palette::{ColourMap, SourceStyle, dash_attr, source_legend, source_styles};
use super::text::{esc, tick};
use crate::illuminance::SurfaceRender;
use crate::scene::{Scene, Surface};
use glam::DVec3;
use std::fmt::Write;

/// How a surface lies on the page when drawn from its lit side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Facing {
    /// The surface's u axis points to the page's left (the image is
    /// mirrored: column 0 is drawn at the right).
    pub(super) mirrored: bool,
}

impl Facing {
    pub(super) fn of(surface: &Surface) -> Facing {
        let right = surface.v.cross(surface.normal);
        Facing {
            mirrored: surface.u.dot(right) < 0.0,
        }
    }

    /// Page x of the surface coordinate `a` (m from the centre along u) in
    /// an image `iw` wide at `x0`, `s` page pixels per metre.
    pub(super) fn page_x(self, a: f64, x0: f64, iw: f64, s: f64) -> f64 {
        if self.mirrored {
            x0 + iw / 2.0 - a * s
        } else {
            x0 + iw / 2.0 + a * s
        }
    }
}

/// Where a surface is seen from, in words ("seen from the audience").
pub(super) fn seen_from(surface: &Surface) -> &'static str {
    let n = surface.normal;
    match crate::scene::world_axis(n) {
        Some((2, s)) if s < 0.0 => "seen from the audience",
        Some((2, _)) => "seen from upstage",
        Some((1, s)) if s > 0.0 => "seen from above",
        Some((1, _)) => "seen from below",
        Some((0, s)) if s > 0.0 => "seen from stage right",
        Some((0, _)) => "seen from stage left",
        _ => "seen from its lit side",
    }
}

/// The words for the page's left and right ends of a surface's image:
/// which side of the stage (or which end of it) lies there.
pub(super) fn page_sides(surface: &Surface) -> (&'static str, &'static str) {
    let right = surface.v.cross(surface.normal);
    match crate::scene::world_axis(right) {
        Some((0, s)) if s < 0.0 => ("← stage right (+x)", "stage left (−x) →"),
        Some((0, _)) => ("← stage left (−x)", "stage right (+x) →"),
        Some((2, s)) if s > 0.0 => ("← downstage", "upstage →"),
        Some((2, _)) => ("← upstage", "downstage →"),
        _ => ("", ""),
    }
}

/// The surface's pixels as an embedded PNG in the box `[x, y, w, h]`,
/// unsmoothed, mirrored about the box's middle when the surface's u axis
/// points to the page's left; `class` names the image for the page and
/// the tests.
pub(super) fn pixel_image(svg: &mut String, class: &str, facing: Facing, at: [f64; 4], png: &[u8]) {
    let [x0, y0, iw, ih] = at;
    let flip = if facing.mirrored {
        format!(r#" transform="matrix(-1 0 0 1 {:.1} 0)""#, 2.0 * x0 + iw)
    } else {
        String::new()
    };
    let _ = write!(
        svg,
        r#"<image class="{class}" data-mirrored="{}" x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" preserveAspectRatio="none" image-rendering="optimizeSpeed" style="image-rendering:pixelated"{flip} href="data:image/png;base64,"#,
        facing.mirrored
    );
    crate::encode::base64_into(png, svg);
    svg.push_str(r#""/>"#);
}

/// SVG path data of contour segments given in pixel coordinates, for an
/// image drawn at (x0, y0), `iw` wide, with `px` × `py` SVG pixels per
/// image pixel; mirrored left to right when `mirrored`.
pub(super) fn segments_path(
    segs: &[[f64; 4]],
    (x0, y0, iw): (f64, f64, f64),
    px: f64,
    py: f64,
    mirrored: bool,
) -> String {
    let xs = |c: f64| {
        if mirrored {
            x0 + iw - (c + 0.5) * px
        } else {
            x0 + (c + 0.5) * px
        }
    };
    let mut d = String::new();
    for [a, b, c, e] in segs {
        let _ = write!(
            d,
            "M{:.1} {:.1}L{:.1} {:.1}",
            xs(*a),
            y0 + (b + 0.5) * py,
            xs(*c),
            y0 + (e + 0.5) * py
        );
    }
    d
}

/// The most line segments one surface panel draws: shadow edges,
/// saturated zones and isolux lines together.
pub const MAX_OUTLINE_SEGMENTS: usize = 40_000;

/// Metres between ticks: 1, 2, 5, 10, … so that `extent_m` has at most
/// about 12.
pub(super) fn tick_step(extent_m: f64) -> f64 {
    let mut decade = 1.0;
    loop {
        for k in [1.0, 2.0, 5.0] {
            if extent_m / (k * decade) <= 12.0 || decade >= 1e6 {
                return k * decade;
            }
        }
        decade *= 10.0;
    }
}

/// What a surface panel shows besides the image.
#[derive(Debug, Clone, Copy)]
pub(super) struct PanelOptions<'a> {
    /// The legend of the sources below the image.
    pub(super) legend: bool,
    /// Font size of the ticks and labels, SVG pixels.
    pub(super) font: f64,
    /// What the image shows (tonemapped, false colour, one light,
    /// visibility).
    pub(super) view: &'a FigureView,
}

/// The default view: the tonemapped image with the shadow edges.
pub(super) static DEFAULT_VIEW: FigureView = FigureView {
    mode: FigureMode::Tonemapped,
    source: None,
    range: super::options::ScaleRange::Max,
    isolux: Isolux::Auto,
};

impl PanelOptions<'_> {
    /// The panel of the scene's figure (11 px text, a legend) in `view`.
    pub(super) fn of(view: &FigureView) -> PanelOptions<'_> {
        PanelOptions {
            legend: true,
            font: 11.0,
            view,
        }
    }
}

/// The wall image with per-source shadow outlines (v = 0.5) and a metre
/// grid, drawn from the surface's lit side. Returns the SVG fragment.
/// `png` is the surface's display PNG ([`crate::encode::surface_png`]),
/// embedded as it is (mirrored by a transform where [`Facing`] says so).
/// Returns the height used below `y0 + image height` (ticks and legend).
#[allow(clippy::too_many_arguments)]
pub(super) fn surface_panel(
    svg: &mut String,
    scene: &Scene,
    sr: &SurfaceRender,
    png: &[u8],
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    opts: PanelOptions,
) {
    let surface = &scene.surfaces[sr.surface];
    let styles = source_styles(scene);
    let facing = Facing::of(surface);
    let f = opts.font;
    let s = (w / surface.width_m).min(h / surface.height_m);
    let (iw, ih) = (surface.width_m * s, surface.height_m * s);
    let view = opts.view;
    // The default view embeds the display PNG as it is; the others draw
    // their own image (one light, false colour, visibility).
    let plain = view.mode == FigureMode::Tonemapped && view.source.is_none();
    let own = (!plain || matches!(view.isolux, Isolux::Levels(_))).then(|| shown(scene, sr, view));
    let (what, how) = panel_title(scene, view);
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="{:.1}" font-weight="bold" fill="#222">{what} "{}", {}<tspan font-size="{:.1}" font-weight="normal">&#160;({how})</tspan></text>"##,
        y0 - 8.0,
        f + 3.0,
        esc(&surface.label),
        seen_from(surface),
        f
    );
    let own_png;
    let png = match &own {
        Some(o) if !plain => {
            own_png = crate::encode::png_rgb8(&o.pixels, sr.nx, sr.ny).unwrap_or_default();
            own_png.as_slice()
        }
        _ => png,
    };
    pixel_image(svg, "surface-image", facing, [x0, y0, iw, ih], png);
    let _ = write!(
        svg,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" fill="none" stroke="#333"/>"##
    );
    let (px, py) = (iw / sr.nx as f64, ih / sr.ny as f64);
    let mut drawn: Vec<usize> = Vec::new();
    // The outlines share a budget of segments, so that the figure's size
    // does not grow with the pixels: a source whose outline would exceed
    // it is left out (and said so).
    let mut budget = MAX_OUTLINE_SEGMENTS;
    let mut left_out = 0;
    let tonemapped = view.mode == FigureMode::Tonemapped;
    let outlined = sr
        .layers
        .iter()
        .filter(|l| tonemapped && view.source.is_none_or(|i| i == l.source));
    for l in outlined {
        let st = &styles[l.source];
        let th = l.lit_threshold(scene.criteria.lit_fraction);
        let lit = |i: usize| l.lights(i, th);
        let segs = crate::analysis::contour::contour_segments(
            &l.visibility,
            sr.nx,
            sr.ny,
            scene.criteria.shadow_visibility as f32,
            &lit,
        );
        if segs.is_empty() {
            continue;
        }
        if segs.len() > budget {
            left_out += 1;
            continue;
        }
        budget -= segs.len();
        drawn.push(l.source);
        let d = segments_path(&segs, (x0, y0, iw), px, py, facing.mirrored);
        // A white casing under each line keeps it readable on any light.
        let _ = write!(
            svg,
            r##"<path d="{d}" fill="none" stroke="#fff" stroke-opacity="0.8" stroke-width="4.5"/><path class="outline" data-source="{}" d="{d}" fill="none" stroke="{}" stroke-width="2.5"{}/>"##,
            l.source,
            st.ink,
            dash_attr(st.dash)
        );
    }
    // Where the display saturates (some channel ≥ 0.98 after tonemapping),
    // brightness differences are hidden: outline those pixels in red.
    let exposure = scene.settings.exposure;
    // The largest channel of each pixel (NaN ignored, at least 0: the
    // order of the comparisons changes nothing), tonemapped.
    let sat: Vec<f32> = match own.as_ref().and_then(|o| o.sat.as_ref()) {
        Some(sat) => sat.clone(),
        None if plain => sr
            .rgb
            .chunks_exact(3)
            .map(|c| {
                let m = c[0].max(c[1]).max(c[2]).max(0.0);
                crate::tonemap::reinhard(f64::from(m) * exposure) as f32
            })
            .collect(),
        // False colour and visibility show values: nothing saturates.
        None => Vec::new(),
    };
    let segs = if sat.is_empty() {
        Vec::new()
    } else {
        crate::analysis::contour::contour_segments(&sat, sr.nx, sr.ny, 0.98, &|_| true)
    };
    if left_out > 0 {
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#222">shadow edges of {left_out} source(s) not drawn (too detailed for a figure)</text>"##,
            x0 + 4.0,
            y0 + ih - 6.0
        );
    }
    let mut taken: Vec<[f64; 4]> = vec![
        // The scale bar and its "1 m".
        [x0 + 6.0, y0 + 6.0, x0 + 40.0 + s, y0 + 22.0],
    ];
    if !segs.is_empty() && segs.len() <= budget {
        let d = segments_path(&segs, (x0, y0, iw), px, py, facing.mirrored);
        let _ = write!(
            svg,
            r##"<path d="{d}" fill="none" stroke="#d00" stroke-width="1.5" stroke-dasharray="3 2"/><text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#d00" text-anchor="end">red dashes: display saturated</text>"##,
            x0 + iw - 4.0,
            y0 + 14.0
        );
        taken.push([x0 + iw - 4.0 - 0.6 * f * 29.0, y0 + 2.0, x0 + iw, y0 + 18.0]);
        budget -= segs.len();
    }
    if let Some(o) = &own {
        if o.off {
            let _ = write!(
                svg,
                r##"<text x="{:.1}" y="{:.1}" font-size="{:.1}" fill="#fff" text-anchor="middle">{}</text>"##,
                x0 + iw / 2.0,
                y0 + ih / 2.0,
                f + 2.0,
                esc(&o.note)
            );
        }
        isolux_lines(
            svg,
            o,
            sr,
            (x0, y0, iw, ih),
            facing.mirrored,
            f,
            &mut taken,
            budget,
        );
    }
    // Metre ticks along u and v (world coordinates when axis-aligned).
    let (u_name, u_off, u_sign) = axis_of(surface.u, surface.centre_m);
    let (v_name, v_off, v_sign) = axis_of(surface.v, surface.centre_m);
    let hw = surface.width_m / 2.0;
    let hh = surface.height_m / 2.0;
    // Ticks every 1, 2, 5, 10, … m: at most about 12 along each side.
    let step = tick_step(surface.width_m.max(surface.height_m));
    let mut t = ((u_off - u_sign * hw).min(u_off + u_sign * hw) / step).ceil() * step;
    while t <= (u_off - u_sign * hw).max(u_off + u_sign * hw) + 1e-9 {
        let a = (t - u_off) * u_sign;
        let x = facing.page_x(a, x0, iw, s);
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#333"/><text class="tick-u" data-m="{}" x="{x:.1}" y="{:.1}" font-size="{f:.1}" text-anchor="middle">{}</text>"##,
            y0 + ih,
            y0 + ih + 5.0,
            tick(t),
            y0 + ih + 6.0 + f,
            tick(t)
        );
        t += step;
    }
    let mut t = ((v_off - v_sign * hh).min(v_off + v_sign * hh) / step).ceil() * step;
    while t <= (v_off - v_sign * hh).max(v_off + v_sign * hh) + 1e-9 {
        let b = (t - v_off) * v_sign;
        let y = y0 + (hh - b) * s;
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{x0:.1}" y2="{y:.1}" stroke="#333"/><text x="{:.1}" y="{:.1}" font-size="{f:.1}" text-anchor="end">{}</text>"##,
            x0 - 5.0,
            x0 - 7.0,
            y + 4.0,
            tick(t)
        );
        t += step;
    }
    let row = y0 + ih + 8.0 + 2.3 * f;
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{row:.1}" font-size="{:.1}" text-anchor="middle">{u_name} (m)</text>"##,
        x0 + iw / 2.0,
        f + 1.0
    );
    let (left, right) = page_sides(surface);
    let _ = write!(
        svg,
        r##"<text class="side-left" x="{x0:.1}" y="{row:.1}" font-size="{:.1}" font-weight="bold" fill="#5a4a2a">{}</text><text class="side-right" x="{:.1}" y="{row:.1}" font-size="{:.1}" font-weight="bold" fill="#5a4a2a" text-anchor="end">{}</text>"##,
        f + 1.0,
        esc(left),
        x0 + iw,
        f + 1.0,
        esc(right)
    );
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="{:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{v_name} (m)</text>"##,
        x0 - 2.4 * f,
        y0 + ih / 2.0,
        f + 1.0,
        x0 - 2.4 * f,
        y0 + ih / 2.0
    );
    // Scale bar: 1 m.
    let _ = write!(
        svg,
        r##"<g class="scale-bar"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="6" fill="#fff" stroke="#000"/><text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#fff" stroke="#000" stroke-width="2.5" paint-order="stroke">1 m</text></g>"##,
        x0 + 10.0,
        y0 + 10.0,
        s,
        x0 + 14.0 + s,
        y0 + 17.0
    );
    match own.as_ref().and_then(|o| o.map.map(|m| (o, m))) {
        Some((o, map)) => {
            let id = format!("scaena-{}-{}", map.name(), sr.surface);
            let caption = colour_caption(scene, view, o);
            colour_bar(svg, o, map, &id, &caption, (x0, row + 12.0, iw), f);
        }
        None if opts.legend => legend(svg, scene, sr, &styles, &drawn, x0, row + 20.0, iw),
        None => {}
    }
}

/// The panel's title: what it shows (before the surface's name) and, in
/// smaller type, how.
fn panel_title(scene: &Scene, view: &FigureView) -> (String, String) {
    let label = |i: usize| {
        scene
            .sources
            .get(i)
            .map_or_else(String::new, |s| esc(&s.label))
    };
    let unit = scene.settings.units.illuminance_label();
    let lines = match (&view.isolux, view.mode) {
        (Isolux::Off, _) => "",
        (Isolux::Levels(_), FigureMode::Tonemapped) => "; white lines: isolux",
        (_, FigureMode::Tonemapped) => "",
        (_, FigureMode::FalseColour) => "; lines: isolux",
        (_, FigureMode::Visibility) => "; lines: equal v",
    };
    match (view.mode, view.source) {
        (FigureMode::Tonemapped, None) => (
            "Light on".into(),
            format!("Reinhard; lines: shadow edges, v = 0.5{lines}"),
        ),
        (FigureMode::Tonemapped, Some(i)) => (
            format!("&#8220;{}&#8221; alone on", label(i)),
            format!("Reinhard; lines: its shadow edge, v = 0.5{lines}"),
        ),
        (FigureMode::FalseColour, None) => (
            "Illuminance on".into(),
            format!("false colour, {unit}{lines}"),
        ),
        (FigureMode::FalseColour, Some(i)) => (
            format!("E of &#8220;{}&#8221; alone on", label(i)),
            format!("false colour, {unit}{lines}"),
        ),
        (FigureMode::Visibility, i) => (
            format!(
                "Visibility of &#8220;{}&#8221; on",
                i.map_or_else(String::new, label)
            ),
            format!("cividis, 0 to 1{lines}"),
        ),
    }
}

/// A level as a label: 0.3, 250, 1200 (6 significant digits at most).
fn level_text(v: f64) -> String {
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    format!("{r}")
}

/// The isolux lines (lines of equal v in the visibility view) of a panel,
/// as vector paths over the image (white on a dark casing, as in the
/// Lab), and one label per level where it overlaps nothing in `taken`
/// (page boxes [x0, y0, x1, y1]: the scale bar, other labels). The lines
/// share the panel's [`MAX_OUTLINE_SEGMENTS`] with the shadow edges:
/// `budget` is what is left of it; a level that does not fit is left out
/// (and the panel says so).
#[allow(clippy::too_many_arguments)]
fn isolux_lines(
    svg: &mut String,
    o: &Shown,
    sr: &SurfaceRender,
    (x0, y0, iw, ih): (f64, f64, f64, f64),
    mirrored: bool,
    f: f64,
    taken: &mut Vec<[f64; 4]>,
    mut budget: usize,
) {
    if o.levels.is_empty() || o.off {
        return;
    }
    let (px, py) = (iw / sr.nx as f64, ih / sr.ny as f64);
    let page = |c: f64, r: f64| {
        let x = if mirrored {
            x0 + iw - (c + 0.5) * px
        } else {
            x0 + (c + 0.5) * px
        };
        (x, y0 + (r + 0.5) * py)
    };
    let field = &o.field;
    let known = |i: usize| !field[i].is_nan();
    let mut left_out = 0;
    let mut drawn: Vec<(f64, Vec<[f64; 4]>)> = Vec::new();
    for &level in &o.levels {
        let segs =
            crate::analysis::contour::contour_segments(field, sr.nx, sr.ny, level as f32, &known);
        if segs.is_empty() {
            continue;
        }
        if segs.len() > budget {
            left_out += 1;
            continue;
        }
        budget -= segs.len();
        let d = segments_path(&segs, (x0, y0, iw), px, py, mirrored);
        let _ = write!(
            svg,
            r##"<path d="{d}" fill="none" stroke="#000" stroke-opacity="0.85" stroke-width="3" stroke-linejoin="round"/><path class="isolux" data-level="{}" d="{d}" fill="none" stroke="#fff" stroke-opacity="0.95" stroke-width="1.3" stroke-linejoin="round"/>"##,
            level_text(level)
        );
        drawn.push((level, segs));
    }
    // One label per level, spread along the width (the Lab's placement):
    // on the segment nearest to its place, left out where it would cover
    // another label or the scale bar.
    let n = drawn.len() as f64;
    for (k, (level, segs)) in drawn.iter().enumerate() {
        let tx = x0 + iw * (0.15 + 0.7 * (k as f64 + 0.5) / n);
        let ty = y0 + ih / 2.0;
        let mid = |s: &[f64; 4]| page((s[0] + s[2]) / 2.0, (s[1] + s[3]) / 2.0);
        let Some((x, y)) = segs.iter().map(mid).min_by(|a, b| {
            let d = |p: &(f64, f64)| (p.0 - tx).powi(2) + ((p.1 - ty) * 2.0).powi(2);
            d(a).total_cmp(&d(b))
        }) else {
            continue;
        };
        let text = level_text(*level);
        let (w, h) = (0.62 * f * text.chars().count() as f64 + 6.0, f + 5.0);
        let x = x.clamp(x0 + w / 2.0, x0 + iw - w / 2.0);
        let y = y.clamp(y0 + h / 2.0, y0 + ih - h / 2.0);
        let b = [x - w / 2.0, y - h / 2.0, x + w / 2.0, y + h / 2.0];
        if taken.iter().any(|t| {
            b[0] < t[2] + 2.0 && t[0] < b[2] + 2.0 && b[1] < t[3] + 2.0 && t[1] < b[3] + 2.0
        }) {
            continue;
        }
        taken.push(b);
        let _ = write!(
            svg,
            r##"<g class="isolux-label"><rect x="{:.1}" y="{:.1}" width="{w:.1}" height="{h:.1}" fill="#000" fill-opacity="0.75"/><text x="{x:.1}" y="{:.1}" font-size="{f:.1}" fill="#fff" text-anchor="middle">{text}</text></g>"##,
            b[0],
            b[1],
            y + 0.35 * f
        );
    }
    if left_out > 0 {
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#fff" stroke="#000" stroke-width="2.5" paint-order="stroke">lines of {left_out} level(s) not drawn (too detailed for a figure)</text>"##,
            x0 + 4.0,
            y0 + ih - 6.0
        );
    }
}

/// The sentences under a colour bar: what it shows, its unit and range,
/// the lines, what is drawn in the top colour (as the Lab's legend).
fn colour_caption(scene: &Scene, view: &FigureView, o: &Shown) -> String {
    let label = view
        .source
        .and_then(|i| scene.sources.get(i))
        .map_or("", |s| s.label.as_str());
    let unit = scene.settings.units.illuminance_label();
    let stop = if unit.ends_with('.') { "" } else { "." };
    let levels: Vec<String> = o.levels.iter().map(|l| level_text(*l)).collect();
    let mut t = if view.mode == FigureMode::Visibility {
        let lines = if levels.is_empty() {
            String::new()
        } else {
            format!(" Lines at v = {}.", levels.join(", "))
        };
        format!(
            "Visibility v of “{label}”: the fraction of its light that arrives (dark = hidden, light = fully seen).{lines}"
        )
    } else {
        let what = if view.source.is_some() {
            format!("Illuminance E of “{label}” alone")
        } else {
            "Illuminance E".to_string()
        };
        let range = match view.range {
            super::options::ScaleRange::Max => String::new(),
            super::options::ScaleRange::Percentile(p) => {
                format!(", top at the {}th percentile, rounded up", level_text(p))
            }
            super::options::ScaleRange::Manual(_) => ", top chosen".to_string(),
        };
        let lines = match (&view.isolux, o.levels.as_slice()) {
            (_, []) => String::new(),
            (Isolux::Auto, [first, ..]) => {
                format!(" Isolux lines every {} {unit}{stop}", level_text(*first))
            }
            _ => format!(" Isolux lines at {} {unit}{stop}", levels.join(", ")),
        };
        format!(
            "{what}, {unit} (viridis, 0 to {} {unit}{range}).{lines}",
            level_text(o.top)
        )
    };
    if !o.note.is_empty() {
        t.push(' ');
        t.push_str(&o.note);
    }
    t
}

/// A colour bar `iw` wide at (x0, y): the colour map as a gradient of its
/// samples, marks at 0, the levels and the top (labelled where they do not
/// collide, the top with its unit), and the caption below, wrapped.
fn colour_bar(
    svg: &mut String,
    o: &Shown,
    map: ColourMap,
    id: &str,
    caption: &str,
    (x0, y, iw): (f64, f64, f64),
    f: f64,
) {
    let samples = map.samples();
    let _ = write!(
        svg,
        r##"<g class="colour-bar" data-map="{}" data-top="{}"><defs><linearGradient id="{id}" x1="0" y1="0" x2="1" y2="0">"##,
        map.name(),
        level_text(o.top)
    );
    for (k, hex) in samples.iter().enumerate() {
        let _ = write!(
            svg,
            r##"<stop offset="{:.4}" stop-color="#{hex}"/>"##,
            k as f64 / (samples.len() - 1) as f64
        );
    }
    let bh = 12.0;
    let _ = write!(
        svg,
        r##"</linearGradient></defs><rect x="{x0:.1}" y="{y:.1}" width="{iw:.1}" height="{bh:.1}" fill="url(#{id})" stroke="#000"/>"##
    );
    let mut ticks = vec![0.0];
    ticks.extend(o.levels.iter().copied().filter(|l| *l < o.top));
    ticks.push(o.top);
    let xs = |t: f64| x0 + (t / o.top).clamp(0.0, 1.0) * iw;
    let mut last = f64::NEG_INFINITY;
    for (k, &t) in ticks.iter().enumerate() {
        let x = xs(t);
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{y:.1}" x2="{x:.1}" y2="{:.1}" stroke="#000"/>"##,
            y + bh + 4.0
        );
        let top = k + 1 == ticks.len();
        let text = level_text(t);
        let w = 0.62 * f * text.chars().count() as f64;
        // The top's label always; another only where it keeps clear of
        // the one before and of the top's.
        let top_left = xs(o.top) - 0.62 * f * level_text(o.top).chars().count() as f64 - 8.0;
        if !top && (x - w / 2.0 < last + 6.0 || x + w / 2.0 > top_left) {
            continue;
        }
        let (anchor, tx) = if top {
            ("end", x0 + iw)
        } else if k == 0 {
            ("start", x0)
        } else {
            ("middle", x)
        };
        let _ = write!(
            svg,
            r##"<text class="colour-bar-tick" x="{tx:.1}" y="{:.1}" font-size="{f:.1}" text-anchor="{anchor}">{text}</text>"##,
            y + bh + 5.0 + f
        );
        last = if k == 0 { x0 + w } else { x + w / 2.0 };
    }
    // The caption, wrapped to the bar's width (at most three lines).
    let per_line = ((iw / (0.55 * f)).floor() as usize).max(20);
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in caption.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > per_line {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    for (k, line) in lines.iter().take(3).enumerate() {
        let _ = write!(
            svg,
            r##"<text class="colour-bar-caption" x="{x0:.1}" y="{:.1}" font-size="{f:.1}" fill="#222">{}</text>"##,
            y + bh + 9.0 + 2.0 * f + 1.35 * f * k as f64,
            esc(line)
        );
    }
    svg.push_str("</g>");
}

/// The legend: one entry per source lighting the surface, its line as
/// drawn and its light's colour.
#[allow(clippy::too_many_arguments)]
fn legend(
    svg: &mut String,
    scene: &Scene,
    sr: &SurfaceRender,
    styles: &[SourceStyle],
    drawn: &[usize],
    x0: f64,
    y0: f64,
    iw: f64,
) {
    let mut ly = y0;
    let mut lx = x0;
    for l in &sr.layers {
        let src = &scene.sources[l.source];
        let st = &styles[l.source];
        let mut text = source_legend(scene, src);
        if !drawn.contains(&l.source) {
            text.push_str(" — no shadow edge here");
        }
        let width = 44.0 + 6.6 * text.chars().count() as f64;
        if lx > x0 && lx + width > x0 + iw + 60.0 {
            lx = x0;
            ly += 16.0;
        }
        let _ = write!(
            svg,
            r##"<line class="legend" data-source="{}" x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="3"{}/><rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{}" stroke="#333"/><text x="{:.1}" y="{ly:.1}" font-size="12" fill="{}">{}</text>"##,
            l.source,
            ly - 4.0,
            lx + 18.0,
            ly - 4.0,
            st.ink,
            dash_attr(st.dash),
            lx + 22.0,
            ly - 13.0,
            st.light,
            lx + 36.0,
            st.ink,
            esc(&text)
        );
        lx += width;
    }
}

pub(super) fn axis_of(a: DVec3, c: DVec3) -> (&'static str, f64, f64) {
    match crate::scene::world_axis(a) {
        Some((k, sign)) => (crate::scene::AXIS_NAMES[k], c[k], sign),
        None => ("u", 0.0, 1.0),
    }
}
