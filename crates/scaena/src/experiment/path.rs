//! Field paths: which number of a scene file a sweep varies.
//!
//! A path names an item by its label or its index, then a field, then
//! optionally a component: `source.key.diameter_m`,
//! `source[0].position_m.z`, `occluder.person.position_m.x`,
//! `surface.wall.resolution[0]`, `settings.epsilon_m2`. Components of
//! arrays are `x`, `y`, `z` or `[i]`.
//!
//! A path is applied to the scene file's JSON form (the one schema of
//! TOML and JSON scene files), so every field of the schema can be varied
//! and the resolver checks the value as it checks a hand-written one. The
//! invariant: applying a path never produces a scene that skipped
//! validation — the result goes back through [`crate::scene::resolve_scene`].
//! Tested in `tests/suite/experiments.rs` (`bad_paths_are_refused`).

use crate::scene::SceneFile;
use serde_json::Value;
use std::fmt;

/// The item lists of a scene file that a path can start with, with the
/// key they have in the file.
const LISTS: &[(&str, &str)] = &[
    ("source", "source"),
    ("occluder", "occluder"),
    ("surface", "surface"),
];

/// The tables that hold fields directly.
const TABLES: &[&str] = &["settings", "analysis"];

/// One step of a path below the item.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Field(String),
    Index(usize),
}

/// Which item of a list.
#[derive(Debug, Clone, PartialEq)]
enum Item {
    Label(String),
    Index(usize),
}

/// A parsed field path.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldPath {
    /// The text as written, for headers and messages.
    pub text: String,
    list: String,
    item: Option<Item>,
    steps: Vec<Step>,
}

/// What is wrong with a path, in words that say what is allowed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathError(pub String);

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PathError {}

fn err<T>(s: impl Into<String>) -> Result<T, PathError> {
    Err(PathError(s.into()))
}

/// Split `name[3][1]` into `name` and its indices.
fn split_indices(seg: &str, whole: &str) -> Result<(String, Vec<usize>), PathError> {
    let (name, mut rest) = match seg.find('[') {
        Some(i) => (&seg[..i], &seg[i..]),
        None => (seg, ""),
    };
    let mut idx = Vec::new();
    while !rest.is_empty() {
        let Some(close) = rest.find(']') else {
            return err(format!("`{whole}`: a `[` without its `]`"));
        };
        if !rest.starts_with('[') {
            return err(format!("`{whole}`: unexpected `{rest}`"));
        }
        let n: usize = rest[1..close].trim().parse().map_err(|_| {
            PathError(format!(
                "`{whole}`: `{}` is not an index (a whole number from 0)",
                &rest[1..close]
            ))
        })?;
        idx.push(n);
        rest = &rest[close + 1..];
    }
    Ok((name.to_string(), idx))
}

impl FieldPath {
    /// Parse a path.
    ///
    /// # Errors
    /// A message naming what a path may start with and how items are named.
    pub fn parse(text: &str) -> Result<FieldPath, PathError> {
        let text = text.trim();
        let starts = "a path starts with source, occluder, surface, settings or analysis \
                      (for example source.key.diameter_m, source[0].position_m.z, \
                      occluder.person.position_m.x, settings.epsilon_m2)";
        if text.is_empty() {
            return err(format!("an empty path: {starts}"));
        }
        if text.len() > 256 {
            return err("a path longer than 256 characters");
        }
        let segs: Vec<&str> = text.split('.').collect();
        if segs.iter().any(|s| s.is_empty()) {
            return err(format!("`{text}`: an empty part between dots"));
        }
        let (head, head_idx) = split_indices(segs[0], text)?;
        let mut steps = Vec::new();
        let (list, item, rest) = if let Some((_, key)) = LISTS.iter().find(|(n, _)| *n == head) {
            match head_idx.as_slice() {
                [i] => (key.to_string(), Some(Item::Index(*i)), &segs[1..]),
                [] => {
                    let Some(label) = segs.get(1) else {
                        return err(format!(
                            "`{text}`: name the {head} by its label or index, e.g. \
                             {head}.LABEL.FIELD or {head}[0].FIELD"
                        ));
                    };
                    (
                        key.to_string(),
                        Some(Item::Label((*label).to_string())),
                        &segs[2..],
                    )
                }
                _ => return err(format!("`{text}`: one index after `{head}`")),
            }
        } else if TABLES.contains(&head.as_str()) {
            if !head_idx.is_empty() {
                return err(format!("`{text}`: `{head}` is a table, not a list"));
            }
            (head.clone(), None, &segs[1..])
        } else {
            return err(format!("`{text}`: {starts}"));
        };
        if rest.is_empty() {
            return err(format!("`{text}`: name a field after the item"));
        }
        for (k, seg) in rest.iter().enumerate() {
            let (name, idx) = split_indices(seg, text)?;
            let component = match name.as_str() {
                "x" => Some(0),
                "y" => Some(1),
                "z" => Some(2),
                _ => None,
            };
            match component {
                Some(c) if k > 0 && idx.is_empty() => steps.push(Step::Index(c)),
                _ => {
                    if name.is_empty() {
                        return err(format!("`{text}`: a field name is missing"));
                    }
                    steps.push(Step::Field(name));
                }
            }
            steps.extend(idx.into_iter().map(Step::Index));
        }
        Ok(FieldPath {
            text: text.to_string(),
            list,
            item,
            steps,
        })
    }

    /// Whether the path names a source's position (for the distance of an
    /// inverse-square fit); the source's index in the file if so.
    #[must_use]
    pub fn source_position(&self, file: &SceneFile) -> Option<usize> {
        if self.list != "source" {
            return None;
        }
        match self.steps.first() {
            Some(Step::Field(f)) if f == "position_m" => {}
            _ => return None,
        }
        match &self.item {
            Some(Item::Index(i)) => (*i < file.sources.len()).then_some(*i),
            Some(Item::Label(l)) => file
                .sources
                .iter()
                .position(|s| s.label.as_deref() == Some(l.as_str())),
            None => None,
        }
    }

    /// The current value at this path in `file` (None if the field is not
    /// written in the file: its default applies).
    ///
    /// # Errors
    /// As [`FieldPath::set`].
    pub fn get(&self, file: &SceneFile) -> Result<Option<f64>, PathError> {
        let mut v = to_value(file)?;
        let slot = self.slot(&mut v, false)?;
        Ok(slot.and_then(|s| s.as_f64()))
    }

    /// `file` with the number at this path set to `value`. Whole-number
    /// fields (sub-sources, resolutions) take whole numbers only.
    ///
    /// # Errors
    /// A message naming the items or fields that exist.
    pub fn set(&self, file: &SceneFile, value: f64) -> Result<SceneFile, PathError> {
        if !value.is_finite() {
            return err(format!("{}: {value} is not a number", self.text));
        }
        let mut v = to_value(file)?;
        let whole = self.is_whole(&mut v.clone())?;
        let Some(slot) = self.slot(&mut v, true)? else {
            return err(format!("{}: no such field", self.text));
        };
        if whole {
            if value.fract() != 0.0 || value < 0.0 {
                return err(format!(
                    "{} takes whole numbers from 0, got {}",
                    self.text,
                    crate::experiment::num(value)
                ));
            }
            *slot = Value::from(value as u64);
        } else {
            *slot = serde_json::Number::from_f64(value)
                .map(Value::Number)
                .ok_or_else(|| PathError(format!("{}: {value} is not a number", self.text)))?;
        }
        serde_json::from_value::<SceneFile>(v).map_err(|e| {
            let m = e.to_string();
            PathError(match m.split_once("expected one of ") {
                Some((_, fields)) => format!(
                    "{}: no such field; the fields there are {}",
                    self.text,
                    fields.replace('`', "")
                ),
                None => format!("{}: {}", self.text, m.replace('`', "'")),
            })
        })
    }

    /// Whether the field holds a whole number (its current value is an
    /// integer in the file, or the field is one of the schema's counts).
    fn is_whole(&self, v: &mut Value) -> Result<bool, PathError> {
        let named = self.steps.iter().any(|s| {
            matches!(s, Step::Field(f) if matches!(f.as_str(),
                "subsources" | "resolution" | "connectivity" | "schema")
                || f.starts_with("note_min") || f == "multiple_shadow_sources"
                || f == "note_shadow_count")
        });
        if named {
            return Ok(true);
        }
        Ok(matches!(self.slot(v, false)?, Some(Value::Number(n)) if n.is_u64() || n.is_i64()))
    }

    /// The JSON value the path points at. With `create`, a missing last
    /// field is created (the resolver then says whether it exists).
    fn slot<'a>(&self, v: &'a mut Value, create: bool) -> Result<Option<&'a mut Value>, PathError> {
        let text = &self.text;
        let root = v
            .as_object_mut()
            .ok_or_else(|| PathError("the scene is not a table".into()))?;
        let mut cur: &mut Value = match &self.item {
            None => root
                .entry(self.list.clone())
                .or_insert_with(|| Value::Object(Default::default())),
            Some(item) => {
                if self.list == "surface" && !root.contains_key("surface") {
                    let wall = serde_json::to_value(vec![crate::scene::note_wall_file()])
                        .map_err(|e| PathError(e.to_string()))?;
                    root.insert("surface".into(), wall);
                }
                let list = root
                    .get_mut(&self.list)
                    .and_then(Value::as_array_mut)
                    .ok_or_else(|| PathError(format!("{text}: the scene has no {}", self.list)))?;
                let labels: Vec<String> = list
                    .iter()
                    .enumerate()
                    .map(|(i, it)| match it.get("label").and_then(Value::as_str) {
                        Some(l) => format!("{l} ([{i}])"),
                        None => format!("[{i}]"),
                    })
                    .collect();
                let n = list.len();
                let pos = match item {
                    Item::Index(i) => (*i < n).then_some(*i),
                    Item::Label(l) => list
                        .iter()
                        .position(|it| it.get("label").and_then(Value::as_str) == Some(l.as_str())),
                };
                let Some(pos) = pos else {
                    let what = match item {
                        Item::Index(i) => format!("[{i}]"),
                        Item::Label(l) => format!("'{l}'"),
                    };
                    return err(format!(
                        "{text}: the scene has no {} {what}; its {}s are {}",
                        self.list,
                        self.list,
                        if labels.is_empty() {
                            "none".into()
                        } else {
                            labels.join(", ")
                        }
                    ));
                };
                &mut list[pos]
            }
        };
        let last = self.steps.len() - 1;
        for (k, step) in self.steps.iter().enumerate() {
            cur = match step {
                Step::Field(f) => {
                    let Some(obj) = cur.as_object_mut() else {
                        return err(format!("{text}: `{f}` is not inside a table"));
                    };
                    if !obj.contains_key(f) {
                        if !(create && k == last) {
                            return Ok(None);
                        }
                        obj.insert(f.clone(), Value::Null);
                    }
                    match obj.get_mut(f) {
                        Some(x) => x,
                        None => return Ok(None),
                    }
                }
                Step::Index(i) => {
                    let Some(arr) = cur.as_array_mut() else {
                        return err(format!(
                            "{text}: a component (x, y, z or [i]) of something that is not a list"
                        ));
                    };
                    let n = arr.len();
                    match arr.get_mut(*i) {
                        Some(x) => x,
                        None => {
                            return err(format!(
                                "{text}: component {i} of a list of {n} (0 to {})",
                                n.saturating_sub(1)
                            ));
                        }
                    }
                }
            };
        }
        if k_is_table(cur) {
            return err(format!(
                "{text}: names a table or a list, not a number; add a field or a component"
            ));
        }
        Ok(Some(cur))
    }
}

fn k_is_table(v: &Value) -> bool {
    v.is_object() || v.is_array()
}

fn to_value(file: &SceneFile) -> Result<Value, PathError> {
    serde_json::to_value(file).map_err(|e| PathError(e.to_string()))
}
