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
use super::labels::region_sizes_bits;
use super::shadows::{BLOCKED, combine, scan_layers};
use crate::illuminance::SurfaceRender;
use serde::Serialize;

/// What the note's rules measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoteMeasures {
    pub shadow_count: usize,
    /// Pixels of each counted region (the results list at most
    /// [`crate::report::results::MAX_LISTED`]; `shadow_count` is the count).
    #[serde(serialize_with = "crate::report::results::first_listed")]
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
    let all = combine(&scan_layers(c, sr), sr.nx * sr.ny);
    let regions = shadow_regions(c, &all, sr.nx, sr.ny);
    let mut display = Display::new(c, tone.pixels());
    tone.for_each_block(|_, _, t| display.add(t));
    assemble(c, regions, display.finish(c, sr.nx, sr.ny), sr.nx * sr.ny)
}

/// The sizes of the note's shadow regions (§9.6), from the layers'
/// classes combined ([`combine`]), whose [`BLOCKED`] bit marks the pixels
/// where some source's line of sight is blocked.
#[must_use]
pub fn shadow_regions(c: &Criteria, all: &[u8], nx: usize, ny: usize) -> Vec<usize> {
    region_sizes_bits(all, BLOCKED, nx, ny, false)
        .into_iter()
        .filter(|&k| k >= c.note_min_region_pixels)
        .collect()
}

/// The note's rules on the tonemapped image, fed a block of pixels at a
/// time (see `Tonemapped::for_each_block`): the pixels with every channel
/// bright enough (colour mixing, §9.8) and the luminance, kept for its
/// gradient (penumbra, §9.7).
#[derive(Debug, Clone)]
pub struct Display {
    /// `f64::from(t) >= note_mixing_channel_min` exactly when `t >= this`.
    channel_min: f32,
    mixing: usize,
    luminance: Vec<f32>,
}

/// What [`Display`] finds once the image is done.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayMeasures {
    /// Pixels whose gradient magnitude lies in the band, and the largest.
    pub gradient_band: usize,
    pub max_gradient: f32,
    /// Pixels with all three channels bright enough.
    pub mixing: usize,
}

impl Display {
    /// Nothing seen yet, of an image of `pixels` pixels.
    #[must_use]
    pub fn new(c: &Criteria, pixels: usize) -> Self {
        Display {
            channel_min: super::f32_at_least(c.note_mixing_channel_min),
            mixing: 0,
            luminance: Vec::with_capacity(pixels),
        }
    }

    /// The next pixels' tonemapped channels (three values a pixel).
    pub fn add(&mut self, tone: &[f32]) {
        let min = self.channel_min;
        for t in tone.chunks_exact(3) {
            self.mixing += usize::from((t[0] >= min) & (t[1] >= min) & (t[2] >= min));
        }
        self.luminance.extend(
            tone.chunks_exact(3)
                .map(|t| crate::tonemap::Tonemapped::luminance_of([t[0], t[1], t[2]])),
        );
    }

    /// The gradient band of the `nx` × `ny` luminance, and the counts.
    #[must_use]
    pub fn finish(self, c: &Criteria, nx: usize, ny: usize) -> DisplayMeasures {
        let (band, max_gradient) = gradient_band(
            &self.luminance,
            nx,
            ny,
            c.note_gradient_low,
            c.note_gradient_high,
        );
        DisplayMeasures {
            gradient_band: band,
            max_gradient,
            mixing: self.mixing,
        }
    }
}

/// The note's measures from the sizes of its shadow regions
/// ([`shadow_regions`]) and what [`Display`] found on an image of `n`
/// pixels.
#[must_use]
pub fn assemble(
    c: &Criteria,
    regions: Vec<usize>,
    display: DisplayMeasures,
    n: usize,
) -> NoteMeasures {
    let frac = if n > 0 {
        display.gradient_band as f64 / n as f64
    } else {
        0.0
    };
    let mix = display.mixing;
    NoteMeasures {
        shadow_count: regions.len(),
        shadow_region_pixels: regions,
        gradient_band_fraction: frac,
        max_gradient: f64::from(display.max_gradient),
        penumbra_detected: frac >= c.note_penumbra_fraction,
        mixing_pixels: mix,
        mixing_detected: mix > c.note_mixing_min_pixels,
    }
}
