//! # SCAENA — a physically based stage-lighting laboratory
//!
//! The library holds the physics and the analysis and does no I/O of its
//! own: it takes text and returns values, strings and bytes. The `scaena`
//! command-line tool and the Lab server are thin layers over it.
//!
//! Pipeline: [`scene`] (parse + validate into a resolved [`scene::Scene`]) →
//! [`illuminance`] (per-source illuminance and visibility on each receiving
//! surface) → [`analysis`] (shadows, penumbra, colour mixing, contrast, the
//! M1 verdict) → [`report`] (results JSON, reproduction report) and
//! [`figures`] (SVG), [`encode`] (PNG, .npy, CSV bytes).

pub mod analysis;
pub mod colour;
pub mod encode;
pub mod error;
pub mod exchange;
pub mod experiment;
pub mod figures;
pub mod illuminance;
pub mod occluder;
pub mod photometry;
pub mod presets;
pub mod report;
pub mod scene;
pub mod source;
pub mod tonemap;
pub mod view;

#[cfg(test)]
mod testing;

pub use error::{Location, SceneError};

/// Version of SCAENA, for outputs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
