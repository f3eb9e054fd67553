//! The resolved scene: everything the physics needs, in SI units, validated.
//!
//! A [`Scene`] is built by [`resolve_scene`] (from TOML or JSON via [`parse_toml`] / [`parse_json`])
//! or by a preset. Every value in it is finite and within its documented
//! range, so the physics never has to check its input again.
//!
//! # Conventions
//! - Metres, right-handed, **y up**, the floor at y = 0; the audience looks
//!   towards +z, the note's projection wall is the plane z = 5 m.
//! - A receiving surface is a rectangle with a centre, a unit normal pointing
//!   towards the stage, and a unit `u` axis in its plane; `v = u × normal`.
//!   For the note's wall (normal −z, u = +x) this gives v = +y.
//! - Pixel (row, col) has its centre at
//!   `centre + (−w/2 + (col + ½)·w/nx)·u + (h/2 − (row + ½)·h/ny)·v`:
//!   row 0 is the top of the window (largest v), column 0 its smallest u.

pub mod file;
pub(crate) mod resolve;
mod spans;
pub mod task_area;
mod warnings;

pub use file::SceneFile;
pub use resolve::{
    FileLoader, MAX_DESCRIPTION_CHARS, MAX_IES_BYTES, MAX_LABEL_CHARS, MAX_WORD_CHARS, NoFiles,
    decode_text, note_wall_file, num, parse_json, parse_toml, quoted, resolve_scene,
};
pub use spans::{Format, Spans, plain};
pub use task_area::{TaskArea, TaskAreaFile};
pub use warnings::{MAX_SHADOW_CHECKS, SceneWarning, WarningKind, warnings};

use crate::colour::Rgb;
use crate::photometry::beam::BeamProfile;
use crate::photometry::ies::IesProfile;
use glam::DVec3;
use std::sync::Arc;

/// Largest number of pixels on one receiving surface (4096 × 4096).
pub const MAX_PIXELS_PER_SURFACE: usize = 4096 * 4096;
/// Largest number of pixels over all surfaces of a scene.
pub const MAX_PIXELS_TOTAL: usize = 4096 * 4096;
/// Largest number of sub-sources of one extended source.
pub const MAX_SUBSOURCES: usize = 4096;
/// Largest number of sources, occluders or surfaces in a scene.
pub const MAX_ITEMS: usize = 256;
/// Largest number of stored per-source values (pixels × enabled sources over
/// all surfaces): each costs 8 bytes, so this bounds the render at 512 MiB.
pub const MAX_LAYER_PIXELS: usize = 64 << 20;
/// Largest estimated number of segment-versus-solid tests of a render
/// (pixels × sub-sources × solids, summed over sources): about ten minutes
/// on two cores.
pub const MAX_WORK: f64 = 2.0e11;
/// Largest coordinate magnitude accepted, in metres.
pub const MAX_COORDINATE_M: f64 = 1.0e4;

/// What the numbers mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// The note's relative units: intensity "rel.", illuminance "rel.".
    Relative,
    /// Intensity in candela, illuminance in lux, luminance in cd/m².
    Photometric,
}

impl Units {
    /// Unit label of illuminance.
    #[must_use]
    pub fn illuminance_label(self) -> &'static str {
        match self {
            Units::Relative => "rel.",
            Units::Photometric => "lx",
        }
    }
    /// Unit label of intensity.
    #[must_use]
    pub fn intensity_label(self) -> &'static str {
        match self {
            Units::Relative => "rel.",
            Units::Photometric => "cd",
        }
    }
}

/// Scene-wide settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// ε in E = I cos θ / (r² + ε), in m². Stabilises the inverse-square law
    /// when a receiving point comes very close to a source (note §8).
    pub epsilon_m2: f64,
    /// Relative or photometric units.
    pub units: Units,
    /// Exposure factor applied before Reinhard tonemapping (display only).
    pub exposure: f64,
}

/// A rectangular receiving surface (the projection wall, the floor, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    pub label: String,
    pub centre_m: DVec3,
    /// Unit normal, facing the stage (the side that receives light).
    pub normal: DVec3,
    /// Unit axis along which the column index grows.
    pub u: DVec3,
    /// Unit axis along which the row index *falls* (row 0 is at +v).
    pub v: DVec3,
    pub width_m: f64,
    pub height_m: f64,
    pub nx: usize,
    pub ny: usize,
    /// Diffuse reflectance ρ in [0, 1]: luminance L = ρ E / π.
    pub reflectance: f64,
}

impl Surface {
    /// Centre of pixel (row, col), in metres. See the module docs.
    #[must_use]
    pub fn pixel_centre(&self, row: usize, col: usize) -> DVec3 {
        let (a, b) = self.pixel_uv(row, col);
        self.centre_m + a * self.u + b * self.v
    }

    /// In-plane coordinates (along u, along v) of pixel (row, col), metres,
    /// relative to the surface centre.
    #[must_use]
    pub fn pixel_uv(&self, row: usize, col: usize) -> (f64, f64) {
        let a = -self.width_m / 2.0 + (col as f64 + 0.5) * self.width_m / self.nx as f64;
        let b = self.height_m / 2.0 - (row as f64 + 0.5) * self.height_m / self.ny as f64;
        (a, b)
    }

    /// Pixel pitch along u and v, metres.
    #[must_use]
    pub fn pitch_m(&self) -> (f64, f64) {
        (
            self.width_m / self.nx as f64,
            self.height_m / self.ny as f64,
        )
    }

    /// Area of one pixel, m².
    #[must_use]
    pub fn pixel_area_m2(&self) -> f64 {
        let (a, b) = self.pitch_m();
        a * b
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixel_count(&self) -> usize {
        self.nx * self.ny
    }

    /// Signed distance of a point from the surface plane (positive on the
    /// lit side).
    #[must_use]
    pub fn signed_distance_m(&self, p: DVec3) -> f64 {
        (p - self.centre_m).dot(self.normal)
    }

    /// Express a world point in this surface's (u, v) coordinates relative to
    /// its centre (the point is projected onto the plane).
    #[must_use]
    pub fn to_uv(&self, p: DVec3) -> (f64, f64) {
        let d = p - self.centre_m;
        (d.dot(self.u), d.dot(self.v))
    }

    /// World coordinates of the point (a, b) in the plane.
    #[must_use]
    pub fn from_uv(&self, a: f64, b: f64) -> DVec3 {
        self.centre_m + a * self.u + b * self.v
    }
}

/// The file-name form of a label or scene name: ASCII letters, digits, `-`
/// and `_` are kept, every other character becomes `_`. `scaena render`
/// names its outputs `{file_stem(name)}_{file_stem(surface label)}.png`
/// (and `.npy`, `.csv`), `{file_stem(name)}_results.json` and
/// `{file_stem(name)}.svg`; [`resolve_scene`] refuses surfaces whose
/// labels give the same file name. With labels and names of at most
/// [`MAX_LABEL_CHARS`] characters, every file name is at most 150 bytes.
#[must_use]
pub fn file_stem(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Names of the world axes, by index.
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// The world axis (index 0, 1, 2 for x, y, z) a unit vector runs along, with
/// its sign, or `None` if it runs along none of them.
#[must_use]
pub fn world_axis(a: DVec3) -> Option<(usize, f64)> {
    (0..3)
        .find(|&k| (a[k].abs() - 1.0).abs() < 1e-9)
        .map(|k| (k, a[k].signum()))
}

/// A solid that blocks light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Vertical cylinder (axis along +y) closed at both ends.
    Cylinder {
        base_m: DVec3,
        radius_m: f64,
        height_m: f64,
    },
    /// Sphere.
    Sphere { centre_m: DVec3, radius_m: f64 },
    /// Axis-aligned box.
    Box { min_m: DVec3, max_m: DVec3 },
}

/// An occluder: one or more solids under one label (a person is a cylinder
/// and a head sphere).
#[derive(Debug, Clone, PartialEq)]
pub struct Occluder {
    pub label: String,
    /// What the scene file called it ("person", "cylinder", ...).
    pub kind: String,
    pub shapes: Vec<Shape>,
    /// Diffuse reflectance ρ in [0, 1] of its surface in the audience view
    /// ([`crate::view`]): radiance L = ρ E / π.
    pub reflectance: f64,
}

/// How the light leaves a source: its size and shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Emitter {
    /// Ideal point source (the note's M1).
    Point,
    /// The note's soft box (M2): a disc of the given diameter, turned for
    /// each receiving point to face it, sampled by `subsources` points.
    /// Shading uses the centre; visibility is the mean over sub-sources.
    SoftDisc { diameter_m: f64, subsources: usize },
    /// A soft box with a fixed orientation: a Lambertian rectangle of
    /// `width_m` × `height_m` (or a disc when `disc` is set, diameter =
    /// width) facing `normal`. Each sub-source emits (I/N)·cos α where α is
    /// the angle from the panel normal; nothing behind the panel.
    Panel {
        normal: DVec3,
        up: DVec3,
        width_m: f64,
        height_m: f64,
        disc: bool,
        subsources: usize,
    },
}

impl Emitter {
    /// Number of sample points used for visibility.
    #[must_use]
    pub fn subsources(&self) -> usize {
        match self {
            Emitter::Point => 1,
            Emitter::SoftDisc { subsources, .. } | Emitter::Panel { subsources, .. } => *subsources,
        }
    }
    /// Radius of a sphere around the source centre that holds every
    /// sub-source, metres.
    #[must_use]
    pub fn bounding_radius_m(&self) -> f64 {
        match self {
            Emitter::Point => 0.0,
            Emitter::SoftDisc { diameter_m, .. } => diameter_m / 2.0,
            Emitter::Panel {
                width_m,
                height_m,
                disc,
                ..
            } => {
                if *disc {
                    width_m / 2.0
                } else {
                    0.5 * (width_m * width_m + height_m * height_m).sqrt()
                }
            }
        }
    }
    /// The emitter's point farthest along the unit direction `dir`, as an
    /// offset from its centre: a panel by its fixed axes (a rectangle's
    /// corner, a disc's rim), a soft disc turned to face along the unit
    /// `facing` (it turns to face each receiving point). `None` for a point
    /// source, and where `dir` lies along a disc's normal (no rim point is
    /// farther than another).
    #[must_use]
    pub fn farthest_along(&self, dir: DVec3, facing: DVec3) -> Option<DVec3> {
        let rim = |normal: DVec3, radius: f64| {
            (dir - dir.dot(normal) * normal)
                .try_normalize()
                .map(|along| along * radius)
        };
        match self {
            Emitter::Point => None,
            Emitter::SoftDisc { diameter_m, .. } => rim(facing, diameter_m / 2.0),
            Emitter::Panel {
                normal,
                up,
                width_m,
                height_m,
                disc,
                ..
            } => {
                if *disc {
                    rim(*normal, width_m / 2.0)
                } else {
                    let width_axis = normal.cross(*up).try_normalize()?;
                    let half =
                        |axis: DVec3, size: f64| axis * (0.5 * size * dir.dot(axis).signum());
                    Some(half(width_axis, *width_m) + half(*up, *height_m))
                }
            }
        }
    }
    /// How far the emitter reaches from its centre along the unit
    /// direction `dir`, metres: a panel by its fixed axes (0 along its own
    /// normal), a soft disc by its radius (it turns to face each receiving
    /// point, so it may reach that far along any direction).
    #[must_use]
    pub fn reach_along_m(&self, dir: DVec3) -> f64 {
        match self {
            Emitter::SoftDisc { diameter_m, .. } => diameter_m / 2.0,
            _ => self
                .farthest_along(dir, DVec3::ZERO)
                .map_or(0.0, |offset| offset.dot(dir)),
        }
        .min(self.bounding_radius_m())
    }
    /// Short name of the type, as in scene files.
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match self {
            Emitter::Point => "point",
            Emitter::SoftDisc { .. } => "soft",
            Emitter::Panel { .. } => "panel",
        }
    }
}

/// How intensity varies with direction.
#[derive(Debug, Clone)]
pub enum Distribution {
    /// Same intensity in every direction (the note's sources).
    Isotropic,
    /// A spotlight aimed along `aim` with a GDTF beam/field profile.
    Spot { aim: DVec3, beam: BeamProfile },
    /// An IES LM-63 photometric profile; its photometric axis (γ = 0) is
    /// aligned with `aim`, its C = 0 half-plane contains `up`. `peak_cd` is
    /// the profile's own peak; the source's intensity is that peak times
    /// its `ies_multiplier`.
    Ies {
        aim: DVec3,
        up: DVec3,
        profile: Arc<IesProfile>,
        peak_cd: f64,
    },
}

impl PartialEq for Distribution {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Distribution::Isotropic, Distribution::Isotropic) => true,
            (Distribution::Spot { aim: a, beam: b }, Distribution::Spot { aim: c, beam: d }) => {
                a == c && b == d
            }
            (
                Distribution::Ies {
                    aim: a,
                    up: b,
                    profile: p,
                    ..
                },
                Distribution::Ies {
                    aim: c,
                    up: d,
                    profile: q,
                    ..
                },
            ) => a == c && b == d && Arc::ptr_eq(p, q),
            _ => false,
        }
    }
}

/// A light source.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub label: String,
    pub position_m: DVec3,
    /// Peak (on-axis) intensity I₀: "rel." or cd, see [`Settings::units`].
    /// For a spot or IES source this is the on-axis value.
    pub intensity: f64,
    /// Linear sRGB weights applied per channel, gel included. In
    /// photometric units it is normalised to luminance Y = 1 before the
    /// gel, so that the luminance of the result is in lux.
    pub colour: Rgb,
    /// How the colour was specified (for reports).
    pub colour_description: String,
    /// The colour temperature, K, when the colour is given as one
    /// (`colour = { cct_k = … }`).
    pub colour_temperature_k: Option<f64>,
    pub emitter: Emitter,
    pub distribution: Distribution,
    pub enabled: bool,
    /// How a soft disc's or a rectangular panel's visibility is computed
    /// (point sources and disc-shaped panels: always [`Sampling::Note`]).
    pub sampling: Sampling,
}

/// How the visibility of a soft source is computed (`sampling` in the
/// scene file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sampling {
    /// The note's method (M2): the mean over the emitter's `subsources`
    /// sub-sources (`sampling = "note"`, the default).
    #[default]
    Note,
    /// The limit of the sub-source mean (`sampling = "converged"`): a soft
    /// disc's visible fraction, in closed form where the solids allow it
    /// and integrated along chords elsewhere, within 10⁻³
    /// (`illuminance/exact.rs`); a rectangular panel's light in closed form
    /// (Lambert's polygon formula) and its visible part along chords
    /// (`illuminance/panel.rs`).
    Converged,
}

/// Thresholds of the analysis; see [`crate::analysis`]. Part of the scene so
/// that a scene file can change them.
pub use crate::analysis::Criteria;

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub name: String,
    pub description: String,
    pub settings: Settings,
    pub surfaces: Vec<Surface>,
    pub occluders: Vec<Occluder>,
    pub sources: Vec<Source>,
    pub criteria: Criteria,
    /// Named rectangles on the surfaces with their own figures.
    pub task_areas: Vec<TaskArea>,
    /// Cameras of the audience view ([`crate::view`]).
    pub cameras: Vec<crate::view::Camera>,
    /// The participating medium (haze) of the audience view, if any.
    pub medium: Option<crate::view::Medium>,
    /// Per surface (same order as [`Scene::surfaces`]), the fraction of
    /// its light a translucent screen lets through to its far side, where
    /// it leaves as from a Lambertian emitter (0: opaque). See
    /// [`crate::view`].
    pub transmittance: Vec<f64>,
}

impl Source {
    /// The type as a scene file names it: "point", "soft", "panel", or
    /// "spot" (a point with a beam) and "ies" (a point with an IES profile).
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match (&self.emitter, &self.distribution) {
            (Emitter::Point, Distribution::Spot { .. }) => "spot",
            (Emitter::Point, Distribution::Ies { .. }) => "ies",
            (e, _) => e.type_name(),
        }
    }

    /// The aim direction of a spot, IES source or panel (unit vector).
    #[must_use]
    pub fn aim(&self) -> Option<DVec3> {
        match (&self.emitter, &self.distribution) {
            (_, Distribution::Spot { aim, .. }) | (_, Distribution::Ies { aim, .. }) => Some(*aim),
            (Emitter::Panel { normal, .. }, _) => Some(*normal),
            _ => None,
        }
    }
}

impl Scene {
    /// The enabled sources, with their index in [`Scene::sources`].
    pub fn enabled_sources(&self) -> impl Iterator<Item = (usize, &Source)> {
        self.sources.iter().enumerate().filter(|(_, s)| s.enabled)
    }
}
