//! Outputs for people and programs: the results JSON (one module holds its
//! wire types) and the reproduction report.

pub mod doc;
pub mod reproduce;
pub mod results;

/// The lit/shadow contrast of a surface as text: the ratio through `fmt`
/// (which spells `None`, an unbounded ratio over a black shadow), or
/// "— (no shadow)" when no shadow falls on the surface at all (the ratio
/// is `None` then too, for another reason).
pub(crate) fn lit_over_shadow_text(
    sa: &crate::analysis::SurfaceAnalysis,
    fmt: impl Fn(Option<f64>) -> String,
) -> String {
    if sa.shadows.union_area_m2 > 0.0 {
        fmt(sa.contrast.lit_over_shadow)
    } else {
        "— (no shadow)".to_string()
    }
}

/// The rule behind each falsification path of a verdict, in words that
/// name it: "the note's rule 'shadow count ≥ 1' fired (1 region)". `note`
/// picks the note-v0.1 criteria set's rules, else the physical ones.
#[must_use]
pub fn rules_fired(
    c: &crate::analysis::Criteria,
    note: bool,
    v: &crate::analysis::verdict::Verdict,
) -> Vec<String> {
    v.paths
        .iter()
        .map(|p| match (p.as_str(), note) {
            ("multiple_shadows", true) => format!(
                "the note's rule 'shadow count ≥ {}' fired ({} region(s) of ≥ {} px)",
                c.note_shadow_count, v.shadow_count, c.note_min_region_pixels
            ),
            ("multiple_shadows", false) => format!(
                "the rule 'shadows from ≥ {} different sources' fired",
                c.multiple_shadow_sources
            ),
            ("penumbra", true) => format!(
                "the note's rule '≥ {} % of pixels with a gradient per pixel in [{}, {}]' fired",
                c.note_penumbra_fraction * 100.0,
                c.note_gradient_low,
                c.note_gradient_high
            ),
            ("penumbra", false) => format!(
                "the rule 'a penumbra at least {} m wide' fired",
                c.min_penumbra_width_m
            ),
            ("colour_mixing", true) => format!(
                "the note's rule 'more than {} pixels with all channels ≥ {}' fired",
                c.note_mixing_min_pixels, c.note_mixing_channel_min
            ),
            ("colour_mixing", false) => format!(
                "the rule 'light of two colours meets on ≥ {} m²' fired",
                c.min_region_area_m2
            ),
            (other, _) => format!("the rule '{}' fired", other.replace('_', " ")),
        })
        .collect()
}

/// A verdict in words: "refuted: the note's rule 'shadow count ≥ 1' fired
/// (1 region(s) of ≥ 30 px)", or "supported: no rule fired".
#[must_use]
pub fn verdict_words(
    c: &crate::analysis::Criteria,
    note: bool,
    v: &crate::analysis::verdict::Verdict,
) -> String {
    let fired = rules_fired(c, note, v);
    if fired.is_empty() {
        format!("{}: no rule fired", v.m1)
    } else {
        format!("{}: {}", v.m1, fired.join("; "))
    }
}
