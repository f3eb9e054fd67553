//! Areas of convex regions of a plane bounded by straight lines and
//! ellipses, in closed form: what the converged disc (`exact.rs`) needs
//! to measure the part of a disc that a solid hides.
//!
//! A region is the intersection of primitives ([`Prim`]): half-planes
//! n·x ≤ c and ellipses (P(x) ≤ 0 for a quadratic P, boundary
//! x(φ) = m + A cos φ + B sin φ, counter-clockwise). Its area is Green's
//!
//! ```text
//! area = ½ ∮ x × dx
//! ```
//!
//! over its boundary, which is made of the parts of each primitive's
//! boundary that lie inside all the others. Along a line x₀ + s t (t the
//! unit direction with the inside on its left) the integrand is the
//! constant x₀ × t, so a segment [s₀, s₁] gives ½ (x₀ × t)(s₁ − s₀); along
//! an ellipse,
//!
//! ```text
//! ½ ∫ x × x' dφ = ½ [(m × B) sin φ − (m × A) cos φ + (A × B) φ]
//! ```
//!
//! between its ends. The parts inside another primitive are found in
//! closed form (a line against a line or an ellipse: a linear or quadratic
//! equation; an ellipse against a half-plane: ρ cos(φ − φ₀) ≤ c'), except
//! an ellipse against another ellipse: a trigonometric polynomial of degree
//! 2 in φ, whose (at most four) roots are bracketed by 32 samples (and by
//! the extremes between samples, where the sign does not change but the
//! slope does, unless |g''| ≤ m₂ proves g cannot reach 0 there: g stays
//! within m₂ h²/8 of the chord between samples h apart) and refined by
//! safeguarded Newton steps from the secant's root until a step is below
//! 10⁻¹⁰ (the root is then exact to rounding). Sines and cosines there
//! are a sample's, turned by the short rest through its series. Two
//! ellipses whose bounding boxes are apart skip the search.
//!
//! **A union of pieces** ([`Union`]): each primitive's boundary part
//! inside the disc, its own piece and every other piece is computed once;
//! the inclusion–exclusion sum over subsets of pieces then only
//! intersects those parts (the same sums, in the same order, as [`area`]
//! of each subset's primitives).
//!
//! **Invariant:** an empty region has area exactly 0 (no boundary part
//! survives); the area does not depend on the order of the primitives
//! beyond rounding. **Tests:** the unit tests below (the disc, a
//! half-plane → the circular segment, a strip, a lens of two discs, an
//! ellipse inside and around the disc, a square clipped) and
//! `tests/suite/converged_disc.rs`.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::TAU;

/// A primitive region of the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Prim {
    /// n·x ≤ c (n ≠ 0).
    Half { n: [f64; 2], c: f64 },
    /// P(x) ≤ 0, P = p₀ + p₁ a + p₂ b + p₃ a² + p₄ ab + p₅ b² (positive
    /// definite part), with the boundary m + A cos φ + B sin φ.
    Ellipse {
        p: [f64; 6],
        m: [f64; 2],
        a: [f64; 2],
        b: [f64; 2],
    },
}

#[inline]
pub(super) fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

#[inline]
pub(super) fn dot(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[0] + u[1] * v[1]
}

/// The unit disc.
pub(super) const UNIT_DISC: Prim = Prim::Ellipse {
    p: [-1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
    m: [0.0, 0.0],
    a: [1.0, 0.0],
    b: [0.0, 1.0],
};

/// What a quadratic's region P ≤ 0 is.
#[derive(Debug, Clone, Copy)]
pub(super) enum Conic {
    /// An ellipse.
    Ellipse(Prim),
    /// No point.
    Empty,
    /// Not a bounded ellipse (the caller must not use this form).
    Other,
}

/// The region P(x) ≤ 0 of a quadratic with coefficients of (1, a, b, a², ab, b²).
pub(super) fn conic(p: [f64; 6]) -> Conic {
    let [c0, c1, c2, c3, c4, c5] = p;
    let half = 0.5 * c4;
    let det = c3 * c5 - half * half;
    if !(c3 > 0.0 && c5 > 0.0 && det > 1.0e-14 * c3 * c5 && det.is_finite()) {
        return Conic::Other;
    }
    // Centre: ∇P = 0.
    let mx = (-c1 * c5 + c2 * half) / (2.0 * det);
    let my = (-c2 * c3 + c1 * half) / (2.0 * det);
    let kappa = -(c0 + 0.5 * (c1 * mx + c2 * my));
    if kappa.is_nan() {
        return Conic::Other;
    }
    if kappa <= 0.0 {
        return Conic::Empty;
    }
    // M = L Lᵀ; the boundary is m + √κ L⁻ᵀ (cos φ, sin φ).
    let l11 = c3.sqrt();
    let l21 = half / l11;
    let l22 = (c5 - l21 * l21).max(0.0).sqrt();
    if l22 <= 0.0 {
        return Conic::Other;
    }
    let k = kappa.sqrt();
    Conic::Ellipse(Prim::Ellipse {
        p,
        m: [mx, my],
        a: [k / l11, 0.0],
        b: [-k * l21 / (l11 * l22), k / l22],
    })
}

/// A small set of intervals (sorted, disjoint). One that would need more
/// room than it has is marked `lost` (its area is then unknown: the
/// caller falls back to chords); a degree-2 trigonometric polynomial has
/// at most four roots, so the sets here need at most three intervals but
/// in contrived overlaps.
#[derive(Clone, Copy)]
struct Set {
    v: [(f64, f64); 8],
    n: usize,
    lost: bool,
}

impl Set {
    fn one(lo: f64, hi: f64) -> Set {
        let mut s = Set {
            v: [(0.0, 0.0); 8],
            n: 0,
            lost: false,
        };
        if lo < hi {
            s.v[0] = (lo, hi);
            s.n = 1;
        }
        s
    }
    fn empty() -> Set {
        Set::one(0.0, 0.0)
    }
    fn push(&mut self, lo: f64, hi: f64) {
        if lo < hi {
            if self.n < self.v.len() {
                self.v[self.n] = (lo, hi);
                self.n += 1;
            } else {
                self.lost = true;
            }
        }
    }
    fn items(&self) -> &[(f64, f64)] {
        &self.v[..self.n]
    }
    fn intersect(&self, o: &Set) -> Set {
        let mut out = Set::empty();
        out.lost = self.lost || o.lost;
        let (a, b) = (self.items(), o.items());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            let lo = a[i].0.max(b[j].0);
            let hi = a[i].1.min(b[j].1);
            out.push(lo, hi);
            if a[i].1 < b[j].1 {
                i += 1;
            } else {
                j += 1;
            }
        }
        out
    }
}

/// The arc from angle `from` counter-clockwise over `len` (0 ≤ len ≤ 2π),
/// as a set in [0, 2π).
fn arc_len(from: f64, len: f64) -> Set {
    if len >= TAU {
        return Set::one(0.0, TAU);
    }
    // The same bits as rem_euclid, without its division where it is not
    // needed (from − 2π is exact for from in [2π, 4π)).
    let lo = if (0.0..TAU).contains(&from) {
        from
    } else if (-TAU..0.0).contains(&from) {
        from + TAU
    } else if (TAU..2.0 * TAU).contains(&from) {
        from - TAU
    } else {
        from.rem_euclid(TAU)
    };
    let hi = lo + len;
    if hi <= TAU {
        Set::one(lo, hi)
    } else {
        let mut s = Set::one(0.0, hi - TAU);
        s.push(lo, TAU);
        s
    }
}

/// Where on the ellipse (m, A, B) the half-plane n·x ≤ c holds.
fn ellipse_in_half(m: [f64; 2], a: [f64; 2], b: [f64; 2], n: [f64; 2], c: f64) -> Set {
    let (al, be) = (dot(n, a), dot(n, b));
    let rho = (al * al + be * be).sqrt();
    let cc = c - dot(n, m);
    if cc >= rho {
        return Set::one(0.0, TAU);
    }
    if cc <= -rho {
        return Set::empty();
    }
    let phi0 = be.atan2(al);
    let delta = (cc / rho).acos();
    arc_len(phi0 + delta, TAU - 2.0 * delta)
}

/// The coefficients of P(m + A cos φ + B sin φ) as k₀ + k₁ cos φ + k₂ sin φ
/// + k₃ cos 2φ + k₄ sin 2φ.
pub(super) fn trig(p: &[f64; 6], m: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 5] {
    let [c0, c1, c2, c3, c4, c5] = *p;
    // Bilinear form of the quadratic part.
    let q = |u: [f64; 2], v: [f64; 2]| {
        c3 * u[0] * v[0] + 0.5 * c4 * (u[0] * v[1] + u[1] * v[0]) + c5 * u[1] * v[1]
    };
    let lin = |u: [f64; 2]| c1 * u[0] + c2 * u[1];
    let (mm, ma, mb, aa, ab, bb) = (q(m, m), q(m, a), q(m, b), q(a, a), q(a, b), q(b, b));
    [
        c0 + lin(m) + mm + 0.5 * (aa + bb),
        2.0 * ma + lin(a),
        2.0 * mb + lin(b),
        0.5 * (aa - bb),
        ab,
    ]
}

/// g and g' at φ = φ_b + δ, from the sample φ_b's (cos, sin) turned by
/// δ (|δ| ≤ one sample step, 2π/32: [`small_sin_cos`] is exact to
/// rounding there, and cheaper than the library's sin and cos).
#[inline]
fn eval(k: &[f64; 5], base: (f64, f64, f64), phi: f64) -> (f64, f64) {
    let (pb, cb, sb) = base;
    let (sd, cd) = small_sin_cos(phi - pb);
    let c = cb * cd - sb * sd;
    let s = sb * cd + cb * sd;
    let (s2, c2) = (2.0 * s * c, c * c - s * s);
    (
        k[0] + k[1] * c + k[2] * s + k[3] * c2 + k[4] * s2,
        -k[1] * s + k[2] * c - 2.0 * k[3] * s2 + 2.0 * k[4] * c2,
    )
}

/// sin φ and cos φ for φ in [0, 2π] (the ends of arcs), from the nearest
/// sample of the root search turned by the rest (as in [`eval`]).
#[inline]
fn sin_cos(phi: f64) -> (f64, f64) {
    let t = sample_table();
    let step = TAU / SAMPLES as f64;
    let i = ((phi / step).round().max(0.0) as usize).min(SAMPLES);
    let d = phi - i as f64 * step;
    let (sd, cd) = small_sin_cos(d);
    let [cb, sb, ..] = t[i];
    (sb * cd + cb * sd, cb * cd - sb * sd)
}

/// sin δ and cos δ for |δ| ≤ 2π/32 by their series (to δ⁹ and δ¹⁰: the
/// next terms are below 10⁻¹⁵).
#[inline]
fn small_sin_cos(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let sd = d
        * (1.0
            + d2 * (-1.0 / 6.0
                + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 * (1.0 / 362_880.0)))));
    let cd = 1.0
        + d2 * (-0.5
            + d2 * (1.0 / 24.0
                + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40_320.0 + d2 * (-1.0 / 3_628_800.0)))));
    (sd, cd)
}

/// Samples of the root search.
const SAMPLES: usize = 32;

fn sample_table() -> &'static [[f64; 4]; SAMPLES + 1] {
    static T: std::sync::OnceLock<[[f64; 4]; SAMPLES + 1]> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        std::array::from_fn(|i| {
            let phi = TAU * i as f64 / SAMPLES as f64;
            let (s, c) = phi.sin_cos();
            let (s2, c2) = (2.0 * phi).sin_cos();
            [c, s, c2, s2]
        })
    })
}

/// A root of g in [lo, hi] where g(lo) = `glo` and g(hi) = `ghi` have
/// opposite signs (`rising`: g(lo) < 0): Newton from the secant's root,
/// kept inside the bracket (bisection when a step leaves it).
#[allow(clippy::too_many_arguments)]
fn root(
    k: &[f64; 5],
    base: (f64, f64, f64),
    mut lo: f64,
    mut hi: f64,
    glo: f64,
    ghi: f64,
    rising: bool,
) -> f64 {
    let mut x = if ghi != glo {
        (lo - glo * (hi - lo) / (ghi - glo)).clamp(lo, hi)
    } else {
        0.5 * (lo + hi)
    };
    for _ in 0..60 {
        let (g, d) = eval(k, base, x);
        if g == 0.0 {
            return x;
        }
        if (g < 0.0) == rising {
            lo = x;
        } else {
            hi = x;
        }
        if hi - lo < 1.0e-13 {
            break;
        }
        let nx = x - g / d;
        // (A step below 10⁻¹⁰ from a simple root leaves an error far
        // below rounding; it may not even move x, so test it first.)
        if d != 0.0 && (nx - x).abs() < 1.0e-10 && nx >= lo && nx <= hi {
            return nx;
        }
        x = if d != 0.0 && nx > lo && nx < hi {
            nx
        } else {
            0.5 * (lo + hi)
        };
    }
    0.5 * (lo + hi)
}

/// A zero of g' in [lo, hi] where g'(lo), g'(hi) have opposite signs, to
/// 2⁻²⁰ of the step: enough to see whether g changes sign there (a dip
/// narrower than that is shallower than 10⁻¹² and hides nothing
/// measurable; the roots on either side are refined on their own).
fn extreme(k: &[f64; 5], base: (f64, f64, f64), mut lo: f64, mut hi: f64) -> f64 {
    let up = eval(k, base, lo).1 < 0.0;
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if (eval(k, base, mid).1 < 0.0) == up {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Where on [0, 2π) the trigonometric polynomial k is ≤ 0.
fn nonpositive(k: &[f64; 5]) -> Set {
    let t = sample_table();
    let g = |i: usize| {
        let [c, s, c2, s2] = t[i];
        k[0] + k[1] * c + k[2] * s + k[3] * c2 + k[4] * s2
    };
    let gd = |i: usize| {
        let [c, s, c2, s2] = t[i];
        -k[1] * s + k[2] * c - 2.0 * k[3] * s2 + 2.0 * k[4] * c2
    };
    // Sign changes (and the φ where g ≤ 0 starts or ends).
    let mut cuts: [(f64, bool); 12] = [(0.0, false); 12];
    let mut n = 0;
    let mut push = |x: f64, rising: bool| {
        if n < cuts.len() {
            cuts[n] = (x, rising);
            n += 1;
        }
    };
    let step = TAU / SAMPLES as f64;
    // |g''| ≤ m2, so g stays within m2 h²/8 of the chord between two
    // samples: no zero between samples of one sign beyond that.
    let m2 = (k[1] * k[1] + k[2] * k[2]).sqrt() + 4.0 * (k[3] * k[3] + k[4] * k[4]).sqrt();
    let margin = m2 * step * step / 8.0;
    let mut g0 = g(0);
    let mut d0 = gd(0);
    for (i, sample) in t.iter().enumerate().take(SAMPLES) {
        let (lo, hi) = (i as f64 * step, (i + 1) as f64 * step);
        let (g1, d1) = if i + 1 == SAMPLES {
            (g(0), gd(0))
        } else {
            (g(i + 1), gd(i + 1))
        };
        let base = (lo, sample[0], sample[1]);
        let neg0 = g0 <= 0.0;
        let neg1 = g1 <= 0.0;
        if neg0 != neg1 {
            // Entering g ≤ 0 (falling) or leaving it (rising).
            push(root(k, base, lo, hi, g0, g1, neg0), neg0);
        } else if g0.abs().min(g1.abs()) > margin {
            // Provably no zero between.
        } else if (d0 < 0.0) != (d1 < 0.0) {
            // An extreme between: does g cross zero twice there?
            let x = extreme(k, base, lo, hi);
            let (gx, _) = eval(k, base, x);
            if (gx <= 0.0) != neg0 {
                push(root(k, base, lo, x, g0, gx, neg0), neg0);
                push(root(k, base, x, hi, gx, g1, !neg0), !neg0);
            }
        }
        g0 = g1;
        d0 = d1;
    }
    let start_neg = g(0) <= 0.0;
    if n == 0 {
        return if start_neg {
            Set::one(0.0, TAU)
        } else {
            Set::empty()
        };
    }
    // Walk the cuts: `rising` = leaving the region.
    let mut out = Set::empty();
    let mut inside = start_neg;
    let mut from = 0.0;
    for &(x, rising) in &cuts[..n] {
        if rising {
            if inside {
                out.push(from, x);
            }
            inside = false;
        } else {
            from = x;
            inside = true;
        }
    }
    if inside {
        out.push(from, TAU);
    }
    out
}

/// The part of one primitive's boundary that lies inside another: an
/// interval of the line's parameter s (empty when lo ≥ hi), or a set of
/// the ellipse's angles φ.
#[derive(Clone, Copy)]
enum Part {
    Line(f64, f64),
    Arc(Set),
}

impl Part {
    fn and(&self, o: &Part) -> Part {
        match (self, o) {
            (Part::Line(a, b), Part::Line(c, d)) => Part::Line(a.max(*c), b.min(*d)),
            (Part::Arc(x), Part::Arc(y)) => Part::Arc(x.intersect(y)),
            // (Parts of one boundary are of one kind.)
            _ => *self,
        }
    }
    fn is_empty(&self) -> bool {
        match self {
            Part::Line(lo, hi) => !(lo < hi),
            Part::Arc(s) => s.n == 0 && !s.lost,
        }
    }
    fn lost(&self) -> bool {
        matches!(self, Part::Arc(s) if s.lost)
    }
}

/// A line's point and unit direction (inside on the left).
fn line_of(n: [f64; 2], c: f64) -> ([f64; 2], [f64; 2]) {
    let nn = dot(n, n);
    let len = nn.sqrt();
    ([n[0] * c / nn, n[1] * c / nn], [-n[1] / len, n[0] / len])
}

/// The whole boundary of `pi`, as a part.
fn whole(pi: &Prim) -> Part {
    match pi {
        Prim::Half { .. } => Part::Line(f64::NEG_INFINITY, f64::INFINITY),
        Prim::Ellipse { .. } => Part::Arc(Set::one(0.0, TAU)),
    }
}

/// The part of `pi`'s boundary inside `pj`.
fn part(pi: &Prim, pj: &Prim) -> Part {
    const EMPTY: Part = Part::Line(f64::INFINITY, f64::NEG_INFINITY);
    match *pi {
        Prim::Half { n, c } => {
            let (x0, t) = line_of(n, c);
            match *pj {
                Prim::Half { n: n2, c: c2 } => {
                    let (k, r) = (dot(n2, t), c2 - dot(n2, x0));
                    if k > 0.0 {
                        Part::Line(f64::NEG_INFINITY, r / k)
                    } else if k < 0.0 {
                        Part::Line(r / k, f64::INFINITY)
                    } else if r < 0.0 {
                        EMPTY
                    } else {
                        Part::Line(f64::NEG_INFINITY, f64::INFINITY)
                    }
                }
                Prim::Ellipse { p, .. } => {
                    // P(x0 + s t) = α s² + β s + γ.
                    let [c0, c1, c2, c3, c4, c5] = p;
                    let al = c3 * t[0] * t[0] + c4 * t[0] * t[1] + c5 * t[1] * t[1];
                    let be = c1 * t[0]
                        + c2 * t[1]
                        + 2.0 * c3 * x0[0] * t[0]
                        + c4 * (x0[0] * t[1] + x0[1] * t[0])
                        + 2.0 * c5 * x0[1] * t[1];
                    let ga = c0
                        + c1 * x0[0]
                        + c2 * x0[1]
                        + c3 * x0[0] * x0[0]
                        + c4 * x0[0] * x0[1]
                        + c5 * x0[1] * x0[1];
                    let disc = be * be - 4.0 * al * ga;
                    if !(al > 0.0) || !(disc > 0.0) {
                        return EMPTY;
                    }
                    let q = -0.5 * (be + disc.sqrt().copysign(be));
                    let (r1, r2) = if q == 0.0 {
                        let h = (disc.sqrt()) / (2.0 * al);
                        (-h, h)
                    } else {
                        let (x, y) = (q / al, ga / q);
                        (x.min(y), x.max(y))
                    };
                    Part::Line(r1, r2)
                }
            }
        }
        Prim::Ellipse { m, a, b, .. } => Part::Arc(match *pj {
            Prim::Half { n, c } => ellipse_in_half(m, a, b, n, c),
            Prim::Ellipse { p, .. } => {
                if apart(pi, pj) {
                    Set::empty()
                } else {
                    nonpositive(&trig(&p, m, a, b))
                }
            }
        }),
    }
}

/// Whether two ellipses' bounding boxes are apart (by more than rounding):
/// then neither boundary meets the other's inside.
fn apart(e: &Prim, f: &Prim) -> bool {
    let bx = |p: &Prim| match *p {
        Prim::Ellipse { m, a, b, .. } => {
            let (hx, hy) = (
                (a[0] * a[0] + b[0] * b[0]).sqrt(),
                (a[1] * a[1] + b[1] * b[1]).sqrt(),
            );
            Some([m[0] - hx, m[0] + hx, m[1] - hy, m[1] + hy])
        }
        Prim::Half { .. } => None,
    };
    match (bx(e), bx(f)) {
        (Some(u), Some(v)) => {
            let room = 1.0e-9 * (1.0 + u[1].abs().max(u[3].abs()).max(v[1].abs()).max(v[3].abs()));
            u[1] + room < v[0] || v[1] + room < u[0] || u[3] + room < v[2] || v[3] + room < u[2]
        }
        _ => false,
    }
}

/// Green's integral ½ ∮ x × dx along `part` of `pi`'s boundary.
fn green(pi: &Prim, part: &Part) -> f64 {
    match (*pi, part) {
        (Prim::Half { n, c }, Part::Line(lo, hi)) if lo < hi => {
            let (x0, t) = line_of(n, c);
            0.5 * cross(x0, t) * (hi - lo)
        }
        (Prim::Ellipse { m, a, b, .. }, Part::Arc(set)) => {
            if set.lost {
                return f64::NAN;
            }
            let (mb, ma, ab) = (cross(m, b), cross(m, a), cross(a, b));
            let mut total = 0.0;
            for &(f0, f1) in set.items() {
                let (s0, c0) = sin_cos(f0);
                let (s1, c1) = sin_cos(f1);
                total += 0.5 * (mb * (s1 - s0) + ma * (c1 - c0) + ab * (f1 - f0));
            }
            total
        }
        _ => 0.0,
    }
}

/// The area of the intersection of `prims` (their boundary parts inside
/// all the others, by Green's theorem). The intersection must be bounded
/// (include an ellipse). NaN when a boundary's part has more pieces than
/// [`Set`] holds.
pub(super) fn area(prims: &[Prim]) -> f64 {
    let mut total = 0.0;
    for (i, pi) in prims.iter().enumerate() {
        let mut inside = whole(pi);
        for (j, pj) in prims.iter().enumerate() {
            if j == i || inside.is_empty() {
                continue;
            }
            inside = inside.and(&part(pi, pj));
        }
        total += green(pi, &inside);
    }
    if total.is_nan() {
        total
    } else {
        total.max(0.0)
    }
}

/// Most pieces [`Union`] takes.
pub(super) const UNION_PIECES: usize = 6;

/// The union of convex pieces (each an intersection of primitives) within
/// the unit disc, with every boundary's part inside every piece computed
/// once: [`Union::covered`] is the inclusion–exclusion sum over the subsets of
/// pieces, each subset's area by Green's theorem from those parts (the
/// same sums, in the same order, as [`area`] of the subset's primitives,
/// so the same bits).
pub(super) struct Union {
    /// The unit disc, then each piece's primitives.
    prims: Vec<Prim>,
    /// Which piece each primitive belongs to (`usize::MAX`: the disc).
    owner: Vec<usize>,
    pieces: usize,
    /// For primitive i: its boundary inside the disc and its own piece's
    /// other primitives (`parts[i * (pieces + 1)]`), and inside piece k
    /// (`parts[i * (pieces + 1) + 1 + k]`).
    parts: Vec<Part>,
    /// Whether some part needed more room than a [`Set`] has.
    lost: bool,
}

impl Union {
    /// The pieces' primitives, or `None` when there are more than
    /// [`UNION_PIECES`].
    pub(super) fn new<'a>(pieces: impl Iterator<Item = &'a [Prim]> + Clone) -> Option<Union> {
        let count = pieces.clone().count();
        if count > UNION_PIECES {
            return None;
        }
        let total = 1 + pieces.clone().map(<[Prim]>::len).sum::<usize>();
        let mut prims = Vec::with_capacity(total);
        let mut owner = Vec::with_capacity(total);
        prims.push(UNIT_DISC);
        owner.push(usize::MAX);
        let mut first = [1usize; UNION_PIECES + 1];
        for (k, piece) in pieces.enumerate() {
            prims.extend_from_slice(piece);
            owner.extend(std::iter::repeat_n(k, piece.len()));
            first[k + 1] = prims.len();
        }
        let stride = count + 1;
        let mut parts = Vec::with_capacity(total * stride);
        let mut lost = false;
        for (i, pi) in prims.iter().enumerate() {
            let mut own = whole(pi);
            for (j, pj) in prims.iter().enumerate() {
                let same = j == 0 || (owner[j] == owner[i] && owner[i] != usize::MAX);
                if j == i || !same || own.is_empty() {
                    continue;
                }
                own = own.and(&part(pi, pj));
            }
            lost |= own.lost();
            parts.push(own);
            for k in 0..count {
                let mut slot = whole(pi);
                if owner[i] != k {
                    for pj in &prims[first[k]..first[k + 1]] {
                        if slot.is_empty() {
                            break;
                        }
                        slot = slot.and(&part(pi, pj));
                    }
                }
                lost |= slot.lost();
                parts.push(slot);
            }
        }
        Some(Union {
            prims,
            owner,
            pieces: count,
            parts,
            lost,
        })
    }

    /// Whether some boundary's part had more pieces than a [`Set`] holds
    /// (then the areas are NaN).
    pub(super) fn lost(&self) -> bool {
        self.lost
    }

    /// The area of the disc within the pieces in `set` (a bit mask).
    fn subset(&self, set: u32) -> f64 {
        let mut total = 0.0;
        let stride = self.pieces + 1;
        for (i, pi) in self.prims.iter().enumerate() {
            let o = self.owner[i];
            if o != usize::MAX && set & (1 << o) == 0 {
                continue;
            }
            let row = &self.parts[i * stride..(i + 1) * stride];
            let mut inside = row[0];
            for k in 0..self.pieces {
                if inside.is_empty() {
                    break;
                }
                if set & (1 << k) != 0 && k != o {
                    inside = inside.and(&row[1 + k]);
                }
            }
            total += green(pi, &inside);
        }
        if total.is_nan() {
            total
        } else {
            total.max(0.0)
        }
    }

    /// The area of piece k alone within the disc.
    pub(super) fn single(&self, k: usize) -> f64 {
        self.subset(1 << k)
    }

    /// The area of the disc that the union of the pieces covers, by
    /// inclusion and exclusion over the pieces that cover more than `none`
    /// alone (a subset whose intersection has area at most `none` is not
    /// extended: its supersets have no more). Each piece's own area is
    /// computed once, for the choice and as the first term.
    pub(super) fn covered(&self, none: f64) -> f64 {
        fn dfs(
            u: &Union,
            mask: u32,
            start: usize,
            set: u32,
            sign: f64,
            none: f64,
            total: &mut f64,
        ) {
            for k in start..u.pieces {
                if mask & (1 << k) == 0 {
                    continue;
                }
                let s = set | (1 << k);
                let a = u.subset(s);
                if a > none {
                    *total += sign * a;
                    dfs(u, mask, k + 1, s, -sign, none, total);
                }
            }
        }
        let mut singles = [0.0; UNION_PIECES];
        let mut mask = 0u32;
        for (k, a) in singles.iter_mut().enumerate().take(self.pieces) {
            *a = self.single(k);
            if *a > none {
                mask |= 1 << k;
            }
        }
        let mut total = 0.0;
        for (k, &a) in singles.iter().enumerate().take(self.pieces) {
            if mask & (1 << k) != 0 {
                total += a;
                dfs(self, mask, k + 1, 1 << k, -1.0, none, &mut total);
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn half(n: [f64; 2], c: f64) -> Prim {
        Prim::Half { n, c }
    }

    fn circle(cx: f64, cy: f64, r: f64) -> Prim {
        match conic([
            cx * cx + cy * cy - r * r,
            -2.0 * cx,
            -2.0 * cy,
            1.0,
            0.0,
            1.0,
        ]) {
            Conic::Ellipse(e) => e,
            _ => panic!("a circle"),
        }
    }

    fn segment(d: f64) -> f64 {
        let d = d.clamp(-1.0, 1.0);
        d.acos() - d * (1.0 - d * d).sqrt()
    }

    #[test]
    fn the_disc_and_a_half_plane() {
        assert!((area(&[UNIT_DISC]) - PI).abs() < 1e-14);
        for d in [-1.5, -0.99, -0.5, 0.0, 0.3, 0.999, 1.2] {
            // x ≥ d: the segment beyond the chord at d.
            for ang in [0.0f64, 0.7, 2.0, -2.5] {
                let n = [-ang.cos(), -ang.sin()];
                let got = area(&[UNIT_DISC, half(n, -d)]);
                assert!((got - segment(d)).abs() < 1e-13, "{d} {ang}: {got}");
            }
        }
        assert_eq!(area(&[UNIT_DISC, half([1.0, 0.0], -1.01)]), 0.0);
    }

    #[test]
    fn a_strip_and_a_square() {
        // −0.2 ≤ x ≤ 0.5.
        let got = area(&[UNIT_DISC, half([1.0, 0.0], 0.5), half([-1.0, 0.0], 0.2)]);
        let want = segment(-0.2) - segment(0.5);
        assert!((got - want).abs() < 1e-13);
        // The square [−0.5, 0.5]² inside: 1; the square [0, 2]²: a quarter.
        let sq = |lo: f64, hi: f64| {
            [
                UNIT_DISC,
                half([1.0, 0.0], hi),
                half([-1.0, 0.0], -lo),
                half([0.0, 1.0], hi),
                half([0.0, -1.0], -lo),
            ]
        };
        assert!((area(&sq(-0.5, 0.5)) - 1.0).abs() < 1e-13);
        assert!((area(&sq(0.0, 2.0)) - PI / 4.0).abs() < 1e-13);
        // A square corner at (0.6, 0.6) cutting the arc: x, y ≥ 0.6.
        let corner = [UNIT_DISC, half([-1.0, 0.0], -0.6), half([0.0, -1.0], -0.6)];
        // ∫_{0.6}^{0.8} (√(1 − x²) − 0.6) dx.
        let f = |x: f64| 0.5 * (x * (1.0 - x * x).sqrt() + x.asin()) - 0.6 * x;
        assert!((area(&corner) - (f(0.8) - f(0.6))).abs() < 1e-13);
    }

    /// The lens of the unit disc and a circle of radius r at distance d.
    fn lens(d: f64, r: f64) -> f64 {
        let a = ((d * d + 1.0 - r * r) / (2.0 * d)).clamp(-1.0, 1.0).acos();
        let b = ((d * d + r * r - 1.0) / (2.0 * d * r))
            .clamp(-1.0, 1.0)
            .acos();
        a + r * r * b
            - 0.5 * ((-d + 1.0 + r) * (d + 1.0 - r) * (d - 1.0 + r) * (d + 1.0 + r)).sqrt()
    }

    #[test]
    fn small_circles_across_the_boundary_between_samples() {
        // A circle of radius 0.02 crossing the unit circle between two of
        // the root search's 32 samples: its trigonometric polynomial on
        // the unit circle dips below 0 over a short arc with both samples
        // positive, where the extreme search must find it (and the
        // margin test must not skip it).
        for (phi, d, r) in [
            (0.5 * TAU / 32.0, 1.0, 0.02),
            (0.37 * TAU / 32.0, 0.99, 0.02),
            (7.5 * TAU / 32.0, 1.015, 0.02),
            (3.2, 1.0, 0.005),
        ] {
            let got = area(&[UNIT_DISC, circle(d * phi.cos(), d * phi.sin(), r)]);
            let want = lens(d, r);
            assert!(
                (got - want).abs() < 1e-12 * (1.0 + want),
                "{phi} {d} {r}: {got} {want}"
            );
        }
    }

    /// A deterministic stream of numbers in [0, 1).
    fn stream(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn a_union_is_the_inclusion_exclusion_of_its_subsets_areas_bit_for_bit() {
        let mut r = stream(7);
        for case in 0..200 {
            // Up to four pieces: circles, ellipses cut by a half-plane,
            // wedges of two half-planes.
            let count = 1 + case % 4;
            let mut pieces: Vec<Vec<Prim>> = Vec::new();
            for _ in 0..count {
                let (cx, cy) = (2.4 * r() - 1.2, 2.4 * r() - 1.2);
                let piece = match (r() * 3.0) as usize {
                    0 => vec![circle(cx, cy, 0.1 + 0.8 * r())],
                    1 => {
                        let a = TAU * r();
                        vec![
                            circle(cx, cy, 0.2 + 0.8 * r()),
                            half([a.cos(), a.sin()], 2.0 * r() - 1.0),
                        ]
                    }
                    _ => {
                        let (a, b) = (TAU * r(), TAU * r());
                        vec![
                            half([a.cos(), a.sin()], 2.0 * r() - 0.5),
                            half([b.cos(), b.sin()], 2.0 * r() - 0.5),
                        ]
                    }
                };
                pieces.push(piece);
            }
            let u = Union::new(pieces.iter().map(Vec::as_slice)).expect("room");
            for set in 1u32..(1 << count) {
                let mut prims = vec![UNIT_DISC];
                for (k, p) in pieces.iter().enumerate() {
                    if set & (1 << k) != 0 {
                        prims.extend_from_slice(p);
                    }
                }
                let want = area(&prims);
                let got = u.subset(set);
                assert_eq!(got.to_bits(), want.to_bits(), "case {case} set {set}");
            }
            // The union's area: at most the disc, at least each piece's.
            let all = u.covered(1.0e-12);
            assert!(all <= PI + 1e-12, "case {case}: {all}");
            for k in 0..count {
                assert!(all >= u.single(k) - 1e-12, "case {case}: {all}");
            }
        }
        // More pieces than it takes: none.
        let many = vec![vec![circle(0.0, 0.0, 0.5)]; UNION_PIECES + 1];
        assert!(Union::new(many.iter().map(Vec::as_slice)).is_none());
    }

    #[test]
    fn a_set_that_overflows_is_lost_and_its_area_unknown() {
        let mut s = Set::empty();
        for i in 0..9 {
            s.push(i as f64, i as f64 + 0.5);
        }
        assert!(s.lost);
        assert!(s.intersect(&Set::one(0.0, TAU)).lost);
        assert!(green(&UNIT_DISC, &Part::Arc(s)).is_nan());
        assert!(!Part::Arc(s).is_empty());
    }

    #[test]
    fn lens_and_ellipses() {
        // Two unit discs, centres d apart: the lens 2 acos(d/2) − (d/2)√(4 − d²).
        for d in [0.1, 0.8, 1.5, 1.99] {
            let got = area(&[UNIT_DISC, circle(d, 0.0, 1.0)]);
            let want = 2.0 * (d / 2.0f64).acos() - d / 2.0 * (4.0 - d * d).sqrt();
            assert!((got - want).abs() < 1e-12, "{d}: {got} {want}");
        }
        assert_eq!(area(&[UNIT_DISC, circle(2.01, 0.0, 1.0)]), 0.0);
        // An ellipse inside (area π a b) and around the disc (π).
        let e = |sa: f64, sb: f64, cx: f64| match conic([
            cx * cx / (sa * sa) - 1.0,
            -2.0 * cx / (sa * sa),
            0.0,
            1.0 / (sa * sa),
            0.0,
            1.0 / (sb * sb),
        ]) {
            Conic::Ellipse(e) => e,
            _ => panic!(),
        };
        assert!((area(&[UNIT_DISC, e(0.5, 0.2, 0.3)]) - PI * 0.1).abs() < 1e-12);
        assert!((area(&[UNIT_DISC, e(3.0, 2.0, 0.3)]) - PI).abs() < 1e-12);
        // An ellipse x²/4 + y²/0.25 ≤ 1 against the disc: by a fine sum.
        let got = area(&[UNIT_DISC, e(2.0, 0.5, 0.0)]);
        let n = 200_000;
        let mut want = 0.0;
        for i in 0..n {
            let x = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            let yc = (1.0 - x * x).sqrt();
            let ye = 0.5 * (1.0 - x * x / 4.0).sqrt();
            want += 2.0 * yc.min(ye) * 2.0 / n as f64;
        }
        assert!((got - want).abs() < 1e-6, "{got} {want}");
        // A small circle touching the boundary from inside and a tiny overlap.
        let got = area(&[UNIT_DISC, circle(0.0, 0.9, 0.1)]);
        assert!((got - PI * 0.01).abs() < 1e-7, "{got}");
        let got = area(&[UNIT_DISC, circle(0.0, 1.0 + 0.0999, 0.1)]);
        assert!(got > 0.0 && got < 1e-4, "{got}");
    }
}
