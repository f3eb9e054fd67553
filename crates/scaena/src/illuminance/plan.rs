//! One source on one surface, prepared for the fast method ([`Plan`]):
//! its sub-source pattern, its reach and the safety margin, each solid's
//! shadow rectangle (step 1, `shadow_rect.rs`) and t-range, and for a soft
//! disc its pattern by coordinate (`silhouette.rs`). With the pixel
//! centres of the surface ([`Grid`]) it is all that the later steps read:
//! the row pass, the tiles, the walk and the disc pass take a `&Plan` and a
//! `&Grid` and nothing else of the scene but the solids.
//!
//! **Invariant:** [`Grid::point`] gives the same bits as
//! [`Surface::pixel_centre`], so both methods shade the same points.
//! **Test:** `tests.rs` — `grid_points_are_the_pixel_centres_bit_for_bit`.

use super::shadow_rect::{Rect, Uncovered, box_range, shadow_rect, uncovered};
use super::silhouette;
use super::solids::Solid;
use crate::scene::{Distribution, Source, Surface};
use crate::source::Pattern;
use glam::DVec3;

/// One source on one surface, prepared for the fast method.
pub(super) struct Plan<'a> {
    pub(super) source: &'a Source,
    pub(super) pattern: Pattern,
    /// Radius of a ball around the source centre holding every sub-source.
    pub(super) reach_m: f64,
    /// Safety margin of the conservative tests, metres.
    pub(super) margin_m: f64,
    /// Per solid, the pixels it may shadow.
    pub(super) rects: Vec<Option<Rect>>,
    /// Number of sub-sources (1 for a point).
    pub(super) subsources: usize,
    /// Per solid, parameters [t0, t1] outside which no point of a segment
    /// from the surface to a sub-source comes within 4m of the solid (by
    /// height above the surface).
    pub(super) t_range: Vec<[f64; 2]>,
    /// A soft disc's pattern by coordinate, for whole-disc verdicts.
    pub(super) disc: Option<silhouette::DiscPattern>,
    /// A soft disc's visibility with k sub-sources clear, at k:
    /// (k / n) as f32, the naive method's expression.
    pub(super) fractions: Vec<f32>,
    /// The surface is vertical (its normal has no y component).
    pub(super) vertical_plane: bool,
    /// Every pixel faces the source, which sends the same everywhere
    /// (isotropic, and far above the surface's plane next to any rounding):
    /// [`lit_factor`] is 1 everywhere.
    pub(super) all_lit: bool,
}

impl<'a> Plan<'a> {
    pub(super) fn new(surface: &Surface, source: &'a Source, solids: &[Solid]) -> Plan<'a> {
        let reach_m = source.emitter.bounding_radius_m();
        // Largest coordinate involved: rounding errors scale with it.
        let mut scale = surface.centre_m.abs().max_element() + surface.width_m + surface.height_m;
        scale = scale.max(source.position_m.abs().max_element() + reach_m);
        for so in solids {
            scale = scale
                .max(so.lo.abs().max_element())
                .max(so.hi.abs().max_element());
        }
        let margin_m = 1.0e-6 * (1.0 + scale);
        let uncovered: Vec<Uncovered> = (0..solids.len())
            .map(|i| uncovered(solids, i, 4.0 * margin_m))
            .collect();
        let rects = uncovered
            .iter()
            .zip(solids)
            .map(|(part, so)| {
                let (lo, hi) = match *part {
                    Uncovered::Whole => (so.lo, so.hi),
                    Uncovered::Part(lo, hi) => (lo, hi),
                    Uncovered::Nothing => return None,
                };
                shadow_rect(surface, source.position_m, reach_m, lo, hi, margin_m)
            })
            .collect();
        let pattern = Pattern::of(source);
        let subsources = match &pattern {
            Pattern::Point => 1,
            Pattern::Disc { offsets, .. } => offsets.len(),
            Pattern::Panel { points, .. } => points.len(),
        };
        let o = surface.centre_m;
        let hs = (source.position_m - o).dot(surface.normal);
        let t_range = solids
            .iter()
            .map(|so| {
                let (h_lo, h_hi) = box_range(so.lo, so.hi, o, surface.normal);
                let c = 4.0 * margin_m;
                let t0 = if hs + reach_m > 0.0 {
                    ((h_lo - c) / (hs + reach_m)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let t1 = if hs - reach_m > c {
                    ((h_hi + c) / (hs - reach_m)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                if t0 <= t1 { [t0, t1] } else { [0.0, 1.0] }
            })
            .collect();
        let fractions = match &pattern {
            Pattern::Disc { offsets, .. } => {
                let n = offsets.len();
                (0..=n).map(|k| (k as f64 / n as f64) as f32).collect()
            }
            _ => Vec::new(),
        };
        let disc = match &pattern {
            Pattern::Disc { offsets, .. } => Some(silhouette::DiscPattern::new(offsets)),
            _ => None,
        };
        Plan {
            source,
            pattern,
            reach_m,
            margin_m,
            rects,
            subsources,
            t_range,
            disc,
            fractions,
            vertical_plane: surface.normal.y == 0.0,
            all_lit: matches!(source.distribution, Distribution::Isotropic) && hs > margin_m,
        }
    }
}

/// The pixel centres of a surface, with the arithmetic of
/// [`Surface::pixel_centre`] (so the same bits).
pub(super) struct Grid<'a> {
    pub(super) surface: &'a Surface,
    /// In-plane coordinate along u of each column, along v of each row.
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
}

impl<'a> Grid<'a> {
    pub(super) fn new(surface: &'a Surface) -> Grid<'a> {
        Grid {
            surface,
            a: (0..surface.nx).map(|c| surface.pixel_uv(0, c).0).collect(),
            b: (0..surface.ny).map(|r| surface.pixel_uv(r, 0).1).collect(),
        }
    }
    #[inline]
    pub(super) fn point(&self, r: usize, c: usize) -> DVec3 {
        self.surface.centre_m + self.a[c] * self.surface.u + self.b[r] * self.surface.v
    }
}

/// The pixels of the strip of lines `first..last` (columns if `columns`):
/// its rows `r.0..r.1` and columns `c.0..c.1`.
pub(super) fn strip_span(
    surface: &Surface,
    columns: bool,
    (first, last): (usize, usize),
) -> ((usize, usize), (usize, usize)) {
    if columns {
        ((0, surface.ny), (first, last))
    } else {
        ((first, last), (0, surface.nx))
    }
}
