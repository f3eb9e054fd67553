//! Where each source's shadow of each occluder falls, from the geometry
//! alone: the occluder's surface points are projected from the source
//! centre onto the receiving plane. This explains *why* a shadow is or is
//! not on the window (a back light between person and wall casts none; a
//! low source throws the shadow below the floor line ...).

use super::shadows::SourceShadows;
use crate::occluder::surface_samples;
use crate::scene::{Scene, Surface};
use glam::DVec3;
use serde::Serialize;

/// How a source's shadow of an occluder relates to a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Relation {
    /// The source is behind the surface's plane: it sends it no light.
    SourceBehindSurface,
    /// No ray from the source through the occluder reaches the plane: the
    /// occluder is not between them (e.g. a back light between person and
    /// wall).
    NotBetween,
    /// The shadow on the plane is bounded: see the footprint.
    Projects,
    /// Some rays through the occluder never reach the plane (they run
    /// parallel to it or away from it): the shadow is unbounded.
    Unbounded,
}

/// One source × occluder × surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShadowGeometry {
    /// The source's label (the results give `source_index` instead).
    #[serde(skip)]
    pub source: String,
    /// The occluder's label (the results give `occluder_index` instead).
    #[serde(skip)]
    pub occluder: String,
    /// Index in the scene's sources.
    pub source_index: usize,
    /// Index in the scene's occluders.
    pub occluder_index: usize,
    pub relation: Relation,
    /// Bounding box of the projected shadow on the plane, in the surface's
    /// own frame (u, v from its centre, see its `uv_frame`), m:
    /// [u_min, u_max, v_min, v_max].
    pub footprint_uv_m: Option<[f64; 4]>,
    /// Fraction of the projected shadow's area that lies in the window
    /// (convex hull of the projection, clipped to the window).
    pub fraction_in_window: Option<f64>,
    /// Shadow area that the render measured for this source, m².
    pub rendered_shadow_area_m2: f64,
    /// One sentence for people, with the labels in (not in the results).
    #[serde(skip)]
    pub explanation: String,
    /// The same sentence with `{source}`, `{occluder}` and `{surface}` in
    /// place of the labels (the results name each item once, at the top).
    pub explanation_template: String,
}

/// Placeholders of [`ShadowGeometry::explanation_template`].
const S: &str = "{source}";
const O: &str = "{occluder}";
const F: &str = "{surface}";

/// Put the labels into an explanation template, in one pass (a label that
/// itself reads like a placeholder stays as it is).
#[must_use]
pub fn fill_template(template: &str, source: &str, occluder: &str, surface: &str) -> String {
    let mut out = String::with_capacity(template.len() + 3 * 64);
    let mut rest = template;
    while let Some(i) = rest.find('{') {
        out.push_str(&rest[..i]);
        let tail = &rest[i..];
        let hit = [(S, source), (O, occluder), (F, surface)]
            .into_iter()
            .find(|(p, _)| tail.starts_with(p));
        match hit {
            Some((p, label)) => {
                out.push_str(label);
                rest = &tail[p.len()..];
            }
            None => {
                out.push('{');
                rest = &tail[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
#[must_use]
pub fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Area of a simple polygon (shoelace), absolute.
#[must_use]
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    if n < 3 {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

/// Clip a polygon to the rectangle [x0, x1] × [y0, y1] (Sutherland–Hodgman).
#[must_use]
pub fn clip_to_rect(poly: &[[f64; 2]], x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<[f64; 2]> {
    let mut out = poly.to_vec();
    let edges: [(usize, f64, bool); 4] =
        [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)];
    for (axis, lim, keep_greater) in edges {
        let inside = |p: &[f64; 2]| {
            if keep_greater {
                p[axis] >= lim
            } else {
                p[axis] <= lim
            }
        };
        let input = std::mem::take(&mut out);
        let n = input.len();
        for i in 0..n {
            let (cur, prev) = (input[i], input[(i + n - 1) % n]);
            let (ci, pi) = (inside(&cur), inside(&prev));
            if ci != pi {
                let t = (lim - prev[axis]) / (cur[axis] - prev[axis]);
                out.push([
                    prev[0] + t * (cur[0] - prev[0]),
                    prev[1] + t * (cur[1] - prev[1]),
                ]);
            }
            if ci {
                out.push(cur);
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// Name of a world axis that `a` runs along, its index and sign, if any.
fn axis_name(a: DVec3) -> Option<(&'static str, usize, f64)> {
    crate::scene::world_axis(a).map(|(k, sign)| (crate::scene::AXIS_NAMES[k], k, sign))
}

/// "x ∈ [a, b] m" for an in-plane interval along `axis`.
fn describe_range(surface: &Surface, axis: DVec3, lo: f64, hi: f64, fallback: &str) -> String {
    match axis_name(axis) {
        Some((n, k, sign)) => {
            let c = surface.centre_m[k];
            let (a, b) = (c + sign * lo, c + sign * hi);
            format!("{n} from {:.2} to {:.2} m", a.min(b), a.max(b))
        }
        None => format!("{fallback} from {lo:.2} to {hi:.2} m"),
    }
}

fn side_words(surface: &Surface, fp: [f64; 4]) -> Vec<&'static str> {
    let (hw, hh) = (surface.width_m / 2.0, surface.height_m / 2.0);
    let mut w = Vec::new();
    let flip_u = axis_name(surface.u).is_some_and(|(_, _, s)| s < 0.0);
    let (low_u, high_u) = if flip_u {
        ("right of", "left of")
    } else {
        ("left of", "right of")
    };
    if fp[1] <= -hw {
        w.push(low_u);
    }
    if fp[0] >= hw {
        w.push(high_u);
    }
    let vertical = axis_name(surface.v).is_some_and(|(_, k, _)| k == 1);
    if fp[3] <= -hh {
        w.push(if vertical { "below" } else { "in front of" });
    }
    if fp[2] >= hh {
        w.push(if vertical { "above" } else { "behind" });
    }
    w
}

/// Explain the shadows of every enabled source and occluder on `surface`.
#[must_use]
pub fn explain(scene: &Scene, surface: &Surface, per: &[SourceShadows]) -> Vec<ShadowGeometry> {
    let mut out = Vec::new();
    let (hw, hh) = (surface.width_m / 2.0, surface.height_m / 2.0);
    for ss in per {
        let src = &scene.sources[ss.source_index];
        let s = src.position_m;
        let push =
            |out: &mut Vec<ShadowGeometry>, mut g: ShadowGeometry, o: &crate::scene::Occluder| {
                g.explanation = fill_template(
                    &g.explanation_template,
                    &src.label,
                    &o.label,
                    &surface.label,
                );
                out.push(g);
            };
        for (oi, o) in scene.occluders.iter().enumerate() {
            let mut g = ShadowGeometry {
                source: src.label.clone(),
                occluder: o.label.clone(),
                source_index: ss.source_index,
                occluder_index: oi,
                relation: Relation::Projects,
                footprint_uv_m: None,
                fraction_in_window: None,
                rendered_shadow_area_m2: ss.shadow_area_m2,
                explanation: String::new(),
                explanation_template: String::new(),
            };
            let ds = surface.signed_distance_m(s);
            if ds <= 0.0 {
                g.relation = Relation::SourceBehindSurface;
                g.explanation_template = format!(
                    "\"{S}\" is behind the plane of \"{F}\", so it sends it no light and casts no shadow on it."
                );
                push(&mut out, g, o);
                continue;
            }
            let mut pts = Vec::new();
            let mut missing = 0;
            let samples: Vec<DVec3> = o
                .shapes
                .iter()
                .flat_map(|sh| surface_samples(sh, 400))
                .collect();
            for &q in &samples {
                let d = q - s;
                let dn = d.dot(surface.normal);
                // Plane: (x − c)·n = 0; x = s + t d; t = −ds / dn.
                if dn >= 0.0 {
                    missing += 1;
                    continue;
                }
                let t = -ds / dn;
                if t <= 1.0 {
                    // The occluder point lies beyond the plane.
                    missing += 1;
                    continue;
                }
                let (a, b) = surface.to_uv(s + t * d);
                pts.push([a, b]);
            }
            if pts.is_empty() {
                g.relation = Relation::NotBetween;
                g.explanation_template = format!(
                    "\"{O}\" is not between \"{S}\" and \"{F}\": no line of sight from the surface to this source passes through it, so it casts no shadow there."
                );
                push(&mut out, g, o);
                continue;
            }
            let fp = pts.iter().fold(
                [
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                ],
                |f, p| {
                    [
                        f[0].min(p[0]),
                        f[1].max(p[0]),
                        f[2].min(p[1]),
                        f[3].max(p[1]),
                    ]
                },
            );
            g.footprint_uv_m = Some(fp);
            let hull = convex_hull(pts);
            let full = polygon_area(&hull);
            let inside = polygon_area(&clip_to_rect(&hull, -hw, hw, -hh, hh));
            let frac = if full > 0.0 {
                (inside / full).clamp(0.0, 1.0)
            } else {
                0.0
            };
            g.fraction_in_window = Some(frac);
            let where_u = describe_range(surface, surface.u, fp[0], fp[1], "u");
            let where_v = describe_range(surface, surface.v, fp[2], fp[3], "v");
            let win_u = describe_range(surface, surface.u, -hw, hw, "u");
            let win_v = describe_range(surface, surface.v, -hh, hh, "v");
            let unb = if missing > 0 {
                Relation::Unbounded
            } else {
                Relation::Projects
            };
            g.relation = unb;
            let extent = if missing > 0 {
                " (and beyond: part of it never reaches the plane)"
            } else {
                ""
            };
            g.explanation_template = if frac <= 1e-6 {
                let sides = side_words(surface, fp);
                let side = if sides.is_empty() {
                    String::new()
                } else {
                    format!(" ({} it)", sides.join(" and "))
                };
                format!(
                    "The shadow of \"{O}\" from \"{S}\" falls on the plane of \"{F}\" at {where_u}, {where_v}{extent} — entirely outside the window ({win_u}, {win_v}){side}."
                )
            } else if frac >= 0.999 {
                format!(
                    "The shadow of \"{O}\" from \"{S}\" lies wholly in the window of \"{F}\": {where_u}, {where_v}."
                )
            } else {
                format!(
                    "The shadow of \"{O}\" from \"{S}\" falls on the plane of \"{F}\" at {where_u}, {where_v}{extent}; {:.0} % of it lies in the window ({win_u}, {win_v}).",
                    frac * 100.0
                )
            };
            push(&mut out, g, o);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_clip() {
        let sq = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0]];
        let h = convex_hull(sq);
        assert_eq!(h.len(), 4);
        assert!((polygon_area(&h) - 4.0).abs() < 1e-12);
        let c = clip_to_rect(&h, 1.0, 3.0, -1.0, 1.0);
        assert!((polygon_area(&c) - 1.0).abs() < 1e-12);
        assert!(clip_to_rect(&h, 5.0, 6.0, 5.0, 6.0).is_empty());
    }
}
