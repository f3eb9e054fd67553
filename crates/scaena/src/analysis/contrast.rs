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

/// Measure the contrast ratios.
#[must_use]
pub fn measure(scene: &Scene, sr: &SurfaceRender, y: &[f32]) -> Contrast {
    measure_in(scene, y, &super::shadows::shadow_union(scene, sr))
}

/// [`measure`] given the pixels in some source's shadow
/// ([`super::shadows::shadow_union`]), which the analysis computes once.
#[must_use]
pub fn measure_in(scene: &Scene, y: &[f32], in_shadow: &[bool]) -> Contrast {
    let n = y.len();
    let st = statistics(y);
    // The extremes of the tonemapped luminance, without keeping the image.
    let (mut tmin, mut tmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in y {
        let t = crate::tonemap::reinhard(f64::from(v) * scene.settings.exposure);
        tmin = tmin.min(t);
        tmax = tmax.max(t);
    }
    let (mut ls, mut ln, mut ss, mut sn) = (0.0, 0usize, 0.0, 0usize);
    let (mut lmin, mut lmax) = (f64::INFINITY, 0.0f64);
    for (i, &yv) in y.iter().enumerate().take(n) {
        if in_shadow[i] {
            ss += f64::from(yv);
            sn += 1;
        } else {
            ls += f64::from(yv);
            ln += 1;
            lmin = lmin.min(f64::from(yv));
            lmax = lmax.max(f64::from(yv));
        }
    }
    let lit_over_shadow = if ln > 0 && sn > 0 {
        ratio(ls / ln as f64, ss / sn as f64)
    } else {
        None
    };
    Contrast {
        tonemapped_max_over_min: if n > 0 { ratio(tmax, tmin) } else { None },
        max_over_min: ratio(st.max, st.min),
        lit_over_shadow,
        lit_max_over_min: if ln > 0 { ratio(lmax, lmin) } else { None },
        uniformity_u0: st.uniformity_u0,
        michelson_tonemapped: if n > 0 {
            ratio(tmax - tmin, tmax + tmin)
        } else {
            None
        },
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
pub fn clipping(rgb: &[f32], tone: &crate::tonemap::Tonemapped, exposure: f64) -> Clipping {
    let n = rgb.len() / 3;
    if n == 0 {
        return Clipping {
            compressed_fraction: 0.0,
            saturated_fraction: 0.0,
            png_clipped_fraction: 0.0,
            flagged: false,
        };
    }
    let mut comp = 0;
    let mut sat = 0;
    let mut clip = 0;
    // The 8-bit code rounds to 255 from this tonemapped value on.
    let clip_at = crate::colour::srgb_decode(254.5 / 255.0) as f32;
    for i in 0..n {
        let e = &rgb[3 * i..3 * i + 3];
        let t = tone.at(i);
        if e.iter().any(|&x| f64::from(x) * exposure > 1.0) {
            comp += 1;
        }
        if t.iter().any(|&x| x >= 0.98) {
            sat += 1;
        }
        if t.iter().any(|&x| x >= clip_at) {
            clip += 1;
        }
    }
    let f = |k: usize| k as f64 / n as f64;
    Clipping {
        compressed_fraction: f(comp),
        saturated_fraction: f(sat),
        png_clipped_fraction: f(clip),
        flagged: sat > 0 || clip > 0,
    }
}
