//! The reference method: the note's M1–M4, pixel by pixel, with nothing
//! left out. Read this file alone to check SCAENA against the note.
//!
//! For source k at a receiving point p with normal n̂ (facing the stage):
//!
//! ```text
//! E_k(p) = v_k(p) · I_k f_k(ω) cos θ_k / (r_k² + ε)
//!     r_k     = |s_k − p|
//!     cos θ_k = (s_k − p) · n̂ / r_k
//! ```
//!
//! where f_k is the directional factor (1 for the note's isotropic sources;
//! a spot's beam or an IES profile otherwise) and v_k ∈ [0, 1] the
//! visibility: 0 or 1 for a point source (M1), the mean over the N_s
//! sub-sources of a soft source (M2),
//!
//! ```text
//! v_k(p) = (1 / N_s) Σ_i 1[line of sight from p to sub-source i clear].
//! ```
//!
//! or, for a soft disc with `sampling = "converged"`, the limit of that mean as N_s → ∞: the visible
//! fraction of the disc, integrated along its chords (`exact.rs`,
//! [`shade_converged`]).
//!
//! Sources add (M3) and each carries its linear-RGB colour c_k (M4):
//!
//! ```text
//! E_RGB(p) = Σ_k v_k(p) · I_k f_k cos θ_k / (r_k² + ε) · c_k.
//! ```
//!
//! The note prints M4 with cos θ in the *denominator*; that is a typo —
//! Lambert's cosine law multiplies (note §2.2, and M1 itself). A source
//! behind the surface (cos θ ≤ 0) contributes exactly nothing. ε
//! (`settings.epsilon_m2`) only keeps the value finite at r = 0.
//!
//! Where each symbol is computed: r², cos θ, the direction ω and f in
//! [`see`]; v in [`shade_naive`] (a soft disc faces the pixel: its
//! sub-sources are `s + R (a e₁ + b e₂)` in the basis of ω; a panel, which
//! has a fixed normal, weights each sub-source by its own
//! `cos θ_emit cos θ_recv / (d² + ε)` in [`shade_panel`]); the sum over
//! sources with colours in `composite.rs`. The line-of-sight test is
//! [`crate::occluder::segment_hits_shape`].
//!
//! **Invariant:** this file is the definition of the answer. The fast method
//! calls [`facing`], [`see`] and [`shade_panel`] for its own arithmetic and
//! the same exact test for what it cannot prove, so it gives the same bits.
//! **Tests:** `tests/suite/physics.rs` checks this method against closed forms
//! (inverse square, cosine law, ε, superposition, umbra and penumbra by
//! similar triangles, convergence to the exact disc);
//! `tests/suite/fast_equals_naive.rs` checks the fast method against it bit for
//! bit.

use super::exact::{self, Disc};
use super::panel::{self, PanelView};
use super::solids::Solid;
use super::tally::Tally;
use crate::occluder::segment_hits_shape;
use crate::scene::{Distribution, Emitter, Sampling, Source, Surface};
use crate::source::{Pattern, directional_factor, orthonormal_basis};
use glam::DVec3;

/// The source seen from one receiving point, when it sends light there.
pub(super) struct Seen {
    pub(super) r2: f64,
    pub(super) cos_t: f64,
    /// Unit direction from the source towards the point.
    pub(super) w: DVec3,
    pub(super) f: f64,
}

/// Whether point p (normal n) faces the source: (s − p, r², r, cos θ) if
/// so. The part of [`see`] that every caller needs.
#[inline]
pub(super) fn facing(src: &Source, p: DVec3, n: DVec3) -> Option<(DVec3, f64, f64, f64)> {
    let to_src = src.position_m - p;
    let r2 = to_src.length_squared();
    let r = r2.sqrt();
    if r == 0.0 {
        return None;
    }
    let cos_t = to_src.dot(n) / r;
    if cos_t <= 0.0 {
        return None;
    }
    Some((to_src, r2, r, cos_t))
}

/// Geometry shared by both methods (same operations, same bits).
#[inline]
pub(super) fn see(src: &Source, p: DVec3, n: DVec3) -> Option<Seen> {
    let (to_src, r2, r, cos_t) = facing(src, p, n)?;
    let w = -to_src / r;
    let f = directional_factor(&src.distribution, w);
    if f <= 0.0 {
        return None;
    }
    Some(Seen { r2, cos_t, w, f })
}

/// `see(src, p, n).map(|s| s.f)`: the same verdict and factor, without
/// the direction where the factor does not need it (isotropic sources).
#[inline]
pub(super) fn lit_factor(src: &Source, p: DVec3, n: DVec3) -> Option<f64> {
    if matches!(src.distribution, Distribution::Isotropic) {
        facing(src, p, n).map(|_| 1.0)
    } else {
        see(src, p, n).map(|s| s.f)
    }
}

/// A panel: unoccluded light and visibility, with `blocked(i, q)` telling
/// whether sub-source i at q is hidden. Sums run in sub-source order.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn shade_panel(
    intensity: f64,
    f: f64,
    normal: DVec3,
    points: &[DVec3],
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    mut blocked: impl FnMut(usize, DVec3) -> bool,
) -> (f64, f64) {
    let per = intensity * f / points.len() as f64;
    let (mut u, mut e) = (0.0, 0.0);
    for (i, &q) in points.iter().enumerate() {
        let d = q - p;
        let d2 = d.length_squared();
        let dl = d2.sqrt();
        if dl == 0.0 {
            continue;
        }
        let cos_recv = d.dot(n) / dl;
        let cos_emit = -d.dot(normal) / dl;
        if cos_recv <= 0.0 || cos_emit <= 0.0 {
            continue;
        }
        let c = per * cos_emit * cos_recv / (d2 + epsilon_m2);
        u += c;
        if !blocked(i, q) {
            e += c;
        }
    }
    if u > 0.0 {
        (u, (e / u).clamp(0.0, 1.0))
    } else {
        (0.0, 1.0)
    }
}

/// Unoccluded illuminance and visibility of one source at one point, testing
/// every sub-source against every solid.
pub(super) fn shade_naive<T: Tally>(
    source: &Source,
    pattern: &Pattern,
    solids: &[Solid],
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    tally: &mut T,
) -> (f64, f64) {
    let Some(seen) = see(source, p, n) else {
        return (0.0, 1.0);
    };
    let s = source.position_m;
    let mut blocked = |q: DVec3| {
        solids.iter().any(|so| {
            tally.segment();
            segment_hits_shape(&so.shape, p, q)
        })
    };
    match pattern {
        Pattern::Point => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            (u, if blocked(s) { 0.0 } else { 1.0 })
        }
        Pattern::Disc { radius_m, offsets } => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            if solids.is_empty() {
                return (u, 1.0);
            }
            let (e1, e2) = orthonormal_basis(seen.w);
            let clear = offsets
                .iter()
                .filter(|[a, b]| !blocked(s + *radius_m * (*a * e1 + *b * e2)))
                .count();
            (u, clear as f64 / offsets.len() as f64)
        }
        Pattern::Panel { normal, points } => shade_panel(
            source.intensity,
            seen.f,
            *normal,
            points,
            p,
            n,
            epsilon_m2,
            |_, q| blocked(q),
        ),
    }
}

/// A source with the converged sampling: a soft disc (`exact.rs`) or a
/// rectangular panel (`panel.rs`).
#[derive(Debug, Clone, Copy)]
pub(super) enum Converged {
    /// A soft disc of this radius.
    Disc(f64),
    /// A panel: emitting normal, up (its height's axis), width and height.
    Panel {
        normal: DVec3,
        up: DVec3,
        size: (f64, f64),
    },
}

impl Converged {
    /// The panel seen from p (normal n), for a panel.
    pub(super) fn panel_view(&self, source: &Source, p: DVec3, n: DVec3) -> Option<PanelView> {
        match *self {
            Converged::Panel { normal, up, size } => {
                Some(PanelView::new(p, n, source.position_m, normal, up, size))
            }
            Converged::Disc(_) => None,
        }
    }
}

/// A converged panel's unoccluded light at p: (I f / A) times its
/// projected solid angle ([`panel::lambert`]).
pub(super) fn panel_light(source: &Source, f: f64, view: &PanelView, size: (f64, f64)) -> f64 {
    source.intensity * f / (size.0 * size.1) * panel::lambert(view)
}

/// A source with the converged sampling: the unoccluded light and the
/// visibility against every solid — a soft disc's unoccluded light of
/// [`shade_naive`] and its visible fraction, a panel's light in closed
/// form and the weighted visible part of it.
pub(super) fn shade_converged<T: Tally>(
    source: &Source,
    conv: Converged,
    solids: &[Solid],
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    tally: &mut T,
) -> (f64, f64) {
    let Some(seen) = see(source, p, n) else {
        return (0.0, 1.0);
    };
    let shapes = solids.iter().map(|so| (&so.shape, (so.centre, so.radius)));
    match conv {
        Converged::Disc(radius_m) => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            if solids.is_empty() {
                return (u, 1.0);
            }
            let disc = Disc::facing(p, source.position_m, radius_m, seen.w);
            (u, exact::visibility(&disc, shapes, tally))
        }
        Converged::Panel { normal, up, size } => {
            let view = PanelView::new(p, n, source.position_m, normal, up, size);
            let u = panel_light(source, seen.f, &view, size);
            if u.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return (0.0, 1.0);
            }
            if solids.is_empty() {
                return (u, 1.0);
            }
            (u, panel::visibility(&view, shapes, tally))
        }
    }
}

/// How a source with the converged sampling is computed, if it has it.
pub(super) fn converged(source: &Source) -> Option<Converged> {
    if source.sampling != Sampling::Converged {
        return None;
    }
    match source.emitter {
        Emitter::SoftDisc { diameter_m, .. } => Some(Converged::Disc(diameter_m / 2.0)),
        Emitter::Panel {
            normal,
            up,
            width_m,
            height_m,
            disc: false,
            ..
        } => Some(Converged::Panel {
            normal,
            up,
            size: (width_m, height_m),
        }),
        _ => None,
    }
}

/// The naive layer: every pixel of `surface`, row by row, on one thread
/// ([`shade_naive`], or [`shade_converged`]); `progress(1)` after each row.
pub(super) fn layer<T: Tally>(
    surface: &Surface,
    source: &Source,
    solids: &[Solid],
    eps: f64,
    (unoccluded, visibility): (&mut [f32], &mut [f32]),
    progress: &(dyn Fn(usize) + Sync),
) -> T {
    let nx = surface.nx;
    let n = surface.normal;
    let pattern = Pattern::of(source);
    let conv = converged(source);
    let mut tally = T::default();
    for (r, (urow, vrow)) in unoccluded
        .chunks_mut(nx)
        .zip(visibility.chunks_mut(nx))
        .enumerate()
    {
        for c in 0..nx {
            let p = surface.pixel_centre(r, c);
            tally.pixel();
            let (u, v) = match conv {
                Some(c) => shade_converged(source, c, solids, p, n, eps, &mut tally),
                None => shade_naive(source, &pattern, solids, p, n, eps, &mut tally),
            };
            urow[c] = u as f32;
            vrow[c] = v as f32;
        }
        progress(1);
    }
    tally
}
