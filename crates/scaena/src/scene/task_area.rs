//! Task areas: named rectangles on a receiving surface with their own
//! illuminance figures (EN 12464-1's task area and its immediate
//! surrounding), next to the whole surface's.
//!
//! ```toml
//! [[task_area]]
//! label = "downstage centre"
//! surface = "floor"           # a surface's label
//! centre_uv_m = [0.0, -1.0]   # in the surface's (u, v) from its centre, or
//! # centre_m = [0.0, 0.0, 1.5] # a world point on the surface
//! size_m = [2.0, 1.5]         # along u, along v
//! surrounding_m = 0.5         # width of the surrounding band (default 0.5; 0 = none)
//! ```

use super::Surface;
use crate::SceneError;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A task area as written in a scene file.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TaskAreaFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Label of the surface the area lies on.
    pub surface: String,
    /// Centre in the surface's (u, v) coordinates from its centre, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_uv_m: Option<[f64; 2]>,
    /// Centre as a world point on the surface (within 1 cm of its plane), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_m: Option<[f64; 3]>,
    /// Size along u and along v, m.
    pub size_m: [f64; 2],
    /// Width of the surrounding band, m (EN 12464-1: at least 0.5 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surrounding_m: Option<f64>,
}

/// A resolved task area.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskArea {
    pub label: String,
    /// Index in [`super::Scene::surfaces`].
    pub surface: usize,
    /// Centre in the surface's (u, v) coordinates from its centre, m.
    pub centre_uv_m: [f64; 2],
    /// Size along u and along v, m.
    pub size_m: [f64; 2],
    /// Width of the surrounding band, m (0: none).
    pub surrounding_m: f64,
}

impl TaskArea {
    /// Whether the point (a, b) in the surface's (u, v) coordinates lies in
    /// the area grown by `grow` on every side.
    #[must_use]
    pub fn holds(&self, a: f64, b: f64, grow: f64) -> bool {
        (a - self.centre_uv_m[0]).abs() <= self.size_m[0] / 2.0 + grow
            && (b - self.centre_uv_m[1]).abs() <= self.size_m[1] / 2.0 + grow
    }
}

/// The most task areas a scene may have.
pub const MAX_TASK_AREAS: usize = 256;

/// Resolves the scene file's task areas against its resolved surfaces.
pub(super) fn resolve_all(
    files: &[TaskAreaFile],
    surfaces: &[Surface],
) -> Result<Vec<TaskArea>, SceneError> {
    if files.len() > MAX_TASK_AREAS {
        return Err(SceneError::field(
            "task_area",
            format!("at most {MAX_TASK_AREAS} of them, got {}", files.len()),
        ));
    }
    files
        .iter()
        .enumerate()
        .map(|(i, t)| resolve_one(i, t, surfaces))
        .collect()
}

fn resolve_one(i: usize, t: &TaskAreaFile, surfaces: &[Surface]) -> Result<TaskArea, SceneError> {
    let f = |name: &str| format!("task_area[{i}].{name}");
    let label = t
        .label
        .clone()
        .unwrap_or_else(|| format!("task area {}", i + 1));
    if label.chars().count() > 64 {
        return Err(SceneError::field(
            f("label"),
            "may have at most 64 characters",
        ));
    }
    let Some(k) = surfaces.iter().position(|s| s.label == t.surface) else {
        let names: Vec<String> = surfaces
            .iter()
            .map(|s| format!("\"{}\"", s.label))
            .collect();
        return Err(SceneError::field(
            f("surface"),
            format!(
                "no surface is labelled \"{}\"; the surfaces are {}",
                t.surface.chars().take(64).collect::<String>(),
                names.join(", ")
            ),
        ));
    };
    let surface = &surfaces[k];
    let finite = |name: &str, v: &[f64]| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(SceneError::field(f(name), "must be finite numbers"))
        }
    };
    let centre_uv_m = match (t.centre_uv_m, t.centre_m) {
        (Some(uv), None) => {
            finite("centre_uv_m", &uv)?;
            uv
        }
        (None, Some(p)) => {
            finite("centre_m", &p)?;
            let d = DVec3::from_array(p) - surface.centre_m;
            let off = d.dot(surface.normal);
            if off.abs() > 0.01 {
                return Err(SceneError::field(
                    f("centre_m"),
                    format!(
                        "lies {off:.3} m off the plane of surface \"{}\" (at most 0.01 m)",
                        surface.label
                    ),
                ));
            }
            [d.dot(surface.u), d.dot(surface.v)]
        }
        _ => {
            return Err(SceneError::field(
                f("centre_uv_m"),
                "give either centre_uv_m (on the surface) or centre_m (a world point), not both or neither",
            ));
        }
    };
    finite("size_m", &t.size_m)?;
    if t.size_m.iter().any(|&s| s <= 0.0 || s > 1.0e3) {
        return Err(SceneError::field(
            f("size_m"),
            format!("must be > 0 and at most 1000 m, got {:?}", t.size_m),
        ));
    }
    let surrounding_m = t.surrounding_m.unwrap_or(0.5);
    if !(surrounding_m.is_finite() && (0.0..=1.0e3).contains(&surrounding_m)) {
        return Err(SceneError::field(
            f("surrounding_m"),
            format!("must be between 0 and 1000 m, got {surrounding_m}"),
        ));
    }
    let area = TaskArea {
        label,
        surface: k,
        centre_uv_m,
        size_m: t.size_m,
        surrounding_m,
    };
    let covers = (0..surface.ny).any(|row| {
        (0..surface.nx).any(|col| {
            let (a, b) = surface.pixel_uv(row, col);
            area.holds(a, b, 0.0)
        })
    });
    if !covers {
        return Err(SceneError::field(
            f("size_m"),
            format!(
                "the area covers no pixel centre of surface \"{}\" (it is off the window or smaller than a pixel)",
                surface.label
            ),
        ));
    }
    Ok(area)
}
