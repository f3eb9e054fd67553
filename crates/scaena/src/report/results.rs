//! The results JSON of one scene: the wire types, in one place.
//!
//! Described field by field in `docs/results.schema.json` (JSON Schema,
//! draft 2020-12); `tests/suite/results_schema.rs` validates every shipped
//! scene's results against it.
//!
//! Frames: a field ending in `_xyz_m` (or `_xyz`) is in the scene's frame;
//! one ending in `_uv_m` is in a surface's own frame (metres from its
//! centre along its u and v axes, given in that surface's `uv_frame`).
//! No number is written as `-0.0`.
//!
//! Size: every label is named once, in the top-level `sources`,
//! `occluders` and per surface; repeated places refer to items by index
//! (`source_index`, `occluder_index`, `source_indices…`), explanations
//! are templates with `{source}`, `{occluder}`, `{surface}`, and lists
//! that grow with the pixels (shadow regions, mixing zones, the note's
//! region sizes) are cut at [`MAX_LISTED`] items with their full count
//! beside them. The document's length is then at most [`size_bound`] of
//! the scene (tested on a hostile scene in `tests/suite/output_bounds.rs`).

use crate::analysis::{Analysis, Criteria};
use crate::experiment::PointFit;
use crate::scene::{Distribution, Emitter, Scene};
use serde::{Serialize, Serializer};

/// Schema name of the results document.
pub const RESULTS_SCHEMA: &str = "scaena-results/2";

/// The most items the results list where a list grows with the pixels
/// (shadow regions per source, mixing zones, the note's region sizes).
pub const MAX_LISTED: usize = 32;

/// Serialise at most [`MAX_LISTED`] items of a list (kept in its order).
///
/// # Errors
/// Those of the serializer.
pub fn first_listed<T: Serialize, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().take(MAX_LISTED))
}

/// Serialise the [`MAX_LISTED`] largest shadow regions, in their order.
///
/// # Errors
/// Those of the serializer.
pub fn largest_regions<S: Serializer>(
    v: &[crate::analysis::shadows::ShadowRegion],
    s: S,
) -> Result<S::Ok, S::Error> {
    if v.len() <= MAX_LISTED {
        return s.collect_seq(v);
    }
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[b].pixels.cmp(&v[a].pixels).then(a.cmp(&b)));
    order.truncate(MAX_LISTED);
    order.sort_unstable();
    s.collect_seq(order.into_iter().map(|i| &v[i]))
}

/// An occluder, as the results name it (once).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OccluderInfo {
    pub label: String,
    /// "person", "cylinder", "sphere" or "box".
    pub kind: String,
}

/// The best single isotropic point source fitted to one surface
/// (`experiment::fit`), as the results give it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointFitInfo {
    /// Index in `surfaces`.
    pub surface_index: usize,
    #[serde(flatten)]
    pub fit: PointFit,
    /// The sentence added to the physical verdict's evidence.
    pub evidence: String,
    /// The residual map's file (`render` writes it), if written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_file: Option<String>,
}

/// A source, as the results describe it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceInfo {
    pub label: String,
    #[serde(rename = "type")]
    pub kind: String,
    /// Where it stands, scene frame, m.
    #[serde(rename = "position_xyz_m")]
    pub position_m: [f64; 3],
    pub intensity: f64,
    pub intensity_unit: String,
    pub colour_linear_rgb: [f64; 3],
    /// CIE 1931 chromaticity of `colour_linear_rgb` (the colour rendered,
    /// gel included).
    pub chromaticity_xy: [f64; 2],
    /// The colour temperature, K, when the colour is given as one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colour_temperature_k: Option<f64>,
    /// The black body's own chromaticity, when the colour is a colour
    /// temperature (before any gel). It differs from `chromaticity_xy`
    /// below about 1910 K, where the black body lies outside the sRGB
    /// gamut and its blue is clipped (a warning says so).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub black_body_xy: Option<[f64; 2]>,
    pub colour: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// The sub-sources of a soft source or panel that samples as the note
    /// does (none for a converged disc).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subsources: Option<usize>,
    /// How a soft source's or panel's visibility is computed: "converged"
    /// or "note" (its sub-sources).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<String>,
    pub distribution: String,
    /// "isotropic", "spot" or "ies".
    pub distribution_kind: String,
    /// Unit aim direction of spots, IES sources and panels, scene frame.
    #[serde(rename = "aim_xyz", skip_serializing_if = "Option::is_none")]
    pub aim: Option<[f64; 3]>,
    pub enabled: bool,
}

/// Conventions every consumer needs to read the numbers and images.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Conventions {
    pub coordinates: &'static str,
    pub pixels: &'static str,
    pub illuminance: &'static str,
    pub tonemapping: &'static str,
    pub epsilon_m2: f64,
    pub units: String,
}

/// The results of one scene. Serialised without `-0.0` (see
/// [`Results::to_json`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Results {
    pub wire: ResultsWire,
}

impl std::ops::Deref for Results {
    type Target = ResultsWire;
    fn deref(&self) -> &ResultsWire {
        &self.wire
    }
}

impl std::ops::DerefMut for Results {
    fn deref_mut(&mut self) -> &mut ResultsWire {
        &mut self.wire
    }
}

/// `-0.0` → `0.0` everywhere in a JSON value.
fn no_negative_zero(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n)
            if n.as_f64().is_some_and(|x| x == 0.0 && x.is_sign_negative()) =>
        {
            *n = serde_json::Number::from(0u8);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(no_negative_zero),
        serde_json::Value::Object(o) => o.values_mut().for_each(no_negative_zero),
        _ => {}
    }
}

impl Serialize for Results {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut v = serde_json::to_value(&self.wire).map_err(serde::ser::Error::custom)?;
        no_negative_zero(&mut v);
        v.serialize(s)
    }
}

impl Results {
    /// The document, pretty-printed.
    ///
    /// # Errors
    /// Never in practice (every number is finite).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// Add the best single point source of each surface: listed in
    /// `point_source_fit`, and its sentence added to the evidence of the
    /// physical verdict (of the surface and of the scene).
    pub fn add_point_fits(&mut self, fits: Vec<(usize, PointFit, Option<String>)>) {
        for (si, fit, residual_file) in fits {
            let evidence = fit.evidence();
            if let Some(sa) = self.wire.analysis.surfaces.get_mut(si) {
                sa.criteria.physical.evidence.push(evidence.clone());
            }
            self.wire
                .analysis
                .verdict
                .physical
                .evidence
                .push(evidence.clone());
            self.wire.point_source_fit.push(PointFitInfo {
                surface_index: si,
                fit,
                evidence,
                residual_file,
            });
        }
    }
}

/// The fields of [`Results`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResultsWire {
    pub schema: &'static str,
    pub scaena_version: &'static str,
    pub scene: String,
    pub description: String,
    pub conventions: Conventions,
    pub sources: Vec<SourceInfo>,
    pub occluders: Vec<OccluderInfo>,
    pub criteria: Criteria,
    #[serde(flatten)]
    pub analysis: Analysis,
    /// The best single point source per surface, when fitted (`render`
    /// and `reproduce` fit it; the Lab's live results do not).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub point_source_fit: Vec<PointFitInfo>,
}

fn source_info(scene: &Scene, s: &crate::scene::Source) -> SourceInfo {
    let (diameter_m, subsources) = match &s.emitter {
        Emitter::Point => (None, None),
        Emitter::SoftDisc {
            diameter_m,
            subsources,
        } => (Some(*diameter_m), Some(*subsources)),
        Emitter::Panel {
            width_m,
            subsources,
            ..
        } => (Some(*width_m), Some(*subsources)),
    };
    let converged = s.sampling == crate::scene::Sampling::Converged;
    let subsources = subsources.filter(|_| !converged);
    let sampling = match (&s.emitter, converged) {
        (Emitter::Point, _) => None,
        (_, true) => Some("converged".to_string()),
        (_, false) => Some("note".to_string()),
    };
    let distribution_kind = match &s.distribution {
        Distribution::Isotropic => "isotropic",
        Distribution::Spot { .. } => "spot",
        Distribution::Ies { .. } => "ies",
    }
    .to_string();
    let distribution = match &s.distribution {
        Distribution::Isotropic => "isotropic".to_string(),
        Distribution::Spot { .. } => "spot (GDTF beam/field angles)".to_string(),
        Distribution::Ies { peak_cd, .. } => format!("IES profile, peak {peak_cd:.1} cd"),
    };
    SourceInfo {
        label: s.label.clone(),
        kind: s.type_name().to_string(),
        position_m: s.position_m.to_array(),
        intensity: s.intensity,
        intensity_unit: scene.settings.units.intensity_label().to_string(),
        colour_linear_rgb: s.colour,
        chromaticity_xy: crate::colour::planck::xyz_to_xy(
            crate::colour::planck::linear_srgb_to_xyz(s.colour),
        ),
        colour_temperature_k: s.colour_temperature_k,
        black_body_xy: s.colour_temperature_k.map(crate::colour::planck::cct_to_xy),
        colour: s.colour_description.clone(),
        diameter_m,
        subsources,
        sampling,
        distribution,
        distribution_kind,
        aim: s.aim().map(|a| a.to_array()),
        enabled: s.enabled,
    }
}

/// Build the results document.
#[must_use]
pub fn results(scene: &Scene, analysis: Analysis) -> Results {
    Results {
        wire: ResultsWire {
            schema: RESULTS_SCHEMA,
            scaena_version: crate::VERSION,
            scene: scene.name.clone(),
            description: scene.description.clone(),
            conventions: Conventions {
                coordinates: "metres; right-handed; y up; floor at y = 0; the note's wall is the plane z = 5 m facing -z; fields ending in _xyz_m or _xyz are in this scene frame, fields ending in _uv_m in the surface's own frame (metres from its centre along the u and v axes of its uv_frame)",
                pixels: "row 0 = top of the window (largest v), column 0 = smallest u; values at pixel centres",
                illuminance: "per channel E = sum_k v_k I_k f_k cos(theta_k) / (r_k^2 + epsilon) c_k; scalar illuminance = Rec.709 luminance of the RGB irradiance",
                tonemapping: "Reinhard x/(1+x) per channel after exposure, for display and the note-v0.1 rules; physical rules use linear values",
                epsilon_m2: scene.settings.epsilon_m2,
                units: scene.settings.units.illuminance_label().to_string(),
            },
            sources: scene
                .sources
                .iter()
                .map(|s| source_info(scene, s))
                .collect(),
            occluders: scene
                .occluders
                .iter()
                .map(|o| OccluderInfo {
                    label: o.label.clone(),
                    kind: o.kind.to_string(),
                })
                .collect(),
            criteria: scene.criteria.clone(),
            analysis,
            point_source_fit: Vec::new(),
        },
    }
}

/// Bytes of JSON any one source's own entry can take at most (its label
/// and colour words escaped, its numbers).
const PER_SOURCE: usize = 2048;
/// … an occluder's entry.
const PER_OCCLUDER: usize = 512;
/// … a surface's fixed part (statistics, contrast, clipping, verdicts,
/// frame, note measures without their list).
const PER_SURFACE: usize = 8192;
/// … one source on one surface without its regions (shares, areas,
/// penumbra with both edges).
const PER_SURFACE_SOURCE: usize = 4096;
/// … one listed shadow region, zone entry (without its indices) or note
/// region size.
const PER_LISTED: usize = 512;
/// … one source × occluder × surface geometry entry (its explanation is
/// a template without labels).
const PER_GEOMETRY: usize = 1024;
/// … one task area.
const PER_TASK_AREA: usize = 1024;
/// … one fitted point source.
const PER_FIT: usize = 2048;
/// The fixed part (conventions, criteria, the verdict) and the description
/// (at most 4096 characters, each at most 6 bytes escaped).
const FIXED: usize = 16384 + 6 * crate::scene::MAX_DESCRIPTION_CHARS;

/// The most bytes the pretty-printed results of `scene` take: a sum of
/// terms in S sources, O occluders, F surfaces and T task areas, none of
/// them in the pixels,
///
/// ```text
/// FIXED + 2048 S + 512 O + F (8192 + 2048) + 1024 T
///   + F S (4096 + 512 · 32)            per source on a surface, ≤ 32 regions
///   + F · 32 (512 + 8 S)                ≤ 32 mixing zones, each ≤ S indices
///   + F · 32 · 512                      ≤ 32 of the note's region sizes
///   + F S O · 1024                      where each shadow falls
/// ```
///
/// with FIXED = 16 kB + 6 × 4096 (the description). Labels (≤ 64
/// characters) appear once each, so they sit in the per-item terms.
#[must_use]
pub fn size_bound(scene: &Scene) -> usize {
    let s = scene.sources.len();
    let o = scene.occluders.len();
    let f = scene.surfaces.len();
    let t = scene.task_areas.len();
    FIXED
        + PER_SOURCE * s
        + PER_OCCLUDER * o
        + f * (PER_SURFACE + PER_FIT)
        + PER_TASK_AREA * t
        + f * s * (PER_SURFACE_SOURCE + PER_LISTED * MAX_LISTED)
        + f * MAX_LISTED * (PER_LISTED + 8 * s)
        + f * MAX_LISTED * PER_LISTED
        + f * s * o * PER_GEOMETRY
}
