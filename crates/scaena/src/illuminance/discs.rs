//! A soft disc's visibility over one strip of the surface, a tile of
//! `TILE_R` × `TILE_C` pixels at a time.
//!
//! A disc turns to face every pixel, so its sub-sources move with the
//! pixel and keep no verdicts from one pixel to the next; what a tile's
//! pixels share is proved once for the tile instead:
//!
//! 1. per solid whose shadow rectangle meets the tile, the cones from all
//!    its pixels to the whole source, at the tile's centre with room for
//!    the corners (as [`super::tiles::tile_cone`] does): a solid clear of the
//!    whole tile is left out of it, one that hides the whole tile makes
//!    its visibility 0;
//! 2. per remaining sphere or vertical cylinder, every sub-source at once
//!    (see [`silhouette`]) for the disc seen from the tile's centre, with
//!    the margins widened by how far the lines of sight near the solid
//!    may move when the pixel moves within the tile: (1 − t)|p − c| +
//!    t R (A |Δe₁| + B |Δe₂|) over the solid's t-range, horizontally and
//!    vertically apart. A point deeper than μ + Δ stays deeper than μ; a
//!    line μ + Δ clear stays μ clear;
//! 3. per pixel, its own basis and move: where the move is within the
//!    widening it takes the tile's verdicts and tests the tile's unsure
//!    sub-sources exactly; elsewhere (or where the tile has no verdicts)
//!    it decides its own cone, then classifies its own disc, else tests
//!    every sub-source exactly.
//!
//! Every certain verdict is the exact test's, so the visibility, a count
//! of clear sub-sources, is the naive method's to the bit.
//!
//! **Invariant:** a pixel takes a tile's verdict only while its own move
//! (and the disc's turn) stays within the tile's widening. **Tests:**
//! `tests/suite/fast_equals_naive.rs` (`penumbra_heavy_scenes`,
//! `every_preset_with_many_subsources`, `random_scenes`), bit for bit
//! against the naive method; the widening itself by
//! `silhouette::tests::widened_verdicts_hold_for_moved_lines_of_sight`.

use super::clearance::{Cone, pixel_cone, xz_y};
use super::naive::see;
use super::plan::{Grid, Plan};
use super::shadow_rect::Rect;
use super::silhouette::{self, DiscPattern, Frame};
use super::solids::Solid;
use super::tally::Tally;
use super::tiles::{TILE_C, TILE_R, TileSpan, strip_tiles, whole_tile_cone};
use crate::occluder::hits;
use crate::source::{Pattern, orthonormal_basis};
use glam::DVec3;

/// Room for rounding in sums of distances (as the walk's).
const SLACK: f64 = 1.0 + 1.0e-9;

/// A |Δe₁| + B |Δe₂|, horizontally (xz) and vertically (y): bounds on how
/// far a sub-source (a, b) with |a| ≤ A, |b| ≤ B moves, in units of R,
/// when the basis changes by (Δe₁, Δe₂).
fn turn_of(extent: [f64; 2], de1: DVec3, de2: DVec3) -> [f64; 2] {
    let ((h1, v1), (h2, v2)) = (xz_y(de1), xz_y(de2));
    [
        extent[0] * h1 + extent[1] * h2,
        extent[0] * v1 + extent[1] * v2,
    ]
}

/// A solid that may shadow pixels of the current tile.
#[derive(Debug, Clone, Copy)]
struct Active {
    /// Index of the solid.
    i: usize,
    /// Its shadow rectangle.
    rect: Rect,
    /// The tile's whole-disc verdicts were proved (hidden and unsure words
    /// at `masks[2w·k..]`, k this solid's place in the tile's list), with
    /// this widening.
    proved: bool,
    widen: [f64; 2],
    /// [1 − t₀, t₀ R, 1 − t₁, t₁ R] of the solid's t-range (see
    /// [`Active::move_of`]).
    weights: [f64; 4],
}

impl Active {
    fn new(i: usize, rect: &Rect, [t0, t1]: [f64; 2], radius: f64) -> Active {
        Active {
            i,
            rect: *rect,
            proved: false,
            widen: [0.0; 2],
            weights: [1.0 - t0, t0 * radius, 1.0 - t1, t1 * radius],
        }
    }

    /// How far, horizontally and vertically, the points of the lines of
    /// sight near the solid (parameters in its t-range) move when the
    /// pixel moves by `dp` and the disc's basis turns by `turn` (both split
    /// the same way): the larger of (1 − t) dp + t R turn at t₀ and t₁.
    #[inline]
    fn move_of(&self, dp: [f64; 2], turn: [f64; 2]) -> [f64; 2] {
        let [a0, b0, a1, b1] = self.weights;
        [0, 1].map(|k| (a0 * dp[k] + b0 * turn[k]).max(a1 * dp[k] + b1 * turn[k]))
    }
}

/// Whether solid `a`'s shadow rectangle holds pixel (r, c).
#[inline]
fn covers(a: &Active, r: usize, c: usize) -> bool {
    a.rect.holds(r, c)
}

/// The disc (of radius `radius_m`) seen from the tile's centre, if the
/// source sends light there.
fn tile_frame(plan: &Plan, grid: &Grid, span: &TileSpan, radius_m: f64) -> Option<Frame> {
    let seen = see(plan.source, span.centre, grid.surface.normal)?;
    let (e1, e2) = orthonormal_basis(seen.w);
    Some(Frame {
        p: span.centre,
        s: plan.source.position_m,
        radius: radius_m,
        e1,
        e2,
    })
}

/// Bounds on how far the disc's basis turns between the tile's centre and
/// its pixels, A |Δe₁| + B |Δe₂| horizontally and vertically (A, B: the
/// pattern's `extent`): the largest turn from the centre's to a corner's,
/// with 25 % room for pixels inside the tile that turn a little more (the
/// room only makes the tile's verdicts serve more pixels: each pixel
/// checks its own turn). The
/// centre is the middle of the tile, so opposite corners turn alike (to
/// first order, which the room covers): two adjacent corners stand for
/// all four.
fn tile_turn(plan: &Plan, grid: &Grid, span: &TileSpan, fr: &Frame, extent: [f64; 2]) -> [f64; 2] {
    let mut turn = [0.0f64; 2];
    for (r, c) in [(span.r0, span.c0), (span.r0, span.c1)] {
        let q = grid.point(r, c);
        let (f1, f2) = orthonormal_basis((q - plan.source.position_m).normalize());
        let t = turn_of(extent, f1 - fr.e1, f2 - fr.e2);
        turn = [turn[0].max(t[0]), turn[1].max(t[1])];
    }
    turn.map(|t| 1.25 * t)
}

/// Buffers of a strip's pass, kept from tile to tile.
struct Scratch {
    active: Vec<Active>,
    /// The tile's whole-disc verdicts, per active solid: hidden, unsure.
    masks: Vec<u64>,
    /// No sub-source known hidden (tiles are classified whole).
    none: Vec<u64>,
    /// The pixel's hidden sub-sources, and its own verdicts of one solid.
    hidden: Vec<u64>,
    own_hidden: Vec<u64>,
    own_unsure: Vec<u64>,
}

/// The visibility of a soft disc over one strip (rows `rows.0..rows.1` ×
/// columns `cols.0..cols.1`): (pixel index, visibility) where it is not 1.
pub(super) fn disc_strip<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    rows: (usize, usize),
    cols: (usize, usize),
    tally: &mut T,
) -> Vec<(u32, f32)> {
    let mut out = Vec::new();
    let Some(pat) = plan.disc.as_ref() else {
        return out;
    };
    if rows.0 >= rows.1 || cols.0 >= cols.1 {
        return out;
    }
    let w = plan.subsources.div_ceil(64);
    let mut scratch = Scratch {
        active: Vec::new(),
        masks: Vec::new(),
        none: vec![0; w],
        hidden: vec![0; w],
        own_hidden: vec![0; w],
        own_unsure: vec![0; w],
    };
    for (tile_rows, tile_cols) in strip_tiles(rows, cols) {
        tile(
            plan,
            grid,
            solids,
            pat,
            tile_rows,
            tile_cols,
            &mut scratch,
            &mut out,
            tally,
        );
    }
    out
}

/// One tile of a strip (see the module docs); appends to `out`.
#[allow(clippy::too_many_arguments)]
fn tile<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    pat: &DiscPattern,
    rows: (usize, usize),
    cols: (usize, usize),
    scratch: &mut Scratch,
    out: &mut Vec<(u32, f32)>,
    tally: &mut T,
) {
    let ((r0, r1), (c0, c1)) = (rows, cols);
    if !plan.rects.iter().flatten().any(|rc| rc.meets(rows, cols)) {
        return;
    }
    let surface = grid.surface;
    let nx = surface.nx;
    let normal = surface.normal;
    let span = TileSpan::new(grid, rows, cols);
    let (s, m) = (plan.source.position_m, plan.margin_m);
    let Pattern::Disc { radius_m, .. } = plan.pattern else {
        return;
    };
    // 1. The tile's cones.
    scratch.active.clear();
    for (i, rc) in plan.rects.iter().enumerate() {
        let Some(rc) = rc else {
            continue;
        };
        if !rc.meets(rows, cols) {
            continue;
        }
        tally.cone();
        match whole_tile_cone(plan, &solids[i].shape, i, span.centre, span.reach) {
            // Every pixel lit, every line of sight hidden.
            Some(true) if plan.all_lit => {
                for r in r0..=r1 {
                    out.extend((c0..=c1).map(|c| ((r * nx + c) as u32, 0.0f32)));
                }
                return;
            }
            Some(false) => {}
            _ => scratch
                .active
                .push(Active::new(i, rc, plan.t_range[i], radius_m)),
        }
    }
    if scratch.active.is_empty() {
        return;
    }
    // 2. The tile's whole-disc verdicts.
    let w = scratch.none.len();
    let extent = pat.extent();
    let frame = tile_frame(plan, grid, &span, radius_m);
    let turn = frame.map(|fr| tile_turn(plan, grid, &span, &fr, extent));
    scratch.masks.resize(2 * w * scratch.active.len(), 0);
    if let (Some(fr), Some(turn)) = (frame.as_ref(), turn)
        && turn.iter().chain(&span.reach).all(|x| x.is_finite())
    {
        for (k, a) in scratch.active.iter_mut().enumerate() {
            let t_range = plan.t_range[a.i];
            let widen = a.move_of(span.reach, turn);
            let ctx = silhouette::Context {
                margin_m: m,
                t_range,
                vertical_plane: plan.vertical_plane,
                reach_m: plan.reach_m,
                widen_m: widen,
            };
            let (hid, uns) = scratch.masks[2 * w * k..2 * w * (k + 1)].split_at_mut(w);
            a.proved =
                silhouette::classify(&solids[a.i].shape, fr, &ctx, pat, &scratch.none, hid, uns);
            a.widen = widen;
            if a.proved {
                tally.tile();
            }
        }
    }
    // 3. The pixels: first every pixel's frame (independent chains of
    // roots and divisions, which the processor overlaps), then each
    // pixel's verdicts.
    let mut frames = [(
        (0usize, 0usize),
        Frame {
            p: DVec3::ZERO,
            s,
            radius: radius_m,
            e1: DVec3::X,
            e2: DVec3::Y,
        },
    ); TILE_R * TILE_C];
    let mut count = 0;
    for r in r0..=r1 {
        for c in c0..=c1 {
            if !scratch.active.iter().any(|a| covers(a, r, c)) {
                continue;
            }
            let p = grid.point(r, c);
            // The direction from the source, as `see` finds it (the same
            // bits): every pixel is lit, the source isotropic, when
            // `all_lit`.
            let w = if plan.all_lit {
                let to_src = s - p;
                -to_src / to_src.length_squared().sqrt()
            } else {
                match see(plan.source, p, normal) {
                    Some(seen) => seen.w,
                    None => continue,
                }
            };
            let (e1, e2) = orthonormal_basis(w);
            frames[count] = (
                (r, c),
                Frame {
                    p,
                    s,
                    radius: radius_m,
                    e1,
                    e2,
                },
            );
            count += 1;
        }
    }
    for &((r, c), ref fr) in &frames[..count] {
        tally.undecided();
        let v = pixel(
            plan,
            solids,
            pat,
            fr,
            frame.as_ref(),
            scratch,
            |a| covers(a, r, c),
            tally,
        );
        if v.to_bits() != 1.0f32.to_bits() {
            out.push(((r * nx + c) as u32, v));
        }
    }
}

/// The visibility of the disc at one pixel of the tile (seen as `fr`;
/// `tile_fr`: as seen from the tile's centre), from the solids of the
/// tile that `covers` says may shadow it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pixel<T: Tally>(
    plan: &Plan,
    solids: &[Solid],
    pat: &DiscPattern,
    fr: &Frame,
    tile_fr: Option<&Frame>,
    scratch: &mut Scratch,
    covers: impl Fn(&Active) -> bool,
    tally: &mut T,
) -> f32 {
    let n = plan.subsources;
    let w = scratch.none.len();
    let (s, rad, m) = (fr.s, plan.reach_m, plan.margin_m);
    let p = fr.p;
    let q = |slot: usize| {
        let [a, b] = pat.offset(slot);
        s + fr.radius * (a * fr.e1 + b * fr.e2)
    };
    // The pixel's move from the tile's centre: of the point, and of the
    // basis.
    let moved = tile_fr.map(|c| {
        let (h, v) = xz_y(p - c.p);
        ([h, v], turn_of(pat.extent(), fr.e1 - c.e1, fr.e2 - c.e2))
    });
    if let [h] = scratch.hidden.as_mut_slice() {
        *h = 0;
    } else {
        scratch.hidden.fill(0);
    }
    for (k, a) in scratch.active.iter().enumerate() {
        if !covers(a) {
            continue;
        }
        let shape = &solids[a.i].shape;
        let t_range = plan.t_range[a.i];
        let by_tile = a.proved
            && moved.is_some_and(|(dp, turn)| {
                let [mh, mv] = a.move_of(dp, turn);
                mh * SLACK <= a.widen[0] && mv * SLACK <= a.widen[1]
            });
        let (hids, unss) = if by_tile {
            scratch.masks[2 * w * k..2 * w * (k + 1)].split_at(w)
        } else {
            // The pixel's own cone, then its own disc.
            tally.cone();
            let cone = pixel_cone(&solids[a.i], t_range[1], p, s, rad, m);
            match cone {
                Cone::Clear => continue,
                Cone::Blocked => return 0.0,
                Cone::Undecided => {}
            }
            let ctx = silhouette::Context {
                margin_m: m,
                t_range,
                vertical_plane: plan.vertical_plane,
                reach_m: plan.reach_m,
                widen_m: [0.0; 2],
            };
            let ok = silhouette::classify(
                shape,
                fr,
                &ctx,
                pat,
                &scratch.hidden,
                &mut scratch.own_hidden,
                &mut scratch.own_unsure,
            );
            if !ok {
                for k in 0..n {
                    if scratch.hidden[k / 64] >> (k % 64) & 1 == 0 {
                        tally.segment();
                        if hits(shape, p, q(k)) {
                            scratch.hidden[k / 64] |= 1 << (k % 64);
                        }
                    }
                }
                continue;
            }
            tally.batch(n as u64);
            (&scratch.own_hidden[..], &scratch.own_unsure[..])
        };
        for (wi, ((h, &hid), &uns)) in scratch.hidden.iter_mut().zip(hids).zip(unss).enumerate() {
            // Sub-sources an earlier solid hides need no test.
            let mut todo = uns & !*h;
            let mut hid = hid;
            while todo != 0 {
                let bit = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                tally.segment();
                if hits(shape, p, q(wi * 64 + bit)) {
                    hid |= 1 << bit;
                }
            }
            *h |= hid;
        }
    }
    let hidden = match scratch.hidden.as_slice() {
        [h] => h.count_ones() as usize,
        words => words.iter().map(|x| x.count_ones() as usize).sum(),
    };
    plan.fractions[n - hidden]
}
