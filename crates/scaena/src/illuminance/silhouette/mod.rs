//! Every sub-source of a soft disc against one solid at once.
//!
//! In a penumbra the fast method needs a verdict for each sub-source. The
//! walk keeps verdicts from pixel to pixel (see `Walker`), but where the
//! silhouette of a solid crosses the disc, several of them expire at every
//! step. For a sphere and for a vertical cylinder there is a cheaper way:
//! seen from the pixel p, the lines of sight hidden by the solid are the
//! ones that pass within its radius of its centre (sphere) or axis
//! (cylinder, in the horizontal xz plane). With the disc's sub-source i at
//! q_i = s + R (a_i e₁ + b_i e₂) and d_i = q_i − p, w = p − c:
//!
//! - L(a, b) = |d|² is a quadratic polynomial in (a, b) and D(a, b) = d·w an
//!   affine one, with coefficients computed once per pixel;
//! - the squared distance δ² from c to the *line* through p and q_i is
//!   W − D²/L (W = |w|²), so X = L·W − D² = L·δ².
//!
//! Then, with a margin μ = 8m (m: the fast method's margin, which dwarfs
//! the exact test's rounding):
//!
//! - **clear** when X > L (r + μ)²: the line, hence the segment, stays
//!   farther than r + m from c (the segment is never closer than the line),
//!   the certificate of a clearance bound G > m. For a cylinder, also when
//!   the whole stretch of the line within r + μ of the axis runs above the
//!   top (or below the base) by more than μ;
//! - **hidden** when X < L (r − μ)² and, for a cylinder, the stretch of the
//!   line within r − μ of the axis meets the slab between base and top
//!   shrunk by μ: some point of the line then lies deeper than m inside the
//!   solid. That point is inside the solid's bounding box, so its parameter
//!   lies in the plan's t-range, which the caller checks to be inside
//!   (0, 1): the point is on the segment. This is the certificate of a
//!   hidden verdict;
//! - otherwise **unsure**: the caller tests that sub-source exactly.
//!
//! So every certain verdict is the exact test's verdict, and the result
//! stays bit-identical to the naive method. When the cylinder's base and
//! top are out of reach of the whole cone (heights bounded from the
//! t-range), the radial test alone decides: one quadratic polynomial in
//! (a, b), five products and five sums per sub-source. Otherwise the caps
//! are checked per sub-source (about fifty operations). The loops run over
//! the pattern stored by coordinate, eight sub-sources per vector
//! (`wide::f32x8`), without branches.
//!
//! The per-pixel coefficients are computed in f64; the per-sub-source
//! evaluation runs in f32, with a bound of its rounding (from bounds of
//! the magnitudes over the whole disc, see [`HeightBounds`] and
//! [`run_radial`]) added to every comparison's room: a sub-source within
//! that band of a boundary, about a micrometre on a stage, is unsure.
//!
//! # Why the margin covers the rounding
//!
//! The preconditions of [`classify`] keep every quantity well scaled: the
//! pixel is farther than 4R from the disc's centre (horizontally, for a
//! cylinder, with a line of sight no steeper than 1 in 8), so L stays
//! within a factor 9 of |d₀|², and every term of the expansions of L and D
//! is at most a few times |d||w|; the pixel is outside the solid's sphere or
//! infinite cylinder grown by 2μ. The computed X then differs from the
//! exact one by less than ~10⁻¹³ L W (in f64), while the band between
//! (r + m)² and (r + μ)² is 2 r (μ − m) ≥ 14 r m wide: with r > 2μ and
//! W < 12 scale² (m = 10⁻⁶ (1 + scale)) it is over a hundred times the
//! error. The heights
//! are checked with the same kind of room. A test checks the verdicts
//! against the exact test on thousands of random penumbrae on walls and
//! floors, and `tests/suite/fast_equals_naive.rs` checks whole renders bit for
//! bit.

use crate::scene::Shape;
use glam::DVec3;
use wide::{CmpGt, CmpLt, f32x8};

/// Margin of the verdicts, in units of the fast method's margin m.
const MARGIN_FACTOR: f64 = 8.0;

/// The plan's t-range must lie in [τ, 1 − τ]: every point a hidden
/// verdict rests on (inside the solid, so inside its bounding box) is then
/// a point of the segment, not of the line beyond it.
const TAU: f64 = 1.0e-6;

/// Lanes per vector (f32).
const LANES: usize = 8;

/// Vectors per word of 64 sub-sources.
const PER_WORD: usize = 64 / LANES;

/// A disc's sub-source pattern stored by coordinate, padded with zeros to
/// whole words of 64 (the padding's verdicts are masked off).
///
/// The sub-sources are stored in *slots*, ordered so that each vector of
/// eight is a compact cell of the disc ([`cells_of_eight`]): where a
/// silhouette crosses the disc, most vectors then lie wholly on one side
/// of it, and a vector whose sub-sources an earlier solid already hides is
/// skipped whole. Verdicts are per slot; [`DiscPattern::offset`] gives
/// the offsets of a slot's sub-source (the visibility is a count, so the
/// order changes nothing else).
#[derive(Debug, Clone)]
pub(super) struct DiscPattern {
    n: usize,
    /// The offsets (a, b) of each slot's sub-source.
    by_slot: Vec<[f64; 2]>,
    /// Per vector of 8 slots: a, b, a², ab, b² (computed in f64, rounded
    /// to f32).
    m32: Vec<[f32x8; 5]>,
    /// The largest |a| and the largest |b| of the offsets.
    extent: [f64; 2],
}

impl DiscPattern {
    pub(super) fn new(offsets: &[[f64; 2]]) -> DiscPattern {
        let n = offsets.len();
        let order = cells_of_eight(offsets);
        let len = n.div_ceil(64) * 64;
        let mut flat = vec![[0.0f64; 5]; len];
        for (x, &i) in flat.iter_mut().zip(&order) {
            let [a, b] = offsets[i];
            *x = [a, b, a * a, a * b, b * b];
        }
        let m32 = flat
            .chunks_exact(LANES)
            .map(|c| std::array::from_fn(|j| f32x8::new(std::array::from_fn(|l| c[l][j] as f32))))
            .collect();
        let extent = offsets.iter().fold([0.0f64; 2], |[ea, eb], [a, b]| {
            [ea.max(a.abs()), eb.max(b.abs())]
        });
        let by_slot = order.iter().map(|&i| offsets[i]).collect();
        DiscPattern {
            n,
            by_slot,
            m32,
            extent,
        }
    }

    /// The largest |a| and the largest |b| of the offsets: a sub-source
    /// moves by at most R (A |Δe₁| + B |Δe₂|) when the basis turns.
    pub(super) fn extent(&self) -> [f64; 2] {
        self.extent
    }

    /// The offsets (a, b) of the sub-source in slot `slot` (< the number
    /// of sub-sources): those of sub-source [`cells_of_eight`]`[slot]`.
    #[inline]
    pub(super) fn offset(&self, slot: usize) -> [f64; 2] {
        self.by_slot[slot]
    }

    /// Words of 64 sub-sources.
    #[cfg(test)]
    fn words(&self) -> usize {
        self.m32.len() / PER_WORD
    }

    /// The bits of word `wi` that stand for real sub-sources.
    fn valid(&self, wi: usize) -> u64 {
        let bits = self.n.saturating_sub(64 * wi).min(64);
        if bits == 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        }
    }
}

/// The sub-sources in cells of eight neighbours: the points are halved
/// again and again across their wider extent (a k-d split, cut at a
/// multiple of eight), so that every run of eight in the result, but
/// perhaps the last, is one compact cell. Deterministic (ties by index).
fn cells_of_eight(offsets: &[[f64; 2]]) -> Vec<usize> {
    fn split(idx: &mut [usize], offsets: &[[f64; 2]]) {
        if idx.len() <= LANES {
            return;
        }
        let extent = |k: usize| {
            let (lo, hi) = idx
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(offsets[i][k]), hi.max(offsets[i][k]))
                });
            hi - lo
        };
        let k = if extent(0) >= extent(1) { 0 } else { 1 };
        idx.sort_by(|&i, &j| offsets[i][k].total_cmp(&offsets[j][k]).then(i.cmp(&j)));
        let half = idx.len().div_ceil(LANES) / 2 * LANES;
        let (a, b) = idx.split_at_mut(half);
        split(a, offsets);
        split(b, offsets);
    }
    let mut idx: Vec<usize> = (0..offsets.len()).collect();
    split(&mut idx, offsets);
    idx
}

/// The disc as seen from one receiving point.
#[derive(Debug, Clone, Copy)]
pub(super) struct Frame {
    /// The receiving point.
    pub p: DVec3,
    /// The disc's centre.
    pub s: DVec3,
    /// Its radius R and its basis at p (facing p).
    pub radius: f64,
    pub e1: DVec3,
    pub e2: DVec3,
}

/// What the caller knows about the solid and the source (from its plan).
#[derive(Debug, Clone, Copy)]
pub(super) struct Context {
    /// The fast method's margin m, metres.
    pub margin_m: f64,
    /// Parameters [t₀, t₁] that hold every point of every line of sight
    /// that lies inside the solid's bounding box (by height above the
    /// receiving plane).
    pub t_range: [f64; 2],
    /// The receiving plane is vertical (its normal has no y component): a
    /// point within r of a vertical axis then has its height above the
    /// plane inside the cylinder's bounding box.
    pub vertical_plane: bool,
    /// Radius of a ball around `s` holding every sub-source.
    pub reach_m: f64,
    /// Extra margins, metres, horizontal (xz) and vertical (y); zero for
    /// one pixel. Verdicts proved with them still hold for lines of sight
    /// whose points move by up to this much horizontally and vertically
    /// (a tile's verdicts, see `Tiles`).
    pub widen_m: [f64; 2],
}

/// Expansion of |d|² and d·w for d = d0 + a A + b B, as coefficients of
/// (1, a, b, a², ab, b²) and (1, a, b).
fn expand(d0: [f64; 3], ax: [f64; 3], bx: [f64; 3], w: [f64; 3]) -> ([f64; 6], [f64; 3]) {
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    (
        [
            dot(d0, d0),
            2.0 * dot(d0, ax),
            2.0 * dot(d0, bx),
            dot(ax, ax),
            2.0 * dot(ax, bx),
            dot(bx, bx),
        ],
        [dot(d0, w), dot(ax, w), dot(bx, w)],
    )
}

/// The radial test of every sub-source: L = l·(1, a, b, a², ab, b²),
/// D = g·(1, a, b), W = |w|², k_out = (r + μ)², k_in = (r − μ)², and an
/// upper bound of L over the disc.
struct Radial {
    l: [f64; 6],
    g: [f64; 3],
    w2: f64,
    k_out: f64,
    k_in: f64,
    l_max: f64,
}

impl Radial {
    /// P(a, b) = L (W − k_out) − D² as coefficients of (1, a, b, a², ab,
    /// b²): P > 0 ⇔ the line stays farther than r + μ from the centre.
    fn clear_poly(&self) -> [f64; 6] {
        let k = self.w2 - self.k_out;
        let [g0, g1, g2] = self.g;
        let sq = [
            g0 * g0,
            2.0 * g0 * g1,
            2.0 * g0 * g2,
            g1 * g1,
            2.0 * g1 * g2,
            g2 * g2,
        ];
        std::array::from_fn(|j| self.l[j] * k - sq[j])
    }
}

/// A cylinder's heights, when they are not proved for the whole cone:
/// y = (p_y − y₀ − μ, y₁ − μ − p_y, 2μ) and h, the vertical part of d as
/// coefficients of (1, a, b).
struct Heights {
    y: [f64; 3],
    h: [f64; 3],
}

/// Classify every sub-source of the disc against one solid. Sets in
/// `hidden` the sub-sources the solid certainly hides and in `unsure` those
/// that need the exact test; the rest are certainly clear — except that a
/// vector of eight slots all set in `known` (hidden by an earlier solid) is
/// skipped, its slots left neither hidden nor unsure. Returns false,
/// leaving both untouched, when the solid is not a sphere or a vertical
/// cylinder or the geometry is outside the preconditions (the caller then
/// uses the general method).
pub(super) fn classify(
    shape: &Shape,
    frame: &Frame,
    ctx: &Context,
    pattern: &DiscPattern,
    known: &[u64],
    hidden: &mut [u64],
    unsure: &mut [u64],
) -> bool {
    let m = ctx.margin_m;
    let [wh, wv] = ctx.widen_m;
    if !(wh >= 0.0 && wv >= 0.0) {
        return false;
    }
    // Margins across the axis (horizontal) and along it (vertical); a
    // sphere's, every way.
    let (mu_h, mu_v) = (MARGIN_FACTOR * m + wh, MARGIN_FACTOR * m + wv);
    let mu = MARGIN_FACTOR * m + wh.hypot(wv);
    let (p, s, rr) = (frame.p, frame.s, frame.radius);
    let d0 = s - p;
    let (ax, bx) = (rr * frame.e1, rr * frame.e2);
    let [t0, t1] = ctx.t_range;
    // Hidden verdicts rest on a point inside the solid, hence inside its
    // bounding box, hence at a parameter in the t-range: inside (0, 1).
    let t_inside = t0 >= TAU && t1 <= 1.0 - TAU;
    if !t_inside {
        return false;
    }
    let reach = ctx.reach_m.max(rr);
    match *shape {
        Shape::Sphere { centre_m, radius_m } => {
            let l0 = d0.length();
            let w = p - centre_m;
            let w2 = w.length_squared();
            // (Written so that NaN fails: every comparison is then false.)
            let well_posed =
                radius_m > 2.0 * mu && l0 > 4.0 * reach && w2 > (radius_m + 2.0 * mu).powi(2);
            if !well_posed {
                return false;
            }
            let (l, g) = expand(d0.to_array(), ax.to_array(), bx.to_array(), w.to_array());
            let radial = Radial {
                l,
                g,
                w2,
                k_out: (radius_m + mu).powi(2),
                k_in: (radius_m - mu).powi(2),
                l_max: (l0 + 1.01 * rr).powi(2),
            };
            // The closest point of a line within r of the centre lies in
            // the bounding box: nothing else to check.
            run_radial(&radial, pattern, known, hidden, unsure);
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let d0_xz = (d0.x * d0.x + d0.z * d0.z).sqrt();
            let w = [p.x - base_m.x, 0.0, p.z - base_m.z];
            let w2 = w[0] * w[0] + w[2] * w[2];
            let well_posed = radius_m > 2.0 * mu_h
                && d0_xz > 4.0 * reach
                && 8.0 * d0_xz > d0.length()
                && w2 > (radius_m + 2.0 * mu_h).powi(2);
            if !well_posed {
                return false;
            }
            let flat = |v: DVec3| [v.x, 0.0, v.z];
            let (l, g) = expand(flat(d0), flat(ax), flat(bx), w);
            let ab_xz = (ax.x * ax.x + ax.z * ax.z + bx.x * bx.x + bx.z * bx.z).sqrt();
            let radial = Radial {
                l,
                g,
                w2,
                k_out: (radius_m + mu_h).powi(2),
                k_in: (radius_m - mu_h).powi(2),
                l_max: (d0_xz + 1.01 * ab_xz).powi(2),
            };
            let (y0, y1) = (base_m.y, base_m.y + height_m);
            // Heights of every point of every line of sight with a
            // parameter in the t-range (bilinear in t and q_y: extremes at
            // the corners). On a vertical plane the closest point of a line
            // within r of the axis lies in the t-range.
            let (qlo, qhi) = (s.y - ctx.reach_m, s.y + ctx.reach_m);
            let ys = [t0, t1].map(|t| [qlo, qhi].map(|q| p.y + t * (q - p.y)));
            let ys = ys.as_flattened();
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // Which of base and top may matter (on a vertical plane the
            // heights in the t-range bound them; elsewhere both may).
            let base = !(ctx.vertical_plane && lo > y0 + 2.0 * mu_v);
            let top = !(ctx.vertical_plane && hi < y1 - 2.0 * mu_v);
            let heights = Heights {
                y: [p.y - y0 - mu_v, y1 - mu_v - p.y, 2.0 * mu_v],
                h: [d0.y, ax.y, bx.y],
            };
            match (base, top) {
                (false, false) => run_radial(&radial, pattern, known, hidden, unsure),
                (false, true) => {
                    run_heights::<false, true>(&radial, &heights, pattern, known, hidden, unsure)
                }
                (true, false) => {
                    run_heights::<true, false>(&radial, &heights, pattern, known, hidden, unsure)
                }
                (true, true) => {
                    run_heights::<true, true>(&radial, &heights, pattern, known, hidden, unsure)
                }
            }
        }
        Shape::Box { .. } => return false,
    }
    true
}

/// `x` as an f32 no nearer to zero than `x`: a threshold rounded so that
/// it only grows stricter (rounding to f32 moves a value by less than 10⁻⁷
/// of it).
fn away_from_zero_f32(x: f64) -> f32 {
    (x * (1.0 + 1.0e-6)) as f32
}

/// The bits of one vector in a word.
const VECTOR: u64 = (1 << LANES) - 1;

/// Whether vector `j` of a word is wholly in `known` (hidden by an earlier
/// solid): it needs no verdict from this one.
fn known_vector(known: u64, j: usize) -> bool {
    (known >> (LANES * j)) & VECTOR == VECTOR
}

/// Nothing certain: every real sub-source to be tested exactly (but those
/// of vectors wholly in `known`, which need no verdict).
fn all_unsure(pat: &DiscPattern, known: &[u64], hidden: &mut [u64], unsure: &mut [u64]) {
    for wi in 0..pat.m32.len() / PER_WORD {
        let skipped = (0..PER_WORD)
            .filter(|&j| known_vector(known[wi], j))
            .fold(0u64, |m, j| m | VECTOR << (LANES * j));
        hidden[wi] = 0;
        unsure[wi] = pat.valid(wi) & !skipped;
    }
}

/// Clear: P > 0. Hidden: P + (k_out − k_in) L < 0, which P < −(k_out −
/// k_in) L_max implies. Five products and five sums per sub-source, in
/// f32, eight sub-sources per vector.
///
/// The f32 value of P differs from the f64 one by at most 9ε₃₂ Σ|c_j|
/// (ε₃₂ = 2⁻²⁴): the coefficients and the pattern rounded to f32 (2ε
/// each term, as |a|, |b| ≤ 1) and six sums of products (γ₆). Both
/// verdicts keep that much room, `slack` = 10⁻⁶ Σ|c_j| > 16ε Σ|c_j|; on a
/// stage it is a band about a micrometre wide, so it leaves almost nothing
/// unsure.
fn run_radial(
    c: &Radial,
    pat: &DiscPattern,
    known: &[u64],
    hidden: &mut [u64],
    unsure: &mut [u64],
) {
    let q = c.clear_poly();
    let slack = 1.0e-6 * q.iter().map(|x| x.abs()).sum::<f64>();
    let [c0, c1, c2, c3, c4, c5] = q.map(|x| f32x8::splat(x as f32));
    let clear_at = away_from_zero_f32(slack);
    let hidden_at = away_from_zero_f32(-(c.k_out - c.k_in) * c.l_max - slack);
    // f32 overflow must not help: if anything is not finite in f32, say
    // nothing is certain.
    let thresholds_ok = slack > 1.0e-20
        && clear_at.is_finite()
        && hidden_at.is_finite()
        && q.iter().all(|x| (*x as f32).is_finite());
    if !thresholds_ok {
        all_unsure(pat, known, hidden, unsure);
        return;
    }
    let (clear_above, deep) = (f32x8::splat(clear_at), f32x8::splat(hidden_at));
    for (wi, word) in pat.m32.chunks_exact(PER_WORD).enumerate() {
        let valid = pat.valid(wi);
        let (mut cw, mut hw) = (0u64, 0u64);
        for (j, [a, b, aa, ab, bb]) in word.iter().enumerate() {
            if known_vector(known[wi], j) {
                cw |= VECTOR << (LANES * j);
                continue;
            }
            let p = c0 + c1 * *a + c2 * *b + c3 * *aa + c4 * *ab + c5 * *bb;
            cw |= (p.cmp_gt(clear_above).move_mask() as u64) << (LANES * j);
            hw |= (p.cmp_lt(deep).move_mask() as u64) << (LANES * j);
        }
        hidden[wi] = hw & valid;
        unsure[wi] = !(cw | hw) & valid;
    }
}

/// The radial test with a cylinder's caps (`BASE`, `TOP`: those that may
/// matter; the others are out of reach of every line of sight that comes
/// within r of the axis), per sub-source:
///
/// - clear when the line stays farther than r + μ from the axis, or when
///   the whole stretch of it within r + μ of the axis (t* ± √(L k_out −
///   X) / L) runs above y₁ + μ or below y₀ − μ;
/// - hidden when the stretch within r − μ of the axis (t* ± √(L k_in −
///   X) / L) meets the slab (y₀ + μ, y₁ − μ): a point there lies deeper
///   than μ, inside the bounding box, so at a parameter in the t-range.
///
/// With e_lo = (p_y − y₀ − μ) L − D d_y and e_hi = (y₁ − μ − p_y) L + D d_y
/// (L times the margins of the closest point's height), and squared to
/// need no root.
fn run_heights<const BASE: bool, const TOP: bool>(
    c: &Radial,
    hgt: &Heights,
    pat: &DiscPattern,
    known: &[u64],
    hidden: &mut [u64],
    unsure: &mut [u64],
) {
    let bounds = HeightBounds::new(c, hgt);
    let Some(t) = bounds.thresholds() else {
        all_unsure(pat, known, hidden, unsure);
        return;
    };
    let sp = |x: f64| f32x8::splat(x as f32);
    let [l0, l1, l2, l3, l4, l5] = c.l.map(sp);
    let [g0, g1, g2] = c.g.map(sp);
    let [h0, h1, h2] = hgt.h.map(sp);
    let [ylo, yhi, two_mu] = hgt.y.map(sp);
    let (w2, k_out, k_in) = (sp(c.w2), sp(c.k_out), sp(c.k_in));
    let [t_rad, t_e, t_sq_in, t_a, t_sq_out] = t.map(f32x8::splat);
    for (wi, word) in pat.m32.chunks_exact(PER_WORD).enumerate() {
        let (mut cw, mut hw) = (0u64, 0u64);
        for (j, [a, b, aa, ab, bb]) in word.iter().enumerate() {
            if known_vector(known[wi], j) {
                cw |= VECTOR << (LANES * j);
                continue;
            }
            let (a, b) = (*a, *b);
            let l = l0 + l1 * a + l2 * b + l3 * *aa + l4 * *ab + l5 * *bb;
            let d = g0 + g1 * a + g2 * b;
            let dy = h0 + h1 * a + h2 * b;
            let x = l * w2 - d * d;
            let (room_in, room_out) = (l * k_in - x, x - l * k_out);
            let mut clear = room_out.cmp_gt(t_rad);
            if clear.move_mask() == VECTOR as i32 {
                // All eight clear of the infinite cylinder: no cap can
                // change that.
                cw |= VECTOR << (LANES * j);
                continue;
            }
            let ddy = d * dy;
            let e_lo = ylo * l - ddy;
            let e_hi = yhi * l + ddy;
            let mut inside = room_in.cmp_gt(t_rad);
            // All eight within r − μ of the axis with the closest point
            // between the caps (e > 0 for those that matter): hidden, the
            // caps' finer tests can only agree.
            let mut deep = inside;
            if BASE {
                deep &= e_lo.cmp_gt(t_e);
            }
            if TOP {
                deep &= e_hi.cmp_gt(t_e);
            }
            if deep.move_mask() == VECTOR as i32 {
                hw |= VECTOR << (LANES * j);
                continue;
            }
            let dy2 = dy * dy;
            let within_in = dy2 * room_in;
            let within_out = f32x8::ZERO - dy2 * room_out;
            if BASE {
                let e = e_lo;
                inside &= e.cmp_gt(t_e) | (within_in - e * e).cmp_gt(t_sq_in);
                let a = f32x8::ZERO - e - two_mu * l;
                clear |= a.cmp_gt(t_a) & (a * a - within_out).cmp_gt(t_sq_out);
            }
            if TOP {
                let e = e_hi;
                inside &= e.cmp_gt(t_e) | (within_in - e * e).cmp_gt(t_sq_in);
                let a = f32x8::ZERO - e - two_mu * l;
                clear |= a.cmp_gt(t_a) & (a * a - within_out).cmp_gt(t_sq_out);
            }
            cw |= (clear.move_mask() as u64) << (LANES * j);
            hw |= (inside.move_mask() as u64) << (LANES * j);
        }
        let valid = pat.valid(wi);
        hidden[wi] = hw & valid;
        unsure[wi] = !(cw | hw) & valid;
    }
}

/// Bounds, over the whole disc, of the magnitudes in [`run_heights`], and
/// from them how far its f32 values may be from exact (u = 2⁻²⁴, the unit
/// roundoff of f32).
///
/// Each of L, D, d_y is a sum of products of coefficients and pattern
/// values (|a|, |b| ≤ 1), both rounded to f32: within 8u of its bound
/// (Lb = Σ|l_j|, Db = Σ|g_j|, Hb = Σ|h_j|). Carrying that through the
/// operations after it (each rounding adds at most u of its operands'
/// bounds) gives, with Xb = Lb W + Db², K = Lb k_out + Xb, Eb = y Lb + Db Hb
/// (y the larger height margin) and Ab = Eb + 2μ Lb:
///
/// - X within 12u Xb; L k − X (either k) within 13u K;
/// - e_lo, e_hi within 20u Eb; a_lo, a_hi within 22u Ab;
/// - d_y² (L k − X) within 33u Hb² K; e² within 41u Eb²; a² within 45u Ab²;
///   the differences compared: 34u Hb² K + 42u Eb² and 34u Hb² K + 46u Ab².
///
/// Every comparison keeps twice that room (then rounded to f32 upwards),
/// so a certain verdict in f32 is a certain verdict of the exact
/// conditions. Magnitudes so small that f32 would lose its relative
/// precision (subnormals) make every sub-source unsure instead.
struct HeightBounds {
    lb: f64,
    db: f64,
    hb: f64,
    k: f64,
    e: f64,
    a: f64,
}

impl HeightBounds {
    fn new(c: &Radial, hgt: &Heights) -> HeightBounds {
        let sum = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
        let (lb, db, hb) = (sum(&c.l), sum(&c.g), sum(&hgt.h));
        let xb = lb * c.w2 + db * db;
        let y = hgt.y[0].abs().max(hgt.y[1].abs());
        let eb = y * lb + db * hb;
        HeightBounds {
            lb,
            db,
            hb,
            k: lb * c.k_out.max(c.k_in) + xb,
            e: eb,
            a: eb + hgt.y[2] * lb,
        }
    }

    /// The rooms [radial, e, e² against d_y² (L k_in − X), a, a² against
    /// d_y² (L k_out − X)] as f32, or None when the magnitudes are out of
    /// f32's normal range.
    fn thresholds(&self) -> Option<[f32; 5]> {
        let normal = |x: f64| x == 0.0 || (1.0e-9..1.0e12).contains(&x);
        let in_range = self.lb > 1.0e-9 && normal(self.db) && normal(self.hb) && self.k < 1.0e24;
        if !in_range {
            return None;
        }
        let u = f64::from(f32::EPSILON) / 2.0;
        let (h2k, e2, a2) = (self.hb * self.hb * self.k, self.e * self.e, self.a * self.a);
        let t_rad = 2.0 * 13.0 * u * self.k;
        let t_e = 2.0 * 20.0 * u * self.e;
        let t_a = 2.0 * 22.0 * u * self.a;
        let t_sq_in = 2.0 * u * (34.0 * h2k + 42.0 * e2);
        let t_sq_out = 2.0 * u * (34.0 * h2k + 46.0 * a2);
        let t = [t_rad, t_e, t_sq_in, t_a, t_sq_out].map(away_from_zero_f32);
        t.iter().all(|x| x.is_finite()).then_some(t)
    }
}

#[cfg(test)]
mod tests;
