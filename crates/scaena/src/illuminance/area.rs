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
//! slope does) and refined by safeguarded Newton steps to 10⁻¹³.
//!
//! **Invariant:** an empty region has area exactly 0 (no boundary part
//! survives); the area does not depend on the order of the primitives
//! beyond rounding. **Tests:** the unit tests below (the disc, a
//! half-plane → the circular segment, a strip, a lens of two discs, an
//! ellipse inside and around the disc, a square clipped) and
//! `tests/converged_disc.rs`.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::TAU;

/// A primitive region of the plane.
#[derive(Debug, Clone, Copy)]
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
fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

#[inline]
fn dot(u: [f64; 2], v: [f64; 2]) -> f64 {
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

/// A small set of intervals (sorted, disjoint).
#[derive(Clone, Copy)]
struct Set {
    v: [(f64, f64); 12],
    n: usize,
}

impl Set {
    fn one(lo: f64, hi: f64) -> Set {
        let mut s = Set {
            v: [(0.0, 0.0); 12],
            n: 0,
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
        if lo < hi && self.n < self.v.len() {
            self.v[self.n] = (lo, hi);
            self.n += 1;
        }
    }
    fn items(&self) -> &[(f64, f64)] {
        &self.v[..self.n]
    }
    fn intersect(&self, o: &Set) -> Set {
        let mut out = Set::empty();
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
    let lo = from.rem_euclid(TAU);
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
    let rho = al.hypot(be);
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
fn trig(p: &[f64; 6], m: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 5] {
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

#[inline]
fn eval(k: &[f64; 5], phi: f64) -> (f64, f64) {
    let (s, c) = phi.sin_cos();
    let (s2, c2) = (2.0 * s * c, c * c - s * s);
    (
        k[0] + k[1] * c + k[2] * s + k[3] * c2 + k[4] * s2,
        -k[1] * s + k[2] * c - 2.0 * k[3] * s2 + 2.0 * k[4] * c2,
    )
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

/// A root of g in [lo, hi] where g(lo), g(hi) have opposite signs
/// (`rising`: g(lo) < 0): safeguarded Newton.
fn root(k: &[f64; 5], mut lo: f64, mut hi: f64, rising: bool) -> f64 {
    let mut x = 0.5 * (lo + hi);
    for _ in 0..60 {
        let (g, d) = eval(k, x);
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
        x = if d != 0.0 && nx > lo && nx < hi {
            let step = (nx - x).abs();
            if step < 1.0e-14 {
                return nx;
            }
            nx
        } else {
            0.5 * (lo + hi)
        };
    }
    0.5 * (lo + hi)
}

/// A zero of g' in [lo, hi] where g'(lo), g'(hi) have opposite signs.
fn extreme(k: &[f64; 5], mut lo: f64, mut hi: f64) -> f64 {
    let up = eval(k, lo).1 < 0.0;
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if (eval(k, mid).1 < 0.0) == up {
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
    let mut g0 = g(0);
    let mut d0 = gd(0);
    for i in 0..SAMPLES {
        let (lo, hi) = (i as f64 * step, (i + 1) as f64 * step);
        let (g1, d1) = if i + 1 == SAMPLES {
            (g(0), gd(0))
        } else {
            (g(i + 1), gd(i + 1))
        };
        let neg0 = g0 <= 0.0;
        let neg1 = g1 <= 0.0;
        if neg0 != neg1 {
            // Entering g ≤ 0 (falling) or leaving it (rising).
            push(root(k, lo, hi, neg0), neg0);
        } else if (d0 < 0.0) != (d1 < 0.0) {
            // An extreme between: does g cross zero twice there?
            let x = extreme(k, lo, hi);
            let (gx, _) = eval(k, x);
            if (gx <= 0.0) != neg0 {
                push(root(k, lo, x, neg0), neg0);
                push(root(k, x, hi, !neg0), !neg0);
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

/// The area of the intersection of `prims` (their boundary parts inside
/// all the others, by Green's theorem). The intersection must be bounded
/// (include an ellipse).
pub(super) fn area(prims: &[Prim]) -> f64 {
    let mut total = 0.0;
    for (i, pi) in prims.iter().enumerate() {
        match *pi {
            Prim::Half { n, c } => {
                let nn = dot(n, n);
                let len = nn.sqrt();
                let x0 = [n[0] * c / nn, n[1] * c / nn];
                let t = [-n[1] / len, n[0] / len];
                let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                for (j, pj) in prims.iter().enumerate() {
                    if j == i || lo >= hi {
                        continue;
                    }
                    match *pj {
                        Prim::Half { n: n2, c: c2 } => {
                            let (k, r) = (dot(n2, t), c2 - dot(n2, x0));
                            if k > 0.0 {
                                hi = hi.min(r / k);
                            } else if k < 0.0 {
                                lo = lo.max(r / k);
                            } else if r < 0.0 {
                                hi = lo;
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
                                hi = lo;
                                continue;
                            }
                            let q = -0.5 * (be + disc.sqrt().copysign(be));
                            let (r1, r2) = if q == 0.0 {
                                let h = (disc.sqrt()) / (2.0 * al);
                                (-h, h)
                            } else {
                                let (x, y) = (q / al, ga / q);
                                (x.min(y), x.max(y))
                            };
                            lo = lo.max(r1);
                            hi = hi.min(r2);
                        }
                    }
                }
                if lo < hi {
                    total += 0.5 * cross(x0, t) * (hi - lo);
                }
            }
            Prim::Ellipse { m, a, b, .. } => {
                let mut set = Set::one(0.0, TAU);
                for (j, pj) in prims.iter().enumerate() {
                    if j == i || set.n == 0 {
                        continue;
                    }
                    let s = match *pj {
                        Prim::Half { n, c } => ellipse_in_half(m, a, b, n, c),
                        Prim::Ellipse { p, .. } => nonpositive(&trig(&p, m, a, b)),
                    };
                    set = set.intersect(&s);
                }
                let (mb, ma, ab) = (cross(m, b), cross(m, a), cross(a, b));
                for &(f0, f1) in set.items() {
                    let (s0, c0) = f0.sin_cos();
                    let (s1, c1) = f1.sin_cos();
                    total += 0.5 * (mb * (s1 - s0) + ma * (c1 - c0) + ab * (f1 - f0));
                }
            }
        }
    }
    total.max(0.0)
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
