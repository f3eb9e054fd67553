//! Black-body radiation and colour temperature.
//!
//! * [`planck_spectral_radiance`] — Planck's law.
//! * [`cie1931_cmf`] — CIE 1931 2° standard observer colour-matching
//!   functions, using the analytic multi-lobe piecewise-Gaussian fit of
//!   Wyman, Sloan & Shirley, "Simple Analytic Approximations to the CIE XYZ
//!   Color Matching Functions", JCGT 2(2), 2013.
//! * [`cct_to_xyz`], [`cct_to_xy`] — tristimulus values / chromaticity of a
//!   Planckian radiator, by numerical integration of Planck × CMF.
//! * [`xyz_to_linear_srgb`], [`linear_srgb_to_xyz`] — the standard sRGB
//!   (Rec. 709 primaries, D65) matrices.
//! * [`cct_to_linear_srgb`] — the colour of a black body as a linear sRGB
//!   triple of luminance 1.
//!
//! Accuracy: with the analytic CMF fit the Planckian chromaticities agree with
//! the CIE tabulated values to about 1e-3 in x and y (e.g. illuminant A,
//! 2856 K), which is well below what stage lighting needs.

use super::{ColourError, MAX_CCT_K, MIN_CCT_K, Rgb};

/// Planck constant h, J·s (exact, SI 2019).
pub const PLANCK_H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum c, m/s (exact).
pub const SPEED_OF_LIGHT_C: f64 = 299_792_458.0;
/// Boltzmann constant k, J/K (exact, SI 2019).
pub const BOLTZMANN_K: f64 = 1.380_649e-23;

/// Second radiation constant c₂ = h·c/k, in m·K.
const C2: f64 = PLANCK_H * SPEED_OF_LIGHT_C / BOLTZMANN_K;

/// First wavelength of the colorimetric integration, nm.
const LAMBDA_MIN_NM: f64 = 360.0;
/// Number of 1 nm intervals from 360 nm to 830 nm (even, for Simpson's rule).
const INTERVALS: usize = 470;
/// Integration step, nm.
const STEP_NM: f64 = 1.0;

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

/// One lobe of the Wyman–Sloan–Shirley fit: a piecewise Gaussian
/// `g(λ; μ, σ₁, σ₂) = exp(−½ ((λ − μ)/σ)²)` with `σ = σ₁` for `λ < μ` and
/// `σ = σ₂` otherwise.
fn lobe(lambda_nm: f64, mu: f64, sigma_below: f64, sigma_above: f64) -> f64 {
    let sigma = if lambda_nm < mu {
        sigma_below
    } else {
        sigma_above
    };
    let t = (lambda_nm - mu) / sigma;
    (-0.5 * t * t).exp()
}

/// CIE 1931 2° colour-matching functions `[x̄(λ), ȳ(λ), z̄(λ)]` at
/// `wavelength_nm` (nanometres), from the multi-lobe analytic fit of Wyman,
/// Sloan & Shirley (JCGT 2013), with `g` as piecewise Gaussian lobes
/// `g(λ; μ, σ₁, σ₂)` (σ₁ left of the peak μ, σ₂ right of it; all in nm):
///
/// ```text
/// x̄(λ) = 1.056 g(λ; 599.8, 37.9, 31.0) + 0.362 g(λ; 442.0, 16.0, 26.7)
///        − 0.065 g(λ; 501.1, 20.4, 26.2)
/// ȳ(λ) = 0.821 g(λ; 568.8, 46.9, 40.5) + 0.286 g(λ; 530.9, 16.3, 31.1)
/// z̄(λ) = 1.217 g(λ; 437.0, 11.8, 36.0) + 0.681 g(λ; 459.0, 26.0, 13.8)
/// ```
///
/// The values are dimensionless and scaled like the CIE tables
/// (ȳ(555 nm) ≈ 1). Returns `[0, 0, 0]` for a non-finite wavelength.
pub fn cie1931_cmf(wavelength_nm: f64) -> [f64; 3] {
    if !wavelength_nm.is_finite() {
        return [0.0; 3];
    }
    let l = wavelength_nm;
    let x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
        - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    [x, y, z]
}

/// CIE 1931 XYZ tristimulus values of a black body at `temperature_k`
/// (kelvin), normalised to `Y = 1`:
///
/// `X ∝ ∫ B(λ, T) x̄(λ) dλ`, `Y ∝ ∫ B(λ, T) ȳ(λ) dλ`, `Z ∝ ∫ B(λ, T) z̄(λ) dλ`
///
/// integrated over 360–830 nm with Simpson's rule on a 1 nm grid, using
/// [`cie1931_cmf`]. The spectrum is evaluated in the log domain, so any
/// positive temperature works without overflow; temperatures above 1e9 K
/// (including +∞) are evaluated at 1e9 K, which is the Rayleigh–Jeans limit in
/// the visible to better than 1e-4. Returns `[0, 0, 0]` for NaN or
/// non-positive temperatures.
pub fn cct_to_xyz(temperature_k: f64) -> [f64; 3] {
    if temperature_k.is_nan() || temperature_k <= 0.0 {
        return [0.0; 3];
    }
    let t = temperature_k.min(XYZ_MAX_TEMPERATURE_K);

    // Log-spectrum, shifted so the maximum sample is 0 (avoids under/overflow).
    let wavelength_nm = |i: usize| LAMBDA_MIN_NM + STEP_NM * i as f64;
    let ln_b: Vec<f64> = (0..=INTERVALS)
        .map(|i| ln_planck_shape(wavelength_nm(i) * 1e-9, t))
        .collect();
    let ln_max = ln_b.iter().copied().fold(f64::NEG_INFINITY, f64::max);

    let mut xyz = [0.0; 3];
    for (i, ln_value) in ln_b.iter().enumerate() {
        let weight = if i == 0 || i == INTERVALS {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let spectrum = (ln_value - ln_max).exp();
        let cmf = cie1931_cmf(wavelength_nm(i));
        for (acc, c) in xyz.iter_mut().zip(cmf) {
            *acc += weight * spectrum * c;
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
    fn cmf_matches_cie_table_at_a_few_wavelengths() {
        // CIE 1931 2° table values; the analytic fit is good to ~0.02 here.
        let cases = [
            (445.0, [0.3481, 0.0298, 1.7826]),
            (555.0, [0.5121, 1.0000, 0.0057]),
            (600.0, [1.0622, 0.6310, 0.0008]),
            (650.0, [0.2835, 0.1070, 0.0000]),
        ];
        for (l, expected) in cases {
            let got = cie1931_cmf(l);
            for (g, e) in got.iter().zip(expected) {
                assert!(
                    (g - e).abs() < 0.03,
                    "λ = {l}: got {got:?}, want {expected:?}"
                );
            }
        }
        assert_eq!(cie1931_cmf(f64::NAN), [0.0; 3]);
    }

    #[test]
    fn cmf_equal_energy_white_is_near_one_third() {
        let mut xyz = [0.0; 3];
        for i in 360..=830 {
            let c = cie1931_cmf(f64::from(i));
            for k in 0..3 {
                xyz[k] += c[k];
            }
        }
        let xy = xyz_to_xy(xyz);
        assert!(dist(xy, [1.0 / 3.0, 1.0 / 3.0]) < 0.003, "got {xy:?}");
    }

    #[test]
    fn illuminant_a_chromaticity() {
        let xy = cct_to_xy(2856.0);
        assert!(dist(xy, [0.44757, 0.40745]) < 0.002, "got {xy:?}");
        assert!((cct_to_xyz(2856.0)[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn planckian_6504_chromaticity_and_d65() {
        let xy = cct_to_xy(6504.0);
        assert!(dist(xy, [0.3135, 0.3236]) < 0.002, "got {xy:?}");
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
