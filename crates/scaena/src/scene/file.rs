//! The scene-file schema (TOML for people, JSON for programs; one schema).
//!
//! These are the *unresolved* wire types: what a person wrote, with optional
//! fields and names. [`super::resolve_scene`] turns them into a
//! [`super::Scene`] or says exactly what is wrong. Unknown fields are errors.
//!
//! # Limits
//! - `label` of a surface, occluder or source, and the scene's `name`: 1 to
//!   [`super::MAX_LABEL_CHARS`] (64) characters, not all spaces, no control
//!   characters; unique among the surfaces, the occluders and the sources.
//!   Surface labels must also give different file names
//!   ([`super::file_stem`]: `a b` and `a_b` are both `a_b`; case is ignored).
//! - `description`: at most [`super::MAX_DESCRIPTION_CHARS`] (4096)
//!   characters.
//! - Other words (`type`, `panel_shape`, `units`, a colour or gel name, an
//!   `ies` path): at most [`super::MAX_WORD_CHARS`] (256) characters.
//! - An IES profile (`ies` file or `ies_data`): at most
//!   [`super::MAX_IES_BYTES`] (4 MiB).
//! - Lists have exactly their length: 3 numbers for a point or direction,
//!   2 for `size_m`, `panel_size_m` and `resolution`.
//! - At most [`super::MAX_ITEMS`] (256) surfaces, occluders and sources.
//!
//! ```toml
//! schema = 1
//! name = "note-a"
//!
//! [settings]
//! epsilon_m2 = 1e-4
//!
//! [[surface]]
//! label = "wall"
//! centre_m = [0.0, 1.5, 5.0]
//! normal = [0.0, 0.0, -1.0]
//! u_axis = [1.0, 0.0, 0.0]
//! size_m = [6.0, 3.0]
//! resolution = [100, 50]
//!
//! [[occluder]]
//! kind = "person"
//! position_m = [0.0, 0.0, 2.5]
//!
//! [[source]]
//! label = "key"
//! type = "soft"
//! position_m = [-1.5, 2.8, 0.5]
//! intensity = 8.0
//! diameter_m = 0.3
//! subsources = 16
//! colour = "warm-white"
//! ```

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// Current schema version of scene files.
pub const SCHEMA_VERSION: u32 = 1;

/// A whole scene file.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Schema version; must be 1.
    pub schema: u32,
    /// 1 to 64 characters; the stem of the output files. Default "scene".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// At most 4096 characters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    #[serde(default)]
    pub settings: SettingsFile,
    /// Receiving surfaces. When absent, the note's wall is used.
    #[serde(default, rename = "surface", skip_serializing_if = "Vec::is_empty")]
    pub surfaces: Vec<SurfaceFile>,
    #[serde(default, rename = "occluder", skip_serializing_if = "Vec::is_empty")]
    pub occluders: Vec<OccluderFile>,
    #[serde(default, rename = "source")]
    pub sources: Vec<SourceFile>,
    /// Task areas (see [`super::task_area`]).
    #[serde(default, rename = "task_area", skip_serializing_if = "Vec::is_empty")]
    pub task_areas: Vec<super::TaskAreaFile>,
    /// Overrides of analysis thresholds (see `analysis::Criteria`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis: Option<crate::analysis::Criteria>,
    /// Cameras: the stage as the audience sees it (see [`crate::view`]).
    #[serde(default, rename = "camera", skip_serializing_if = "Vec::is_empty")]
    pub cameras: Vec<CameraFile>,
    /// Keyframes: what moves over time (see [`crate::view::keyframe`]).
    #[serde(default, rename = "keyframe", skip_serializing_if = "Vec::is_empty")]
    pub keyframes: Vec<crate::view::keyframe::KeyframeFile>,
    /// Sources whose aim follows an occluder (see [`crate::view::keyframe`]).
    #[serde(default, rename = "follow", skip_serializing_if = "Vec::is_empty")]
    pub follows: Vec<crate::view::keyframe::FollowFile>,
}

/// `[settings]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SettingsFile {
    /// ε of r² + ε, m². Default 1e-4 m² (1 cm²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon_m2: Option<f64>,
    /// "relative" (default) or "photometric".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    /// Exposure before tonemapping. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exposure: Option<f64>,
    /// A homogeneous participating medium (haze, fog) for the audience
    /// view (see [`crate::view`]). Default: none (clear air).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub medium: Option<MediumFile>,
}

/// `[[camera]]`: a pinhole camera for the audience view.
///
/// ```toml
/// [[camera]]
/// label = "stalls"
/// position_m = [0.0, 1.2, -6.0]
/// look_at_m = [0.0, 1.4, 5.0]
/// fov_deg = 35.0          # vertical field of view
/// resolution = [640, 360] # columns, rows
/// ```
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Where the camera's pinhole is, m.
    #[serde(deserialize_with = "exact::array")]
    pub position_m: [f64; 3],
    /// The point at the centre of the image, m.
    #[serde(deserialize_with = "exact::array")]
    pub look_at_m: [f64; 3],
    /// Vertical field of view, degrees (more than 0, less than 180).
    pub fov_deg: f64,
    /// Pixels across and down.
    #[serde(deserialize_with = "exact::array")]
    pub resolution: [u64; 2],
}

/// `[settings] medium = { scattering_per_m, absorption_per_m, anisotropy }`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MediumFile {
    /// Scattering coefficient σ_s, 1/m.
    pub scattering_per_m: f64,
    /// Absorption coefficient σ_a, 1/m. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub absorption_per_m: Option<f64>,
    /// Henyey–Greenstein g, −0.99..0.99 (0 = isotropic). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anisotropy: Option<f64>,
    /// Quadrature nodes per source along each camera ray. Default 64.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<u64>,
}

/// `[[surface]]`: a receiving rectangle.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    #[serde(deserialize_with = "exact::array")]
    pub centre_m: [f64; 3],
    /// Normal towards the stage (need not be unit length).
    #[serde(deserialize_with = "exact::array")]
    pub normal: [f64; 3],
    /// Direction of increasing column. Default: +x, or +z when the normal
    /// is along x.
    #[serde(
        default,
        deserialize_with = "exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub u_axis: Option<[f64; 3]>,
    /// Width (along u) and height (along v), metres.
    #[serde(deserialize_with = "exact::array")]
    pub size_m: [f64; 2],
    /// Pixels along u and along v.
    #[serde(deserialize_with = "exact::array")]
    pub resolution: [u64; 2],
    /// Diffuse reflectance 0..1. Default 1 (the note's ideal white wall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reflectance: Option<f64>,
    /// A translucent (rear-projection) screen: the fraction 0..1 of the
    /// light it lets through, diffused as a Lambertian emitter on its far
    /// side (reflectance + transmittance at most 1). Default 0 (opaque).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmittance: Option<f64>,
}

/// `[[occluder]]`, tagged by `kind`.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum OccluderFile {
    /// The note's person: a closed cylinder (r 0.25 m, h 1.80 m) standing on
    /// the floor plus a head sphere (r 0.12 m, centre 0.10 m below the top).
    Person {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        label: Option<String>,
        /// Where the person stands (feet, centre of the body cylinder).
        position_m: [f64; 3],
        /// Height of the body cylinder, m. Default 1.80.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        height_m: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        body_radius_m: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        head_radius_m: Option<f64>,
        /// Diffuse reflectance 0..1 of its surface in the audience view.
        /// Default 0.5.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reflectance: Option<f64>,
    },
    /// Vertical closed cylinder.
    Cylinder {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        label: Option<String>,
        base_m: [f64; 3],
        radius_m: f64,
        height_m: f64,
        /// Diffuse reflectance 0..1 of its surface in the audience view.
        /// Default 0.5.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reflectance: Option<f64>,
    },
    Sphere {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        label: Option<String>,
        centre_m: [f64; 3],
        radius_m: f64,
        /// Diffuse reflectance 0..1 of its surface in the audience view.
        /// Default 0.5.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reflectance: Option<f64>,
    },
    /// Axis-aligned box (a prop, a flat, a riser).
    Box {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        label: Option<String>,
        min_m: [f64; 3],
        max_m: [f64; 3],
        /// Diffuse reflectance 0..1 of its surface in the audience view.
        /// Default 0.5.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reflectance: Option<f64>,
    },
}

/// `[[source]]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SourceFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// "point" (default), "soft" (the note's disc facing each point),
    /// "panel" (soft box of fixed orientation) or "spot" (a point with a
    /// beam).
    #[serde(default, rename = "type", skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    #[serde(deserialize_with = "exact::array")]
    pub position_m: [f64; 3],
    /// I₀, "rel." or cd (per `settings.units`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<f64>,
    /// Luminous flux of a spot, lm; sets I₀ so that the flux is conserved
    /// when the beam angle changes (photometric units only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flux_lm: Option<f64>,
    #[serde(default, alias = "color", skip_serializing_if = "Option::is_none")]
    pub colour: Option<ColourSpec>,
    /// A gel: a name (see `scaena gels`) or a linear RGB transmission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gel: Option<GelSpec>,
    /// Diameter of a soft source (type "soft"), metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Width and height of a panel, metres (type "panel").
    #[serde(
        default,
        deserialize_with = "exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub panel_size_m: Option<[f64; 2]>,
    /// "rect" (default) or "disc" (diameter = first size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panel_shape: Option<String>,
    /// Number of sub-sources of a soft source or panel. Default 16.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subsources: Option<u64>,
    /// How a soft source's visibility is computed: "note" (the default:
    /// the note's sub-sources, `subsources` of them, default 16) or
    /// "converged" (a soft disc only: the visible fraction of the disc,
    /// converged; no `subsources`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<String>,
    /// Point the source (or the panel) at this target.
    #[serde(
        default,
        deserialize_with = "exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub aim_at_m: Option<[f64; 3]>,
    /// Pan in degrees: 0 = towards +z (upstage), positive towards +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pan_deg: Option<f64>,
    /// Tilt in degrees below the horizontal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_deg: Option<f64>,
    /// Full angle where the intensity is 50 % of the peak (GDTF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beam_angle_deg: Option<f64>,
    /// Full angle where the intensity is 10 % of the peak (GDTF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field_angle_deg: Option<f64>,
    /// Path of an IES LM-63 file (relative to the scene file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ies: Option<String>,
    /// An IES LM-63 file's text, inline (for programs and the Lab page).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ies_data: Option<String>,
    /// Factor on an IES file's candela values. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ies_multiplier: Option<f64>,
    /// Default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enabled: Option<bool>,
    // The photometric frame (IES/EULUMDAT profiles and panels): which way
    // C0 (a panel's height) points around the aim. See docs/STAGES.md,
    // "The photometric frame".
    /// Turn of the photometric frame about the aim, degrees (−360 to 360):
    /// positive counter-clockwise seen from behind the fixture looking
    /// along its aim (the sense C counts in), from the default frame (C0
    /// = +y for horizontal aims, +z straight down, continuous for every
    /// aim but straight at the audience, −z). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_deg: Option<f64>,
    /// Instead of `roll_deg`: the direction C0 (a panel's height) points
    /// towards, projected across the aim (e.g. `[0, 1, 0]`: world up).
    /// Must be at least 1° away from the aim's line.
    #[serde(
        default,
        deserialize_with = "exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub c0_towards: Option<[f64; 3]>,
}

/// Every field an `[[occluder]]` may have, read directly (not through
/// serde's buffering of tagged enums) so that an error in a value keeps
/// the value's own line and column.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OccluderFields {
    kind: String,
    #[serde(default)]
    label: Option<String>,
    #[serde(default, deserialize_with = "exact::option")]
    position_m: Option<[f64; 3]>,
    #[serde(default)]
    height_m: Option<f64>,
    #[serde(default)]
    body_radius_m: Option<f64>,
    #[serde(default)]
    head_radius_m: Option<f64>,
    #[serde(default, deserialize_with = "exact::option")]
    base_m: Option<[f64; 3]>,
    #[serde(default)]
    radius_m: Option<f64>,
    #[serde(default, deserialize_with = "exact::option")]
    centre_m: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    min_m: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::option")]
    max_m: Option<[f64; 3]>,
    #[serde(default)]
    reflectance: Option<f64>,
}

impl<'de> Deserialize<'de> for OccluderFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let o = OccluderFields::deserialize(d)?;
        let fields: &[(&str, bool)] = &[
            ("position_m", o.position_m.is_some()),
            ("height_m", o.height_m.is_some()),
            ("body_radius_m", o.body_radius_m.is_some()),
            ("head_radius_m", o.head_radius_m.is_some()),
            ("base_m", o.base_m.is_some()),
            ("radius_m", o.radius_m.is_some()),
            ("centre_m", o.centre_m.is_some()),
            ("min_m", o.min_m.is_some()),
            ("max_m", o.max_m.is_some()),
        ];
        let allowed: &[&str] = match o.kind.as_str() {
            "person" => &["position_m", "height_m", "body_radius_m", "head_radius_m"],
            "cylinder" => &["base_m", "radius_m", "height_m"],
            "sphere" => &["centre_m", "radius_m"],
            "box" => &["min_m", "max_m"],
            other => {
                return Err(de::Error::custom(format!(
                    "unknown kind {}; allowed: person, cylinder, sphere, box",
                    super::quoted(other)
                )));
            }
        };
        if let Some((f, _)) = fields
            .iter()
            .find(|(f, given)| *given && !allowed.contains(f))
        {
            return Err(de::Error::custom(format!(
                "a {} has no field {f}; its fields: label, {}, reflectance",
                o.kind,
                allowed.join(", ")
            )));
        }
        let need = |v: Option<[f64; 3]>, f: &str| {
            v.ok_or_else(|| de::Error::custom(format!("a {} needs the field {f}", o.kind)))
        };
        let need_f = |v: Option<f64>, f: &str| {
            v.ok_or_else(|| de::Error::custom(format!("a {} needs the field {f}", o.kind)))
        };
        let label = o.label.clone();
        let reflectance = o.reflectance;
        Ok(match o.kind.as_str() {
            "person" => OccluderFile::Person {
                label,
                position_m: need(o.position_m, "position_m")?,
                height_m: o.height_m,
                body_radius_m: o.body_radius_m,
                head_radius_m: o.head_radius_m,
                reflectance,
            },
            "cylinder" => OccluderFile::Cylinder {
                label,
                base_m: need(o.base_m, "base_m")?,
                radius_m: need_f(o.radius_m, "radius_m")?,
                height_m: need_f(o.height_m, "height_m")?,
                reflectance,
            },
            "sphere" => OccluderFile::Sphere {
                label,
                centre_m: need(o.centre_m, "centre_m")?,
                radius_m: need_f(o.radius_m, "radius_m")?,
                reflectance,
            },
            _ => OccluderFile::Box {
                label,
                min_m: need(o.min_m, "min_m")?,
                max_m: need(o.max_m, "max_m")?,
                reflectance,
            },
        })
    }
}

/// Lists of a fixed length, refused when shorter or longer (TOML's reader
/// would let a longer one through), with a message in plain words.
pub(crate) mod exact {
    use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
    use std::fmt;
    use std::marker::PhantomData;

    /// What the elements are called in messages.
    pub(crate) trait Noun: Copy + Default {
        const NOUN: &'static str;
    }
    impl Noun for f64 {
        const NOUN: &'static str = "numbers";
    }
    impl Noun for u64 {
        const NOUN: &'static str = "whole numbers";
    }

    struct Exact<T, const N: usize>([T; N]);

    impl<'de, T: Deserialize<'de> + Noun, const N: usize> Deserialize<'de> for Exact<T, N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V<T, const N: usize>(PhantomData<T>);
            impl<'de, T: Deserialize<'de> + Noun, const N: usize> Visitor<'de> for V<T, N> {
                type Value = Exact<T, N>;
                fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                    write!(f, "a list of {N} {}", T::NOUN)
                }
                fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                    let mut out = [T::default(); N];
                    for (n, slot) in out.iter_mut().enumerate() {
                        *slot = seq.next_element::<T>()?.ok_or_else(|| {
                            de::Error::custom(format!("needs {N} {}, got {n}", T::NOUN))
                        })?;
                    }
                    let mut extra = 0usize;
                    while seq.next_element::<IgnoredAny>()?.is_some() {
                        extra += 1;
                    }
                    if extra > 0 {
                        return Err(de::Error::custom(format!(
                            "needs {N} {}, got {}",
                            T::NOUN,
                            N + extra
                        )));
                    }
                    Ok(Exact(out))
                }
            }
            d.deserialize_seq(V(PhantomData))
        }
    }

    pub(crate) fn array<'de, D: Deserializer<'de>, T: Deserialize<'de> + Noun, const N: usize>(
        d: D,
    ) -> Result<[T; N], D::Error> {
        Exact::<T, N>::deserialize(d).map(|e| e.0)
    }

    pub(crate) fn option<'de, D: Deserializer<'de>, T: Deserialize<'de> + Noun, const N: usize>(
        d: D,
    ) -> Result<Option<[T; N]>, D::Error> {
        Option::<Exact<T, N>>::deserialize(d).map(|o| o.map(|e| e.0))
    }
}

/// A colour as written in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub enum ColourSpec {
    /// A name ("warm-white", "red", ...) or "#rrggbb" (sRGB-encoded).
    Name(String),
    /// Linear RGB weights.
    Rgb([f64; 3]),
    /// A black body at this temperature, kelvin.
    Temperature(f64),
}

/// A gel as written in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub enum GelSpec {
    Name(String),
    Transmission([f64; 3]),
}

impl Serialize for ColourSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            ColourSpec::Name(n) => s.serialize_str(n),
            ColourSpec::Rgb(c) => c.serialize(s),
            ColourSpec::Temperature(k) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("cct_k", k)?;
                m.end()
            }
        }
    }
}

impl Serialize for GelSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            GelSpec::Name(n) => s.serialize_str(n),
            GelSpec::Transmission(c) => c.serialize(s),
        }
    }
}

fn read_triple<'de, A: SeqAccess<'de>>(mut seq: A, what: &str) -> Result<[f64; 3], A::Error> {
    let mut out = [0.0; 3];
    for (i, slot) in out.iter_mut().enumerate() {
        *slot = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::custom(format!("{what} needs 3 numbers, found {i}")))?;
    }
    if seq.next_element::<de::IgnoredAny>()?.is_some() {
        return Err(de::Error::custom(format!("{what} needs exactly 3 numbers")));
    }
    Ok(out)
}

impl<'de> Deserialize<'de> for ColourSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ColourSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a colour: a name such as \"warm-white\", \"#rrggbb\", \
                     linear [r, g, b], or { cct_k = 3200 }",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ColourSpec, E> {
                Ok(ColourSpec::Name(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ColourSpec, A::Error> {
                read_triple(seq, "colour").map(ColourSpec::Rgb)
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ColourSpec, A::Error> {
                let mut k = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key == "cct_k" {
                        k = Some(map.next_value::<f64>()?);
                    } else {
                        return Err(de::Error::unknown_field(&key, &["cct_k"]));
                    }
                }
                k.map(ColourSpec::Temperature)
                    .ok_or_else(|| de::Error::missing_field("cct_k"))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for GelSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = GelSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a gel: a name such as \"CTB\" or a linear [r, g, b] transmission")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<GelSpec, E> {
                Ok(GelSpec::Name(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<GelSpec, A::Error> {
                read_triple(seq, "gel transmission").map(GelSpec::Transmission)
            }
        }
        d.deserialize_any(V)
    }
}

impl SceneFile {
    /// Apply the command line's `--size WxH` (to the first surface; the
    /// others scale by the same factors, at least 1 pixel) and
    /// `--subsources N` (to every soft source and panel). Values are
    /// validated afterwards like any other.
    pub fn apply_overrides(&mut self, size: Option<(u64, u64)>, subsources: Option<u64>) {
        if let Some((w, h)) = size {
            if self.surfaces.is_empty() {
                self.surfaces.push(super::resolve::note_wall_file());
            }
            let [w0, h0] = self.surfaces[0].resolution;
            let (fx, fy) = (w as f64 / w0.max(1) as f64, h as f64 / h0.max(1) as f64);
            for (i, s) in self.surfaces.iter_mut().enumerate() {
                s.resolution = if i == 0 {
                    [w, h]
                } else {
                    let [a, b] = s.resolution;
                    [
                        ((a as f64 * fx).round() as u64).max(1),
                        ((b as f64 * fy).round() as u64).max(1),
                    ]
                };
            }
        }
        if let Some(n) = subsources {
            for s in &mut self.sources {
                if matches!(s.kind.as_deref(), Some("soft") | Some("panel")) {
                    s.subsources = Some(n);
                    s.sampling = Some("note".into());
                }
            }
        }
    }
}
