//! Black-body radiation and colour temperature.
//!
//! * [`planck_spectral_radiance`] — Planck's law.
//! * [`cie1931_cmf`] — the CIE 1931 2° standard observer colour-matching
//!   functions, from the CIE's table (CIE 015:2018, CIE S 014-1/E:2006 =
//!   ISO 11664-1), shipped with the crate as `cie1931_2deg_1nm.csv`
//!   (360–830 nm at 1 nm; its source is named in the file).
//! * [`cct_to_xyz`], [`cct_to_xy`] — tristimulus values / chromaticity of a
//!   Planckian radiator: Planck's law summed over the table at its 1 nm
//!   interval, as CIE 015 prescribes.
//! * [`xyz_to_linear_srgb`], [`linear_srgb_to_xyz`] — the standard sRGB
//!   (Rec. 709 primaries, D65) matrices.
//! * [`cct_to_linear_srgb`] — the colour of a black body as a linear sRGB
//!   triple of luminance 1.
//!
//! Accuracy: the Planckian chromaticities agree with an independent
//! computation (colour-science, `tests/data/planckian_xy_cie1931_2deg.csv`)
//! to better than 1e-6 from 1000 K to 40,000 K, and CIE illuminant A comes
//! out at the CIE's published x 0.44757, y 0.40745.

use super::{ColourError, MAX_CCT_K, MIN_CCT_K, Rgb};

/// Planck constant h, J·s (exact, SI 2019).
pub const PLANCK_H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum c, m/s (exact).
pub const SPEED_OF_LIGHT_C: f64 = 299_792_458.0;
/// Boltzmann constant k, J/K (exact, SI 2019).
pub const BOLTZMANN_K: f64 = 1.380_649e-23;

/// Second radiation constant c₂ = h·c/k, in m·K.
const C2: f64 = PLANCK_H * SPEED_OF_LIGHT_C / BOLTZMANN_K;

/// The CIE 1931 2° colour-matching functions, 360–830 nm at 1 nm, as text
/// (CIE 015:2018 / CIE S 014-1; the file names its source).
const CIE1931_2DEG_CSV: &str = include_str!("cie1931_2deg_1nm.csv");
/// First wavelength of the table, nm.
const TABLE_FIRST_NM: usize = 360;
/// Number of rows of the table (360 nm to 830 nm at 1 nm).
const TABLE_ROWS: usize = 471;

/// The shipped table as `[x̄, ȳ, z̄]` per nanometre from 360 nm, parsed once.
///
/// The file is part of the crate and its parse is tested
/// (`the_cie_table_is_complete_and_in_order`), so the `expect`s below
/// cannot fire on any input a user gives.
fn cie_table() -> &'static [[f64; 3]; TABLE_ROWS] {
    static TABLE: std::sync::OnceLock<[[f64; 3]; TABLE_ROWS]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        #[allow(clippy::expect_used)]
        parse_cie_table(CIE1931_2DEG_CSV).expect("the shipped CIE 1931 table parses (tested)")
    })
}

/// Parses the table's text: `#` comment lines, one header line, then
/// `wavelength_nm,x̄,ȳ,z̄` rows at 1 nm from 360 nm to 830 nm. `None` if
/// any row is missing, out of order or not a number.
fn parse_cie_table(text: &str) -> Option<[[f64; 3]; TABLE_ROWS]> {
    let mut table = [[0.0; 3]; TABLE_ROWS];
    let mut rows = text
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty() && !line.starts_with('#'))
        .skip(1);
    for (i, slot) in table.iter_mut().enumerate() {
        let mut fields = rows.next()?.split(',');
        let wavelength: usize = fields.next()?.trim().parse().ok()?;
        if wavelength != TABLE_FIRST_NM + i {
            return None;
        }
        for value in slot.iter_mut() {
            let parsed: f64 = fields.next()?.trim().parse().ok()?;
            if !parsed.is_finite() {
                return None;
            }
            *value = parsed;
        }
        if fields.next().is_some() {
            return None;
        }
    }
    rows.next().is_none().then_some(table)
}

/// Temperatures above this are evaluated at this value in [`cct_to_xyz`]
/// (indistinguishable from the Rayleigh–Jeans limit in the visible).
const XYZ_MAX_TEMPERATURE_K: f64 = 1e9;

/// Spectral radiance of a black body by Planck's law:
///
/// `B(λ, T) = (2 h c² / λ⁵) · 1 / (exp(h c / (λ k T)) − 1)`
///
/// * `wavelength_m` — wavelength λ in **metres** (e.g. `555e-9`).
/// * `temperature_k` — absolute temperature T in kelvin.
///
/// Returns the spectral radiance in W·sr⁻¹·m⁻³ (per metre of wavelength;
/// multiply by 1e-9 for W·sr⁻¹·m⁻²·nm⁻¹). Returns 0 if either argument is not
/// finite or not strictly positive. Very small `λT` underflows gracefully to 0.
pub fn planck_spectral_radiance(wavelength_m: f64, temperature_k: f64) -> f64 {
    let valid = |v: f64| v.is_finite() && v > 0.0;
    if !valid(wavelength_m) || !valid(temperature_k) {
        return 0.0;
    }
    let x = C2 / (wavelength_m * temperature_k);
    let denominator = x.exp_m1();
    let prefactor = 2.0 * PLANCK_H * SPEED_OF_LIGHT_C * SPEED_OF_LIGHT_C / wavelength_m.powi(5);
    let value = prefactor / denominator;
    if value.is_finite() { value } else { 0.0 }
}

/// Natural logarithm of the wavelength-dependent part of Planck's law,
/// `ln(λ⁻⁵ / (exp(c₂/(λT)) − 1))` with λ in metres, computed without overflow
/// for any `λ, T > 0`.
fn ln_planck_shape(wavelength_m: f64, temperature_k: f64) -> f64 {
    let x = C2 / (wavelength_m * temperature_k);
    // ln(e^x − 1) = x + ln(1 − e^−x), stable for large x; direct for small x.
    let ln_expm1 = if x > 1.0 {
        x + (-(-x).exp()).ln_1p()
    } else {
        x.exp_m1().ln()
    };
    -5.0 * wavelength_m.ln() - ln_expm1
}

/// CIE 1931 2° colour-matching functions `[x̄(λ), ȳ(λ), z̄(λ)]` at
/// `wavelength_nm` (nanometres), from the CIE's 1 nm table (linear
/// interpolation between its rows; the table's own values at whole
/// nanometres).
///
/// The values are dimensionless and scaled like the CIE tables
/// (ȳ(555 nm) = 1). Returns `[0, 0, 0]` outside 360–830 nm and for a
/// non-finite wavelength.
pub fn cie1931_cmf(wavelength_nm: f64) -> [f64; 3] {
    let last = (TABLE_FIRST_NM + TABLE_ROWS - 1) as f64;
    if !(TABLE_FIRST_NM as f64..=last).contains(&wavelength_nm) {
        return [0.0; 3];
    }
    let offset = wavelength_nm - TABLE_FIRST_NM as f64;
    // In range, so 0 ≤ offset ≤ 470: the cast is exact and in bounds.
    let i = (offset.floor() as usize).min(TABLE_ROWS - 2);
    let t = offset - i as f64;
    let table = cie_table();
    let (a, b) = (table[i], table[i + 1]);
    [0, 1, 2].map(|k| a[k] + t * (b[k] - a[k]))
}

/// CIE 1931 XYZ tristimulus values of a black body at `temperature_k`
/// (kelvin), normalised to `Y = 1`:
///
/// `X ∝ ∫ B(λ, T) x̄(λ) dλ`, `Y ∝ ∫ B(λ, T) ȳ(λ) dλ`, `Z ∝ ∫ B(λ, T) z̄(λ) dλ`
///
/// summed over the CIE 1931 2° table at its 1 nm interval from 360 nm to
/// 830 nm (the summation CIE 015 prescribes for 1 nm data). The spectrum is
/// evaluated in the log domain, so any positive temperature works without
/// overflow; temperatures above 1e9 K (including +∞) are evaluated at 1e9 K,
/// which is the Rayleigh–Jeans limit in the visible to better than 1e-4.
/// Returns `[0, 0, 0]` for NaN or non-positive temperatures.
///
/// The second radiation constant is the exact `c₂ = hc/k` (SI 2019). CIE
/// illuminant A, defined with `c₂ = 1.435e-2 m·K` at 2848 K, is the same
/// spectrum as `cct_to_xyz(2848 · c₂ / 1.435e-2)` ≈ 2855.5 K.
pub fn cct_to_xyz(temperature_k: f64) -> [f64; 3] {
    if temperature_k.is_nan() || temperature_k <= 0.0 {
        return [0.0; 3];
    }
    let t = temperature_k.min(XYZ_MAX_TEMPERATURE_K);

    // Log-spectrum, shifted so the maximum sample is 0 (avoids under/overflow).
    let wavelength_m = |i: usize| (TABLE_FIRST_NM + i) as f64 * 1e-9;
    let ln_b: Vec<f64> = (0..TABLE_ROWS)
        .map(|i| ln_planck_shape(wavelength_m(i), t))
        .collect();
    let ln_max = ln_b.iter().copied().fold(f64::NEG_INFINITY, f64::max);

    let mut xyz = [0.0; 3];
    for (ln_value, cmf) in ln_b.iter().zip(cie_table()) {
        let spectrum = (ln_value - ln_max).exp();
        for (acc, c) in xyz.iter_mut().zip(cmf) {
            *acc += spectrum * c;
        }
    }
    let y = xyz[1];
    if y.is_finite() && y > 0.0 {
        [xyz[0] / y, 1.0, xyz[2] / y]
    } else {
        [0.0; 3]
    }
}

/// CIE 1931 chromaticity `[x, y]` of a black body at `temperature_k`:
/// `x = X / (X + Y + Z)`, `y = Y / (X + Y + Z)` with XYZ from [`cct_to_xyz`].
/// Returns `[0, 0]` where [`cct_to_xyz`] returns zeros.
pub fn cct_to_xy(temperature_k: f64) -> [f64; 2] {
    xyz_to_xy(cct_to_xyz(temperature_k))
}

/// Chromaticity `[x, y]` of XYZ tristimulus values; `[0, 0]` if
/// `X + Y + Z` is not positive and finite.
pub fn xyz_to_xy(xyz: [f64; 3]) -> [f64; 2] {
    let sum = xyz[0] + xyz[1] + xyz[2];
    if sum.is_finite() && sum > 0.0 {
        [xyz[0] / sum, xyz[1] / sum]
    } else {
        [0.0, 0.0]
    }
}

/// CIE XYZ → linear sRGB with the standard matrix for Rec. 709 primaries and
/// D65 white (`Y = 1` white maps to `[1, 1, 1]`):
///
/// ```text
/// ⎡R⎤   ⎡ 3.2404542 −1.5371385 −0.4985314⎤ ⎡X⎤
/// ⎢G⎥ = ⎢−0.9692660  1.8760108  0.0415560⎥ ⎢Y⎥
/// ⎣B⎦   ⎣ 0.0556434 −0.2040259  1.0572252⎦ ⎣Z⎦
/// ```
///
/// No clipping: out-of-gamut colours give negative channels.
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> Rgb {
    let [x, y, z] = xyz;
    [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266_0 * x + 1.876_010_8 * y + 0.041_556_0 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ]
}

/// Linear sRGB → CIE XYZ, the inverse of [`xyz_to_linear_srgb`]:
///
/// ```text
/// ⎡X⎤   ⎡0.4124564 0.3575761 0.1804375⎤ ⎡R⎤
/// ⎢Y⎥ = ⎢0.2126729 0.7151522 0.0721750⎥ ⎢G⎥
/// ⎣Z⎦   ⎣0.0193339 0.1191920 0.9503041⎦ ⎣B⎦
/// ```
pub fn linear_srgb_to_xyz(rgb: Rgb) -> [f64; 3] {
    let [r, g, b] = rgb;
    [
        0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b,
        0.212_672_9 * r + 0.715_152_2 * g + 0.072_175_0 * b,
        0.019_333_9 * r + 0.119_192_0 * g + 0.950_304_1 * b,
    ]
}

/// A black body whose colour lies outside the sRGB gamut (below about
/// 1910 K the Planckian locus leaves the sRGB triangle: blue would be
/// negative): its own chromaticity and that of the colour
/// [`cct_to_linear_srgb`] renders instead (the channel clipped to 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GamutClip {
    /// The black body's chromaticity (CIE 1931 2°).
    pub black_body_xy: [f64; 2],
    /// The chromaticity of the linear sRGB colour rendered for it.
    pub rendered_xy: [f64; 2],
}

impl GamutClip {
    /// The distance between the two chromaticities in the xy plane.
    #[must_use]
    pub fn delta_xy(&self) -> f64 {
        (self.black_body_xy[0] - self.rendered_xy[0])
            .hypot(self.black_body_xy[1] - self.rendered_xy[1])
    }
}

/// Whether a black body at `temperature_k` is rendered off its own
/// chromaticity because it lies outside the sRGB gamut; `None` where it
/// lies inside (from about 1910 K up) or the temperature is out of range.
#[must_use]
pub fn srgb_gamut_clip(temperature_k: f64) -> Option<GamutClip> {
    if !(MIN_CCT_K..=MAX_CCT_K).contains(&temperature_k) {
        return None;
    }
    let xyz = cct_to_xyz(temperature_k);
    if xyz_to_linear_srgb(xyz).iter().all(|&c| c >= 0.0) {
        return None;
    }
    let rendered = cct_to_linear_srgb(temperature_k).ok()?;
    Some(GamutClip {
        black_body_xy: xyz_to_xy(xyz),
        rendered_xy: xyz_to_xy(linear_srgb_to_xyz(rendered)),
    })
}

/// Colour of a black body at `temperature_k` as linear sRGB, normalised to
/// [`luminance`](super::luminance) 1.
///
/// Steps: [`cct_to_xyz`] → [`xyz_to_linear_srgb`] → channels below 0 are
/// clipped to 0 → the triple is divided by its luminance
/// (`0.2126 R + 0.7152 G + 0.0722 B`) so that it is exactly 1.
///
/// Clipping only happens for colours outside the sRGB gamut, i.e. below
/// about 1910 K, where the Planckian locus leaves the sRGB triangle (blue
/// would be negative). The clipped result is the closest displayable colour
/// along that channel, slightly more saturated in hue than the true black
/// body but with the correct luminance after renormalisation.
///
/// # Errors
///
/// [`ColourError::TemperatureOutOfRange`] unless
/// `1000 K <= temperature_k <= 40000 K` (NaN and infinities are rejected).
pub fn cct_to_linear_srgb(temperature_k: f64) -> Result<Rgb, ColourError> {
    if !(MIN_CCT_K..=MAX_CCT_K).contains(&temperature_k) {
        return Err(ColourError::TemperatureOutOfRange {
            kelvin: temperature_k,
        });
    }
    let rgb = xyz_to_linear_srgb(cct_to_xyz(temperature_k)).map(|c| c.max(0.0));
    let lum = super::luminance(rgb);
    if lum.is_finite() && lum > 0.0 {
        Ok(rgb.map(|c| c / lum))
    } else {
        // Not reachable for temperatures in range (green is always
        // positive on the Planckian locus); fall back to neutral white.
        Ok([1.0, 1.0, 1.0])
    }
}

#[cfg(test)]
mod tests {
    use super::super::luminance;
    use super::*;

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    #[test]
    fn planck_obeys_wien_displacement() {
        // λ_max · T = 2.897771955e-3 m·K.
        for t in [1000.0, 3200.0, 5600.0, 10000.0] {
            let expected = 2.897_771_955e-3 / t;
            // Search a fine grid around the expected peak.
            let mut best = (0.0, 0.0);
            for i in 0..20001 {
                let l = expected * (0.5 + f64::from(i) / 20000.0);
                let b = planck_spectral_radiance(l, t);
                if b > best.1 {
                    best = (l, b);
                }
            }
            assert!((best.0 / expected - 1.0).abs() < 1e-3, "T = {t}");
        }
    }

    #[test]
    fn planck_known_value_and_limits() {
        // Hand-computed: B(500 nm, 5000 K) = 1.2107e13 W·sr⁻¹·m⁻³ (to 4 digits).
        let b = planck_spectral_radiance(500e-9, 5000.0);
        assert!((b / 1.2107e13 - 1.0).abs() < 1e-3, "got {b}");
        // Rayleigh–Jeans limit at long wavelengths: B ≈ 2 c k T / λ⁴.
        let l: f64 = 1.0;
        let t = 3000.0;
        let rj = 2.0 * SPEED_OF_LIGHT_C * BOLTZMANN_K * t / l.powi(4);
        assert!((planck_spectral_radiance(l, t) / rj - 1.0).abs() < 1e-4);
        // Invalid inputs and underflow.
        assert_eq!(planck_spectral_radiance(-1.0, 3000.0), 0.0);
        assert_eq!(planck_spectral_radiance(500e-9, 0.0), 0.0);
        assert_eq!(planck_spectral_radiance(f64::NAN, 3000.0), 0.0);
        assert_eq!(planck_spectral_radiance(500e-9, f64::INFINITY), 0.0);
        assert_eq!(planck_spectral_radiance(1e-12, 1.0), 0.0);
    }

    #[test]
    fn the_cie_table_is_complete_and_in_order() {
        let table = parse_cie_table(CIE1931_2DEG_CSV).expect("the shipped table parses");
        assert_eq!(table.len(), 471);
        // ȳ peaks at exactly 1 at 555 nm; every value is non-negative.
        assert_eq!(table[555 - 360][1], 1.0);
        assert!(table.iter().flatten().all(|v| *v >= 0.0));
        // A damaged copy is refused, not half-read.
        assert!(parse_cie_table("wavelength_nm,x,y,z\n360,1,2,3\n").is_none());
        let gap = CIE1931_2DEG_CSV.replace("\n500,", "\n501,");
        assert!(parse_cie_table(&gap).is_none());
    }

    #[test]
    fn cmf_is_the_cie_table() {
        // CIE 1931 2° table values (CIE 015:2018), exact at whole nanometres.
        let cases = [
            (360.0, [0.000_129_9, 0.000_003_917, 0.000_606_1]),
            (445.0, [0.348_06, 0.029_8, 1.782_6]),
            (555.0, [0.512_050_1, 1.0, 0.005_749_999]),
            (600.0, [1.062_2, 0.631, 0.000_8]),
            (650.0, [0.283_5, 0.107, 0.0]),
        ];
        for (l, expected) in cases {
            let got = cie1931_cmf(l);
            for (g, e) in got.iter().zip(expected) {
                assert!(
                    (g - e).abs() < 1e-12,
                    "λ = {l}: got {got:?}, want {expected:?}"
                );
            }
        }
        // Linear between rows, zero outside the table.
        let mid = cie1931_cmf(555.5);
        let (a, b) = (cie1931_cmf(555.0), cie1931_cmf(556.0));
        for k in 0..3 {
            assert!((mid[k] - 0.5 * (a[k] + b[k])).abs() < 1e-15);
        }
        assert_eq!(cie1931_cmf(359.9), [0.0; 3]);
        assert_eq!(cie1931_cmf(830.1), [0.0; 3]);
        assert_eq!(cie1931_cmf(f64::NAN), [0.0; 3]);
    }

    #[test]
    fn cmf_equal_energy_white_is_one_third() {
        // The CIE tables are normalised so that ∫x̄ = ∫ȳ = ∫z̄ (illuminant E
        // at x = y = 1/3) to the precision of the published digits.
        let mut xyz = [0.0; 3];
        for i in 360..=830 {
            let c = cie1931_cmf(f64::from(i));
            for k in 0..3 {
                xyz[k] += c[k];
            }
        }
        let xy = xyz_to_xy(xyz);
        assert!(dist(xy, [1.0 / 3.0, 1.0 / 3.0]) < 5e-5, "got {xy:?}");
    }

    #[test]
    fn illuminant_a_chromaticity() {
        // CIE standard illuminant A: Planck's law with c₂ = 1.435e-2 m·K at
        // 2848 K (CIE 015:2018), published x 0.44757, y 0.40745.
        let xy = cct_to_xy(2848.0 * C2 / 1.435e-2);
        assert!((xy[0] - 0.44757).abs() < 2e-5, "got {xy:?}");
        assert!((xy[1] - 0.40745).abs() < 2e-5, "got {xy:?}");
        // Its nominal 2856 K (the exact c₂) is within 1e-4 too.
        assert!(dist(cct_to_xy(2856.0), [0.44757, 0.40745]) < 1e-4);
        assert!((cct_to_xyz(2856.0)[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn planckian_xy_matches_an_independent_computation() {
        // colour-science 0.4.7: planck_law over its CIE 1931 table, summed
        // (tests/data/planckian_xy_cie1931_2deg.csv names how).
        let reference = include_str!("../../tests/data/planckian_xy_cie1931_2deg.csv");
        let mut rows = 0;
        let mut worst: f64 = 0.0;
        for line in reference.lines().filter(|l| !l.starts_with('#')).skip(1) {
            let v: Vec<f64> = line
                .split(',')
                .map(|f| f.parse().expect("a number"))
                .collect();
            let xy = cct_to_xy(v[0]);
            let d = (xy[0] - v[1]).abs().max((xy[1] - v[2]).abs());
            assert!(
                d < 1e-4,
                "T = {} K: got {xy:?}, want [{}, {}]",
                v[0],
                v[1],
                v[2]
            );
            worst = worst.max(d);
            rows += 1;
        }
        assert_eq!(rows, 121);
        // In fact the two agree to the reference's printed digits.
        assert!(worst < 1e-6, "worst |Δxy| {worst}");
        // Published Planckian locus points (to 4 digits).
        assert!(dist(cct_to_xy(2000.0), [0.5267, 0.4133]) < 1e-4);
        assert!(dist(cct_to_xy(6500.0), [0.3135, 0.3236]) < 1e-4);
    }

    #[test]
    fn planckian_6504_chromaticity_and_d65() {
        let xy = cct_to_xy(6504.0);
        assert!(dist(xy, [0.3135, 0.3236]) < 2e-4, "got {xy:?}");
        assert!(dist(xy, [0.3127, 0.3290]) < 0.01, "got {xy:?}");
    }

    #[test]
    fn xyz_extremes_do_not_overflow() {
        for t in [1.0, 10.0, 100.0, 1e6, 1e12, f64::INFINITY] {
            let xyz = cct_to_xyz(t);
            assert!(
                xyz.iter().all(|v| v.is_finite() && *v >= 0.0),
                "T = {t}: {xyz:?}"
            );
            assert!((xyz[1] - 1.0).abs() < 1e-12, "T = {t}");
        }
        assert_eq!(cct_to_xyz(f64::NAN), [0.0; 3]);
        assert_eq!(cct_to_xyz(-5.0), [0.0; 3]);
        assert_eq!(cct_to_xy(0.0), [0.0, 0.0]);
    }

    #[test]
    fn srgb_matrices_are_inverse_and_map_d65_to_white() {
        let d65 = [0.3127, 0.3290];
        let xyz = [d65[0] / d65[1], 1.0, (1.0 - d65[0] - d65[1]) / d65[1]];
        let rgb = xyz_to_linear_srgb(xyz);
        for c in rgb {
            assert!((c - 1.0).abs() < 1e-3, "{rgb:?}");
        }
        let direct = [0.3, 0.7, 0.1];
        let round_trip = xyz_to_linear_srgb(linear_srgb_to_xyz(direct));
        for (a, b) in round_trip.iter().zip(direct) {
            assert!((a - b).abs() < 1e-6);
        }
        // The Y row agrees with the luminance weights.
        assert!((linear_srgb_to_xyz([0.2, 0.5, 0.9])[1] - luminance([0.2, 0.5, 0.9])).abs() < 1e-4);
    }

    #[test]
    fn tungsten_is_red_over_green_over_blue() {
        let c = cct_to_linear_srgb(3200.0).expect("in range");
        assert!(c[0] > c[1] && c[1] > c[2], "{c:?}");
        assert!(c[2] > 0.0);
    }

    #[test]
    fn blueness_increases_with_temperature() {
        let mut previous = 0.0;
        let mut t = 1000.0;
        while t <= 40000.0 {
            let c = cct_to_linear_srgb(t).expect("in range");
            // Blue relative to red grows monotonically (clipped blue = 0 at the
            // low end, hence >= there).
            let ratio = c[2] / c[0];
            assert!(ratio >= previous, "T = {t}: {ratio} < {previous}");
            if t > 2000.0 {
                assert!(ratio > previous, "T = {t}");
            }
            previous = ratio;
            t += 100.0;
        }
    }

    #[test]
    fn srgb_of_cct_has_unit_luminance_and_no_negative_channel() {
        let mut t = 1000.0;
        while t <= 40000.0 {
            let c = cct_to_linear_srgb(t).expect("in range");
            assert!((luminance(c) - 1.0).abs() < 1e-12, "T = {t}");
            assert!(
                c.iter().all(|v| v.is_finite() && *v >= 0.0),
                "T = {t}: {c:?}"
            );
            t += 250.0;
        }
        // 1000 K is outside the sRGB gamut: blue is clipped to 0.
        let c = cct_to_linear_srgb(1000.0).expect("in range");
        assert_eq!(c[2], 0.0);
        // 6504 K is near neutral.
        let c = cct_to_linear_srgb(6504.0).expect("in range");
        for v in c {
            assert!((v - 1.0).abs() < 0.1, "{c:?}");
        }
    }

    #[test]
    fn srgb_of_cct_rejects_out_of_range() {
        for t in [
            999.9,
            40000.1,
            0.0,
            -3200.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert!(cct_to_linear_srgb(t).is_err(), "T = {t}");
        }
        assert!(cct_to_linear_srgb(1000.0).is_ok());
        assert!(cct_to_linear_srgb(40000.0).is_ok());
        let msg = cct_to_linear_srgb(500.0).err().map(|e| e.to_string());
        assert_eq!(
            msg.as_deref(),
            Some("colour temperature must be between 1000 K and 40000 K, got 500 K")
        );
    }
}
