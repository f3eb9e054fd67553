//! SVG figures a teacher can put on a slide: the wall image with shadow
//! outlines and a metre scale; a plan (top view) and a side elevation of the
//! stage with the sources, the people and the surfaces, with rays to the
//! shadow edges; a brightness profile across a shadow edge; the verdicts.
//!
//! Every figure is one self-contained SVG string (the wall image is an
//! embedded PNG). Text uses the generic `sans-serif` family.

use crate::analysis::{Analysis, SurfaceAnalysis};
use crate::illuminance::{Render, SurfaceRender};
use crate::scene::{Scene, Shape, Surface};
use glam::DVec3;
use std::fmt::Write;

/// Okabe–Ito palette (colour-blind safe), used for per-source outlines.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];

/// Escape text for XML.
#[must_use]
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Display colour of a source's light, "#rrggbb" (normalised to its
/// brightest channel).
#[must_use]
pub fn source_swatch(c: [f64; 3]) -> String {
    let m = c[0].max(c[1]).max(c[2]);
    let n = if m > 0.0 { c.map(|x| x / m) } else { [1.0; 3] };
    let e = n.map(|x| (crate::colour::srgb_encode(x) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", e[0], e[1], e[2])
}

/// A number for people: 3 significant digits, no exponent below 1e6.
#[must_use]
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "unbounded".into();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if a >= 1e6 {
        format!("{x:.2e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else if a >= 0.001 {
        format!("{x:.3}")
    } else {
        format!("{x:.2e}")
    }
}

/// A short description of a source for legends.
fn source_legend(scene: &Scene, src: &crate::scene::Source) -> String {
    use crate::scene::{Distribution, Emitter};
    let kind = match (&src.emitter, &src.distribution) {
        (_, Distribution::Spot { beam, .. }) => format!(
            "spot {}°/{}°",
            fmt_num(beam.beam_angle_deg()),
            fmt_num(beam.field_angle_deg())
        ),
        (_, Distribution::Ies { .. }) => "IES profile".to_string(),
        (Emitter::Point, _) => "point".to_string(),
        (
            Emitter::SoftDisc {
                diameter_m,
                subsources,
            },
            _,
        ) => format!("soft ⌀ {} m, N = {subsources}", fmt_num(*diameter_m)),
        (
            Emitter::Panel {
                width_m, height_m, ..
            },
            _,
        ) => format!("panel {} × {} m", fmt_num(*width_m), fmt_num(*height_m)),
    };
    format!(
        "{} ({kind}, I = {} {})",
        src.label,
        fmt_num(src.intensity),
        scene.settings.units.intensity_label()
    )
}

/// SVG path data of contour segments given in pixel coordinates, for an
/// image drawn at (x0, y0) with `px` × `py` SVG pixels per image pixel.
fn segments_path(segs: &[[f64; 4]], x0: f64, y0: f64, px: f64, py: f64) -> String {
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

/// A tick label without "-0".
fn tick(t: f64) -> String {
    let r = t.round();
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r:.0}")
    }
}

/// A 2-D view: maps world metres to SVG pixels inside a box.
struct View {
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    /// World range shown: (a_min, a_max) horizontally, (b_min, b_max) vertically.
    a: (f64, f64),
    b: (f64, f64),
}

impl View {
    fn fit(x0: f64, y0: f64, w: f64, h: f64, a: (f64, f64), b: (f64, f64)) -> View {
        // Equal scale on both axes, centred.
        let s = (w / (a.1 - a.0)).min(h / (b.1 - b.0));
        let (ca, cb) = ((a.0 + a.1) / 2.0, (b.0 + b.1) / 2.0);
        let (ha, hb) = (w / s / 2.0, h / s / 2.0);
        View {
            x0,
            y0,
            w,
            h,
            a: (ca - ha, ca + ha),
            b: (cb - hb, cb + hb),
        }
    }
    fn scale(&self) -> f64 {
        self.w / (self.a.1 - self.a.0)
    }
    fn x(&self, a: f64) -> f64 {
        self.x0 + (a - self.a.0) * self.scale()
    }
    fn y(&self, b: f64) -> f64 {
        self.y0 + self.h - (b - self.b.0) * self.scale()
    }
}

fn axis_ticks(svg: &mut String, v: &View, a_label: &str, b_label: &str, step: f64) {
    let _ = write!(
        svg,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#fbfbf8" stroke="#999"/>"##,
        v.x0, v.y0, v.w, v.h
    );
    let mut t = (v.a.0 / step).ceil() * step;
    while t <= v.a.1 + 1e-9 {
        let x = v.x(t);
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#e4e4e0"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle" fill="#444">{}</text>"##,
            v.y0,
            v.y0 + v.h,
            v.y0 + v.h + 13.0,
            tick(t)
        );
        t += step;
    }
    let mut t = (v.b.0 / step).ceil() * step;
    while t <= v.b.1 + 1e-9 {
        let y = v.y(t);
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e4e4e0"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end" fill="#444">{}</text>"##,
            v.x0,
            v.x0 + v.w,
            v.x0 - 4.0,
            y + 4.0,
            tick(t)
        );
        t += step;
    }
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#222">{}</text>"##,
        v.x0 + v.w / 2.0,
        v.y0 + v.h + 28.0,
        esc(a_label)
    );
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#222" transform="rotate(-90 {:.1} {:.1})">{}</text>"##,
        v.x0 - 26.0,
        v.y0 + v.h / 2.0,
        v.x0 - 26.0,
        v.y0 + v.h / 2.0,
        esc(b_label)
    );
}

/// Which two world coordinates a view shows.
#[derive(Clone, Copy)]
enum Projection {
    /// Plan: x to the right, z up the page (towards the wall).
    Plan,
    /// Side elevation: z to the right (towards the wall), y up.
    Side,
}

impl Projection {
    fn map(self, p: DVec3) -> (f64, f64) {
        match self {
            Projection::Plan => (p.x, p.z),
            Projection::Side => (p.z, p.y),
        }
    }
}

fn shape_outline(svg: &mut String, v: &View, pr: Projection, sh: &Shape) {
    let style = r##"fill="#8d8d8d" fill-opacity="0.75" stroke="#333" stroke-width="1""##;
    match (*sh, pr) {
        (
            Shape::Cylinder {
                base_m, radius_m, ..
            },
            Projection::Plan,
        ) => {
            let _ = write!(
                svg,
                r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" {style}/>"#,
                v.x(base_m.x),
                v.y(base_m.z),
                radius_m * v.scale()
            );
        }
        (
            Shape::Cylinder {
                base_m,
                radius_m,
                height_m,
            },
            Projection::Side,
        ) => {
            let _ = write!(
                svg,
                r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" {style}/>"#,
                v.x(base_m.z - radius_m),
                v.y(base_m.y + height_m),
                2.0 * radius_m * v.scale(),
                height_m * v.scale()
            );
        }
        (Shape::Sphere { centre_m, radius_m }, _) => {
            let (a, b) = pr.map(centre_m);
            let _ = write!(
                svg,
                r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" {style}/>"#,
                v.x(a),
                v.y(b),
                radius_m * v.scale()
            );
        }
        (Shape::Box { min_m, max_m }, _) => {
            let (a0, b0) = pr.map(min_m);
            let (a1, b1) = pr.map(max_m);
            let _ = write!(
                svg,
                r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" {style}/>"#,
                v.x(a0),
                v.y(b1),
                (a1 - a0) * v.scale(),
                (b1 - b0) * v.scale()
            );
        }
    }
}

fn surface_outline(svg: &mut String, v: &View, pr: Projection, s: &Surface, label: bool) {
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(a, b)| s.from_uv(a * s.width_m / 2.0, b * s.height_m / 2.0));
    let pts: Vec<String> = corners
        .iter()
        .map(|&c| {
            let (a, b) = pr.map(c);
            format!("{:.1},{:.1}", v.x(a), v.y(b))
        })
        .collect();
    let _ = write!(
        svg,
        r##"<polygon points="{}" fill="#d8e6f2" fill-opacity="0.5" stroke="#2a5d8a" stroke-width="3"/>"##,
        pts.join(" ")
    );
    if label {
        let (a, b) = pr.map(s.centre_m);
        let _ = write!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="11" fill="#2a5d8a" text-anchor="middle">{}</text>"##,
            v.x(a),
            v.y(b) - 6.0,
            esc(&s.label)
        );
    }
}

/// The two rays from the source that bound its shadow of an occluder in a
/// 2-D view: the most extreme directions through the occluder's surface.
fn bounding_rays(s: DVec3, samples: &[DVec3], pr: Projection) -> Option<[(f64, f64); 2]> {
    let (sa, sb) = pr.map(s);
    let mut c = (0.0, 0.0);
    for &q in samples {
        let (a, b) = pr.map(q);
        c.0 += a - sa;
        c.1 += b - sb;
    }
    let base = c.1.atan2(c.0);
    let mut lo = (f64::INFINITY, (0.0, 0.0));
    let mut hi = (f64::NEG_INFINITY, (0.0, 0.0));
    for &q in samples {
        let (a, b) = pr.map(q);
        let mut ang = (b - sb).atan2(a - sa) - base;
        while ang > std::f64::consts::PI {
            ang -= std::f64::consts::TAU;
        }
        while ang < -std::f64::consts::PI {
            ang += std::f64::consts::TAU;
        }
        if ang < lo.0 {
            lo = (ang, (a - sa, b - sb));
        }
        if ang > hi.0 {
            hi = (ang, (a - sa, b - sb));
        }
    }
    if hi.0 - lo.0 >= std::f64::consts::PI {
        return None;
    }
    Some([lo.1, hi.1])
}

fn stage_view(
    svg: &mut String,
    scene: &Scene,
    v: &View,
    pr: Projection,
    title: &str,
    a_label: &str,
    b_label: &str,
) {
    let _ = write!(
        svg,
        r##"<text x="{:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">{}</text>"##,
        v.x0,
        v.y0 - 8.0,
        esc(title)
    );
    axis_ticks(svg, v, a_label, b_label, 1.0);
    let clip = match pr {
        Projection::Plan => "clipPlan",
        Projection::Side => "clipSide",
    };
    let _ = write!(
        svg,
        r#"<clipPath id="{clip}"><rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}"/></clipPath><g clip-path="url(#{clip})">"#,
        v.x0, v.y0, v.w, v.h
    );
    if matches!(pr, Projection::Side) {
        let _ = write!(
            svg,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#6b5a3a" stroke-width="2"/>"##,
            v.x0,
            v.y(0.0),
            v.x0 + v.w,
            v.y(0.0)
        );
    }
    for (i, s) in scene.surfaces.iter().enumerate() {
        surface_outline(svg, v, pr, s, i == 0 || matches!(pr, Projection::Plan));
    }
    // Rays from each source past each occluder to the first surface's plane.
    let target = scene.surfaces.first();
    for (k, (_, src)) in scene.enabled_sources().enumerate() {
        let col = OKABE_ITO[k % OKABE_ITO.len()];
        for o in &scene.occluders {
            let samples: Vec<DVec3> = o
                .shapes
                .iter()
                .flat_map(|sh| crate::occluder::surface_samples(sh, 200))
                .collect();
            let Some(rays) = bounding_rays(src.position_m, &samples, pr) else {
                continue;
            };
            let (sa, sb) = pr.map(src.position_m);
            for (da, db) in rays {
                // Extend to the target plane if the ray reaches it, else far.
                let len = 30.0;
                let mut end = (sa + da * len, sb + db * len);
                if let Some(t) = target {
                    // Find the 3-D ray parameter by matching the 2-D direction in the
                    // plane of the view: intersect the 2-D line with the surface's
                    // outline line when the surface is seen edge-on.
                    let (c_a, c_b) = pr.map(t.centre_m);
                    let (n_a, n_b) = pr.map(t.normal);
                    let den = da * n_a + db * n_b;
                    if den < -1e-12 {
                        let tt = ((c_a - sa) * n_a + (c_b - sb) * n_b) / den;
                        if tt > 0.0 && (n_a.hypot(n_b) > 0.5) {
                            end = (sa + da * tt, sb + db * tt);
                        }
                    }
                }
                let _ = write!(
                    svg,
                    r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{col}" stroke-width="1.5" stroke-dasharray="5 3"/>"#,
                    v.x(sa),
                    v.y(sb),
                    v.x(end.0),
                    v.y(end.1)
                );
            }
        }
    }
    for o in &scene.occluders {
        for sh in &o.shapes {
            shape_outline(svg, v, pr, sh);
        }
    }
    let mut placed: Vec<(f64, f64)> = Vec::new();
    for (k, (_, src)) in scene.enabled_sources().enumerate() {
        let col = OKABE_ITO[k % OKABE_ITO.len()];
        let (a, b) = pr.map(src.position_m);
        let inside = a >= v.a.0 && a <= v.a.1 && b >= v.b.0 && b <= v.b.1;
        let (x, y) = (v.x(a.clamp(v.a.0, v.a.1)), v.y(b.clamp(v.b.0, v.b.1)));
        let r = (src.emitter.bounding_radius_m() * v.scale()).max(7.0);
        let mut label = src.label.clone();
        if inside {
            let _ = write!(
                svg,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{}" stroke="{col}" stroke-width="3"/>"#,
                source_swatch(src.colour)
            );
        } else {
            let _ = write!(
                svg,
                r#"<rect x="{:.1}" y="{:.1}" width="14" height="14" fill="{}" stroke="{col}" stroke-width="3" transform="rotate(45 {x:.1} {y:.1})"/>"#,
                x - 7.0,
                y - 7.0,
                source_swatch(src.colour)
            );
            label = format!("{label} (off view at {}, {})", fmt_num(a), fmt_num(b));
        }
        // Stagger labels of sources that land on the same spot.
        let mut ly = y - 4.0;
        while placed
            .iter()
            .any(|&(px, py)| (px - x).abs() < 60.0 && (py - ly).abs() < 13.0)
        {
            ly += 14.0;
        }
        placed.push((x, ly));
        let lx = if x > v.x0 + v.w - 90.0 {
            x - r - 3.0
        } else {
            x + r + 3.0
        };
        let anchor = if x > v.x0 + v.w - 90.0 {
            "end"
        } else {
            "start"
        };
        let _ = write!(
            svg,
            r##"<text x="{lx:.1}" y="{ly:.1}" font-size="12" text-anchor="{anchor}" fill="#111" stroke="#fff" stroke-width="3" paint-order="stroke">{}</text>"##,
            esc(&label)
        );
    }
    let _ = write!(svg, "</g>");
}

fn bounds_of(scene: &Scene, pr: Projection) -> ((f64, f64), (f64, f64)) {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for s in &scene.surfaces {
        for (a, b) in [(-1.0, -1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] {
            pts.push(pr.map(s.from_uv(a * s.width_m / 2.0, b * s.height_m / 2.0)));
        }
    }
    for o in &scene.occluders {
        for sh in &o.shapes {
            let (c, r) = crate::occluder::bounding_sphere(sh);
            pts.push(pr.map(c - DVec3::splat(r)));
            pts.push(pr.map(c + DVec3::splat(r)));
        }
    }
    if matches!(pr, Projection::Side) {
        pts.push((pts.first().map_or(0.0, |p| p.0), 0.0));
    }
    let bb = |pts: &[(f64, f64)]| {
        (
            pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
            pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
            pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
            pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
        )
    };
    // Sources within 4 m of the stage widen the view; farther ones (a
    // follow-spot at the back of the hall) are drawn at its edge.
    let (a0, a1, b0, b1) = bb(&pts);
    for (_, s) in scene.enabled_sources() {
        let (a, b) = pr.map(s.position_m);
        if a > a0 - 4.0 && a < a1 + 4.0 && b > b0 - 4.0 && b < b1 + 4.0 {
            pts.push((a, b));
        }
    }
    let (a0, a1, b0, b1) = bb(&pts);
    ((a0 - 0.5, a1 + 0.5), (b0 - 0.5, b1 + 0.5))
}

/// The wall image with per-source shadow outlines (v = 0.5) and a metre
/// grid. Returns the SVG fragment. `png` is the surface's display PNG
/// ([`crate::encode::surface_png`]), embedded as it is.
#[allow(clippy::too_many_arguments)]
fn surface_panel(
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

fn axis_of(a: DVec3, c: DVec3) -> (&'static str, f64, f64) {
    match crate::scene::world_axis(a) {
        Some((k, sign)) => (crate::scene::AXIS_NAMES[k], c[k], sign),
        None => ("u", 0.0, 1.0),
    }
}

/// The brightness profile along the row through the largest shadow region
/// (or the middle row), with each source's visibility.
/// A panel's box on the page, SVG pixels.
#[derive(Clone, Copy)]
struct Rect {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

fn profile_panel(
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

fn verdict_panel(
    svg: &mut String,
    analysis: &Analysis,
    sa: &SurfaceAnalysis,
    x0: f64,
    y0: f64,
    w: f64,
) {
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">Is this one ideal point source (M1)?</text>"##,
        y0 - 8.0
    );
    let mut y = y0 + 10.0;
    for (name, v) in [
        ("physical (default)", &analysis.verdict.physical),
        (
            "note-v0.1 (the note's rules as written)",
            &analysis.verdict.note_v0_1,
        ),
    ] {
        let refuted = v.m1 == "refuted";
        let fill = if refuted { "#fde0d0" } else { "#d9f0d3" };
        let paths = if v.paths.is_empty() {
            "no falsification path holds".to_string()
        } else {
            format!("by: {}", v.paths.join(", ").replace('_', " "))
        };
        let _ = write!(
            svg,
            r##"<rect x="{x0:.1}" y="{y:.1}" width="{w:.1}" height="44" rx="6" fill="{fill}" stroke="#888"/><text x="{:.1}" y="{:.1}" font-size="13" font-weight="bold">{}: M1 {}</text><text x="{:.1}" y="{:.1}" font-size="12">{}</text>"##,
            x0 + 8.0,
            y + 18.0,
            esc(name),
            v.m1.to_uppercase(),
            x0 + 8.0,
            y + 35.0,
            esc(&paths)
        );
        y += 54.0;
    }
    let sh = &sa.shadows;
    let fmt = |x: Option<f64>| x.map_or("unbounded".to_string(), fmt_num);
    let lines = [
        format!(
            "shadows: {} region(s) from {}",
            sh.shadow_count,
            if sh.sources_casting_shadows.is_empty() {
                "no source".to_string()
            } else {
                sh.sources_casting_shadows.join(", ")
            }
        ),
        {
            let w: Vec<String> = sa
                .sources
                .iter()
                .filter_map(|s| {
                    s.penumbra_width.as_ref().map(|p| {
                        format!(
                            "{} {:.2} m (similar triangles: {:.2}–{:.2})",
                            s.label,
                            p.measured_mean_m,
                            p.predicted_band_m[0],
                            p.predicted_band_m[1]
                        )
                    })
                })
                .collect();
            if w.is_empty() {
                "penumbra: none (no extended source casts a shadow here)".to_string()
            } else {
                format!("penumbra width: {}", w.join("; "))
            }
        },
        format!(
            "colour mixing: {} ({:.2} m²)",
            if sa.colour_mixing.detected {
                "yes"
            } else {
                "no"
            },
            sa.colour_mixing.mixing_area_m2
        ),
        format!(
            "contrast: tonemapped max/min {}, lit/shadow {}, U0 = Emin/Eavg {}",
            fmt(sa.contrast.tonemapped_max_over_min),
            crate::report::lit_over_shadow_text(sa, fmt),
            fmt(sa.contrast.uniformity_u0)
        ),
        format!(
            "illuminance on \"{}\": Emin {}, Eavg {}, Emax {} {}",
            sa.surface,
            fmt_num(sa.illuminance.min),
            fmt_num(sa.illuminance.avg),
            fmt_num(sa.illuminance.max),
            sa.illuminance_unit
        ),
    ];
    for l in lines {
        let _ = write!(
            svg,
            r##"<text x="{x0:.1}" y="{:.1}" font-size="12">{}</text>"##,
            y + 12.0,
            esc(&l)
        );
        y += 18.0;
    }
    if sa.clipping.flagged {
        let _ = write!(
            svg,
            r##"<text x="{x0:.1}" y="{:.1}" font-size="12" fill="#b00">⚠ display saturates on {:.1} % of pixels: brightness differences there are hidden</text>"##,
            y + 12.0,
            sa.clipping.saturated_fraction * 100.0
        );
    }
}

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
    let png_of = |i: usize| -> std::borrow::Cow<'_, [u8]> {
        match pngs.get(i) {
            Some(p) => std::borrow::Cow::Borrowed(p.as_slice()),
            None => std::borrow::Cow::Owned(
                crate::encode::surface_png(&render.surfaces[i], scene.settings.exposure)
                    .unwrap_or_default(),
            ),
        }
    };
    let width = 1280.0;
    let extra = render.surfaces.len().saturating_sub(1);
    let height = 970.0 + 360.0 * extra as f64;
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
        surface_panel(&mut svg, scene, sr, &png_of(0), 60.0, 90.0, 640.0, 320.0);
        let ((a0, a1), (b0, b1)) = bounds_of(scene, Projection::Plan);
        let vp = View::fit(800.0, 90.0, 450.0, 330.0, (a0, a1), (b0, b1));
        stage_view(
            &mut svg,
            scene,
            &vp,
            Projection::Plan,
            "Plan (top view)",
            "x (m)",
            "z (m) → towards the wall",
        );
        let ((a0, a1), (b0, b1)) = bounds_of(scene, Projection::Side);
        let vs = View::fit(800.0, 545.0, 450.0, 300.0, (a0, a1), (b0, b1));
        stage_view(
            &mut svg,
            scene,
            &vs,
            Projection::Side,
            "Side elevation (from stage left)",
            "z (m) → towards the wall",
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
        verdict_panel(&mut svg, analysis, sa, 60.0, 752.0, 640.0);
    }
    for (i, (sr, _sa)) in render
        .surfaces
        .iter()
        .zip(&analysis.surfaces)
        .enumerate()
        .skip(1)
    {
        let y0 = 970.0 + 360.0 * (i - 1) as f64 + 20.0;
        surface_panel(&mut svg, scene, sr, &png_of(i), 60.0, y0, 640.0, 250.0);
    }
    svg.push_str("</svg>");
    svg
}
