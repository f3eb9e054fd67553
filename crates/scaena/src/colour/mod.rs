//! Colour for stage lighting: linear sRGB, the sRGB transfer curve, black-body
//! (Planckian) colour temperature, theatrical gels and named colours.
//!
//! # Conventions
//!
//! * All light colours in SCAENA are **linear sRGB** triples ([`Rgb`]): Rec. 709
//!   primaries, D65 white point, no transfer curve applied. They are
//!   proportional to radiometric quantities, so they can be added and scaled
//!   freely. Only at display/encode time is [`srgb_encode`] applied.
//! * A "colour" of a source (e.g. [`planck::cct_to_linear_srgb`]) is a
//!   chromaticity carrier normalised to relative luminance 1
//!   ([`luminance`]`(c) == 1`); the source's photometric quantity (lumens,
//!   candela) carries the magnitude.
//! * A gel ([`gel::Gel`]) is a per-channel transmission factor in `[0, 1]`
//!   that multiplies the source colour.
//!
//! Submodules:
//! * [`planck`] — Planck's law, the CIE 1931 colour-matching functions
//!   (Wyman–Sloan–Shirley analytic fit), CCT → XYZ / xy / linear sRGB.
//! * [`gel`] — a small library of common stage gels.
//! * [`named`] — colour names ("warm-white", "amber", …) and `#rrggbb` hex.

pub mod gel;
pub mod named;
pub mod planck;

pub use gel::{Gel, all_gels, gel_by_name, gel_names, gels};
pub use named::{parse_colour, parse_colour_name, parse_hex};
pub use planck::{
    cct_to_linear_srgb, cct_to_xy, cct_to_xyz, cie1931_cmf, linear_srgb_to_xyz,
    planck_spectral_radiance, xyz_to_linear_srgb,
};

/// A linear sRGB triple `[R, G, B]` (Rec. 709 primaries, D65 white point,
/// linear — i.e. *not* gamma encoded). Dimensionless; for a light source it is
/// a relative spectral weighting, for a gel a per-channel transmission.
pub type Rgb = [f64; 3];

/// Lowest colour temperature accepted by [`planck::cct_to_linear_srgb`], in kelvin.
pub const MIN_CCT_K: f64 = 1000.0;
/// Highest colour temperature accepted by [`planck::cct_to_linear_srgb`], in kelvin.
pub const MAX_CCT_K: f64 = 40000.0;

/// Errors from the colour module.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ColourError {
    /// A correlated colour temperature outside
    /// [`MIN_CCT_K`]`..=`[`MAX_CCT_K`] (or NaN / infinite) was requested.
    #[error("colour temperature must be between 1000 K and 40000 K, got {kelvin} K")]
    TemperatureOutOfRange {
        /// The rejected temperature in kelvin, as given.
        kelvin: f64,
    },
}

/// Relative luminance of a linear sRGB colour (Rec. 709 / sRGB luma weights):
///
/// `Y = 0.2126 R + 0.7152 G + 0.0722 B`
///
/// For `[1, 1, 1]` (D65 white) this is 1.
pub fn luminance(c: Rgb) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// Clamps to `[0, 1]`, mapping NaN to 0.
fn clamp01(x: f64) -> f64 {
    if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) }
}

/// sRGB transfer function (IEC 61966-2-1), linear → encoded.
///
/// The input is clamped to `[0, 1]` first (NaN counts as 0). Then
///
/// * `V = 12.92 L` for `L <= 0.0031308`
/// * `V = 1.055 L^(1/2.4) − 0.055` otherwise.
pub fn srgb_encode(linear: f64) -> f64 {
    let l = clamp01(linear);
    if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse sRGB transfer function (IEC 61966-2-1), encoded → linear.
///
/// The input is clamped to `[0, 1]` first (NaN counts as 0). Then
///
/// * `L = V / 12.92` for `V <= 0.04045`
/// * `L = ((V + 0.055) / 1.055)^2.4` otherwise.
pub fn srgb_decode(encoded: f64) -> f64 {
    let v = clamp01(encoded);
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn luminance_of_white_is_one() {
        assert!((luminance([1.0, 1.0, 1.0]) - 1.0).abs() < 1e-12);
        assert_eq!(luminance([0.0, 0.0, 0.0]), 0.0);
    }

    #[test]
    fn srgb_curve_known_values() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-12);
        assert!((srgb_decode(1.0) - 1.0).abs() < 1e-12);
        // Mid grey: encoded 0.5 ≈ linear 0.2140.
        assert!((srgb_decode(0.5) - 0.214_041).abs() < 1e-5);
        // Linear segment.
        assert!((srgb_encode(0.002) - 0.02584).abs() < 1e-12);
    }

    #[test]
    fn srgb_curve_round_trips_and_clamps() {
        for i in 0..=1000 {
            let x = f64::from(i) / 1000.0;
            assert!((srgb_decode(srgb_encode(x)) - x).abs() < 1e-12, "x = {x}");
            assert!((srgb_encode(srgb_decode(x)) - x).abs() < 1e-12, "x = {x}");
        }
        assert_eq!(srgb_encode(-1.0), 0.0);
        assert!((srgb_encode(5.0) - 1.0).abs() < 1e-12);
        assert_eq!(srgb_decode(f64::NAN), 0.0);
        assert!((srgb_decode(f64::INFINITY) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn srgb_curve_is_continuous_at_the_knee() {
        let below = srgb_encode(0.003_130_8);
        let above = srgb_encode(0.003_130_8 + 1e-12);
        assert!((below - above).abs() < 1e-6);
        let below = srgb_decode(0.040_45);
        let above = srgb_decode(0.040_45 + 1e-12);
        assert!((below - above).abs() < 1e-6);
    }

    #[test]
    fn error_message_says_what_is_allowed() {
        let e = ColourError::TemperatureOutOfRange { kelvin: 500.0 };
        assert_eq!(
            e.to_string(),
            "colour temperature must be between 1000 K and 40000 K, got 500 K"
        );
    }
}
