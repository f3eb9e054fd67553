//! The colours and legend entries of the sources.

use super::text::fmt_num;
use crate::scene::Scene;

/// Okabe–Ito palette (colour-blind safe), used for per-source outlines.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];

/// Display colour of a source's light, "#rrggbb" (normalised to its
/// brightest channel).
#[must_use]
pub fn source_swatch(c: [f64; 3]) -> String {
    let m = c[0].max(c[1]).max(c[2]);
    let n = if m > 0.0 { c.map(|x| x / m) } else { [1.0; 3] };
    let e = n.map(|x| (crate::colour::srgb_encode(x) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", e[0], e[1], e[2])
}

/// A short description of a source for legends.
pub(super) fn source_legend(scene: &Scene, src: &crate::scene::Source) -> String {
    use crate::scene::{Distribution, Emitter};
    let kind = match (&src.emitter, &src.distribution) {
        (_, Distribution::Spot { beam, .. }) => format!(
            "spot {}°/{}°",
            fmt_num(beam.beam_angle_deg()),
            fmt_num(beam.field_angle_deg())
        ),
        (_, Distribution::Ies { .. }) => "IES profile".to_string(),
        (Emitter::Point, _) => "point".to_string(),
        (
            Emitter::SoftDisc {
                diameter_m,
                subsources,
            },
            _,
        ) => format!("soft ⌀ {} m, N = {subsources}", fmt_num(*diameter_m)),
        (
            Emitter::Panel {
                width_m, height_m, ..
            },
            _,
        ) => format!("panel {} × {} m", fmt_num(*width_m), fmt_num(*height_m)),
    };
    format!(
        "{} ({kind}, I = {} {})",
        src.label,
        fmt_num(src.intensity),
        scene.settings.units.intensity_label()
    )
}
