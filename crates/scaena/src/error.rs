//! Typed errors of the library.

use std::fmt;

/// Where in a scene an error is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A position in the text of a scene file (1-based), for errors that
    /// concern no one field (the syntax).
    Text { line: usize, column: usize },
    /// A field, written as a path: `source[2].intensity`.
    Field(String),
}

/// A scene that cannot be used, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    pub location: Location,
    pub message: String,
    /// For a field: the 1-based line and column of its value in the
    /// scene's text (of its table when the field is missing), when the
    /// text is known (see [`crate::scene::Spans::locate`]).
    pub position: Option<(usize, usize)>,
    /// For a field of a source, surface or occluder: the label the scene
    /// gives that item, when it gives one.
    pub label: Option<String>,
}

impl SceneError {
    /// An error about a field.
    pub fn field(path: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            location: Location::Field(path.into()),
            message: message.into(),
            position: None,
            label: None,
        }
    }
    /// An error at a position of the text.
    pub fn text(line: usize, column: usize, message: impl Into<String>) -> Self {
        SceneError {
            location: Location::Text { line, column },
            message: message.into(),
            position: None,
            label: None,
        }
    }

    /// The line and column of the error in the text, when known.
    #[must_use]
    pub fn line_column(&self) -> Option<(usize, usize)> {
        match self.location {
            Location::Text { line, column } => Some((line, column)),
            Location::Field(_) => self.position,
        }
    }

    /// The field path, when the error is about a field.
    #[must_use]
    pub fn field_path(&self) -> Option<&str> {
        match &self.location {
            Location::Field(f) => Some(f),
            Location::Text { .. } => None,
        }
    }

    /// What and where, after the position: `source[1].intensity (label
    /// "key"): must be ...` (the label when `with_label`).
    fn what(&self, with_label: bool) -> String {
        let mut out = String::new();
        if let Some(f) = self.field_path() {
            out.push_str(f);
            if let Some(l) = self.label.as_ref().filter(|_| with_label) {
                out.push_str(&format!(" (label {})", crate::scene::quoted(l)));
            }
            out.push_str(": ");
        }
        out.push_str(&self.message);
        out
    }

    /// The error as a command line prints it for a file: `scene.toml:24:14:
    /// occluder[0].position_m: ...` (or `scene.toml: source[0]...` when the
    /// position is not known).
    #[must_use]
    pub fn in_file(&self, origin: &str) -> String {
        match self.line_column() {
            Some((l, c)) => format!("{origin}:{l}:{c}: {}", self.what(true)),
            None => format!("{origin}: {}", self.what(true)),
        }
    }
}

/// `line L, column C: path: message` (without the label, which
/// [`SceneError::in_file`] adds).
impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line_column() {
            Some((line, column)) => {
                write!(f, "line {line}, column {column}: {}", self.what(false))
            }
            None => f.write_str(&self.what(false)),
        }
    }
}

impl std::error::Error for SceneError {}
