//! The hidden part of a converged disc as a union of convex regions, one
//! per solid: the fast way of `exact.rs`, with the walk over the pieces'
//! primitives (`arrange.rs`) behind it.
//!
//! The lines of sight from p through a convex solid form a convex cone, so
//! each solid with a closed form (`closed.rs`) hides a convex region R of
//! the disc's plane:
//!
//! - a sphere: an ellipse E;
//! - a vertical cylinder with no cap in reach: the wedge W of its tangent
//!   planes (two half-planes, or one);
//! - a cylinder with one cap in reach: W ∩ (H ∪ E), H the half-plane of
//!   the chord T₁T₂ and E the cap's ellipse, which touches W's lines at T₁
//!   and T₂. Its boundary is the part of each of W's lines on H's side
//!   (a ray up to T₁ or T₂) and the arc of E beyond the chord.
//!
//! The hidden area is that of D ∩ (R₁ ∪ … ∪ Rₙ), D the unit disc: Green's
//! ½ ∮ x × dx over the arcs of the circle inside some region and the parts
//! of each region's boundary segments inside D and inside no other region.
//! Only crossings between different regions' segments, and with the
//! circle, are needed: a region's own segments meet at its corners only,
//! and the chord's line is no boundary at all. That is what makes this
//! cheaper than the walk over the pieces' primitives (which crosses W's
//! lines with the chord's line and with E, where E touches them) — and
//! free of those tangencies.
//!
//! **One test per gap.** The crossings cut each segment into gaps; each gap
//! is tested once, at its middle: against the circle first (a gap outside
//! D counts nothing and is tested no further), then against the other
//! regions. A gap shorter than 10⁻¹² (of s on a line, of the angle on an
//! arc) counts nothing (its part of the area is of that order). A test
//! within 10⁻¹⁰ of a boundary fails, and so do a root that cannot be found
//! and a sum outside [0, π]: the caller then takes the walk of
//! `arrange.rs`.
//!
//! **Invariant:** a region apart from D (by more than rounding: what the
//! fast method's cones prove) changes no bit. Its crossings lie outside
//! D, where no gap counts; no point inside D is inside it; its own
//! segments count nothing (a sum of +0). So the fast method may leave out
//! the solids that its cones prove clear. **Tests:** below (closed forms,
//! random unions against `arrange.rs`, note-b's wall against the walk over
//! the pieces) and `tests/suite/fast_equals_naive.rs`.

// Negated comparisons are meant: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::area::{Prim, cross, dot, trig};
use super::arrange::{
    key, line_cut, line_side, middle, on_ellipse, parameter_of, quadratic_side, quartic_roots,
    sort_by_place, turn, unit,
};
use super::closed::Pieces;
use std::cell::RefCell;
use std::f64::consts::PI;

/// Most regions (bits 1..=MAX_REGIONS; bit 0 is the circle).
pub(super) const MAX_REGIONS: usize = 24;

/// Gaps shorter than this (of s on a line, of the angle on an arc) count
/// nothing.
const TINY: f64 = 1.0e-12;

/// The half-plane ν·x ≤ d, |ν| = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Line {
    nu: [f64; 2],
    d: f64,
}

impl Line {
    fn of(prim: &Prim) -> Option<Line> {
        let Prim::Half { n, c } = *prim else {
            return None;
        };
        let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
        let l = Line {
            nu: [n[0] / len, n[1] / len],
            d: c / len,
        };
        (l.d.is_finite() && l.nu[0].is_finite() && l.nu[1].is_finite()).then_some(l)
    }
    #[inline]
    fn test(&self, x: [f64; 2]) -> Option<bool> {
        line_side(self.nu, self.d, x)
    }
}

/// The ellipse P ≤ 0 with boundary m + A cos φ + B sin φ
/// (counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ellipse {
    p: [f64; 6],
    m: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
}

const CIRCLE: Ellipse = Ellipse {
    p: [-1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
    m: [0.0, 0.0],
    a: [1.0, 0.0],
    b: [0.0, 1.0],
};

impl Ellipse {
    fn of(prim: &Prim) -> Option<Ellipse> {
        let Prim::Ellipse { p, m, a, b } = *prim else {
            return None;
        };
        Some(Ellipse { p, m, a, b })
    }
    #[inline]
    fn test(&self, x: [f64; 2]) -> Option<bool> {
        quadratic_side(&self.p, x)
    }
    #[inline]
    fn at(&self, cs: [f64; 2]) -> [f64; 2] {
        on_ellipse(self.m, self.a, self.b, cs)
    }
}

/// Three-valued "and": false wins, then unknown.
#[inline]
fn and3(x: Option<bool>, y: Option<bool>) -> Option<bool> {
    match (x, y) {
        (Some(false), _) | (_, Some(false)) => Some(false),
        (Some(true), Some(true)) => Some(true),
        _ => None,
    }
}

/// Three-valued "or": true wins, then unknown.
#[inline]
fn or3(x: Option<bool>, y: Option<bool>) -> Option<bool> {
    match (x, y) {
        (Some(true), _) | (_, Some(true)) => Some(true),
        (Some(false), Some(false)) => Some(false),
        _ => None,
    }
}

/// One solid's hidden region: inside every line, and inside the ellipse
/// when there is one; with a cap, inside the chord's half-plane or the
/// cap's ellipse.
#[derive(Debug, Clone, Copy)]
pub(super) struct Region {
    lines: [Line; 2],
    nl: usize,
    ell: Option<Ellipse>,
    cap: Option<(Line, Ellipse)>,
}

/// What a solid's pieces make.
#[allow(clippy::large_enum_variant)]
pub(super) enum Built {
    /// Nothing hidden.
    Nothing,
    /// This region.
    One(Region),
    /// A form this module does not take (the caller walks the pieces).
    Unsupported,
}

const NO_LINE: Line = Line {
    nu: [1.0, 0.0],
    d: 0.0,
};

impl Region {
    /// The region of one solid's pieces ([`super::closed::pieces`]): one
    /// ellipse, one piece of lines, or (capped) W ∩ H and E.
    #[inline(always)]
    pub(super) fn of(ps: &Pieces) -> Built {
        let items = ps.items();
        let lines_of = |prims: &[Prim]| -> Option<([Line; 2], usize)> {
            if prims.len() > 2 {
                return None;
            }
            let mut out = [NO_LINE; 2];
            for (o, p) in out.iter_mut().zip(prims) {
                *o = Line::of(p)?;
            }
            Some((out, prims.len()))
        };
        let region = match items {
            [] => return Built::Nothing,
            [one] => match one.prims() {
                [e @ Prim::Ellipse { .. }] => Ellipse::of(e).map(|e| Region {
                    lines: [NO_LINE; 2],
                    nl: 0,
                    ell: Some(e),
                    cap: None,
                }),
                prims => lines_of(prims).map(|(lines, nl)| Region {
                    lines,
                    nl,
                    ell: None,
                    cap: None,
                }),
            },
            [w, e] => {
                let (Some(ell), [_]) = (e.prims().first().and_then(Ellipse::of), e.prims()) else {
                    return Built::Unsupported;
                };
                if ps.capped {
                    let Some((h, wedge)) = w.prims().split_last() else {
                        return Built::Unsupported;
                    };
                    match (Line::of(h), lines_of(wedge)) {
                        (Some(h), Some((lines, nl))) if nl > 0 => Some(Region {
                            lines,
                            nl,
                            ell: None,
                            cap: Some((h, ell)),
                        }),
                        _ => None,
                    }
                } else {
                    // The chord's half-plane holds everywhere: W ∩ (H ∪ E) = W.
                    lines_of(w.prims()).map(|(lines, nl)| Region {
                        lines,
                        nl,
                        ell: None,
                        cap: None,
                    })
                }
            }
            _ => None,
        };
        match region {
            Some(r) => Built::One(r),
            None => Built::Unsupported,
        }
    }

    fn lines(&self) -> &[Line] {
        &self.lines[..self.nl]
    }

    /// Whether x is inside (`None`: within [`AMBIGUOUS`] of a boundary
    /// that decides).
    #[inline]
    fn test(&self, x: [f64; 2]) -> Option<bool> {
        let mut r = Some(true);
        for l in self.lines() {
            r = and3(r, l.test(x));
            if r == Some(false) {
                return r;
            }
        }
        if let Some(e) = &self.ell {
            r = and3(r, e.test(x));
        }
        if let Some((h, e)) = &self.cap
            && r != Some(false)
        {
            r = and3(r, or3(h.test(x), e.test(x)));
        }
        r
    }
}

/// A boundary segment of one region.
#[derive(Debug, Clone, Copy)]
enum Seg {
    /// The points d ν + s t (t the direction with the inside on its left),
    /// s ∈ [lo, hi] ⊂ [−h, h] (its chord of D: an end at ±h is on the
    /// circle).
    Line {
        l: Line,
        t: [f64; 2],
        h: f64,
        lo: f64,
        hi: f64,
    },
    /// The ellipse's arc counter-clockwise from `from` over `span` of the
    /// pseudo-angle ([`key`]); `full`: the whole ellipse.
    Arc {
        e: Ellipse,
        from: [f64; 2],
        to: [f64; 2],
        k0: f64,
        span: f64,
        full: bool,
    },
}

impl Seg {
    /// The place of a crossing at `cs` on an arc (its pseudo-angle from
    /// the arc's start), if it lies inside the arc.
    #[inline]
    fn arc_place(k0: f64, span: f64, full: bool, cs: [f64; 2]) -> Option<f64> {
        let k = key(cs);
        if full {
            return Some(k);
        }
        let mut r = k - k0;
        if r < 0.0 {
            r += 4.0;
        }
        (r > 0.0 && r < span).then_some(r)
    }
}

/// A crossing on a curve: its place (s on a line, the pseudo-angle from
/// the start on an arc, the pseudo-angle on a closed curve) and where.
#[derive(Debug, Clone, Copy)]
struct Ev {
    key: f64,
    cs: [f64; 2],
}

/// Reused between calls: the segments (with their owners' bits) and their
/// crossings; index 0 is the circle (bit 1).
#[derive(Default)]
struct Scratch {
    segs: Vec<(Seg, u32)>,
    events: Vec<Vec<Ev>>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// The part of a line inside the other lines `restrict` (and the unit
/// disc), as a segment.
fn line_seg(l: Line, restrict: &[Line]) -> Option<Seg> {
    if !(l.d < 1.0 && l.d > -1.0) {
        return None;
    }
    let h = (1.0 - l.d * l.d).sqrt();
    let t = [-l.nu[1], l.nu[0]];
    let (mut lo, mut hi) = (-h, h);
    for r in restrict {
        // r.ν · (d ν + s t) ≤ r.d  ⟺  s k ≤ c.
        let k = dot(r.nu, t);
        let c = r.d - l.d * dot(r.nu, l.nu);
        if k > 0.0 {
            hi = hi.min(c / k);
        } else if k < 0.0 {
            lo = lo.max(c / k);
        } else if !(c >= 0.0) {
            return None;
        }
    }
    (lo < hi).then_some(Seg::Line { l, t, h, lo, hi })
}

/// The arc of an ellipse outside the half-plane h (where ν·x ≥ d), if it
/// is a proper arc: `Err(())` when the whole ellipse is outside.
fn arc_outside(e: Ellipse, h: Line) -> Result<Option<Seg>, ()> {
    let cut = line_cut(h.nu, h.d, e.m, e.a, e.b).ok_or(())?;
    if cut.g >= 1.0 {
        return Ok(None);
    }
    if cut.g <= -1.0 {
        return Err(());
    }
    // Outside H: cos(φ − φ₀) ≥ g, from φ₀ − δ to φ₀ + δ.
    let [from, to] = cut.at;
    let k0 = key(from);
    let mut span = key(to) - k0;
    if span < 0.0 {
        span += 4.0;
    }
    Ok(Some(Seg::Arc {
        e,
        from,
        to,
        k0,
        span,
        full: false,
    }))
}

fn full_arc(e: Ellipse) -> Seg {
    Seg::Arc {
        e,
        from: [1.0, 0.0],
        to: [1.0, 0.0],
        k0: 0.0,
        span: 4.0,
        full: true,
    }
}

/// The area of the unit disc covered by the union of `regions`, or `None`
/// when a check fails (see the module docs).
pub(super) fn union_area(regions: &[Region]) -> Option<f64> {
    if regions.len() > MAX_REGIONS {
        return None;
    }
    SCRATCH.with(|sc| {
        let mut sc = sc.borrow_mut();
        let Scratch { segs, events } = &mut *sc;
        union_in(regions, segs, events)
    })
}

fn union_in(
    regions: &[Region],
    segs: &mut Vec<(Seg, u32)>,
    events: &mut Vec<Vec<Ev>>,
) -> Option<f64> {
    segs.clear();
    segs.push((full_arc(CIRCLE), 1));
    // Which regions count: a region with a line that misses D is apart.
    let mut live = 0u32;
    for (r, reg) in regions.iter().enumerate() {
        let bit = 1u32 << (r + 1);
        if reg.lines().iter().any(|l| !(l.d > -1.0)) {
            continue;
        }
        // What the region is on D (read in place: a region is large).
        let (mut ls, mut ell, mut cap) = (reg.lines(), reg.ell.as_ref(), reg.cap.as_ref());
        if let Some((h, e)) = cap {
            if !(h.d > -1.0) {
                // H misses D: on D the region is E (which lies in W).
                (ls, ell, cap) = (&[], Some(e), None);
            } else if !(h.d < 1.0) {
                // H holds on D: the region is W there.
                cap = None;
            }
        }
        match cap {
            Some(&(h, ref e)) => {
                for (i, &l) in ls.iter().enumerate() {
                    let mut restrict = [h; 2];
                    let mut n = 1;
                    for (j, &o) in ls.iter().enumerate() {
                        if j != i {
                            restrict[n] = o;
                            n += 1;
                        }
                    }
                    if let Some(s) = line_seg(l, &restrict[..n]) {
                        segs.push((s, bit));
                    }
                }
                match arc_outside(*e, h) {
                    Ok(Some(s)) => segs.push((s, bit)),
                    Ok(None) => {}
                    Err(()) => return None,
                }
            }
            None => {
                for (i, &l) in ls.iter().enumerate() {
                    let other = if ls.len() == 2 {
                        &ls[1 - i..2 - i]
                    } else {
                        &[]
                    };
                    if let Some(s) = line_seg(l, other) {
                        segs.push((s, bit));
                    }
                }
                if let Some(e) = ell {
                    segs.push((full_arc(*e), bit));
                }
            }
        }
        live |= bit;
    }
    if live == 0 {
        return Some(0.0);
    }
    let n = segs.len();
    if events.len() < n {
        events.resize_with(n, Vec::new);
    }
    for list in events.iter_mut().take(n) {
        list.clear();
    }
    for i in 1..n {
        circle_crossings(segs, i, events)?;
        for j in i + 1..n {
            if segs[i].1 != segs[j].1 {
                crossings(segs, i, j, events)?;
            }
        }
    }
    let mut total = 0.0;
    for (i, list) in events.iter_mut().enumerate().take(n) {
        sort_by_place(list, |e| e.key);
        total += walk(regions, live, segs, i, list)?;
    }
    (total > -1.0e-9 && total < PI + 1.0e-9).then_some(total.clamp(0.0, PI))
}

/// The crossings of segment i with the circle, on both.
fn circle_crossings(segs: &[(Seg, u32)], i: usize, ev: &mut [Vec<Ev>]) -> Option<()> {
    match segs[i].0 {
        Seg::Line { l, t, h, lo, hi } => {
            for (end, s) in [(lo, -h), (hi, h)] {
                if end == s {
                    let cs = unit([l.d * l.nu[0] + s * t[0], l.d * l.nu[1] + s * t[1]]);
                    ev[0].push(Ev { key: key(cs), cs });
                }
            }
        }
        Seg::Arc {
            e, k0, span, full, ..
        } => {
            let mut found = [[0.0; 2]; 4];
            let nf = quartic_roots(trig(&CIRCLE.p, e.m, e.a, e.b), &mut found)?;
            for &cs in &found[..nf] {
                if let Some(place) = Seg::arc_place(k0, span, full, cs) {
                    ev[i].push(Ev { key: place, cs });
                    let c = unit(e.at(cs));
                    if !(c[0].is_finite() && c[1].is_finite()) {
                        return None;
                    }
                    ev[0].push(Ev { key: key(c), cs: c });
                }
            }
        }
    }
    Some(())
}

/// The crossings of segments i and j (of different regions), on both.
fn crossings(segs: &[(Seg, u32)], i: usize, j: usize, ev: &mut [Vec<Ev>]) -> Option<()> {
    match (segs[i].0, segs[j].0) {
        (
            Seg::Line {
                l: l1,
                t: t1,
                lo: lo1,
                hi: hi1,
                ..
            },
            Seg::Line {
                l: l2,
                t: t2,
                lo: lo2,
                hi: hi2,
                ..
            },
        ) => {
            let den = dot(l2.nu, t1);
            if den.abs() > 1.0e-15 {
                let s1 = (l2.d - l1.d * dot(l2.nu, l1.nu)) / den;
                let x = [l1.d * l1.nu[0] + s1 * t1[0], l1.d * l1.nu[1] + s1 * t1[1]];
                let s2 = dot(x, t2);
                if s1 > lo1 && s1 < hi1 && s2 > lo2 && s2 < hi2 {
                    ev[i].push(Ev {
                        key: s1,
                        cs: [0.0; 2],
                    });
                    ev[j].push(Ev {
                        key: s2,
                        cs: [0.0; 2],
                    });
                }
            }
        }
        (Seg::Line { .. }, Seg::Arc { .. }) => line_arc(segs, i, j, ev),
        (Seg::Arc { .. }, Seg::Line { .. }) => line_arc(segs, j, i, ev),
        (
            Seg::Arc {
                e: ei,
                k0: k0i,
                span: spi,
                full: fi,
                ..
            },
            Seg::Arc {
                e: ej,
                k0: k0j,
                span: spj,
                full: fj,
                ..
            },
        ) => {
            let mut found = [[0.0; 2]; 4];
            let nf = quartic_roots(trig(&ej.p, ei.m, ei.a, ei.b), &mut found)?;
            for &cs in &found[..nf] {
                let Some(pi) = Seg::arc_place(k0i, spi, fi, cs) else {
                    continue;
                };
                let csj = parameter_of(ej.m, ej.a, ej.b, ei.at(cs));
                if !(csj[0].is_finite() && csj[1].is_finite()) {
                    return None;
                }
                let Some(pj) = Seg::arc_place(k0j, spj, fj, csj) else {
                    continue;
                };
                ev[i].push(Ev { key: pi, cs });
                ev[j].push(Ev { key: pj, cs: csj });
            }
        }
    }
    Some(())
}

/// The crossings of line segment li and arc segment ei, on both.
fn line_arc(segs: &[(Seg, u32)], li: usize, ei: usize, ev: &mut [Vec<Ev>]) {
    let (
        Seg::Line { l, t, lo, hi, .. },
        Seg::Arc {
            e, k0, span, full, ..
        },
    ) = (segs[li].0, segs[ei].0)
    else {
        return;
    };
    let Some(cut) = line_cut(l.nu, l.d, e.m, e.a, e.b).filter(|c| c.crosses) else {
        return;
    };
    for cs in cut.at {
        let Some(place) = Seg::arc_place(k0, span, full, cs) else {
            continue;
        };
        let s = dot(e.at(cs), t);
        if s > lo && s < hi {
            ev[ei].push(Ev { key: place, cs });
            ev[li].push(Ev { key: s, cs });
        }
    }
}

/// Whether a point of segment i's gap counts: for the circle, inside
/// some region; for a region's segment, inside D (`in_disc`: known) and
/// inside no other region. `None`: a test too near a boundary.
#[inline]
fn counts(regions: &[Region], live: u32, own: u32, x: [f64; 2], in_disc: bool) -> Option<bool> {
    if own == 1 {
        let mut any = Some(false);
        for (r, reg) in regions.iter().enumerate() {
            if live & (1 << (r + 1)) != 0 {
                any = or3(any, reg.test(x));
                if any == Some(true) {
                    return any;
                }
            }
        }
        return any;
    }
    if !in_disc && !CIRCLE.test(x)? {
        return Some(false);
    }
    for (r, reg) in regions.iter().enumerate() {
        let bit = 1 << (r + 1);
        if bit != own && live & bit != 0 && reg.test(x)? {
            return Some(false);
        }
    }
    Some(true)
}

/// Whether the arc from u0 counter-clockwise to u1 (over `len` of the
/// pseudo-angle) turns by less than [`TINY`] (its chord is as long as the
/// angle then; the pseudo-angle alone is not a measure: it grows as φ²
/// near 0 and π).
#[inline]
fn short(u0: [f64; 2], u1: [f64; 2], len: f64) -> bool {
    let d = [u1[0] - u0[0], u1[1] - u0[1]];
    len < 2.0 && dot(d, d) < TINY * TINY
}

/// Green's sum over the counted gaps of segment i (events sorted).
fn walk(regions: &[Region], live: u32, segs: &[(Seg, u32)], i: usize, ev: &[Ev]) -> Option<f64> {
    let (seg, own) = segs[i];
    match seg {
        Seg::Line { l, t, lo, hi, .. } => {
            let mut sum = 0.0;
            let mut from = lo;
            for k in 0..=ev.len() {
                let to = if k == ev.len() { hi } else { ev[k].key };
                if to - from > TINY {
                    let sm = 0.5 * (from + to);
                    let x = [l.d * l.nu[0] + sm * t[0], l.d * l.nu[1] + sm * t[1]];
                    if counts(regions, live, own, x, true)? {
                        sum += 0.5 * l.d * (to - from);
                    }
                }
                from = to;
            }
            Some(sum)
        }
        Seg::Arc {
            e,
            from,
            to,
            span,
            full,
            ..
        } => {
            let (mb, ma, ab) = (cross(e.m, e.b), cross(e.m, e.a), cross(e.a, e.b));
            let green = |u0: [f64; 2], u1: [f64; 2], len: f64| {
                0.5 * (mb * (u1[1] - u0[1]) + ma * (u1[0] - u0[0]) + ab * turn(u0, u1, len))
            };
            let in_disc = own == 1;
            if full {
                if ev.is_empty() {
                    let x = e.at([1.0, 0.0]);
                    return Some(if counts(regions, live, own, x, in_disc)? {
                        PI * ab
                    } else {
                        0.0
                    });
                }
                // Gap g runs from event g to event g + 1 (cyclically).
                let ne = ev.len();
                let mut on = [false; 64];
                if ne > on.len() {
                    return None;
                }
                for g in 0..ne {
                    let (a, b) = (ev[g], ev[(g + 1) % ne]);
                    let mut len = b.key - a.key;
                    if g + 1 == ne {
                        len += 4.0;
                    }
                    on[g] = !short(a.cs, b.cs, len)
                        && counts(regions, live, own, e.at(middle(a.cs, b.cs, len)), in_disc)?;
                }
                let Some(off) = (0..ne).find(|&g| !on[g]) else {
                    return Some(PI * ab);
                };
                // Runs of counted gaps, from after a gap that is not; a run
                // of gaps s.. ends at the event where the next gap starts.
                let mut total = 0.0;
                let mut start: Option<usize> = None;
                for step in 1..=ne {
                    let g = (off + step) % ne;
                    if on[g] {
                        if start.is_none() {
                            start = Some(g);
                        }
                    } else if let Some(s) = start.take() {
                        let mut len = ev[g].key - ev[s].key;
                        if len <= 0.0 {
                            len += 4.0;
                        }
                        total += green(ev[s].cs, ev[g].cs, len);
                    }
                }
                Some(total)
            } else {
                // Gaps from the start, between events, to the end.
                let to_cs = |k: usize| -> ([f64; 2], f64) {
                    if k == ev.len() {
                        (to, span)
                    } else {
                        (ev[k].cs, ev[k].key)
                    }
                };
                let mut total = 0.0;
                let mut run: Option<([f64; 2], f64)> = None;
                let (mut u0, mut p0) = (from, 0.0);
                for k in 0..=ev.len() {
                    let (u1, p1) = to_cs(k);
                    let len = p1 - p0;
                    let on = !short(u0, u1, len)
                        && counts(regions, live, own, e.at(middle(u0, u1, len)), in_disc)?;
                    if on {
                        if run.is_none() {
                            run = Some((u0, p0));
                        }
                    } else if let Some((us, ps)) = run.take() {
                        total += green(us, u0, p0 - ps);
                    }
                    (u0, p0) = (u1, p1);
                }
                if let Some((us, ps)) = run {
                    total += green(us, u0, p0 - ps);
                }
                Some(total)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::arrange::{self, tests::Rng};
    use super::super::closed::{self, Hidden, Piece};
    use super::super::exact::Disc;
    use super::*;
    use glam::DVec3;
    use std::f64::consts::TAU;

    fn line(a: f64, d: f64) -> Line {
        Line {
            nu: [a.cos(), a.sin()],
            d,
        }
    }

    fn half_prim(l: Line) -> Prim {
        Prim::Half { n: l.nu, c: l.d }
    }

    fn ellipse(cx: f64, cy: f64, rx: f64, ry: f64, tilt: f64) -> Ellipse {
        Ellipse::of(&arrange::tests::ellipse(cx, cy, rx, ry, tilt)).expect("an ellipse")
    }

    fn ell_prim(e: Ellipse) -> Prim {
        Prim::Ellipse {
            p: e.p,
            m: e.m,
            a: e.a,
            b: e.b,
        }
    }

    fn lines_region(ls: &[Line]) -> Region {
        let mut lines = [NO_LINE; 2];
        lines[..ls.len()].copy_from_slice(ls);
        Region {
            lines,
            nl: ls.len(),
            ell: None,
            cap: None,
        }
    }

    fn ellipse_region(e: Ellipse) -> Region {
        Region {
            lines: [NO_LINE; 2],
            nl: 0,
            ell: Some(e),
            cap: None,
        }
    }

    /// The same region as pieces for `arrange.rs`.
    fn as_piece(r: &Region) -> Piece {
        let mut prims: Vec<Prim> = r.lines().iter().map(|&l| half_prim(l)).collect();
        if let Some(e) = r.ell {
            prims.push(ell_prim(e));
        }
        Piece::new(&prims)
    }

    #[test]
    fn closed_forms() {
        assert_eq!(union_area(&[]), Some(0.0));
        // A wedge holding the whole disc.
        let all = lines_region(&[line(0.3, 1.5), line(2.0, 1.2)]);
        assert_eq!(union_area(&[all]), Some(PI));
        // A half-plane: the circular segment.
        let d = 0.3f64;
        let seg = union_area(&[lines_region(&[line(0.7, -d)])]).expect("measured");
        let want = d.acos() - d * (1.0 - d * d).sqrt();
        assert!((seg - want).abs() < 1e-14, "{seg} {want}");
        // A disc inside, and one outside (exactly nothing).
        let small = union_area(&[ellipse_region(ellipse(0.2, -0.1, 0.3, 0.3, 0.0))]);
        assert!((small.expect("measured") - PI * 0.09).abs() < 1e-14);
        let out = union_area(&[ellipse_region(ellipse(2.0, 0.0, 0.3, 0.2, 0.4))]);
        assert_eq!(out, Some(0.0));
        // A strip |x| ≤ 0.5: π − 2 segments at d = 0.5.
        let strip = union_area(&[lines_region(&[line(0.0, 0.5), line(PI, 0.5)])]);
        let seg = 0.5f64.acos() - 0.5 * 0.75f64.sqrt();
        assert!((strip.expect("measured") - (PI - 2.0 * seg)).abs() < 1e-14);
        // A gap is short by its angle, not its pseudo-angle (which is δ²
        // for the arc from −δ to δ across φ = 0).
        let cs = |phi: f64| [phi.cos(), phi.sin()];
        let (a, b) = (cs(-1.0e-7), cs(1.0e-7));
        let mut len = key(b) - key(a);
        if len < 0.0 {
            len += 4.0;
        }
        assert!(len < TINY, "{len}");
        assert!(!short(a, b, len));
        assert!(short(cs(-1.0e-13), cs(1.0e-13), 0.0));
        // Two overlapping discs of radius 1/2 at ±0.25: twice the disc less the lens.
        let (r, c) = (0.5f64, 0.25f64);
        let lens = 2.0 * r * r * (c / r).acos() - 2.0 * c * (r * r - c * c).sqrt();
        let two = [
            ellipse_region(ellipse(-c, 0.0, r, r, 0.0)),
            ellipse_region(ellipse(c, 0.0, r, r, 0.0)),
        ];
        let got = union_area(&two).expect("measured");
        assert!((got - (2.0 * PI * r * r - lens)).abs() < 1e-13, "{got}");
    }

    fn random_region(r: &mut Rng) -> Region {
        if r.next() < 0.5 {
            let n = 1 + (r.next() * 2.0) as usize;
            let ls: Vec<Line> = (0..n)
                .map(|_| line(r.range(0.0, TAU), r.range(-1.2, 1.2)))
                .collect();
            lines_region(&ls)
        } else {
            ellipse_region(ellipse(
                r.range(-1.3, 1.3),
                r.range(-1.3, 1.3),
                r.range(0.05, 1.2),
                r.range(0.05, 1.2),
                r.range(0.0, PI),
            ))
        }
    }

    #[test]
    fn random_unions_match_the_walk_over_primitives() {
        let mut r = Rng(0x0dd_ba11_5ca3_a0b1);
        let (mut both, mut partial) = (0, 0);
        let mut worst = 0.0f64;
        for _ in 0..3000 {
            let n = 1 + (r.next() * 3.0) as usize;
            let regions: Vec<Region> = (0..n).map(|_| random_region(&mut r)).collect();
            let pieces: Vec<Piece> = regions.iter().map(as_piece).collect();
            let (Some(got), Some(want)) = (union_area(&regions), arrange::union_area(&pieces))
            else {
                continue;
            };
            both += 1;
            if want > 1e-3 && want < PI - 1e-3 {
                partial += 1;
            }
            worst = worst.max((got - want).abs());
        }
        assert!(both > 2950, "{both} of 3000 measured both ways");
        assert!(partial > 1000, "{partial} partly covered");
        assert!(worst < 1e-12, "worst difference {worst} {both} {partial}");
    }

    #[test]
    fn a_region_apart_from_the_disc_changes_no_bit() {
        let mut r = Rng(0x5eed_f00d_1234_5678);
        let mut checked = 0;
        for _ in 0..2000 {
            let n = 1 + (r.next() * 3.0) as usize;
            let mut regions: Vec<Region> = (0..n).map(|_| random_region(&mut r)).collect();
            let Some(before) = union_area(&regions) else {
                continue;
            };
            // An ellipse or a wedge wholly beyond 1.05, anywhere in the list.
            let a = r.range(0.0, TAU);
            let far = if r.next() < 0.5 {
                let (rx, ry) = (r.range(0.05, 0.8), r.range(0.05, 0.8));
                let dist = 1.05 + rx.max(ry) + r.range(0.0, 1.0);
                ellipse_region(ellipse(
                    dist * a.cos(),
                    dist * a.sin(),
                    rx,
                    ry,
                    r.range(0.0, PI),
                ))
            } else {
                lines_region(&[line(a, -1.05 - r.range(0.0, 1.0)), line(a + 1.0, 0.3)])
            };
            let at = (r.next() * (n + 1) as f64) as usize;
            regions.insert(at.min(n), far);
            let after = union_area(&regions).expect("measured");
            assert_eq!(before.to_bits(), after.to_bits(), "{before} {after}");
            checked += 1;
        }
        assert!(checked > 1900, "{checked}");
    }

    /// The regions of note-b's person seen from p against the walk over
    /// the same solids' pieces, for both soft lights, at wall points from
    /// the floor to above the body's top: (worst difference, points
    /// measured both ways, points with a cap, points in a penumbra).
    fn compare_on_wall(p: DVec3, s: DVec3, radius: f64, tally: &mut [usize; 3]) -> f64 {
        let shapes = crate::occluder::note_person_at(0.0, 2.5);
        let w = (p - s).normalize();
        let disc = Disc::facing(p, s, radius, w);
        let sight = disc.sight();
        let mut regions = Vec::new();
        let mut pieces: Vec<Piece> = Vec::new();
        for sh in &shapes {
            if matches!(sh, crate::scene::Shape::Sphere { .. })
                && shapes.iter().any(|b| closed::behind(sh, b, p))
            {
                continue;
            }
            let Hidden::Pieces(ps) = closed::pieces(sh, &sight) else {
                return 0.0;
            };
            if ps.capped {
                tally[1] += 1;
            }
            pieces.extend_from_slice(ps.items());
            match Region::of(&ps) {
                Built::One(r) => regions.push(r),
                Built::Nothing => {}
                Built::Unsupported => return 0.0,
            }
        }
        let (Some(got), Some(want)) = (union_area(&regions), arrange::union_area(&pieces)) else {
            return 0.0;
        };
        tally[0] += 1;
        if want > 1e-6 && want < PI - 1e-6 {
            tally[2] += 1;
        }
        (got - want).abs()
    }

    #[test]
    fn note_b_person_matches_the_walk_over_its_pieces() {
        let lights = [
            (DVec3::new(-1.5, 2.8, 0.5), 0.15),
            (DVec3::new(1.5, 2.0, 0.8), 0.3),
        ];
        let mut worst = 0.0f64;
        let mut tally = [0usize; 3];
        for (s, radius) in lights {
            for i in 0..120 {
                for j in 0..60 {
                    let p = DVec3::new(-3.0 + 0.05 * i as f64, 0.05 * j as f64, 5.0);
                    worst = worst.max(compare_on_wall(p, s, radius, &mut tally));
                }
            }
        }
        let [both, capped, penumbra] = tally;
        assert!(both > 14000, "{both} {capped} {penumbra} {worst}");
        assert!(capped > 500, "{capped} points with a cap in reach");
        assert!(penumbra > 500, "{penumbra} points in a penumbra");
        assert!(worst < 1e-11, "worst difference {worst}");
    }
}
