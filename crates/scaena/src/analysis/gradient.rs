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
    let mut band = 0;
    let mut max = 0.0f32;
    let mut count = |g: f32| {
        if f64::from(g) >= lo && f64::from(g) <= hi {
            band += 1;
        }
        max = max.max(g);
    };
    if img.len() < nx * ny {
        // As gradient_magnitude: an image of zeros.
        for _ in 0..nx * ny {
            count(0.0);
        }
    } else {
        for r in 0..ny {
            for c in 0..nx {
                count(magnitude_at(img, nx, ny, r, c));
            }
        }
    }
    (band, max)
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
    gx.hypot(gy) as f32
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
