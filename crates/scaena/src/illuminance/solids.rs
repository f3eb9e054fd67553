//! The scene's occluders as a flat list of solids, each with the bounds
//! (bounding sphere, axis-aligned box) that every step of the fast method
//! starts from.
//!
//! **Invariant:** the bounds hold the solid (a sphere's and a cylinder's
//! box and sphere are exact, a box's sphere its circumsphere), so any test
//! against them is conservative. **Tests:** the property tests of
//! `tests.rs` (`shadow_rectangles_are_conservative`,
//! `cone_verdicts_hold_for_every_subsource`), which would fail on bounds
//! that leave part of a solid out.

use crate::occluder::bounding_sphere;
use crate::scene::{Scene, Shape};
use glam::DVec3;

/// An occluding solid with its bounds.
pub(super) struct Solid {
    pub(super) shape: Shape,
    /// Bounding sphere.
    pub(super) centre: DVec3,
    pub(super) radius: f64,
    /// Axis-aligned bounding box.
    pub(super) lo: DVec3,
    pub(super) hi: DVec3,
}

pub(super) fn aabb(shape: &Shape) -> (DVec3, DVec3) {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => (
            centre_m - DVec3::splat(radius_m),
            centre_m + DVec3::splat(radius_m),
        ),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => (
            base_m - DVec3::new(radius_m, 0.0, radius_m),
            base_m + DVec3::new(radius_m, height_m, radius_m),
        ),
        Shape::Box { min_m, max_m } => (min_m, max_m),
    }
}

impl Solid {
    pub(super) fn of(shape: &Shape) -> Solid {
        let (centre, radius) = bounding_sphere(shape);
        let (lo, hi) = aabb(shape);
        Solid {
            shape: *shape,
            centre,
            radius,
            lo,
            hi,
        }
    }
}

pub(super) fn solids_of(scene: &Scene) -> Vec<Solid> {
    scene
        .occluders
        .iter()
        .flat_map(|o| o.shapes.iter())
        .map(Solid::of)
        .collect()
}
