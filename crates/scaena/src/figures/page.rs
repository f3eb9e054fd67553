//! The whole figure of one scene: where each panel goes on the page.

use super::options::FigureView;
use super::profile::{Rect, profile_panel};
use super::stage::stage_view;
use super::surface::{DEFAULT_VIEW, PanelOptions, surface_panel};
use super::text::esc;
use super::verdict::verdict_panel;
use super::view::{Projection, View, bounds_of};
use crate::analysis::Analysis;
use crate::illuminance::{Render, SurfaceRender};
use crate::scene::Scene;
use std::fmt::Write;

/// The complete figure of one scene: image, plan, elevation, profile,
/// verdicts; one row per extra surface.
#[must_use]
pub fn scene_figure(scene: &Scene, render: &Render, analysis: &Analysis, title: &str) -> String {
    // With no PNGs given, each surface's is encoded where it is embedded.
    scene_figure_with_pngs(scene, render, analysis, title, &[])
}

/// [`scene_figure`] with the display PNG of each surface already encoded
/// (`pngs[i]` of `render.surfaces[i]`, as [`crate::encode::surface_png`]
/// makes it): a caller that writes the PNG files anyway saves encoding
/// every image a second time. A surface without a PNG in `pngs` is encoded
/// here.
#[must_use]
pub fn scene_figure_with_pngs(
    scene: &Scene,
    render: &Render,
    analysis: &Analysis,
    title: &str,
    pngs: &[Vec<u8>],
) -> String {
    scene_figure_in_view(scene, render, analysis, title, pngs, &DEFAULT_VIEW)
}

/// [`scene_figure_with_pngs`] with every surface's image in `view`:
/// false colour with isolux lines and a colour bar, one light alone, or
/// one light's visibility, as the Lab shows them. The default view gives
/// [`scene_figure_with_pngs`]'s figure, byte for byte. A view that does
/// not fit the scene ([`FigureView::check`]) is drawn as far as it goes
/// (a source out of range shows as a light that is off); callers check it
/// first to refuse it with a message.
#[must_use]
pub fn scene_figure_in_view(
    scene: &Scene,
    render: &Render,
    analysis: &Analysis,
    title: &str,
    pngs: &[Vec<u8>],
    view: &FigureView,
) -> String {
    // A view that draws its own images needs no display PNG.
    let own_images = view.mode != super::options::FigureMode::Tonemapped || view.source.is_some();
    let png_of = |i: usize| -> std::borrow::Cow<'_, [u8]> {
        match pngs.get(i) {
            Some(p) => std::borrow::Cow::Borrowed(p.as_slice()),
            None if own_images => std::borrow::Cow::Borrowed(&[]),
            None => std::borrow::Cow::Owned(
                crate::encode::surface_png(&render.surfaces[i], scene.settings.exposure)
                    .unwrap_or_default(),
            ),
        }
    };
    let width = 1280.0;
    let extra = render.surfaces.len().saturating_sub(1);
    // A colour bar and its caption need a little more room per row.
    let row_h = if own_images || matches!(view.isolux, super::options::Isolux::Levels(_)) {
        390.0
    } else {
        360.0
    };
    let height = 1010.0 + row_h * extra as f64;
    let mut svg = String::new();
    let _ = write!(
        svg,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif"><rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    let _ = write!(
        svg,
        r##"<text x="20" y="30" font-size="20" font-weight="bold">SCAENA — {}</text><text x="20" y="50" font-size="13" fill="#444">{}</text>"##,
        esc(title),
        esc(&scene.description)
    );
    if let (Some(sr), Some(sa)) = (render.surfaces.first(), analysis.surfaces.first()) {
        surface_panel(
            &mut svg,
            scene,
            sr,
            &png_of(0),
            60.0,
            90.0,
            640.0,
            320.0,
            PanelOptions::of(view),
        );
        let ((a0, a1), (b0, b1)) = bounds_of(scene, Projection::Plan);
        let vp = View::fit(800.0, 90.0, 450.0, 330.0, (a0, a1), (b0, b1), true);
        stage_view(
            &mut svg,
            scene,
            &vp,
            Projection::Plan,
            "Plan, seen from above (audience at the bottom)",
            "x (m)",
            "z (m) → upstage",
        );
        let ((a0, a1), (b0, b1)) = bounds_of(scene, Projection::Side);
        let vs = View::fit(800.0, 545.0, 450.0, 300.0, (a0, a1), (b0, b1), false);
        stage_view(
            &mut svg,
            scene,
            &vs,
            Projection::Side,
            "Side elevation, seen from stage left",
            "z (m) → upstage",
            "y (m)",
        );
        profile_panel(
            &mut svg,
            scene,
            sr,
            sa,
            Rect {
                x: 60.0,
                y: 545.0,
                w: 640.0,
                h: 140.0,
            },
        );
        verdict_panel(&mut svg, &scene.criteria, analysis, sa, 60.0, 752.0, 640.0);
    }
    for (i, (sr, _sa)) in render
        .surfaces
        .iter()
        .zip(&analysis.surfaces)
        .enumerate()
        .skip(1)
    {
        let y0 = 1010.0 + row_h * (i - 1) as f64 + 20.0;
        surface_panel(
            &mut svg,
            scene,
            sr,
            &png_of(i),
            60.0,
            y0,
            640.0,
            250.0,
            PanelOptions::of(view),
        );
    }
    svg.push_str("</svg>");
    svg
}

/// One surface's image alone, large enough for a slide: each image pixel
/// drawn as a block of `k` × `k` SVG pixels (k = 1200 / columns, 1 to 16)
/// with nearest-neighbour pixels, the shadow edges, metre ticks, a 1 m
/// scale bar and the legend; seen from the surface's lit side like every
/// figure. `png` is the surface's display PNG
/// ([`crate::encode::surface_png`]).
#[must_use]
pub fn surface_figure(scene: &Scene, sr: &SurfaceRender, png: &[u8], title: &str) -> String {
    surface_figure_in_view(scene, sr, png, title, &DEFAULT_VIEW)
}

/// [`surface_figure`] in `view` (see [`scene_figure_in_view`]).
#[must_use]
pub fn surface_figure_in_view(
    scene: &Scene,
    sr: &SurfaceRender,
    png: &[u8],
    title: &str,
    view: &FigureView,
) -> String {
    let surface = &scene.surfaces[sr.surface];
    let k = (1200 / sr.nx.max(1)).clamp(1, 16) as f64;
    let iw = sr.nx as f64 * k;
    let ih = iw * surface.height_m / surface.width_m;
    let (x0, y0) = (70.0, 80.0);
    let width = (iw + 2.0 * x0).max(900.0);
    let height = y0 + ih + 140.0;
    let mut svg = String::new();
    let _ = write!(
        svg,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif"><rect width="100%" height="100%" fill="#ffffff"/><text x="20" y="30" font-size="20" font-weight="bold">SCAENA — {}</text><text x="20" y="50" font-size="13" fill="#444">{} × {} pixels, each drawn as {k:.0} × {k:.0} (nearest neighbour)</text>"##,
        esc(title),
        sr.nx,
        sr.ny
    );
    surface_panel(
        &mut svg,
        scene,
        sr,
        png,
        x0,
        y0,
        iw,
        ih,
        PanelOptions {
            legend: true,
            font: 14.0,
            view,
        },
    );
    svg.push_str("</svg>");
    svg
}
