//! The converged visibility of a rectangular panel (`type = "panel"`,
//! `sampling = "converged"`): the limit of the note's sub-source mean as
//! their number grows, measured instead of counted.
//!
//! A panel is a Lambertian rectangle: each of N sub-sources sends
//! (I/N) cos θ_emit towards p, so p receives
//! Σ (I f/N) cos θ_emit cos θ_recv / d² over the clear ones. As N → ∞ that
//! is (I f / A) ∫∫ K dA over the visible part of the panel, with
//!
//! ```text
//! K = cos θ_emit cos θ_recv / d² = c_e (d · n) / |d|⁴     (d · n > 0)
//! ```
//!
//! where d = q − p, n the receiver's normal and c_e = (p − s) · N the
//! height of p above the panel's plane (the same for every q). The
//! unoccluded integral ∫∫ K dA is the panel's projected solid angle seen
//! from p, in closed form (Lambert's polygon formula, [`lambert`]): the
//! panel clipped to the receiver's half-space, ½ Σ over its edges of the
//! angle the edge subtends times n · (the unit normal of the edge's plane
//! through p). So where nothing is hidden the converged panel is exact.
//!
//! **The visible fraction, along chords.** The panel's points are
//! q(a, b) = s + a·ax + b·bx, a, b ∈ [−1, 1] (ax, bx half the width and
//! height along the panel's axes). Along the chord at b, K is a rational
//! function of a (d · n is linear in a, |d|² quadratic), so its integral
//! over any interval is in closed form (`Chord::primitive`, its arc
//! tangent's factor and √Δ once per chord, the primitive at the chord's
//! ends once for its whole and its hidden parts); the part of
//! the chord each solid hides is an interval, from the solid's convex
//! pieces on the panel's plane where `closed.rs` has them (a sphere's
//! ellipse; a vertical cylinder's wedge, cut by a cap's chord, and the
//! cap's ellipse: lines and quadratics along the chord), else as the
//! soft disc's chords find it (`exact.rs`: the roots of its bounding
//! quadratic, and the exact segment test where the bound is not exact). Across
//! chords, adaptive Simpson on b: the panel's height is cut at eight equal
//! panels and at the top, middle and bottom of each hiding solid's image
//! (its ellipses, or its bounding conic; when the chord through the
//! middle is hidden somewhere: so no solid that hides nothing moves a
//! cut), and each piece
//! is halved while its two Simpson estimates of the hidden integral differ
//! by more than 15 · 10⁻⁵ of its width times the panel's mean chord
//! integral, down to 2⁻¹² of the height. The visibility is
//! Σ w V / Σ w (V + H) over the same chords (V, H the visible and hidden
//! integrals of a chord), so exactly 1 where nothing is hidden and exactly
//! 0 where every chord is hidden whole.
//!
//! The known limit: a solid whose image meets the panel only away from
//! its own middle chord and crosses none of the first chords can be
//! missed.
//!
//! **Invariant:** a pure function of (p, panel, solids); a solid that
//! hides nothing of the panel changes no bit (it adds no hidden interval
//! and no cut), so the fast method may leave out the solids it proves
//! clear. **Tests:** `tests/suite/converged_panel.rs`.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::area::Prim;
use super::closed::{self, Hidden, Piece, Pieces};
use super::exact::{Prep, Sight, merge, nonpositive};
use super::tally::Tally;
use crate::scene::Shape;
use glam::DVec3;

/// Panels of the first pass.
const BASE: usize = 8;
/// The narrowest piece of b (of the height 2).
const MIN_WIDTH: f64 = 2.0 / 4096.0;
/// Simpson's tolerance per unit of b, of the mean chord integral.
const TOL: f64 = 1.0e-5;

/// A rectangular panel seen from one receiving point.
#[derive(Debug, Clone, Copy)]
pub(super) struct PanelView {
    /// The receiving point and its normal.
    pub p: DVec3,
    pub n: DVec3,
    /// The panel's centre, emitting normal and half-axes.
    pub s: DVec3,
    pub normal: DVec3,
    pub ax: DVec3,
    pub bx: DVec3,
}

impl PanelView {
    /// The panel of `width` × `height` at `s` facing `normal` with its
    /// height along `up`, seen from p (normal n).
    pub(super) fn new(
        p: DVec3,
        n: DVec3,
        s: DVec3,
        normal: DVec3,
        up: DVec3,
        (width, height): (f64, f64),
    ) -> PanelView {
        let side = normal.cross(up);
        PanelView {
            p,
            n,
            s,
            normal,
            ax: (0.5 * width) * side,
            bx: (0.5 * height) * up,
        }
    }
    fn corner(&self, a: f64, b: f64) -> DVec3 {
        self.s + a * self.ax + b * self.bx
    }
    /// Height of p above the panel's plane, on its emitting side.
    fn height(&self) -> f64 {
        (self.p - self.s).dot(self.normal)
    }
    fn sight(&self) -> Sight {
        let d0 = self.s - self.p;
        let dir = d0 / d0.length();
        Sight {
            p: self.p,
            s: self.s,
            ax: self.ax,
            bx: self.bx,
            reach: (self.ax.length_squared() + self.bx.length_squared()).sqrt(),
            spread: self.ax.dot(dir).abs() + self.bx.dot(dir).abs(),
        }
    }
}

/// ∫∫ cos θ_emit cos θ_recv / d² dA over the panel, the part in front of
/// the receiver (its projected solid angle seen from p): Lambert's
/// polygon formula on the rectangle clipped to the receiver's half-space.
/// 0 when p is behind the panel or the receiver faces away.
pub(super) fn lambert(view: &PanelView) -> f64 {
    if !(view.height() > 0.0) {
        return 0.0;
    }
    let corners = [
        view.corner(-1.0, -1.0),
        view.corner(1.0, -1.0),
        view.corner(1.0, 1.0),
        view.corner(-1.0, 1.0),
    ];
    // Sutherland–Hodgman against (q − p) · n ≥ 0.
    let mut poly = [DVec3::ZERO; 8];
    let mut m = 0;
    let side = |q: DVec3| (q - view.p).dot(view.n);
    for k in 0..4 {
        let (q0, q1) = (corners[k], corners[(k + 1) % 4]);
        let (h0, h1) = (side(q0), side(q1));
        if h0 >= 0.0 {
            poly[m] = q0;
            m += 1;
        }
        if (h0 >= 0.0) != (h1 >= 0.0) {
            let t = h0 / (h0 - h1);
            poly[m] = q0 + t * (q1 - q0);
            m += 1;
        }
    }
    if m < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    for k in 0..m {
        let r0 = poly[k] - view.p;
        let r1 = poly[(k + 1) % m] - view.p;
        let c = r0.cross(r1);
        let cl = c.length();
        if cl == 0.0 {
            continue;
        }
        let angle = cl.atan2(r0.dot(r1));
        sum += angle * c.dot(view.n) / cl;
    }
    (0.5 * sum).abs()
}

/// The chord at b: |d|² = A a² + B a + C, d · n = α + β a, and Δ = 4AC − B²
/// (with √Δ and the arc tangent's factor, once per chord).
struct Chord {
    a2: f64,
    b1: f64,
    c0: f64,
    alpha: f64,
    beta: f64,
    delta: f64,
    sd: f64,
    k: f64,
}

impl Chord {
    fn at(view: &PanelView, b: f64) -> Chord {
        let db = (view.s - view.p) + b * view.bx;
        let cr = view.ax.cross(db);
        let (a2, b1, alpha, beta) = (
            view.ax.length_squared(),
            2.0 * db.dot(view.ax),
            db.dot(view.n),
            view.ax.dot(view.n),
        );
        let delta = 4.0 * cr.length_squared();
        let sd = delta.sqrt();
        Chord {
            a2,
            b1,
            c0: db.length_squared(),
            alpha,
            beta,
            delta,
            sd,
            k: (2.0 * a2 * alpha - b1 * beta) / delta * (2.0 / sd),
        }
    }
    /// An antiderivative of (α + β a) / Q(a)².
    fn primitive(&self, a: f64) -> f64 {
        let Chord {
            a2,
            b1,
            c0,
            alpha,
            beta,
            delta,
            sd,
            k,
        } = *self;
        let q = (a2 * a + b1) * a + c0;
        let g = 2.0 * a2 * a + b1;
        (alpha * g - beta * (b1 * a + 2.0 * c0)) / (delta * q) + k * (g / sd).atan()
    }
    /// The part of [lo, hi] where d · n > 0 (the receiver's front).
    fn front(&self, lo: f64, hi: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (lo, hi);
        if self.beta == 0.0 {
            if !(self.alpha > 0.0) {
                return None;
            }
        } else {
            let root = -self.alpha / self.beta;
            if self.beta > 0.0 {
                lo = lo.max(root);
            } else {
                hi = hi.min(root);
            }
        }
        (lo < hi).then_some((lo, hi))
    }
}

/// A chord's front (where d · n > 0 within [−1, 1]) with the primitive
/// at its two ends, computed once per chord: `None` for a chord through p
/// or wholly behind the receiver.
struct Front<'c> {
    chord: &'c Chord,
    lo: f64,
    at_lo: f64,
    hi: f64,
    at_hi: f64,
}

impl<'c> Front<'c> {
    fn of(chord: &'c Chord) -> Option<Front<'c>> {
        if !(chord.delta > 0.0) {
            return None;
        }
        let (lo, hi) = chord.front(-1.0, 1.0)?;
        Some(Front {
            chord,
            lo,
            at_lo: chord.primitive(lo),
            hi,
            at_hi: chord.primitive(hi),
        })
    }
    /// ∫ (d · n) / |d|⁴ da over [lo, hi] ∩ the receiver's front, in closed
    /// form; an interval ending at the front's ends reuses their
    /// primitive (the same values, so the same sums).
    fn integral(&self, lo: f64, hi: f64) -> f64 {
        let at = |a: f64| {
            if a == self.lo {
                self.at_lo
            } else if a == self.hi {
                self.at_hi
            } else {
                self.chord.primitive(a)
            }
        };
        match self.chord.front(lo, hi) {
            Some((lo, hi)) => (at(hi) - at(lo)).max(0.0),
            None => 0.0,
        }
    }
}

/// ∫ (d · n) / |d|⁴ da over [lo, hi] ∩ the receiver's front, along the
/// chord (0 for a chord through p).
#[cfg(test)]
fn chord_integral(chord: &Chord, lo: f64, hi: f64) -> f64 {
    Front::of(chord).map_or(0.0, |f| f.integral(lo, hi))
}

/// A chord's (visible, hidden) integrals.
type Pair = (f64, f64);

/// Reused buffers: scratch for one solid, the hidden parts of a chord.
type Buffers = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// One solid seen from p: its hidden part of the panel as convex pieces
/// (`closed.rs`: each chord's interval from lines and ellipses), or, where
/// those do not apply, its bounding quadratic and the exact test.
#[allow(clippy::large_enum_variant)] // a few per pixel, in a Vec
enum Blocker<'a> {
    Pieces(Pieces),
    Prep(Prep<'a>),
}

/// The interval of the chord at b (within [−1, 1]) inside a convex piece.
fn piece_interval(piece: &Piece, b: f64, buf: &mut Vec<(f64, f64)>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (-1.0f64, 1.0f64);
    for prim in piece.prims() {
        match *prim {
            Prim::Half { n, c } => {
                // n₀ a ≤ c − n₁ b
                let r = c - n[1] * b;
                if n[0] > 0.0 {
                    hi = hi.min(r / n[0]);
                } else if n[0] < 0.0 {
                    lo = lo.max(r / n[0]);
                } else if !(r >= 0.0) {
                    return None;
                }
            }
            Prim::Ellipse { p, .. } => {
                buf.clear();
                nonpositive(
                    p[3],
                    p[1] + p[4] * b,
                    p[0] + p[2] * b + p[5] * b * b,
                    1.0,
                    buf,
                );
                let &[(a0, a1)] = buf.as_slice() else {
                    return None;
                };
                lo = lo.max(a0);
                hi = hi.min(a1);
            }
        }
        if !(lo < hi) {
            return None;
        }
    }
    Some((lo, hi))
}

/// The hidden parts of the chord at b (merged, in order), into `sc.1`.
fn hidden_parts<T: Tally>(
    blockers: &[Blocker],
    view: &PanelView,
    b: f64,
    (scratch, hidden): &mut Buffers,
    tally: &mut T,
) {
    hidden.clear();
    for bl in blockers {
        solid_parts(bl, view, b, scratch, hidden, tally);
    }
    merge(hidden);
}

/// Appends to `out` the part of the chord at b that one solid hides
/// (`scratch`: reused).
fn solid_parts<T: Tally>(
    blocker: &Blocker,
    view: &PanelView,
    b: f64,
    scratch: &mut Vec<(f64, f64)>,
    out: &mut Vec<(f64, f64)>,
    tally: &mut T,
) {
    match blocker {
        Blocker::Pieces(pieces) => {
            for piece in pieces.items() {
                if let Some(iv) = piece_interval(piece, b, scratch) {
                    out.push(iv);
                }
            }
        }
        Blocker::Prep(prep) => {
            let line = || (view.p, view.s + b * view.bx, view.ax);
            prep.chord_parts(b, 1.0, line, scratch, out, tally);
        }
    }
}

/// (visible, hidden) integrals of the chord at b.
fn chord_pair<T: Tally>(
    blockers: &[Blocker],
    view: &PanelView,
    b: f64,
    sc: &mut Buffers,
    tally: &mut T,
) -> (f64, f64) {
    let chord = Chord::at(view, b);
    let front = Front::of(&chord);
    let total = front.as_ref().map_or(0.0, |f| f.integral(-1.0, 1.0));
    hidden_parts(blockers, view, b, sc, tally);
    if sc.1.is_empty() {
        return (total, 0.0);
    }
    if sc.1.len() == 1 && sc.1[0] == (-1.0, 1.0) {
        return (0.0, total);
    }
    let Some(front) = front else {
        return (0.0, 0.0);
    };
    let hid: f64 = sc.1.iter().map(|&(lo, hi)| front.integral(lo, hi)).sum();
    let hid = hid.min(total);
    (total - hid, hid)
}

/// The b-ranges (bottom, middle, top) of a solid's image: its ellipses,
/// or its bounding conic when it is bounded.
fn image_ranges(blocker: &Blocker, out: &mut Vec<(f64, f64, f64)>) {
    out.clear();
    match blocker {
        Blocker::Pieces(pieces) => {
            for piece in pieces.items() {
                for prim in piece.prims() {
                    if let Prim::Ellipse { m, a, b, .. } = *prim {
                        let h = a[1].hypot(b[1]);
                        let (lo, hi) = (m[1] - h, m[1] + h);
                        if hi > -1.0 && lo < 1.0 && m[1].is_finite() {
                            out.push((lo.max(-1.0), m[1].clamp(-1.0, 1.0), hi.min(1.0)));
                        }
                    }
                }
            }
        }
        Blocker::Prep(prep) => out.extend(conic_range(&prep.c)),
    }
}

/// The b-range of a solid's bounding conic P ≤ 0 within (−1, 1), when it
/// is bounded: (bottom, middle, top).
fn conic_range(c: &[f64; 6]) -> Option<(f64, f64, f64)> {
    // Real roots in a where (c1 + c4 b)² − 4 c3 (c0 + c2 b + c5 b²) ≥ 0.
    let (q2, q1, q0) = (
        c[4] * c[4] - 4.0 * c[3] * c[5],
        2.0 * c[1] * c[4] - 4.0 * c[3] * c[2],
        c[1] * c[1] - 4.0 * c[3] * c[0],
    );
    if !(c[3] > 0.0 && q2 < 0.0) {
        return None;
    }
    let disc = q1 * q1 - 4.0 * q2 * q0;
    if !(disc > 0.0) {
        return None;
    }
    let sd = disc.sqrt();
    let (r1, r2) = ((-q1 + sd) / (2.0 * q2), (-q1 - sd) / (2.0 * q2));
    let (lo, hi) = (r1.min(r2), r1.max(r2));
    let mid = 0.5 * (lo + hi);
    if !(hi > -1.0 && lo < 1.0 && mid.is_finite()) {
        return None;
    }
    Some((lo.max(-1.0), mid.clamp(-1.0, 1.0), hi.min(1.0)))
}

/// The visible fraction of the panel's light at `view.p` against the
/// solids `shapes` (each with its bounding sphere), weighted by
/// cos θ_emit cos θ_recv / d² (see the module docs). Exactly 1 when none
/// hides any of it, exactly 0 when the panel is hidden whole; 1 when no
/// light arrives.
pub(super) fn visibility<'s, T: Tally>(
    view: &PanelView,
    shapes: impl Iterator<Item = (&'s Shape, (DVec3, f64))>,
    tally: &mut T,
) -> f64 {
    let total = lambert(view);
    if !(total > 0.0) {
        return 1.0;
    }
    let sight = view.sight();
    let blockers: Vec<Blocker> = shapes
        .map(|(sh, bound)| match closed::pieces(sh, &sight) {
            Hidden::Pieces(ps) => Blocker::Pieces(ps),
            Hidden::Unknown => Blocker::Prep(Prep::new(sh, bound, &sight)),
        })
        .collect();
    if blockers.is_empty() {
        return 1.0;
    }
    let mut sc: Buffers = (Vec::new(), Vec::new());
    // The cuts: eight equal panels, and each hiding solid's image.
    let mut cuts: Vec<f64> = (0..=BASE)
        .map(|k| -1.0 + 2.0 * k as f64 / BASE as f64)
        .collect();
    let (mut own, mut ranges) = (Vec::new(), Vec::new());
    for bl in &blockers {
        image_ranges(bl, &mut ranges);
        for &(lo, mid, hi) in &ranges {
            own.clear();
            solid_parts(bl, view, mid, &mut sc.0, &mut own, tally);
            if !own.is_empty() {
                cuts.extend([lo, mid, hi]);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    // The mean chord integral over b: Π / (c_e |ax × bx|) / 2 (the chords
    // leave out the height c_e).
    let scale = total / (view.height() * view.ax.cross(view.bx).length() * 2.0);
    let mut f = |b: f64, sc: &mut Buffers| chord_pair(&blockers, view, b, sc, tally);
    let (mut vis, mut tot) = (0.0f64, 0.0f64);
    // (b₀, b₂, and the (visible, hidden) pairs at b₀, the middle, b₂)
    let mut stack: Vec<(f64, f64, Pair, Pair, Pair)> = Vec::new();
    let mut f_lo = f(cuts[0], &mut sc);
    for w in cuts.windows(2) {
        let (b0, b2) = (w[0], w[1]);
        let f_mid = f(0.5 * (b0 + b2), &mut sc);
        let f_hi = f(b2, &mut sc);
        stack.push((b0, b2, f_lo, f_mid, f_hi));
        while let Some((b0, b2, f0, f1, f2)) = stack.pop() {
            let b1 = 0.5 * (b0 + b2);
            let fa = f(0.5 * (b0 + b1), &mut sc);
            let fb = f(0.5 * (b1 + b2), &mut sc);
            let width = b2 - b0;
            let simpson = |g: fn((f64, f64)) -> f64| {
                let s1 = width / 6.0 * (g(f0) + 4.0 * g(f1) + g(f2));
                let s2 = width / 12.0 * (g(f0) + 4.0 * g(fa) + 2.0 * g(f1) + 4.0 * g(fb) + g(f2));
                (s1, s2)
            };
            let (h1, h2) = simpson(|x| x.1);
            if (h2 - h1).abs() <= 15.0 * TOL * width * scale || width <= MIN_WIDTH {
                vis += simpson(|x| x.0).1;
                tot += simpson(|x| x.0 + x.1).1;
            } else {
                stack.push((b1, b2, f1, fb, f2));
                stack.push((b0, b1, f0, fa, f1));
            }
        }
        f_lo = f_hi;
    }
    if !(tot > 0.0) {
        return 1.0;
    }
    (vis / tot).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::super::tally::NoCount;
    use super::*;

    fn view(p: DVec3, n: DVec3) -> PanelView {
        PanelView::new(
            p,
            n,
            DVec3::new(0.0, 3.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            (1.2, 0.8),
        )
    }

    /// ∫∫ K dA by a fine midpoint rule.
    fn brute(v: &PanelView) -> f64 {
        let n = 600;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let a = -1.0 + (2.0 * i as f64 + 1.0) / n as f64;
                let b = -1.0 + (2.0 * j as f64 + 1.0) / n as f64;
                let d = v.corner(a, b) - v.p;
                let dn = d.dot(v.n);
                if dn > 0.0 {
                    sum += v.height() * dn / d.length_squared().powi(2);
                }
            }
        }
        sum * (2.0 / n as f64).powi(2) * v.ax.cross(v.bx).length()
    }

    #[test]
    fn lambert_is_the_integral_of_the_cosines_over_distance_squared() {
        for (p, n) in [
            (DVec3::new(0.0, 0.0, 0.0), DVec3::Y),
            (DVec3::new(1.5, 0.0, -0.7), DVec3::Y),
            (DVec3::new(2.0, 1.0, 0.5), DVec3::new(-1.0, 0.0, 0.0)),
            // The receiver's plane cuts the panel: clipped.
            (DVec3::new(0.3, 2.0, 0.1), DVec3::new(1.0, 0.0, 0.0)),
        ] {
            let v = view(p, n);
            let (l, b) = (lambert(&v), brute(&v));
            assert!((l - b).abs() < 2e-5 * b, "{p}: {l} against {b}");
        }
        // On the axis of a w × h rectangle at distance D:
        // 4 [x/√(1+x²) atan(y/√(1+x²)) + y/√(1+y²) atan(x/√(1+y²))] / 2,
        // x = w/2D, y = h/2D (the form factor times π).
        let v = view(DVec3::ZERO, DVec3::Y);
        let (x, y): (f64, f64) = (0.6 / 3.0, 0.4 / 3.0);
        let want = 2.0
            * (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
                + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan());
        assert!((lambert(&v) - want).abs() < 1e-14, "{} {want}", lambert(&v));
        // Behind the panel: nothing.
        assert_eq!(lambert(&view(DVec3::new(0.0, 4.0, 0.0), -DVec3::Y)), 0.0);
    }

    /// The weighted visible fraction by brute force: 1024 chords (midpoint
    /// rule in b), each solid's hidden parts from 128 exact segment tests
    /// along the chord and 40 bisection steps at each change.
    fn reference(v: &PanelView, shapes: &[Shape]) -> f64 {
        use crate::occluder::segment_hits_shape;
        let (m, n) = (1024, 128);
        let (mut vis, mut tot) = (0.0, 0.0);
        for j in 0..m {
            let b = -1.0 + (2.0 * j as f64 + 1.0) / m as f64;
            let ch = Chord::at(v, b);
            let hidden = |a: f64| {
                shapes
                    .iter()
                    .any(|sh| segment_hits_shape(sh, v.p, v.corner(a, b)))
            };
            let mut ends = vec![-1.0];
            let mut prev = hidden(-1.0);
            let starts_hidden = prev;
            for i in 1..=n {
                let a = -1.0 + 2.0 * i as f64 / n as f64;
                let h = hidden(a);
                if h != prev {
                    let (mut lo, mut hi) = (a - 2.0 / n as f64, a);
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        if hidden(mid) == prev {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    ends.push(0.5 * (lo + hi));
                    prev = h;
                }
            }
            ends.push(1.0);
            let mut h = starts_hidden;
            for w in ends.windows(2) {
                let x = chord_integral(&ch, w[0], w[1]);
                tot += x;
                if !h {
                    vis += x;
                }
                h = !h;
            }
        }
        vis / tot
    }

    #[test]
    fn a_persons_penumbra_matches_a_brute_force_reference() {
        // note-b's person before a 1.2 x 0.8 m panel aimed at it; wall
        // points across the shadow's edges, shoulders and head.
        let shapes = crate::occluder::note_person_at(0.0, 2.5);
        let s = DVec3::new(-1.0, 2.2, 0.5);
        let normal = (DVec3::new(0.0, 1.2, 2.5) - s).normalize();
        let up = (DVec3::Y - normal * normal.y).normalize();
        let n = DVec3::new(0.0, 0.0, -1.0);
        let (mut worst, mut penumbra) = (0.0f64, 0);
        for (x, y) in [0.4, 0.9, 1.3, 1.7, 2.2]
            .into_iter()
            .flat_map(|x| [0.6, 1.1, 1.4, 1.7].map(|y| (x, y)))
        {
            let p = DVec3::new(x, y, 5.0);
            let v = PanelView::new(p, n, s, normal, up, (1.2, 0.8));
            let mut tally = NoCount;
            let got = visibility(
                &v,
                shapes.iter().map(|sh| (sh, (DVec3::ZERO, 10.0))),
                &mut tally,
            );
            let want = reference(&v, &shapes);
            if want > 1e-3 && want < 1.0 - 1e-3 {
                penumbra += 1;
            }
            worst = worst.max((got - want).abs());
            assert!((got - want).abs() < 2e-4, "p {p}: {got} against {want}");
        }
        assert!(penumbra >= 15, "{penumbra} points in the penumbra");
        assert!(worst < 2e-4, "{worst}");
    }

    #[test]
    fn chord_integrals_are_the_integrals_along_the_chord() {
        let v = view(
            DVec3::new(0.4, 0.5, -1.0),
            DVec3::new(0.2, 1.0, 0.1).normalize(),
        );
        for b in [-1.0, -0.3, 0.0, 0.8] {
            let ch = Chord::at(&v, b);
            for (lo, hi) in [(-1.0, 1.0), (-0.2, 0.35), (0.9, 1.0)] {
                let n = 20000;
                let mut sum = 0.0;
                for i in 0..n {
                    let a = lo + (hi - lo) * (i as f64 + 0.5) / n as f64;
                    let d = v.corner(a, b) - v.p;
                    sum += d.dot(v.n).max(0.0) / d.length_squared().powi(2);
                }
                sum *= (hi - lo) / n as f64;
                let got = chord_integral(&ch, lo, hi);
                assert!(
                    (got - sum).abs() < 1e-8 * sum.max(1e-3),
                    "b {b} [{lo}, {hi}]: {got} {sum}"
                );
            }
        }
    }
}
