//! Photometry of stage luminaires: measured distributions from IES LM-63
//! files and analytic beam profiles from GDTF-style beam/field angles.
//!
//! Units: luminous intensity in candela (cd = lm/sr), luminous flux in
//! lumens (lm), angles in radians unless a name ends in `_deg`.
//!
//! * [`ies`] — [`parse_ies`] reads a type-C LM-63 file into an
//!   [`IesProfile`], which evaluates `I(γ, C)` by bilinear interpolation
//!   ([`IesProfile::intensity_cd`]) and integrates it to a flux
//!   ([`IesProfile::flux_lm`]).
//! * [`ldt`] — [`parse_ldt`] reads a EULUMDAT (`.ldt`) file into the same
//!   [`IesProfile`], with the same (C, γ) orientation.
//! * [`beam`] — [`BeamProfile`], a smooth rotationally symmetric falloff
//!   with exact 50 % / 10 % points at half the beam / field angle, and the
//!   flux ↔ peak-intensity conversion that keeps flux constant when the
//!   angles change.
//!
//! Both describe intensity as a function of the angle from the luminaire's
//! photometric axis (γ for IES, θ for the beam profile): 0 = along the axis.

mod angles;
pub mod beam;
pub mod ies;
pub mod ldt;
mod tokens;

pub use beam::{BeamError, BeamProfile};
pub use ies::{HorizontalSymmetry, IesError, IesHeader, IesProfile, parse_ies};
pub use ldt::{LdtError, parse_ldt};

/// Fits a [`BeamProfile`] to a measured distribution using its beam and
/// field angles in the C0–C180 plane
/// ([`IesProfile::full_angle_at_fraction_deg`] at 50 % and 10 %).
/// `None` if either angle cannot be found or they do not form a valid
/// profile (e.g. field angle of 180° or more).
pub fn beam_profile_from_ies(profile: &IesProfile) -> Option<BeamProfile> {
    let beam = profile.full_angle_at_fraction_deg(0.5)?;
    let field = profile.full_angle_at_fraction_deg(0.1)?;
    BeamProfile::new(beam, field).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beam_profile_fitted_to_the_narrow_spot() {
        let text = include_str!("../../../../scenes/ies/narrow_spot.ies");
        let profile = match parse_ies(text) {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        };
        let fitted = beam_profile_from_ies(&profile).expect("valid beam");
        assert!((fitted.beam_angle_deg() - 20.0).abs() < 0.5);
        // A cos^n beam is close to Gaussian, so the fitted profile carries
        // nearly the same flux at the measured peak intensity.
        let flux = fitted.flux_for_peak_cd(profile.peak_cd());
        assert!(
            (flux / profile.flux_lm() - 1.0).abs() < 0.05,
            "{flux} vs {}",
            profile.flux_lm()
        );
    }
}
