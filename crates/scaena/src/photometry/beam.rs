//! Analytic spotlight beam profile defined by GDTF-style beam and field
//! angles.
//!
//! GDTF (and the usual photometric convention) defines
//!
//! * the **beam angle** `β`: the full angle at which the intensity has
//!   fallen to 50 % of the on-axis peak, and
//! * the **field angle** `φ`: the full angle at which it has fallen to 10 %.
//!
//! [`BeamProfile`] turns a (β, φ) pair into a smooth, monotone relative
//! intensity `f(θ)` of the off-axis angle θ with `f(0) = 1`,
//! `f(β/2) = 0.5` and `f(φ/2) = 0.1` exactly, and knows its solid-angle
//! integral so that a luminous flux can be converted to a peak intensity that
//! conserves the flux whatever the angles are.
//!
//! # Shape
//!
//! `f(θ) = g(θ) · s(θ)` with a generalised Gaussian
//!
//! `g(θ) = exp(−(θ/a)^p)`,  `p = ln(ln 10 / ln 2) / ln(φ/β)`,
//! `a = (β/2) / (ln 2)^(1/p)`
//!
//! (so `(θ/a)^p` is `ln 2` at `β/2` and `ln 10` at `φ/2`), and a C¹
//! smoothstep cutoff
//!
//! `s(θ) = 1` for `θ <= θ₀`, `s(θ) = 1 − 3u² + 2u³` with
//! `u = (θ − θ₀)/(θ₁ − θ₀)` for `θ₀ < θ < θ₁`, `s(θ) = 0` for `θ >= θ₁`,
//!
//! where `θ₀ = φ/2` and `θ₁ = min(1.5 · φ/2, π)`. The cutoff begins at the
//! field edge, so it does not change the values at `β/2` and `φ/2`; it has
//! zero slope at both ends, so `f` is continuously differentiable; it makes
//! the beam end at a finite angle (no light behind the fixture). Both
//! factors are non-increasing, so `f` is monotone. (Because `φ < 180°`,
//! `θ₁ < 135°` always.)
//!
//! Internally `(θ/a)^p` is evaluated as `exp(p · (ln θ − ln a))`, which is
//! stable for very large and very small exponents.

use std::f64::consts::{LN_2, LN_10, PI};

/// Errors from [`BeamProfile::new`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BeamError {
    /// An angle was NaN or infinite.
    #[error(
        "beam and field angles must be finite numbers of degrees, got beam {}°, field {}°",
        crate::scene::num(*.beam_deg),
        crate::scene::num(*.field_deg)
    )]
    NotFinite {
        /// Beam angle as given, degrees.
        beam_deg: f64,
        /// Field angle as given, degrees.
        field_deg: f64,
    },
    /// The beam angle was zero or negative.
    #[error("beam angle must be greater than 0°, got {}°", crate::scene::num(*.beam_deg))]
    BeamNotPositive {
        /// Beam angle as given, degrees.
        beam_deg: f64,
    },
    /// The field angle was not strictly wider than the beam angle.
    #[error(
        "field angle (10 % of peak) must be greater than the beam angle (50 % of peak), got beam {}°, field {}°",
        crate::scene::num(*.beam_deg),
        crate::scene::num(*.field_deg)
    )]
    FieldNotWiderThanBeam {
        /// Beam angle as given, degrees.
        beam_deg: f64,
        /// Field angle as given, degrees.
        field_deg: f64,
    },
    /// The field angle was 180° or more.
    #[error("field angle must be less than 180°, got {}°", crate::scene::num(*.field_deg))]
    FieldTooWide {
        /// Field angle as given, degrees.
        field_deg: f64,
    },
    /// The angles are so small that the beam's solid angle underflows
    /// floating point (below roughly 1e-150°).
    #[error(
        "beam is too narrow to represent: beam {}°, field {}°",
        crate::scene::num(*.beam_deg),
        crate::scene::num(*.field_deg)
    )]
    TooNarrow {
        /// Beam angle as given, degrees.
        beam_deg: f64,
        /// Field angle as given, degrees.
        field_deg: f64,
    },
}

/// A rotationally symmetric relative beam profile (see the module docs for
/// the formula). Construct with [`BeamProfile::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamProfile {
    beam_angle_deg: f64,
    field_angle_deg: f64,
    /// Generalised-Gaussian exponent p.
    exponent: f64,
    /// ln a, with a in radians.
    ln_scale: f64,
    /// θ₀ = φ/2, radians.
    cutoff_start_rad: f64,
    /// θ₁ = min(1.5 φ/2, π), radians.
    cutoff_end_rad: f64,
    /// ∫ f dΩ, steradians.
    integral_sr: f64,
}

/// Target relative accuracy of the solid-angle integral.
const INTEGRAL_REL_TOL: f64 = 1e-10;
/// Maximum number of integrand evaluations per adaptive integration.
const EVAL_BUDGET: usize = 200_000;

impl BeamProfile {
    /// Builds a profile from the beam angle (full angle at 50 % of peak) and
    /// field angle (full angle at 10 % of peak), both in degrees.
    ///
    /// # Errors
    ///
    /// Unless both are finite and `0 < beam_angle_deg < field_angle_deg <
    /// 180`; also [`BeamError::TooNarrow`] if the angles are so tiny (below
    /// ~1e-150°) that the solid angle underflows.
    pub fn new(beam_angle_deg: f64, field_angle_deg: f64) -> Result<BeamProfile, BeamError> {
        if !beam_angle_deg.is_finite() || !field_angle_deg.is_finite() {
            return Err(BeamError::NotFinite {
                beam_deg: beam_angle_deg,
                field_deg: field_angle_deg,
            });
        }
        if beam_angle_deg <= 0.0 {
            return Err(BeamError::BeamNotPositive {
                beam_deg: beam_angle_deg,
            });
        }
        if field_angle_deg >= 180.0 {
            return Err(BeamError::FieldTooWide {
                field_deg: field_angle_deg,
            });
        }
        if field_angle_deg <= beam_angle_deg {
            return Err(BeamError::FieldNotWiderThanBeam {
                beam_deg: beam_angle_deg,
                field_deg: field_angle_deg,
            });
        }
        let too_narrow = BeamError::TooNarrow {
            beam_deg: beam_angle_deg,
            field_deg: field_angle_deg,
        };
        // Logarithms avoid under/overflow of the half angles and their ratio.
        let ln_deg_to_rad = (PI / 180.0).ln();
        let ln_half_beam = beam_angle_deg.ln() - LN_2 + ln_deg_to_rad;
        let ln_half_field = field_angle_deg.ln() - LN_2 + ln_deg_to_rad;
        let ln_ratio = ln_half_field - ln_half_beam;
        if ln_ratio.is_nan() || ln_ratio <= 0.0 {
            // Only possible when the two angles differ by less than rounding.
            return Err(BeamError::FieldNotWiderThanBeam {
                beam_deg: beam_angle_deg,
                field_deg: field_angle_deg,
            });
        }
        let exponent = (LN_10 / LN_2).ln() / ln_ratio;
        let ln_scale = ln_half_beam - LN_2.ln() / exponent;
        let cutoff_start_rad = field_angle_deg.to_radians() / 2.0;
        let cutoff_end_rad = (1.5 * cutoff_start_rad).min(PI);
        if !(exponent.is_finite() && ln_scale.is_finite() && cutoff_start_rad > 0.0) {
            return Err(too_narrow);
        }
        let mut profile = BeamProfile {
            beam_angle_deg,
            field_angle_deg,
            exponent,
            ln_scale,
            cutoff_start_rad,
            cutoff_end_rad,
            integral_sr: 0.0,
        };
        let integral = profile.integrate();
        if !(integral.is_normal() && integral > 0.0) {
            return Err(too_narrow);
        }
        profile.integral_sr = integral;
        Ok(profile)
    }

    /// Beam angle (full angle at 50 % of peak), degrees.
    pub fn beam_angle_deg(&self) -> f64 {
        self.beam_angle_deg
    }

    /// Field angle (full angle at 10 % of peak), degrees.
    pub fn field_angle_deg(&self) -> f64 {
        self.field_angle_deg
    }

    /// Generalised-Gaussian exponent `p = ln(ln 10 / ln 2) / ln(φ/β)`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// Off-axis angle θ₁ in radians beyond which [`relative`](Self::relative)
    /// is exactly 0 (`min(1.5 · φ/2, π)`).
    pub fn cutoff_end_rad(&self) -> f64 {
        self.cutoff_end_rad
    }

    /// Relative intensity `f(θ)` in `[0, 1]` at off-axis angle
    /// `off_axis_rad` (radians; the sign is ignored). `f(0) = 1`,
    /// `f(β/2) = 0.5`, `f(φ/2) = 0.1`, `f(θ) = 0` for `θ >= θ₁`; see the
    /// module docs for the formula. NaN gives 0.
    pub fn relative(&self, off_axis_rad: f64) -> f64 {
        let theta = off_axis_rad.abs();
        if theta.is_nan() || theta >= self.cutoff_end_rad {
            return 0.0;
        }
        // (θ/a)^p = exp(p (ln θ − ln a)); θ = 0 gives exp(−∞) = 0.
        let power = (self.exponent * (theta.ln() - self.ln_scale)).exp();
        let gaussian = (-power).exp();
        let cutoff = if theta <= self.cutoff_start_rad {
            1.0
        } else {
            let u = (theta - self.cutoff_start_rad) / (self.cutoff_end_rad - self.cutoff_start_rad);
            let u = u.clamp(0.0, 1.0);
            1.0 - u * u * (3.0 - 2.0 * u)
        };
        gaussian * cutoff
    }

    /// `∫ f dΩ = 2π ∫₀^π f(θ) sin θ dθ`, in steradians: the solid angle of a
    /// uniform beam that carries the same flux as this profile at equal peak
    /// intensity. Computed once in [`new`](Self::new) by adaptive Simpson
    /// integration split at β/2 and φ/2 (relative error well below 1e-6).
    pub fn solid_angle_integral(&self) -> f64 {
        self.integral_sr
    }

    /// Peak (on-axis) intensity in candela for a beam carrying `flux_lm`
    /// lumens: `I₀ = Φ / ∫ f dΩ`. With this, `I(θ) = I₀ · f(θ)` integrates
    /// to `Φ` for any beam and field angle, so changing the angles
    /// redistributes the light without creating or losing any.
    pub fn peak_cd_for_flux(&self, flux_lm: f64) -> f64 {
        flux_lm / self.integral_sr
    }

    /// Inverse of [`peak_cd_for_flux`](Self::peak_cd_for_flux):
    /// `Φ = I₀ · ∫ f dΩ`, lumens.
    pub fn flux_for_peak_cd(&self, peak_cd: f64) -> f64 {
        peak_cd * self.integral_sr
    }

    /// Absolute intensity in candela at `off_axis_rad` for a beam of
    /// `flux_lm` lumens: `I₀ · f(θ)`.
    pub fn intensity_cd(&self, flux_lm: f64, off_axis_rad: f64) -> f64 {
        self.peak_cd_for_flux(flux_lm) * self.relative(off_axis_rad)
    }

    fn integrate(&self) -> f64 {
        let integrand = |theta: f64| self.relative(theta) * theta.sin();
        let breaks = [
            0.0,
            self.beam_angle_deg.to_radians() / 2.0,
            self.cutoff_start_rad,
            self.cutoff_end_rad,
        ];
        // Rough scale for the absolute tolerance: f >= 0.1 up to φ/2.
        let scale = 0.1 * (1.0 - self.cutoff_start_rad.cos());
        let eps = INTEGRAL_REL_TOL * scale;
        let total: f64 = breaks
            .windows(2)
            .map(|w| match w {
                [a, b] => integrate_adaptive(&integrand, *a, *b, eps / 3.0),
                _ => 0.0,
            })
            .sum();
        2.0 * PI * total
    }
}

/// Adaptive Simpson quadrature of `f` over `[a, b]` to absolute tolerance
/// `eps`, starting from 16 panels, with a bounded number of evaluations.
fn integrate_adaptive(f: &impl Fn(f64) -> f64, a: f64, b: f64, eps: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    const PANELS: u32 = 16;
    let mut budget = EVAL_BUDGET;
    let width = (b - a) / f64::from(PANELS);
    (0..PANELS)
        .map(|i| {
            let lo = a + width * f64::from(i);
            let hi = if i + 1 == PANELS { b } else { lo + width };
            let mid = 0.5 * (lo + hi);
            let (flo, fmid, fhi) = (f(lo), f(mid), f(hi));
            let whole = (hi - lo) / 6.0 * (flo + 4.0 * fmid + fhi);
            let panel = Panel {
                lo,
                hi,
                flo,
                fmid,
                fhi,
                whole,
            };
            simpson_step(f, panel, eps / f64::from(PANELS), 48, &mut budget)
        })
        .sum()
}

/// One Simpson panel with its endpoint and midpoint values.
#[derive(Clone, Copy)]
struct Panel {
    lo: f64,
    hi: f64,
    flo: f64,
    fmid: f64,
    fhi: f64,
    whole: f64,
}

fn simpson_step(
    f: &impl Fn(f64) -> f64,
    p: Panel,
    eps: f64,
    depth: u32,
    budget: &mut usize,
) -> f64 {
    let mid = 0.5 * (p.lo + p.hi);
    let (left_mid, right_mid) = (0.5 * (p.lo + mid), 0.5 * (mid + p.hi));
    let (fl, fr) = (f(left_mid), f(right_mid));
    *budget = budget.saturating_sub(2);
    let left = (mid - p.lo) / 6.0 * (p.flo + 4.0 * fl + p.fmid);
    let right = (p.hi - mid) / 6.0 * (p.fmid + 4.0 * fr + p.fhi);
    let delta = left + right - p.whole;
    if depth == 0 || *budget == 0 || delta.abs() <= 15.0 * eps {
        return left + right + delta / 15.0;
    }
    let left_panel = Panel {
        lo: p.lo,
        hi: mid,
        flo: p.flo,
        fmid: fl,
        fhi: p.fmid,
        whole: left,
    };
    let right_panel = Panel {
        lo: mid,
        hi: p.hi,
        flo: p.fmid,
        fmid: fr,
        fhi: p.fhi,
        whole: right,
    };
    simpson_step(f, left_panel, 0.5 * eps, depth - 1, budget)
        + simpson_step(f, right_panel, 0.5 * eps, depth - 1, budget)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn beam(b: f64, f: f64) -> BeamProfile {
        match BeamProfile::new(b, f) {
            Ok(p) => p,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    const CASES: [(f64, f64); 7] = [
        (20.0, 30.0),
        (10.0, 60.0),
        (30.0, 31.0),
        (1.0, 1.5),
        (100.0, 170.0),
        (0.5, 179.0),
        (45.0, 90.0),
    ];

    /// Independent flux check: midpoint sum over (θ, φ) on the whole sphere
    /// of `I₀ f(θ)` with `n` × 64 cells.
    fn sphere_sum(p: &BeamProfile, peak_cd: f64, n: u32) -> f64 {
        const N_PHI: u32 = 64;
        let d_theta = PI / f64::from(n);
        let d_phi = 2.0 * PI / f64::from(N_PHI);
        let mut total = 0.0;
        for i in 0..n {
            let theta = (f64::from(i) + 0.5) * d_theta;
            for _ in 0..N_PHI {
                total += peak_cd * p.relative(theta) * theta.sin() * d_theta * d_phi;
            }
        }
        total
    }

    /// Reference integral: composite Simpson with many panels per piece.
    fn fine_simpson(p: &BeamProfile) -> f64 {
        let f = |t: f64| p.relative(t) * t.sin();
        let breaks = [
            0.0,
            p.beam_angle_deg().to_radians() / 2.0,
            p.field_angle_deg().to_radians() / 2.0,
            p.cutoff_end_rad(),
        ];
        let mut total = 0.0;
        for w in breaks.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = 200_000;
            let h = (b - a) / f64::from(n);
            let mut s = f(a) + f(b);
            for i in 1..n {
                let x = a + h * f64::from(i);
                s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
            }
            total += s * h / 3.0;
        }
        2.0 * PI * total
    }

    #[test]
    fn values_at_axis_beam_and_field_edges() {
        for (b, f) in CASES {
            let p = beam(b, f);
            assert_eq!(p.relative(0.0), 1.0);
            let at_beam = p.relative(b.to_radians() / 2.0);
            let at_field = p.relative(f.to_radians() / 2.0);
            assert!((at_beam - 0.5).abs() < 1e-12, "({b}, {f}): {at_beam}");
            assert!((at_field - 0.1).abs() < 1e-12, "({b}, {f}): {at_field}");
            assert_eq!(p.relative(p.cutoff_end_rad()), 0.0);
            assert_eq!(p.relative(PI), 0.0);
            assert!((p.cutoff_end_rad() - 1.5 * f.to_radians() / 2.0).abs() < 1e-15);
        }
    }

    #[test]
    fn monotone_and_bounded() {
        for (b, f) in CASES {
            let p = beam(b, f);
            let mut previous = 1.0;
            for i in 0..=20_000 {
                let theta = PI * f64::from(i) / 20_000.0;
                let v = p.relative(theta);
                assert!((0.0..=1.0).contains(&v), "({b}, {f}) θ = {theta}: {v}");
                assert!(v <= previous, "({b}, {f}) θ = {theta}: {v} > {previous}");
                previous = v;
            }
        }
    }

    #[test]
    fn continuous_with_continuous_slope_at_the_cutoff() {
        let p = beam(20.0, 40.0);
        let slope = |t: f64| (p.relative(t + 1e-7) - p.relative(t - 1e-7)) / 2e-7;
        for t in [p.field_angle_deg().to_radians() / 2.0, p.cutoff_end_rad()] {
            let (l, r) = (slope(t - 1e-4), slope(t + 1e-4));
            assert!(
                (l - r).abs() < 1e-2 * (1.0 + l.abs()),
                "θ = {t}: {l} vs {r}"
            );
            assert!((p.relative(t - 1e-9) - p.relative(t + 1e-9)).abs() < 1e-6);
        }
    }

    #[test]
    fn symmetric_and_nan_safe() {
        let p = beam(25.0, 40.0);
        assert_eq!(p.relative(-0.2), p.relative(0.2));
        assert_eq!(p.relative(f64::NAN), 0.0);
        assert_eq!(p.relative(f64::INFINITY), 0.0);
        assert_eq!(p.relative(-f64::INFINITY), 0.0);
    }

    #[test]
    fn integral_is_accurate() {
        for (b, f) in CASES {
            let p = beam(b, f);
            let reference = fine_simpson(&p);
            let got = p.solid_angle_integral();
            assert!(
                (got / reference - 1.0).abs() < 1e-6,
                "({b}, {f}): {got} vs {reference}"
            );
        }
    }

    #[test]
    fn flux_is_conserved_by_independent_integration() {
        let flux = 10_000.0;
        for (b, f) in CASES {
            let p = beam(b, f);
            let peak = p.peak_cd_for_flux(flux);
            // Enough θ cells to resolve the narrowest case (1° beam).
            let n = if f < 5.0 { 20_000 } else { 2_000 };
            let summed = sphere_sum(&p, peak, n);
            assert!((summed / flux - 1.0).abs() < 0.005, "({b}, {f}): {summed}");
            assert!((p.flux_for_peak_cd(peak) - flux).abs() < 1e-6 * flux);
            assert!((p.intensity_cd(flux, 0.0) - peak).abs() < 1e-9 * peak);
        }
    }

    #[test]
    fn changing_beam_angle_changes_peak_not_flux() {
        let flux = 5_000.0;
        let narrow = beam(15.0, 25.0);
        let wide = beam(40.0, 60.0);
        let (peak_narrow, peak_wide) = (narrow.peak_cd_for_flux(flux), wide.peak_cd_for_flux(flux));
        assert!(
            peak_narrow > 3.0 * peak_wide,
            "{peak_narrow} vs {peak_wide}"
        );
        let flux_narrow = sphere_sum(&narrow, peak_narrow, 2_000);
        let flux_wide = sphere_sum(&wide, peak_wide, 2_000);
        assert!((flux_narrow / flux - 1.0).abs() < 0.005);
        assert!((flux_wide / flux - 1.0).abs() < 0.005);
        assert!((flux_narrow / flux_wide - 1.0).abs() < 0.005);
    }

    #[test]
    fn small_angle_limit_matches_gaussian_area() {
        // For a narrow beam with p = 2 (φ/β = sqrt(ln 10 / ln 2)) the
        // Gaussian part integrates to ≈ π a²; the cutoff tail beyond the field
        // edge changes this by well under 10 %.
        let ratio = (LN_10 / LN_2).sqrt();
        let p = beam(2.0, 2.0 * ratio);
        assert!((p.exponent() - 2.0).abs() < 1e-12);
        let a = 1f64.to_radians() / LN_2.sqrt();
        let gaussian_area = PI * a * a;
        let got = p.solid_angle_integral();
        assert!(
            got < gaussian_area && got > 0.9 * gaussian_area,
            "{got} vs {gaussian_area}"
        );
    }

    #[test]
    fn invalid_angles_are_rejected_with_messages() {
        let cases = [
            (0.0, 10.0, "beam angle must be greater than 0°, got 0°"),
            (-5.0, 10.0, "beam angle must be greater than 0°"),
            (
                10.0,
                10.0,
                "field angle (10 % of peak) must be greater than the beam angle",
            ),
            (20.0, 10.0, "must be greater than the beam angle"),
            (10.0, 180.0, "field angle must be less than 180°, got 180°"),
            (10.0, 200.0, "less than 180°"),
            (f64::NAN, 10.0, "must be finite"),
            (10.0, f64::INFINITY, "must be finite"),
            (1e-300, 1e-299, "too narrow"),
        ];
        for (b, f, needle) in cases {
            match BeamProfile::new(b, f) {
                Ok(_) => panic!("({b}, {f}) accepted"),
                Err(e) => assert!(e.to_string().contains(needle), "({b}, {f}): {e}"),
            }
        }
        assert!(BeamProfile::new(30.0, 30.000_000_1).is_ok());
        assert!(BeamProfile::new(1e-6, 179.999).is_ok());
    }

    proptest! {
        #[test]
        fn any_valid_pair_hits_the_checkpoints(b in 0.01f64..170.0, extra in 0.001f64..1.0) {
            let f = b + (179.9 - b) * extra;
            prop_assume!(f > b * (1.0 + 1e-9));
            let p = beam(b, f);
            prop_assert!((p.relative(b.to_radians() / 2.0) - 0.5).abs() < 1e-9);
            prop_assert!((p.relative(f.to_radians() / 2.0) - 0.1).abs() < 1e-9);
            let integral = p.solid_angle_integral();
            prop_assert!(integral.is_finite() && integral > 0.0 && integral < 2.0 * PI);
            prop_assert!(p.peak_cd_for_flux(1000.0).is_finite());
        }

        #[test]
        fn arbitrary_inputs_never_panic(b in any::<f64>(), f in any::<f64>(), t in any::<f64>()) {
            if let Ok(p) = BeamProfile::new(b, f) {
                let v = p.relative(t);
                prop_assert!((0.0..=1.0).contains(&v));
                prop_assert!(p.solid_angle_integral() > 0.0);
            }
        }
    }
}
