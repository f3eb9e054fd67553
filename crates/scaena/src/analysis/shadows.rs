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

use super::labels::{Region, label_bits, region_sizes_bits};
use crate::illuminance::{SourceLayer, SurfaceRender};
use crate::scene::{Emitter, Scene, Shape, Surface};
use serde::Serialize;

/// One shadow region on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShadowRegion {
    pub pixels: usize,
    pub area_m2: f64,
    /// Centroid in the scene's (world) frame, m: [x, y, z] (every `_xyz`
    /// field of the results is in the world frame, every `_uv` field in the
    /// surface's own, see the surface's `uv_frame`).
    #[serde(rename = "centroid_xyz_m")]
    pub centroid_m: [f64; 3],
    /// Bounds in the surface's own (u, v) coordinates from its centre, m:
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
    /// Label of the occluder used for d_occluder (the results give its
    /// index instead).
    #[serde(skip)]
    pub occluder: String,
    /// Index in the scene's occluders of the one used for d_occluder.
    pub occluder_index: usize,
    /// The same prediction for each side edge of the biggest shadow (the
    /// edge at smaller u, then at larger u), along the ray to that edge at
    /// the height of the shadow's centroid, with the band measured there.
    pub edges: Vec<EdgePenumbra>,
}

/// One side edge of a shadow: similar triangles along the ray from the
/// source's centre to the edge, and the band measured across it, both
/// along the surface's u axis on one row of pixels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EdgePenumbra {
    /// `"u_min"` (the edge at smaller u) or `"u_max"`.
    pub side: &'static str,
    /// Where the shadow edge (v = shadow_visibility) crosses the row, in the
    /// scene's (world) frame, m.
    #[serde(rename = "at_xyz_m")]
    pub at_m: [f64; 3],
    /// Distance source → the occluder along the ray to the edge (where the
    /// ray grazes it), m.
    pub d_occluder_m: f64,
    /// Distance source → the edge, m.
    pub d_surface_m: f64,
    /// Label of the occluder the ray grazes (the results give its index).
    #[serde(skip)]
    pub occluder: String,
    /// Index in the scene's occluders of the one the ray grazes.
    pub occluder_index: usize,
    /// The source's extent across the plane that holds this ray and grazes
    /// the occluder (its normal: the solid's outward normal where the ray
    /// passes it, square to the ray), m: a soft disc's diameter; a panel's
    /// width and height as seen along that normal.
    pub source_extent_m: f64,
    /// Similar triangles across the ray: source_extent × (d_surface −
    /// d_occluder) / d_occluder, m, square to the ray.
    pub predicted_across_m: f64,
    /// The same triangles on the surface: the rays from the two ends of
    /// that extent through the grazing point land this far apart along u,
    /// m (the oblique surface stretches the width across the ray). The
    /// full penumbra across this edge, from v = 0 to v = 1.
    pub predicted_on_surface_m: f64,
    /// band_fraction × the above: the prediction for the measured band, m.
    pub predicted_band_m: f64,
    /// Where the lines of sight from the edge to the source reach past an
    /// end of the solid the ray grazes (a cylinder's cap: some of them pass
    /// over or under it), how far the grazing point is from that end, m.
    /// Similar triangles for a long edge then overstate the band.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near_end_m: Option<f64>,
    /// The band umbra_visibility < v < penumbra_visibility measured along
    /// the row (crossings interpolated between pixel centres), m; `None`
    /// where the band runs off the window or into another shadow.
    pub measured_band_m: Option<f64>,
}

/// What one source does on one surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceShadows {
    /// The source's label (the results name it once, in the top-level
    /// `sources`, and refer to it here by `source_index`).
    #[serde(skip)]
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
    /// The regions (the results list at most
    /// [`crate::report::results::MAX_LISTED`], largest first; the count
    /// is `shadow_region_count`).
    #[serde(serialize_with = "crate::report::results::largest_regions")]
    pub shadow_regions: Vec<ShadowRegion>,
    /// How many regions there are.
    pub shadow_region_count: usize,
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
    /// Labels of the sources that cast at least one shadow region (the
    /// results give their indices).
    #[serde(skip)]
    pub sources_casting_shadows: Vec<String>,
    /// Indices in the scene's sources of those that cast at least one
    /// shadow region.
    pub source_indices_casting_shadows: Vec<usize>,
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

/// Class bits of a pixel for one source, one byte a pixel (see [`scan`]).
/// The source lights the pixel (see the module docs).
pub const LIT: u8 = 1;
/// Lit and in the source's shadow: v < `shadow_visibility`.
pub const SHADOW: u8 = 2;
/// Lit and in the umbra: v ≤ `umbra_visibility`.
pub const UMBRA: u8 = 4;
/// Lit and in the penumbra: `umbra_visibility` < v < `penumbra_visibility`.
pub const PENUMBRA: u8 = 8;
/// The note's "line of sight blocked" (§9.6): u > 0 and v < 0.5, whatever
/// the lit threshold (see [`super::note`]).
pub const BLOCKED: u8 = 16;
/// Some of the source's light arrives: v · u > 0, or NaN (which counts as
/// light).
pub const ARRIVES: u8 = 32;

/// Pixels classified, and summed, a block at a time: small enough for the
/// block's values to stay in the cache between the passes over it.
const BLOCK: usize = 4096;

/// The value `Iterator::sum` starts an `f64` sum from. The measures add up
/// in one pass what used to be several `.sum()` calls; starting from the
/// same value keeps every result bit-identical (this matters only for an
/// empty or all −0 sum, which `.sum()` may return as −0).
pub(crate) fn sum_start() -> f64 {
    std::iter::empty::<f64>().sum()
}

/// What one pass over a source's layer finds: the class of each pixel and
/// the counts and sums the shadow measures need. The union of the
/// sources' shadows, the note's blocked pixels and the unlit pixels all
/// follow from the classes (see [`combine`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LayerScan {
    /// [`LIT`], [`SHADOW`], [`UMBRA`], [`PENUMBRA`], [`BLOCKED`] and
    /// [`ARRIVES`] of each pixel.
    pub class: Vec<u8>,
    /// Largest unoccluded illuminance (0 if none is positive).
    pub unoccluded_max: f32,
    /// Σ v · u and Σ u over the pixels, in pixel order.
    pub arriving: f64,
    pub unoccluded: f64,
    /// Pixels lit, in shadow, in umbra, in penumbra.
    pub lit: usize,
    pub shadow: usize,
    pub umbra: usize,
    pub penumbra: usize,
}

/// `values.iter().copied().fold(0.0, f32::max)`, eight lanes at a time.
///
/// Where some value is positive the fold is the largest value, which the
/// lanes find in any order (NaN is passed over either way); otherwise it
/// is a zero whose sign depends on the order, and the fold itself is run.
fn max_from_zero(values: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let chunks = values.chunks_exact(8);
    let tail = chunks.remainder();
    for chunk in chunks {
        for (m, &x) in lanes.iter_mut().zip(chunk) {
            *m = m.max(x);
        }
    }
    let m = lanes.iter().chain(tail).copied().fold(0.0f32, f32::max);
    if m > 0.0 {
        m
    } else {
        values.iter().copied().fold(0.0f32, f32::max)
    }
}

/// How many of `class` have bit 0, 1, 2 and 3 set ([`LIT`], [`SHADOW`],
/// [`UMBRA`], [`PENUMBRA`]): eight bytes at a time, each bit added up in
/// its own byte lanes of a word (at most 255 words before the lanes are
/// emptied).
fn count_bits(class: &[u8]) -> [usize; 4] {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let mut counts = [0usize; 4];
    for part in class.chunks(255 * 8) {
        let words = part.chunks_exact(8);
        let tail = words.remainder();
        let mut lanes = [0u64; 4];
        for word in words {
            let w = u64::from_le_bytes(word.try_into().unwrap_or([0; 8]));
            for (b, lane) in lanes.iter_mut().enumerate() {
                *lane += (w >> b) & ONES;
            }
        }
        for (b, (count, lane)) in counts.iter_mut().zip(lanes).enumerate() {
            *count += lane
                .to_le_bytes()
                .iter()
                .map(|&x| usize::from(x))
                .sum::<usize>();
            *count += tail.iter().filter(|&&k| k >> b & 1 != 0).count();
        }
    }
    counts
}

/// Classify and sum one source's layer (see [`LayerScan`]).
#[must_use]
pub fn scan(c: &super::Criteria, l: &SourceLayer) -> LayerScan {
    let umax = max_from_zero(&l.unoccluded);
    // SourceLayer::lit_threshold, from the maximum found here.
    let thresh = (f64::from(umax) * c.lit_fraction) as f32;
    debug_assert_eq!(thresh.to_bits(), l.lit_threshold(c.lit_fraction).to_bits());
    // The criteria compare f64::from(v) with f64 thresholds; the same
    // comparisons of v with these f32 thresholds say the same.
    let shadow_below = super::f32_at_least(c.shadow_visibility);
    let umbra_at_most = super::f32_at_most(c.umbra_visibility);
    let penumbra_below = super::f32_at_least(c.penumbra_visibility);
    let n = l.unoccluded.len().min(l.visibility.len());
    let mut class = vec![0u8; n];
    // A block's classes as 32-bit words first: computed from the 32-bit
    // data in a loop that vectorises well, then narrowed to bytes.
    let mut wide = vec![0u32; BLOCK.min(n)];
    let (mut arriving, mut unoccluded) = (sum_start(), sum_start());
    let mut counts = [0usize; 4];
    for ((us, vs), class) in l.unoccluded[..n]
        .chunks(BLOCK)
        .zip(l.visibility[..n].chunks(BLOCK))
        .zip(class.chunks_mut(BLOCK))
    {
        // The sums, in pixel order (SourceLayer::arriving is v · u) ...
        for (&u, &v) in us.iter().zip(vs) {
            arriving += f64::from(v * u);
            unoccluded += f64::from(u);
        }
        // ... and the classes, without a branch.
        let bit = |yes: bool, bit: u8| u32::from(yes).wrapping_neg() & u32::from(bit);
        for ((k, &u), &v) in wide.iter_mut().zip(us).zip(vs) {
            // SourceLayer::lights.
            let lights = (u > 0.0) & (u >= thresh);
            let arrives = v * u;
            let within = bit(v < shadow_below, SHADOW)
                | bit(v <= umbra_at_most, UMBRA)
                | bit((v > umbra_at_most) & (v < penumbra_below), PENUMBRA);
            *k = bit(lights, LIT | SHADOW | UMBRA | PENUMBRA) & (within | u32::from(LIT))
                | bit((u > 0.0) & (v < 0.5), BLOCKED)
                | bit((arrives > 0.0) | arrives.is_nan(), ARRIVES);
        }
        for (k, &w) in class.iter_mut().zip(&wide) {
            *k = w as u8;
        }
        for (total, count) in counts.iter_mut().zip(count_bits(class)) {
            *total += count;
        }
    }
    let [lit, shadow, umbra, penumbra] = counts;
    LayerScan {
        class,
        unoccluded_max: umax,
        arriving,
        unoccluded,
        lit,
        shadow,
        umbra,
        penumbra,
    }
}

/// [`scan`] of every layer, in parallel (in layer order whatever the
/// thread count).
#[must_use]
pub fn scan_layers(c: &super::Criteria, sr: &SurfaceRender) -> Vec<LayerScan> {
    use rayon::prelude::*;
    sr.layers.par_iter().map(|l| scan(c, l)).collect()
}

/// The classes of all layers together, one byte a pixel: each bit set
/// where some layer has it. So [`SHADOW`] marks the union of the sources'
/// shadows, [`BLOCKED`] the note's blocked pixels, and a pixel without
/// [`ARRIVES`] receives no light.
#[must_use]
pub fn combine(scans: &[LayerScan], n: usize) -> Vec<u8> {
    let mut all = vec![0u8; n];
    for s in scans {
        for (a, &k) in all.iter_mut().zip(&s.class) {
            *a |= k;
        }
    }
    all
}

/// Shadows of each enabled source.
#[must_use]
pub fn per_source(scene: &Scene, surface: &Surface, sr: &SurfaceRender) -> Vec<SourceShadows> {
    let total_light: f64 = sr.rgb.iter().map(|&x| f64::from(x)).sum();
    per_source_scanned(
        scene,
        surface,
        sr,
        &scan_layers(&scene.criteria, sr),
        total_light,
    )
}

/// [`per_source`] given the layers' [`scan`]s and the surface's total
/// light Σ (R + G + B) (in pixel order, as `.sum()` adds it).
#[must_use]
pub fn per_source_scanned(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    scans: &[LayerScan],
    total_light: f64,
) -> Vec<SourceShadows> {
    use rayon::prelude::*;
    // Sources are independent: measure them in parallel (the result is in
    // layer order whatever the thread count).
    sr.layers
        .par_iter()
        .zip(scans)
        .map(|(l, scan)| source_shadows(scene, surface, sr, l, scan, total_light))
        .collect()
}

/// What one source does on the surface, from its layer's [`scan`].
fn source_shadows(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    l: &SourceLayer,
    scan: &LayerScan,
    total_light: f64,
) -> SourceShadows {
    let c = &scene.criteria;
    let n = sr.nx * sr.ny;
    let area = surface.pixel_area_m2();
    let src = &scene.sources[l.source];
    let class = &scan.class;
    let regions = label_bits(class, SHADOW, sr.nx, sr.ny, c.eight());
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
    let lit_at = |i: usize| class.get(i).is_some_and(|&k| k & LIT != 0);
    let edge = super::contour::contour_length_m(
        &l.visibility,
        sr.nx,
        sr.ny,
        c.shadow_visibility as f32,
        &lit_at,
        pu,
        pv,
    );
    let penumbra_area = scan.penumbra as f64 * area;
    let light = scan.arriving * src.colour.iter().sum::<f64>();
    let umean = if n > 0 {
        scan.unoccluded / n as f64
    } else {
        0.0
    };
    let width =
        predicted_width(scene, surface, l.source, &kept, penumbra_area, edge).map(|mut w| {
            if let Some(biggest) = kept.iter().max_by_key(|r| r.pixels) {
                w.edges = edge_penumbrae(scene, surface, l, biggest, w.band_fraction);
            }
            w
        });
    SourceShadows {
        label: src.label.clone(),
        source_index: l.source,
        kind: src.type_name().to_string(),
        lit_pixels: scan.lit,
        share_of_light: if total_light > 0.0 {
            light / total_light
        } else {
            0.0
        },
        unoccluded_mean: umean,
        unoccluded_max: f64::from(scan.unoccluded_max),
        shadow_region_count: kept.len(),
        shadow_regions: kept,
        small_shadow_pixels: small,
        shadow_area_m2: scan.shadow as f64 * area,
        umbra_area_m2: scan.umbra as f64 * area,
        penumbra_area_m2: penumbra_area,
        // + 0.0 turns a -0.0 (an empty sum of signed lengths) into 0.
        shadow_edge_length_m: edge + 0.0,
        penumbra_width: width,
    }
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
    let mut best: Option<(f64, f64, String, usize)> = None;
    for (oi, o) in scene.occluders.iter().enumerate() {
        for sh in &o.shapes {
            if let Some((t0, t1)) = crate::occluder::chord(sh, s, p) {
                let (a, b) = (t0.max(0.0), t1.min(1.0));
                if b > a && best.as_ref().is_none_or(|x| a < x.0) {
                    best = Some((a, 0.5 * (a + b) * d_surface, o.label.clone(), oi));
                }
            }
        }
    }
    let (_, d_occ, occ, occluder_index) = best?;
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
        occluder_index,
        edges: Vec::new(),
    })
}

/// Where the line from `s` to `p` passes the occluders closest: the
/// distance along it to the middle of its chord through the first solid it
/// enters, or, if it enters none, to the point where it comes nearest to
/// a solid (each solid is convex, so its distance along the line is convex
/// and a golden-section search finds the minimum). With the label.
fn grazing_distance(scene: &Scene, s: glam::DVec3, p: glam::DVec3) -> Option<Grazing<'_>> {
    let len = (p - s).length();
    let mut entered: Option<(f64, f64, usize, &Shape)> = None;
    let mut nearest: Option<(f64, f64, usize, &Shape)> = None;
    for (oi, o) in scene.occluders.iter().enumerate() {
        for sh in &o.shapes {
            if let Some((t0, t1)) = crate::occluder::chord(sh, s, p) {
                let (a, b) = (t0.max(0.0), t1.min(1.0));
                if b > a && entered.is_none_or(|x| a < x.0) {
                    entered = Some((a, 0.5 * (a + b), oi, sh));
                    continue;
                }
            }
            let dist = |t: f64| crate::occluder::distance_to_shape(sh, s + (p - s) * t);
            let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
            let g = 0.5 * (5.0_f64.sqrt() - 1.0);
            for _ in 0..80 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if dist(m1) < dist(m2) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            let t = 0.5 * (lo + hi);
            let d = dist(t);
            if nearest.is_none_or(|x| d < x.0) {
                nearest = Some((d, t, oi, sh));
            }
        }
    }
    let (t, index, shape) = match (entered, nearest) {
        (Some((_, t, l, sh)), _) | (None, Some((_, t, l, sh))) => (t, l, sh),
        (None, None) => return None,
    };
    (t > 0.0 && t < 1.0).then(|| Grazing {
        d_occluder_m: t * len,
        label: scene.occluders[index].label.clone(),
        index,
        shape,
    })
}

/// Where a ray passes an occluder closest ([`grazing_distance`]).
struct Grazing<'a> {
    /// Distance along the ray from the source, m.
    d_occluder_m: f64,
    label: String,
    /// The occluder's index in the scene.
    index: usize,
    /// The solid of that occluder the ray grazes.
    shape: &'a Shape,
}

/// The solid's outward normal at (or nearest to) x: the direction in which
/// its distance grows fastest outside it, and towards the nearest face
/// inside it. `None` at its centre or axis, where no direction is nearest.
fn outward_normal(shape: &Shape, x: glam::DVec3) -> Option<glam::DVec3> {
    use glam::DVec3;
    let n = match *shape {
        Shape::Sphere { centre_m, .. } => x - centre_m,
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let radial = DVec3::new(x.x - base_m.x, 0.0, x.z - base_m.z);
            let r = radial.length();
            let top = base_m.y + height_m;
            let axial = if x.y > top {
                x.y - top
            } else if x.y < base_m.y {
                x.y - base_m.y
            } else {
                0.0
            };
            if axial == 0.0 {
                // Beside the side (or inside): the side's normal.
                radial
            } else if r <= radius_m {
                DVec3::new(0.0, axial, 0.0)
            } else {
                // Beyond the rim: from the rim's nearest point.
                radial * ((r - radius_m) / r) + DVec3::new(0.0, axial, 0.0)
            }
        }
        Shape::Box { min_m, max_m } => {
            let below = min_m - x;
            let above = x - max_m;
            let out = below.max(above);
            if out.max_element() > 0.0 {
                // Outside: from the nearest point of the box.
                x - x.clamp(min_m, max_m)
            } else {
                // Inside: the nearest face's normal.
                let k = if out.x >= out.y && out.x >= out.z {
                    0
                } else if out.y >= out.z {
                    1
                } else {
                    2
                };
                let mut v = DVec3::ZERO;
                v[k] = if above[k] >= below[k] { 1.0 } else { -1.0 };
                v
            }
        }
    };
    n.try_normalize()
}

/// How far x lies from the nearest end of a solid that has ends along its
/// side (a cylinder's caps), measured along its axis; `None` for solids
/// without.
fn end_gap(shape: &Shape, x: glam::DVec3) -> Option<f64> {
    match *shape {
        Shape::Cylinder {
            base_m, height_m, ..
        } => Some(
            (x.y - base_m.y)
                .abs()
                .min((base_m.y + height_m - x.y).abs()),
        ),
        Shape::Sphere { .. } | Shape::Box { .. } => None,
    }
}

/// The penumbra across the two side edges of `region`, on the row through
/// its centroid (see [`EdgePenumbra`]).
fn edge_penumbrae(
    scene: &Scene,
    surface: &Surface,
    l: &SourceLayer,
    region: &ShadowRegion,
    band: f64,
) -> Vec<EdgePenumbra> {
    let c = &scene.criteria;
    let src = &scene.sources[l.source];
    if source_size_m(&src.emitter).is_none() {
        return Vec::new();
    }
    let (nx, ny) = (surface.nx, surface.ny);
    let (pu, pv) = surface.pitch_m();
    let centroid = glam::DVec3::from_array(region.centroid_m);
    let v_at = (centroid - surface.centre_m).dot(surface.v);
    let row_f = ((surface.height_m / 2.0 - v_at) / pv - 0.5).round();
    if !(row_f >= 0.0 && row_f < ny as f64) {
        return Vec::new();
    }
    let row = row_f as usize;
    let vis = |col: usize| f64::from(l.visibility[row * nx + col]);
    let u_of = |col: f64| -surface.width_m / 2.0 + (col + 0.5) * pu;
    // The shadow's span on this row, within the region's bounds.
    let [u0, u1, _, _] = region.bounds_uv_m;
    let in_bounds = |col: usize| {
        let u = u_of(col as f64);
        u > u0 && u < u1
    };
    let shadow = |col: usize| vis(col) < c.shadow_visibility;
    let cols: Vec<usize> = (0..nx).filter(|&j| in_bounds(j) && shadow(j)).collect();
    let (Some(&first), Some(&last)) = (cols.first(), cols.last()) else {
        return Vec::new();
    };
    // Where v crosses `level` between columns a and a + 1 (as a column).
    let cross = |a: usize, level: f64| {
        let (va, vb) = (vis(a), vis(a + 1));
        if (vb - va).abs() < 1e-12 {
            a as f64 + 0.5
        } else {
            a as f64 + ((level - va) / (vb - va)).clamp(0.0, 1.0)
        }
    };
    // Walk from the edge outwards (step = −1 or +1) to the first crossing
    // of `level` (rising v outwards), or inwards for falling v.
    let find = |from: usize, step: isize, level: f64, rising: bool| -> Option<f64> {
        let mut j = from as isize;
        loop {
            let k = j + step;
            if k < 0 || k >= nx as isize {
                return None;
            }
            let (vj, vk) = (vis(j as usize), vis(k as usize));
            let passes = if rising { vk >= level } else { vk <= level };
            if passes {
                let a = j.min(k) as usize;
                return Some(cross(a, level));
            }
            if rising && vk < vj - 0.05 || !rising && vk > vj + 0.05 {
                return None; // another shadow or the light's edge
            }
            j = k;
        }
    };
    let s = src.position_m;
    let mut out = Vec::new();
    for (side, edge_col, out_step) in [("u_min", first, -1_isize), ("u_max", last, 1)] {
        // The edge: v = shadow_visibility between the last shadow pixel
        // and its lit neighbour.
        let Some(edge) = find(edge_col, out_step, c.shadow_visibility, true) else {
            continue;
        };
        let b = surface.height_m / 2.0 - (row as f64 + 0.5) * pv;
        let p = surface.centre_m + u_of(edge) * surface.u + b * surface.v;
        let Some(graze) = grazing_distance(scene, s, p) else {
            continue;
        };
        let d_occ = graze.d_occluder_m;
        let ray = p - s;
        let d_surface = ray.length();
        let dir = ray / d_surface;
        let grazing = s + dir * d_occ;
        // The penumbra's two sides are the planes through the occluder's
        // edge that touch the source on either side: the ends of the
        // source's extent across the plane that holds the ray and grazes
        // the solid (its normal: the solid's outward normal there, square
        // to the ray). For a pole's side that is horizontal, whatever the
        // ray's slope.
        let Some(normal) = outward_normal(graze.shape, grazing)
            .and_then(|n| (n - n.dot(dir) * dir).try_normalize())
        else {
            continue;
        };
        // (A soft disc faces the point it lights: it is square to the ray.)
        let (Some(end_a), Some(end_b)) = (
            src.emitter.farthest_along(normal, dir).map(|o| s + o),
            src.emitter.farthest_along(-normal, dir).map(|o| s + o),
        ) else {
            continue;
        };
        let extent = (end_a - end_b).dot(normal).abs();
        let land = |r: glam::DVec3| {
            let den = (grazing - r).dot(surface.normal);
            (den.abs() > 1e-12).then(|| {
                let lambda = (surface.centre_m - r).dot(surface.normal) / den;
                r + (grazing - r) * lambda
            })
        };
        let (Some(a), Some(bb)) = (land(end_a), land(end_b)) else {
            continue;
        };
        let predicted = (a - bb).dot(surface.u).abs();
        // The band: from the inner crossing of umbra_visibility to the
        // outer crossing of penumbra_visibility.
        let outer = find(edge_col, out_step, c.penumbra_visibility, true);
        let lit_neighbour = (edge_col as isize + out_step) as usize;
        let inner = find(lit_neighbour, -out_step, c.umbra_visibility, false);
        let measured = match (outer, inner) {
            (Some(o), Some(i)) => Some((o - i).abs() * pu),
            _ => None,
        };
        out.push(EdgePenumbra {
            side,
            at_m: p.to_array(),
            d_occluder_m: d_occ,
            d_surface_m: d_surface,
            occluder: graze.label,
            occluder_index: graze.index,
            source_extent_m: extent,
            near_end_m: end_gap(graze.shape, grazing)
                .filter(|&gap| gap < 0.5 * extent * (d_surface - d_occ) / d_surface),
            predicted_across_m: extent * (d_surface - d_occ) / d_occ,
            predicted_on_surface_m: predicted,
            predicted_band_m: band * predicted,
            measured_band_m: measured,
        });
    }
    out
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
    let all = combine(&scan_layers(&scene.criteria, sr), sr.nx * sr.ny);
    UnionMeasures::measure(scene, surface, sr, &all).summary(per)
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
    /// Measure the union of shadows and the unlit area, given the layers'
    /// classes [`combine`]d.
    #[must_use]
    pub fn measure(scene: &Scene, surface: &Surface, sr: &SurfaceRender, all: &[u8]) -> Self {
        let c = &scene.criteria;
        let area = surface.pixel_area_m2();
        // Pixels where every source's arriving light is ≤ 0, and pixels in
        // some source's shadow.
        let (mut unlit, mut union) = (0usize, 0usize);
        for &k in all {
            unlit += usize::from(k & ARRIVES == 0);
            union += usize::from(k & SHADOW != 0);
        }
        let union_regions = region_sizes_bits(all, SHADOW, sr.nx, sr.ny, c.eight())
            .iter()
            .filter(|&&size| size as f64 * area + 1e-12 >= c.min_region_area_m2)
            .count();
        UnionMeasures {
            union_regions,
            union_area_m2: union as f64 * area,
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
            source_indices_casting_shadows: per
                .iter()
                .filter(|s| !s.shadow_regions.is_empty())
                .map(|s| s.source_index)
                .collect(),
            union_regions: self.union_regions,
            union_area_m2: self.union_area_m2,
            unlit_area_m2: self.unlit_area_m2,
        }
    }
}
