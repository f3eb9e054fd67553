//! The profile panel: illuminance along one row of the first surface, with
//! each source's visibility along the same row.

use super::palette::OKABE_ITO;
use super::surface::axis_of;
use crate::analysis::SurfaceAnalysis;
use crate::illuminance::SurfaceRender;
use crate::scene::Scene;
use glam::DVec3;
use std::fmt::Write;

/// A panel's box on the page, SVG pixels.
#[derive(Clone, Copy)]
pub(super) struct Rect {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) w: f64,
    pub(super) h: f64,
}

/// The brightness profile along the row through the largest shadow region
/// (or the middle row), with each source's visibility.
pub(super) fn profile_panel(
    svg: &mut String,
    scene: &Scene,
    sr: &SurfaceRender,
    sa: &SurfaceAnalysis,
    rect: Rect,
) {
    let Rect { x: x0, y: y0, w, h } = rect;
    let surface = &scene.surfaces[sr.surface];
    let best = sa
        .sources
        .iter()
        .flat_map(|s| s.shadow_regions.iter())
        .max_by_key(|r| r.pixels);
    let row = match best {
        Some(r) => {
            let (_, b) = surface.to_uv(DVec3::from_array(r.centroid_m));
            (((surface.height_m / 2.0 - b) / surface.pitch_m().1)
                .floor()
                .max(0.0) as usize)
                .min(sr.ny - 1)
        }
        None => sr.ny / 2,
    };
    let y = sr.illuminance();
    let vals: Vec<f64> = (0..sr.nx).map(|c| f64::from(y[row * sr.nx + c])).collect();
    let ymax = vals.iter().copied().fold(0.0, f64::max).max(1e-12) * 1.1;
    let (_, bv) = surface.pixel_uv(row, 0);
    let p0 = surface.from_uv(0.0, bv);
    let (v_name, v_off, v_sign) = axis_of(surface.v, surface.centre_m);
    let (u_name, u_off, u_sign) = axis_of(surface.u, surface.centre_m);
    let _ = p0;
    let level = v_off + v_sign * bv;
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">Profile across the shadow edge at {v_name} = {level:.2} m</text>"##,
        y0 - 8.0
    );
    let _ = write!(
        svg,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{w:.1}" height="{h:.1}" fill="#fbfbf8" stroke="#999"/>"##
    );
    let xs = |c: usize| x0 + (c as f64 + 0.5) / sr.nx as f64 * w;
    let mut d = String::new();
    for (c, v) in vals.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.1} {:.1}",
            if c == 0 { "M" } else { "L" },
            xs(c),
            y0 + h - v / ymax * h
        );
    }
    let _ = write!(
        svg,
        r##"<path d="{d}" fill="none" stroke="#222" stroke-width="2"/>"##
    );
    for (k, l) in sr.layers.iter().enumerate() {
        let col = OKABE_ITO[k % OKABE_ITO.len()];
        let mut d = String::new();
        for c in 0..sr.nx {
            let v = f64::from(l.visibility[row * sr.nx + c]);
            let _ = write!(
                d,
                "{}{:.1} {:.1}",
                if c == 0 { "M" } else { "L" },
                xs(c),
                y0 + h - v * h * 0.9
            );
        }
        let _ = write!(
            svg,
            r#"<path d="{d}" fill="none" stroke="{col}" stroke-width="1.5" stroke-dasharray="4 2"/>"#
        );
    }
    // Axis labels.
    let hw = surface.width_m / 2.0;
    for (frac, label) in [
        (0.0, u_off - u_sign * hw),
        (0.5, u_off),
        (1.0, u_off + u_sign * hw),
    ] {
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{label:.1}</text>"##,
            x0 + frac * w,
            y0 + h + 13.0
        );
    }
    let unit = scene.settings.units.illuminance_label();
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{u_name} (m) — solid: illuminance Y ({unit}), max {:.3}; dashed: visibility v of each source (0..1)</text>"##,
        x0 + w / 2.0,
        y0 + h + 28.0,
        ymax / 1.1
    );
}
