//! Illuminance statistics and contrast, each with an explicit name.
//!
//! The note reports "contrast ratios" (A 14.2, B 8.7, C 2.03) without a
//! definition. SCAENA reports several, each named:
//! - `tonemapped_max_over_min`: max / min of the tonemapped luminance
//!   Y/(1+Y) over the surface;
//! - `max_over_min`: Emax / Emin of the linear illuminance;
//! - `lit_over_shadow`: mean illuminance of pixels in no source's shadow /
//!   mean illuminance of pixels in the union of shadows;
//! - `lit_max_over_min`: Emax / Emin over the pixels in no shadow;
//! - `uniformity_u0`: Emin / Eavg, as lighting engineers report it;
//! - `michelson_tonemapped`: (Tmax − Tmin) / (Tmax + Tmin).
//!
//! A ratio whose denominator is zero (a black umbra) is unbounded and
//! reported as `null`; so is `lit_over_shadow` when there is no shadow.

use crate::illuminance::SurfaceRender;
use crate::scene::Scene;
use serde::Serialize;

/// Emin, Eavg, Emax and U0 of an illuminance image (lux in photometric
/// units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Statistics {
    pub min: f64,
    pub avg: f64,
    pub max: f64,
    /// U0 = Emin / Eavg; null when Eavg = 0.
    pub uniformity_u0: Option<f64>,
}

/// Statistics of `y`.
#[must_use]
pub fn statistics(y: &[f32]) -> Statistics {
    if y.is_empty() {
        return Statistics {
            min: 0.0,
            avg: 0.0,
            max: 0.0,
            uniformity_u0: None,
        };
    }
    let min = f64::from(y.iter().copied().fold(f32::INFINITY, f32::min));
    let max = f64::from(y.iter().copied().fold(f32::NEG_INFINITY, f32::max));
    let avg = y.iter().map(|&v| f64::from(v)).sum::<f64>() / y.len() as f64;
    Statistics {
        min,
        avg,
        max,
        uniformity_u0: (avg > 0.0).then(|| min / avg),
    }
}

/// Named contrast ratios.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contrast {
    pub tonemapped_max_over_min: Option<f64>,
    pub max_over_min: Option<f64>,
    /// Mean E of the pixels in no source's shadow over the mean E of those
    /// in the union of shadows. `None` (JSON `null`) in two cases, told
    /// apart by the shadows' `union_area_m2`: no shadow falls on the
    /// surface (area 0), or the shadows are black (area > 0: the ratio is
    /// unbounded).
    pub lit_over_shadow: Option<f64>,
    /// Emax / Emin over the pixels in no source's shadow: the falloff of
    /// the lit wall alone (inverse square and cosine law).
    pub lit_max_over_min: Option<f64>,
    pub uniformity_u0: Option<f64>,
    pub michelson_tonemapped: Option<f64>,
}

fn ratio(a: f64, b: f64) -> Option<f64> {
    (b > 0.0 && a.is_finite()).then(|| a / b)
}

/// Measure the contrast ratios (on their own; the analysis shares the
/// passes behind them with the other measures).
#[must_use]
pub fn measure(scene: &Scene, sr: &SurfaceRender) -> Contrast {
    use super::shadows::{combine, scan_layers};
    let light = Light::measure(&sr.rgb, scene.settings.exposure);
    let all = combine(&scan_layers(&scene.criteria, sr), sr.nx * sr.ny);
    measure_light(&light, &sr.rgb, &all)
}

/// What one pass over a surface's RGB irradiance finds: the total light,
/// the statistics of the illuminance Y and the extremes of its tonemapped
/// value — all that the analysis needs of Y except the split by shadow
/// ([`measure_light`]), so that Y never has to be kept as an image.
#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    /// Σ (R + G + B) over the pixels, in order (as `.sum()` adds it).
    pub total: f64,
    /// [`statistics`] of Y.
    pub statistics: Statistics,
    /// Smallest and largest Reinhard-tonemapped Y (exposed).
    pub tonemapped: [f64; 2],
    /// Number of pixels.
    pub pixels: usize,
}

impl Light {
    /// One pass over `rgb` (3 values a pixel) with the scene's exposure:
    /// the same sums, in the same order, as `.sum()` over `rgb`,
    /// [`statistics`] of `SurfaceRender::illuminance` and the extremes of
    /// its tonemapped values.
    #[must_use]
    pub fn measure(rgb: &[f32], exposure: f64) -> Light {
        let pixels = rgb.chunks_exact(3);
        let rest = pixels.remainder();
        let n = pixels.len();
        let start = super::shadows::sum_start();
        let (mut total, mut ysum) = (start, start);
        let (mut ymin, mut ymax) = (f32::INFINITY, f32::NEG_INFINITY);
        let mut any_nan = false;
        for c in pixels.clone() {
            total += f64::from(c[0]);
            total += f64::from(c[1]);
            total += f64::from(c[2]);
            let y = crate::illuminance::luma(c);
            ysum += f64::from(y);
            ymin = ymin.min(y);
            ymax = ymax.max(y);
            any_nan |= y.is_nan();
        }
        let tone = |y: f32| crate::tonemap::reinhard(f64::from(y) * exposure);
        // Computed in f64 from f32 values, the Reinhard curve is strictly
        // increasing while x = Y · exposure < 8.9e7: neighbouring f32
        // values of Y are 2⁻²⁴ apart relatively, which moves x / (1 + x)
        // by more than 2⁻²⁴ / (1 + x), and that outweighs the three
        // roundings (3 units of 2⁻⁵³ each way). Below that the extremes of
        // the tonemapped Y are the tonemapped extremes of Y; a NaN Y maps
        // to 0, Y ≤ 0 too. Otherwise every pixel is tonemapped.
        let tonemapped = if n > 0 && exposure > 0.0 && f64::from(ymax) * exposure < 1e6 {
            [if any_nan { 0.0 } else { tone(ymin) }, tone(ymax)]
        } else {
            let (mut tmin, mut tmax) = (f64::INFINITY, f64::NEG_INFINITY);
            for c in pixels {
                let t = tone(crate::illuminance::luma(c));
                tmin = tmin.min(t);
                tmax = tmax.max(t);
            }
            [tmin, tmax]
        };
        for &x in rest {
            total += f64::from(x);
        }
        let statistics = if n == 0 {
            statistics(&[])
        } else {
            let avg = ysum / n as f64;
            Statistics {
                min: f64::from(ymin),
                avg,
                max: f64::from(ymax),
                uniformity_u0: (avg > 0.0).then(|| f64::from(ymin) / avg),
            }
        };
        Light {
            total,
            statistics,
            tonemapped,
            pixels: n,
        }
    }
}

/// The contrast ratios from the [`Light`] of `rgb` and the layers' classes
/// combined ([`super::shadows::combine`]), whose
/// [`super::shadows::SHADOW`] bit marks the union of shadows.
#[must_use]
pub fn measure_light(light: &Light, rgb: &[f32], all: &[u8]) -> Contrast {
    let mut split = Split::new();
    for (c, &k) in rgb.chunks_exact(3).zip(all) {
        split.add(crate::illuminance::luma(c), k & super::shadows::SHADOW != 0);
    }
    split.contrast(&light.statistics, light.tonemapped, light.pixels)
}

/// The illuminance summed, counted and bounded apart in and out of shadow.
struct Split {
    lit_sum: f64,
    lit_n: usize,
    shadow_sum: f64,
    shadow_n: usize,
    lit_min: f64,
    lit_max: f64,
}

impl Split {
    fn new() -> Self {
        Split {
            lit_sum: 0.0,
            lit_n: 0,
            shadow_sum: 0.0,
            shadow_n: 0,
            lit_min: f64::INFINITY,
            lit_max: 0.0,
        }
    }

    fn add(&mut self, y: f32, in_shadow: bool) {
        let y = f64::from(y);
        if in_shadow {
            self.shadow_sum += y;
            self.shadow_n += 1;
        } else {
            self.lit_sum += y;
            self.lit_n += 1;
            self.lit_min = self.lit_min.min(y);
            self.lit_max = self.lit_max.max(y);
        }
    }

    /// The ratios, with the statistics of Y, the extremes of the
    /// tonemapped Y and the number of pixels `n`.
    fn contrast(&self, st: &Statistics, [tmin, tmax]: [f64; 2], n: usize) -> Contrast {
        let (ln, sn) = (self.lit_n, self.shadow_n);
        let lit_over_shadow = if ln > 0 && sn > 0 {
            ratio(self.lit_sum / ln as f64, self.shadow_sum / sn as f64)
        } else {
            None
        };
        Contrast {
            tonemapped_max_over_min: if n > 0 { ratio(tmax, tmin) } else { None },
            max_over_min: ratio(st.max, st.min),
            lit_over_shadow,
            lit_max_over_min: if ln > 0 {
                ratio(self.lit_max, self.lit_min)
            } else {
                None
            },
            uniformity_u0: st.uniformity_u0,
            michelson_tonemapped: if n > 0 {
                ratio(tmax - tmin, tmax + tmin)
            } else {
                None
            },
        }
    }
}

/// Where the display hides information.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Clipping {
    /// Fraction of pixels where some channel's exposed irradiance exceeds 1,
    /// so Reinhard compresses it into the top half of the display range
    /// (differences there are shown at most half as large).
    pub compressed_fraction: f64,
    /// Fraction of pixels where some channel is ≥ 0.98 after tonemapping
    /// (E ≥ 49): displayed as (nearly) flat white.
    pub saturated_fraction: f64,
    /// Fraction of pixels where some channel rounds to 255 in the 8-bit PNG.
    pub png_clipped_fraction: f64,
    /// Whether any information is hidden (saturated or PNG-clipped pixels).
    pub flagged: bool,
}

/// Measure clipping and compression of the display image.
#[must_use]
pub fn clipping(tone: &crate::tonemap::Tonemapped) -> Clipping {
    let mut counts = ClippingCounts::new(tone.exposure);
    tone.for_each_block(|_, rgb, t| counts.add(rgb, t));
    counts.finish()
}

/// The counts behind [`clipping`], added up a block of pixels at a time
/// (see `Tonemapped::for_each_block`).
#[derive(Debug, Clone)]
pub struct ClippingCounts {
    exposure: f64,
    /// The 8-bit code rounds to 255 from this tonemapped value on.
    clip_at: f32,
    pixels: usize,
    compressed: usize,
    saturated: usize,
    clipped: usize,
}

impl ClippingCounts {
    /// No pixels yet; `exposure` multiplies the irradiance.
    #[must_use]
    pub fn new(exposure: f64) -> Self {
        ClippingCounts {
            exposure,
            clip_at: crate::colour::srgb_decode(254.5 / 255.0) as f32,
            pixels: 0,
            compressed: 0,
            saturated: 0,
            clipped: 0,
        }
    }

    /// Count the pixels of `rgb` (linear irradiance) whose tonemapped
    /// channels are `tone` (three values a pixel each).
    pub fn add(&mut self, rgb: &[f32], tone: &[f32]) {
        let exposure = self.exposure;
        let over = |x: f32| f64::from(x) * exposure > 1.0;
        for (e, t) in rgb.chunks_exact(3).zip(tone.chunks_exact(3)) {
            self.compressed += usize::from(over(e[0]) | over(e[1]) | over(e[2]));
            self.saturated += usize::from((t[0] >= 0.98) | (t[1] >= 0.98) | (t[2] >= 0.98));
            let clip = self.clip_at;
            self.clipped += usize::from((t[0] >= clip) | (t[1] >= clip) | (t[2] >= clip));
            self.pixels += 1;
        }
    }

    /// The fractions.
    #[must_use]
    pub fn finish(&self) -> Clipping {
        let n = self.pixels;
        if n == 0 {
            return Clipping {
                compressed_fraction: 0.0,
                saturated_fraction: 0.0,
                png_clipped_fraction: 0.0,
                flagged: false,
            };
        }
        let f = |k: usize| k as f64 / n as f64;
        Clipping {
            compressed_fraction: f(self.compressed),
            saturated_fraction: f(self.saturated),
            png_clipped_fraction: f(self.clipped),
            flagged: self.saturated > 0 || self.clipped > 0,
        }
    }
}
