//! Errors of the API, as JSON: `{ "error", "message", "location", "status" }`
//! — the library's [`WireError`] (the page's engine sends the same), with
//! its HTTP status.

use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use scaena::SceneError;
pub use scaena::exchange::{WireError, WireLocation};

/// An error answer of the API.
#[derive(Debug, Clone)]
pub struct ApiError(pub WireError);

impl From<WireError> for ApiError {
    fn from(e: WireError) -> Self {
        ApiError(e)
    }
}

impl ApiError {
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        ApiError(WireError::new(status.as_u16(), message))
    }
    pub fn bad_request(message: impl Into<String>) -> Self {
        ApiError(WireError::bad(message))
    }
    pub fn too_large(field: Option<&str>, message: impl Into<String>) -> Self {
        ApiError(WireError::too_large(field, message))
    }
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, message)
    }
    pub fn internal(message: impl Into<String>) -> Self {
        ApiError(WireError::internal(message))
    }
    /// A scene that cannot be parsed or validated: 400 with its location.
    pub fn scene(e: &SceneError) -> Self {
        ApiError(WireError::scene(e))
    }
    /// The message without its location.
    #[must_use]
    pub fn message(&self) -> &str {
        &self.0.message
    }
    /// The HTTP status.
    #[must_use]
    pub fn status(&self) -> StatusCode {
        StatusCode::from_u16(self.0.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let text = serde_json::to_string(&self.0).unwrap_or_else(|_| {
            r#"{"error":"internal error","message":"internal error","location":null,"status":500}"#
                .to_string()
        });
        (
            self.status(),
            [(header::CONTENT_TYPE, "application/json")],
            text,
        )
            .into_response()
    }
}
