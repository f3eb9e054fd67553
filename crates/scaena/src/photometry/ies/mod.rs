//! IES LM-63 photometric data: the types a parsed file becomes and the two
//! entry points, [`parse_ies`] (text → [`IesProfile`]) and
//! [`IesProfile::intensity_cd`] (the candela value in a direction).
//!
//! * [`parse`] — the LM-63 text format (1986, 1991, 1995, 2002 and 2019
//!   layouts), its validation and its errors ([`IesError`], with the line
//!   they refer to).
//! * [`candela`] — evaluation of a parsed table: bilinear interpolation over
//!   γ and C, unfolding of the horizontal symmetry, the flux integral and
//!   the beam/field angles.
//!
//! # Angles (type C)
//!
//! `γ` (gamma, the vertical angle) is measured from the luminaire's
//! photometric axis: `γ = 0` is straight along the axis (what the type-C
//! convention calls nadir for a downlight), `γ = 90°` is perpendicular to it.
//! `C` (the horizontal angle, azimuth) is measured around the axis from the
//! luminaire's C0 reference half-plane. The candela table stored in
//! [`IesProfile::candela`] already includes the candela multiplier and the
//! ballast factor: `I = value · multiplier · ballast_factor` (cd). The
//! "future use" factor is stored but not applied.

pub mod candela;
pub mod parse;

pub use parse::{IesError, MAX_ANGLES, MAX_CANDELA, parse_ies};

/// Tolerance for recognising the symmetry end angles, degrees.
const ANGLE_EPS_DEG: f64 = 1e-6;

/// How the horizontal (C) angles of a type-C file cover the full circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizontalSymmetry {
    /// A single horizontal angle (0°): the distribution is the same in every
    /// C-plane (rotationally symmetric about the axis).
    Rotational,
    /// C from 0° to 90°: symmetric in each quadrant (mirrored about the
    /// 0–180 and 90–270 planes).
    Quadrant,
    /// C from 0° to 180°: mirrored about the 0–180 plane (`C ↦ 360° − C`).
    Bilateral,
    /// C from 90° to 270°: mirrored about the 90–270 plane (`C ↦ 180° − C`).
    Bilateral90To270,
    /// C from 0° to more than 180° (normally 360°): no symmetry; between the
    /// last angle and 360° the data wrap round to the 0° plane.
    Full,
}

/// The numeric header of an IES file, plus the standard line.
#[derive(Debug, Clone, PartialEq)]
pub struct IesHeader {
    /// The first line if it names the standard (e.g. `"IESNA:LM-63-2002"`),
    /// `None` for LM-63-1986 files.
    pub standard: Option<String>,
    /// Number of lamps.
    pub lamp_count: u32,
    /// Rated lumens per lamp; `-1` means absolute photometry (e.g. LEDs).
    pub lumens_per_lamp: f64,
    /// Candela multiplier (already applied to [`IesProfile::candela`]).
    pub candela_multiplier: f64,
    /// Photometric type code (always `1`, type C, for parsed files).
    pub photometric_type: u8,
    /// Units type code: `1` feet, `2` metres.
    pub units_type: u8,
    /// Width of the luminous opening in metres (converted from feet when
    /// `units_type == 1`; negative values denote round shapes per LM-63).
    pub width_m: f64,
    /// Length of the luminous opening in metres (sign as in the file).
    pub length_m: f64,
    /// Height of the luminous opening in metres (sign as in the file).
    pub height_m: f64,
    /// Ballast factor (already applied to [`IesProfile::candela`]).
    pub ballast_factor: f64,
    /// The "future use" / ballast-lamp factor / file-generation-type field,
    /// stored but **not** applied.
    pub future_use: f64,
    /// Input power in watts.
    pub input_watts: f64,
}

/// A parsed type-C photometric distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct IesProfile {
    /// Vertical angles γ in degrees, strictly increasing within `[0, 180]`.
    pub vertical_deg: Vec<f64>,
    /// Horizontal angles C in degrees, strictly increasing within `[0, 360]`.
    pub horizontal_deg: Vec<f64>,
    /// Intensities in candela, indexed `[h][v]` (one row per horizontal
    /// angle), with the candela multiplier and ballast factor applied.
    pub candela: Vec<Vec<f64>>,
    /// Header keywords in file order, e.g. `("TEST", "ABC-123")`; keyword
    /// names upper-cased, values trimmed.
    pub keywords: Vec<(String, String)>,
    /// The numeric header and standard line.
    pub header: IesHeader,
}

/// Classifies horizontal angles (assumed increasing) into a symmetry layout.
fn classify(horizontal: &[f64]) -> Option<HorizontalSymmetry> {
    let (&first, &last) = (horizontal.first()?, horizontal.last()?);
    let near = |a: f64, b: f64| (a - b).abs() <= ANGLE_EPS_DEG;
    if horizontal.len() == 1 {
        near(first, 0.0).then_some(HorizontalSymmetry::Rotational)
    } else if near(first, 0.0) && near(last, 90.0) {
        Some(HorizontalSymmetry::Quadrant)
    } else if near(first, 0.0) && near(last, 180.0) {
        Some(HorizontalSymmetry::Bilateral)
    } else if near(first, 90.0) && near(last, 270.0) {
        Some(HorizontalSymmetry::Bilateral90To270)
    } else if near(first, 0.0) && last > 180.0 && last <= 360.0 + ANGLE_EPS_DEG {
        Some(HorizontalSymmetry::Full)
    } else {
        None
    }
}

impl IesProfile {
    /// The symmetry layout of [`horizontal_deg`](Self::horizontal_deg)
    /// (always `Some` for a profile returned by [`parse_ies`]).
    pub fn symmetry(&self) -> Option<HorizontalSymmetry> {
        classify(&self.horizontal_deg)
    }

    /// Value of the first keyword named `key` (ASCII case-insensitive,
    /// without brackets), e.g. `profile.keyword("MANUFAC")`.
    pub fn keyword(&self, key: &str) -> Option<&str> {
        self.keywords
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(key))
            .map(|(_, v)| v.as_str())
    }
}

#[cfg(test)]
mod tests;
