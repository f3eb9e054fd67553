//! The audience view: the stage as a camera in the house sees it.
//!
//! A scene's `[[camera]]` is a pinhole camera (position, look-at point,
//! vertical field of view, resolution). For each pixel the camera's ray
//! meets, first, a receiving surface or a solid of an occluder
//! ([`trace::first_hit`]); there every enabled source's light is computed
//! with the renderer's own per-point arithmetic
//! ([`crate::illuminance::PointShader`]: the reference method, with the
//! exact line-of-sight test against every solid, so a person's own body
//! shades its far side and one person shadows another), and the point is
//! a Lambertian reflector:
//!
//! ```text
//! L = ρ / π · Σ_k v_k E_k c_k · exp(−σ_t r_k)          (cd/m² in photometric scenes)
//! ```
//!
//! with ρ the item's `reflectance` (a surface's, default 1; an occluder's,
//! default 0.5), E_k the unoccluded illuminance of source k at the point
//! on the point's normal, v_k its visibility and c_k its colour; the last
//! factor is the medium's extinction on the light's leg (1 without a
//! medium). A surface seen from behind sends nothing (its lit side faces
//! away). Rays that meet nothing see black. With a medium
//! (`[settings] medium`), single scattering along the ray is added and the
//! surface's radiance is attenuated by exp(−σ_t t) ([`fog`]).
//!
//! The surfaces do not stop light (as in the surface renders), only camera
//! rays; the medium changes only the audience view, not the surface
//! renders or their analysis.
//!
//! # Pixel convention
//! Row 0 is the top of the image, column 0 its left, as the camera sees
//! them (the image is upright: the camera's up is the world's +y projected
//! on the image plane). Pixels are square; pixel (row, col) looks along
//! `forward + x·right + y·up` with
//! `x = (2 (col + ½) / nx − 1) · tan(fov / 2) · nx / ny` and
//! `y = (1 − 2 (row + ½) / ny) · tan(fov / 2)`, right = forward × y
//! normalised, up = right × forward. A camera in the stalls (looking
//! towards +z) has stage right (+x) on the left of its image.
//!
//! # Outputs
//! [`ViewImage::rgb`] is linear radiance (H × W × 3, `.npy`); the display
//! PNG applies the surfaces' tonemapping (exposure, Reinhard per channel,
//! sRGB) to π L, so that a white wall (ρ = 1) looks the same in the
//! audience view as in its own image.
//!
//! **Invariant:** each pixel is a function of the scene alone, so the image
//! does not depend on the thread count. **Tests:** `tests/suite/audience.rs`
//! (ρE/π on a wall against inverse square and cosine law and against the
//! wall render, pixel ↔ ray geometry, self-shadowing against the exact
//! segment test, the fog's closed form σ_s I / (4 d), thread counts, bad
//! cameras and media refused).

pub mod animation;
mod camera;
pub mod fog;
pub mod keyframe;
pub mod trace;

pub use camera::DEFAULT_OCCLUDER_REFLECTANCE;
pub(crate) use camera::{
    check_work, occluder_reflectance, resolve_cameras, resolve_medium, resolve_transmittance,
};

use crate::illuminance::PointShader;
use crate::scene::{Scene, file_stem};
use glam::DVec3;
use rayon::prelude::*;
use trace::{Target, first_hit};

/// Largest number of cameras in a scene.
pub const MAX_CAMERAS: usize = 16;
/// Largest number of quadrature nodes per source per ray in a medium.
pub const MAX_MEDIUM_SAMPLES: usize = 1024;

/// A resolved camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub label: String,
    pub position_m: DVec3,
    pub look_at_m: DVec3,
    /// Unit vectors: along the view, to the image's right, to its top.
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    /// Vertical field of view, degrees.
    pub fov_deg: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Camera {
    pub(crate) fn new(
        label: String,
        position_m: DVec3,
        look_at_m: DVec3,
        forward: DVec3,
        fov_deg: f64,
        nx: usize,
        ny: usize,
    ) -> Camera {
        let right = forward.cross(DVec3::Y).normalize();
        let up = right.cross(forward);
        Camera {
            label,
            position_m,
            look_at_m,
            forward,
            right,
            up,
            fov_deg,
            nx,
            ny,
        }
    }

    fn half_extent(&self) -> (f64, f64) {
        let ty = (self.fov_deg.to_radians() / 2.0).tan();
        (ty * self.nx as f64 / self.ny as f64, ty)
    }

    /// Unit direction of the ray through the centre of pixel (row, col).
    #[must_use]
    pub fn ray(&self, row: usize, col: usize) -> DVec3 {
        let (tx, ty) = self.half_extent();
        let x = (2.0 * (col as f64 + 0.5) / self.nx as f64 - 1.0) * tx;
        let y = (1.0 - 2.0 * (row as f64 + 0.5) / self.ny as f64) * ty;
        (self.forward + x * self.right + y * self.up).normalize()
    }

    /// Where a world point appears: (row, col) in pixel units, pixel
    /// centres at whole numbers (pixel (r, c) spans r − ½..r + ½), or
    /// `None` behind the camera.
    #[must_use]
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let q = p - self.position_m;
        let z = q.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let (tx, ty) = self.half_extent();
        let x = q.dot(self.right) / z / tx;
        let y = q.dot(self.up) / z / ty;
        let col = (x + 1.0) / 2.0 * self.nx as f64 - 0.5;
        let row = (1.0 - y) / 2.0 * self.ny as f64 - 0.5;
        Some((row, col))
    }
}

/// A homogeneous participating medium (haze).
#[derive(Debug, Clone, PartialEq)]
pub struct Medium {
    /// σ_s, 1/m.
    pub scattering_per_m: f64,
    /// σ_a, 1/m.
    pub absorption_per_m: f64,
    /// Henyey–Greenstein g.
    pub anisotropy: f64,
    /// Quadrature nodes per source along each camera ray.
    pub samples: usize,
}

impl Medium {
    /// σ_t = σ_s + σ_a, 1/m.
    #[must_use]
    pub fn extinction_per_m(&self) -> f64 {
        self.scattering_per_m + self.absorption_per_m
    }
}

/// One camera's image: linear radiance, row-major, 3 channels a pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewImage {
    /// Index in [`Scene::cameras`] (`usize::MAX` for a screen's image from
    /// behind, [`behind_image`]).
    pub camera: usize,
    pub nx: usize,
    pub ny: usize,
    /// Radiance (linear RGB; cd/m² in photometric scenes), H × W × 3.
    pub rgb: Vec<f32>,
}

/// The stem of a camera's output files after the scene's name:
/// `view_{label}` (`{scene}_view_{label}.png`, `.npy`).
#[must_use]
pub fn file_part(c: &Camera) -> String {
    format!("view_{}", file_stem(&c.label))
}

/// Radiance (linear RGB) seen along the ray `o + t d` (d unit).
#[must_use]
pub fn radiance_along(scene: &Scene, shader: &PointShader, o: DVec3, d: DVec3) -> [f64; 3] {
    let hit = first_hit(scene, o, d);
    let sigma_t = scene.medium.as_ref().map_or(0.0, Medium::extinction_per_m);
    let mut out = [0.0; 3];
    if let Some(h) = hit {
        let rho = match h.target {
            Target::Surface { index, front } => {
                if front {
                    scene.surfaces[index].reflectance
                } else {
                    // A translucent screen seen from behind: the light it
                    // lets through, diffused (Lambertian on the far side).
                    scene.transmittance.get(index).copied().unwrap_or(0.0)
                }
            }
            Target::Occluder { index } => scene.occluders[index].reflectance,
        };
        if rho > 0.0 {
            // A hair off the solid, on the side the ray came from.
            let p = match h.target {
                Target::Occluder { .. } => h.point + 1.0e-9 * h.normal,
                Target::Surface { .. } => h.point,
            };
            let camera_leg = (-sigma_t * h.t).exp();
            for (k, src) in scene.enabled_sources() {
                // The light arrives on the lit side in both cases.
                let (u, v) = shader.shade(scene, k, p, h.normal);
                if u == 0.0 || v == 0.0 {
                    continue;
                }
                let light_leg = if sigma_t > 0.0 {
                    (-sigma_t * (src.position_m - p).length()).exp()
                } else {
                    1.0
                };
                let l = rho / std::f64::consts::PI * u * v * light_leg * camera_leg;
                for (o, c) in out.iter_mut().zip(src.colour) {
                    *o += l * c;
                }
            }
        }
    }
    if let Some(m) = &scene.medium {
        let t_end = hit.map_or(f64::INFINITY, |h| h.t);
        let fog = fog::in_scattered(scene, m, o, d, t_end);
        for (o, f) in out.iter_mut().zip(fog) {
            *o += f;
        }
    }
    out
}

/// The image of camera `index` of `scene` (rows in parallel; each pixel
/// depends on the scene alone). `progress(1)` after each row.
///
/// # Panics
/// If `index` is not a camera of the scene.
#[must_use]
pub fn render_view(scene: &Scene, index: usize, progress: &(dyn Fn(usize) + Sync)) -> ViewImage {
    let cam = &scene.cameras[index];
    let shader = PointShader::new(scene);
    let mut rgb = vec![0.0f32; cam.nx * cam.ny * 3];
    rgb.par_chunks_mut(cam.nx * 3)
        .enumerate()
        .for_each(|(row, out)| {
            for col in 0..cam.nx {
                let l = radiance_along(scene, &shader, cam.position_m, cam.ray(row, col));
                for k in 0..3 {
                    out[3 * col + k] = l[k] as f32;
                }
            }
            progress(1);
        });
    ViewImage {
        camera: index,
        nx: cam.nx,
        ny: cam.ny,
        rgb,
    }
}

/// The light a translucent surface lets through, as seen from behind:
/// τ E per pixel (linear RGB, irradiance units like the surface's own
/// image), with the columns in the surface's raw order (column 0 at the
/// smallest u). Seen from behind, that is left to right: the surface's
/// figures are drawn from the lit side with right = v × n = −u, so the
/// view from behind is their mirror image. `None` for an opaque surface.
#[must_use]
pub fn behind_image(scene: &Scene, sr: &crate::illuminance::SurfaceRender) -> Option<ViewImage> {
    let t = scene.transmittance.get(sr.surface).copied().unwrap_or(0.0);
    (t > 0.0).then(|| ViewImage {
        camera: usize::MAX,
        nx: sr.nx,
        ny: sr.ny,
        rgb: sr.rgb.iter().map(|&e| (f64::from(e) * t) as f32).collect(),
    })
}

/// The display PNG of [`behind_image`]: the surfaces' tonemapping of τ E.
///
/// # Errors
/// If the PNG encoder fails.
pub fn behind_png(img: &ViewImage, exposure: f64) -> Result<Vec<u8>, String> {
    view_png(img, exposure / std::f64::consts::PI)
}

/// Every camera's image, in camera order.
#[must_use]
pub fn render_views(scene: &Scene, progress: &(dyn Fn(usize) + Sync)) -> Vec<ViewImage> {
    (0..scene.cameras.len())
        .map(|i| render_view(scene, i, progress))
        .collect()
}

/// Rows of every camera (for a progress bar).
#[must_use]
pub fn view_rows(scene: &Scene) -> usize {
    scene.cameras.iter().map(|c| c.ny).sum()
}

/// The display PNG of a view: π L through the surfaces' tonemapping
/// (exposure, Reinhard per channel, sRGB 8-bit).
///
/// # Errors
/// If the PNG encoder fails.
pub fn view_png(img: &ViewImage, exposure: f64) -> Result<Vec<u8>, String> {
    let lut = crate::tonemap::Srgb8::get();
    let k = std::f64::consts::PI * exposure;
    let px: Vec<u8> = img
        .rgb
        .iter()
        .map(|&x| lut.code(crate::tonemap::reinhard(f64::from(x) * k) as f32))
        .collect();
    crate::encode::png_rgb8(&px, img.nx, img.ny)
}

/// The `.npy` of a view: float32 radiance, shape (H, W, 3).
#[must_use]
pub fn view_npy(img: &ViewImage) -> Vec<u8> {
    crate::encode::npy_f32(&img.rgb, &[img.ny, img.nx, 3])
}
