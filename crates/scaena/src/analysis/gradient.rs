//! Image gradients the way `numpy.gradient` computes them: central
//! differences (f[i+1] − f[i−1]) / 2 inside, one-sided differences at the
//! borders, in units of the image value per pixel.

/// Gradient magnitude √(gx² + gy²) of a row-major `nx` × `ny` image, per
/// pixel. A dimension of size 1 has zero gradient along it.
#[must_use]
pub fn gradient_magnitude(img: &[f32], nx: usize, ny: usize) -> Vec<f32> {
    let at = |r: usize, c: usize| f64::from(img[r * nx + c]);
    let d = |n: usize, i: usize, f: &dyn Fn(usize) -> f64| -> f64 {
        if n < 2 {
            0.0
        } else if i == 0 {
            f(1) - f(0)
        } else if i == n - 1 {
            f(n - 1) - f(n - 2)
        } else {
            (f(i + 1) - f(i - 1)) / 2.0
        }
    };
    let mut out = vec![0.0f32; nx * ny];
    for r in 0..ny {
        for c in 0..nx {
            let gx = d(nx, c, &|k| at(r, k));
            let gy = d(ny, r, &|k| at(k, c));
            out[r * nx + c] = gx.hypot(gy) as f32;
        }
    }
    out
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
