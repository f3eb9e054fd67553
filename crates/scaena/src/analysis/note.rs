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
use super::gradient::gradient_band;
use super::labels::region_sizes_where;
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
    // Source by source over the whole image: one simple loop per layer
    // instead of a walk over the layers for every pixel.
    let mut blocked = vec![false; n];
    for l in &sr.layers {
        for ((b, &u), &v) in blocked.iter_mut().zip(&l.unoccluded).zip(&l.visibility) {
            *b |= u > 0.0 && v < 0.5;
        }
    }
    let regions: Vec<usize> = region_sizes_where(sr.nx, sr.ny, false, |i| blocked[i])
        .into_iter()
        .filter(|&k| k >= c.note_min_region_pixels)
        .collect();
    // One pass over the tonemapped image: its luminance (for the gradient)
    // and the pixels with every channel bright enough (colour mixing).
    let mut mix = 0;
    let lum: Vec<f32> = (0..tone.pixels())
        .map(|i| {
            let t = tone.at(i);
            if t.iter().all(|&x| f64::from(x) >= c.note_mixing_channel_min) {
                mix += 1;
            }
            crate::tonemap::Tonemapped::luminance_of(t)
        })
        .collect();
    let (band, max_gradient) = gradient_band(
        &lum,
        sr.nx,
        sr.ny,
        c.note_gradient_low,
        c.note_gradient_high,
    );
    let frac = if n > 0 { band as f64 / n as f64 } else { 0.0 };
    NoteMeasures {
        shadow_count: regions.len(),
        shadow_region_pixels: regions,
        gradient_band_fraction: frac,
        max_gradient: f64::from(max_gradient),
        penumbra_detected: frac >= c.note_penumbra_fraction,
        mixing_pixels: mix,
        mixing_detected: mix > c.note_mixing_min_pixels,
    }
}
