//! The fast method's layer: the row pass (`rows.rs`), then the visibility
//! pass over strips of the surface — the walk (`walk.rs`) for point
//! sources and panels, the tile pass (`discs.rs`) for soft discs, and for
//! the converged sampling tiles of pixels (`tiles.rs`'s verdicts) whose
//! undecided pixels go to `exact.rs` or `panel.rs` — both in parallel, the
//! strips' changes written into the layer at the end.
//!
//! **Invariant:** every pixel's value depends only on the pixel, so the
//! layer does not depend on the strips' widths or the number of threads.
//! **Tests:** `tests/suite/fast_equals_naive.rs` —
//! `result_does_not_depend_on_thread_count`,
//! `parallel_render_of_a_larger_wall`, and the bit-for-bit comparisons.

use super::PARALLEL_PIXELS;
use super::clearance::{Cone, pixel_cone};
use super::discs;
use super::exact::{self, Disc};
use super::naive::{Converged, converged, see};
use super::panel;
use super::plan::{Grid, Plan, strip_span};
use super::rows::shade_row;
use super::solids::Solid;
use super::tally::Tally;
use super::tiles::{TILE_C, TileSpan, strip_tiles, whole_tile_cone};
use super::walk;
use crate::scene::{Source, Surface};
use rayon::prelude::*;

/// Columns (or rows) per strip of the visibility pass when the strips run
/// in parallel. Shadows cover a few strips only, so narrow strips balance
/// the threads: 16 instead of 32 took one render of note-b at 800 × 400 ×
/// 64 on 2 threads from 29–31 to 20–21 ms (fastest of 15 interleaved runs);
/// 8 gains nothing more, and each strip starts its walk cold.
pub(super) const STRIP: usize = 16;

/// Most pixels per strip when one thread walks (the walk keeps ~100 bytes
/// per pixel).
pub(super) const WALK_STEPS: usize = 1 << 16;

/// Which way the visibility pass walks: down the columns when the
/// surface's v axis is the more vertical one (a wall: the shadows of
/// vertical cylinders keep their radial margins along a column), else
/// along the rows. Either way is exact; this only decides how long kept
/// verdicts last.
pub(super) fn walk_columns(surface: &Surface) -> bool {
    surface.v.y.abs() >= surface.u.y.abs()
}

/// The visibility pass over one strip (lines `first..last`): (pixel index,
/// visibility) where it differs from 1.
pub(super) fn walk_strip<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    first: usize,
    last: usize,
    eps: f64,
) -> (Vec<(u32, f32)>, T) {
    let mut tally = T::default();
    let columns = walk_columns(grid.surface);
    if let Some(conv) = converged(plan.source) {
        let (rows, cols) = strip_span(grid.surface, columns, (first, last));
        let out = converged_strip(plan, grid, solids, conv, rows, cols, &mut tally);
        return (out, tally);
    }
    if plan.disc.is_some() {
        let (rows, cols) = strip_span(grid.surface, columns, (first, last));
        let out = discs::disc_strip(plan, grid, solids, rows, cols, &mut tally);
        return (out, tally);
    }
    let out = walk::walk_strip(plan, grid, solids, (first, last), columns, eps, &mut tally);
    (out, tally)
}

/// A source with the converged sampling over one strip (rows
/// `rows.0..rows.1` × columns `cols.0..cols.1`): (pixel index, visibility)
/// where it is not 1, tile by tile ([`TILE_R`] × [`TILE_C`] pixels).
///
/// A solid whose cones from every pixel of the tile to the whole source
/// one verdict proves clear ([`whole_tile_cone`]) is left out for the
/// whole tile; a tile one solid hides wholly (every pixel lit) has
/// visibility 0. Per pixel, only the other solids whose shadow rectangle
/// holds it and whose cone from the pixel to the whole source is not
/// proved clear go to [`exact::visibility`] or [`panel::visibility`] (a
/// solid that hides nothing of the source changes none of their bits); a
/// cone proved hidden whole makes the visibility 0, the value every chord
/// gives then (a panel: where some of its light arrives).
fn converged_strip<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    conv: Converged,
    rows: (usize, usize),
    cols: (usize, usize),
    tally: &mut T,
) -> Vec<(u32, f32)> {
    let mut out = Vec::new();
    if rows.0 >= rows.1 || cols.0 >= cols.1 {
        return out;
    }
    let nx = grid.surface.nx;
    let mut active: Vec<usize> = Vec::with_capacity(solids.len());
    let mut clear = vec![false; solids.len()];
    let may_block = plan.all_lit && matches!(conv, Converged::Disc(_));
    for (tile_rows, tile_cols) in strip_tiles(rows, cols) {
        if !plan
            .rects
            .iter()
            .flatten()
            .any(|rc| rc.meets(tile_rows, tile_cols))
        {
            continue;
        }
        // The tile's cones, solid by solid.
        let span = TileSpan::new(grid, tile_rows, tile_cols);
        let mut blocked_tile = false;
        for (i, rc) in plan.rects.iter().enumerate() {
            clear[i] = false;
            let Some(rc) = rc else {
                continue;
            };
            if !rc.meets(tile_rows, tile_cols) {
                continue;
            }
            tally.cone();
            match whole_tile_cone(plan, &solids[i].shape, i, span.centre, span.reach) {
                Some(false) => clear[i] = true,
                Some(true) if may_block => blocked_tile = true,
                _ => {}
            }
        }
        for r in tile_rows.0..=tile_rows.1 {
            for c in tile_cols.0..=tile_cols.1 {
                if let Some(v) = converged_pixel(
                    plan,
                    grid,
                    solids,
                    conv,
                    (r, c),
                    &clear,
                    blocked_tile,
                    &mut active,
                    tally,
                ) {
                    out.push(((r * nx + c) as u32, v));
                }
            }
        }
    }
    out
}

/// One pixel of [`converged_strip`]: its visibility where it is not 1.
/// `clear[i]`: solid i is proved clear for the pixel's whole tile;
/// `blocked`: one solid hides the source wholly from every pixel of it.
#[allow(clippy::too_many_arguments)]
#[inline]
fn converged_pixel<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    conv: Converged,
    (r, c): (usize, usize),
    clear: &[bool],
    blocked: bool,
    active: &mut Vec<usize>,
    tally: &mut T,
) -> Option<f32> {
    // The solids still open here: not cleared for the tile, and with a
    // shadow rectangle that holds the pixel.
    active.clear();
    active.extend(
        (0..plan.rects.len())
            .filter(|&i| !clear[i] && plan.rects[i].as_ref().is_some_and(|rc| rc.holds(r, c))),
    );
    if !blocked && active.is_empty() {
        return None;
    }
    let n = grid.surface.normal;
    let s = plan.source.position_m;
    let p = grid.point(r, c);
    let seen = see(plan.source, p, n)?;
    if blocked {
        return Some(0.0);
    }
    let view = conv.panel_view(plan.source, p, n);
    if let Some(view) = &view
        && panel::lambert(view).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
    {
        return None;
    }
    // Each open solid's cone from the pixel; the undecided ones are kept.
    let mut kept = 0;
    for k in 0..active.len() {
        let i = active[k];
        tally.cone();
        match pixel_cone(
            &solids[i],
            plan.t_range[i][1],
            p,
            s,
            plan.reach_m,
            plan.margin_m,
        ) {
            Cone::Clear => {}
            Cone::Blocked => return Some(0.0),
            Cone::Undecided => {
                active[kept] = i;
                kept += 1;
            }
        }
    }
    active.truncate(kept);
    if active.is_empty() {
        return None;
    }
    tally.undecided();
    let shapes = active
        .iter()
        .map(|&i| (&solids[i].shape, (solids[i].centre, solids[i].radius)));
    let v = match (conv, &view) {
        (Converged::Disc(radius), _) => {
            exact::visibility(&Disc::facing(p, s, radius, seen.w), shapes, tally)
        }
        (Converged::Panel { .. }, Some(view)) => panel::visibility(view, shapes, tally),
        (Converged::Panel { .. }, None) => 1.0,
    };
    let v = v as f32;
    (v.to_bits() != 1.0f32.to_bits()).then_some(v)
}

/// The fast layer: the row pass over every row, then the visibility pass
/// over the strips (both in parallel when `parallel` and the surface is
/// large enough); `progress(1)` after each row of the row pass.
pub(super) fn layer<T: Tally>(
    surface: &Surface,
    source: &Source,
    solids: &[Solid],
    eps: f64,
    parallel: bool,
    (unoccluded, visibility): (&mut [f32], &mut [f32]),
    progress: &(dyn Fn(usize) + Sync),
) -> T {
    let (nx, ny) = (surface.nx, surface.ny);
    let parallel = parallel && nx * ny >= PARALLEL_PIXELS;
    let plan = Plan::new(surface, source, solids);
    let grid = Grid::new(surface);
    let row = |(r, (urow, vrow)): (usize, (&mut [f32], &mut [f32]))| {
        shade_row(&plan, &grid, r, eps, urow, vrow);
        progress(1);
    };
    let (lines, long) = if walk_columns(surface) {
        (nx, ny)
    } else {
        (ny, nx)
    };
    // Narrow strips balance the threads; on one thread, wide ones
    // start cold less often (within a bound on the walk's memory).
    let width = if parallel {
        STRIP
    } else {
        // (A multiple of the tiles' size, 4 either way, so that no tile of a
        // disc's pass straddles two strips.)
        (WALK_STEPS / long.max(1) / TILE_C * TILE_C)
            .max(STRIP)
            .min(lines.max(1))
    };
    let strips: Vec<(usize, usize)> = (0..lines)
        .step_by(width)
        .map(|a| (a, (a + width).min(lines)))
        .collect();
    let any = plan.rects.iter().any(Option::is_some);
    let walk = |&(a, b): &(usize, usize)| walk_strip::<T>(&plan, &grid, solids, a, b, eps);
    let results: Vec<(Vec<(u32, f32)>, T)> = if parallel {
        unoccluded
            .par_chunks_mut(nx)
            .zip(visibility.par_chunks_mut(nx))
            .enumerate()
            .for_each(row);
        if any {
            strips.par_iter().map(walk).collect()
        } else {
            Vec::new()
        }
    } else {
        unoccluded
            .chunks_mut(nx)
            .zip(visibility.chunks_mut(nx))
            .enumerate()
            .for_each(row);
        if any {
            strips.iter().map(walk).collect()
        } else {
            Vec::new()
        }
    };
    let mut tally = T::default();
    tally.pixels((nx * ny) as u64);
    for (changes, t) in results {
        for (i, v) in changes {
            visibility[i as usize] = v;
        }
        tally = tally.merge(t);
    }
    tally
}
