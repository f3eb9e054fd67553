//! The area of the unit disc that a union of convex pieces covers, by one
//! walk along the boundaries of the pieces' arrangement: the converged
//! disc's fast way (`exact.rs`), with [`super::closed::hidden_area`]'s
//! inclusion and exclusion as its fallback.
//!
//! The region is U = D ∩ (K₁ ∪ … ∪ Kₙ), D the unit disc and each piece K
//! an intersection of primitives ([`Prim`]: half-planes and ellipses).
//! Its area is Green's ½ ∮ x × dx along its boundary, which is made of
//!
//! - the arcs of the circle that lie in some piece, and
//! - the arcs of a piece's own boundary curves that lie in D, in the
//!   piece's other primitives, and in no other piece.
//!
//! **One walk per curve.** Every pair of curves is intersected once, in
//! closed form: a line against a line (a linear equation), a line against
//! an ellipse or the circle (ρ cos(φ − φ₀) = c′, no trigonometry: the
//! cosine and sine of φ₀ ± δ come from ρ and c′), an ellipse against an
//! ellipse or the circle (a quartic in t = tan(φ/2), solved by
//! [`kurbo::common::solve_quartic`], Orellana and De Michele's
//! algorithm, and polished by two Newton steps). Each crossing is an
//! event on both curves that flips one primitive's "inside" bit. Walking
//! a curve from a point in its longest gap between events (where the
//! primitives are evaluated once), the bits of every arc follow by
//! flipping, so no arc needs a test of its own. Angles are ordered by a
//! pseudo-angle of their cosine and sine; the only arc tangent is one
//! per run of counted arcs (for Green's φ term).
//!
//! **Checks, else the fallback.** Around a closed curve every bit must
//! come back to its start (an even number of crossings with every other
//! curve: a root missed or doubled by rounding breaks it); no evaluation
//! point may lie within 10⁻¹⁰ of a curve; more than [`MAX_PRIMS`]
//! primitives or [`MAX_PIECES`] pieces, or a sum outside [0, π], fail
//! too. Any failure returns `None` and the caller measures the union by
//! inclusion and exclusion (`area.rs`), exact but about ten times dearer.
//!
//! **Invariant:** a piece that covers none of the disc changes no bit.
//! Green's sum is taken over maximal runs of counted arcs, whose ends
//! are crossings that change what is counted, in the order of their
//! starts; a piece that covers nothing only adds crossings inside runs
//! or outside them. A piece outside the disc's bounding test, or a
//! half-plane that holds on the whole disc, is dropped before anything.
//! Nothing covered gives exactly 0. **Tests:** below (against `area.rs`
//! on random unions, closed forms) and `tests/suite/converged_disc.rs`.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::area::{Prim, cross, dot, trig};
use super::closed::Piece;
use std::cell::RefCell;
use std::f64::consts::{PI, TAU};

/// Most primitives (bits 1..=MAX_PRIMS; bit 0 is the disc).
pub(super) const MAX_PRIMS: usize = 30;
/// Most pieces.
pub(super) const MAX_PIECES: usize = 8;
/// Evaluation points closer than this to a curve are refused.
pub(super) const AMBIGUOUS: f64 = 1.0e-10;

/// A boundary curve.
#[derive(Debug, Clone, Copy)]
enum Curve {
    /// The line d ν + s t, s ∈ [−h, h] (its chord of the disc), of the
    /// half-plane ν·x ≤ d (|ν| = 1, the inside on the left of t).
    Line {
        nu: [f64; 2],
        d: f64,
        t: [f64; 2],
        h: f64,
    },
    /// The ellipse P ≤ 0 with boundary m + A cos φ + B sin φ
    /// (counter-clockwise); the circle is the unit one.
    Ellipse {
        p: [f64; 6],
        m: [f64; 2],
        a: [f64; 2],
        b: [f64; 2],
    },
}

const CIRCLE: Curve = Curve::Ellipse {
    p: [-1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
    m: [0.0, 0.0],
    a: [1.0, 0.0],
    b: [0.0, 1.0],
};

impl Curve {
    /// The signed test of the primitive (≤ 0 inside) at x, or `None`
    /// when x is within [`AMBIGUOUS`] of the boundary.
    #[inline]
    fn inside(&self, x: [f64; 2]) -> Option<bool> {
        match *self {
            Curve::Line { nu, d, .. } => line_side(nu, d, x),
            Curve::Ellipse { p, .. } => quadratic_side(&p, x),
        }
    }
}

/// Whether x is inside the half-plane ν·x ≤ d (|ν| = 1), or `None` when
/// it is within [`AMBIGUOUS`] of its line.
#[inline]
pub(super) fn line_side(nu: [f64; 2], d: f64, x: [f64; 2]) -> Option<bool> {
    let f = dot(nu, x) - d;
    (f.abs() > AMBIGUOUS).then_some(f < 0.0)
}

/// Whether x is inside P ≤ 0 (coefficients of 1, a, b, a², ab, b²), or
/// `None` when it is within [`AMBIGUOUS`] of the curve (to first order).
#[inline]
pub(super) fn quadratic_side(p: &[f64; 6], x: [f64; 2]) -> Option<bool> {
    let [c0, c1, c2, c3, c4, c5] = *p;
    let [a, b] = x;
    let f = c0 + c1 * a + c2 * b + c3 * a * a + c4 * a * b + c5 * b * b;
    let ga = c1 + 2.0 * c3 * a + c4 * b;
    let gb = c2 + c4 * a + 2.0 * c5 * b;
    (f * f > AMBIGUOUS * AMBIGUOUS * (ga * ga + gb * gb)).then_some(f < 0.0)
}

/// The line ν·x = d against the ellipse m + A cos φ + B sin φ: with φ₀
/// the direction of (ν·A, ν·B), ν·x ≤ d on the ellipse where
/// cos(φ − φ₀) ≤ g. `None` when ν·A = ν·B = 0 (or not finite); `crosses`
/// when the line meets the ellipse twice, at `at` = (cos φ, sin φ) for
/// φ₀ − δ and φ₀ + δ, cos δ = g.
#[derive(Debug, Clone, Copy)]
pub(super) struct LineCut {
    pub(super) g: f64,
    pub(super) crosses: bool,
    pub(super) at: [[f64; 2]; 2],
}

#[inline]
pub(super) fn line_cut(
    nu: [f64; 2],
    d: f64,
    m: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
) -> Option<LineCut> {
    let (al, be) = (dot(nu, a), dot(nu, b));
    let rho = (al * al + be * be).sqrt();
    let cc = d - dot(nu, m);
    if !(rho > 0.0 && cc.is_finite()) {
        return None;
    }
    let g = cc / rho;
    let crosses = cc.abs() < rho;
    let sg = (1.0 - g * g).max(0.0).sqrt();
    let (c0, s0) = (al / rho, be / rho);
    let at = [-1.0, 1.0].map(|sign: f64| unit([c0 * g - sign * s0 * sg, s0 * g + sign * c0 * sg]));
    Some(LineCut { g, crosses, at })
}

/// The parameter (cos φ, sin φ) of the point q on the ellipse
/// m + A cos φ + B sin φ (not finite when A × B = 0).
#[inline]
pub(super) fn parameter_of(m: [f64; 2], a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    let det = cross(a, b);
    let x = [q[0] - m[0], q[1] - m[1]];
    unit([cross(x, b) / det, cross(a, x) / det])
}

/// A point in the middle of the arc from u0 counter-clockwise to u1 over
/// `len` of the pseudo-angle ([`key`]; 2 is half a turn).
#[inline]
pub(super) fn middle(u0: [f64; 2], u1: [f64; 2], len: f64) -> [f64; 2] {
    let sum = [u0[0] + u1[0], u0[1] + u1[1]];
    let l = dot(sum, sum).sqrt();
    if l < 1.0e-3 {
        [-u0[1], u0[0]]
    } else if len < 2.0 {
        [sum[0] / l, sum[1] / l]
    } else {
        [-sum[0] / l, -sum[1] / l]
    }
}

/// The angle from u0 counter-clockwise to u1, over `len` of the
/// pseudo-angle (which settles 0 against 2π where rounding cannot).
#[inline]
pub(super) fn turn(u0: [f64; 2], u1: [f64; 2], len: f64) -> f64 {
    let mut dphi = cross(u0, u1).atan2(dot(u0, u1));
    if dphi < 0.0 {
        dphi += TAU;
    }
    if len < 1.0 && dphi > 1.5 * PI {
        dphi = 0.0;
    } else if len > 3.0 && dphi < 0.5 * PI {
        dphi += TAU;
    }
    dphi
}

/// Sorts by `place`, in place (the lists are short: insertion).
pub(super) fn sort_by_place<T: Copy>(v: &mut [T], place: impl Fn(&T) -> f64) {
    for i in 1..v.len() {
        let mut j = i;
        while j > 0 && place(&v[j - 1]) > place(&v[j]) {
            v.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// A crossing on a curve: its place (a pseudo-angle of (cos φ, sin φ) on
/// a closed curve, s on a line) and the primitive's bit it flips.
#[derive(Debug, Clone, Copy)]
struct Event {
    key: f64,
    cs: [f64; 2],
    bit: u32,
}

/// A pseudo-angle in [0, 4), increasing with φ ∈ [0, 2π).
#[inline]
pub(super) fn key(cs: [f64; 2]) -> f64 {
    if cs[1] >= 0.0 {
        1.0 - cs[0]
    } else {
        3.0 + cs[0]
    }
}

#[inline]
pub(super) fn unit(v: [f64; 2]) -> [f64; 2] {
    let k = 1.0 / (v[0] * v[0] + v[1] * v[1]).sqrt();
    [v[0] * k, v[1] * k]
}

impl Event {
    fn on_closed(cs: [f64; 2], bit: u32) -> Event {
        Event {
            key: key(cs),
            cs,
            bit,
        }
    }
    fn on_line(s: f64, bit: u32) -> Event {
        Event {
            key: s,
            cs: [0.0, 0.0],
            bit,
        }
    }
}

/// Reused between calls: the curves, their owners, their events.
#[derive(Default)]
struct Scratch {
    curves: Vec<Curve>,
    owner: Vec<usize>,
    events: Vec<Vec<Event>>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// The area of the unit disc covered by the union of `pieces`, or `None`
/// when a check fails (see the module docs).
pub(super) fn union_area(pieces: &[Piece]) -> Option<f64> {
    SCRATCH.with(|sc| {
        let mut sc = sc.borrow_mut();
        let Scratch {
            curves,
            owner,
            events,
        } = &mut *sc;
        union_in(pieces, curves, owner, events)
    })
}

fn union_in(
    pieces: &[Piece],
    curves: &mut Vec<Curve>,
    owner: &mut Vec<usize>,
    events: &mut Vec<Vec<Event>>,
) -> Option<f64> {
    // Curve 0 is the circle (bit 0); then the kept primitives.
    curves.clear();
    owner.clear();
    curves.push(CIRCLE);
    owner.push(usize::MAX);
    let mut masks = [0u32; MAX_PIECES];
    let mut np = 0;
    for (k, piece) in pieces.iter().enumerate() {
        // Two solids in one place: their pieces count once.
        if pieces[..k].iter().any(|q| q.prims() == piece.prims()) {
            continue;
        }
        let start = curves.len();
        let mut misses = false;
        let mut mask = 0u32;
        for prim in piece.prims() {
            let curve = match *prim {
                Prim::Half { n: nv, c } => {
                    let len = (nv[0] * nv[0] + nv[1] * nv[1]).sqrt();
                    let nu = [nv[0] / len, nv[1] / len];
                    let d = c / len;
                    if !d.is_finite() || !nu[0].is_finite() {
                        return None;
                    }
                    if d >= 1.0 {
                        // Holds on the whole disc.
                        continue;
                    }
                    if d <= -1.0 {
                        misses = true;
                        break;
                    }
                    Curve::Line {
                        nu,
                        d,
                        t: [-nu[1], nu[0]],
                        h: (1.0 - d * d).sqrt(),
                    }
                }
                Prim::Ellipse { p, m, a, b } => {
                    // Beyond the tangent perpendicular to the centre's
                    // direction (an ellipse centred on the disc meets it).
                    let far = dot(m, m).sqrt();
                    if !far.is_finite() {
                        return None;
                    }
                    if far > 0.0 {
                        let reach = support(a, b, [m[0] / far, m[1] / far]);
                        if !reach.is_finite() {
                            return None;
                        }
                        if far - reach >= 1.0 {
                            misses = true;
                            break;
                        }
                    }
                    Curve::Ellipse { p, m, a, b }
                }
            };
            if curves.len() > MAX_PRIMS {
                return None;
            }
            mask |= 1 << curves.len();
            curves.push(curve);
            owner.push(np);
        }
        if misses {
            curves.truncate(start);
            owner.truncate(start);
            continue;
        }
        if mask == 0 {
            // A piece that holds everywhere on the disc.
            return Some(PI);
        }
        if np == MAX_PIECES {
            return None;
        }
        masks[np] = mask;
        np += 1;
    }
    if np == 0 {
        return Some(0.0);
    }
    if np > 1 {
        np = drop_contained(curves, owner, &mut masks, np);
    }
    let masks = &masks[..np];
    let n = curves.len();
    if events.len() < n {
        events.resize_with(n, Vec::new);
    }
    for list in events.iter_mut().take(n) {
        list.clear();
    }
    for i in 0..n {
        for j in i + 1..n {
            crossings(curves, i, j, events)?;
        }
    }
    let mut total = 0.0;
    for (i, list) in events.iter_mut().enumerate().take(n) {
        sort_by_place(list, |e| e.key);
        total += walk(curves, owner, masks, i, list)?;
    }
    (total > -1.0e-9 && total < PI + 1.0e-9).then_some(total.clamp(0.0, PI))
}

/// The point m + A cos φ + B sin φ of an ellipse, from (cos φ, sin φ).
#[inline]
pub(super) fn on_ellipse(m: [f64; 2], a: [f64; 2], b: [f64; 2], cs: [f64; 2]) -> [f64; 2] {
    [
        m[0] + a[0] * cs[0] + b[0] * cs[1],
        m[1] + a[1] * cs[0] + b[1] * cs[1],
    ]
}

/// The half-width of the ellipse m + A cos φ + B sin φ along the unit u.
#[inline]
fn support(a: [f64; 2], b: [f64; 2], u: [f64; 2]) -> f64 {
    let (x, y) = (dot(u, a), dot(u, b));
    (x * x + y * y).sqrt()
}

/// Drops every piece that is one ellipse lying (with room) inside every
/// line of another piece made only of lines: on the disc it adds nothing
/// (and no bit: see the module docs). The curves, owners and masks are
/// renumbered; returns how many pieces are left.
fn drop_contained(
    curves: &mut Vec<Curve>,
    owner: &mut Vec<usize>,
    masks: &mut [u32; MAX_PIECES],
    np: usize,
) -> usize {
    let mut gone = 0u32;
    for k in 0..np {
        let mk = masks[k];
        if mk.count_ones() != 1 {
            continue;
        }
        let Curve::Ellipse { m, a, b, .. } = curves[mk.trailing_zeros() as usize] else {
            continue;
        };
        let inside = |j: usize| {
            let mut bits = masks[j];
            while bits != 0 {
                let c = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let Curve::Line { nu, d, .. } = curves[c] else {
                    return false;
                };
                if !(dot(nu, m) + support(a, b, nu) < d - 1.0e-9) {
                    return false;
                }
            }
            true
        };
        if (0..np).any(|j| j != k && gone & (1 << j) == 0 && inside(j)) {
            gone |= 1 << k;
        }
    }
    if gone == 0 {
        return np;
    }
    // Renumber.
    let mut map = [usize::MAX; MAX_PIECES];
    let mut left = 0;
    for (k, slot) in map.iter_mut().enumerate().take(np) {
        if gone & (1 << k) == 0 {
            *slot = left;
            left += 1;
        }
    }
    let mut w = 1;
    for r in 1..curves.len() {
        let nk = map[owner[r]];
        if nk != usize::MAX {
            curves[w] = curves[r];
            owner[w] = nk;
            w += 1;
        }
    }
    curves.truncate(w);
    owner.truncate(w);
    masks[..left].fill(0);
    for (c, &o) in owner.iter().enumerate().skip(1) {
        masks[o] |= 1 << c;
    }
    left
}

/// The crossings of curves i < j, pushed onto both curves' events.
fn crossings(curves: &[Curve], i: usize, j: usize, ev: &mut [Vec<Event>]) -> Option<()> {
    let (bi, bj) = (1u32 << i, 1u32 << j);
    match (curves[i], curves[j]) {
        (
            Curve::Line {
                nu: n1,
                d: d1,
                t: t1,
                h: h1,
            },
            Curve::Line {
                nu: n2,
                d: d2,
                t: t2,
                h: h2,
            },
        ) => {
            let den = dot(n2, t1);
            if den.abs() > 1.0e-15 {
                let s1 = (d2 - d1 * dot(n2, n1)) / den;
                let x = [d1 * n1[0] + s1 * t1[0], d1 * n1[1] + s1 * t1[1]];
                let s2 = dot(x, t2);
                if s1.abs() < h1 && s2.abs() < h2 {
                    ev[i].push(Event::on_line(s1, bj));
                    ev[j].push(Event::on_line(s2, bi));
                }
            }
        }
        (Curve::Line { nu, d, t, h }, Curve::Ellipse { m, a, b, .. })
        | (Curve::Ellipse { m, a, b, .. }, Curve::Line { nu, d, t, h }) => {
            let (li, ei, lbit, ebit) = if matches!(curves[i], Curve::Line { .. }) {
                (i, j, bi, bj)
            } else {
                (j, i, bj, bi)
            };
            let Some(cut) = line_cut(nu, d, m, a, b).filter(|c| c.crosses) else {
                return Some(());
            };
            for cs in cut.at {
                ev[ei].push(Event::on_closed(cs, lbit));
                if ei != 0 {
                    let s = dot(on_ellipse(m, a, b, cs), t);
                    if s.abs() < h {
                        ev[li].push(Event::on_line(s, ebit));
                    }
                }
            }
        }
        (Curve::Ellipse { m, a, b, .. }, Curve::Ellipse { p: pj, .. }) => {
            // On curve i, P_j(m + A cos φ + B sin φ) = 0.
            let k = trig(&pj, m, a, b);
            let Curve::Ellipse {
                m: mj,
                a: aj,
                b: bj_,
                ..
            } = curves[j]
            else {
                unreachable!()
            };
            let mut found = [[0.0; 2]; 4];
            let nf = quartic_roots(k, &mut found)?;
            for &cs in &found[..nf] {
                ev[i].push(Event::on_closed(cs, bj));
                let csj = parameter_of(mj, aj, bj_, on_ellipse(m, a, b, cs));
                if !(csj[0].is_finite() && csj[1].is_finite()) {
                    return None;
                }
                ev[j].push(Event::on_closed(csj, bi));
            }
        }
    }
    Some(())
}

/// g(φ) = k₀ + k₁ cos φ + k₂ sin φ + k₃ cos 2φ + k₄ sin 2φ times (1 + t²)²,
/// t = tan(φ/2): the coefficients of 1, t, …, t⁴.
#[inline]
fn in_tan_half(k: [f64; 5]) -> [f64; 5] {
    let [k0, k1, k2, k3, k4] = k;
    [
        k0 + k1 + k3,
        2.0 * k2 + 4.0 * k4,
        2.0 * k0 - 6.0 * k3,
        2.0 * k2 - 4.0 * k4,
        k0 - k1 + k3,
    ]
}

/// The roots φ of g(φ) = k₀ + k₁ cos φ + k₂ sin φ + k₃ cos 2φ + k₄ sin 2φ
/// as (cos φ, sin φ), in `out`; how many. t = tan(φ′/2) with φ = φ′ + r π/2,
/// r chosen so that g is largest where t is infinite.
pub(super) fn quartic_roots(k: [f64; 5], out: &mut [[f64; 2]; 4]) -> Option<usize> {
    let [k0, k1, k2, k3, k4] = k;
    // g at φ = π, 3π/2, 0, π/2: where t is infinite for r = 0, 1, 2, 3.
    let far = [k0 - k1 + k3, k0 - k2 - k3, k0 + k1 + k3, k0 + k2 - k3];
    let mut r = 0;
    for q in 1..4 {
        if far[q].abs() > far[r].abs() {
            r = q;
        }
    }
    let c = in_tan_half(match r {
        0 => k,
        1 => [k0, k2, -k1, -k3, -k4],
        2 => [k0, -k1, -k2, k3, k4],
        _ => [k0, -k2, k1, -k3, -k4],
    });
    // (All zero: the two curves are one.)
    if !c.iter().all(|x| x.is_finite()) || c.iter().all(|&x| x == 0.0) {
        return None;
    }
    let mut ts = [0.0f64; 4];
    let nt = match ferrari(c, &mut ts) {
        Some(k) => k,
        None => {
            let roots = kurbo::common::solve_quartic(c[0], c[1], c[2], c[3], c[4]);
            ts[..roots.len()].copy_from_slice(&roots);
            for t in &mut ts[..roots.len()] {
                *t = polish(&c, *t);
            }
            roots.len()
        }
    };
    for (o, &t) in out.iter_mut().zip(&ts[..nt]) {
        if !t.is_finite() {
            return None;
        }
        let w = 1.0 + t * t;
        let (c1, s1) = ((1.0 - t * t) / w, 2.0 * t / w);
        *o = match r {
            0 => [c1, s1],
            1 => [-s1, c1],
            2 => [-c1, -s1],
            _ => [s1, -c1],
        };
    }
    Some(nt)
}

/// Two Newton steps on the quartic c from t (a step is taken only when
/// it is small: a root's neighbourhood).
#[inline]
fn polish(c: &[f64; 5], mut t: f64) -> f64 {
    for _ in 0..2 {
        let v = (((c[4] * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0];
        let dv = ((4.0 * c[4] * t + 3.0 * c[3]) * t + 2.0 * c[2]) * t + c[1];
        if dv != 0.0 {
            let next = t - v / dv;
            if next.is_finite() && (next - t).abs() <= 1.0e-3 * (1.0 + t.abs()) {
                t = next;
            }
        }
    }
    t
}

/// The real roots of the quadratic x² + b x + c, stably.
#[inline]
fn monic_quadratic(b: f64, c: f64, out: &mut [f64; 4], n: &mut usize) {
    let disc = b * b - 4.0 * c;
    if !(disc >= 0.0) {
        return;
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    if q == 0.0 {
        out[*n] = 0.0;
        out[*n + 1] = 0.0;
    } else {
        out[*n] = q;
        out[*n + 1] = c / q;
    }
    *n += 2;
}

/// The largest real root of m³ + b m² + c m + d (d < 0: it is positive),
/// by Cardano or the trigonometric form, polished by Newton.
#[inline]
fn largest_cubic_root(b: f64, c: f64, d: f64) -> f64 {
    let p = c - b * b / 3.0;
    let q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
    let disc = 0.25 * q * q + p * p * p / 27.0;
    let z = if disc > 0.0 {
        let u = (-0.5 * q - disc.sqrt().copysign(q)).cbrt();
        if u == 0.0 { 0.0 } else { u - p / (3.0 * u) }
    } else {
        let k = (-p / 3.0).max(0.0).sqrt();
        let cos3 = if k > 0.0 {
            (-0.5 * q / (k * k * k)).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        2.0 * k * (cos3.acos() / 3.0).cos()
    };
    let mut m = z - b / 3.0;
    for _ in 0..2 {
        let v = ((m + b) * m + c) * m + d;
        let dv = (3.0 * m + 2.0 * b) * m + c;
        if dv != 0.0 {
            let next = m - v / dv;
            if next.is_finite() {
                m = next;
            }
        }
    }
    m
}

/// The real roots of c₀ + c₁ t + c₂ t² + c₃ t³ + c₄ t⁴ (c₄ the largest
/// coefficient's match, see [`quartic_roots`]) by Ferrari's factorisation
/// into two quadratics, each root polished by Newton; `None` when the
/// factorisation is ill-conditioned or a root fails its residual (the
/// caller then uses [`kurbo::common::solve_quartic`]).
fn ferrari(c: [f64; 5], out: &mut [f64; 4]) -> Option<usize> {
    let inv = 1.0 / c[4];
    let (a, b, cc, d) = (c[3] * inv, c[2] * inv, c[1] * inv, c[0] * inv);
    let a2 = a * a;
    let p = b - 0.375 * a2;
    let q = cc - 0.5 * a * b + 0.125 * a2 * a;
    let r = d - 0.25 * a * cc + 0.0625 * a2 * b - 0.011_718_75 * a2 * a2;
    if !(p.is_finite() && q.is_finite() && r.is_finite()) {
        return None;
    }
    let mut ys = [0.0f64; 4];
    let mut n = 0;
    let size = 1.0 + p.abs() + r.abs().sqrt();
    if q.abs() <= 1.0e-12 * size * size.sqrt() {
        // y⁴ + p y² + r: a quadratic in y².
        let mut zs = [0.0f64; 4];
        let mut nz = 0;
        monic_quadratic(p, r, &mut zs, &mut nz);
        for &z in &zs[..nz] {
            if z >= 0.0 {
                let y = z.sqrt();
                ys[n] = y;
                ys[n + 1] = -y;
                n += 2;
            }
        }
    } else {
        let m = largest_cubic_root(p, 0.25 * p * p - r, -0.125 * q * q);
        if !(m > 0.0) {
            return None;
        }
        let sq = (2.0 * m).sqrt();
        let k = 0.5 * q / sq;
        monic_quadratic(-sq, 0.5 * p + m + k, &mut ys, &mut n);
        monic_quadratic(sq, 0.5 * p + m - k, &mut ys, &mut n);
    }
    for (o, &y) in out.iter_mut().zip(&ys[..n]) {
        let t = polish(&c, y - 0.25 * a);
        let size = (((c[4].abs() * t.abs() + c[3].abs()) * t.abs() + c[2].abs()) * t.abs()
            + c[1].abs())
            * t.abs()
            + c[0].abs();
        let v = (((c[4] * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0];
        if !(v.abs() <= 1.0e-9 * size) {
            return None;
        }
        *o = t;
    }
    Some(n)
}

/// Whether an arc with the bits `s` is on the region's boundary, for
/// curve `i`.
#[inline]
fn counted(i: usize, s: u32, owner: &[usize], masks: &[u32], line: bool) -> bool {
    if i == 0 {
        // (A loop: clippy reads `any(|&m| s & m == m)` as a `contains`.)
        for &m in masks {
            if s & m == m {
                return true;
            }
        }
        return false;
    }
    let own = owner[i];
    let s = s | (1 << i) | u32::from(line);
    s & 1 != 0
        && s & masks[own] == masks[own]
        && masks
            .iter()
            .enumerate()
            .all(|(k, &m)| k == own || s & m != m)
}

/// The bits of the primitives (and the disc's) at x on curve i, or
/// `None` when x is too near a curve.
fn bits(curves: &[Curve], i: usize, x: [f64; 2]) -> Option<u32> {
    let mut s = 0u32;
    for (j, c) in curves.iter().enumerate() {
        if j == i {
            continue;
        }
        if c.inside(x)? {
            s |= 1 << j;
        }
    }
    Some(s)
}

/// Which arcs of a curve are counted, a bit each.
struct Arcs(u128);

impl Arcs {
    #[inline]
    fn set(&mut self, k: usize, on: bool) {
        self.0 |= u128::from(on) << k;
    }
    #[inline]
    fn get(&self, k: usize) -> bool {
        self.0 >> k & 1 != 0
    }
}

/// Green's sum of curve i's counted runs.
fn walk(curves: &[Curve], owner: &[usize], masks: &[u32], i: usize, ev: &[Event]) -> Option<f64> {
    match curves[i] {
        Curve::Line { d, t, h, nu } => {
            // Boundaries −h, events…, h; arc a between boundaries a, a + 1.
            let bound = |a: usize| -> f64 {
                if a == 0 {
                    -h
                } else if a > ev.len() {
                    h
                } else {
                    ev[a - 1].key
                }
            };
            let arcs = ev.len() + 1;
            let mut g = 0;
            let mut best = f64::NEG_INFINITY;
            for a in 0..arcs {
                let len = bound(a + 1) - bound(a);
                if len > best {
                    best = len;
                    g = a;
                }
            }
            let sm = 0.5 * (bound(g) + bound(g + 1));
            let x = [d * nu[0] + sm * t[0], d * nu[1] + sm * t[1]];
            let sg = bits(curves, i, x)?;
            if arcs > 128 {
                return None;
            }
            let mut st = Arcs(0);
            let mut s = sg;
            st.set(g, counted(i, s, owner, masks, true));
            for a in g + 1..arcs {
                s ^= ev[a - 1].bit;
                st.set(a, counted(i, s, owner, masks, true));
            }
            s = sg;
            for a in (0..g).rev() {
                s ^= ev[a].bit;
                st.set(a, counted(i, s, owner, masks, true));
            }
            let mut sum = 0.0;
            let mut a = 0;
            while a < arcs {
                if st.get(a) {
                    let from = bound(a);
                    while a < arcs && st.get(a) {
                        a += 1;
                    }
                    sum += 0.5 * d * (bound(a) - from);
                } else {
                    a += 1;
                }
            }
            Some(sum)
        }
        Curve::Ellipse { m, a, b, .. } => {
            let whole = if i == 0 { PI } else { PI * cross(a, b) };
            let ne = ev.len();
            if ne == 0 {
                let s = bits(curves, i, on_ellipse(m, a, b, [1.0, 0.0]))?;
                return Some(if counted(i, s, owner, masks, false) {
                    whole
                } else {
                    0.0
                });
            }
            // The longest gap, from event g to event g + 1.
            let span = |e: usize| -> f64 {
                let next = if e + 1 == ne {
                    ev[0].key + 4.0
                } else {
                    ev[e + 1].key
                };
                next - ev[e].key
            };
            let mut g = 0;
            let mut best = f64::NEG_INFINITY;
            for e in 0..ne {
                let sp = span(e);
                if sp > best {
                    best = sp;
                    g = e;
                }
            }
            let mid = middle(ev[g].cs, ev[(g + 1) % ne].cs, best);
            let s0 = bits(curves, i, on_ellipse(m, a, b, mid))?;
            // Arc e runs from event e to event e + 1.
            if ne > 128 {
                return None;
            }
            let mut st = Arcs(0);
            let mut s = s0;
            for step in 1..=ne {
                let e = (g + step) % ne;
                s ^= ev[e].bit;
                st.set(e, counted(i, s, owner, masks, false));
            }
            if s != s0 {
                return None;
            }
            if st.0.count_ones() as usize == ne {
                return Some(whole);
            }
            let (mb, ma, ab) = (cross(m, b), cross(m, a), cross(a, b));
            let mut total = 0.0;
            for e in 0..ne {
                let prev = if e == 0 { ne - 1 } else { e - 1 };
                if !st.get(e) || st.get(prev) {
                    continue;
                }
                // A run from event e to the first event f after it whose arc is not counted.
                let mut f = (e + 1) % ne;
                while st.get(f) {
                    f = (f + 1) % ne;
                }
                let (ua, ub) = (ev[e].cs, ev[f].cs);
                let mut keys = ev[f].key - ev[e].key;
                if keys <= 0.0 {
                    keys += 4.0;
                }
                let dphi = turn(ua, ub, keys);
                total += 0.5 * (mb * (ub[1] - ua[1]) + ma * (ub[0] - ua[0]) + ab * dphi);
            }
            Some(total)
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::area::{Conic, UNIT_DISC, area, conic};
    use super::*;

    fn half(nx: f64, ny: f64, c: f64) -> Prim {
        Prim::Half { n: [nx, ny], c }
    }

    /// The ellipse of centre (cx, cy), semi-axes rx and ry turned by `tilt`.
    pub(in crate::illuminance) fn ellipse(cx: f64, cy: f64, rx: f64, ry: f64, tilt: f64) -> Prim {
        // (R⁻¹(x − c))² / r² ≤ 1 as a quadratic.
        let (s, c) = tilt.sin_cos();
        let (ia, ib) = (1.0 / (rx * rx), 1.0 / (ry * ry));
        let q3 = c * c * ia + s * s * ib;
        let q5 = s * s * ia + c * c * ib;
        let q4 = 2.0 * c * s * (ia - ib);
        let q1 = -2.0 * q3 * cx - q4 * cy;
        let q2 = -2.0 * q5 * cy - q4 * cx;
        let q0 = q3 * cx * cx + q4 * cx * cy + q5 * cy * cy - 1.0;
        match conic([q0, q1, q2, q3, q4, q5]) {
            Conic::Ellipse(e) => e,
            _ => panic!("not an ellipse"),
        }
    }

    fn piece(prims: &[Prim]) -> Piece {
        Piece::new(prims)
    }

    #[test]
    fn closed_forms() {
        // Nothing, the whole disc, a half-plane through the centre, a
        // circular segment, a disc inside.
        assert_eq!(union_area(&[]), Some(0.0));
        assert_eq!(union_area(&[piece(&[])]), Some(PI));
        let half_disc = union_area(&[piece(&[half(1.0, 0.0, 0.0)])]).expect("walked");
        assert!((half_disc - 0.5 * PI).abs() < 1e-14, "{half_disc}");
        let d = 0.3f64;
        let seg = union_area(&[piece(&[half(-1.0, 0.0, -d)])]).expect("walked");
        let want = d.acos() - d * (1.0 - d * d).sqrt();
        assert!((seg - want).abs() < 1e-14, "{seg} {want}");
        let small = union_area(&[piece(&[ellipse(0.2, -0.1, 0.3, 0.3, 0.0)])]).expect("walked");
        assert!((small - PI * 0.09).abs() < 1e-14, "{small}");
        // A piece outside the disc covers nothing, exactly.
        let out = union_area(&[piece(&[ellipse(2.0, 0.0, 0.3, 0.2, 0.4)])]);
        assert_eq!(out, Some(0.0));
    }

    /// A tiny deterministic generator (xorshift).
    pub(in crate::illuminance) struct Rng(pub(in crate::illuminance) u64);
    impl Rng {
        pub(in crate::illuminance) fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        pub(in crate::illuminance) fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// A random ellipse: centre within ±reach, semi-axes in `axes`.
    fn random_ellipse(r: &mut Rng, reach: f64, axes: (f64, f64)) -> Prim {
        ellipse(
            r.range(-reach, reach),
            r.range(-reach, reach),
            r.range(axes.0, axes.1),
            r.range(axes.0, axes.1),
            r.range(0.0, PI),
        )
    }

    fn random_prim(r: &mut Rng) -> Prim {
        if r.next() < 0.5 {
            let a = r.range(0.0, TAU);
            half(a.cos(), a.sin(), r.range(-1.2, 1.2))
        } else {
            random_ellipse(r, 1.3, (0.05, 1.2))
        }
    }

    /// The union by inclusion and exclusion over `area.rs`.
    fn by_subsets(pieces: &[Piece]) -> f64 {
        let n = pieces.len();
        let mut total = 0.0;
        for set in 1u32..(1 << n) {
            let mut prims = vec![UNIT_DISC];
            for (k, p) in pieces.iter().enumerate() {
                if set & (1 << k) != 0 {
                    prims.extend_from_slice(p.prims());
                }
            }
            let sign = if set.count_ones() % 2 == 1 { 1.0 } else { -1.0 };
            total += sign * area(&prims);
        }
        total
    }

    #[test]
    fn random_unions_match_inclusion_and_exclusion() {
        let mut r = Rng(0x5ca3_a0b1_77e1_9d2f);
        let (mut walked, mut fell, mut partial) = (0, 0, 0);
        let mut worst = 0.0f64;
        for _ in 0..3000 {
            let np = 1 + (r.next() * 3.0) as usize;
            let pieces: Vec<Piece> = (0..np)
                .map(|_| {
                    let k = 1 + (r.next() * 3.0) as usize;
                    let prims: Vec<Prim> = (0..k).map(|_| random_prim(&mut r)).collect();
                    piece(&prims)
                })
                .collect();
            let want = by_subsets(&pieces);
            if want > 1e-3 && want < PI - 1e-3 {
                partial += 1;
            }
            match union_area(&pieces) {
                Some(got) => {
                    walked += 1;
                    worst = worst.max((got - want).abs());
                    assert!(
                        (got - want).abs() < 1e-9,
                        "{got} against {want} for {pieces:?}"
                    );
                }
                None => fell += 1,
            }
        }
        assert!(partial > 1500, "{partial} partly covered");
        assert!(fell * 100 < walked, "{fell} fell back, {walked} walked");
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn ferrari_finds_the_roots_kurbo_finds() {
        // Quartics of ellipse pairs: the same real roots as Orellana and
        // De Michele's solver, after the same polishing.
        let mut r = Rng(0x7e57_f00d);
        let (mut compared, mut declined) = (0, 0);
        for _ in 0..5000 {
            let (Prim::Ellipse { m, a, b, .. }, Prim::Ellipse { p, .. }) = (
                random_ellipse(&mut r, 1.0, (0.1, 1.0)),
                random_ellipse(&mut r, 1.0, (0.1, 1.0)),
            ) else {
                unreachable!()
            };
            let c = in_tan_half(trig(&p, m, a, b));
            let mut ts = [0.0; 4];
            let Some(n) = ferrari(c, &mut ts) else {
                declined += 1;
                continue;
            };
            let mut want: Vec<f64> = kurbo::common::solve_quartic(c[0], c[1], c[2], c[3], c[4])
                .iter()
                .map(|&t| polish(&c, t))
                .collect();
            let mut got = ts[..n].to_vec();
            want.sort_by(f64::total_cmp);
            got.sort_by(f64::total_cmp);
            // Distinct roots agree; a double root may come as one pair or none.
            let distinct = |v: &[f64]| {
                v.windows(2)
                    .all(|w| (w[1] - w[0]).abs() > 1e-6 * (1.0 + w[0].abs()))
            };
            if distinct(&want) && distinct(&got) {
                assert_eq!(got.len(), want.len(), "{c:?}: {got:?} against {want:?}");
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).abs() <= 1e-9 * (1.0 + w.abs()),
                        "{c:?}: {got:?} against {want:?}"
                    );
                }
                compared += 1;
            }
        }
        assert!(
            compared > 4500 && declined < 50,
            "{compared} compared, {declined} declined"
        );
    }

    #[test]
    fn coincident_pieces_count_once() {
        // Two copies of one ellipse across the disc's edge (two solids in one
        // place) count once: the copy is dropped before the walk, whose
        // evaluation points would lie on it.
        let e = ellipse(0.8, 0.1, 0.5, 0.3, 0.3);
        let one = union_area(&[piece(&[e])]).expect("walked");
        let two = union_area(&[piece(&[e]), piece(&[e])]).expect("walked");
        assert_eq!(two.to_bits(), one.to_bits());
    }

    #[test]
    fn a_piece_that_covers_nothing_changes_no_bit() {
        let mut r = Rng(0x0dd_ba11_5eed);
        let mut checked = 0;
        for _ in 0..2000 {
            let prims: Vec<Prim> = (0..2).map(|_| random_prim(&mut r)).collect();
            let base = [piece(&prims)];
            // An ellipse wholly outside the disc, but crossing the piece's curves.
            // (It passes the bounding test: centre 1.3 from the disc's,
            // reach 0.65; nearest point 1.05.)
            let a = r.range(0.0, TAU);
            let far = ellipse(1.3 * a.cos(), 1.3 * a.sin(), 0.25, 0.6, a);
            let more = [base[0], piece(&[far])];
            let (Some(x), Some(y)) = (union_area(&base), union_area(&more)) else {
                continue;
            };
            checked += 1;
            assert_eq!(x.to_bits(), y.to_bits(), "{prims:?} {far:?}");
        }
        assert!(checked > 1900, "{checked}");
    }
}
