//! Step 4 of the fast method: tile verdicts. Tiles of 4 × 4 pixels whose
//! cones to the whole source one clearance verdict at the tile's centre
//! decides, with room for the corners, are left out of the walk: clear
//! (visibility 1), or hidden by one solid (0). [`TileSpan`] is a tile's
//! centre and reach, which the disc pass (`discs.rs`) shares.
//!
//! **Invariant:** a tile's verdict holds for the cone of every one of its
//! pixels. **Tests:** `tests.rs` — `tile_cones_hold_at_every_pixel`,
//! `tile_cones_need_their_room`.

use super::clearance::{certify, clearance, xz_y};
use super::plan::{Grid, Plan};
use super::solids::Solid;
use super::tally::Tally;
use crate::scene::Shape;
use crate::source::Pattern;
use glam::DVec3;

/// Rows and columns of a tile of pixels (see [`tile_cone`] and the
/// private `discs` module).
pub(super) const TILE_R: usize = 4;

pub(super) const TILE_C: usize = 4;

/// The tiles of `TILE_R` × `TILE_C` pixels that cover a strip: rows
/// `r.0..r.1` and columns `c.0..c.1`.
pub(super) struct TileGrid {
    /// First tile row and column, tile columns, tiles.
    pub(super) tr0: usize,
    pub(super) tc0: usize,
    pub(super) ntc: usize,
    pub(super) count: usize,
}

impl TileGrid {
    pub(super) fn new(r: (usize, usize), c: (usize, usize)) -> TileGrid {
        let (tr0, tc0) = (r.0 / TILE_R, c.0 / TILE_C);
        let ntr = r.1.saturating_sub(1) / TILE_R + 1 - tr0;
        let ntc = c.1.saturating_sub(1) / TILE_C + 1 - tc0;
        TileGrid {
            tr0,
            tc0,
            ntc,
            count: ntr * ntc,
        }
    }

    /// The tile holding pixel (r, c) of the strip.
    #[inline]
    pub(super) fn index(&self, r: usize, c: usize) -> usize {
        (r / TILE_R - self.tr0) * self.ntc + (c / TILE_C - self.tc0)
    }
}

/// The tiles of `TILE_R` × `TILE_C` pixels that cover a strip's rows
/// `rows.0..rows.1` and columns `cols.0..cols.1`, row by row, each as its
/// pixels' rows and columns (inclusive, clipped to the strip). The strip
/// must not be empty.
pub(super) fn strip_tiles(
    rows: (usize, usize),
    cols: (usize, usize),
) -> impl Iterator<Item = ((usize, usize), (usize, usize))> {
    (rows.0 / TILE_R..=(rows.1 - 1) / TILE_R).flat_map(move |tr| {
        let r = (
            (tr * TILE_R).max(rows.0),
            (tr * TILE_R + TILE_R).min(rows.1) - 1,
        );
        (cols.0 / TILE_C..=(cols.1 - 1) / TILE_C).map(move |tc| {
            let c = (
                (tc * TILE_C).max(cols.0),
                (tc * TILE_C + TILE_C).min(cols.1) - 1,
            );
            (r, c)
        })
    })
}

/// What a whole tile's cones do (see [`tile_cone`]): not worked out yet,
/// every line of sight clear, every one hidden, or to be walked pixel by
/// pixel.
pub(super) const TILE_UNSEEN: u8 = 0;

pub(super) const TILE_CLEAR: u8 = 1;

pub(super) const TILE_BLOCKED: u8 = 2;

pub(super) const TILE_WALK: u8 = 3;

/// The verdict of the tile holding pixel (r, c) on the cones from all its
/// pixels to the whole source, against every solid whose shadow rectangle
/// meets it: proved once at the tile's centre c with room for the pixels'
/// distance from it.
///
/// A point at parameter t of a line of sight from pixel p to a point q'
/// of the source lies within (1 − t)|p − c| + t R of the point at t of the
/// axis from c to the source's centre, horizontally and vertically apart;
/// the axis's clearance bound covers t R (as the walk's cone verdicts do)
/// and must keep room for (1 − t₀)|p − c| (the walk's displacement, here
/// from the centre to the farthest corner). So a tile clear of every such
/// solid needs no walk (its visibility is 1); a tile one solid hides
/// wholly has visibility 0 at every pixel (a point or a disc, every pixel
/// lit; else it is walked). Clearance bounds need a sphere or a cylinder:
/// a box sends its tiles to the walk.
pub(super) fn tile_cone(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    r: usize,
    c: usize,
    tally: &mut impl Tally,
) -> u8 {
    let surface = grid.surface;
    let (r0, c0) = (r / TILE_R * TILE_R, c / TILE_C * TILE_C);
    let r1 = (r0 + TILE_R - 1).min(surface.ny - 1);
    let c1 = (c0 + TILE_C - 1).min(surface.nx - 1);
    let span = TileSpan::new(grid, (r0, r1), (c0, c1));
    let may_block = plan.all_lit && matches!(plan.pattern, Pattern::Point | Pattern::Disc { .. });
    let mut verdict = TILE_CLEAR;
    for (i, rc) in plan.rects.iter().enumerate() {
        let Some(rc) = rc else {
            continue;
        };
        if !rc.meets((r0, r1), (c0, c1)) {
            continue;
        }
        tally.cone();
        match whole_tile_cone(plan, &solids[i].shape, i, span.centre, span.reach) {
            Some(true) => return if may_block { TILE_BLOCKED } else { TILE_WALK },
            Some(false) => {}
            None => verdict = TILE_WALK,
        }
    }
    verdict
}

/// Solid i's verdict on the cones from every pixel of a tile (its
/// `centre`, and the farthest distance from it to a pixel horizontally and
/// vertically, `reach`) to the whole source, when one verdict holds for
/// all: `Some(true)` if every line of sight is hidden, `Some(false)` if
/// every one is clear (see [`tile_cone`] for why the room suffices).
#[inline]
pub(super) fn whole_tile_cone(
    plan: &Plan,
    shape: &Shape,
    i: usize,
    centre: DVec3,
    reach: [f64; 2],
) -> Option<bool> {
    let slack = 1.0 + 1.0e-9;
    let (s, rad, m) = (plan.source.position_m, plan.reach_m, plan.margin_m);
    let tr = plan.t_range[i];
    let wp = 1.0 - tr[0];
    let cert = clearance(shape, centre, s)
        .and_then(|bd| certify(&bd, tr[1] * rad, bd.t * rad * (1.0 + 1.0e-9), m, 0.0, 0.0))?;
    cert.holds(wp * reach[0] * slack, wp * reach[1] * slack)
        .then_some(cert.blocked)
}

/// A tile's pixels `r0..=r1` × `c0..=c1` (clipped to the strip): its
/// first row, first and last columns (a row of corners), their centre, and
/// the farthest distance from it to a pixel, horizontally (xz) and
/// vertically (y).
#[derive(Debug, Clone, Copy)]
pub(super) struct TileSpan {
    pub(super) r0: usize,
    pub(super) c0: usize,
    pub(super) c1: usize,
    pub(super) centre: DVec3,
    pub(super) reach: [f64; 2],
}

impl TileSpan {
    pub(super) fn new(grid: &Grid, (r0, r1): (usize, usize), (c0, c1): (usize, usize)) -> TileSpan {
        let surface = grid.surface;
        let a = 0.5 * (grid.a[c0] + grid.a[c1]);
        let b = 0.5 * (grid.b[r0] + grid.b[r1]);
        let centre = surface.centre_m + a * surface.u + b * surface.v;
        // Pixel centres are affine in (row, column): the farthest from the
        // centre, either way, are corners.
        let mut reach = [0.0f64; 2];
        for (r, c) in [(r0, c0), (r0, c1), (r1, c0), (r1, c1)] {
            let (h, v) = xz_y(grid.point(r, c) - centre);
            reach = [reach[0].max(h), reach[1].max(v)];
        }
        TileSpan {
            r0,
            c0,
            c1,
            centre,
            reach,
        }
    }
}
