//! Scenes that are valid but probably not what was meant: a light that
//! cannot reach a surface, a person standing half in the wall, a person
//! whose shadow falls beside every surface. `scaena check` and `scaena
//! render` print them (`--deny-warnings` makes them errors), the Lab
//! shows them.

use super::spans::Spans;
use super::{Emitter, Scene, Shape, Source, Surface, quoted};
use glam::DVec3;
use std::fmt;

/// What a warning is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// A source on the unlit side of a surface (behind it) sends it no
    /// light.
    SourceBehindSurface,
    /// A source below the floor (y < 0).
    SourceBelowFloor,
    /// An occluder that reaches through a surface (a person partly inside
    /// the wall).
    OccluderThroughSurface,
    /// An occluder whose shadow, from every enabled source, falls outside
    /// every surface.
    ShadowOffSurfaces,
    /// A colour temperature whose black body lies outside the sRGB gamut
    /// SCAENA renders in (below about 1910 K): its colour is rendered
    /// slightly off.
    ColourOutsideGamut,
}

/// A scene that is valid but probably wrong.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SceneWarning {
    pub kind: WarningKind,
    /// The field concerned: `source[1].position_m`, `occluder[0]`.
    pub field: String,
    /// The label of the source or occluder.
    pub label: String,
    /// What is probably wrong, in plain words.
    pub message: String,
}

impl SceneWarning {
    /// The warning as a command line prints it for a file:
    /// `scene.toml:24:14: source[1].position_m (label "key"): ...`.
    #[must_use]
    pub fn in_file(&self, origin: &str, spans: &Spans) -> String {
        match spans.position(&self.field) {
            Some((l, c)) => format!("{origin}:{l}:{c}: {self}"),
            None => format!("{origin}: {self}"),
        }
    }
}

impl fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (label {}): {}",
            self.field,
            quoted(&self.label),
            self.message
        )
    }
}

/// Sources × occluders × surfaces above which the shadow check is left out
/// (it projects every occluder from every source onto every surface).
pub const MAX_SHADOW_CHECKS: usize = 1 << 20;

/// The warnings of a resolved scene, in scene order (sources, then
/// occluders). Only enabled sources are considered.
#[must_use]
pub fn warnings(scene: &Scene) -> Vec<SceneWarning> {
    let mut out = Vec::new();
    for (i, s) in scene.enabled_sources() {
        // (Within 1e-4 of the locus, as SCAENA holds it everywhere, no
        // warning: from about 1900 K up.)
        if let Some(clip) = s
            .colour_temperature_k
            .and_then(crate::colour::planck::srgb_gamut_clip)
            .filter(|c| c.delta_xy() > 1.0e-4)
        {
            let [bx, by] = clip.black_body_xy;
            let [rx, ry] = clip.rendered_xy;
            out.push(SceneWarning {
                kind: WarningKind::ColourOutsideGamut,
                field: format!("source[{i}].colour.cct_k"),
                label: s.label.clone(),
                message: format!(
                    "a black body at {} K lies outside the sRGB primaries SCAENA renders in (below about 1910 K its blue is negative): blue is clipped to 0, so the light is rendered at x {rx:.4}, y {ry:.4} instead of the black body's x {bx:.4}, y {by:.4} (Δxy {:.4}); its luminance is kept",
                    super::num(s.colour_temperature_k.unwrap_or_default()),
                    clip.delta_xy()
                ),
            });
        }
        let warn = |kind, message| SceneWarning {
            kind,
            field: format!("source[{i}].position_m"),
            label: s.label.clone(),
            message,
        };
        if s.position_m.y < 0.0 {
            out.push(warn(
                WarningKind::SourceBelowFloor,
                format!(
                    "the source is {} m below the floor (y = {} m): it lights nothing above the floor",
                    super::num(-s.position_m.y),
                    super::num(s.position_m.y)
                ),
            ));
            continue;
        }
        for surf in &scene.surfaces {
            let d = surf.signed_distance_m(s.position_m);
            if d < 0.0 {
                out.push(warn(
                    WarningKind::SourceBehindSurface,
                    format!(
                        "the source is {} m behind surface {} (on the side its normal points away from): it sends that surface no light",
                        super::num(-d),
                        quoted(&surf.label)
                    ),
                ));
            }
        }
    }
    for (i, o) in scene.occluders.iter().enumerate() {
        let warn = |kind, message| SceneWarning {
            kind,
            field: format!("occluder[{i}]"),
            label: o.label.clone(),
            message,
        };
        for surf in &scene.surfaces {
            let depth = o
                .shapes
                .iter()
                .filter(|sh| overlaps_rect(surf, &aabb(sh)))
                .map(|sh| through(surf, sh))
                .fold(0.0_f64, f64::max);
            if depth > 1.0e-6 {
                out.push(warn(
                    WarningKind::OccluderThroughSurface,
                    format!(
                        "the {} is partly inside surface {}: it reaches {} m through it",
                        o.kind,
                        quoted(&surf.label),
                        super::num(round_mm(depth))
                    ),
                ));
            }
        }
    }
    let sources: Vec<&Source> = scene.enabled_sources().map(|(_, s)| s).collect();
    let checks = sources.len() * scene.occluders.len() * scene.surfaces.len();
    if checks <= MAX_SHADOW_CHECKS && !sources.is_empty() {
        for (i, o) in scene.occluders.iter().enumerate() {
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            for sh in &o.shapes {
                let (a, b) = aabb(sh);
                lo = lo.min(a);
                hi = hi.max(b);
            }
            let shadowed = sources.iter().any(|s| {
                scene
                    .surfaces
                    .iter()
                    .any(|surf| may_shadow(surf, s, (lo, hi)))
            });
            if !shadowed {
                out.push(SceneWarning {
                    kind: WarningKind::ShadowOffSurfaces,
                    field: format!("occluder[{i}]"),
                    label: o.label.clone(),
                    message: format!(
                        "the {}'s shadow falls outside every surface, from every source: it changes nothing in the image",
                        o.kind
                    ),
                });
            }
        }
    }
    out
}

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// The axis-aligned box around a solid.
fn aabb(sh: &Shape) -> (DVec3, DVec3) {
    match *sh {
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => (
            base_m - DVec3::new(radius_m, 0.0, radius_m),
            base_m + DVec3::new(radius_m, height_m, radius_m),
        ),
        Shape::Sphere { centre_m, radius_m } => (
            centre_m - DVec3::splat(radius_m),
            centre_m + DVec3::splat(radius_m),
        ),
        Shape::Box { min_m, max_m } => (min_m, max_m),
    }
}

fn corners((lo, hi): (DVec3, DVec3)) -> [DVec3; 8] {
    std::array::from_fn(|k| {
        DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// Whether the rectangle of `(u, v)` points overlaps the surface's.
fn rect_overlaps(surf: &Surface, (a0, b0): (f64, f64), (a1, b1): (f64, f64)) -> bool {
    let (w, h) = (surf.width_m / 2.0, surf.height_m / 2.0);
    a0 <= w && a1 >= -w && b0 <= h && b1 >= -h
}

/// Whether a box, seen straight along the surface's normal, overlaps it.
fn overlaps_rect(surf: &Surface, b: &(DVec3, DVec3)) -> bool {
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for c in corners(*b) {
        let (a, v) = surf.to_uv(c);
        lo = (lo.0.min(a), lo.1.min(v));
        hi = (hi.0.max(a), hi.1.max(v));
    }
    rect_overlaps(surf, lo, hi)
}

/// How far a solid that also has a part on the lit side reaches behind a
/// surface's plane (0 when it does not cross it).
fn through(surf: &Surface, sh: &Shape) -> f64 {
    let n = surf.normal;
    let (lo, hi) = match *sh {
        Shape::Sphere { centre_m, radius_m } => {
            let d = surf.signed_distance_m(centre_m);
            (d - radius_m, d + radius_m)
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let d0 = surf.signed_distance_m(base_m);
            let d1 = d0 + height_m * n.y;
            let side = radius_m * (n.x * n.x + n.z * n.z).sqrt();
            (d0.min(d1) - side, d0.max(d1) + side)
        }
        Shape::Box { min_m, max_m } => {
            let c = surf.signed_distance_m((min_m + max_m) / 2.0);
            let e = ((max_m - min_m) / 2.0 * n.abs()).element_sum();
            (c - e, c + e)
        }
    };
    if lo < 0.0 && hi > 0.0 { -lo } else { 0.0 }
}

/// Whether a box may cast a shadow on a surface from a source: its
/// central projection from the source (from its centre and the ends of its
/// extent, for soft sources and panels) onto the plane, a superset of the
/// shadow, overlaps the surface.
fn may_shadow(surf: &Surface, s: &Source, b: (DVec3, DVec3)) -> bool {
    let r = match s.emitter {
        Emitter::Point => 0.0,
        _ => s.emitter.bounding_radius_m(),
    };
    let mut points = vec![s.position_m];
    if r > 0.0 {
        for a in [DVec3::X, DVec3::Y, DVec3::Z] {
            points.push(s.position_m + r * a);
            points.push(s.position_m - r * a);
        }
    }
    points.iter().any(|&p| {
        let ds = surf.signed_distance_m(p);
        if ds <= 0.0 {
            return false;
        }
        let cs = corners(b);
        let dc = cs.map(|c| surf.signed_distance_m(c));
        if dc.iter().all(|&d| d <= 0.0) || dc.iter().all(|&d| d >= ds) {
            // Behind the plane, or behind the source: no shadow.
            return false;
        }
        if dc.iter().any(|&d| d >= ds) {
            // Part of it beside or behind the source: the shadow has no
            // bound; assume it reaches the surface.
            return true;
        }
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for (c, d) in cs.iter().zip(dc) {
            let x = p + (ds / (ds - d)) * (*c - p);
            let (a, v) = surf.to_uv(x);
            lo = (lo.0.min(a), lo.1.min(v));
            hi = (hi.0.max(a), hi.1.max(v));
        }
        rect_overlaps(surf, lo, hi)
    })
}
