//! Step 1 of the fast method: per source and solid, a conservative
//! rectangle of pixels that the solid can shadow at all (its bounding box
//! projected from the whole source onto the receiving plane); other
//! pixels test nothing against it. For a sphere held inside a vertical
//! cylinder (the note's head in its body) only the box of its part not
//! deep inside counts ([`uncovered`]).
//!
//! **Invariant:** a pixel outside a solid's rectangle has no line of sight
//! to any point of the source that the solid could hide (and, for the
//! uncovered part, none that the other solid does not already hide).
//! **Tests:** `tests.rs` — `shadow_rectangles_are_conservative`,
//! `a_sphere_adds_nothing_outside_its_uncovered_part`.

use super::solids::Solid;
use crate::scene::{Shape, Surface};
use glam::DVec3;

/// A pixel rectangle, rows r0..=r1 and columns c0..=c1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Rect {
    pub(super) r0: usize,
    pub(super) r1: usize,
    pub(super) c0: u32,
    pub(super) c1: u32,
}

impl Rect {
    /// Whether it holds pixel (r, c).
    #[inline]
    pub(super) fn holds(&self, r: usize, c: usize) -> bool {
        self.r0 <= r && r <= self.r1 && self.c0 as usize <= c && c <= self.c1 as usize
    }

    /// Whether it meets the pixels of rows `r0..=r1` and columns `c0..=c1`.
    #[inline]
    pub(super) fn meets(&self, (r0, r1): (usize, usize), (c0, c1): (usize, usize)) -> bool {
        self.r0 <= r1 && r0 <= self.r1 && self.c0 as usize <= c1 && c0 <= self.c1 as usize
    }
}

/// Range of (x − o)·dir over the box [lo, hi].
pub(super) fn box_range(lo: DVec3, hi: DVec3, o: DVec3, dir: DVec3) -> (f64, f64) {
    let c = (lo + hi) * 0.5 - o;
    let h = (hi - lo) * 0.5;
    let mid = c.dot(dir);
    let ext = h.dot(dir.abs());
    (mid - ext, mid + ext)
}

/// The pixels of `surface` whose line of sight to some point within `rad`
/// of `s` may pass through the box [lo, hi]: a conservative rectangle, or
/// None when there is none.
///
/// A blocked segment p → q meets the box at x; with heights h above the
/// plane, p = x + (λ − 1)(x − q) and λ − 1 = (h_x − h_p)/(h_q − h_x), bounded
/// by interval arithmetic. When the box reaches the height of the source
/// (or the source reaches the plane) the shadow is unbounded: every pixel.
pub(super) fn shadow_rect(
    surface: &Surface,
    s: DVec3,
    rad: f64,
    lo: DVec3,
    hi: DVec3,
    m: f64,
) -> Option<Rect> {
    let (nx, ny) = (surface.nx, surface.ny);
    if nx == 0 || ny == 0 {
        return None;
    }
    let all = Some(Rect {
        r0: 0,
        r1: ny - 1,
        c0: 0,
        c1: (nx - 1) as u32,
    });
    let o = surface.centre_m;
    let hs = (s - o).dot(surface.normal);
    let (hq_min, hq_max) = (hs - rad, hs + rad);
    if hq_min.is_nan() || hq_min <= 2.0 * m {
        return all;
    }
    let (h_lo, h_hi) = box_range(lo, hi, o, surface.normal);
    if h_hi <= -m || h_lo >= hq_max + m {
        return None;
    }
    if h_hi >= hq_min - 2.0 * m {
        return all;
    }
    let lam_min = (h_lo - m).max(0.0) / (hq_max + m);
    let lam_max = (h_hi + m).max(0.0) / (hq_min - h_hi - m);
    let span = |dir: DVec3| {
        let (x_lo, x_hi) = box_range(lo, hi, o, dir);
        let sa = (s - o).dot(dir);
        let (d_lo, d_hi) = (x_lo - sa - rad, x_hi - sa + rad);
        let pr = [
            lam_min * d_lo,
            lam_min * d_hi,
            lam_max * d_lo,
            lam_max * d_hi,
        ];
        let p_lo = pr.iter().copied().fold(f64::INFINITY, f64::min);
        let p_hi = pr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let slack = 4.0 * m * (1.0 + lam_max);
        (x_lo + p_lo - slack, x_hi + p_hi + slack)
    };
    let (a_lo, a_hi) = span(surface.u);
    let (b_lo, b_hi) = span(surface.v);
    // Pixel centres: a = −w/2 + (c + ½) w/nx, b = h/2 − (r + ½) h/ny.
    let c_lo = (a_lo + surface.width_m / 2.0) * nx as f64 / surface.width_m - 0.5;
    let c_hi = (a_hi + surface.width_m / 2.0) * nx as f64 / surface.width_m - 0.5;
    let r_lo = (surface.height_m / 2.0 - b_hi) * ny as f64 / surface.height_m - 0.5;
    let r_hi = (surface.height_m / 2.0 - b_lo) * ny as f64 / surface.height_m - 0.5;
    if ![c_lo, c_hi, r_lo, r_hi].iter().all(|x| x.is_finite()) {
        return all;
    }
    let index = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
        let (lo, hi) = (lo.floor() - 1.0, hi.ceil() + 1.0);
        if hi < 0.0 || lo > (n - 1) as f64 {
            return None;
        }
        Some((lo.max(0.0) as usize, (hi.min((n - 1) as f64)) as usize))
    };
    let (c0, c1) = index(c_lo, c_hi, nx)?;
    let (r0, r1) = index(r_lo, r_hi, ny)?;
    Some(Rect {
        r0,
        r1,
        c0: c0 as u32,
        c1: c1 as u32,
    })
}

/// What of a solid may hide a line of sight that no other solid hides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Uncovered {
    /// No statement: all of it (its bounding box).
    Whole,
    /// At most what lies in this box.
    Part(DVec3, DVec3),
    /// Nothing: another solid holds all of it deep inside.
    Nothing,
}

/// The part of solid `i` that may matter on its own: points of it that
/// lie deeper than `delta` inside another solid never decide a line of
/// sight, as every segment through such a point also passes through that
/// solid (its exact test sees a chord at least `delta` long on either side
/// of the point, far beyond any rounding, where the first solid's exact
/// test may see a chord of rounding size only).
///
/// So the pixels where the solid's verdicts count are those whose lines of
/// sight may pass through the box returned (its shadow rectangle); at
/// every other pixel the other solid's verdicts already include the
/// solid's. For the note's person: the head sphere lies inside the body
/// cylinder but for the cap above the body's top, a box 13 cm wide and
/// 2 cm high instead of the head's 24 cm.
///
/// Worked out for a sphere inside a vertical cylinder (radially by more
/// than `delta`, and above its base): the part within `delta` of the
/// cylinder's top or above it. Every other pair says [`Uncovered::Whole`].
pub(super) fn uncovered(solids: &[Solid], i: usize, delta: f64) -> Uncovered {
    let Shape::Sphere {
        centre_m: c,
        radius_m: rho,
    } = solids[i].shape
    else {
        return Uncovered::Whole;
    };
    for other in solids {
        let Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } = other.shape
        else {
            continue;
        };
        let off = ((c.x - base_m.x).powi(2) + (c.z - base_m.z).powi(2)).sqrt();
        let (y0, y1) = (base_m.y, base_m.y + height_m);
        // (Written so that NaN fails. Solid i is a sphere, so `other` is
        // another solid.)
        let inside = off + rho <= radius_m - 2.0 * delta && c.y - rho >= y0 + 2.0 * delta;
        if !inside {
            continue;
        }
        let cut = y1 - 2.0 * delta;
        if c.y + rho <= cut {
            return Uncovered::Nothing;
        }
        // The widest slice of the sphere at or above `cut`, and some room
        // for the rounding of this computation.
        let half = if cut >= c.y {
            (rho * rho - (cut - c.y).powi(2)).max(0.0).sqrt()
        } else {
            rho
        } + delta;
        return Uncovered::Part(
            DVec3::new(c.x - half, cut - delta, c.z - half),
            DVec3::new(c.x + half, c.y + rho + delta, c.z + half),
        );
    }
    Uncovered::Whole
}
