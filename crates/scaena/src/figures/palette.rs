//! The colours and legend entries of the sources.

use super::text::fmt_num;
use crate::scene::Scene;

/// Okabe–Ito palette (colour-blind safe), for figures that need colours
/// that are not the sources'.
pub const OKABE_ITO: [&str; 8] = [
    "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000",
];

/// Relative luminance (Rec. 709) at most of a source's ink: with white
/// paper (luminance 1) that is a contrast of at least 1.05 / 0.23 ≈ 4.6:1,
/// enough for lines and text.
pub const INK_LUMINANCE: f64 = 0.18;

/// Dash patterns of the sources' lines, in the order of the enabled
/// sources: two sources whose light has the same colour (scenario B's
/// three warm-white lamps) still differ by their dashes as well as by the
/// shade of their ink.
pub const DASHES: [&str; 4] = ["", "9 4", "2 3", "9 3 2 3"];

/// How each source is drawn on a figure: its own colour everywhere (lines,
/// outlines, rays, rings, legend).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceStyle {
    /// The light's colour, "#rrggbb", normalised to its brightest channel
    /// (the fill of the source's marker and of its legend swatch).
    pub light: String,
    /// The light's colour darkened to read on white ([`INK_LUMINANCE`]),
    /// "#rrggbb"; a source whose light has the colour of an earlier one is
    /// darkened further (0.55× the luminance per earlier one).
    pub ink: String,
    /// SVG `stroke-dasharray` ("" for a solid line).
    pub dash: &'static str,
}

/// The style of every source of the scene, indexed as `scene.sources`.
#[must_use]
pub fn source_styles(scene: &Scene) -> Vec<SourceStyle> {
    let mut seen: Vec<[f64; 2]> = Vec::new();
    let mut rank = 0usize;
    scene
        .sources
        .iter()
        .map(|src| {
            let c = src.colour;
            let m = c[0].max(c[1]).max(c[2]);
            let n = if m > 0.0 { c.map(|x| x / m) } else { [1.0; 3] };
            let sum = (n[0] + n[1] + n[2]).max(1e-12);
            let chroma = [n[0] / sum, n[1] / sum];
            let same = seen
                .iter()
                .filter(|q| (q[0] - chroma[0]).hypot(q[1] - chroma[1]) < 0.02)
                .count();
            seen.push(chroma);
            let lum = 0.2126 * n[0] + 0.7152 * n[1] + 0.0722 * n[2];
            let target = INK_LUMINANCE * 0.55f64.powi(same as i32);
            let k = if lum > target { target / lum } else { 1.0 };
            let dash = DASHES[rank % DASHES.len()];
            if src.enabled {
                rank += 1;
            }
            SourceStyle {
                light: hex(n),
                ink: hex(n.map(|x| x * k)),
                dash,
            }
        })
        .collect()
}

/// Linear RGB in [0, 1] to "#rrggbb" (sRGB encoded).
fn hex(c: [f64; 3]) -> String {
    let e = c.map(|x| (crate::colour::srgb_encode(x.clamp(0.0, 1.0)) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", e[0], e[1], e[2])
}

/// A `stroke-dasharray` attribute for `dash` ("" for a solid line).
#[must_use]
pub(super) fn dash_attr(dash: &str) -> String {
    if dash.is_empty() {
        String::new()
    } else {
        format!(r#" stroke-dasharray="{dash}""#)
    }
}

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
        ) => {
            if src.sampling == crate::scene::Sampling::Converged {
                format!("soft ⌀ {} m, converged", fmt_num(*diameter_m))
            } else {
                format!("soft ⌀ {} m, N = {subsources}", fmt_num(*diameter_m))
            }
        }
        (
            Emitter::Panel {
                width_m,
                height_m,
                subsources,
                ..
            },
            _,
        ) => {
            let size = format!("panel {} × {} m", fmt_num(*width_m), fmt_num(*height_m));
            if src.sampling == crate::scene::Sampling::Converged {
                format!("{size}, converged")
            } else {
                format!("{size}, N = {subsources}")
            }
        }
    };
    format!(
        "{} ({kind}, I = {} {})",
        src.label,
        fmt_num(src.intensity),
        scene.settings.units.intensity_label()
    )
}

/// The two colour maps of the false-colour views, shared with the Lab
/// (`crates/scaena-server/web/palettes.js` holds the same samples; a test
/// keeps the two equal): 33 samples (t = 0, 1/32, …, 1) of matplotlib's
/// viridis and cividis, perceptually uniform, readable with colour-vision
/// deficiencies and in greyscale, interpolated linearly between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourMap {
    /// Illuminance (the false-colour views).
    Viridis,
    /// Visibility (the penumbra map).
    Cividis,
}

/// viridis, 33 samples, "rrggbb".
pub const VIRIDIS: [&str; 33] = [
    "440154", "470d60", "48186a", "482374", "472d7b", "453781", "424086", "3e4989", "3b528b",
    "375b8d", "33638d", "2f6b8e", "2c728e", "297a8e", "26828e", "23898e", "21918c", "1f988b",
    "1fa088", "22a785", "28ae80", "32b67a", "3fbc73", "4ec36b", "5ec962", "70cf57", "84d44b",
    "98d83e", "addc30", "c2df23", "d8e219", "ece51b", "fde725",
];

/// cividis, 33 samples, "rrggbb".
pub const CIVIDIS: [&str; 33] = [
    "00224e", "00285b", "002e6a", "053371", "1a386f", "273e6e", "32436d", "3b496c", "434e6c",
    "4b546c", "535a6d", "5a5f6e", "61656f", "686a71", "6f7073", "767676", "7d7c78", "848279",
    "8c8878", "938e78", "9b9476", "a39a74", "aba072", "b4a76f", "bcae6c", "c4b468", "cdbb63",
    "d5c25e", "dec958", "e7d150", "f0d846", "f9e03a", "fee838",
];

impl ColourMap {
    /// Its 33 samples, "rrggbb".
    #[must_use]
    pub fn samples(self) -> &'static [&'static str; 33] {
        match self {
            ColourMap::Viridis => &VIRIDIS,
            ColourMap::Cividis => &CIVIDIS,
        }
    }

    /// Its name, as the Lab and the figures' legends say it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ColourMap::Viridis => "viridis",
            ColourMap::Cividis => "cividis",
        }
    }

    /// The 256-entry look-up table the Lab uses (`table` in palettes.js):
    /// entry i at t = i / 255, linear between the samples, rounded.
    #[must_use]
    pub fn lut(self) -> [[u8; 3]; 256] {
        let rgb: Vec<[f64; 3]> = self
            .samples()
            .iter()
            .map(|h| {
                let c = u32::from_str_radix(h, 16).unwrap_or(0);
                [(c >> 16) & 255, (c >> 8) & 255, c & 255].map(f64::from)
            })
            .collect();
        let mut lut = [[0u8; 3]; 256];
        for (i, e) in lut.iter_mut().enumerate() {
            let t = i as f64 / 255.0 * (rgb.len() - 1) as f64;
            let k = (t.floor() as usize).min(rgb.len() - 2);
            let f = t - k as f64;
            for ((out, a), b) in e.iter_mut().zip(rgb[k]).zip(rgb[k + 1]) {
                // As JavaScript's Math.round: half up.
                *out = (a * (1.0 - f) + b * f + 0.5).floor() as u8;
            }
        }
        lut
    }
}
