//! Step 2 of the fast method: proved verdicts. A clearance bound of a
//! segment from a solid (its least signed distance; for a vertical
//! cylinder its radial and axial margins, [`clearance`]) decides a line of
//! sight — or, widened by t·R, the whole cone from a pixel to the source
//! ([`pixel_cone`], [`classify`] for boxes) — when it clears a margin m
//! far above any rounding. The clearance is 1-Lipschitz, so a verdict
//! holds while the lines of sight move less than its room: [`certify`]
//! turns a bound into a certificate ([`Cert`]) with the displacement
//! thresholds at which it expires.
//!
//! **Invariant:** every `Clear`/`Blocked` verdict and every certificate
//! that still holds agrees with the exact test
//! ([`crate::occluder::segment_hits_shape`]) on every line of sight it
//! covers. **Tests:** `tests.rs` — `certified_verdicts_survive_displacements`,
//! `cone_verdicts_hold_for_every_subsource`.

use super::solids::Solid;
use crate::occluder::segment_hits_shape;
use crate::scene::Shape;
use glam::DVec3;

/// Squared distance from `c` to the segment from `a` to `b`.
pub(super) fn dist2_point_segment(c: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((c - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + t * ab - c).length_squared()
}

/// What a cone of lines of sight (from a point to every point of a ball)
/// does with one solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Cone {
    /// Every line of sight certainly misses the solid.
    Clear,
    /// Every line of sight certainly passes through it.
    Blocked,
    /// Neither is certain: test each line of sight exactly.
    Undecided,
}

/// The solid grown by `d` on every side (a superset of its Minkowski sum
/// with a ball of radius d).
pub(super) fn inflate(shape: &Shape, d: f64) -> Shape {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => Shape::Sphere {
            centre_m,
            radius_m: radius_m + d,
        },
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => Shape::Cylinder {
            base_m: base_m - DVec3::new(0.0, d, 0.0),
            radius_m: radius_m + d,
            height_m: height_m + 2.0 * d,
        },
        Shape::Box { min_m, max_m } => Shape::Box {
            min_m: min_m - DVec3::splat(d),
            max_m: max_m + DVec3::splat(d),
        },
    }
}

/// How deep `x` lies inside the solid: the radius of the largest ball
/// around x inside it (negative outside).
pub(super) fn depth(shape: &Shape, x: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => radius_m - (x - centre_m).length(),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let radial = radius_m - (x.x - base_m.x).hypot(x.z - base_m.z);
            radial.min(x.y - base_m.y).min(base_m.y + height_m - x.y)
        }
        Shape::Box { min_m, max_m } => {
            let a = x - min_m;
            let b = max_m - x;
            a.min(b).min_element()
        }
    }
}

/// A parameter t in [0, 1] where the segment p + t·d runs deep inside the
/// solid, if it enters it (a good guess; [`classify`] checks it).
pub(super) fn deep_param(shape: &Shape, p: DVec3, d: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, .. } => {
            let l2 = d.length_squared();
            if l2 > 0.0 {
                ((centre_m - p).dot(d) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            }
        }
        Shape::Cylinder {
            base_m, height_m, ..
        } => {
            // Where the y slab holds the segment...
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            if d.y != 0.0 {
                let t0 = (base_m.y - p.y) / d.y;
                let t1 = (base_m.y + height_m - p.y) / d.y;
                lo = lo.max(t0.min(t1));
                hi = hi.min(t0.max(t1));
            }
            if lo > hi {
                return 0.5;
            }
            // ... the closest approach to the axis.
            let a = d.x * d.x + d.z * d.z;
            let t = if a > 0.0 {
                -((p.x - base_m.x) * d.x + (p.z - base_m.z) * d.z) / a
            } else {
                0.5 * (lo + hi)
            };
            let mid = 0.5 * (lo + hi);
            // Pull towards the middle of the slab when the axis is far from it.
            let t = t.clamp(lo, hi);
            if (t - mid).abs() > 0.25 * (hi - lo) {
                0.5 * (t + mid)
            } else {
                t
            }
        }
        Shape::Box { min_m, max_m } => {
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for k in 0..3 {
                if d[k] != 0.0 {
                    let t0 = (min_m[k] - p[k]) / d[k];
                    let t1 = (max_m[k] - p[k]) / d[k];
                    lo = lo.max(t0.min(t1));
                    hi = hi.min(t0.max(t1));
                }
            }
            if lo > hi { 0.5 } else { 0.5 * (lo + hi) }
        }
    }
}

/// Classify the cone of segments from `p` to every point within `rad` of
/// `q` against one solid. `m` is a safety margin (metres) that dwarfs every
/// rounding error of the exact test and of this one, so that
/// [`Cone::Clear`] and [`Cone::Blocked`] agree with [`segment_hits_shape`]
/// on every segment of the cone.
///
/// A point of the segment p → q' (|q' − q| ≤ rad) at parameter t lies
/// within t·rad of the axis point p + t (q − p). Beyond t₁ (where the axis
/// projection of the solid ends, plus the margin) no segment point can be
/// in the solid; before it, the cone is at most ρ = t₁·rad wide. So: the
/// axis clear of the solid grown by ρ + 2m ⇒ Clear; an axis point at
/// parameter t that lies deeper than t·rad + m ⇒ Blocked.
pub(super) fn classify(so: &Solid, p: DVec3, q: DVec3, rad: f64, m: f64) -> Cone {
    let d = q - p;
    let l = d.length();
    if l.is_nan() || l <= rad + m {
        return Cone::Undecided;
    }
    let dir = d / l;
    // Farthest projection on the axis of a point of the solid (bounding
    // sphere and bounding box both bound it).
    let by_sphere = (so.centre - p).dot(dir) + so.radius;
    let by_box = ((so.lo + so.hi) * 0.5 - p).dot(dir) + ((so.hi - so.lo) * 0.5).dot(dir.abs());
    let proj_max = by_sphere.min(by_box) + m;
    let t1 = (proj_max / (l - rad)).clamp(0.0, 1.0);
    let rho = t1 * rad;
    let lim = so.radius + rho + 2.0 * m;
    if dist2_point_segment(so.centre, p, q) >= lim * lim {
        return Cone::Clear;
    }
    if !segment_hits_shape(&inflate(&so.shape, rho + 2.0 * m), p, q) {
        return Cone::Clear;
    }
    let t = deep_param(&so.shape, p, d);
    if depth(&so.shape, p + t * d) >= t * rad * (1.0 + 1.0e-9) + m {
        return Cone::Blocked;
    }
    Cone::Undecided
}

/// The verdict on the cone from `p` to every point within `rad` of `s`
/// against one solid: by the clearance bound of the axis widened by t·R
/// (`t1`: the far end of the solid's t-range), or for a box by
/// [`classify`]. (The walk's `classify_cone` keeps the bound's
/// certificate to reuse it along the strip.)
pub(super) fn pixel_cone(so: &Solid, t1: f64, p: DVec3, s: DVec3, rad: f64, m: f64) -> Cone {
    match clearance(&so.shape, p, s) {
        Some(b) => match certify(&b, t1 * rad, b.t * rad * (1.0 + 1.0e-9), m, 0.0, 0.0) {
            Some(c) if c.blocked => Cone::Blocked,
            Some(_) => Cone::Clear,
            None => Cone::Undecided,
        },
        None => classify(so, p, s, rad, m),
    }
}

/// What a clearance bound rests on (see [`Bounds`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    /// A sphere: `a` is the clearance G itself; any displacement moves it.
    Iso,
    /// A vertical cylinder's least radial margin `a` along the segment: the
    /// segment misses the cylinder if it is positive, at any height, so
    /// only horizontal displacements move it. `b`: the axial margin there.
    Radial,
    /// Its least axial margin `b` (the segment misses the slab if it is
    /// positive); `a`: the radial margin there.
    Axial,
    /// Both margins at one parameter between the two minima: the segment
    /// misses if both are positive (one of A, B falls and the other rises
    /// around that point, so one of them stays above its value at every
    /// parameter); the point is inside if both are negative.
    Pair,
}

/// Clearance bounds of a segment from a solid: signed margins at the
/// segment point of parameter `t` (a cylinder: radial A = ρ − r, axial
/// B = |y − y_c| − h/2, and sd ≥ max(A, B) with equality inside; a sphere:
/// the signed distance, in both), chosen as `kind` says.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bounds {
    pub(super) kind: Kind,
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) t: f64,
}

/// Clearance bounds of the segment p → q from a solid (None for boxes,
/// tested exactly). The clearance G, the least signed distance from a
/// point of the segment to the solid, is 1-Lipschitz: moving every point of
/// the segment by at most D changes it by at most D, which is what lets a
/// verdict be kept from one pixel to the next.
#[inline]
pub(super) fn clearance(shape: &Shape, p: DVec3, q: DVec3) -> Option<Bounds> {
    let d = q - p;
    match *shape {
        Shape::Sphere { centre_m, radius_m } => {
            let l2 = d.length_squared();
            let t = if l2 > 0.0 {
                ((centre_m - p).dot(d) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let g = (p + t * d - centre_m).length() - radius_m;
            Some(Bounds {
                kind: Kind::Iso,
                a: g,
                b: g,
                t,
            })
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let (ox, oz) = (p.x - base_m.x, p.z - base_m.z);
            let hh = 0.5 * height_m;
            let yc = base_m.y + hh;
            let fa = |t: f64| {
                let (x, z) = (ox + t * d.x, oz + t * d.z);
                (x * x + z * z).sqrt() - radius_m
            };
            let fb = |t: f64| (p.y + t * d.y - yc).abs() - hh;
            let alpha = d.x * d.x + d.z * d.z;
            let ta = if alpha > 0.0 {
                (-(ox * d.x + oz * d.z) / alpha).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a_ta, b_ta) = (fa(ta), fb(ta));
            if a_ta >= b_ta {
                // max(A, B) is least where A is.
                return Some(Bounds {
                    kind: Kind::Radial,
                    a: a_ta,
                    b: b_ta,
                    t: ta,
                });
            }
            let tb = if d.y != 0.0 {
                ((yc - p.y) / d.y).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a_tb, b_tb) = (fa(tb), fb(tb));
            if b_tb >= a_tb {
                return Some(Bounds {
                    kind: Kind::Axial,
                    a: a_tb,
                    b: b_tb,
                    t: tb,
                });
            }
            // Between ta and tb one of A, B rises while the other falls; B is
            // linear there, B = λt + μ'. Any τ between gives a valid pair;
            // take the crossing A = B (the deepest point, or the one farthest
            // out), i.e. radial(τ) = λτ + μ' + r.
            let (t_lo, t_hi) = if ta < tb { (ta, tb) } else { (tb, ta) };
            let sigma = if p.y + ta * d.y - yc >= 0.0 {
                1.0
            } else {
                -1.0
            };
            let lam = sigma * d.y;
            let mu = sigma * (p.y - yc) - hh + radius_m;
            let qa = alpha - lam * lam;
            let qb = ox * d.x + oz * d.z - lam * mu;
            let qc = ox * ox + oz * oz - mu * mu;
            let mid = 0.5 * (t_lo + t_hi);
            let tau = if qa.abs() > 1.0e-12 * (alpha + lam * lam) {
                let disc = (qb * qb - qa * qc).max(0.0).sqrt();
                let r1 = (-qb - disc) / qa;
                let r2 = (-qb + disc) / qa;
                if (t_lo..=t_hi).contains(&r1) {
                    r1
                } else if (t_lo..=t_hi).contains(&r2) {
                    r2
                } else {
                    mid
                }
            } else if qb != 0.0 {
                -qc / (2.0 * qb)
            } else {
                mid
            };
            let tau = if tau.is_finite() {
                tau.clamp(t_lo, t_hi)
            } else {
                mid
            };
            Some(Bounds {
                kind: Kind::Pair,
                a: fa(tau),
                b: fb(tau),
                t: tau,
            })
        }
        Shape::Box { .. } => None,
    }
}

/// Never expires.
pub(super) const FOREVER: f64 = f64::INFINITY;

/// A verdict that holds while the lines of sight have moved less than its
/// thresholds: `dx < t[0]`, `dy < t[1]` and `dx + dy < t[2]`, where dx and
/// dy bound the horizontal (xz) and vertical (y) displacement of the
/// segment points near the solid (see [`Walker`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Cert {
    pub(super) blocked: bool,
    pub(super) t: [f64; 3],
}

impl Cert {
    pub(super) const EXPIRED: Cert = Cert {
        blocked: false,
        t: [f64::NEG_INFINITY; 3],
    };

    #[inline]
    pub(super) fn holds(&self, dx: f64, dy: f64) -> bool {
        dx < self.t[0] && dy < self.t[1] && dx + dy < self.t[2]
    }
}

/// A certified verdict from clearance bounds, for segments that may lie
/// `ext_lo` (any of them) or `ext_hi` (at the bounded point) away from the
/// one bounded. `dx`, `dy`: current displacement sums of the solid.
#[inline]
pub(super) fn certify(
    b: &Bounds,
    ext_lo: f64,
    ext_hi: f64,
    m: f64,
    dx: f64,
    dy: f64,
) -> Option<Cert> {
    let (ca, cb) = (b.a - ext_lo - m, b.b - ext_lo - m);
    let (ia, ib) = (-(b.a + ext_hi) - m, -(b.b + ext_hi) - m);
    let (blocked, t) = match b.kind {
        Kind::Iso if ca > 0.0 => (false, [FOREVER, FOREVER, dx + dy + ca]),
        Kind::Iso if ia > 0.0 => (true, [FOREVER, FOREVER, dx + dy + ia]),
        Kind::Radial if ca > 0.0 => (false, [dx + ca, FOREVER, FOREVER]),
        Kind::Axial if cb > 0.0 => (false, [FOREVER, dy + cb, FOREVER]),
        Kind::Pair if ca > 0.0 && cb > 0.0 => (false, [dx + ca, dy + cb, FOREVER]),
        Kind::Radial | Kind::Axial | Kind::Pair if ia > 0.0 && ib > 0.0 => {
            (true, [dx + ia, dy + ib, FOREVER])
        }
        _ => return None,
    };
    Some(Cert { blocked, t })
}

pub(super) fn xz_y(v: DVec3) -> (f64, f64) {
    ((v.x * v.x + v.z * v.z).sqrt(), v.y.abs())
}
