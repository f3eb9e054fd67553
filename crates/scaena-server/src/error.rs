//! Errors of the API, as JSON: `{ "error", "message", "location", "status" }`.

use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use scaena::{Location, SceneError};
use serde::Serialize;

/// Where a problem is, on the wire: `{ "line", "column" }` in the request
/// text, `{ "field" }` for a scene field, or `null`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum WireLocation {
    Text { line: usize, column: usize },
    Field { field: String },
}

/// An error answer of the API.
#[derive(Debug, Clone)]
pub struct ApiError {
    pub status: StatusCode,
    pub message: String,
    pub location: Option<WireLocation>,
}

#[derive(Serialize)]
struct Body<'a> {
    /// The whole sentence, as the CLI prints it ("source[0].intensity: ...").
    error: String,
    /// The message without its location.
    message: &'a str,
    location: &'a Option<WireLocation>,
    status: u16,
}

impl ApiError {
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        ApiError {
            status,
            message: message.into(),
            location: None,
        }
    }
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, message)
    }
    pub fn too_large(field: Option<&str>, message: impl Into<String>) -> Self {
        ApiError {
            status: StatusCode::PAYLOAD_TOO_LARGE,
            message: message.into(),
            location: field.map(|f| WireLocation::Field {
                field: f.to_string(),
            }),
        }
    }
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, message)
    }
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, message)
    }
    /// A scene that cannot be parsed or validated: 400 with its location.
    pub fn scene(e: &SceneError) -> Self {
        let location = Some(match &e.location {
            Location::Text { line, column } => WireLocation::Text {
                line: *line,
                column: *column,
            },
            Location::Field(f) => WireLocation::Field { field: f.clone() },
        });
        ApiError {
            status: StatusCode::BAD_REQUEST,
            message: e.message.clone(),
            location,
        }
    }

    /// The sentence of the `error` field.
    #[must_use]
    pub fn sentence(&self) -> String {
        match &self.location {
            Some(WireLocation::Text { line, column }) => {
                format!("line {line}, column {column}: {}", self.message)
            }
            Some(WireLocation::Field { field }) => format!("{field}: {}", self.message),
            None => self.message.clone(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = Body {
            error: self.sentence(),
            message: &self.message,
            location: &self.location,
            status: self.status.as_u16(),
        };
        let text = serde_json::to_string(&body).unwrap_or_else(|_| {
            r#"{"error":"internal error","message":"internal error","location":null}"#.to_string()
        });
        (
            self.status,
            [(header::CONTENT_TYPE, "application/json")],
            text,
        )
            .into_response()
    }
}
