//! The results JSON of one scene: the wire types, in one place.

use crate::analysis::{Analysis, Criteria};
use crate::scene::{Distribution, Emitter, Scene};
use serde::Serialize;

/// Schema name of the results document.
pub const RESULTS_SCHEMA: &str = "scaena-results/1";

/// A source, as the results describe it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SourceInfo {
    pub label: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub position_m: [f64; 3],
    pub intensity: f64,
    pub intensity_unit: String,
    pub colour_linear_rgb: [f64; 3],
    pub colour: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subsources: Option<usize>,
    pub distribution: String,
    /// "isotropic", "spot" or "ies".
    pub distribution_kind: String,
    /// Unit aim direction of spots, IES sources and panels.
    #[serde(skip_serializing_if = "Option::is_none")]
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

/// The results of one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Results {
    pub schema: &'static str,
    pub scaena_version: &'static str,
    pub scene: String,
    pub description: String,
    pub conventions: Conventions,
    pub sources: Vec<SourceInfo>,
    pub occluders: Vec<String>,
    pub criteria: Criteria,
    #[serde(flatten)]
    pub analysis: Analysis,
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
        colour: s.colour_description.clone(),
        diameter_m,
        subsources,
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
        schema: RESULTS_SCHEMA,
        scaena_version: crate::VERSION,
        scene: scene.name.clone(),
        description: scene.description.clone(),
        conventions: Conventions {
            coordinates: "metres; right-handed; y up; floor at y = 0; the note's wall is the plane z = 5 m facing -z",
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
            .map(|o| format!("{} ({})", o.label, o.kind))
            .collect(),
        criteria: scene.criteria.clone(),
        analysis,
    }
}
