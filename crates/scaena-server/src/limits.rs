//! What one request may ask of the server. The library accepts much larger
//! scenes (a 4096 × 4096 wall, 4096 sub-sources) for the command line; the
//! Lab answers many small requests quickly and must keep answering other
//! clients, so it refuses anything that would take more than a few seconds.

use crate::error::ApiError;
use scaena::scene::{Emitter, Scene};
use serde::Serialize;
use std::time::Duration;

/// Caps of the server (see `API.md`).
#[derive(Debug, Clone, Serialize)]
pub struct Limits {
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// Largest number of pixels over all surfaces of one request.
    pub max_pixels: usize,
    /// Largest number of sub-sources of one source.
    pub max_subsources: usize,
    /// Largest pixels × enabled sources (memory of the per-source layers).
    pub max_layer_pixels: usize,
    /// Largest estimated work: Σ pixels × Σ sub-source samples × solids.
    pub max_work: f64,
    /// Renders that run at the same time.
    pub max_concurrent_renders: usize,
    /// Requests that may wait for a render slot; beyond, 503.
    pub max_waiting_renders: usize,
    /// How long a request waits for a render slot before 503, ms.
    pub queue_timeout_ms: u64,
    /// Connections open at once; at the cap, the longest-idle one is
    /// closed to make room for a new one.
    pub max_connections: usize,
    /// The head of a request must arrive within this time of the server
    /// starting to wait for it (a new connection, or the previous answer), ms.
    pub header_timeout_ms: u64,
    /// A connection with no request for this long is closed, ms.
    pub idle_timeout_ms: u64,
    /// The whole body of a request must arrive within this time (not
    /// restarted by each byte), ms.
    pub body_timeout_ms: u64,
    /// A request must be answered, its answer sent, within this time, ms.
    pub request_timeout_ms: u64,
}

impl Default for Limits {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
        Limits {
            max_body_bytes: 2 << 20,
            max_pixels: 1_000_000,
            max_subsources: 1024,
            max_layer_pixels: 16_000_000,
            max_work: 5.0e8,
            max_concurrent_renders: cores.clamp(1, 4),
            max_waiting_renders: 32,
            queue_timeout_ms: 30_000,
            max_connections: 128,
            header_timeout_ms: 10_000,
            idle_timeout_ms: 5_000,
            body_timeout_ms: 20_000,
            request_timeout_ms: 120_000,
        }
    }
}

impl Limits {
    #[must_use]
    pub fn queue_timeout(&self) -> Duration {
        Duration::from_millis(self.queue_timeout_ms)
    }

    /// Refuse (413) a validated scene that is too big to render here.
    ///
    /// # Errors
    /// A 413 naming the field and the cap.
    pub fn check(&self, scene: &Scene) -> Result<(), ApiError> {
        let pixels: usize = scene.surfaces.iter().map(|s| s.pixel_count()).sum();
        if pixels > self.max_pixels {
            let field = if scene.surfaces.len() == 1 {
                "surface[0].resolution"
            } else {
                "surface"
            };
            return Err(ApiError::too_large(
                Some(field),
                format!(
                    "{pixels} pixels is more than this server renders per request ({}); lower the resolution",
                    self.max_pixels
                ),
            ));
        }
        let mut samples = 0usize;
        let mut enabled = 0usize;
        for (i, s) in scene.sources.iter().enumerate() {
            let n = s.emitter.subsources();
            if n > self.max_subsources && !matches!(s.emitter, Emitter::Point) {
                return Err(ApiError::too_large(
                    Some(&format!("source[{i}].subsources")),
                    format!(
                        "{n} sub-sources is more than this server renders ({}); the command line takes up to {}",
                        self.max_subsources,
                        scaena::scene::MAX_SUBSOURCES
                    ),
                ));
            }
            if s.enabled {
                samples += n;
                enabled += 1;
            }
        }
        if pixels.saturating_mul(enabled) > self.max_layer_pixels {
            return Err(ApiError::too_large(
                Some("source"),
                format!(
                    "{pixels} pixels × {enabled} sources is more than this server holds per request ({}); lower the resolution or turn sources off",
                    self.max_layer_pixels
                ),
            ));
        }
        let solids: usize = scene.occluders.iter().map(|o| o.shapes.len()).sum();
        let work = pixels as f64 * samples as f64 * solids.max(1) as f64;
        if work > self.max_work {
            return Err(ApiError::too_large(
                None,
                format!(
                    "this scene needs about {work:.2e} ray tests (pixels × sub-sources × solids), more than this server does per request ({:.1e}); lower the resolution or the sub-sources",
                    self.max_work
                ),
            ));
        }
        Ok(())
    }
}
