//! Step 7 of the fast method (run first in a layer): the unoccluded light
//! of every pixel, a row at a time, in a loop written to vectorise, with
//! the naive expressions in the naive order; for panels also their
//! visibility with nothing in the way.
//!
//! **Invariant:** the same operations as [`super::naive::see`] and
//! [`super::naive::shade_panel`] in the same order: the same bits.
//! **Test:** `tests/suite/fast_equals_naive.rs` (every preset, hard cases,
//! random scenes), which compares `unoccluded` bit for bit.

use super::naive::{Converged, converged, panel_light, see, shade_panel};
use super::plan::{Grid, Plan};
use crate::scene::{Distribution, Source};
use crate::source::Pattern;

/// Unoccluded light of an isotropic point or disc source along one row:
/// `see` and I f cos θ / (r² + ε) with f = 1, written so that the compiler
/// can vectorise it (no branch, no call).
pub(super) fn shade_row_isotropic(
    source: &Source,
    grid: &Grid,
    b: f64,
    eps: f64,
    urow: &mut [f32],
) {
    let surface = grid.surface;
    let (o, u, v, n) = (surface.centre_m, surface.u, surface.v, surface.normal);
    let s = source.position_m;
    let intensity = source.intensity * 1.0;
    for (out, &a) in urow.iter_mut().zip(&grid.a) {
        let px = (o.x + a * u.x) + b * v.x;
        let py = (o.y + a * u.y) + b * v.y;
        let pz = (o.z + a * u.z) + b * v.z;
        let (tx, ty, tz) = (s.x - px, s.y - py, s.z - pz);
        let r2 = tx * tx + ty * ty + tz * tz;
        let r = r2.sqrt();
        let cos_t = (tx * n.x + ty * n.y + tz * n.z) / r;
        let e = intensity * cos_t / (r2 + eps);
        // r = 0 gives cos_t = NaN, which fails the test like the naive path.
        *out = if cos_t > 0.0 { e as f32 } else { 0.0 };
    }
}

/// The row pass: unoccluded light of every pixel of row r, and for
/// panels their visibility with nothing in the way (other sources leave
/// the row's visibility at 1).
pub(super) fn shade_row(
    plan: &Plan,
    grid: &Grid,
    r: usize,
    eps: f64,
    urow: &mut [f32],
    vrow: &mut [f32],
) {
    let source = plan.source;
    let n = grid.surface.normal;
    if let Some(conv @ Converged::Panel { size, .. }) = converged(source) {
        for (c, (uo, vo)) in urow.iter_mut().zip(vrow.iter_mut()).enumerate() {
            let p = grid.point(r, c);
            let u = match (see(source, p, n), conv.panel_view(source, p, n)) {
                (Some(seen), Some(view)) => panel_light(source, seen.f, &view, size),
                _ => 0.0,
            };
            *uo = if u > 0.0 { u as f32 } else { 0.0 };
            *vo = 1.0;
        }
        return;
    }
    match &plan.pattern {
        Pattern::Panel { normal, points } => {
            for (c, (uo, vo)) in urow.iter_mut().zip(vrow.iter_mut()).enumerate() {
                let p = grid.point(r, c);
                let (u, v) = match see(source, p, n) {
                    Some(seen) => shade_panel(
                        source.intensity,
                        seen.f,
                        *normal,
                        points,
                        p,
                        n,
                        eps,
                        |_, _| false,
                    ),
                    None => (0.0, 1.0),
                };
                *uo = u as f32;
                *vo = v as f32;
            }
        }
        _ if matches!(source.distribution, Distribution::Isotropic) => {
            shade_row_isotropic(source, grid, grid.b[r], eps, urow)
        }
        _ => {
            for (c, uo) in urow.iter_mut().enumerate() {
                *uo = match see(source, grid.point(r, c), n) {
                    Some(seen) => (source.intensity * seen.f * seen.cos_t / (seen.r2 + eps)) as f32,
                    None => 0.0,
                };
            }
        }
    }
}
