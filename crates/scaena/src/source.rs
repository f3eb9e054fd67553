//! Sources: intensity in a direction and the sub-source patterns of
//! extended sources.

use crate::scene::{Distribution, Emitter, Source};
use glam::DVec3;

/// The golden angle, radians: π (3 − √5).
pub const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// The sunflower (Fibonacci) pattern of `n` points in the unit disc:
/// point i at radius √((i + ½)/n) and angle i·golden angle. Deterministic,
/// equal-area, no clumping, for any n.
#[must_use]
pub fn sunflower_disc(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let r = ((i as f64 + 0.5) / n as f64).sqrt();
            let a = i as f64 * GOLDEN_ANGLE;
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

/// A rank-1 Fibonacci lattice of `n` points in the square (−½, ½)²:
/// ((i + ½)/n, frac(i/φ)). Deterministic and well spread for any n.
#[must_use]
pub fn fibonacci_square(n: usize) -> Vec<[f64; 2]> {
    let inv_phi = 0.618_033_988_749_894_9;
    (0..n)
        .map(|i| {
            let a = (i as f64 + 0.5) / n as f64;
            let b = (i as f64 * inv_phi).fract();
            [a - 0.5, b - 0.5]
        })
        .collect()
}

/// An orthonormal pair perpendicular to the unit vector `w` (Duff et al.
/// 2017, "Building an orthonormal basis, revisited"). Continuous except
/// across w.z = 0's sign change; deterministic.
#[must_use]
pub fn orthonormal_basis(w: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0_f64.copysign(w.z);
    let a = -1.0 / (sign + w.z);
    let b = w.x * w.y * a;
    let e1 = DVec3::new(1.0 + sign * w.x * w.x * a, sign * b, -sign * w.x);
    let e2 = DVec3::new(b, sign + w.y * w.y * a, -w.y);
    (e1, e2)
}

/// Relative factor of a source's intensity towards the unit direction `w`
/// (from the source): 1 for isotropic sources; the beam profile for spots;
/// the IES profile (divided by its peak) for photometric files.
#[must_use]
pub fn directional_factor(d: &Distribution, w: DVec3) -> f64 {
    match d {
        Distribution::Isotropic => 1.0,
        Distribution::Spot { aim, beam } => {
            let c = aim.dot(w).clamp(-1.0, 1.0);
            beam.relative(c.acos())
        }
        Distribution::Ies {
            aim,
            up,
            profile,
            peak_cd,
        } => {
            let c = aim.dot(w).clamp(-1.0, 1.0);
            let gamma = c.acos();
            // LM-63 type C: C counts counter-clockwise seen from above the
            // luminaire (from behind it, looking along its aim): C0 = up,
            // C90 = up × aim (for a downlight with C0 towards +z, C90 is +x).
            let side = up.cross(*aim);
            let (x, y) = (w.dot(*up), w.dot(side));
            let azimuth = if x == 0.0 && y == 0.0 {
                0.0
            } else {
                y.atan2(x).rem_euclid(std::f64::consts::TAU)
            };
            if *peak_cd > 0.0 {
                profile.intensity_cd(gamma, azimuth) / peak_cd
            } else {
                0.0
            }
        }
    }
}

/// The sample pattern of a source, precomputed once per render.
#[derive(Debug, Clone)]
pub enum Pattern {
    Point,
    /// Unit-disc offsets, scaled by the radius and turned per receiving point.
    Disc {
        radius_m: f64,
        offsets: Vec<[f64; 2]>,
    },
    /// Fixed world positions on a panel.
    Panel {
        normal: DVec3,
        points: Vec<DVec3>,
    },
}

impl Pattern {
    /// The pattern of `source`, with its number of sub-sources.
    #[must_use]
    pub fn of(source: &Source) -> Pattern {
        match &source.emitter {
            Emitter::Point => Pattern::Point,
            Emitter::SoftDisc {
                diameter_m,
                subsources,
            } => Pattern::Disc {
                radius_m: diameter_m / 2.0,
                offsets: sunflower_disc(*subsources),
            },
            Emitter::Panel {
                normal,
                up,
                width_m,
                height_m,
                disc,
                subsources,
            } => {
                let side = normal.cross(*up);
                let pts = if *disc {
                    sunflower_disc(*subsources)
                        .into_iter()
                        .map(|[a, b]| {
                            source.position_m
                                + (a * width_m / 2.0) * side
                                + (b * width_m / 2.0) * *up
                        })
                        .collect()
                } else {
                    fibonacci_square(*subsources)
                        .into_iter()
                        .map(|[a, b]| {
                            source.position_m + (a * width_m) * side + (b * height_m) * *up
                        })
                        .collect()
                };
                Pattern::Panel {
                    normal: *normal,
                    points: pts,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sunflower_is_inside_and_centred() {
        for n in [1, 2, 16, 257] {
            let p = sunflower_disc(n);
            assert_eq!(p.len(), n);
            assert!(p.iter().all(|[x, y]| x * x + y * y <= 1.0));
            if n > 10 {
                let mx: f64 = p.iter().map(|q| q[0]).sum::<f64>() / n as f64;
                let my: f64 = p.iter().map(|q| q[1]).sum::<f64>() / n as f64;
                assert!(mx.abs() < 0.1 && my.abs() < 0.1, "{mx} {my}");
            }
        }
    }

    #[test]
    fn basis_is_orthonormal() {
        for w in [
            DVec3::X,
            DVec3::NEG_Z,
            DVec3::new(0.3, -0.4, 0.866).normalize(),
            DVec3::new(-1e-9, 0.0, -1.0).normalize(),
        ] {
            let (a, b) = orthonormal_basis(w);
            assert!((a.length() - 1.0).abs() < 1e-12 && (b.length() - 1.0).abs() < 1e-12);
            assert!(a.dot(b).abs() < 1e-12 && a.dot(w).abs() < 1e-12 && b.dot(w).abs() < 1e-12);
        }
    }
}
