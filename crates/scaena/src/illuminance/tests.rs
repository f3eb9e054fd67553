//! The conservative tests must never disagree with the exact test.
use super::clearance::*;
use super::plan::*;
use super::shadow_rect::*;
use super::solids::*;
use super::tiles::*;
use super::*;
use crate::occluder::segment_hits_shape;
use crate::scene::{Distribution, Shape};
use proptest::prelude::*;

fn v3() -> impl Strategy<Value = DVec3> {
    (-3.0f64..3.0, -0.5f64..3.5, -1.0f64..6.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn shape() -> impl Strategy<Value = Shape> {
    (0usize..3, v3(), 0.05f64..1.0, 0.1f64..2.0).prop_map(|(k, c, r, h)| match k {
        0 => Shape::Sphere {
            centre_m: c,
            radius_m: r,
        },
        1 => Shape::Cylinder {
            base_m: c,
            radius_m: r,
            height_m: h,
        },
        _ => Shape::Box {
            min_m: c,
            max_m: c + DVec3::new(r, h, r * 0.7),
        },
    })
}

/// A point within `r` of the origin.
fn offset() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| {
        let v = DVec3::new(x, y, z);
        if v.length() > 1.0 { v / v.length() } else { v }
    })
}

const M: f64 = 1.0e-5;

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// A verdict certified for a segment holds, for the exact test, on
    /// every segment whose points moved less than its thresholds, the
    /// horizontal and vertical parts apart.
    #[test]
    fn certified_verdicts_survive_displacements(
        sh in shape(), p in v3(), q in v3(), dp in offset(), dq in offset(), scale in 0.0f64..0.3,
    ) {
        let Some(b) = clearance(&sh, p, q) else { return Ok(()) };
        let Some(cert) = certify(&b, 0.0, 0.0, M, 0.0, 0.0) else { return Ok(()) };
        prop_assert_eq!(segment_hits_shape(&sh, p, q), cert.blocked);
        let (dp, dq) = (dp * scale, dq * scale);
        // Every point of the segment moves by at most max(|Δp|, |Δq|)
        // in each part (t-range [0, 1]); a hidden verdict's point by
        // (1 − t) Δp + t Δq.
        let (hp, vp) = xz_y(dp);
        let (hq, vq) = xz_y(dq);
        let (dx, dy) = if cert.blocked {
            ((1.0 - b.t) * hp + b.t * hq, (1.0 - b.t) * vp + b.t * vq)
        } else {
            (hp.max(hq), vp.max(vq))
        };
        if cert.holds(dx, dy) {
            prop_assert_eq!(segment_hits_shape(&sh, p + dp, q + dq), cert.blocked, "{:?} {:?}", b, cert);
        }
    }

    /// The cone verdicts (clearance of the axis, or `classify` for
    /// boxes) hold for every sub-source within R of the centre.
    #[test]
    fn cone_verdicts_hold_for_every_subsource(
        sh in shape(), p in v3(), s in v3(), rad in 0.0f64..0.8, offs in prop::collection::vec(offset(), 24),
    ) {
        let so = Solid::of(&sh);
        let verdict = pixel_cone(&so, 1.0, p, s, rad, M);
        for o in &offs {
            let q = s + *o * rad;
            match verdict {
                Cone::Clear => prop_assert!(!segment_hits_shape(&sh, p, q)),
                Cone::Blocked => prop_assert!(segment_hits_shape(&sh, p, q)),
                Cone::Undecided => {}
            }
        }
        // `classify` on its own, for every shape.
        match classify(&so, p, s, rad, M) {
            Cone::Clear => for o in &offs { prop_assert!(!segment_hits_shape(&sh, p, s + *o * rad)) },
            Cone::Blocked => for o in &offs { prop_assert!(segment_hits_shape(&sh, p, s + *o * rad)) },
            Cone::Undecided => {}
        }
    }

    /// A sphere inside a vertical cylinder: a segment that hits the
    /// sphere but not the box of its uncovered part hits the cylinder
    /// (so the sphere can be left out wherever no line of sight meets
    /// that box). Segments from anywhere, aimed at points on or just
    /// off the sphere's surface and at points over the sphere at the
    /// height of the cylinder's top, just above or below it.
    #[test]
    fn a_sphere_adds_nothing_outside_its_uncovered_part(
        off in (0.0f64..1.0, 0.0f64..std::f64::consts::TAU),
        rho in 0.05f64..0.2, sink in -0.25f64..0.25,
        p in v3(), aims in prop::collection::vec((v3(), -1.0f64..1.0), 16),
    ) {
        let cylinder = Shape::Cylinder { base_m: DVec3::new(0.1, -1.0, -0.2), radius_m: 0.3, height_m: 1.6 };
        let delta = 4.0 * M;
        // The sphere's centre within reach of the cylinder's side, its
        // top from 0.25 below to 0.25 above the cylinder's (y₁ = 0.6).
        let room = 0.3 - rho - 2.0 * delta;
        let c = DVec3::new(0.1 + room * off.0 * off.1.cos(), 0.6 + sink - rho, -0.2 + room * off.0 * off.1.sin());
        let sphere = Shape::Sphere { centre_m: c, radius_m: rho };
        let solids = [Solid::of(&cylinder), Solid::of(&sphere)];
        let part = uncovered(&solids, 1, delta);
        prop_assert!(part != Uncovered::Whole);
        prop_assert_eq!(uncovered(&solids, 0, delta), Uncovered::Whole);
        let p = p * 3.0;
        for (aim, along) in &aims {
            // Through a point on (or just off) the sphere's surface,
            // or one over the sphere at (or just off) the height of the
            // cylinder's top, then beyond.
            let on = c + aim.normalize_or(DVec3::Y) * rho * (1.0 + 1.0e-7 * along);
            let rim = DVec3::new(c.x + aim.x * rho, 0.6 + 1.0e-7 * along, c.z + aim.z * rho);
            for target in [on, rim] {
                let q = p + (target - p) * (1.5 + along.abs());
                let through_part = match part {
                    Uncovered::Part(min_m, max_m) => segment_hits_shape(&Shape::Box { min_m, max_m }, p, q),
                    _ => false,
                };
                if segment_hits_shape(&sphere, p, q) && !through_part {
                    prop_assert!(segment_hits_shape(&cylinder, p, q), "{:?} {p} {q}", part);
                }
            }
        }
    }

    /// No pixel outside a solid's shadow rectangle sees that solid in
    /// front of any sub-source.
    #[test]
    fn shadow_rectangles_are_conservative(
        sh in shape(), s in v3(), rad in 0.0f64..0.8, offs in prop::collection::vec(offset(), 8),
        near in proptest::bool::ANY,
        nx in 4usize..24, ny in 4usize..16, tilt in -0.5f64..0.5,
    ) {
        let surface = test_surface(false, nx, ny, tilt);
        // Half the cases: source in front, solid between it and the wall.
        let (sh, s) = if near {
            let sh = match sh {
                Shape::Sphere { centre_m, radius_m } => Shape::Sphere { centre_m: DVec3::new(centre_m.x, centre_m.y, 2.0 + centre_m.z.abs() / 3.0), radius_m },
                Shape::Cylinder { base_m, radius_m, height_m } => Shape::Cylinder { base_m: DVec3::new(base_m.x, 0.0, 2.0 + base_m.z.abs() / 3.0), radius_m, height_m },
                Shape::Box { min_m, max_m } => Shape::Box { min_m: DVec3::new(min_m.x, min_m.y, 2.5), max_m: DVec3::new(max_m.x, max_m.y, 2.5 + (max_m.z - min_m.z)) },
            };
            (sh, DVec3::new(s.x, s.y, s.z.min(1.0) - 0.5))
        } else {
            (sh, s)
        };
        let so = Solid::of(&sh);
        let rect = shadow_rect(&surface, s, rad, so.lo, so.hi, M);
        for r in 0..ny {
            for c in 0..nx {
                let inside = rect.is_some_and(|rc| rc.holds(r, c));
                if inside {
                    continue;
                }
                let p = surface.pixel_centre(r, c);
                for o in &offs {
                    prop_assert!(!segment_hits_shape(&sh, p, s + *o * rad), "pixel ({r}, {c}) outside {rect:?}");
                }
            }
        }
    }
}

/// How far from the exact test a tile's verdicts were found: `Err` on
/// the first pixel and sub-source where they disagree.
fn check_tile_cones(
    sh: Shape,
    s: DVec3,
    diameter: f64,
    offs: &[DVec3],
    surface: &Surface,
    room: f64,
) -> Result<[usize; 2], String> {
    let emitter = if diameter > 0.0 {
        Emitter::SoftDisc {
            diameter_m: diameter,
            subsources: 16,
        }
    } else {
        Emitter::Point
    };
    let source = Source {
        label: "s".into(),
        position_m: s,
        intensity: 1.0,
        colour: [1.0; 3],
        colour_description: String::new(),
        colour_temperature_k: None,
        emitter,
        distribution: Distribution::Isotropic,
        enabled: true,
        sampling: crate::scene::Sampling::Note,
    };
    let solids = [Solid::of(&sh)];
    let mut plan = Plan::new(surface, &source, &solids);
    let grid = Grid::new(surface);
    let rad = plan.reach_m;
    // The tile's room, scaled (1: as rendered; less: a test of the test).
    plan.t_range = plan
        .t_range
        .iter()
        .map(|&[t0, t1]| [1.0 - (1.0 - t0) * room, t1])
        .collect();
    let mut decided = [0usize; 2];
    for r in (0..surface.ny).step_by(TILE_R) {
        for c in (0..surface.nx).step_by(TILE_C) {
            let verdict = tile_cone(&plan, &grid, &solids, r, c, &mut NoCount);
            if verdict == TILE_WALK {
                continue;
            }
            decided[usize::from(verdict == TILE_BLOCKED)] += 1;
            let r1 = (r + TILE_R).min(surface.ny);
            let c1 = (c + TILE_C).min(surface.nx);
            for (rr, cc) in (r..r1).flat_map(|rr| (c..c1).map(move |cc| (rr, cc))) {
                let p = surface.pixel_centre(rr, cc);
                for o in offs {
                    let hit = segment_hits_shape(&sh, p, s + *o * rad);
                    if hit != (verdict == TILE_BLOCKED) {
                        return Err(format!("tile ({r}, {c}) pixel ({rr}, {cc}): {verdict}"));
                    }
                }
            }
        }
    }
    Ok(decided)
}

/// A 6 × 3 m wall 5 m from the origin, its normal tilted by `tilt`
/// about the vertical, or a floor below the stage tilted the same way.
fn test_surface(floor: bool, nx: usize, ny: usize, tilt: f64) -> Surface {
    let (centre_m, normal) = if floor {
        (
            DVec3::new(0.0, -0.6, 2.5),
            DVec3::new(tilt, 1.0, 0.0).normalize(),
        )
    } else {
        (
            DVec3::new(0.0, 1.5, 5.0),
            DVec3::new(tilt, 0.0, -1.0).normalize(),
        )
    };
    let up = if floor { DVec3::Z } else { DVec3::Y };
    let u = up.cross(normal).normalize();
    Surface {
        label: "s".into(),
        centre_m,
        normal,
        u,
        v: u.cross(normal),
        width_m: 6.0,
        height_m: 3.0,
        nx,
        ny,
        reflectance: 1.0,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    /// A tile decided whole (clear, or hidden by one solid) is decided
    /// the same way by the exact test at every one of its pixels and
    /// every point of the source.
    #[test]
    fn tile_cones_hold_at_every_pixel(
        sh in shape(), s in v3(), diameter in 0.0f64..1.2, offs in prop::collection::vec(offset(), 12),
        floor in proptest::bool::ANY, nx in 4usize..40, ny in 4usize..24, tilt in -0.4f64..0.4,
    ) {
        let surface = test_surface(floor, nx, ny, tilt);
        // The source in front of the surface.
        let s = if floor { DVec3::new(s.x, s.y.abs() + 0.5, s.z) } else { DVec3::new(s.x, s.y, s.z.min(1.0) - 0.5) };
        let result = check_tile_cones(sh, s, diameter, &offs, &surface, 1.0);
        prop_assert!(result.is_ok(), "{:?}", result);
    }
}

/// The tiles' verdicts are tested where it matters: on the note's
/// person under its key light, tiles are decided both ways, and
/// without the room for the pixels' distance from the tile's centre
/// some verdicts are wrong (so the test above can fail).
#[test]
fn tile_cones_need_their_room() {
    let body = Shape::Cylinder {
        base_m: DVec3::new(0.0, 0.0, 2.5),
        radius_m: 0.25,
        height_m: 1.8,
    };
    let key = DVec3::new(-1.5, 2.8, 0.5);
    let offs: Vec<DVec3> = (0..40)
        .map(|k| {
            let a = k as f64 * 2.399_963;
            let r = ((k as f64 + 0.5) / 40.0).sqrt();
            DVec3::new(r * a.cos(), r * a.sin(), 0.3 * (k as f64 / 40.0 - 0.5))
        })
        .collect();
    let fine = test_surface(false, 200, 100, 0.0);
    let decided = check_tile_cones(body, key, 0.3, &offs, &fine, 1.0).expect("verdicts hold");
    assert!(decided[0] > 0 && decided[1] > 0, "{decided:?}");
    // Tiles half a metre across.
    let coarse = test_surface(false, 48, 24, 0.0);
    assert!(check_tile_cones(body, key, 0.3, &offs, &coarse, 1.0).is_ok());
    let wrong = check_tile_cones(body, key, 0.3, &offs, &coarse, 0.0);
    assert!(wrong.is_err(), "{wrong:?}");
}

#[test]
fn grid_points_are_the_pixel_centres_bit_for_bit() {
    let surface = Surface {
        label: "s".into(),
        centre_m: DVec3::new(0.1, 1.5, 5.0),
        normal: DVec3::new(0.3, 0.1, -1.0).normalize(),
        u: DVec3::X,
        v: DVec3::Y,
        width_m: 6.3,
        height_m: 2.9,
        nx: 37,
        ny: 23,
        reflectance: 1.0,
    };
    let grid = Grid::new(&surface);
    for r in 0..surface.ny {
        for c in 0..surface.nx {
            let (a, b) = (grid.point(r, c), surface.pixel_centre(r, c));
            assert_eq!(
                a.to_array().map(f64::to_bits),
                b.to_array().map(f64::to_bits)
            );
        }
    }
}
