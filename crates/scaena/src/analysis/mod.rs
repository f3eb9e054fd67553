//! Analysis of a rendered scene, the way the note does it, made precise.
//!
//! Two criteria sets are computed on every run and reported side by side:
//!
//! - **`physical`** (the default): rules that mean what the note means,
//!   measured on linear quantities — each source's visibility map v_k and
//!   the linear illuminance. See [`shadows`], [`mixing`], [`contrast`].
//! - **`note-v0.1`**: the note's §6 and §9 rules exactly as written,
//!   measured on the tonemapped image. See [`note`].
//!
//! Every threshold is a named field of [`Criteria`], settable in a scene
//! file's `[analysis]` table.

pub mod contour;
pub mod contrast;
pub mod geometry;
pub mod gradient;
pub mod labels;
pub mod mixing;
pub mod note;
pub mod shadows;
pub mod task_areas;
pub mod verdict;

use crate::illuminance::{Render, SurfaceRender};
use crate::scene::{Scene, Surface};
use serde::{Deserialize, Serialize};

/// The named thresholds of both criteria sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Criteria {
    // ---- physical ----
    /// A pixel is in the shadow of source k where v_k < this (0.5: the
    /// geometric shadow edge of the source centre).
    pub shadow_visibility: f64,
    /// Umbra: v_k ≤ this (the source is (almost) wholly hidden).
    pub umbra_visibility: f64,
    /// Penumbra: umbra_visibility < v_k < this.
    pub penumbra_visibility: f64,
    /// A source "lights" a pixel where its unoccluded illuminance is at least
    /// this fraction of its maximum on the surface; shadows are only counted
    /// there (a spot casts no shadow outside its beam).
    pub lit_fraction: f64,
    /// Smallest shadow (or mixing) region that counts, m². Default 0.108 m²
    /// = the note's 30 pixels at its pitch of 0.06 m.
    pub min_region_area_m2: f64,
    /// Connectivity of regions: 4 (as scipy.ndimage.label) or 8.
    pub connectivity: u8,
    /// Penumbra is detected when some source's mean penumbra width
    /// (penumbra area / shadow-edge length) is at least this, m.
    pub min_penumbra_width_m: f64,
    /// In colour mixing, a source takes part in a pixel when it brings at
    /// least this share of the pixel's light (R + G + B).
    pub mixing_min_share: f64,
    /// Two sources differ in colour when their rg chromaticities
    /// (r/(r+g+b), g/(r+g+b)) are at least this far apart.
    pub mixing_min_chroma_distance: f64,
    /// M1 falls on "multiple shadows" when at least this many sources cast
    /// a shadow region.
    pub multiple_shadow_sources: usize,
    // ---- note-v0.1 ----
    /// Minimum size of a shadow region, pixels (note §9.6).
    pub note_min_region_pixels: usize,
    /// Band of gradient magnitude per pixel of the tonemapped luminance
    /// (note §9.7).
    pub note_gradient_low: f64,
    pub note_gradient_high: f64,
    /// Penumbra detected when at least this fraction of all pixels lies in
    /// the gradient band (note §9.7: 2 %).
    pub note_penumbra_fraction: f64,
    /// Colour mixing: a pixel with all three tonemapped channels ≥ this
    /// (note §9.8: 0.1) ...
    pub note_mixing_channel_min: f64,
    /// ... and more than this many such pixels (note §9.8: 50).
    pub note_mixing_min_pixels: usize,
    /// M1 falls when the shadow count is at least this (note §6, literally 1).
    pub note_shadow_count: usize,
}

impl Default for Criteria {
    fn default() -> Self {
        Criteria {
            shadow_visibility: 0.5,
            umbra_visibility: 0.02,
            penumbra_visibility: 0.98,
            lit_fraction: 0.01,
            min_region_area_m2: 0.108,
            connectivity: 4,
            min_penumbra_width_m: 0.01,
            mixing_min_share: 0.1,
            mixing_min_chroma_distance: 0.05,
            multiple_shadow_sources: 2,
            note_min_region_pixels: 30,
            note_gradient_low: 0.03,
            note_gradient_high: 0.2,
            note_penumbra_fraction: 0.02,
            note_mixing_channel_min: 0.1,
            note_mixing_min_pixels: 50,
            note_shadow_count: 1,
        }
    }
}

impl Criteria {
    /// Check every threshold; on error the field name and what is allowed.
    ///
    /// # Errors
    /// `(field, message)` of the first bad value.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let unit = |name: &str, v: f64| -> Result<(), (String, String)> {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err((
                    name.to_string(),
                    format!("must be between 0 and 1, got {v}"),
                ))
            }
        };
        unit("shadow_visibility", self.shadow_visibility)?;
        unit("umbra_visibility", self.umbra_visibility)?;
        unit("penumbra_visibility", self.penumbra_visibility)?;
        unit("lit_fraction", self.lit_fraction)?;
        unit("mixing_min_share", self.mixing_min_share)?;
        unit(
            "mixing_min_chroma_distance",
            self.mixing_min_chroma_distance,
        )?;
        unit("note_penumbra_fraction", self.note_penumbra_fraction)?;
        unit("note_mixing_channel_min", self.note_mixing_channel_min)?;
        if self.umbra_visibility >= self.penumbra_visibility {
            return Err((
                "umbra_visibility".into(),
                "must be below penumbra_visibility".into(),
            ));
        }
        let nonneg = |name: &str, v: f64, hi: f64| -> Result<(), (String, String)> {
            if v.is_finite() && v >= 0.0 && v <= hi {
                Ok(())
            } else {
                Err((
                    name.to_string(),
                    format!("must be between 0 and {hi}, got {v}"),
                ))
            }
        };
        nonneg("min_region_area_m2", self.min_region_area_m2, 1.0e6)?;
        nonneg("min_penumbra_width_m", self.min_penumbra_width_m, 1.0e3)?;
        nonneg("note_gradient_low", self.note_gradient_low, 1.0)?;
        nonneg("note_gradient_high", self.note_gradient_high, 1.0)?;
        if self.note_gradient_low > self.note_gradient_high {
            return Err((
                "note_gradient_low".into(),
                "must not exceed note_gradient_high".into(),
            ));
        }
        if self.connectivity != 4 && self.connectivity != 8 {
            return Err((
                "connectivity".into(),
                format!("must be 4 or 8, got {}", self.connectivity),
            ));
        }
        if self.multiple_shadow_sources < 2 {
            return Err((
                "multiple_shadow_sources".into(),
                "must be at least 2".into(),
            ));
        }
        Ok(())
    }

    /// Nothing to normalise yet; kept so that resolving stays one path.
    pub fn normalise(&mut self) {}

    fn eight(&self) -> bool {
        self.connectivity == 8
    }
}

/// The least `f32` at or above `s`: for every `f32` x,
/// `f64::from(x) < s` exactly when `x < f32_at_least(s)`, and
/// `f64::from(x) >= s` exactly when `x >= f32_at_least(s)` (NaN: all false).
/// So a criterion on f64 can be tested on the f32 data as it is.
fn f32_at_least(s: f64) -> f32 {
    let f = s as f32;
    if f64::from(f) < s { f.next_up() } else { f }
}

/// The greatest `f32` at or below `s`: for every `f32` x,
/// `f64::from(x) <= s` exactly when `x <= f32_at_most(s)`, and
/// `f64::from(x) > s` exactly when `x > f32_at_most(s)` (NaN: all false).
fn f32_at_most(s: f64) -> f32 {
    let f = s as f32;
    if f64::from(f) > s { f.next_down() } else { f }
}

/// Everything measured on one surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceAnalysis {
    pub surface: String,
    /// The surface's own frame, in which every `_uv` field of this surface
    /// is given.
    pub uv_frame: UvFrame,
    pub resolution: [usize; 2],
    pub pixel_pitch_m: [f64; 2],
    /// Emin, Eavg, Emax, U0 of the illuminance (luminance-weighted Y).
    pub illuminance: contrast::Statistics,
    /// "lx" in photometric units, "rel." in the note's relative units.
    pub illuminance_unit: String,
    /// Diffuse reflectance ρ of the surface.
    pub reflectance: f64,
    /// Luminance of the (Lambertian) surface, L = ρ E / π.
    pub luminance: contrast::Statistics,
    /// "cd/m²" in photometric units, "rel." otherwise.
    pub luminance_unit: String,
    pub sources: Vec<shadows::SourceShadows>,
    pub shadows: shadows::ShadowSummary,
    pub colour_mixing: mixing::Mixing,
    pub contrast: contrast::Contrast,
    pub clipping: contrast::Clipping,
    pub note_v0_1: note::NoteMeasures,
    pub geometry: Vec<geometry::ShadowGeometry>,
    pub criteria: verdict::BothVerdicts,
    /// The scene's task areas on this surface, each with its own figures.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub task_areas: Vec<task_areas::TaskAreaMeasures>,
}

/// A surface's own frame: a point at (u, v) in it (metres from the
/// surface's centre) is `centre_xyz_m + u · u_axis_xyz + v · v_axis_xyz` in
/// the scene's frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UvFrame {
    /// The surface's centre, scene frame, m.
    pub centre_xyz_m: [f64; 3],
    /// Unit vector of +u (pixel columns grow along it), scene frame.
    pub u_axis_xyz: [f64; 3],
    /// Unit vector of +v (pixel rows grow against it), scene frame.
    pub v_axis_xyz: [f64; 3],
    /// Unit normal of the lit side, scene frame.
    pub normal_xyz: [f64; 3],
    /// The window's extent: u from −w/2 to w/2, v from −h/2 to h/2, m.
    pub size_uv_m: [f64; 2],
}

impl UvFrame {
    /// The frame of `surface`.
    #[must_use]
    pub fn of(surface: &Surface) -> Self {
        UvFrame {
            centre_xyz_m: surface.centre_m.to_array(),
            u_axis_xyz: surface.u.to_array(),
            v_axis_xyz: surface.v.to_array(),
            normal_xyz: surface.normal.to_array(),
            size_uv_m: [surface.width_m, surface.height_m],
        }
    }
}

/// The analysis of a whole scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub surfaces: Vec<SurfaceAnalysis>,
    /// The verdict over all surfaces: M1 falls if it falls on any.
    pub verdict: verdict::BothVerdicts,
}

/// Analyse one surface.
///
/// The measures share their passes over the pixels: one over each source's
/// layer ([`shadows::scan`]), whose classes, combined, give the union of
/// shadows, the note's blocked pixels and the unlit ones; one over the RGB
/// irradiance ([`contrast::Light`]); and one over the tonemapped image, a
/// block at a time, for colour mixing, clipping and the note's display
/// rules. The two sides run side by side, and so do the measures within.
#[must_use]
pub fn analyse_surface(scene: &Scene, surface: &Surface, sr: &SurfaceRender) -> SurfaceAnalysis {
    let c = &scene.criteria;
    let n = sr.nx * sr.ny;
    let exposure = scene.settings.exposure;
    let tone = crate::tonemap::Tonemapped {
        rgb: &sr.rgb,
        exposure,
    };
    let (
        (sources, summary, geometry, contrast, light, note_regions),
        (colour_mixing, clipping, display),
    ) = rayon::join(
        || {
            let (scans, light) = rayon::join(
                || shadows::scan_layers(c, sr),
                || contrast::Light::measure(&sr.rgb, exposure),
            );
            let all = shadows::combine(&scans, n);
            let ((sources, geometry), (union, (contrast, note_regions))) = rayon::join(
                || {
                    let sources =
                        shadows::per_source_scanned(scene, surface, sr, &scans, light.total);
                    let geometry = geometry::explain(scene, surface, &sources);
                    (sources, geometry)
                },
                || {
                    rayon::join(
                        || shadows::UnionMeasures::measure(scene, surface, sr, &all),
                        || {
                            rayon::join(
                                || contrast::measure_light(&light, &sr.rgb, &all),
                                || note::shadow_regions(c, &all, sr.nx, sr.ny),
                            )
                        },
                    )
                },
            );
            let summary = union.summary(&sources);
            (sources, summary, geometry, contrast, light, note_regions)
        },
        || {
            let mut mixer = mixing::Mixer::new(scene, sr);
            let mut clipping = contrast::ClippingCounts::new(exposure);
            let mut display = note::Display::new(c, tone.pixels());
            tone.for_each_block(|first, rgb, t| {
                mixer.add(first, t);
                clipping.add(rgb, t);
                display.add(t);
            });
            (
                mixer.finish(scene, surface, sr),
                clipping.finish(),
                display.finish(c, sr.nx, sr.ny),
            )
        },
    );
    let note_v0_1 = note::assemble(c, note_regions, display, n);
    let criteria = verdict::judge(c, &sources, &colour_mixing, &note_v0_1);
    let (px, py) = surface.pitch_m();
    let stats = light.statistics;
    let k = surface.reflectance / std::f64::consts::PI;
    let luminance = contrast::Statistics {
        min: stats.min * k,
        avg: stats.avg * k,
        max: stats.max * k,
        uniformity_u0: stats.uniformity_u0,
    };
    let photometric = scene.settings.units == crate::scene::Units::Photometric;
    SurfaceAnalysis {
        surface: surface.label.clone(),
        uv_frame: UvFrame::of(surface),
        resolution: [surface.nx, surface.ny],
        pixel_pitch_m: [px, py],
        illuminance: stats,
        illuminance_unit: scene.settings.units.illuminance_label().to_string(),
        reflectance: surface.reflectance,
        luminance,
        luminance_unit: if photometric { "cd/m²" } else { "rel." }.to_string(),
        sources,
        shadows: summary,
        colour_mixing,
        contrast,
        clipping,
        note_v0_1,
        geometry,
        criteria,
        task_areas: task_areas::measure(scene, sr.surface, surface, sr),
    }
}

/// Analyse every surface of a render.
#[must_use]
pub fn analyse(scene: &Scene, render: &Render) -> Analysis {
    let surfaces: Vec<SurfaceAnalysis> = render
        .surfaces
        .iter()
        .map(|sr| analyse_surface(scene, &scene.surfaces[sr.surface], sr))
        .collect();
    let verdict = verdict::combine(surfaces.iter().map(|s| &s.criteria));
    Analysis { surfaces, verdict }
}
