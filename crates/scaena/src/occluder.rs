//! Exact tests of a line of sight against the occluding solids (note §2.6:
//! "person blocks ray if line-of-sight passes through cylinder + head
//! sphere").
//!
//! A line of sight is the segment from a receiving point `p` to a point `q`
//! of a source. It is blocked when it passes through the *interior* of a
//! solid: the parameter interval where the segment is inside the solid must
//! overlap (0, 1) with positive length. Grazing contact (a tangent ray, a
//! receiving point on the solid's surface looking away from it) does not
//! block. No grid, no approximation.

use crate::scene::{Occluder, Shape};
use glam::DVec3;

/// Interval of the segment parameter t in which it is inside a solid.
type Interval = (f64, f64);

fn intersect(a: Interval, b: Interval) -> Interval {
    (a.0.max(b.0), a.1.min(b.1))
}

/// Length of overlap that counts as "passing through". Relative to the
/// segment parameter (0..1); far below any physical length on a stage.
const MIN_OVERLAP: f64 = 1.0e-9;

fn sphere_interval(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<Interval> {
    // |o + t d − c|² = r²
    let oc = o - c;
    let a = d.length_squared();
    if a == 0.0 {
        return None;
    }
    let b = oc.dot(d);
    let cc = oc.length_squared() - r * r;
    let disc = b * b - a * cc;
    if disc <= 0.0 {
        return None;
    }
    let s = disc.sqrt();
    Some(((-b - s) / a, (-b + s) / a))
}

fn cylinder_interval(o: DVec3, d: DVec3, base: DVec3, r: f64, h: f64) -> Option<Interval> {
    // Slab in y.
    let slab = if d.y.abs() < 1.0e-300 {
        if o.y > base.y && o.y < base.y + h {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            return None;
        }
    } else {
        let t0 = (base.y - o.y) / d.y;
        let t1 = (base.y + h - o.y) / d.y;
        (t0.min(t1), t0.max(t1))
    };
    // Infinite circle in xz.
    let (ox, oz) = (o.x - base.x, o.z - base.z);
    let a = d.x * d.x + d.z * d.z;
    let circ = if a < 1.0e-300 {
        if ox * ox + oz * oz < r * r {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            return None;
        }
    } else {
        let b = ox * d.x + oz * d.z;
        let c = ox * ox + oz * oz - r * r;
        let disc = b * b - a * c;
        if disc <= 0.0 {
            return None;
        }
        let s = disc.sqrt();
        ((-b - s) / a, (-b + s) / a)
    };
    Some(intersect(slab, circ))
}

fn box_interval(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<Interval> {
    let mut iv = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..3 {
        let (ok, dk, l, h) = (o[k], d[k], lo[k], hi[k]);
        if dk.abs() < 1.0e-300 {
            if ok <= l || ok >= h {
                return None;
            }
        } else {
            let t0 = (l - ok) / dk;
            let t1 = (h - ok) / dk;
            iv = intersect(iv, (t0.min(t1), t0.max(t1)));
        }
    }
    Some(iv)
}

/// Does the open segment from `p` to `q` pass through the interior of `shape`?
#[must_use]
pub fn segment_hits_shape(shape: &Shape, p: DVec3, q: DVec3) -> bool {
    hits(shape, p, q)
}

/// The parameter interval of the line `p + t d` inside the solid, if it
/// enters it (what [`hits`] and [`chord`] both start from; written into its
/// callers so the fast method's innermost loop pays no call).
#[inline(always)]
fn line_interval(shape: &Shape, p: DVec3, d: DVec3) -> Option<Interval> {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => sphere_interval(p, d, centre_m, radius_m),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => cylinder_interval(p, d, base_m, radius_m, height_m),
        Shape::Box { min_m, max_m } => box_interval(p, d, min_m, max_m),
    }
}

/// [`segment_hits_shape`] written into its caller: the same code, so the
/// same verdict, without a call (for the fast method's innermost loop; the
/// naive method keeps calling the function).
#[inline(always)]
#[must_use]
pub(crate) fn hits(shape: &Shape, p: DVec3, q: DVec3) -> bool {
    match line_interval(shape, p, q - p) {
        Some(iv) => {
            let (a, b) = intersect(iv, (0.0, 1.0));
            b - a > MIN_OVERLAP
        }
        None => false,
    }
}

/// The parameter interval (t0, t1) of the line p + t (q − p) inside the
/// solid, if it enters it at all (t may lie outside 0..1).
#[must_use]
pub fn chord(shape: &Shape, p: DVec3, q: DVec3) -> Option<(f64, f64)> {
    let iv = line_interval(shape, p, q - p)?;
    (iv.1 > iv.0 && iv.0.is_finite() && iv.1.is_finite()).then_some(iv)
}

/// Does the segment from `p` to `q` pass through any solid of any occluder?
#[must_use]
pub fn segment_blocked(occluders: &[Occluder], p: DVec3, q: DVec3) -> bool {
    occluders
        .iter()
        .any(|o| o.shapes.iter().any(|s| segment_hits_shape(s, p, q)))
}

/// Euclidean distance from `x` to the solid (0 inside it).
#[must_use]
pub fn distance_to_shape(shape: &Shape, x: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => ((x - centre_m).length() - radius_m).max(0.0),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let radial = ((x.x - base_m.x).hypot(x.z - base_m.z) - radius_m).max(0.0);
            let axial = (base_m.y - x.y).max(x.y - (base_m.y + height_m)).max(0.0);
            radial.hypot(axial)
        }
        Shape::Box { min_m, max_m } => {
            let d = (min_m - x).max(x - max_m).max(DVec3::ZERO);
            d.length()
        }
    }
}

/// A sphere (centre, radius) that holds the whole solid.
#[must_use]
pub fn bounding_sphere(shape: &Shape) -> (DVec3, f64) {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => (centre_m, radius_m),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => (
            base_m + DVec3::new(0.0, height_m / 2.0, 0.0),
            radius_m.hypot(height_m / 2.0),
        ),
        Shape::Box { min_m, max_m } => ((min_m + max_m) / 2.0, (max_m - min_m).length() / 2.0),
    }
}

/// Points on the surface of the solid, for projecting its silhouette
/// (reports and figures; not used for visibility).
#[must_use]
pub fn surface_samples(shape: &Shape, n: usize) -> Vec<DVec3> {
    let n = n.max(8);
    let mut out = Vec::new();
    match *shape {
        Shape::Sphere { centre_m, radius_m } => {
            let ga = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
            for i in 0..n {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let rr = (1.0 - z * z).max(0.0).sqrt();
                let phi = ga * i as f64;
                out.push(centre_m + radius_m * DVec3::new(rr * phi.cos(), z, rr * phi.sin()));
            }
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let rings = 9;
            let per = (n / rings).max(8);
            for k in 0..rings {
                let y = height_m * k as f64 / (rings - 1) as f64;
                for j in 0..per {
                    let a = std::f64::consts::TAU * j as f64 / per as f64;
                    out.push(base_m + DVec3::new(radius_m * a.cos(), y, radius_m * a.sin()));
                }
            }
        }
        Shape::Box { min_m, max_m } => {
            let m = 5;
            for i in 0..=m {
                for j in 0..=m {
                    for k in 0..=m {
                        let on_face = i == 0 || i == m || j == 0 || j == m || k == 0 || k == m;
                        if on_face {
                            let f = DVec3::new(i as f64, j as f64, k as f64) / m as f64;
                            out.push(min_m + (max_m - min_m) * f);
                        }
                    }
                }
            }
        }
    }
    out
}

/// The note's person standing at (x, 0, z): its body and head, for tests.
#[cfg(test)]
pub(crate) fn note_person_at(x: f64, z: f64) -> [Shape; 2] {
    [
        Shape::Cylinder {
            base_m: DVec3::new(x, 0.0, z),
            radius_m: 0.25,
            height_m: 1.8,
        },
        Shape::Sphere {
            centre_m: DVec3::new(x, 1.7, z),
            radius_m: 0.12,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn person() -> Vec<Shape> {
        note_person_at(0.0, 2.5).to_vec()
    }

    #[test]
    fn segment_through_body_is_blocked() {
        let body = &person()[0];
        assert!(segment_hits_shape(
            body,
            DVec3::new(0.0, 1.0, 5.0),
            DVec3::new(0.0, 1.0, 0.0)
        ));
        // Passing beside the body (x = 0.3 > r).
        assert!(!segment_hits_shape(
            body,
            DVec3::new(0.3, 1.0, 5.0),
            DVec3::new(0.3, 1.0, 0.0)
        ));
        // Above the cap.
        assert!(!segment_hits_shape(
            body,
            DVec3::new(0.0, 1.85, 5.0),
            DVec3::new(0.0, 1.85, 0.0)
        ));
        // Vertical segment through the caps.
        assert!(segment_hits_shape(
            body,
            DVec3::new(0.1, -1.0, 2.5),
            DVec3::new(0.1, 3.0, 2.5)
        ));
        // Segment that stops before the solid.
        assert!(!segment_hits_shape(
            body,
            DVec3::new(0.0, 1.0, 5.0),
            DVec3::new(0.0, 1.0, 2.8)
        ));
    }

    #[test]
    fn tangent_ray_does_not_block() {
        let s = Shape::Sphere {
            centre_m: DVec3::ZERO,
            radius_m: 1.0,
        };
        assert!(!segment_hits_shape(
            &s,
            DVec3::new(-5.0, 1.0, 0.0),
            DVec3::new(5.0, 1.0, 0.0)
        ));
        assert!(segment_hits_shape(
            &s,
            DVec3::new(-5.0, 0.999, 0.0),
            DVec3::new(5.0, 0.999, 0.0)
        ));
    }

    #[test]
    fn box_slabs() {
        let b = Shape::Box {
            min_m: DVec3::new(-1.0, 0.0, 2.0),
            max_m: DVec3::new(1.0, 1.0, 3.0),
        };
        assert!(segment_hits_shape(
            &b,
            DVec3::new(0.0, 0.5, 5.0),
            DVec3::new(0.0, 0.5, 0.0)
        ));
        assert!(!segment_hits_shape(
            &b,
            DVec3::new(0.0, 1.5, 5.0),
            DVec3::new(0.0, 1.5, 0.0)
        ));
        // Axis-parallel segment lying in a face plane does not pass through.
        assert!(!segment_hits_shape(
            &b,
            DVec3::new(0.0, 1.0, 5.0),
            DVec3::new(0.0, 1.0, 0.0)
        ));
    }

    #[test]
    fn distances() {
        let p = person();
        assert_eq!(distance_to_shape(&p[0], DVec3::new(0.0, 1.0, 2.5)), 0.0);
        assert!((distance_to_shape(&p[0], DVec3::new(1.25, 1.0, 2.5)) - 1.0).abs() < 1e-12);
        assert!((distance_to_shape(&p[0], DVec3::new(0.0, 2.8, 2.5)) - 1.0).abs() < 1e-12);
        assert!((distance_to_shape(&p[1], DVec3::new(0.0, 2.82, 2.5)) - 1.0).abs() < 1e-12);
    }
}
