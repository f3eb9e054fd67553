//! The image of one receiving surface: the tonemapped light with each
//! source's shadow outline, the display's saturated zones, metre ticks, a
//! scale bar and the legend of the sources.

use super::palette::{OKABE_ITO, source_legend, source_swatch};
use super::text::{esc, tick};
use crate::illuminance::SurfaceRender;
use crate::scene::Scene;
use glam::DVec3;
use std::fmt::Write;

/// SVG path data of contour segments given in pixel coordinates, for an
/// image drawn at (x0, y0) with `px` × `py` SVG pixels per image pixel.
pub(super) fn segments_path(segs: &[[f64; 4]], x0: f64, y0: f64, px: f64, py: f64) -> String {
    let mut d = String::new();
    for [a, b, c, e] in segs {
        let _ = write!(
            d,
            "M{:.1} {:.1}L{:.1} {:.1}",
            x0 + (a + 0.5) * px,
            y0 + (b + 0.5) * py,
            x0 + (c + 0.5) * px,
            y0 + (e + 0.5) * py
        );
    }
    d
}

/// The wall image with per-source shadow outlines (v = 0.5) and a metre
/// grid. Returns the SVG fragment. `png` is the surface's display PNG
/// ([`crate::encode::surface_png`]), embedded as it is.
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
) {
    let surface = &scene.surfaces[sr.surface];
    let s = (w / surface.width_m).min(h / surface.height_m);
    let (iw, ih) = (surface.width_m * s, surface.height_m * s);
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">Light on "{}" (Reinhard tonemapped; outlines: shadow edge v = 0.5 per source)</text>"##,
        y0 - 8.0,
        esc(&surface.label)
    );
    let _ = write!(
        svg,
        r#"<image x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" preserveAspectRatio="none" style="image-rendering:pixelated" href="data:image/png;base64,"#
    );
    crate::encode::base64_into(png, svg);
    svg.push_str(r#""/>"#);
    let _ = write!(
        svg,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" fill="none" stroke="#333"/>"##
    );
    let (px, py) = (iw / sr.nx as f64, ih / sr.ny as f64);
    for (k, l) in sr.layers.iter().enumerate() {
        let col = OKABE_ITO[k % OKABE_ITO.len()];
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
        let d = segments_path(&segs, x0, y0, px, py);
        let _ = write!(
            svg,
            r#"<path d="{d}" fill="none" stroke="{col}" stroke-width="2.5"/>"#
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
    if !segs.is_empty() {
        let d = segments_path(&segs, x0, y0, px, py);
        let _ = write!(
            svg,
            r##"<path d="{d}" fill="none" stroke="#d00" stroke-width="1.5" stroke-dasharray="3 2"/><text x="{:.1}" y="{:.1}" font-size="11" fill="#d00" text-anchor="end">red dashes: display saturated</text>"##,
            x0 + iw - 4.0,
            y0 + 14.0
        );
    }
    // Metre ticks along u and v (world coordinates when axis-aligned).
    let (u_name, u_off, u_sign) = axis_of(surface.u, surface.centre_m);
    let (v_name, v_off, v_sign) = axis_of(surface.v, surface.centre_m);
    let hw = surface.width_m / 2.0;
    let hh = surface.height_m / 2.0;
    let mut t = ((u_off - u_sign * hw).min(u_off + u_sign * hw)).ceil();
    while t <= (u_off - u_sign * hw).max(u_off + u_sign * hw) + 1e-9 {
        let a = (t - u_off) * u_sign;
        let x = x0 + (a + hw) * s;
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#333"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
            y0 + ih,
            y0 + ih + 5.0,
            y0 + ih + 17.0,
            tick(t)
        );
        t += 1.0;
    }
    let mut t = ((v_off - v_sign * hh).min(v_off + v_sign * hh)).ceil();
    while t <= (v_off - v_sign * hh).max(v_off + v_sign * hh) + 1e-9 {
        let b = (t - v_off) * v_sign;
        let y = y0 + (hh - b) * s;
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{x0:.1}" y2="{y:.1}" stroke="#333"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
            x0 - 5.0,
            x0 - 7.0,
            y + 4.0,
            tick(t)
        );
        t += 1.0;
    }
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{u_name} (m)</text>"##,
        x0 + iw / 2.0,
        y0 + ih + 31.0
    );
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{v_name} (m)</text>"##,
        x0 - 26.0,
        y0 + ih / 2.0,
        x0 - 26.0,
        y0 + ih / 2.0
    );
    // Scale bar: 1 m.
    let _ = write!(
        svg,
        r##"<g><rect x="{:.1}" y="{:.1}" width="{:.1}" height="6" fill="#fff" stroke="#000"/><text x="{:.1}" y="{:.1}" font-size="11" fill="#fff" stroke="#000" stroke-width="2.5" paint-order="stroke">1 m</text></g>"##,
        x0 + 10.0,
        y0 + 10.0,
        s,
        x0 + 14.0 + s,
        y0 + 17.0
    );
    // Legend.
    let mut ly = y0 + ih + 48.0;
    let mut lx = x0;
    for (k, l) in sr.layers.iter().enumerate() {
        let src = &scene.sources[l.source];
        let col = OKABE_ITO[k % OKABE_ITO.len()];
        let text = source_legend(scene, src);
        if lx + 8.0 * text.len() as f64 > x0 + iw + 60.0 {
            lx = x0;
            ly += 16.0;
        }
        let _ = write!(
            svg,
            r##"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{col}" stroke-width="3"/><rect x="{:.1}" y="{:.1}" width="10" height="10" fill="{}" stroke="#333"/><text x="{:.1}" y="{ly:.1}" font-size="12">{}</text>"##,
            ly - 4.0,
            lx + 18.0,
            ly - 4.0,
            lx + 22.0,
            ly - 13.0,
            source_swatch(src.colour),
            lx + 36.0,
            esc(&text)
        );
        lx += 44.0 + 6.6 * text.len() as f64;
    }
}

pub(super) fn axis_of(a: DVec3, c: DVec3) -> (&'static str, f64, f64) {
    match crate::scene::world_axis(a) {
        Some((k, sign)) => (crate::scene::AXIS_NAMES[k], c[k], sign),
        None => ("u", 0.0, 1.0),
    }
}
