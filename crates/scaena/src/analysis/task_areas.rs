//! Illuminance figures of the scene's task areas (EN 12464-1's task area
//! and its immediate surrounding): Emin, Eavg, Emax and U0 over the pixels
//! whose centres lie in the rectangle, and over the band around it, next to
//! the whole surface's (which include every shadow on it).

use super::contrast::{Statistics, statistics};
use crate::illuminance::{SurfaceRender, luma};
use crate::scene::{Scene, Surface};
use serde::Serialize;

/// The figures of one task area.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskAreaMeasures {
    pub label: String,
    /// Centre in the surface's (u, v) coordinates from its centre, m.
    pub centre_uv_m: [f64; 2],
    /// Size along u and along v, m.
    pub size_m: [f64; 2],
    /// Pixel centres inside the area.
    pub pixels: usize,
    /// Emin, Eavg, Emax, U0 of the illuminance (Y) inside the area.
    pub illuminance: Statistics,
    /// The same over the surrounding band (the area grown by
    /// `surrounding_m` on every side, without the area itself), where the
    /// band has pixels on the window.
    pub surrounding: Option<Surrounding>,
}

/// The band around a task area.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Surrounding {
    pub width_m: f64,
    pub pixels: usize,
    pub illuminance: Statistics,
}

/// The figures of every task area on `surface` (index `k` in the scene).
#[must_use]
pub fn measure(
    scene: &Scene,
    k: usize,
    surface: &Surface,
    sr: &SurfaceRender,
) -> Vec<TaskAreaMeasures> {
    scene
        .task_areas
        .iter()
        .filter(|t| t.surface == k)
        .map(|t| {
            let (mut inside, mut band) = (Vec::new(), Vec::new());
            for row in 0..surface.ny {
                for col in 0..surface.nx {
                    let (a, b) = surface.pixel_uv(row, col);
                    let i = row * surface.nx + col;
                    let Some(c) = sr.rgb.get(3 * i..3 * i + 3) else {
                        continue;
                    };
                    if t.holds(a, b, 0.0) {
                        inside.push(luma(c));
                    } else if t.surrounding_m > 0.0 && t.holds(a, b, t.surrounding_m) {
                        band.push(luma(c));
                    }
                }
            }
            TaskAreaMeasures {
                label: t.label.clone(),
                centre_uv_m: t.centre_uv_m,
                size_m: t.size_m,
                pixels: inside.len(),
                illuminance: statistics(&inside),
                surrounding: (!band.is_empty()).then(|| Surrounding {
                    width_m: t.surrounding_m,
                    pixels: band.len(),
                    illuminance: statistics(&band),
                }),
            }
        })
        .collect()
}
