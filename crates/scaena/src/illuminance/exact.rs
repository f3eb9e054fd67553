//! The converged visibility of a soft disc (`sampling = "converged"`):
//! the fraction of the
//! disc that a receiving point sees, measured instead of counted over
//! sub-sources.
//!
//! **In closed form first** (`closed.rs`, `area.rs`): where every solid
//! that hides part of the disc is a sphere or a vertical cylinder wholly
//! between the point and the disc (with at most one cap within reach of
//! the lines of sight), each solid's image on the disc's plane is a union
//! of convex pieces bounded by lines and ellipses (a sphere: an ellipse; a
//! cylinder: the wedge of its tangent planes, and with a cap within reach
//! the wedge cut by the cap's chord, and the cap's ellipse). A sphere that
//! [`closed::behind`] proves hidden behind a cylinder from p (a head in a
//! body's top) adds nothing and is left out. Each solid's pieces make one
//! convex region (the lines of sight through a convex solid form a convex
//! cone), and the hidden area is the union of the solids' regions by
//! Green's theorem over their boundary segments (`regions.rs`: only
//! crossings between different solids' boundaries and the circle, exact
//! but for rounding and the roots of ellipse against ellipse, found by
//! Ferrari and polished by Newton). When one of its checks fails, the
//! union of all pieces by one walk along the boundaries of their
//! primitives (`arrange.rs`), and when that walk's checks fail, by
//! inclusion and exclusion (`area.rs`, the roots refined to 10⁻¹³). That
//! covers note-b's person (body, shoulders, head) from every wall and
//! floor point outside it. A solid without a closed form (a box,
//! a cylinder with both caps in reach, a solid around the point or beyond
//! the disc) that hides something sends the pixel to the chords below.
//!
//! **Along chords otherwise**, as follows.
//! The disc has centre s, radius R and the basis (e₁, e₂) facing the
//! point p; its points are q(a, b) = s + R (a e₁ + b e₂), a² + b² ≤ 1. The
//! visible fraction is
//!
//! ```text
//! v(p) = (1/π) ∫∫ 1[segment p → q(a, b) clear] da db
//!      = ∫₀¹ f(b(u)) du,     f(b) = the visible fraction of the chord at b,
//! ```
//!
//! where u = (area of the disc below the chord at b) / π, so that each
//! chord counts by the area it stands for (b(u) is tabulated once, at
//! 2¹³ + 1 points, by bisection on u(b) = ½ + (b √(1 − b²) + asin b) / π).
//!
//! **Along a chord, exactly.** A convex solid hides an interval of every
//! chord (the segments from p through a convex solid form a convex set).
//! Seen from p, the lines of sight that pass within r of a sphere's centre
//! (or of a vertical cylinder's axis, horizontally) are those where a
//! quadratic polynomial P(a, b) = L (W − r²) − D² is negative (L = |d|²,
//! D = d·w, d = q − p, w = p − c, as in `silhouette`); on a chord it is a
//! quadratic in a, whose roots bound the hidden part. When every point of
//! the solid lies between p and the disc (a cylinder: and no line of sight
//! within r of the axis can reach a cap), those roots *are* the ends of
//! the hidden interval. Otherwise (boxes, caps within reach, solids
//! around the disc) the roots bound it from outside (a box by its
//! bounding sphere), and the exact segment test of [`crate::occluder`]
//! finds its ends: both ends of the bound hidden ⇒ the whole bound is
//! hidden (convexity); else eight probes inside the bound and a bisection
//! of 24 steps at each change. The hidden intervals of all solids are
//! merged, so overlapping solids (a head on a body) count once.
//!
//! **Across chords, adaptively.** ∫₀¹ f du by adaptive Simpson: eight
//! panels, each halved while its two Simpson estimates differ by more
//! than 15 · 10⁻⁵ of its width, down to widths of 2⁻¹¹ (its quarter
//! points on the table's 2⁻¹³). A chord parallel to a straight shadow
//! edge (f jumps) is the worst case: the jump is then located within a
//! panel of 2⁻¹¹ of the area, an error below 2 · 10⁻⁴.
//! The known limit: a solid whose hidden part of the disc lies wholly
//! between two of the first 33 chords (narrower than 1/16 of the disc's
//! area across every chord) can be missed.
//!
//! The visibility is Σ w f / Σ w over the same panels in the same order,
//! so it is exactly 1 where nothing is hidden and exactly 0 where every
//! chord is hidden whole.
//!
//! **Invariant:** a pure function of (p, disc, solids), with no solid's
//! verdict taken from anything but its own hidden part: dropping a solid
//! that hides nothing of the disc changes no bit (its pieces have no area,
//! or its chords are whole, so neither the way taken nor the sums
//! change). So the fast method
//! may leave out the solids that its shadow rectangles and cone
//! certificates prove clear, and write 0 where a certificate proves the
//! disc hidden whole. **Tests:** `closed.rs`'s unit tests (against a fine chord reference
//! on note-b's penumbrae, caps seen from above and below, overlaps),
//! `area.rs`'s (closed forms), `tests/suite/converged_disc.rs` (closed forms:
//! the unoccluded disc, a half-plane edge → the circular segment, a sphere
//! between → the lens of two discs, sub-sources → ∞ towards it; fast ==
//! naive), and `tests/suite/fast_equals_naive.rs`.

use super::closed;
use super::regions::{self, Built, Region};
use super::tally::Tally;
use crate::occluder::hits;
use crate::scene::Shape;
use crate::source::orthonormal_basis;
use arrayvec::ArrayVec;
use glam::DVec3;
use std::sync::OnceLock;

/// Panels of the first pass: 2³.
const BASE_LEVEL: u32 = 3;
/// The finest panel: 2⁻¹³ of the disc's area.
const MAX_LEVEL: u32 = 13;
/// Simpson's tolerance per unit of area.
const TOL: f64 = 1.0e-5;
/// Probes inside a bound that needs the exact test.
const PROBES: usize = 8;
/// Bisection steps at each change found by the probes.
const BISECT: usize = 24;

/// b(u) at u = k / 2^MAX_LEVEL, k = 0..=2^MAX_LEVEL.
fn chord_table() -> &'static [f64] {
    static TABLE: OnceLock<Vec<f64>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let n = 1usize << MAX_LEVEL;
        let area =
            |b: f64| 0.5 + (b * (1.0 - b * b).max(0.0).sqrt() + b.asin()) / std::f64::consts::PI;
        (0..=n)
            .map(|k| {
                if k == 0 {
                    return -1.0;
                }
                if k == n {
                    return 1.0;
                }
                let u = k as f64 / n as f64;
                let (mut lo, mut hi) = (-1.0f64, 1.0f64);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if area(mid) < u {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            })
            .collect()
    })
}

/// One solid seen from the pixel: P(a, b) as coefficients of
/// (1, a, b, a², ab, b²), P ≤ 0 bounding the hidden part, and whether the
/// bound is the hidden part itself.
pub(super) struct Prep<'a> {
    pub(super) shape: &'a Shape,
    pub(super) c: [f64; 6],
    pub(super) exact: bool,
}

/// |d|² and d·w for d = d0 + a A + b B as coefficients, and P = L k − D².
fn poly(d0: DVec3, ax: DVec3, bx: DVec3, w: DVec3, k: f64) -> [f64; 6] {
    let l = [
        d0.dot(d0),
        2.0 * d0.dot(ax),
        2.0 * d0.dot(bx),
        ax.dot(ax),
        2.0 * ax.dot(bx),
        bx.dot(bx),
    ];
    let [g0, g1, g2] = [d0.dot(w), ax.dot(w), bx.dot(w)];
    let sq = [
        g0 * g0,
        2.0 * g0 * g1,
        2.0 * g0 * g2,
        g1 * g1,
        2.0 * g1 * g2,
        g2 * g2,
    ];
    std::array::from_fn(|j| l[j] * k - sq[j])
}

/// A bound that holds every line of sight (p inside the solid's bound).
const EVERYTHING: [f64; 6] = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0];

fn flat(v: DVec3) -> DVec3 {
    DVec3::new(v.x, 0.0, v.z)
}

/// An emitter's plane seen from one receiving point p: its points are
/// q(a, b) = s + a·ax + b·bx; every point is within `reach` of s, and its
/// depth along s − p is within `spread` of |s − p| (0 for a disc facing
/// p).
#[derive(Debug, Clone, Copy)]
pub(super) struct Sight {
    pub p: DVec3,
    pub s: DVec3,
    pub ax: DVec3,
    pub bx: DVec3,
    pub reach: f64,
    pub spread: f64,
}

impl Disc {
    /// The disc of centre s and this radius facing p, w the unit direction
    /// from s towards p (its basis from [`orthonormal_basis`]).
    pub(super) fn facing(p: DVec3, s: DVec3, radius: f64, w: DVec3) -> Disc {
        let (e1, e2) = orthonormal_basis(w);
        Disc {
            p,
            s,
            radius,
            e1,
            e2,
        }
    }
    pub(super) fn sight(&self) -> Sight {
        Sight {
            p: self.p,
            s: self.s,
            ax: self.radius * self.e1,
            bx: self.radius * self.e2,
            reach: self.radius,
            spread: 0.0,
        }
    }
}

impl<'a> Prep<'a> {
    /// p inside the solid's bound: the bound holds every line of sight
    /// ([`EVERYTHING`]), and the exact segment test decides.
    fn everything(shape: &'a Shape) -> Prep<'a> {
        Prep {
            shape,
            c: EVERYTHING,
            exact: false,
        }
    }
    pub(super) fn new(shape: &'a Shape, bound: (DVec3, f64), sight: &Sight) -> Prep<'a> {
        let Sight {
            p,
            s,
            ax,
            bx,
            reach: radius,
            spread,
        } = *sight;
        let d0 = s - p;
        let ds = d0.length();
        // Room for rounding in the geometric conditions.
        let room = 1.0e-9 * (1.0 + ds);
        match *shape {
            Shape::Sphere { centre_m, radius_m } => {
                let w = p - centre_m;
                let k = w.length_squared() - radius_m * radius_m;
                if k.is_nan() || k <= 0.0 {
                    return Prep::everything(shape);
                }
                // Depth along the line of sight to the disc's centre: every
                // disc point is at depth ds; the sphere between 0 and ds.
                let dc = (centre_m - p).dot(d0) / ds;
                let exact = dc - radius_m > room && dc + radius_m < ds - spread - room;
                Prep {
                    shape,
                    c: poly(d0, ax, bx, w, k),
                    exact,
                }
            }
            Shape::Cylinder {
                base_m,
                radius_m,
                height_m,
            } => {
                let w = flat(p - base_m);
                let k = w.length_squared() - radius_m * radius_m;
                if k.is_nan() || k <= 0.0 {
                    return Prep::everything(shape);
                }
                let c = poly(flat(d0), flat(ax), flat(bx), w, k);
                // Parameters of the points within r of the axis on any line
                // of sight, from horizontal depths; their heights, from the
                // corners of (t, q_y).
                let hs = flat(d0).length();
                let exact = hs > radius + room && {
                    let dir = flat(d0) / hs;
                    let hc = flat(base_m - p).dot(dir);
                    let t_lo = (hc - radius_m) / (hs + radius);
                    let t_hi = (hc + radius_m) / (hs - radius);
                    let (y0, y1) = (base_m.y, base_m.y + height_m);
                    t_lo > 1.0e-9
                        && t_hi < 1.0 - 1.0e-9
                        && [t_lo, t_hi].iter().all(|&t| {
                            [s.y - radius, s.y + radius].iter().all(|&qy| {
                                let y = p.y + t * (qy - p.y);
                                y > y0 + room && y < y1 - room
                            })
                        })
                };
                Prep { shape, c, exact }
            }
            Shape::Box { .. } => {
                let (centre, r) = bound;
                let w = p - centre;
                let k = w.length_squared() - r * r;
                if k.is_nan() || k <= 0.0 {
                    return Prep::everything(shape);
                }
                Prep {
                    shape,
                    c: poly(d0, ax, bx, w, k),
                    exact: false,
                }
            }
        }
    }
}

impl Prep<'_> {
    /// Appends to `out` the part of the chord at b (a ∈ [−h, h]) that the
    /// solid hides: the roots of its quadratic where they are exact, else
    /// the exact test inside them along `line()` = (p, the chord's point
    /// at a = 0, its step per unit of a). `bounds` is scratch.
    pub(super) fn chord_parts<T: Tally>(
        &self,
        b: f64,
        h: f64,
        line: impl FnOnce() -> (DVec3, DVec3, DVec3),
        bounds: &mut Vec<(f64, f64)>,
        out: &mut Vec<(f64, f64)>,
        tally: &mut T,
    ) {
        let c = &self.c;
        bounds.clear();
        nonpositive(
            c[3],
            c[1] + c[4] * b,
            c[0] + c[2] * b + c[5] * b * b,
            h,
            bounds,
        );
        if self.exact {
            out.extend_from_slice(bounds);
        } else {
            let line = line();
            for &iv in bounds.iter() {
                probe(self, line, iv, out, tally);
            }
        }
    }
}

/// Sorts intervals and merges those that overlap or touch, in place.
pub(super) fn merge(v: &mut Vec<(f64, f64)>) {
    v.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let mut m = 0;
    for k in 0..v.len() {
        let iv = v[k];
        if m > 0 && iv.0 <= v[m - 1].1 {
            v[m - 1].1 = v[m - 1].1.max(iv.1);
        } else {
            v[m] = iv;
            m += 1;
        }
    }
    v.truncate(m);
}

/// The disc seen from one receiving point.
#[derive(Debug, Clone, Copy)]
pub(super) struct Disc {
    pub p: DVec3,
    pub s: DVec3,
    pub radius: f64,
    pub e1: DVec3,
    pub e2: DVec3,
}

/// The parts of [−h, h] where α a² + β a + γ ≤ 0 (at most two).
pub(super) fn nonpositive(alpha: f64, beta: f64, gamma: f64, h: f64, out: &mut Vec<(f64, f64)>) {
    let mut push = |lo: f64, hi: f64| {
        let (lo, hi) = (lo.max(-h), hi.min(h));
        if lo <= hi {
            out.push((lo, hi));
        }
    };
    if alpha == 0.0 {
        if beta > 0.0 {
            push(-h, -gamma / beta);
        } else if beta < 0.0 {
            push(-gamma / beta, h);
        } else if gamma <= 0.0 {
            push(-h, h);
        }
        return;
    }
    let disc = beta * beta - 4.0 * alpha * gamma;
    if disc.is_nan() || disc < 0.0 {
        if alpha < 0.0 {
            push(-h, h);
        }
        return;
    }
    let q = -0.5 * (beta + disc.sqrt().copysign(beta));
    let (r1, r2) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        let (x, y) = (q / alpha, gamma / q);
        (x.min(y), x.max(y))
    };
    if alpha > 0.0 {
        push(r1, r2);
    } else {
        push(-h, r1);
        push(r2, h);
    }
}

/// The hidden part of the bound [lo, hi] of the chord at b, found with
/// the exact test (see the module docs); appended to `out`.
fn probe<T: Tally>(
    prep: &Prep,
    (p, base, step): (DVec3, DVec3, DVec3),
    (lo, hi): (f64, f64),
    out: &mut Vec<(f64, f64)>,
    tally: &mut T,
) {
    let mut hidden = |a: f64| {
        tally.segment();
        hits(prep.shape, p, base + a * step)
    };
    let nudge = 1.0e-9 * (hi - lo);
    let (a0, a1) = (lo + nudge, hi - nudge);
    let (h0, h1) = (hidden(a0), hidden(a1));
    if h0 && h1 {
        out.push((lo, hi));
        return;
    }
    // Probes: the two ends, and PROBES points between.
    let mut xs = [0.0f64; PROBES + 2];
    let mut hs = [false; PROBES + 2];
    xs[0] = a0;
    hs[0] = h0;
    xs[PROBES + 1] = a1;
    hs[PROBES + 1] = h1;
    for k in 0..PROBES {
        let x = lo + (hi - lo) * (k as f64 + 0.5) / PROBES as f64;
        xs[k + 1] = x;
        hs[k + 1] = hidden(x);
    }
    let Some(first) = hs.iter().position(|&x| x) else {
        return;
    };
    let last = hs.iter().rposition(|&x| x).unwrap_or(first);
    let mut edge = |clear: f64, hid: f64| {
        let (mut c, mut h) = (clear, hid);
        for _ in 0..BISECT {
            let mid = 0.5 * (c + h);
            if hidden(mid) {
                h = mid;
            } else {
                c = mid;
            }
        }
        0.5 * (c + h)
    };
    let from = if first == 0 {
        lo
    } else {
        edge(xs[first - 1], xs[first])
    };
    let to = if last == PROBES + 1 {
        hi
    } else {
        edge(xs[last + 1], xs[last])
    };
    if from <= to {
        out.push((from, to));
    }
}

/// Reused buffers of a chord: the bounds of one solid, the hidden parts.
type Buffers = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// The visible fraction of the chord at table index k.
fn chord<T: Tally>(preps: &[Prep], disc: &Disc, k: usize, sc: &mut Buffers, tally: &mut T) -> f64 {
    let b = chord_table()[k];
    let h = (1.0 - b * b).max(0.0).sqrt();
    let (bounds, hidden) = sc;
    hidden.clear();
    for prep in preps {
        let line = || {
            (
                disc.p,
                disc.s + (disc.radius * b) * disc.e2,
                disc.radius * disc.e1,
            )
        };
        prep.chord_parts(b, h, line, bounds, hidden, tally);
    }
    if hidden.is_empty() {
        return 1.0;
    }
    if h == 0.0 {
        return 0.0;
    }
    merge(hidden);
    let covered: f64 = hidden.iter().map(|&(lo, hi)| hi - lo).sum();
    ((2.0 * h - covered) / (2.0 * h)).clamp(0.0, 1.0)
}

/// The visible fraction of the disc seen from `disc.p`, against the
/// solids `shapes` (each with its bounding sphere): in closed form
/// (`closed.rs`) where every solid that hides part of the disc has one,
/// else along chords. Exactly 1 when none hides any of it, exactly 0 when
/// the disc is hidden whole.
pub(super) fn visibility<'s, T: Tally>(
    disc: &Disc,
    shapes: impl Iterator<Item = (&'s Shape, (DVec3, f64))> + Clone,
    tally: &mut T,
) -> f64 {
    let sight = disc.sight();
    let hidden_behind = |shape: &Shape| {
        matches!(shape, Shape::Sphere { .. })
            && shapes
                .clone()
                .any(|(body, _)| closed::behind(shape, body, disc.p))
    };
    // First the union of the solids' convex regions (`regions.rs`).
    let mut regions: ArrayVec<Region, { regions::MAX_REGIONS }> = ArrayVec::new();
    let mut as_regions = true;
    for (shape, bound) in shapes.clone() {
        if hidden_behind(shape) {
            continue;
        }
        match closed::pieces(shape, &sight) {
            closed::Hidden::Pieces(ps) => match Region::of(&ps) {
                Built::Nothing => {}
                Built::One(r) => {
                    if regions.try_push(r).is_err() {
                        as_regions = false;
                    }
                }
                Built::Unsupported => as_regions = false,
            },
            closed::Hidden::Unknown => {
                // A solid without a closed form that hides nothing leaves
                // every chord whole; one that hides something sends the
                // whole disc along chords.
                if chords(disc, std::iter::once((shape, bound)), tally) < 1.0 {
                    return chords(disc, shapes, tally);
                }
            }
        }
    }
    if as_regions && let Some(hidden) = regions::union_area(&regions) {
        let v = 1.0 - hidden / std::f64::consts::PI;
        return if v < 1.0e-9 { 0.0 } else { v.min(1.0) };
    }
    // Else the pieces' primitives. Room for more pieces than count; when
    // it is full, the pieces that cover nothing are dropped, and only more
    // than MAX_PIECES that do send the pixel to the chords (so that a
    // solid hiding nothing changes nothing).
    let mut all: ArrayVec<closed::Piece, { closed::MAX_PIECES + 2 }> = ArrayVec::new();
    for (shape, bound) in shapes.clone() {
        if hidden_behind(shape) {
            continue;
        }
        match closed::pieces(shape, &sight) {
            closed::Hidden::Pieces(ps) => {
                for pc in ps.items() {
                    if all.is_full() {
                        let kept = closed::keep_covering(&mut all);
                        all.truncate(kept);
                        if kept > closed::MAX_PIECES {
                            return chords(disc, shapes, tally);
                        }
                    }
                    all.push(*pc);
                }
            }
            closed::Hidden::Unknown => {
                // A solid without a closed form that hides nothing leaves
                // every chord whole; one that hides something sends the
                // whole disc along chords.
                if chords(disc, std::iter::once((shape, bound)), tally) < 1.0 {
                    return chords(disc, shapes, tally);
                }
            }
        }
    }
    if all.is_empty() {
        return 1.0;
    }
    let Some(hidden) = super::arrange::union_area(&all).or_else(|| closed::hidden_area(&all))
    else {
        return chords(disc, shapes, tally);
    };
    let v = 1.0 - hidden / std::f64::consts::PI;
    if v < 1.0e-9 { 0.0 } else { v.min(1.0) }
}

/// The visible fraction of the disc along chords (see the module docs).
fn chords<'s, T: Tally>(
    disc: &Disc,
    shapes: impl Iterator<Item = (&'s Shape, (DVec3, f64))>,
    tally: &mut T,
) -> f64 {
    let preps: Vec<Prep> = shapes
        .map(|(sh, bound)| Prep::new(sh, bound, &disc.sight()))
        .collect();
    if preps.is_empty() {
        return 1.0;
    }
    let mut sc = (Vec::new(), Vec::new());
    let n = 1usize << MAX_LEVEL;
    let panel = n >> BASE_LEVEL;
    let mut f = |k: usize, sc: &mut Buffers| chord(&preps, disc, k, sc, tally);
    let (mut vis, mut tot) = (0.0f64, 0.0f64);
    let mut stack: Vec<(usize, usize, f64, f64, f64)> = Vec::with_capacity(2 * MAX_LEVEL as usize);
    let mut f_lo = f(0, &mut sc);
    for i in 0..1usize << BASE_LEVEL {
        let (k0, k2) = (i * panel, (i + 1) * panel);
        let f_mid = f((k0 + k2) / 2, &mut sc);
        let f_hi = f(k2, &mut sc);
        stack.push((k0, k2, f_lo, f_mid, f_hi));
        while let Some((k0, k2, f0, f1, f2)) = stack.pop() {
            let k1 = (k0 + k2) / 2;
            let (ka, kb) = ((k0 + k1) / 2, (k1 + k2) / 2);
            let fa = f(ka, &mut sc);
            let fb = f(kb, &mut sc);
            let w = (k2 - k0) as f64 / n as f64;
            let s1 = w / 6.0 * (f0 + 4.0 * f1 + f2);
            let s2 = w / 12.0 * (f0 + 4.0 * fa + 2.0 * f1 + 4.0 * fb + f2);
            if (s2 - s1).abs() <= 15.0 * TOL * w || k2 - k0 <= 4 {
                vis += s2;
                tot += w / 12.0 * (1.0 + 4.0 * 1.0 + 2.0 * 1.0 + 4.0 * 1.0 + 1.0);
            } else {
                // Right half first, so the left one is done first.
                stack.push((k1, k2, f1, fb, f2));
                stack.push((k0, k1, f0, fa, f1));
            }
        }
        f_lo = f_hi;
    }
    (vis / tot).clamp(0.0, 1.0)
}

/// A reference for tests: the chords' visible fractions at every point of
/// the table, by the trapezoid rule on u (2¹³ panels of the disc's area),
/// for the solids given.
#[cfg(test)]
pub(super) fn reference(disc: &Disc, shapes: &[(&Shape, (DVec3, f64))]) -> f64 {
    let preps: Vec<Prep> = shapes
        .iter()
        .map(|&(sh, bound)| Prep::new(sh, bound, &disc.sight()))
        .collect();
    let mut sc = (Vec::new(), Vec::new());
    let n = 1usize << MAX_LEVEL;
    let mut tally = super::tally::NoCount;
    let mut sum = 0.0;
    for k in 0..=n {
        let w = if k == 0 || k == n { 0.5 } else { 1.0 };
        sum += w * chord(&preps, disc, k, &mut sc, &mut tally);
    }
    sum / n as f64
}

/// Which way [`visibility`] went, for tests: true when in closed form.
#[cfg(test)]
pub(super) fn closed_form(disc: &Disc, shapes: &[(&Shape, (DVec3, f64))]) -> bool {
    shapes
        .iter()
        .all(|(sh, _)| matches!(closed::pieces(sh, &disc.sight()), closed::Hidden::Pieces(_)))
}
