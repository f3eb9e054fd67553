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

/// 8-bit sRGB-encoded display image (RGB, 3 bytes per pixel) of a
/// tonemapped image. Marks nothing; see `analysis::clipping` for that.
#[must_use]
pub fn to_srgb8(tonemapped: &[f32]) -> Vec<u8> {
    tonemapped
        .iter()
        .map(|&t| {
            (crate::colour::srgb_encode(f64::from(t)) * 255.0)
                .round()
                .clamp(0.0, 255.0) as u8
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn reinhard_limits() {
        assert_eq!(reinhard(0.0), 0.0);
        assert_eq!(reinhard(1.0), 0.5);
        assert!(reinhard(1e9) < 1.0);
        assert_eq!(reinhard(f64::NAN), 0.0);
        assert_eq!(reinhard(-1.0), 0.0);
    }
}
