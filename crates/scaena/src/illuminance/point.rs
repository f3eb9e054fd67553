//! The light of each source at any point with a normal, with the scene's
//! occluders: the reference method's arithmetic ([`super::naive`]) for one
//! point at a time, for callers that shade points that are not on a
//! receiving surface's pixel grid (the audience view shades the people,
//! the boxes and the surfaces where camera rays meet them).
//!
//! **Invariant:** the same function as `Method::Naive` (`shade_naive`, or
//! `shade_converged` for a source with `sampling = "converged"`), so a
//! point at a surface's pixel centre gets the same bits as the surface's
//! render. **Tests:** `tests/suite/audience.rs`
//! (`the_audience_view_of_a_wall_is_the_wall_render_times_rho_over_pi`,
//! with the note's sub-sources, a converged disc and a converged panel).

use super::naive::{converged, shade_converged, shade_naive};
use super::solids::{Solid, solids_of};
use super::tally::NoCount;
use crate::scene::Scene;
use crate::source::Pattern;
use glam::DVec3;

/// Every source's sample pattern and the scene's solids, prepared once.
pub struct PointShader {
    solids: Vec<Solid>,
    patterns: Vec<Pattern>,
    epsilon_m2: f64,
}

impl PointShader {
    /// Prepare `scene` (its occluders and every source's pattern).
    #[must_use]
    pub fn new(scene: &Scene) -> PointShader {
        PointShader {
            solids: solids_of(scene),
            patterns: scene.sources.iter().map(Pattern::of).collect(),
            epsilon_m2: scene.settings.epsilon_m2,
        }
    }

    /// Unoccluded illuminance and visibility (E_unoccluded, v) of source
    /// `k` of `scene` at point `p` with unit normal `n`, testing every
    /// sub-source against every solid exactly (or with the converged
    /// sampling, where the source has it).
    #[must_use]
    pub fn shade(&self, scene: &Scene, k: usize, p: DVec3, n: DVec3) -> (f64, f64) {
        if let Some(conv) = converged(&scene.sources[k]) {
            return shade_converged(
                &scene.sources[k],
                conv,
                &self.solids,
                p,
                n,
                self.epsilon_m2,
                &mut NoCount,
            );
        }
        shade_naive(
            &scene.sources[k],
            &self.patterns[k],
            &self.solids,
            p,
            n,
            self.epsilon_m2,
            &mut NoCount,
        )
    }
}
