//! The verdict on M1 ("one ideal point source"), under both criteria sets.
//!
//! M1 is refuted when any path holds (note §6):
//! - `multiple_shadows` — physical: shadows from at least
//!   `multiple_shadow_sources` (2) different sources; note-v0.1: a shadow
//!   count ≥ `note_shadow_count` (literally 1, so a single hard shadow
//!   already "refutes" M1 — the note means more than one);
//! - `penumbra` — physical: a measured mean penumbra width ≥
//!   `min_penumbra_width_m`; note-v0.1: the gradient-band rule;
//! - `colour_mixing` — physical: light of different colours from two or
//!   more sources meeting on ≥ `min_region_area_m2`; note-v0.1: the
//!   all-channels-≥-0.1 rule.

use super::Criteria;
use super::mixing::Mixing;
use super::note::NoteMeasures;
use super::shadows::SourceShadows;
use serde::Serialize;

/// Supported or refuted, and by which paths.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// "supported" or "refuted".
    pub m1: String,
    /// The falsification paths that hold, in the note's order.
    pub paths: Vec<String>,
    pub shadow_count: usize,
    pub penumbra: bool,
    pub colour_mixing: bool,
    /// Further evidence in words (under `physical`: how far the best single
    /// point source is off, when it was fitted).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub evidence: Vec<String>,
}

/// Both criteria sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BothVerdicts {
    pub physical: Verdict,
    #[serde(rename = "note-v0.1")]
    pub note_v0_1: Verdict,
}

fn verdict(multiple: bool, shadow_count: usize, penumbra: bool, mixing: bool) -> Verdict {
    let mut paths = Vec::new();
    if multiple {
        paths.push("multiple_shadows".to_string());
    }
    if penumbra {
        paths.push("penumbra".to_string());
    }
    if mixing {
        paths.push("colour_mixing".to_string());
    }
    Verdict {
        m1: if paths.is_empty() {
            "supported"
        } else {
            "refuted"
        }
        .to_string(),
        paths,
        evidence: Vec::new(),
        shadow_count,
        penumbra,
        colour_mixing: mixing,
    }
}

/// Judge one surface.
#[must_use]
pub fn judge(
    c: &Criteria,
    sources: &[SourceShadows],
    mixing: &Mixing,
    note: &NoteMeasures,
) -> BothVerdicts {
    let casting = sources
        .iter()
        .filter(|s| !s.shadow_regions.is_empty())
        .count();
    let count: usize = sources.iter().map(|s| s.shadow_regions.len()).sum();
    let penumbra = sources.iter().any(|s| {
        s.penumbra_area_m2 > 0.0
            && s.shadow_edge_length_m > 0.0
            && s.penumbra_area_m2 / s.shadow_edge_length_m >= c.min_penumbra_width_m
    });
    BothVerdicts {
        physical: verdict(
            casting >= c.multiple_shadow_sources,
            count,
            penumbra,
            mixing.detected,
        ),
        note_v0_1: verdict(
            note.shadow_count >= c.note_shadow_count,
            note.shadow_count,
            note.penumbra_detected,
            note.mixing_detected,
        ),
    }
}

/// Combine the verdicts of several surfaces: a path holds if it holds on any.
pub fn combine<'a>(all: impl Iterator<Item = &'a BothVerdicts> + Clone) -> BothVerdicts {
    let one = |pick: &dyn Fn(&BothVerdicts) -> &Verdict| {
        let vs: Vec<&Verdict> = all.clone().map(pick).collect();
        verdict(
            vs.iter()
                .any(|v| v.paths.iter().any(|p| p == "multiple_shadows")),
            vs.iter().map(|v| v.shadow_count).sum(),
            vs.iter().any(|v| v.penumbra),
            vs.iter().any(|v| v.colour_mixing),
        )
    };
    BothVerdicts {
        physical: one(&|b| &b.physical),
        note_v0_1: one(&|b| &b.note_v0_1),
    }
}
