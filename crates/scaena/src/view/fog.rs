//! Single scattering in a homogeneous medium along one camera ray.
//!
//! Along the ray x(t) = o + t d, 0 < t < T (T: the first surface or solid,
//! or infinity), the light scattered towards the camera is
//!
//! ```text
//! L_fog = Σ_k ∫₀ᵀ σ_s · I_k f_k(ω_k) c_k / (r_k² + ε) · p_HG(ω_k · (−d); g)
//!                 · v_k(x) · exp(−σ_t (t + r_k)) dt
//! ```
//!
//! with r_k = |x − s_k|, ω_k the unit direction from source k to x, f_k
//! its directional factor (a spot's beam, a panel's cosine), v_k ∈ {0, 1}
//! the exact line-of-sight test from x to the source's centre against
//! every solid (volumetric shadows), σ_t = σ_s + σ_a (extinction on the
//! light's leg r_k and on the camera's leg t) and p_HG the
//! Henyey–Greenstein phase function
//! p(μ) = (1 − g²) / (4π (1 + g² − 2 g μ)^{3/2}).
//!
//! **Quadrature.** Per source, the integral is taken over the angle θ
//! under which the ray is seen from the source (equiangular sampling):
//! with Δ the ray parameter of the closest approach and D_ε = √(D² + ε),
//! t = Δ + D_ε tan θ turns dt / (r² + ε) into dθ / D_ε exactly, so the
//! inverse-square peak costs nothing and N midpoint nodes in θ integrate
//! only the slowly varying rest. For an isotropic source in a
//! non-absorbing, isotropically scattering medium with negligible
//! extinction and a ray running far past it on both sides, the sum is
//! σ_s I / (4π) · π / D = σ_s I / (4 D) for any N (the closed form of
//! `tests/suite/audience.rs`).

use super::Medium;
use crate::occluder::segment_hits_shape;
use crate::scene::{Emitter, Scene};
use crate::source::directional_factor;
use glam::DVec3;

/// Henyey–Greenstein phase function, per steradian, of the cosine μ of the
/// scattering angle (between the light's direction and the way to the
/// camera). Integrates to 1 over the sphere.
#[must_use]
pub fn henyey_greenstein(g: f64, mu: f64) -> f64 {
    let k = 1.0 + g * g - 2.0 * g * mu;
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * k * k.sqrt())
}

/// The in-scattered radiance (linear RGB) along the ray `o + t d`, d unit,
/// up to `t_end` (may be infinite).
pub(super) fn in_scattered(scene: &Scene, m: &Medium, o: DVec3, d: DVec3, t_end: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    if m.scattering_per_m == 0.0 {
        return out;
    }
    let sigma_t = m.extinction_per_m();
    let eps = scene.settings.epsilon_m2;
    for (_, src) in scene.enabled_sources() {
        let s = src.position_m;
        let so = s - o;
        let delta = so.dot(d);
        let d2 = (so.length_squared() - delta * delta).max(0.0);
        let de = (d2 + eps).sqrt();
        if de == 0.0 {
            continue;
        }
        let ta = (-delta).atan2(de);
        let tb = if t_end.is_finite() {
            (t_end - delta).atan2(de)
        } else {
            std::f64::consts::FRAC_PI_2
        };
        if tb <= ta {
            continue;
        }
        let n = m.samples;
        let dth = (tb - ta) / n as f64;
        let mut sum = 0.0;
        for j in 0..n {
            let th = ta + (j as f64 + 0.5) * dth;
            let t = delta + de * th.tan();
            if t <= 0.0 || t >= t_end {
                continue;
            }
            let x = o + t * d;
            let to_x = x - s;
            let r = to_x.length();
            if r == 0.0 {
                continue;
            }
            let w = to_x / r;
            let mut f = directional_factor(&src.distribution, w);
            if let Emitter::Panel { normal, .. } = src.emitter {
                f *= w.dot(normal).max(0.0);
            }
            if f <= 0.0 {
                continue;
            }
            if scene
                .occluders
                .iter()
                .any(|oc| oc.shapes.iter().any(|sh| segment_hits_shape(sh, x, s)))
            {
                continue;
            }
            let phase = henyey_greenstein(m.anisotropy, w.dot(-d));
            sum += f * phase * (-sigma_t * (t + r)).exp();
        }
        let l = m.scattering_per_m * src.intensity * sum * dth / de;
        for (o, c) in out.iter_mut().zip(src.colour) {
            *o += l * c;
        }
    }
    out
}
