//! Illuminance on the receiving surfaces: the note's M1–M4.
//!
//! E_RGB(p) = Σ_k v_k(p) · I_k f_k cos θ_k / (r_k² + ε) · c_k — the
//! formula, its symbols and the typo in the note's M4 are written out at
//! the top of `naive.rs`, the reference method, which reads on its own.
//!
//! # Two methods, one answer
//!
//! [`Method::Naive`] is the reference: one thread, and for every pixel,
//! every sub-source and every solid the exact segment test of
//! [`crate::occluder`]. [`Method::Fast`] gives bit-identical layers with
//! far fewer tests (see `docs/PERFORMANCE.md`). Its steps, one file each:
//!
//! 1. `shadow_rect` — per source and solid, a conservative rectangle of
//!    pixels that the solid can shadow at all; other pixels test nothing;
//! 2. `clearance` — verdicts *proved* from a clearance bound of a segment
//!    from a solid (a line of sight, or widened by t·R the whole cone from
//!    the pixel to the source) when it clears a margin m far above any
//!    rounding, with certificates of how long they hold; what cannot be
//!    proved is tested exactly with the naive method's function;
//! 3. `walk` — the clearance is 1-Lipschitz, so a proved verdict holds
//!    while the lines of sight move less than its room: each strip of the
//!    surface is walked in one continuous path and each verdict is proved
//!    again only when it may have expired (point sources and panels);
//! 4. `tiles` — tiles of 4 × 4 pixels whose cones a verdict at the tile's
//!    centre decides with room for the corners are left out of the walk;
//! 5. `discs` — a soft disc turns to face every pixel, so its verdicts are
//!    proved a tile at a time instead of along a walk;
//! 6. `silhouette` — every sub-source of a disc against a sphere or a
//!    vertical cylinder at once, eight at a time;
//! 7. `rows` — the unoccluded light in a row pass written to vectorise,
//!    with the naive expressions in the naive order (the same bits);
//! 8. `composite` — Σ_k v_k E_k c_k per pixel, in layer order (both
//!    methods).
//!
//! Layers, strips and rows run in parallel (rayon); every pixel's value
//! depends only on the pixel, so the result does not depend on the number
//! of threads.
//!
//! # The data flow
//!
//! ```text
//! Scene ──solids::solids_of──▶ [Solid]                       (once per render)
//!   per surface, per enabled source:
//!     Method::Naive: naive::layer ─────────────────────────▶ SourceLayer
//!     Method::Fast:  Plan::new (shadow_rect) + Grid ──▶ Plan, Grid
//!                    rows::shade_row  (every row) ──────────▶ unoccluded
//!                    per strip: walk::walk_strip (tiles, clearance)
//!                            or discs::disc_strip (tiles, silhouette)
//!                                                 ──────────▶ visibility
//!                                                            = SourceLayer
//!   composite::composite([SourceLayer]) ────────────────────▶ rgb
//!   ⇒ SurfaceRender { layers, rgb }  ⇒ Render
//! ```
//!
//! Each step takes what the step before it handed on (`&Plan`, `&Grid`,
//! the solids) and hands on its own result; none reads another's
//! internals. [`render_counted`] reports the work done ([`RenderStats`],
//! counted through `tally`).

use crate::scene::{Emitter, Scene, Source, Surface};
use crate::source::Pattern;
use glam::DVec3;
use naive::shade_naive;
use rayon::prelude::*;
use solids::{Solid, solids_of};
use tally::{Count, NoCount, Tally};

mod area;
mod arrange;
mod clearance;
mod closed;
mod composite;
mod discs;
mod exact;
mod fast;
mod naive;
mod panel;
mod plan;
mod point;
mod regions;
mod rows;
mod shadow_rect;
mod silhouette;
mod solids;
mod tally;
mod tiles;
mod walk;

#[cfg(test)]
mod tests;

pub use composite::composite;
pub use point::PointShader;

/// One source's light on one surface, per pixel (row-major, row 0 at the top).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceLayer {
    /// Index of the source in [`Scene::sources`].
    pub source: usize,
    /// Illuminance without any occluder (scalar, before colour):
    /// I f cos θ / (r² + ε) summed over sub-sources.
    pub unoccluded: Vec<f32>,
    /// Visibility v ∈ [0, 1]: the fraction of the unoccluded light that
    /// arrives. 1 where the source sends nothing.
    pub visibility: Vec<f32>,
}

impl SourceLayer {
    /// Smallest unoccluded illuminance at which this source counts as
    /// lighting a pixel: `lit_fraction` of its maximum on the surface.
    #[must_use]
    pub fn lit_threshold(&self, lit_fraction: f64) -> f32 {
        let umax = self.unoccluded.iter().copied().fold(0.0f32, f32::max);
        (f64::from(umax) * lit_fraction) as f32
    }

    /// Whether this source lights pixel `i`, given [`Self::lit_threshold`].
    #[must_use]
    pub fn lights(&self, i: usize, threshold: f32) -> bool {
        let u = self.unoccluded[i];
        u > 0.0 && u >= threshold
    }

    /// Whether pixel `i` lies in this source's shadow: lit, with visibility
    /// below `shadow_visibility`.
    #[must_use]
    pub fn shadows(&self, i: usize, threshold: f32, shadow_visibility: f64) -> bool {
        self.lights(i, threshold) && f64::from(self.visibility[i]) < shadow_visibility
    }

    /// Illuminance (scalar) that arrives at pixel i: v · E_unoccluded.
    #[must_use]
    pub fn arriving(&self, i: usize) -> f32 {
        self.visibility[i] * self.unoccluded[i]
    }
}

/// The light on one surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceRender {
    /// Index of the surface in [`Scene::surfaces`].
    pub surface: usize,
    pub nx: usize,
    pub ny: usize,
    /// One layer per enabled source, in scene order.
    pub layers: Vec<SourceLayer>,
    /// Linear RGB irradiance, 3 values per pixel, row-major.
    pub rgb: Vec<f32>,
}

impl SurfaceRender {
    /// Luminance-weighted illuminance Y = 0.2126 R + 0.7152 G + 0.0722 B per
    /// pixel (lux in photometric units).
    #[must_use]
    pub fn illuminance(&self) -> Vec<f32> {
        self.rgb.chunks_exact(3).map(luma).collect()
    }
}

/// 0.2126 R + 0.7152 G + 0.0722 B of one pixel's three channels (the
/// first three values of `c`), in f32: the illuminance Y of an RGB
/// irradiance ([`SurfaceRender::illuminance`]), the luminance of a
/// tonemapped colour.
#[must_use]
pub fn luma(c: &[f32]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// A rendered scene: one [`SurfaceRender`] per surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Render {
    pub surfaces: Vec<SurfaceRender>,
}

/// How to render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Per pixel, per sub-source, per solid, on one thread; no shortcuts.
    /// The reference and the benchmark baseline.
    Naive,
    /// Tests only what can shadow (see the module docs), rows in
    /// parallel. Bit-identical to [`Method::Naive`].
    Fast,
}

/// How much work a render did (see [`render_counted`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Pixel × source pairs shaded.
    pub pixel_sources: u64,
    /// Exact segment-versus-solid tests ([`crate::occluder::segment_hits_shape`] calls).
    pub segment_tests: u64,
    /// Conservative cone-versus-solid classifications (Fast only).
    pub cone_tests: u64,
    /// Clearance bounds of one line of sight from one solid (Fast only),
    /// computed when a sub-source's verdict from an earlier pixel of the
    /// row has run out.
    pub clearance_tests: u64,
    /// Pixel × source pairs where some sub-source needed an exact test
    /// (Fast, extended sources only): the penumbra, roughly.
    pub undecided_pixels: u64,
    /// Whole-disc classifications of every sub-source against one solid
    /// (Fast, soft discs: pixel × solid in a penumbra).
    pub disc_batches: u64,
    /// Sub-source verdicts those gave (disc_batches × sub-sources).
    pub disc_verdicts: u64,
    /// Whole-disc classifications proved once for a tile of pixels
    /// (Fast, soft discs: tile × solid in a penumbra).
    pub tile_batches: u64,
}

/// Below this many pixels a layer is rendered on one thread: starting the
/// threads would cost more than it saves (the result is the same).
const PARALLEL_PIXELS: usize = 1 << 15;

/// Render one source on one surface: the layer's two vectors, filled by
/// the method asked for.
fn render_layer<T: Tally>(
    scene: &Scene,
    surface: &Surface,
    source_index: usize,
    solids: &[Solid],
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> (SourceLayer, T) {
    let source = &scene.sources[source_index];
    let (nx, ny) = (surface.nx, surface.ny);
    // Zeroed memory comes lazily from the system, and the rows write every
    // value; the visibility starts at 1 (one pass, where zeroed memory
    // reused from an earlier render would take two).
    let mut unoccluded = vec![0.0f32; nx * ny];
    let mut visibility = vec![1.0f32; nx * ny];
    let eps = scene.settings.epsilon_m2;
    let tally = match method {
        Method::Naive => naive::layer(
            surface,
            source,
            solids,
            eps,
            (&mut unoccluded, &mut visibility),
            progress,
        ),
        Method::Fast => fast::layer(
            surface,
            source,
            solids,
            eps,
            parallel,
            (&mut unoccluded, &mut visibility),
            progress,
        ),
    };
    (
        SourceLayer {
            source: source_index,
            unoccluded,
            visibility,
        },
        tally,
    )
}

/// Number of rows a render of `scene` works through (for progress bars).
#[must_use]
pub fn work_rows(scene: &Scene) -> usize {
    let n = scene.enabled_sources().count();
    scene.surfaces.iter().map(|s| s.ny * n).sum()
}

/// Render every surface of the scene. `progress` is called with 1 after each
/// row of each source layer. The result does not depend on the number of
/// threads: every pixel is computed on its own, in a fixed order.
/// [`Method::Naive`] always runs on one thread.
#[must_use]
pub fn render(scene: &Scene, method: Method, progress: &(dyn Fn(usize) + Sync)) -> Render {
    render_with(scene, method, true, progress)
}

/// Like [`render`], on one thread when `parallel` is false.
#[must_use]
pub fn render_with(
    scene: &Scene,
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Render {
    render_impl::<NoCount>(scene, method, parallel, progress).0
}

/// Like [`render_with`], also counting the work done (for benchmarks; the
/// counting costs a little time, the result is the same).
#[must_use]
pub fn render_counted(scene: &Scene, method: Method, parallel: bool) -> (Render, RenderStats) {
    let (r, t) = render_impl::<Count>(scene, method, parallel, &|_| {});
    (r, t.stats())
}

fn render_impl<T: Tally>(
    scene: &Scene,
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> (Render, T) {
    let solids = solids_of(scene);
    let mut total = T::default();
    let surfaces = scene
        .surfaces
        .iter()
        .enumerate()
        .map(|(si, surface)| {
            let sources: Vec<usize> = scene.enabled_sources().map(|(k, _)| k).collect();
            let one = |&k: &usize| {
                render_layer::<T>(scene, surface, k, &solids, method, parallel, progress)
            };
            // The fast method renders the layers side by side as well (their
            // rows and strips already run in parallel; several layers give
            // the threads more to balance). The naive one stays on one
            // thread. Either way the layers come back in source order.
            let done: Vec<(SourceLayer, T)> = if method == Method::Fast && parallel {
                sources.par_iter().map(one).collect()
            } else {
                sources.iter().map(one).collect()
            };
            let mut layers = Vec::with_capacity(done.len());
            for (layer, t) in done {
                layers.push(layer);
                total = std::mem::take(&mut total).merge(t);
            }
            let rgb = composite(scene, surface.nx * surface.ny, &layers);
            SurfaceRender {
                surface: si,
                nx: surface.nx,
                ny: surface.ny,
                layers,
                rgb,
            }
        })
        .collect();
    (Render { surfaces }, total)
}

/// The unoccluded illuminance of `source` at point `p` on a surface with
/// normal `n`, without any occluder: I f cos θ / (r² + ε) (panels: the sum
/// over their sub-sources, or with the converged sampling its closed
/// form). For tests and read-outs.
#[must_use]
pub fn point_illuminance(scene: &Scene, source: &Source, p: DVec3, n: DVec3) -> f64 {
    if let Some(conv) = naive::converged(source) {
        let eps = scene.settings.epsilon_m2;
        return naive::shade_converged(source, conv, &[], p, n, eps, &mut NoCount).0;
    }
    shade_naive(
        source,
        &Pattern::of(source),
        &[],
        p,
        n,
        scene.settings.epsilon_m2,
        &mut NoCount,
    )
    .0
}

/// Whether an emitter is extended (has more than one sample point).
#[must_use]
pub fn is_extended(e: &Emitter) -> bool {
    !matches!(e, Emitter::Point)
}
