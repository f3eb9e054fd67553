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

use super::palette::{SourceStyle, dash_attr, source_legend, source_styles};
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

/// The most shadow-edge segments one surface panel draws.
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
pub(super) struct PanelOptions {
    /// The legend of the sources below the image.
    pub(super) legend: bool,
    /// Font size of the ticks and labels, SVG pixels.
    pub(super) font: f64,
}

impl Default for PanelOptions {
    fn default() -> Self {
        PanelOptions {
            legend: true,
            font: 11.0,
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
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="{:.1}" font-weight="bold" fill="#222">Light on "{}", {}<tspan font-size="{:.1}" font-weight="normal">&#160;(Reinhard; lines: shadow edges, v = 0.5)</tspan></text>"##,
        y0 - 8.0,
        f + 3.0,
        esc(&surface.label),
        seen_from(surface),
        f
    );
    let flip = if facing.mirrored {
        format!(r#" transform="matrix(-1 0 0 1 {:.1} 0)""#, 2.0 * x0 + iw)
    } else {
        String::new()
    };
    let _ = write!(
        svg,
        r#"<image class="surface-image" data-mirrored="{}" x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" preserveAspectRatio="none" image-rendering="optimizeSpeed" style="image-rendering:pixelated"{flip} href="data:image/png;base64,"#,
        facing.mirrored
    );
    crate::encode::base64_into(png, svg);
    svg.push_str(r#""/>"#);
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
    for l in &sr.layers {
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
    let sat: Vec<f32> = sr
        .rgb
        .chunks_exact(3)
        .map(|c| {
            let m = c[0].max(c[1]).max(c[2]).max(0.0);
            crate::tonemap::reinhard(f64::from(m) * exposure) as f32
        })
        .collect();
    let segs = crate::analysis::contour::contour_segments(&sat, sr.nx, sr.ny, 0.98, &|_| true);
    if left_out > 0 {
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#222">shadow edges of {left_out} source(s) not drawn (too detailed for a figure)</text>"##,
            x0 + 4.0,
            y0 + ih - 6.0
        );
    }
    if !segs.is_empty() && segs.len() <= budget {
        let d = segments_path(&segs, (x0, y0, iw), px, py, facing.mirrored);
        let _ = write!(
            svg,
            r##"<path d="{d}" fill="none" stroke="#d00" stroke-width="1.5" stroke-dasharray="3 2"/><text x="{:.1}" y="{:.1}" font-size="{f:.1}" fill="#d00" text-anchor="end">red dashes: display saturated</text>"##,
            x0 + iw - 4.0,
            y0 + 14.0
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
    if opts.legend {
        legend(svg, scene, sr, &styles, &drawn, x0, row + 20.0, iw);
    }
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
