//! The part of a soft disc that solids hide, in closed form: each solid's
//! image on the disc's plane, seen from the receiving point p, as a union
//! of convex pieces bounded by lines and ellipses ([`super::area`]), and
//! the union of all the pieces by inclusion and exclusion.
//!
//! Coordinates are the disc's own: q(a, b) = s + R (a e₁ + b e₂), the disc
//! is a² + b² ≤ 1, and d = q − p = d₀ + a R e₁ + b R e₂ is linear in (a, b).
//! A point of the plane is hidden when the segment p → q meets the solid;
//! for a solid wholly between p and the disc's plane, that is when the
//! line of sight does.
//!
//! - **Sphere** (centre c, radius r): the lines of sight within r of c,
//!   P = |d|² (|w|² − r²) − (d·w)² ≤ 0 (w = p − c): an ellipse.
//! - **Vertical cylinder, neither cap within reach** (every line of sight
//!   that passes within r of the axis does so between the caps): the
//!   wedge between the two vertical planes through p tangent to it, on the
//!   disc's plane the intersection W of two half-planes.
//! - **One cap within reach** (at height y_c): a line of sight is hidden
//!   when it enters the side below the cap (above, for the bottom cap) or
//!   crosses the cap disc. The entries below the cap are the part of W
//!   beyond the image of the cap's near arc; the crossings are the cap's
//!   image E (an ellipse: |h w + (y_c − p_y) d|² ≤ r² d_y², horizontally,
//!   h = d_y), which lies in W. The near arc and the chord T₁T₂ between
//!   its ends (where the generators of the tangent planes meet the cap)
//!   both lie in E, so the hidden part is W ∩ (H ∪ E), H the half-plane of
//!   the chord on the side of the generators below the cap: the pieces
//!   W ∩ H and E.
//!
//! Anything else (boxes, both caps within reach, a solid not wholly
//! between p and the disc, p inside a solid) has no closed form here:
//! [`pieces`] says so and the caller integrates along chords.
//!
//! [`behind`] proves a sphere hidden behind a cylinder from p (a head in
//! a body's top, seen from below the top): its pieces would lie inside
//! the cylinder's, so the caller leaves it out.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::area::{Conic, Prim, UNION_PIECES, UNIT_DISC, Union, area, conic};
use super::exact::Sight;
use crate::scene::Shape;
use glam::DVec3;

/// Most primitives in one piece.
const PIECE: usize = 3;

/// What fills a piece's unused places (never read: cheap to write, unlike
/// an ellipse).
const UNUSED: Prim = Prim::Half {
    n: [0.0, 0.0],
    c: 0.0,
};

/// A convex piece: the intersection of up to [`PIECE`] primitives.
#[derive(Debug, Clone, Copy)]
pub(super) struct Piece {
    prims: [Prim; PIECE],
    n: usize,
}

impl Piece {
    /// No primitive (a placeholder).
    pub(super) const EMPTY: Piece = Piece {
        prims: [UNUSED; PIECE],
        n: 0,
    };
    #[inline]
    pub(super) fn new(prims: &[Prim]) -> Piece {
        let mut p = Piece {
            prims: [UNUSED; PIECE],
            n: 0,
        };
        p.prims[..prims.len()].copy_from_slice(prims);
        p.n = prims.len();
        p
    }
    pub(super) fn prims(&self) -> &[Prim] {
        &self.prims[..self.n]
    }
}

/// A half-plane {q : k₀ + k · d(q) ≥ 0} for a 3D vector k, in disc
/// coordinates: `None` when it holds nowhere on the plane, `Some(None)`
/// when everywhere.
fn half(view: &Sight, k: DVec3, k0: f64) -> Option<Option<Prim>> {
    let d0 = view.s - view.p;
    let (ra, rb) = (view.ax, view.bx);
    let n = [-k.dot(ra), -k.dot(rb)];
    let c = k0 + k.dot(d0);
    let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
    if !(len.is_finite() && c.is_finite()) {
        return None;
    }
    if len <= 1.0e-12 * c.abs() {
        return if c >= 0.0 { Some(None) } else { None };
    }
    Some(Some(Prim::Half { n, c }))
}

/// Coefficients of (1, a, b, a², ab, b²) of Σ uᵢ·uᵢ − Σ vᵢ·vᵢ for linear
/// vector fields u = u₀ + a u₁ + b u₂ (and v): |u|² − |v|².
fn quadratic(u: [DVec3; 3], v: [DVec3; 3]) -> [f64; 6] {
    let f = |x: [DVec3; 3]| {
        [
            x[0].dot(x[0]),
            2.0 * x[0].dot(x[1]),
            2.0 * x[0].dot(x[2]),
            x[1].dot(x[1]),
            2.0 * x[1].dot(x[2]),
            x[2].dot(x[2]),
        ]
    };
    let (a, b) = (f(u), f(v));
    std::array::from_fn(|i| a[i] - b[i])
}

fn flat(v: DVec3) -> DVec3 {
    DVec3::new(v.x, 0.0, v.z)
}

/// Up to two pieces.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pieces {
    v: [Piece; 2],
    n: usize,
    /// A cylinder with a cap within reach: the pieces are W ∩ H (the
    /// chord's half-plane H its last primitive) and the cap's ellipse E,
    /// and the solid's hidden region is the convex W ∩ (H ∪ E).
    pub(super) capped: bool,
}

impl Pieces {
    #[inline]
    fn of(list: &[Piece]) -> Pieces {
        let mut p = Pieces {
            v: [Piece::EMPTY; 2],
            n: list.len(),
            capped: false,
        };
        p.v[..list.len()].copy_from_slice(list);
        p
    }
    pub(super) fn items(&self) -> &[Piece] {
        &self.v[..self.n]
    }
}

/// What a solid hides of the disc.
#[allow(clippy::large_enum_variant)]
pub(super) enum Hidden {
    /// These pieces (possibly none).
    Pieces(Pieces),
    /// No closed form.
    Unknown,
}

/// The pieces a solid hides (see the module docs).
#[inline(always)]
pub(super) fn pieces(shape: &Shape, view: &Sight) -> Hidden {
    let Sight {
        p,
        s,
        ax: ra,
        bx: rb,
        reach: big_r,
        spread: depth,
    } = *view;
    let d0 = s - p;
    let ds = d0.length();
    let dir = d0 / ds;
    let room = 1.0e-9 * (1.0 + ds);
    match *shape {
        Shape::Sphere { centre_m, radius_m } => {
            let w = p - centre_m;
            let k = w.length_squared() - radius_m * radius_m;
            let dc = (centre_m - p).dot(dir);
            if !(k > 0.0 && dc - radius_m > room && dc + radius_m < ds - depth - room) {
                return Hidden::Unknown;
            }
            // |d|² k − (d·w)² = |√k d|² − |(d·w) ŵ|².
            let sk = k.sqrt();
            let wl = w.length();
            let wh = w / wl;
            let u = [sk * d0, sk * ra, sk * rb];
            let v = [d0.dot(w) * wh, ra.dot(w) * wh, rb.dot(w) * wh];
            match conic(quadratic(u, v)) {
                Conic::Ellipse(e) => Hidden::Pieces(Pieces::of(&[Piece::new(&[e])])),
                Conic::Empty => Hidden::Pieces(Pieces::of(&[])),
                Conic::Other => Hidden::Unknown,
            }
        }
        Shape::Cylinder {
            base_m,
            radius_m: r,
            height_m,
        } => {
            let w = flat(p - base_m);
            let lh = w.length();
            if !(lh > r * (1.0 + 1.0e-9) + room) {
                return Hidden::Unknown;
            }
            let hs = flat(d0).length();
            if !(hs > big_r + room) {
                return Hidden::Unknown;
            }
            let fdir = flat(d0) / hs;
            let hc = flat(base_m - p).dot(fdir);
            let t_lo = (hc - r) / (hs + big_r);
            let t_hi = (hc + r) / (hs - big_r);
            if !(t_lo > 1.0e-9 && t_hi < 1.0 - 1.0e-9) {
                return Hidden::Unknown;
            }
            let (y0, y1) = (base_m.y, base_m.y + height_m);
            let ys =
                [t_lo, t_hi].map(|t| [s.y - big_r, s.y + big_r].map(|qy| p.y + t * (qy - p.y)));
            let y_min = ys.iter().flatten().copied().fold(f64::INFINITY, f64::min);
            let y_max = ys
                .iter()
                .flatten()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            if y_min > y1 + room || y_max < y0 - room {
                // Every line of sight near the axis passes over or under.
                return Hidden::Pieces(Pieces::of(&[]));
            }
            let top = y_max >= y1 - room;
            let bottom = y_min <= y0 + room;
            // The wedge: unit horizontal directions towards the axis, the
            // tangents at ±α, and their inner normals ν (ν·d ≥ 0 inside).
            let u = -w / lh;
            let perp = DVec3::new(u.z, 0.0, -u.x);
            let sin_a = r / lh;
            let cos_a = (1.0 - sin_a * sin_a).max(0.0).sqrt();
            let tangents = [cos_a * u + sin_a * perp, cos_a * u - sin_a * perp];
            let mut wedge = [UNUSED; 2];
            let mut nw = 0;
            for t in tangents {
                let nu = u - cos_a * t;
                let nu = nu / nu.length();
                match half(view, nu, 0.0) {
                    None => return Hidden::Pieces(Pieces::of(&[])),
                    Some(Some(h)) => {
                        wedge[nw] = h;
                        nw += 1;
                    }
                    Some(None) => {}
                }
            }
            let wedge = &wedge[..nw];
            if !top && !bottom {
                return Hidden::Pieces(Pieces::of(&[Piece::new(wedge)]));
            }
            if top && bottom {
                return Hidden::Unknown;
            }
            let yc = if top { y1 } else { y0 };
            let h = yc - p.y;
            if h.abs() <= 1.0e-6 * (1.0 + ds) {
                return Hidden::Unknown;
            }
            // The cap in front of p and before the plane.
            let cc = DVec3::new(base_m.x, yc, base_m.z);
            let dc = (cc - p).dot(dir);
            let spread = r * flat(dir).length();
            if !(dc - spread > room && dc + spread < ds - depth - room) {
                return Hidden::Unknown;
            }
            // The cap's image: |w d_y + h flat(d)|² − r² d_y² ≤ 0.
            let lin = |x: DVec3| w * x.y + h * flat(x);
            let yv = |x: DVec3| DVec3::new(r * x.y, 0.0, 0.0);
            let cap = quadratic([lin(d0), lin(ra), lin(rb)], [yv(d0), yv(ra), yv(rb)]);
            let e = match conic(cap) {
                Conic::Ellipse(e) => e,
                _ => return Hidden::Unknown,
            };
            // The chord's plane through p and the generators' points on
            // the cap; H on the side of the generators beyond the cap.
            let along = lh * cos_a;
            let g = tangents.map(|t| DVec3::new(p.x + along * t.x, yc, p.z + along * t.z) - p);
            let nh = g[0].cross(g[1]);
            let nh = nh / nh.length();
            let sigma = if top { -nh.y.signum() } else { nh.y.signum() };
            let mut first = [UNUSED; 3];
            first[..nw].copy_from_slice(wedge);
            let mut n1 = nw;
            match half(view, sigma * nh, 0.0) {
                None => n1 = usize::MAX,
                Some(Some(hp)) => {
                    first[n1] = hp;
                    n1 += 1;
                }
                Some(None) => {}
            }
            let cap = Piece::new(&[e]);
            Hidden::Pieces(if n1 != usize::MAX {
                let mut ps = Pieces::of(&[Piece::new(&first[..n1]), cap]);
                ps.capped = n1 > nw;
                ps
            } else {
                Pieces::of(&[cap])
            })
        }
        Shape::Box { .. } => Hidden::Unknown,
    }
}

/// Whether every line from p through the sphere `head` meets the vertical
/// cylinder `body` first (a head resting in a body's top, seen from below
/// its top): then the sphere hides nothing the cylinder does not, and is
/// left out (its pieces would lie inside the cylinder's, which changes
/// no bit of the union: `arrange.rs`).
///
/// With e the sphere's horizontal offset from the axis and a the
/// horizontal radius of its part above the top y₁ (δ above it), e + a < r:
/// a line from p (below y₁, outside the cylinder) to a point X of that
/// part rises, and enters the side at a point Y at least r − e − a before
/// X horizontally, so at least slope · (r − e − a) below X; the slope is
/// at least (y₁ − p_y) over the horizontal reach of X. Y below y₁ (and
/// above p_y ≥ y₀) is inside the side. A sphere wholly inside the
/// cylinder is behind it from everywhere outside.
pub(super) fn behind(head: &Shape, body: &Shape, p: DVec3) -> bool {
    let (
        Shape::Sphere {
            centre_m: c,
            radius_m: rho,
        },
        Shape::Cylinder {
            base_m,
            radius_m: r,
            height_m,
        },
    ) = (*head, *body)
    else {
        return false;
    };
    let (y0, y1) = (base_m.y, base_m.y + height_m);
    let e = flat(c - base_m).length();
    let ph = flat(p - base_m).length();
    if !(e + rho < r && c.y - rho > y0 && ph > r) {
        return false;
    }
    let delta = c.y + rho - y1;
    if delta < 0.0 {
        return true;
    }
    let a = if y1 >= c.y {
        (rho * rho - (y1 - c.y) * (y1 - c.y)).max(0.0).sqrt()
    } else {
        rho
    };
    let gap = r - e - a;
    let rise = y1 - p.y;
    gap > 0.0 && p.y >= y0 && rise > 0.0 && rise * gap > (1.0 + 1.0e-9) * delta * (ph + e + a)
}

/// Pieces of area at most this (of the unit disc's π) count as none, so
/// a solid that hides nothing changes nothing.
const NONE: f64 = 1.0e-12;

/// Whether the piece covers some of the unit disc (more than [`NONE`]).
fn covers_some(piece: &Piece) -> bool {
    let mut buf = [UNIT_DISC; 1 + PIECE];
    buf[1..=piece.n].copy_from_slice(piece.prims());
    // (NaN, an area too complex to hold, counts as covering: the union
    // then falls back.)
    !(area(&buf[..=piece.n]) <= NONE)
}

/// Moves the pieces that cover some of the disc to the front of `pieces`
/// (in their order) and returns how many there are.
pub(super) fn keep_covering(pieces: &mut [Piece]) -> usize {
    let mut n = 0;
    for i in 0..pieces.len() {
        if covers_some(&pieces[i]) {
            pieces[n] = pieces[i];
            n += 1;
        }
    }
    n
}

/// Most pieces that cover some of the disc [`hidden_area`] takes.
pub(super) const MAX_PIECES: usize = UNION_PIECES;

/// The area of the unit disc that the union of `pieces` covers, by
/// inclusion and exclusion over the pieces that cover some of it (more
/// than [`NONE`]); `None` when more than [`MAX_PIECES`] do.
pub(super) fn hidden_area(pieces: &[Piece]) -> Option<f64> {
    if pieces.len() <= UNION_PIECES
        && let Some(u) = Union::new(pieces.iter().map(Piece::prims))
    {
        if u.lost() {
            // (Decided below, from the pieces that cover some.)
            return hidden_area_of_covering(pieces);
        }
        return Some(u.covered(NONE));
    }
    hidden_area_of_covering(pieces)
}

/// [`hidden_area`] from the pieces that cover some of the disc.
fn hidden_area_of_covering(pieces: &[Piece]) -> Option<f64> {
    let kept: Vec<Piece> = pieces.iter().copied().filter(covers_some).collect();
    if kept.len() > MAX_PIECES {
        return None;
    }
    let u = Union::new(kept.iter().map(Piece::prims))?;
    if u.lost() {
        return None;
    }
    Some(u.covered(NONE))
}

#[cfg(test)]
mod tests {
    use super::super::exact::{Disc, closed_form, reference, visibility};
    use super::super::solids::Solid;
    use super::super::tally::NoCount;
    use crate::scene::Shape;
    use glam::DVec3;

    fn disc(p: DVec3, s: DVec3, radius: f64) -> Disc {
        Disc::facing(p, s, radius, (p - s).normalize())
    }

    fn person(x: f64, z: f64) -> Vec<Solid> {
        crate::occluder::note_person_at(x, z)
            .iter()
            .map(Solid::of)
            .collect()
    }

    /// Closed form against the fine chord reference at the points `ps`:
    /// (worst error, points in a penumbra, points in closed form).
    fn compare(solids: &[Solid], s: DVec3, radius: f64, ps: &[DVec3]) -> (f64, usize, usize) {
        let (mut worst, mut pen, mut closed) = (0.0f64, 0, 0);
        for &p in ps {
            let d = disc(p, s, radius);
            let shapes: Vec<(&Shape, (DVec3, f64))> = solids
                .iter()
                .map(|so| (&so.shape, (so.centre, so.radius)))
                .collect();
            let got = visibility(&d, shapes.iter().copied(), &mut NoCount);
            let want = reference(&d, &shapes);
            if want > 1e-3 && want < 1.0 - 1e-3 {
                pen += 1;
            }
            if closed_form(&d, &shapes) {
                closed += 1;
            }
            assert!(
                (got - want).abs() < 1.0e-3,
                "p {p}: closed form {got}, reference {want}"
            );
            worst = worst.max((got - want).abs());
        }
        (worst, pen, closed)
    }

    /// Wall points of note-b's penumbrae: a grid over the person's shadow.
    fn wall_points(x0: f64, x1: f64, y0: f64, y1: f64, n: usize) -> Vec<DVec3> {
        let mut ps = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let x = x0 + (x1 - x0) * (i as f64 + 0.37) / n as f64;
                let y = y0 + (y1 - y0) * (j as f64 + 0.61) / n as f64;
                ps.push(DVec3::new(x, y, 5.0));
            }
        }
        ps
    }

    #[test]
    fn note_b_penumbrae_match_the_fine_reference() {
        let solids = person(0.0, 2.5);
        // Key (0.3 m) and fill (0.6 m): the shadow's edges, shoulders and head.
        for (s, r, xs) in [
            (DVec3::new(-1.5, 2.8, 0.5), 0.15, (0.0, 2.6)),
            (DVec3::new(1.5, 2.0, 0.8), 0.3, (-2.8, 0.2)),
        ] {
            let ps = wall_points(xs.0, xs.1, 0.0, 3.0, 20);
            let (worst, pen, closed) = compare(&solids, s, r, &ps);
            assert!(pen > 30, "{pen} penumbra points");
            assert!(closed > ps.len() * 9 / 10, "{closed} of {}", ps.len());
            assert!(worst < 5.0e-4, "worst {worst}");
        }
    }

    #[test]
    fn a_head_behind_its_body_is_behind_it() {
        // Wherever `behind` says so, every segment from p to a point of
        // the head (its surface, the part above the body's top included)
        // meets the body; it says so on note-b's wall below about 1.5 m.
        use crate::occluder::segment_hits_shape;
        let [body, head] = crate::occluder::note_person_at(0.0, 2.5);
        let Shape::Sphere { centre_m, radius_m } = head else {
            unreachable!()
        };
        let (mut yes, mut no) = (0, 0);
        for i in 0..30 {
            for j in 0..30 {
                let p = DVec3::new(-2.0 + 4.0 * i as f64 / 29.0, 3.0 * j as f64 / 29.0, 5.0);
                if !super::behind(&head, &body, p) {
                    no += 1;
                    continue;
                }
                yes += 1;
                for k in 0..200 {
                    // Points of the sphere, denser near its top.
                    let z = 1.0 - 2.0 * ((k as f64 + 0.5) / 200.0).powi(3);
                    let phi = 2.399_963 * k as f64;
                    let rr = (1.0 - z * z).sqrt();
                    let x = centre_m + radius_m * DVec3::new(rr * phi.cos(), z, rr * phi.sin());
                    assert!(segment_hits_shape(&body, p, x), "p {p}, head point {x}");
                }
            }
        }
        assert!(yes > 400 && no > 100, "{yes} behind, {no} not");
        // Never for a sphere beside the body, or a point above its top.
        let beside = Shape::Sphere {
            centre_m: DVec3::new(0.3, 1.7, 2.5),
            radius_m: 0.12,
        };
        assert!(!super::behind(&beside, &body, DVec3::new(0.0, 0.5, 5.0)));
        assert!(!super::behind(&head, &body, DVec3::new(0.0, 2.5, 5.0)));
    }

    #[test]
    fn caps_from_above_and_below_and_overlaps_match_the_reference() {
        // A floor lit from above (the top cap seen from above), a hanging
        // cylinder lit from below (its bottom cap), two cylinders and a
        // sphere overlapping.
        let floor: Vec<DVec3> = (0..12)
            .flat_map(|i| {
                (0..12).map(move |j| DVec3::new(-1.0 + 0.18 * i as f64, 0.0, 1.5 + 0.15 * j as f64))
            })
            .collect();
        let (w, pen, closed) = compare(&person(0.0, 2.5), DVec3::new(0.4, 4.0, 3.5), 0.4, &floor);
        assert!(pen > 10 && closed > 80, "{pen} {closed}");
        assert!(w < 5.0e-4, "{w}");
        // A low light: wall points above the person see its top cap from above.
        let ps = wall_points(-1.0, 1.5, 1.2, 3.0, 12);
        let (w, pen, closed) = compare(&person(0.0, 2.5), DVec3::new(0.5, 1.0, 0.5), 0.3, &ps);
        assert!(pen > 10 && closed > 100, "{pen} {closed}");
        assert!(w < 5.0e-4, "{w}");
        let hanging = vec![Solid::of(&Shape::Cylinder {
            base_m: DVec3::new(0.2, 1.2, 2.5),
            radius_m: 0.2,
            height_m: 3.0,
        })];
        let ps = wall_points(-1.0, 1.5, 0.5, 3.0, 12);
        let (w, pen, closed) = compare(&hanging, DVec3::new(-0.5, 0.3, 0.5), 0.3, &ps);
        assert!(pen > 10 && closed > 100, "{pen} {closed}");
        assert!(w < 5.0e-4, "{w}");
        let crowd = vec![
            Solid::of(&Shape::Cylinder {
                base_m: DVec3::new(0.0, 0.0, 2.5),
                radius_m: 0.25,
                height_m: 1.5,
            }),
            Solid::of(&Shape::Cylinder {
                base_m: DVec3::new(0.3, 0.0, 2.8),
                radius_m: 0.2,
                height_m: 1.2,
            }),
            Solid::of(&Shape::Sphere {
                centre_m: DVec3::new(0.1, 1.5, 2.6),
                radius_m: 0.2,
            }),
        ];
        let ps = wall_points(-0.5, 2.0, 0.5, 2.5, 12);
        let (w, pen, _) = compare(&crowd, DVec3::new(-1.0, 2.5, 0.5), 0.4, &ps);
        assert!(pen > 10, "{pen}");
        assert!(w < 5.0e-4, "{w}");
    }
}
