//! The best single point source of a surface as a figure: the residual
//! map (scene − fit, red where the scene is brighter, blue where darker,
//! white where one point source explains the light), drawn from the
//! surface's lit side like every figure, with the fitted source's foot
//! marked, a colour scale and the fit's statistics in words.

use super::surface::{Facing, page_sides, pixel_image, seen_from};
use super::text::esc;
use crate::experiment::PointFit;
use crate::experiment::fit::{MISS_RELATIVE, residual_rgb8_scaled};
use crate::scene::Scene;
use glam::DVec3;
use std::fmt::Write;

/// Significant digits for the figure's words.
fn sig(x: f64) -> String {
    crate::experiment::sweep::fmt_sig(x, 3)
}

/// The residual figure of `fit` on surface `si` of `scene`.
#[must_use]
pub fn point_fit_figure(scene: &Scene, si: usize, fit: &PointFit, title: &str) -> String {
    let Some(surface) = scene.surfaces.get(si) else {
        return String::new();
    };
    let facing = Facing::of(surface);
    let (nx, ny) = (fit.nx.max(1), fit.ny.max(1));
    let iw = 900.0;
    let ih = iw * surface.height_m / surface.width_m;
    let ih = ih.min(600.0);
    let iw = ih * surface.width_m / surface.height_m;
    let (x0, y0) = (70.0, 110.0);
    let width = (iw + 2.0 * x0).max(1000.0);
    let height = y0 + ih + 190.0;
    let mut svg = String::new();
    let _ = write!(
        svg,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif"><rect width="100%" height="100%" fill="#ffffff"/><text x="20" y="30" font-size="20" font-weight="bold">SCAENA — {}</text><text x="20" y="52" font-size="14" fill="#222">The best single point source for "{}": what it leaves unexplained (scene − fit, luminance Y)</text>"##,
        esc(title),
        esc(&surface.label)
    );
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="13" fill="#444">{}; red: the scene is brighter than the point source, blue: darker, white: explained</text>"##,
        y0 - 10.0,
        seen_from(surface)
    );
    // Full colour at the largest residual, but at least at 5 % of the mean
    // illuminance: where one point source explains the light to rounding,
    // the map stays white instead of magnifying float noise.
    let largest = fit.residual.iter().fold(0.0f32, |acc, &d| acc.max(d.abs()));
    let n = fit.residual.len().max(1) as f64;
    let rms = (fit
        .residual
        .iter()
        .map(|&d| f64::from(d).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let mean = if fit.rms_relative > 0.0 {
        rms / fit.rms_relative
    } else {
        0.0
    };
    let m = largest.max((MISS_RELATIVE * mean) as f32);
    let png = crate::encode::png_rgb8(&residual_rgb8_scaled(fit, m), nx, ny).unwrap_or_default();
    pixel_image(&mut svg, "residual-image", facing, [x0, y0, iw, ih], &png);
    let _ = write!(
        svg,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{iw:.1}" height="{ih:.1}" fill="none" stroke="#333"/>"##
    );
    // Which side of the stage lies at each end of the image.
    let (left, right) = page_sides(surface);
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="13" fill="#333">{}</text><text x="{:.1}" y="{:.1}" font-size="13" fill="#333" text-anchor="end">{}</text>"##,
        y0 + ih + 18.0,
        esc(left),
        x0 + iw,
        y0 + ih + 18.0,
        esc(right)
    );
    // The fitted source's foot on the surface's plane, when in the window.
    let s = iw / surface.width_m;
    let p = DVec3::from_array(fit.position_m);
    let (a, b) = surface.to_uv(p);
    if a.abs() <= surface.width_m / 2.0 && b.abs() <= surface.height_m / 2.0 {
        let px = facing.page_x(a, x0, iw, s);
        let py = y0 + ih / 2.0 - b * s;
        let _ = write!(
            svg,
            r##"<g class="fit-foot"><circle cx="{px:.1}" cy="{py:.1}" r="7" fill="none" stroke="#000" stroke-width="2"/><path d="M{:.1} {py:.1}H{:.1}M{px:.1} {:.1}V{:.1}" stroke="#000" stroke-width="2"/><text x="{:.1}" y="{:.1}" font-size="13" fill="#000">nearest point to the fitted source</text></g>"##,
            px - 11.0,
            px + 11.0,
            py - 11.0,
            py + 11.0,
            px + 12.0,
            py - 10.0
        );
    }
    // Colour scale: −m (blue) … 0 (white) … +m (red).
    let (sx, sy, sw) = (x0, y0 + ih + 40.0, 300.0);
    let _ = write!(
        svg,
        r##"<defs><linearGradient id="resid"><stop offset="0" stop-color="#262dff"/><stop offset="0.5" stop-color="#ffffff"/><stop offset="1" stop-color="#ff2626"/></linearGradient></defs><rect x="{sx:.1}" y="{sy:.1}" width="{sw:.1}" height="14" fill="url(#resid)" stroke="#333"/><text x="{sx:.1}" y="{:.1}" font-size="12">−{}</text><text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">0</text><text x="{:.1}" y="{:.1}" font-size="12" text-anchor="end">+{} {}</text>"##,
        sy + 30.0,
        sig(f64::from(m)),
        sx + sw / 2.0,
        sy + 30.0,
        sx + sw,
        sy + 30.0,
        sig(f64::from(m)),
        esc(scene.settings.units.illuminance_label())
    );
    let pos = fit.position_m;
    let lines = [
        "Found in least squares over the whole surface, with every occluder in place (its shadow is part of the fit).".to_string(),
        format!(
            "Best point source: at ({}, {}, {}) m (scene frame), intensity {} {} (luminance).",
            sig(pos[0]),
            sig(pos[1]),
            sig(pos[2]),
            sig(fit.intensity),
            scene.settings.units.intensity_label()
        ),
        format!(
            "It misses by more than {} % over {} % of the lit surface; RMS {} % of the mean, worst pixel {} %.",
            (MISS_RELATIVE * 100.0).round(),
            sig(fit.missed_fraction * 100.0),
            sig(fit.rms_relative * 100.0),
            sig(fit.worst_relative * 100.0)
        ),
        if fit.missed_fraction > 0.0 {
            "No single ideal point source explains this picture: evidence against M1.".to_string()
        } else {
            "One ideal point source explains this picture (M1 holds here).".to_string()
        },
    ];
    for (k, line) in lines.iter().enumerate() {
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="14" fill="#222">{}</text>"##,
            sx,
            sy + 60.0 + 22.0 * k as f64,
            esc(line)
        );
    }
    svg.push_str("</svg>");
    svg
}
