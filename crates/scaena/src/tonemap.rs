//! Reinhard tonemapping (note §9.5): I → I / (1 + I), for display.
//!
//! SCAENA applies it **per channel** to the linear RGB irradiance (after the
//! scene's exposure factor) to make the display image; the note's
//! rules-as-written (`note-v0.1`) measure on that image. The physical rules
//! measure on linear quantities (visibility, illuminance), never on the
//! tonemapped image.

/// Reinhard's global operator x / (1 + x); 0 for x ≤ 0 or NaN.
#[must_use]
pub fn reinhard(x: f64) -> f64 {
    if x > 0.0 { x / (1.0 + x) } else { 0.0 }
}

/// A linear RGB image seen through per-channel Reinhard tonemapping,
/// computed pixel by pixel on demand (no copy of the image is made).
#[derive(Debug, Clone, Copy)]
pub struct Tonemapped<'a> {
    pub rgb: &'a [f32],
    pub exposure: f64,
}

impl Tonemapped<'_> {
    /// Number of pixels.
    #[must_use]
    pub fn pixels(&self) -> usize {
        self.rgb.len() / 3
    }

    /// The tonemapped channels of pixel `i`.
    #[must_use]
    pub fn at(&self, i: usize) -> [f32; 3] {
        let c = &self.rgb[3 * i..3 * i + 3];
        [0, 1, 2].map(|k| reinhard(f64::from(c[k]) * self.exposure) as f32)
    }

    /// Rec. 709 luminance of the tonemapped pixel `i`.
    #[must_use]
    pub fn luminance(&self, i: usize) -> f32 {
        Self::luminance_of(self.at(i))
    }

    /// Rec. 709 luminance of tonemapped channels `t` (as [`Self::at`]
    /// returns them), for callers that need both.
    #[must_use]
    pub fn luminance_of(t: [f32; 3]) -> f32 {
        0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2]
    }
}

/// Per-channel Reinhard of a linear RGB image (3 values per pixel).
#[must_use]
pub fn tonemap_rgb(rgb: &[f32], exposure: f64) -> Vec<f32> {
    rgb.iter()
        .map(|&x| reinhard(f64::from(x) * exposure) as f32)
        .collect()
}

/// Luminance of a tonemapped RGB image (Rec. 709 weights), per pixel.
#[must_use]
pub fn luminance_of(rgb: &[f32]) -> Vec<f32> {
    rgb.chunks_exact(3)
        .map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])
        .collect()
}

/// Thresholds of the 8-bit sRGB encoding: code k + 1 starts where the
/// encoded value reaches (k + ½)/255, i.e. at linear t_k = decode((k + ½)/255).
fn srgb8_thresholds() -> &'static [f32; 255] {
    static T: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let mut t = [0.0f32; 255];
        for (k, v) in t.iter_mut().enumerate() {
            *v = crate::colour::srgb_decode((k as f64 + 0.5) / 255.0) as f32;
        }
        t
    })
}

/// 8-bit sRGB code of one linear value in [0, 1]: round(255 · encode(t)),
/// found by binary search in the exact thresholds (no `powf` per pixel).
#[must_use]
pub fn srgb8(t: f32) -> u8 {
    let th = srgb8_thresholds();
    th.partition_point(|&x| x <= t) as u8
}

/// 8-bit sRGB-encoded display image (RGB, 3 bytes per pixel) of a
/// tonemapped image. Marks nothing; see `analysis::contrast::clipping`.
#[must_use]
pub fn to_srgb8(tonemapped: &[f32]) -> Vec<u8> {
    tonemapped.iter().map(|&t| srgb8(t)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn srgb8_matches_the_curve() {
        for i in 0..=10_000 {
            let t = i as f64 / 10_000.0;
            let want = (crate::colour::srgb_encode(t) * 255.0).round() as i32;
            let got = i32::from(srgb8(t as f32));
            assert!((want - got).abs() <= 1, "{t}: {want} vs {got}");
        }
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(f32::NAN), 0);
    }

    #[test]
    fn reinhard_limits() {
        assert_eq!(reinhard(0.0), 0.0);
        assert_eq!(reinhard(1.0), 0.5);
        assert!(reinhard(1e9) < 1.0);
        assert_eq!(reinhard(f64::NAN), 0.0);
        assert_eq!(reinhard(-1.0), 0.0);
    }
}
