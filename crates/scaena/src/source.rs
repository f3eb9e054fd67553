//! Sources: intensity in a direction and the sub-source patterns of
//! extended sources.

use crate::scene::{Distribution, Emitter, Source};
use glam::DVec3;

/// The golden angle, radians: π (3 − √5).
pub const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// The sunflower (Fibonacci) pattern of `n` points in the unit disc,
/// centred and with the moments of the uniform disc: point i starts at
/// radius √((i + ½)/n) and angle i·golden angle (deterministic,
/// equal-area, no clumping), then the whole pattern is moved and sheared
/// by the one affine map ([`centre_and_match`]) that puts its centroid at
/// the centre and its second moments at the uniform disc's, ⟨x²⟩ = ⟨y²⟩ =
/// ¼, ⟨xy⟩ = 0, to rounding. The map is within a few per cent of the
/// identity and every point stays inside the disc (tested for every count
/// up to 4096). One point is the centre; two points can only be centred
/// (they lie on one line): ±(½, ½), with ⟨x²⟩ = ⟨y²⟩ = ¼.
#[must_use]
pub fn sunflower_disc(n: usize) -> Vec<[f64; 2]> {
    match n {
        0 => Vec::new(),
        1 => vec![[0.0, 0.0]],
        2 => vec![[0.5, 0.5], [-0.5, -0.5]],
        _ => {
            let raw: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let r = ((i as f64 + 0.5) / n as f64).sqrt();
                    let a = i as f64 * GOLDEN_ANGLE;
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            centre_and_match(&raw, 0.25)
        }
    }
}

/// A rank-1 Fibonacci lattice of `n` points in the square (−½, ½)²,
/// centred and with the moments of the uniform square: point i starts at
/// ((i + ½)/n − ½, frac(i/φ) − ½), then [`centre_and_match`] moves its
/// centroid to the centre and its second moments to ⟨x²⟩ = ⟨y²⟩ = 1/12,
/// ⟨xy⟩ = 0, to rounding. For some counts a point stands up to 0.2 % of
/// the side beyond the edge (the price of exact moments; tested). One
/// point is the centre; two are ±(√3/6, √3/6) (⟨x²⟩ = ⟨y²⟩ = 1/12).
#[must_use]
pub fn fibonacci_square(n: usize) -> Vec<[f64; 2]> {
    let inv_phi = 0.618_033_988_749_894_9;
    match n {
        0 => Vec::new(),
        1 => vec![[0.0, 0.0]],
        2 => {
            let a = 3.0_f64.sqrt() / 6.0;
            vec![[a, a], [-a, -a]]
        }
        _ => {
            let raw: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let a = (i as f64 + 0.5) / n as f64;
                    let b = (i as f64 * inv_phi).fract();
                    [a - 0.5, b - 0.5]
                })
                .collect();
            centre_and_match(&raw, 1.0 / 12.0)
        }
    }
}

/// The affine map `p ↦ √m · C^(−½) (p − c)` applied to `points`, where `c`
/// is their centroid and `C` their covariance (2 × 2, symmetric square
/// root): the result has centroid 0 and second moments `m·I` to rounding.
/// Points whose covariance is degenerate (all on one line) are returned
/// centred only.
#[must_use]
pub fn centre_and_match(points: &[[f64; 2]], m: f64) -> Vec<[f64; 2]> {
    let n = points.len() as f64;
    if points.is_empty() {
        return Vec::new();
    }
    let cx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let centred: Vec<[f64; 2]> = points.iter().map(|p| [p[0] - cx, p[1] - cy]).collect();
    let (mut a, mut b, mut d) = (0.0, 0.0, 0.0);
    for [x, y] in &centred {
        a += x * x;
        b += x * y;
        d += y * y;
    }
    let (a, b, d) = (a / n, b / n, d / n);
    let det = a * d - b * b;
    if det.is_nan() || det <= 1e-12 * (a * d).max(f64::MIN_POSITIVE) {
        return centred;
    }
    // √C = (C + √det·I) / √(tr C + 2√det); C^(−½) = (√C)⁻¹.
    let s = det.sqrt();
    let t = (a + d + 2.0 * s).sqrt();
    let (ra, rb, rd) = ((a + s) / t, b / t, (d + s) / t);
    let rdet = ra * rd - rb * rb;
    let k = m.sqrt() / rdet;
    let (ia, ib, id) = (k * rd, -k * rb, k * ra);
    // A second pass takes out the rounding of the first.
    let once: Vec<[f64; 2]> = centred
        .iter()
        .map(|[x, y]| [ia * x + ib * y, ib * x + id * y])
        .collect();
    let cx = once.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = once.iter().map(|p| p[1]).sum::<f64>() / n;
    once.iter().map(|p| [p[0] - cx, p[1] - cy]).collect()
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

/// The default C0 direction of a photometric frame whose axis (γ = 0 of a
/// profile, the normal of a panel) is the unit vector `aim`: the frame of
/// a fixture aimed horizontally upstage (+z) with C0 = world up (+y),
/// carried to `aim` by the minimal rotation (about +z × `aim`).
///
/// C0 is +y for every horizontal aim, +z for a fixture aimed straight
/// down (−y) and −z for one aimed straight up. It is continuous (smooth)
/// for every aim except the single singular aim straight at the audience
/// (−z, where a continuous choice cannot exist: the hairy-ball theorem);
/// there it is +y, the limit along horizontal aims. Every fixture aimed
/// across the stage (pan between −90° and 90°) turns by at most its
/// tilt from "upright" (world up projected across the aim); a backlight
/// aimed down towards the audience keeps the downlight's C0 towards
/// upstage, upside down against upright (docs/STAGES.md, "The
/// photometric frame").
#[must_use]
pub fn default_c0(aim: DVec3) -> DVec3 {
    let (x, y, z) = (aim.x, aim.y, aim.z);
    let h = x * x + y * y;
    if h == 0.0 {
        return DVec3::Y;
    }
    // k = 1 / (1 + z), written so that it stays accurate near z = −1.
    let k = if z >= 0.0 {
        1.0 / (1.0 + z)
    } else {
        (1.0 - z) / h
    };
    let c0 = DVec3::new(-x * y * k, 1.0 - y * y * k, -y);
    // One Gram–Schmidt step takes out the rounding.
    (c0 - c0.dot(aim) * aim).try_normalize().unwrap_or(DVec3::Y)
}

/// The C0 direction of a frame with axis `aim` turned by `roll_deg` about
/// the axis from [`default_c0`]: positive counter-clockwise seen from
/// behind the fixture looking along its aim (the sense in which C
/// increases, so roll 90° puts C0 where the default frame's C90 was).
/// Roll 0 is the default exactly.
#[must_use]
pub fn rolled_c0(aim: DVec3, roll_deg: f64) -> DVec3 {
    roll_c0(aim, default_c0(aim), roll_deg)
}

/// `c0` (perpendicular to the unit `aim`) turned by `roll_deg` about the
/// aim, counter-clockwise seen from behind looking along the aim (towards
/// C90 = C0 × aim). Roll 0 returns `c0` unchanged.
#[must_use]
pub fn roll_c0(aim: DVec3, c0: DVec3, roll_deg: f64) -> DVec3 {
    if roll_deg == 0.0 {
        return c0;
    }
    let (s, c) = roll_deg.to_radians().sin_cos();
    let turned = c * c0 + s * c0.cross(aim);
    (turned - turned.dot(aim) * aim)
        .try_normalize()
        .unwrap_or(c0)
}

/// The C0 direction of a source's photometric frame: the `up` of its IES
/// or EULUMDAT profile, or of its panel (the panel's height), `None` for
/// sources without one (points, soft discs, spots: round beams).
#[must_use]
pub fn c0_of(source: &Source) -> Option<DVec3> {
    match (&source.distribution, &source.emitter) {
        (Distribution::Ies { up, .. }, _) | (_, Emitter::Panel { up, .. }) => Some(*up),
        _ => None,
    }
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

    /// Centroid and second moments ⟨x²⟩, ⟨y²⟩, ⟨xy⟩ of a pattern.
    fn moments(p: &[[f64; 2]]) -> [f64; 5] {
        let n = p.len() as f64;
        let mut m = [0.0; 5];
        for [x, y] in p {
            m[0] += x;
            m[1] += y;
            m[2] += x * x;
            m[3] += y * y;
            m[4] += x * y;
        }
        m.map(|v| v / n)
    }

    #[test]
    fn sunflower_is_inside_centred_and_has_the_discs_moments() {
        for n in 1..=4096 {
            let p = sunflower_disc(n);
            assert_eq!(p.len(), n);
            assert!(p.iter().all(|[x, y]| x * x + y * y <= 1.0), "n = {n}");
            let m = moments(&p);
            assert!(m[0].abs() < 1e-14 && m[1].abs() < 1e-14, "n = {n}: {m:?}");
            if n >= 2 {
                assert!(
                    (m[2] - 0.25).abs() < 1e-13 && (m[3] - 0.25).abs() < 1e-13,
                    "n = {n}: {m:?}"
                );
            }
            if n >= 3 {
                assert!(m[4].abs() < 1e-13, "n = {n}: {m:?}");
            }
        }
    }

    #[test]
    fn the_panel_lattice_is_centred_and_has_the_squares_moments() {
        let mut reach: f64 = 0.0;
        for n in 1..=4096 {
            let p = fibonacci_square(n);
            assert_eq!(p.len(), n);
            let m = moments(&p);
            assert!(m[0].abs() < 1e-14 && m[1].abs() < 1e-14, "n = {n}: {m:?}");
            if n >= 2 {
                let w = 1.0 / 12.0;
                assert!(
                    (m[2] - w).abs() < 1e-13 && (m[3] - w).abs() < 1e-13,
                    "n = {n}: {m:?}"
                );
            }
            if n >= 3 {
                assert!(m[4].abs() < 1e-13, "n = {n}: {m:?}");
            }
            reach = p.iter().flatten().fold(reach, |r, v| r.max(v.abs()));
        }
        assert!(reach < 0.502, "{reach}");
    }

    #[test]
    fn the_uncorrected_patterns_were_off_centre() {
        // What the correction mends: the note's 16 sub-sources as first
        // drawn sat 3 % of the radius (disc) and 5 % of the height (panel)
        // away from the centre.
        let raw: Vec<[f64; 2]> = (0..16)
            .map(|i| {
                let r = ((f64::from(i) + 0.5) / 16.0).sqrt();
                let a = f64::from(i) * GOLDEN_ANGLE;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let m = moments(&raw);
        assert!(m[0].hypot(m[1]) > 0.029, "{m:?}");
        let fixed = sunflower_disc(16);
        // The correction is small: no point moves by more than 8 % of the radius.
        for (a, b) in raw.iter().zip(&fixed) {
            assert!((a[0] - b[0]).hypot(a[1] - b[1]) < 0.08, "{a:?} {b:?}");
        }
    }

    #[test]
    fn the_default_frame_is_a_unit_vector_across_the_aim_and_continuous() {
        // A grid of aims over the sphere: C0 ⟂ aim, |C0| = 1, and a 1e-4
        // rad step of aim turns C0 by at most (1 + tan(θ/2)) × the step
        // (θ from +z), so nowhere near vertical does it jump.
        let aim = |t: f64, p: f64| DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
        for i in 0..=60 {
            let t = std::f64::consts::PI * f64::from(i) / 60.0 * 0.995;
            for j in 0..48 {
                let p = std::f64::consts::TAU * f64::from(j) / 48.0;
                let a = aim(t, p);
                let c = default_c0(a);
                assert!(
                    (c.length() - 1.0).abs() < 1e-12 && c.dot(a).abs() < 1e-12,
                    "{a}: {c}"
                );
                for (dt, dp) in [(1e-4, 0.0), (0.0, 1e-4 / t.sin().max(1e-3))] {
                    let b = aim(t + dt, p + dp);
                    let step = a.angle_between(b);
                    let turn = c.angle_between(default_c0(b));
                    let bound = (1.0 + (t / 2.0).tan()) * step * 1.01 + 1e-9;
                    assert!(turn <= bound, "{a} → {b}: C0 turns {turn}, bound {bound}");
                }
            }
        }
        // Straight down and nearly so, from every side: C0 close to +z.
        for j in 0..36 {
            let p = std::f64::consts::TAU * f64::from(j) / 36.0;
            let a = DVec3::new(1e-3 * p.cos(), -1.0, 1e-3 * p.sin()).normalize();
            assert!(default_c0(a).angle_between(DVec3::Z) < 2e-3);
        }
        assert_eq!(default_c0(DVec3::NEG_Z), DVec3::Y);
        assert_eq!(default_c0(DVec3::Z), DVec3::Y);
        // Panned at most 90° from upstage, a fixture turns from upright
        // (world up projected across the aim) by at most its tilt.
        for pan in (-90..=90).step_by(5) {
            for tilt in 1..90 {
                let (p, t) = (f64::from(pan).to_radians(), f64::from(tilt).to_radians());
                let a = DVec3::new(p.sin() * t.cos(), -t.sin(), p.cos() * t.cos());
                let upright = (DVec3::Y - a.y * a).normalize();
                let turn = default_c0(a).angle_between(upright);
                assert!(turn <= t + 1e-9, "pan {pan} tilt {tilt}: {turn}");
            }
        }
        // Roll: 90° puts C0 where C90 was; 0 changes nothing.
        let a = DVec3::new(0.3, -0.8, 0.2).normalize();
        let c = default_c0(a);
        assert_eq!(rolled_c0(a, 0.0), c);
        assert!(rolled_c0(a, 90.0).distance(c.cross(a)) < 1e-12);
        assert!(rolled_c0(a, 360.0).distance(c) < 1e-12);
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
