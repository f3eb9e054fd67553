//! The plan and the side elevation: surfaces, people, sources and the rays
//! from each source past each person to the first surface.

use super::palette::source_styles;
use super::text::{esc, fmt_num};
use super::view::{Projection, View, axis_ticks, side_marks};
use crate::scene::{Scene, Shape, Source, Surface};
use glam::DVec3;
use std::fmt::Write;

pub(super) fn shape_outline(svg: &mut String, v: &View, pr: Projection, sh: &Shape) {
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

pub(super) fn surface_outline(
    svg: &mut String,
    v: &View,
    pr: Projection,
    s: &Surface,
    label: bool,
) {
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
pub(super) fn bounding_rays(
    s: DVec3,
    samples: &[DVec3],
    pr: Projection,
) -> Option<[(f64, f64); 2]> {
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

pub(super) fn stage_view(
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
    match pr {
        Projection::Plan => side_marks(svg, v, "← stage right (+x)", "stage left (−x) →"),
        Projection::Side => side_marks(svg, v, "← audience", "upstage →"),
    }
    if matches!(pr, Projection::Plan) {
        let _ = write!(
            svg,
            r##"<text class="audience" x="{:.1}" y="{:.1}" font-size="12" font-weight="bold" fill="#5a4a2a" text-anchor="middle">audience ↓</text>"##,
            v.x0 + v.w / 2.0,
            v.y0 + v.h + 43.0
        );
    }
    let styles = source_styles(scene);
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
    for (i, src) in scene.enabled_sources() {
        let col = &styles[i].ink;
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
    for (i, src) in scene.enabled_sources() {
        let col = &styles[i].ink;
        let fill = &styles[i].light;
        let (a, b) = pr.map(src.position_m);
        let inside = a >= v.a.0 && a <= v.a.1 && b >= v.b.0 && b <= v.b.1;
        let (x, y) = (v.x(a.clamp(v.a.0, v.a.1)), v.y(b.clamp(v.b.0, v.b.1)));
        let r = (src.emitter.bounding_radius_m() * v.scale()).max(7.0);
        let mut label = src.label.clone();
        if inside {
            let _ = write!(
                svg,
                r#"<circle class="source" data-source="{i}" cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{fill}" stroke="{col}" stroke-width="3"/>"#
            );
            c0_tick(svg, v, pr, src, i, (x, y, r), col);
        } else {
            let _ = write!(
                svg,
                r#"<rect class="source" data-source="{i}" x="{:.1}" y="{:.1}" width="14" height="14" fill="{fill}" stroke="{col}" stroke-width="3" transform="rotate(45 {x:.1} {y:.1})"/>"#,
                x - 7.0,
                y - 7.0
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
            r##"<text x="{lx:.1}" y="{ly:.1}" font-size="12" font-weight="bold" text-anchor="{anchor}" fill="{col}" stroke="#fff" stroke-width="3" paint-order="stroke">{}</text>"##,
            esc(&label)
        );
    }
    let _ = write!(svg, "</g>");
}

/// A short tick from a fixture's circle (centre `x`, `y`, radius `r`, px)
/// towards its C0 direction, the way the view sees it (foreshortened): the
/// C0 plane of an IES/EULUMDAT profile, the height of a panel. A C0 along
/// the line of sight (less than a sixth of it seen) shows no tick.
fn c0_tick(
    svg: &mut String,
    v: &View,
    pr: Projection,
    src: &Source,
    i: usize,
    (x, y, r): (f64, f64, f64),
    col: &str,
) {
    let Some(c0) = crate::source::c0_of(src) else {
        return;
    };
    let (a0, b0) = pr.map(src.position_m);
    let (a1, b1) = pr.map(src.position_m + c0);
    let (dx, dy) = (v.x(a1) - v.x(a0), v.y(b1) - v.y(b0));
    let seen = dx.hypot(dy) / v.scale();
    if seen < 1.0 / 6.0 {
        return;
    }
    let (ux, uy) = (dx / (seen * v.scale()), dy / (seen * v.scale()));
    let (start, end) = (r + 2.0, r + 2.0 + 16.0 * seen);
    let _ = write!(
        svg,
        r##"<line class="c0" data-source="{i}" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{col}" stroke-width="3" stroke-linecap="round"><title>C0 (the profile's or panel's up)</title></line><text class="c0" x="{:.1}" y="{:.1}" font-size="9" fill="{col}" text-anchor="middle" dominant-baseline="middle">C0</text>"##,
        x + ux * start,
        y + uy * start,
        x + ux * end,
        y + uy * end,
        x + ux * (end + 8.0),
        y + uy * (end + 8.0),
    );
}
