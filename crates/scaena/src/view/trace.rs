//! What a camera ray meets first: a receiving surface (from its lit side
//! or from behind) or an occluder's solid, with the outward normal there.
//!
//! The solids are intersected with the same exact interval arithmetic as
//! the lines of sight ([`crate::occluder::chord`]); a surface is its
//! rectangle. Surfaces stop camera rays but, as in the surface renders,
//! not light.

use crate::scene::{Scene, Shape};
use glam::DVec3;

/// What a ray met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// Surface index; `front` when the ray came from its lit side.
    Surface { index: usize, front: bool },
    /// Occluder index (a person, a box, ...).
    Occluder { index: usize },
}

/// The first thing along a ray.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Distance from the ray's origin, metres.
    pub t: f64,
    pub point: DVec3,
    /// Unit normal at the point, on the side the ray came from for a
    /// solid (outward); a surface's own normal for a surface.
    pub normal: DVec3,
    pub target: Target,
}

/// The outward unit normal of `shape` at a point `x` on it: the face the
/// point is nearest to.
#[must_use]
pub fn shape_normal(shape: &Shape, x: DVec3) -> DVec3 {
    match *shape {
        Shape::Sphere { centre_m, .. } => (x - centre_m).try_normalize().unwrap_or(DVec3::Y),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let (dx, dz) = (x.x - base_m.x, x.z - base_m.z);
            let rho = dx.hypot(dz);
            let side = (rho - radius_m).abs();
            let bottom = (x.y - base_m.y).abs();
            let top = (x.y - base_m.y - height_m).abs();
            if top <= side && top <= bottom {
                DVec3::Y
            } else if bottom <= side {
                DVec3::NEG_Y
            } else if rho > 0.0 {
                DVec3::new(dx / rho, 0.0, dz / rho)
            } else {
                DVec3::Y
            }
        }
        Shape::Box { min_m, max_m } => {
            let mut best = (f64::INFINITY, DVec3::Y);
            for k in 0..3 {
                for (face, sign) in [(min_m[k], -1.0), (max_m[k], 1.0)] {
                    let d = (x[k] - face).abs();
                    if d < best.0 {
                        let mut n = DVec3::ZERO;
                        n[k] = sign;
                        best = (d, n);
                    }
                }
            }
            best.1
        }
    }
}

/// The first surface or solid along the ray `o + t d` (d unit), t > 0.
#[must_use]
pub fn first_hit(scene: &Scene, o: DVec3, d: DVec3) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut keep = |h: Hit| {
        if best.is_none_or(|b| h.t < b.t) {
            best = Some(h);
        }
    };
    for (index, s) in scene.surfaces.iter().enumerate() {
        let dn = d.dot(s.normal);
        if dn == 0.0 {
            continue;
        }
        let t = (s.centre_m - o).dot(s.normal) / dn;
        if t.is_nan() || t <= 0.0 {
            continue;
        }
        let x = o + t * d;
        let (a, b) = s.to_uv(x);
        if a.abs() <= s.width_m / 2.0 && b.abs() <= s.height_m / 2.0 {
            keep(Hit {
                t,
                point: x,
                normal: s.normal,
                target: Target::Surface {
                    index,
                    front: dn < 0.0,
                },
            });
        }
    }
    for (index, oc) in scene.occluders.iter().enumerate() {
        for sh in &oc.shapes {
            if let Some((t0, _)) = crate::occluder::chord(sh, o, o + d)
                && t0 > 0.0
            {
                let x = o + t0 * d;
                keep(Hit {
                    t: t0,
                    point: x,
                    normal: shape_normal(sh, x),
                    target: Target::Occluder { index },
                });
            }
        }
    }
    best
}
