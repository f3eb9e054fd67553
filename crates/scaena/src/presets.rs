//! Built-in scenes, usable wherever a scene file is. Each preset is the
//! text of a scene file shipped in `scenes/`, so the two never drift apart.

use crate::error::SceneError;
use crate::scene::{NoFiles, Scene, parse_toml, resolve_scene};

/// A built-in scene.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    pub name: &'static str,
    pub summary: &'static str,
    /// The scene file (TOML).
    pub toml: &'static str,
}

/// Every preset.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "note-a",
        summary: "the note's scenario A: one point source",
        toml: include_str!("../../../scenes/note_a.toml"),
    },
    Preset {
        name: "note-b",
        summary: "the note's scenario B: key, fill and back light",
        toml: include_str!("../../../scenes/note_b.toml"),
    },
    Preset {
        name: "note-c",
        summary: "the note's scenario C: red, green and blue sources",
        toml: include_str!("../../../scenes/note_c.toml"),
    },
    Preset {
        name: "note-a-floor",
        summary: "scenario A with the stage floor as a second surface",
        toml: include_str!("../../../scenes/note_a_floor.toml"),
    },
    Preset {
        name: "followspot",
        summary: "a follow-spot (lumens, beam/field angles) on a performer, blue wash",
        toml: include_str!("../../../scenes/followspot.toml"),
    },
    Preset {
        name: "cross-light",
        summary: "warm/cold cross-light with coloured shadows and a riser",
        toml: include_str!("../../../scenes/cross_light.toml"),
    },
];

/// The preset called `name`.
#[must_use]
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// Resolve a preset into a scene.
///
/// # Errors
/// Only if the shipped file were broken (a test makes sure it is not).
pub fn load(p: &Preset) -> Result<Scene, SceneError> {
    resolve_scene(&parse_toml(p.toml)?, &NoFiles)
}

/// Names of all presets, comma separated (for messages).
#[must_use]
pub fn names() -> String {
    PRESETS
        .iter()
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}
