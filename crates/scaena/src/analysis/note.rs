//! The note's rules exactly as written (criteria set `note-v0.1`).
//!
//! - Shadows (§9.6): connected regions, 4-connected as
//!   `scipy.ndimage.label`, of at least 30 pixels, of the mask of pixels
//!   where some source's line of sight is blocked (v_k < 0.5 where the
//!   source sends light). §6 then says M1 falls at a shadow count ≥ 1.
//! - Penumbra (§9.7): gradient magnitude of the tonemapped luminance, per
//!   pixel, by central differences (`numpy.gradient`); the fraction of all
//!   pixels with magnitude in [0.03, 0.2]; ≥ 2 % = penumbra detected.
//!   A hard edge also produces such gradients.
//! - Colour mixing (§9.8): pixels with all three tonemapped channels
//!   ≥ 0.1; more than 50 of them = mixing detected. Any white or warm-white
//!   light meets this.

use super::Criteria;
use super::gradient::gradient_magnitude;
use super::labels::label;
use crate::illuminance::SurfaceRender;
use serde::Serialize;

/// What the note's rules measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoteMeasures {
    pub shadow_count: usize,
    pub shadow_region_pixels: Vec<usize>,
    pub gradient_band_fraction: f64,
    /// Largest gradient magnitude on the surface, per pixel.
    pub max_gradient: f64,
    pub penumbra_detected: bool,
    pub mixing_pixels: usize,
    pub mixing_detected: bool,
}

/// Apply the note's rules.
#[must_use]
pub fn measure(
    c: &Criteria,
    sr: &SurfaceRender,
    tone: &crate::tonemap::Tonemapped,
) -> NoteMeasures {
    let n = sr.nx * sr.ny;
    let mut mask = vec![false; n];
    for l in &sr.layers {
        for (i, m) in mask.iter_mut().enumerate() {
            if l.unoccluded[i] > 0.0 && l.visibility[i] < 0.5 {
                *m = true;
            }
        }
    }
    let regions: Vec<usize> = label(&mask, sr.nx, sr.ny, false)
        .into_iter()
        .map(|r| r.pixels.len())
        .filter(|&k| k >= c.note_min_region_pixels)
        .collect();
    let lum: Vec<f32> = (0..tone.pixels()).map(|i| tone.luminance(i)).collect();
    let g = gradient_magnitude(&lum, sr.nx, sr.ny);
    let band = g
        .iter()
        .filter(|&&x| f64::from(x) >= c.note_gradient_low && f64::from(x) <= c.note_gradient_high)
        .count();
    let frac = if n > 0 { band as f64 / n as f64 } else { 0.0 };
    let mix = (0..tone.pixels())
        .filter(|&i| {
            tone.at(i)
                .iter()
                .all(|&x| f64::from(x) >= c.note_mixing_channel_min)
        })
        .count();
    NoteMeasures {
        shadow_count: regions.len(),
        shadow_region_pixels: regions,
        gradient_band_fraction: frac,
        max_gradient: f64::from(g.iter().copied().fold(0.0f32, f32::max)),
        penumbra_detected: frac >= c.note_penumbra_fraction,
        mixing_pixels: mix,
        mixing_detected: mix > c.note_mixing_min_pixels,
    }
}
