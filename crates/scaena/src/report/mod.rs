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
