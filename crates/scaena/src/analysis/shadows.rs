//! Shadows, umbra and penumbra per source (physical rules).
//!
//! On a surface, source k *lights* a pixel where its unoccluded illuminance
//! is at least `lit_fraction` of its maximum there. Within that:
//! - shadow of k: v_k < `shadow_visibility` (0.5);
//! - umbra of k: v_k ≤ `umbra_visibility`;
//! - penumbra of k: `umbra_visibility` < v_k < `penumbra_visibility`.
//!
//! A shadow region is a connected component of the shadow mask (4- or
//! 8-connected) of at least `min_region_area_m2`. The mean measured penumbra
//! width is penumbra area / shadow-edge length, where the edge is the
//! v_k = `shadow_visibility` iso-line (marching squares between pixel
//! centres) inside the window.

use super::labels::{Region, label_where, region_sizes_where};
use crate::illuminance::SurfaceRender;
use crate::scene::{Emitter, Scene, Surface};
use serde::Serialize;

/// One shadow region on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShadowRegion {
    pub pixels: usize,
    pub area_m2: f64,
    /// Centroid in world coordinates, m.
    pub centroid_m: [f64; 3],
    /// Bounds in the surface's (u, v) coordinates from its centre, m:
    /// [u_min, u_max, v_min, v_max] (pixel edges).
    pub bounds_uv_m: [f64; 4],
    /// Whether the region touches the edge of the surface (so it may go on
    /// beyond the window).
    pub touches_edge: bool,
    pub umbra_pixels: usize,
}

/// The penumbra width at a source's shadow edge, measured and predicted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PenumbraWidth {
    /// Penumbra area / shadow-edge length, m: the mean width of the band
    /// umbra_visibility < v < penumbra_visibility.
    pub measured_mean_m: f64,
    /// Similar triangles, perpendicular to the ray:
    /// w = s (d_wall − d_occluder) / d_occluder, m.
    pub predicted_perpendicular_m: f64,
    /// The same stretched by the oblique incidence on the surface
    /// (÷ cos θ); edges running along the plane of incidence are not
    /// stretched, so the true width lies between the two.
    pub predicted_on_surface_max_m: f64,
    /// Fraction of the full penumbra w in which umbra_visibility < v <
    /// penumbra_visibility, for this source's shape at a straight edge
    /// (a disc: its circular-segment areas; a rectangle: linear).
    pub band_fraction: f64,
    /// The prediction for what is measured: band_fraction × w, across the ray
    /// and on the oblique surface, m.
    pub predicted_band_m: [f64; 2],
    /// Source size s used, m.
    pub source_size_m: f64,
    /// Distance source → occluder along the ray to the shadow centroid (the
    /// middle of the ray's chord through the occluder), m.
    pub d_occluder_m: f64,
    /// Distance source → shadow centroid, m.
    pub d_surface_m: f64,
    /// Label of the occluder used for d_occluder.
    pub occluder: String,
}

/// What one source does on one surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceShadows {
    pub label: String,
    /// Index in the scene's sources.
    pub source_index: usize,
    #[serde(rename = "type")]
    pub kind: String,
    /// Pixels this source lights (see module docs).
    pub lit_pixels: usize,
    /// Share of the surface's total light (R + G + B) brought by this source.
    pub share_of_light: f64,
    /// Mean and maximum unoccluded illuminance of this source (scalar,
    /// before colour).
    pub unoccluded_mean: f64,
    pub unoccluded_max: f64,
    pub shadow_regions: Vec<ShadowRegion>,
    /// Shadow pixels in regions too small to count.
    pub small_shadow_pixels: usize,
    pub shadow_area_m2: f64,
    pub umbra_area_m2: f64,
    pub penumbra_area_m2: f64,
    /// Length of the shadow edge (the v = shadow_visibility iso-line), m.
    pub shadow_edge_length_m: f64,
    pub penumbra_width: Option<PenumbraWidth>,
}

/// Shadows of all sources on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShadowSummary {
    /// Σ over sources of their shadow regions.
    pub shadow_count: usize,
    /// Sources that cast at least one shadow region.
    pub sources_casting_shadows: Vec<String>,
    /// Connected regions of the union of all sources' shadows (≥ min size).
    pub union_regions: usize,
    pub union_area_m2: f64,
    /// Pixels that no source lights (darkness).
    pub unlit_area_m2: f64,
}

fn region_of(
    surface: &Surface,
    reg: &Region,
    is_umbra: impl Fn(usize) -> bool,
    npx: usize,
) -> ShadowRegion {
    let area = surface.pixel_area_m2();
    let mut c = glam::DVec3::ZERO;
    for &i in &reg.pixels {
        c += surface.pixel_centre(i / npx, i % npx);
    }
    c /= reg.pixels.len() as f64;
    let (pu, pv) = surface.pitch_m();
    let u0 = -surface.width_m / 2.0 + reg.min_col as f64 * pu;
    let u1 = -surface.width_m / 2.0 + (reg.max_col + 1) as f64 * pu;
    let v1 = surface.height_m / 2.0 - reg.min_row as f64 * pv;
    let v0 = surface.height_m / 2.0 - (reg.max_row + 1) as f64 * pv;
    ShadowRegion {
        pixels: reg.pixels.len(),
        area_m2: reg.pixels.len() as f64 * area,
        centroid_m: c.to_array(),
        bounds_uv_m: [u0, u1, v0, v1],
        touches_edge: reg.min_row == 0
            || reg.min_col == 0
            || reg.max_row + 1 == surface.ny
            || reg.max_col + 1 == surface.nx,
        umbra_pixels: reg.pixels.iter().filter(|&&i| is_umbra(i)).count(),
    }
}

/// Pixel classes of one source, one byte a pixel (see [`per_source`]).
const LIT: u8 = 1;
const SHADOW: u8 = 2;
const UMBRA: u8 = 4;

/// The value `Iterator::sum` starts an `f64` sum from. The measures below
/// add up in one pass what used to be several `.sum()` calls; starting
/// from the same value keeps every result bit-identical (this matters only
/// for an empty or all −0 sum, which `.sum()` may return as −0).
fn sum_start() -> f64 {
    std::iter::empty::<f64>().sum()
}

/// Shadows of each enabled source.
#[must_use]
pub fn per_source(scene: &Scene, surface: &Surface, sr: &SurfaceRender) -> Vec<SourceShadows> {
    let c = &scene.criteria;
    let n = sr.nx * sr.ny;
    let area = surface.pixel_area_m2();
    let total_light: f64 = sr.rgb.iter().map(|&x| f64::from(x)).sum();
    use rayon::prelude::*;
    // Sources are independent: measure them in parallel (the result is in
    // layer order whatever the thread count).
    sr.layers
        .par_iter()
        .map(|l| {
            let src = &scene.sources[l.source];
            let umax = l.unoccluded.iter().copied().fold(0.0f32, f32::max);
            let thresh = l.lit_threshold(c.lit_fraction);
            let vis = &l.visibility;
            // One pass over the pixels classifies each (lit, shadow, umbra;
            // see the module docs) and adds up what is counted and summed,
            // each sum in pixel order as before.
            let mut class = vec![0u8; n];
            let (mut lit_n, mut shadow_n, mut umbra_n, mut pen_n) =
                (0usize, 0usize, 0usize, 0usize);
            let (mut arriving, mut unoccluded) = (sum_start(), sum_start());
            for ((class, &u), &vf) in class.iter_mut().zip(&l.unoccluded).zip(vis) {
                // SourceLayer::arriving and SourceLayer::lights, on the
                // pixel's values (read in order, without indexing).
                arriving += f64::from(vf * u);
                unoccluded += f64::from(u);
                if !(u > 0.0 && u >= thresh) {
                    continue;
                }
                let v = f64::from(vf);
                let mut k = LIT;
                lit_n += 1;
                if v < c.shadow_visibility {
                    k |= SHADOW;
                    shadow_n += 1;
                }
                if v <= c.umbra_visibility {
                    k |= UMBRA;
                    umbra_n += 1;
                }
                if v > c.umbra_visibility && v < c.penumbra_visibility {
                    pen_n += 1;
                }
                *class = k;
            }
            let regions = label_where(sr.nx, sr.ny, c.eight(), |i| class[i] & SHADOW != 0);
            let mut kept = Vec::new();
            let mut small = 0;
            for reg in &regions {
                if reg.pixels.len() as f64 * area + 1e-12 >= c.min_region_area_m2 {
                    kept.push(region_of(surface, reg, |i| class[i] & UMBRA != 0, sr.nx));
                } else {
                    small += reg.pixels.len();
                }
            }
            let (pu, pv) = surface.pitch_m();
            let lit_at = |i: usize| class[i] & LIT != 0;
            let edge = super::contour::contour_length_m(
                vis,
                sr.nx,
                sr.ny,
                c.shadow_visibility as f32,
                &lit_at,
                pu,
                pv,
            );
            let penumbra_area = pen_n as f64 * area;
            let light = arriving * src.colour.iter().sum::<f64>();
            let umean = if n > 0 { unoccluded / n as f64 } else { 0.0 };
            let width = predicted_width(scene, surface, l.source, &kept, penumbra_area, edge);
            SourceShadows {
                label: src.label.clone(),
                source_index: l.source,
                kind: src.type_name().to_string(),
                lit_pixels: lit_n,
                share_of_light: if total_light > 0.0 {
                    light / total_light
                } else {
                    0.0
                },
                unoccluded_mean: umean,
                unoccluded_max: f64::from(umax),
                shadow_regions: kept,
                small_shadow_pixels: small,
                shadow_area_m2: shadow_n as f64 * area,
                umbra_area_m2: umbra_n as f64 * area,
                penumbra_area_m2: penumbra_area,
                shadow_edge_length_m: edge,
                penumbra_width: width,
            }
        })
        .collect()
}

/// Source size used by the similar-triangles prediction: the soft disc's
/// diameter, a panel's width, none for point sources.
#[must_use]
pub fn source_size_m(e: &Emitter) -> Option<f64> {
    match e {
        Emitter::Point => None,
        Emitter::SoftDisc { diameter_m, .. } => Some(*diameter_m),
        Emitter::Panel { width_m, .. } => Some(*width_m),
    }
}

fn predicted_width(
    scene: &Scene,
    surface: &Surface,
    k: usize,
    regions: &[ShadowRegion],
    penumbra_area: f64,
    edge: f64,
) -> Option<PenumbraWidth> {
    let src = &scene.sources[k];
    let size = source_size_m(&src.emitter)?;
    let biggest = regions.iter().max_by_key(|r| r.pixels)?;
    let s = src.position_m;
    let p = glam::DVec3::from_array(biggest.centroid_m);
    let ray = p - s;
    let d_surface = ray.length();
    let dir = ray / d_surface;
    // The occluder the ray crosses first; d_occluder is the middle of the
    // ray's chord through it.
    let mut best: Option<(f64, f64, String)> = None;
    for o in &scene.occluders {
        for sh in &o.shapes {
            if let Some((t0, t1)) = crate::occluder::chord(sh, s, p) {
                let (a, b) = (t0.max(0.0), t1.min(1.0));
                if b > a && best.as_ref().is_none_or(|x| a < x.0) {
                    best = Some((a, 0.5 * (a + b) * d_surface, o.label.clone()));
                }
            }
        }
    }
    let (_, d_occ, occ) = best?;
    let w = size * (d_surface - d_occ) / d_occ;
    let cos_in = (-dir).dot(surface.normal).abs().max(1e-6);
    let c = &scene.criteria;
    let disc = matches!(
        src.emitter,
        Emitter::SoftDisc { .. } | Emitter::Panel { disc: true, .. }
    );
    let band = band_fraction(disc, c.umbra_visibility, c.penumbra_visibility);
    Some(PenumbraWidth {
        measured_mean_m: if edge > 0.0 {
            penumbra_area / edge
        } else {
            0.0
        },
        predicted_perpendicular_m: w,
        predicted_on_surface_max_m: w / cos_in,
        band_fraction: band,
        predicted_band_m: [band * w, band * w / cos_in],
        source_size_m: size,
        d_occluder_m: d_occ,
        d_surface_m: d_surface,
        occluder: occ,
    })
}

/// Fraction of a disc of unit diameter cut off by a straight edge at
/// offset h ∈ [0, 1] from its rim: the circular segment's area / the disc's.
#[must_use]
pub fn disc_segment_fraction(h: f64) -> f64 {
    let h = h.clamp(0.0, 1.0) * 2.0; // sagitta in units of the radius
    let a = (1.0 - h).clamp(-1.0, 1.0);
    (a.acos() - a * (1.0 - a * a).max(0.0).sqrt()) / std::f64::consts::PI
}

/// Fraction of the full penumbra width w in which lo < v < hi, at a straight
/// edge, for a disc (circular segments) or a rectangle (linear) source.
#[must_use]
pub fn band_fraction(disc: bool, lo: f64, hi: f64) -> f64 {
    if !disc {
        return (hi - lo).clamp(0.0, 1.0);
    }
    let inv = |target: f64| {
        let (mut a, mut b) = (0.0, 1.0);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if disc_segment_fraction(m) < target {
                a = m
            } else {
                b = m
            }
        }
        0.5 * (a + b)
    };
    (inv(hi) - inv(lo)).clamp(0.0, 1.0)
}

/// Union of all sources' shadows.
#[must_use]
pub fn summarise(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    per: &[SourceShadows],
) -> ShadowSummary {
    summarise_in(scene, surface, sr, per, &shadow_union(scene, sr))
}

/// Whether each pixel lies in some source's shadow (the union of the
/// sources' shadow masks), one `bool` a pixel.
#[must_use]
pub fn shadow_union(scene: &Scene, sr: &SurfaceRender) -> Vec<bool> {
    let c = &scene.criteria;
    let thresholds: Vec<f32> = sr
        .layers
        .iter()
        .map(|l| l.lit_threshold(c.lit_fraction))
        .collect();
    // Source by source over the whole image (each layer's data read in
    // order, one simple loop the compiler can vectorise) rather than pixel
    // by pixel over the sources: the union is the same either way.
    let mut union = vec![false; sr.nx * sr.ny];
    for (l, &th) in sr.layers.iter().zip(&thresholds) {
        for ((b, &u), &v) in union.iter_mut().zip(&l.unoccluded).zip(&l.visibility) {
            // SourceLayer::shadows, on the pixel's values.
            *b |= u > 0.0 && u >= th && f64::from(v) < c.shadow_visibility;
        }
    }
    union
}

/// [`summarise`] given the [`shadow_union`], which the analysis also uses
/// for the contrast and so computes once.
#[must_use]
pub fn summarise_in(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    per: &[SourceShadows],
    union: &[bool],
) -> ShadowSummary {
    UnionMeasures::measure(scene, surface, sr, union).summary(per)
}

/// What [`summarise`] measures on the whole image, apart from the
/// per-source results it only gathers: so that it can run alongside
/// [`per_source`].
#[derive(Debug, Clone, PartialEq)]
pub struct UnionMeasures {
    union_regions: usize,
    union_area_m2: f64,
    unlit_area_m2: f64,
}

impl UnionMeasures {
    /// Measure the union of shadows ([`shadow_union`]) and the unlit area.
    #[must_use]
    pub fn measure(scene: &Scene, surface: &Surface, sr: &SurfaceRender, union: &[bool]) -> Self {
        let c = &scene.criteria;
        let n = sr.nx * sr.ny;
        let area = surface.pixel_area_m2();
        // Pixels where every source's arriving light is ≤ 0 (NaN counts as
        // light), found source by source as in [`shadow_union`].
        let mut unlit = vec![true; n];
        for l in &sr.layers {
            for ((d, &u), &v) in unlit.iter_mut().zip(&l.unoccluded).zip(&l.visibility) {
                // SourceLayer::arriving is v · u.
                *d &= v * u <= 0.0;
            }
        }
        let unlit = unlit.iter().filter(|&&d| d).count();
        let union_regions = region_sizes_where(sr.nx, sr.ny, c.eight(), |i| union[i])
            .iter()
            .filter(|&&size| size as f64 * area + 1e-12 >= c.min_region_area_m2)
            .count();
        UnionMeasures {
            union_regions,
            union_area_m2: union.iter().filter(|&&b| b).count() as f64 * area,
            unlit_area_m2: unlit as f64 * area,
        }
    }

    /// The summary, with the per-source shadows.
    #[must_use]
    pub fn summary(self, per: &[SourceShadows]) -> ShadowSummary {
        ShadowSummary {
            shadow_count: per.iter().map(|s| s.shadow_regions.len()).sum(),
            sources_casting_shadows: per
                .iter()
                .filter(|s| !s.shadow_regions.is_empty())
                .map(|s| s.label.clone())
                .collect(),
            union_regions: self.union_regions,
            union_area_m2: self.union_area_m2,
            unlit_area_m2: self.unlit_area_m2,
        }
    }
}
