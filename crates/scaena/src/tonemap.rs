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

/// Pixels a block of [`Tonemapped::for_each_block`]: enough to make the
/// per-block work negligible, few enough for a block's channels (and what
/// callers derive from them) to stay in the first-level cache.
pub const BLOCK: usize = 1024;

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

    /// The tonemapped channels of pixels `first..`, as many as `out` holds
    /// (three values a pixel), each as [`Self::at`] computes it, in a loop
    /// the compiler can vectorise. Values past the end of the image are
    /// left as they are.
    pub fn fill(&self, first: usize, out: &mut [f32]) {
        let rgb = self.rgb.get(3 * first..).unwrap_or(&[]);
        for (o, &x) in out.iter_mut().zip(rgb) {
            *o = reinhard(f64::from(x) * self.exposure) as f32;
        }
    }

    /// Walk the image [`BLOCK`] pixels at a time, tonemapped once:
    /// `f(first, rgb, tone)` gets the block's first pixel and its linear and
    /// tonemapped channels (three values a pixel each), blocks in order.
    pub fn for_each_block(&self, mut f: impl FnMut(usize, &[f32], &[f32])) {
        let n = self.pixels();
        let mut tone = vec![0.0f32; 3 * BLOCK.min(n)];
        for first in (0..n).step_by(BLOCK) {
            let end = (first + BLOCK).min(n);
            let tone = &mut tone[..3 * (end - first)];
            self.fill(first, tone);
            f(first, &self.rgb[3 * first..3 * end], tone);
        }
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
        crate::illuminance::luma(&t)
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
        .map(|c| Tonemapped::luminance_of([c[0], c[1], c[2]]))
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

/// Low bits of an `f32` dropped to find its bucket in [`srgb8_buckets`].
const BUCKET_SHIFT: u32 = 16;

/// Bit pattern of 1.0, the largest value [`srgb8`] looks up by bucket.
const ONE_BITS: u32 = 0x3f80_0000;

/// For each bucket of values in [0, 1] — those sharing their bits above
/// [`BUCKET_SHIFT`], i.e. sign, exponent and the top 7 bits of the
/// mantissa, so a bucket is at most 1/128 of its values wide — the 8-bit
/// code of the bucket's smallest value. The codes of a bucket then differ
/// by at most a step or two: at 1/128 relative width a bucket is narrower
/// than a code except near the bottom of the curve, where codes lie
/// further apart still.
fn srgb8_buckets() -> &'static [u8] {
    static B: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    B.get_or_init(|| {
        let th = srgb8_thresholds();
        (0..=ONE_BITS >> BUCKET_SHIFT)
            .map(|b| {
                let low = f32::from_bits(b << BUCKET_SHIFT);
                th.partition_point(|&x| x <= low) as u8
            })
            .collect()
    })
}

/// 8-bit sRGB code of one linear value in [0, 1]: round(255 · encode(t)),
/// the number of exact thresholds at or below `t` (no `powf` per pixel).
/// See [`Srgb8`] for many values.
#[must_use]
pub fn srgb8(t: f32) -> u8 {
    Srgb8::get().code(t)
}

/// The tables behind [`srgb8`], fetched once for a whole image so that
/// each value costs a few instructions.
#[derive(Debug, Clone, Copy)]
pub struct Srgb8 {
    thresholds: &'static [f32; 255],
    buckets: &'static [u8],
}

impl Srgb8 {
    /// The (shared, lazily built) tables.
    #[must_use]
    pub fn get() -> Self {
        Srgb8 {
            thresholds: srgb8_thresholds(),
            buckets: srgb8_buckets(),
        }
    }

    /// [`srgb8`] of `t`.
    ///
    /// Values in [0, 1] start from the code of their bucket
    /// (a table of the code at the bottom of each bucket of values sharing
    /// their top 16 bits) and step over the few thresholds between the
    /// bucket's bottom and `t`: the same count as a binary search of all
    /// thresholds (they are sorted, and those below the bucket's bottom are
    /// below `t`), in a fraction of the work. Anything else (negative,
    /// above 1, NaN) is searched for.
    #[inline]
    #[must_use]
    pub fn code(&self, t: f32) -> u8 {
        let th = self.thresholds;
        let bits = t.to_bits();
        if bits > ONE_BITS {
            return th.partition_point(|&x| x <= t) as u8;
        }
        let mut k = usize::from(self.buckets[(bits >> BUCKET_SHIFT) as usize]);
        while k < th.len() && th[k] <= t {
            k += 1;
        }
        k as u8
    }
}

/// 8-bit sRGB-encoded display image (RGB, 3 bytes per pixel) of a
/// tonemapped image. Marks nothing; see `analysis::contrast::clipping`.
#[must_use]
pub fn to_srgb8(tonemapped: &[f32]) -> Vec<u8> {
    let lut = Srgb8::get();
    tonemapped.iter().map(|&t| lut.code(t)).collect()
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
    fn srgb8_is_the_binary_search_of_the_thresholds() {
        let th = srgb8_thresholds();
        let search = |t: f32| th.partition_point(|&x| x <= t) as u8;
        // Every threshold and its neighbours, every bucket's edges, and a
        // stride through all values of [0, 1] and beyond.
        let mut values = vec![0.0f32, -0.0, 1.0, 2.0, -1.0, f32::NAN, f32::INFINITY];
        for &x in th {
            let b = x.to_bits();
            values.extend([b - 1, b, b + 1].map(f32::from_bits));
        }
        for b in 0..=(ONE_BITS >> BUCKET_SHIFT) + 1 {
            let low = b << BUCKET_SHIFT;
            values.extend([low, low + 1, low.saturating_sub(1)].map(f32::from_bits));
        }
        values.extend((0..=ONE_BITS + 4096).step_by(97).map(f32::from_bits));
        for t in values {
            assert_eq!(srgb8(t), search(t), "{t:e}");
        }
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
