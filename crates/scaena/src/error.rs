//! Typed errors of the library.

use std::fmt;

/// Where in a scene an error is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A position in the text of a scene file (1-based).
    Text { line: usize, column: usize },
    /// A field, written as a path: `source[2].intensity`.
    Field(String),
}

/// A scene that cannot be used, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    pub location: Location,
    pub message: String,
}

impl SceneError {
    /// An error about a field.
    pub fn field(path: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            location: Location::Field(path.into()),
            message: message.into(),
        }
    }
    /// An error at a position of the text.
    pub fn text(line: usize, column: usize, message: impl Into<String>) -> Self {
        SceneError {
            location: Location::Text { line, column },
            message: message.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Location::Text { line, column } => {
                write!(f, "line {line}, column {column}: {}", self.message)
            }
            Location::Field(p) => write!(f, "{p}: {}", self.message),
        }
    }
}

impl std::error::Error for SceneError {}
