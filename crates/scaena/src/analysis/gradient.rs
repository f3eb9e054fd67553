//! Image gradients the way `numpy.gradient` computes them: central
//! differences (f[i+1] − f[i−1]) / 2 inside, one-sided differences at the
//! borders, in units of the image value per pixel.

/// Gradient magnitude √(gx² + gy²) of a row-major `nx` × `ny` image, per
/// pixel. A dimension of size 1 has zero gradient along it.
#[must_use]
pub fn gradient_magnitude(img: &[f32], nx: usize, ny: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; nx * ny];
    if img.len() < nx * ny {
        return out;
    }
    for r in 0..ny {
        for c in 0..nx {
            out[r * nx + c] = magnitude_at(img, nx, ny, r, c);
        }
    }
    out
}

/// What the note's penumbra rule needs of [`gradient_magnitude`], without
/// the image of it: the number of pixels whose magnitude `g` (as f32) has
/// `lo ≤ g ≤ hi`, and the largest magnitude (0 for an empty image).
#[must_use]
pub fn gradient_band(img: &[f32], nx: usize, ny: usize, lo: f64, hi: f64) -> (usize, f32) {
    // f64::from(g) >= lo and f64::from(g) <= hi, compared in f32.
    let (lo, hi) = (super::f32_at_least(lo), super::f32_at_most(hi));
    // The band count and the largest magnitude (f32::max passes over
    // NaN; magnitudes are never −0): neither depends on the order.
    let (mut band, mut max) = (0usize, 0.0f32);
    let count = |g: f32, band: &mut usize, max: &mut f32| {
        *band += usize::from((g >= lo) & (g <= hi));
        *max = max.max(g);
    };
    if img.len() < nx * ny {
        // As gradient_magnitude: an image of zeros.
        for _ in 0..nx * ny {
            count(0.0, &mut band, &mut max);
        }
        return (band, max);
    }
    // √(gx² + gy²) of an inner row's inner pixels.
    let mut root = vec![0.0f64; nx.saturating_sub(2)];
    for r in 0..ny {
        if r == 0 || r + 1 == ny || nx < 3 {
            for c in 0..nx {
                count(magnitude_at(img, nx, ny, r, c), &mut band, &mut max);
            }
            continue;
        }
        // An inner row: central differences both ways everywhere but at
        // its two ends, read from the three rows as slices (the same
        // expressions as magnitude_at, without its case analysis and index
        // checks per pixel).
        let (up, mid, down) = (
            &img[(r - 1) * nx..r * nx],
            &img[r * nx..(r + 1) * nx],
            &img[(r + 1) * nx..(r + 2) * nx],
        );
        count(magnitude_at(img, nx, ny, r, 0), &mut band, &mut max);
        for ((s, (&left, &right)), (&above, &below)) in root
            .iter_mut()
            .zip(mid.iter().zip(&mid[2..]))
            .zip(up[1..].iter().zip(&down[1..]))
        {
            let gx = (f64::from(right) - f64::from(left)) / 2.0;
            let gy = (f64::from(below) - f64::from(above)) / 2.0;
            *s = (gx * gx + gy * gy).sqrt();
        }
        // Nearly always every root rounds to the f32 of its hypot, and
        // the row is counted in a loop free of branches (its band count
        // and maximum do not depend on the order); otherwise pixel by
        // pixel, with hypot where it is needed.
        let mut all_rounded = true;
        for &s in &root {
            all_rounded &= rounds_as_hypot(s);
        }
        if all_rounded {
            for &s in &root {
                count(s as f32, &mut band, &mut max);
            }
        } else {
            for (c, &s) in (1..nx - 1).zip(&root) {
                if rounds_as_hypot(s) {
                    count(s as f32, &mut band, &mut max);
                } else {
                    count(magnitude_at(img, nx, ny, r, c), &mut band, &mut max);
                }
            }
        }
        count(magnitude_at(img, nx, ny, r, nx - 1), &mut band, &mut max);
    }
    (band, max)
}

/// Whether `s` = √(gx² + gy²), computed in f64, rounds to the same f32 as
/// `gx.hypot(gy)`: true when it is zero, or a normal f32 magnitude more
/// than 16 units in the last place (of an f64) from a rounding boundary of
/// f32 — the error bounds of [`hypot_f32`], with room to spare (it keeps
/// s · 1e-15, under nine units, away).
///
/// In a binade of f64, the f32 values are the f64 values whose low 29 bits
/// are zero, and the boundaries between them (the midpoints) those whose
/// low 29 bits are 2²⁸: the distance in units of `s` to the nearest
/// boundary is the distance of its low bits from 2²⁸ (boundaries in other
/// binades lie 2²⁸ units away or more).
fn rounds_as_hypot(s: f64) -> bool {
    const LOW: u64 = (1 << 29) - 1;
    const MID: u64 = 1 << 28;
    const ROOM: u64 = 16;
    let normal = (s >= f64::from(f32::MIN_POSITIVE)) & (s < 1e38);
    let away = ((s.to_bits() & LOW).wrapping_sub(MID - ROOM)) > 2 * ROOM;
    (normal & away) | (s == 0.0)
}

/// `gx.hypot(gy) as f32`, bit for bit, mostly without calling `hypot`.
///
/// √(gx² + gy²) in plain arithmetic is within about two units in the last
/// place (of an f64) of the true magnitude, and `hypot` within one. Both
/// therefore round to the same f32 unless the true value lies within a few
/// f64 units of a rounding boundary of f32 (the midpoint between two
/// neighbouring f32 values) — which happens for a tiny share of pixels, and
/// those (and any non-finite value, and magnitudes so far from 1 that the
/// squares could underflow or overflow) are given to `hypot` itself.
fn hypot_f32(gx: f64, gy: f64) -> f32 {
    if gx == 0.0 && gy == 0.0 {
        // hypot(±0, ±0) = +0: flat parts of the image.
        return 0.0;
    }
    let s = (gx * gx + gy * gy).sqrt();
    if !(1e-140..=1e140).contains(&s) {
        // Squares that may underflow or overflow lose the error bound.
        return gx.hypot(gy) as f32;
    }
    let f = s as f32;
    let (lo, hi) = (f64::from(f.next_down()), f64::from(f.next_up()));
    let fv = f64::from(f);
    // The boundaries towards both neighbours are exact in f64 (f32 values
    // have 24 significant bits); keep 1e-15 · s (about nine units of s)
    // away from either.
    let room = s * 1e-15;
    if s - (fv + lo) / 2.0 > room && (fv + hi) / 2.0 - s > room {
        f
    } else {
        gx.hypot(gy) as f32
    }
}

/// The gradient magnitude at pixel (r, c) of a valid `nx` × `ny` image.
fn magnitude_at(img: &[f32], nx: usize, ny: usize, r: usize, c: usize) -> f32 {
    let at = |r: usize, c: usize| f64::from(img[r * nx + c]);
    let gx = if nx < 2 {
        0.0
    } else if c == 0 {
        at(r, 1) - at(r, 0)
    } else if c == nx - 1 {
        at(r, nx - 1) - at(r, nx - 2)
    } else {
        (at(r, c + 1) - at(r, c - 1)) / 2.0
    };
    let gy = if ny < 2 {
        0.0
    } else if r == 0 {
        at(1, c) - at(0, c)
    } else if r == ny - 1 {
        at(ny - 1, c) - at(ny - 2, c)
    } else {
        (at(r + 1, c) - at(r - 1, c)) / 2.0
    };
    hypot_f32(gx, gy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_has_constant_gradient() {
        let nx = 5;
        let img: Vec<f32> = (0..15).map(|i| (i % nx) as f32 * 0.1).collect();
        for g in gradient_magnitude(&img, nx, 3) {
            assert!((g - 0.1).abs() < 1e-6);
        }
    }

    #[test]
    fn hypot_f32_is_hypot_rounded() {
        // Pseudo-random components over many scales, zeros, and values
        // near rounding boundaries of f32.
        let mut next = crate::testing::xorshift64(0x2545_f491_4f6c_dd1du64);
        for _ in 0..200_000 {
            let a = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let b = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let scale = 2f64.powi((next() % 60) as i32 - 50);
            let (gx, gy) = (a * scale, b * scale);
            assert_eq!(hypot_f32(gx, gy).to_bits(), (gx.hypot(gy) as f32).to_bits());
            // A component whose magnitude is a midpoint between two f32s.
            let m = f64::from(gx as f32) + f64::from((gx as f32).next_up());
            let mid = m / 2.0;
            assert_eq!(
                hypot_f32(mid, 0.0).to_bits(),
                (mid.hypot(0.0) as f32).to_bits()
            );
        }
        for (gx, gy) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (3.0, 4.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
        ] {
            assert_eq!(hypot_f32(gx, gy).to_bits(), (gx.hypot(gy) as f32).to_bits());
        }
    }

    #[test]
    fn rounded_roots_are_hypot_rounded() {
        let mut next = crate::testing::xorshift64(0x2545_f491_4f6c_dd1du64);
        let mut taken = 0;
        for _ in 0..200_000 {
            let a = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let b = (next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let scale = 2f64.powi((next() % 60) as i32 - 50);
            let (gx, gy) = (a * scale, b * scale);
            let s = (gx * gx + gy * gy).sqrt();
            if rounds_as_hypot(s) {
                taken += 1;
                assert_eq!((s as f32).to_bits(), (gx.hypot(gy) as f32).to_bits());
            }
            // Just beside a rounding boundary: never taken.
            let f = s as f32;
            let mid = (f64::from(f) + f64::from(f.next_up())) / 2.0;
            for k in -16i64..=16 {
                let near = f64::from_bits((mid.to_bits() as i64 + k) as u64);
                assert!(!rounds_as_hypot(near) || f == 0.0 && mid == 0.0, "{near:e}");
            }
        }
        assert!(taken > 190_000);
        assert!(rounds_as_hypot(0.0) && !rounds_as_hypot(f64::NAN));
        assert!(!rounds_as_hypot(1e-300) && !rounds_as_hypot(f64::INFINITY));
    }

    #[test]
    fn inner_rows_match_magnitude_at() {
        let (nx, ny) = (7, 5);
        let img: Vec<f32> = (0..nx * ny)
            .map(|i| ((i * 37) % 11) as f32 * 0.013)
            .collect();
        let g = gradient_magnitude(&img, nx, ny);
        let max = g.iter().copied().fold(0.0f32, f32::max);
        let band = g
            .iter()
            .filter(|&&x| (0.01..=0.05).contains(&f64::from(x)))
            .count();
        assert_eq!(gradient_band(&img, nx, ny, 0.01, 0.05), (band, max));
    }

    #[test]
    fn step_edge_gives_half_step_next_to_it() {
        // A hard edge of height 0.2 gives 0.1 per pixel on both sides of it:
        // inside the note's band 0.03..0.2 although nothing is soft.
        let img = [0.0f32, 0.0, 0.0, 0.2, 0.2, 0.2];
        let g = gradient_magnitude(&img, 6, 1);
        assert_eq!(
            g,
            vec![0.0, 0.0, 0.1, 0.1, 0.0, 0.0]
                .into_iter()
                .map(|x: f64| x as f32)
                .collect::<Vec<_>>()
        );
    }
}
