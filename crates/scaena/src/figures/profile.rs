//! The profile panel: illuminance along one row of the first surface, with
//! each source's visibility along the same row.

use super::palette::{dash_attr, source_styles};
use super::surface::{Facing, axis_of, seen_from};
use super::text::fmt_num;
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

/// The most points of each line in the profile panel.
pub const MAX_PROFILE_POINTS: usize = 1280;

/// The brightness profile along the row through the largest shadow region
/// (or the middle row), with each source's visibility: illuminance on the
/// left axis, visibility (0–1) on the right one. Left and right on the page
/// as in the surface's image above it (see `Facing`).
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
    let data_max = vals.iter().copied().fold(0.0, f64::max).max(1e-12);
    let step = nice_step(data_max / 4.0);
    let ymax = (data_max * 1.05 / step).ceil() * step;
    let (_, bv) = surface.pixel_uv(row, 0);
    let (v_name, v_off, v_sign) = axis_of(surface.v, surface.centre_m);
    let (u_name, u_off, u_sign) = axis_of(surface.u, surface.centre_m);
    let level = v_off + v_sign * bv;
    let title = if best.is_some() {
        format!(
            "Profile across the largest shadow at {v_name} = {level:.2} m, {}",
            seen_from(surface)
        )
    } else {
        format!("Profile along {v_name} = {level:.2} m (no shadow region on this surface)")
    };
    let _ = write!(
        svg,
        r##"<text class="profile-title" x="{x0:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">{}</text>"##,
        y0 - 8.0,
        super::text::esc(&title)
    );
    let _ = write!(
        svg,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{w:.1}" height="{h:.1}" fill="#fbfbf8" stroke="#999"/>"##
    );
    let facing = Facing::of(surface);
    let xs = |c: usize| {
        let f = (c as f64 + 0.5) / sr.nx as f64;
        x0 + if facing.mirrored { 1.0 - f } else { f } * w
    };
    // Left axis: illuminance.
    let ey = |e: f64| y0 + h - e / ymax * h;
    let mut t = 0.0;
    while t <= ymax * (1.0 + 1e-9) {
        let yy = ey(t);
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#e4e4e0"/><line x1="{:.1}" y1="{yy:.1}" x2="{x0:.1}" y2="{yy:.1}" stroke="#222"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
            x0,
            x0 + w,
            x0 - 4.0,
            x0 - 6.0,
            yy + 4.0,
            fmt_num(t)
        );
        t += step;
    }
    // Right axis: visibility 0–1 over the full height.
    let vy = |v: f64| y0 + h - v * h;
    for v in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let yy = vy(v);
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#555"/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"##,
            x0 + w,
            x0 + w + 4.0,
            x0 + w + 6.0,
            yy + 4.0,
            fmt_num(v)
        );
    }
    let unit = scene.settings.units.illuminance_label();
    let _ = write!(
        svg,
        r##"<text class="axis-left" x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">illuminance E ({unit})</text><text class="axis-right" x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(90 {:.1} {:.1})">visibility v (0–1)</text>"##,
        x0 - 40.0,
        y0 + h / 2.0,
        x0 - 40.0,
        y0 + h / 2.0,
        x0 + w + 34.0,
        y0 + h / 2.0,
        x0 + w + 34.0,
        y0 + h / 2.0
    );
    let styles = source_styles(scene);
    // At most about two points per page pixel of the panel (every column
    // up to 1280 columns), so the figure's size does not grow with nx.
    let step = sr.nx.div_ceil(MAX_PROFILE_POINTS).max(1);
    let columns = || (0..sr.nx).filter(move |&c| c % step == 0 || c + 1 == sr.nx);
    for l in &sr.layers {
        let st = &styles[l.source];
        let mut d = String::new();
        for c in columns() {
            let v = f64::from(l.visibility[row * sr.nx + c]);
            let _ = write!(
                d,
                "{}{:.1} {:.1}",
                if c == 0 { "M" } else { "L" },
                xs(c),
                vy(v)
            );
        }
        let _ = write!(
            svg,
            r#"<path class="visibility" data-source="{}" d="{d}" fill="none" stroke="{}" stroke-width="1.5"{}/>"#,
            l.source,
            st.ink,
            dash_attr(if st.dash.is_empty() { "4 2" } else { st.dash })
        );
    }
    let mut d = String::new();
    for (c, v) in columns().map(|c| (c, &vals[c])) {
        let _ = write!(
            d,
            "{}{:.1} {:.1}",
            if c == 0 { "M" } else { "L" },
            xs(c),
            ey(*v)
        );
    }
    let _ = write!(
        svg,
        r##"<path class="illuminance" d="{d}" fill="none" stroke="#111" stroke-width="2.5"/>"##
    );
    // Horizontal ticks at the ends and the middle, as in the image above.
    let hw = surface.width_m / 2.0;
    for a in [-hw, 0.0, hw] {
        let label = u_off + u_sign * a;
        let f = (a + hw) / (2.0 * hw);
        let x = x0 + if facing.mirrored { 1.0 - f } else { f } * w;
        let _ = write!(
            svg,
            r##"<text class="tick-u" data-m="{}" x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
            super::text::tick(label),
            y0 + h + 13.0,
            fmt_num(label)
        );
    }
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{u_name} (m) — black: illuminance (left axis); coloured: each source's visibility (right axis)</text>"##,
        x0 + w / 2.0,
        y0 + h + 28.0
    );
}

/// A step of 1, 2 or 5 × 10^k at least `x`.
fn nice_step(x: f64) -> f64 {
    let p = 10f64.powf(x.max(1e-12).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= x)
        .unwrap_or(10.0 * p)
}
