//! Cameras and the medium, from the scene file to resolved values, with
//! the same kind of errors as every other item (the field, what is wrong).

use super::{Camera, MAX_CAMERAS, MAX_MEDIUM_SAMPLES, Medium};
use crate::error::SceneError;
use crate::scene::file::{CameraFile, MediumFile, OccluderFile, SurfaceFile};
use crate::scene::resolve::{finite, in_range, label_of, point, resolution};
use crate::scene::{MAX_WORK, Occluder, Source, Surface, file_stem, quoted};
use glam::DVec3;

/// Default reflectance of a person or a box in the audience view.
pub const DEFAULT_OCCLUDER_REFLECTANCE: f64 = 0.5;

/// The reflectance of an occluder (`occluder[i].reflectance`), 0..1.
pub(crate) fn occluder_reflectance(path: &str, o: &OccluderFile) -> Result<f64, SceneError> {
    let given = match o {
        OccluderFile::Person { reflectance, .. }
        | OccluderFile::Cylinder { reflectance, .. }
        | OccluderFile::Sphere { reflectance, .. }
        | OccluderFile::Box { reflectance, .. } => *reflectance,
    };
    in_range(
        &format!("{path}.reflectance"),
        given.unwrap_or(DEFAULT_OCCLUDER_REFLECTANCE),
        0.0,
        1.0,
        "",
    )
}

/// Each surface's `transmittance` (0..1, default 0), with reflectance +
/// transmittance at most 1.
pub(crate) fn resolve_transmittance(
    files: &[SurfaceFile],
    surfaces: &[Surface],
) -> Result<Vec<f64>, SceneError> {
    files
        .iter()
        .zip(surfaces)
        .enumerate()
        .map(|(i, (f, s))| {
            let path = format!("surface[{i}].transmittance");
            let t = in_range(&path, f.transmittance.unwrap_or(0.0), 0.0, 1.0, "")?;
            if s.reflectance + t > 1.0 + 1e-12 {
                return Err(SceneError::field(
                    path,
                    format!(
                        "{} with reflectance {} sends back and through more light than arrives (the two must add to at most 1); give the screen a lower reflectance",
                        crate::scene::num(t),
                        crate::scene::num(s.reflectance)
                    ),
                ));
            }
            Ok(t)
        })
        .collect()
}

/// `[settings] medium`.
pub(crate) fn resolve_medium(m: Option<&MediumFile>) -> Result<Option<Medium>, SceneError> {
    let Some(m) = m else { return Ok(None) };
    let p = "settings.medium";
    let scattering_per_m = in_range(
        &format!("{p}.scattering_per_m"),
        m.scattering_per_m,
        0.0,
        10.0,
        " per m",
    )?;
    let absorption_per_m = in_range(
        &format!("{p}.absorption_per_m"),
        m.absorption_per_m.unwrap_or(0.0),
        0.0,
        10.0,
        " per m",
    )?;
    let g = finite(&format!("{p}.anisotropy"), m.anisotropy.unwrap_or(0.0))?;
    if !(-0.99..=0.99).contains(&g) {
        return Err(SceneError::field(
            format!("{p}.anisotropy"),
            format!(
                "must be between -0.99 and 0.99 (Henyey–Greenstein g: 0 scatters evenly, towards 1 forwards), got {}",
                crate::scene::num(g)
            ),
        ));
    }
    let samples = m.samples.unwrap_or(64);
    if samples == 0 || samples > MAX_MEDIUM_SAMPLES as u64 {
        return Err(SceneError::field(
            format!("{p}.samples"),
            format!("must be between 1 and {MAX_MEDIUM_SAMPLES}, got {samples}"),
        ));
    }
    Ok(Some(Medium {
        scattering_per_m,
        absorption_per_m,
        anisotropy: g,
        samples: samples as usize,
    }))
}

fn resolve_camera(i: usize, c: &CameraFile, occluders: &[Occluder]) -> Result<Camera, SceneError> {
    let p = format!("camera[{i}]");
    let f = |n: &str| format!("{p}.{n}");
    let label = label_of(&f("label"), c.label.as_ref(), || {
        format!("camera {}", i + 1)
    })?;
    let position_m = point(&f("position_m"), c.position_m)?;
    let look_at_m = point(&f("look_at_m"), c.look_at_m)?;
    let forward = (look_at_m - position_m).try_normalize().ok_or_else(|| {
        SceneError::field(
            f("look_at_m"),
            "is the camera's own position_m: the camera looks nowhere; give the point it looks at",
        )
    })?;
    if forward.cross(DVec3::Y).length() < 1.0e-6 {
        return Err(SceneError::field(
            f("look_at_m"),
            "is straight above or below the camera: the image keeps +y up, so the camera must not look straight up or down",
        ));
    }
    let fov_deg = finite(&f("fov_deg"), c.fov_deg)?;
    if fov_deg <= 0.0 || fov_deg > 170.0 {
        return Err(SceneError::field(
            f("fov_deg"),
            format!(
                "must be more than 0 and at most 170 degrees (the vertical field of view), got {}",
                crate::scene::num(fov_deg)
            ),
        ));
    }
    let (nx, ny) = resolution(&f("resolution"), c.resolution)?;
    for o in occluders {
        for sh in &o.shapes {
            if crate::occluder::distance_to_shape(sh, position_m) == 0.0 {
                return Err(SceneError::field(
                    f("position_m"),
                    format!(
                        "the camera {} is inside occluder {}; move it out",
                        quoted(&label),
                        quoted(&o.label)
                    ),
                ));
            }
        }
    }
    Ok(Camera::new(
        label, position_m, look_at_m, forward, fov_deg, nx, ny,
    ))
}

/// `[[camera]]`: each camera, with unique labels and file names.
pub(crate) fn resolve_cameras(
    files: &[CameraFile],
    surfaces: &[Surface],
    occluders: &[Occluder],
) -> Result<Vec<Camera>, SceneError> {
    if files.len() > MAX_CAMERAS {
        return Err(SceneError::field(
            "camera",
            format!("at most {MAX_CAMERAS} of them, got {}", files.len()),
        ));
    }
    let cameras = files
        .iter()
        .enumerate()
        .map(|(i, c)| resolve_camera(i, c, occluders))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, c) in cameras.iter().enumerate() {
        let stem = super::file_part(c).to_lowercase();
        if let Some(j) = cameras[..i]
            .iter()
            .position(|o| super::file_part(o).to_lowercase() == stem)
        {
            return Err(SceneError::field(
                format!("camera[{i}].label"),
                format!(
                    "{} and camera[{j}].label {} give the same file name (…_{stem}.png); labels must differ in letters or digits",
                    quoted(&c.label),
                    quoted(&cameras[j].label)
                ),
            ));
        }
        if let Some(s) = surfaces
            .iter()
            .find(|s| file_stem(&s.label).to_lowercase() == stem)
        {
            return Err(SceneError::field(
                format!("camera[{i}].label"),
                format!(
                    "gives the file name …_{stem}.png, which surface {} also gives; rename one of them",
                    quoted(&s.label)
                ),
            ));
        }
    }
    Ok(cameras)
}

/// The work of the audience views against [`MAX_WORK`]: per pixel, per
/// enabled source, every sub-source against every solid, and with a
/// medium every quadrature node against every solid.
pub(crate) fn check_work(
    cameras: &[Camera],
    medium: Option<&Medium>,
    sources: &[Source],
    surfaces: &[Surface],
    occluders: &[Occluder],
) -> Result<(), SceneError> {
    let pixels: f64 = cameras.iter().map(|c| (c.nx * c.ny) as f64).sum();
    let solids: usize = occluders.iter().map(|o| o.shapes.len()).sum();
    let per_pixel: f64 = sources
        .iter()
        .filter(|s| s.enabled)
        .map(|s| {
            (s.emitter.subsources() + medium.map_or(0, |m| m.samples)) as f64
                * (solids.max(1)) as f64
        })
        .sum::<f64>()
        + (solids + surfaces.len()) as f64;
    let work = pixels * per_pixel;
    if work > MAX_WORK {
        return Err(SceneError::field(
            "camera",
            format!(
                "the audience views need about {work:.1e} tests, more than the limit of {MAX_WORK:.0e}; use fewer camera pixels, sub-sources or medium samples"
            ),
        ));
    }
    Ok(())
}
