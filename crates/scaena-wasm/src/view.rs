//! The audience view and the timeline in the page (issue 20): the Lab's
//! audience panel and its time slider call these through their own export,
//! [`scaena_view_call`], on the same input and output buffers as
//! [`crate::scaena_call`] (`web/audience.js`, the worker's `view` message).
//!
//! * [`ViewOp::Image`]: `{ scene, camera?, seat?, columns? }` → binary (as
//!   the render answers, `wire.rs`): a header (the camera used, the
//!   scene's camera labels, whether the scene has a medium) and the image's
//!   RGBA at block offset 0. The pixels are those of the PNG `scaena
//!   render` writes for that camera ([`scaena::view::render_view`], then
//!   [`scaena::view::view_png`]'s arithmetic: π L × exposure, Reinhard per
//!   channel, sRGB 8-bit; alpha 255), at `columns` pixels across (the
//!   camera's own aspect; its own resolution without `columns`). Without
//!   `seat` the view is from camera `camera` (default 0) of the scene; with
//!   `seat`, or when the scene has no camera, from that seat (default
//!   [`default_seat`]).
//! * [`ViewOp::At`]: `{ scene, time_s }` → JSON `{ end_s, moving, sources,
//!   occluders }`: the scene at `time_s` by the library's
//!   [`scaena::view::keyframe::Timeline`] (what `scaena animate` renders at
//!   that time): for each source the timeline moves, its index and its
//!   `position_m`, `aim_at_m`, `intensity`; for each occluder, its index and
//!   the whole occluder. The page writes these into its scene and keeps the
//!   keyframes.
//! * [`ViewOp::Carry`]: `{ scene, time_s }` → JSON `{ moved, keyframe }`:
//!   the keyframes after an edit made at `time_s`
//!   ([`scaena::view::keyframe::carry_edits`]: an item moved by hand moves
//!   at every time).

use crate::wire::Binary;
use crate::{Failure, LIMITS, checked_file, file_of, request};
use scaena::scene::file::CameraFile;
use scaena::scene::{NoFiles, Scene, SceneFile, resolve_scene};
use scaena::view::keyframe::{Field, Timeline, carry_edits};
use serde::{Deserialize, Serialize};

/// The operations of [`handle`] (the numbers [`scaena_view_call`] takes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ViewOp {
    Image = 1,
    At = 2,
    Carry = 3,
}

impl ViewOp {
    #[must_use]
    pub fn from_u32(n: u32) -> Option<ViewOp> {
        Some(match n {
            1 => ViewOp::Image,
            2 => ViewOp::At,
            3 => ViewOp::Carry,
            _ => return None,
        })
    }
}

/// Most columns of the panel's image.
pub const MAX_COLUMNS: usize = 1280;
/// The seat's columns and rows when the scene has no camera.
pub const SEAT_RESOLUTION: [u64; 2] = [320, 180];

/// Where the Lab's audience panel looks from when the scene has no camera:
/// a seated eye (1.2 m) in the stalls, 6 m in front of the stage's origin
/// on the centre line, looking at the centre of the scene's first surface
/// (the note's wall: (0, 2, 5) m), or at (0, 1.5, 5) m without one; a 30°
/// vertical field of view, 16:9.
#[must_use]
pub fn default_seat(file: &SceneFile) -> CameraFile {
    let look_at_m = file
        .surfaces
        .first()
        .map_or([0.0, 1.5, 5.0], |s| s.centre_m);
    CameraFile {
        label: Some("seat".into()),
        position_m: [0.0, 1.2, -6.0],
        look_at_m,
        fov_deg: 30.0,
        resolution: SEAT_RESOLUTION,
    }
}

#[derive(Deserialize)]
struct Seat {
    position_m: [f64; 3],
    look_at_m: [f64; 3],
    #[serde(default)]
    fov_deg: Option<f64>,
}

#[derive(Deserialize)]
struct ImageReq {
    scene: serde_json::Value,
    #[serde(default)]
    camera: usize,
    #[serde(default)]
    seat: Option<Seat>,
    #[serde(default)]
    columns: Option<usize>,
}

#[derive(Serialize)]
struct CameraOut {
    label: String,
    position_m: [f64; 3],
    look_at_m: [f64; 3],
    fov_deg: f64,
    nx: usize,
    ny: usize,
}

/// The scene resolved with camera `cam` as its only camera.
fn with_camera(mut file: SceneFile, cam: CameraFile) -> Result<Scene, Failure> {
    file.cameras = vec![cam];
    checked_file(&file)
}

/// The display pixels of a view, RGBA: the arithmetic of
/// [`scaena::view::view_png`] (π L × exposure, Reinhard, sRGB), alpha 255.
#[must_use]
pub fn view_rgba(img: &scaena::view::ViewImage, exposure: f64) -> Vec<u8> {
    let lut = scaena::tonemap::Srgb8::get();
    let k = std::f64::consts::PI * exposure;
    let mut out = Vec::with_capacity(img.nx * img.ny * 4);
    for px in img.rgb.chunks_exact(3) {
        for &x in px {
            out.push(lut.code(scaena::tonemap::reinhard(f64::from(x) * k) as f32));
        }
        out.push(255);
    }
    out
}

fn image(r: ImageReq) -> Result<Binary, Failure> {
    let file = file_of(&r.scene)?;
    let labels: Vec<String> = file
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.label
                .clone()
                .unwrap_or_else(|| format!("camera {}", i + 1))
        })
        .collect();
    let seated = r.seat.is_some() || file.cameras.is_empty();
    let mut cam = if let Some(s) = &r.seat {
        let mut c = file
            .cameras
            .get(r.camera)
            .cloned()
            .unwrap_or_else(|| default_seat(&file));
        c.label = Some("seat".into());
        c.position_m = s.position_m;
        c.look_at_m = s.look_at_m;
        if let Some(f) = s.fov_deg {
            c.fov_deg = f;
        }
        c
    } else if file.cameras.is_empty() {
        default_seat(&file)
    } else {
        file.cameras.get(r.camera).cloned().ok_or_else(|| {
            Failure::bad(format!(
                "camera {}: the scene has {} camera(s)",
                r.camera,
                file.cameras.len()
            ))
        })?
    };
    if let Some(cols) = r.columns {
        if cols == 0 || cols > MAX_COLUMNS {
            return Err(Failure::bad(format!(
                "columns: between 1 and {MAX_COLUMNS}, got {cols}"
            )));
        }
        let [nx, ny] = cam.resolution;
        let rows = ((cols as f64) * ny.max(1) as f64 / nx.max(1) as f64)
            .round()
            .max(1.0);
        cam.resolution = [cols as u64, rows as u64];
    }
    if cam.resolution[0].saturating_mul(cam.resolution[1]) > LIMITS.max_pixels as u64 {
        return Err(Failure::too_large(
            Some("camera.resolution"),
            format!(
                "{} × {} pixels is more than the Lab's audience panel draws ({}); lower its resolution",
                cam.resolution[0], cam.resolution[1], LIMITS.max_pixels
            ),
        ));
    }
    let scene = with_camera(file, cam)?;
    let img = scaena::view::render_view(&scene, 0, &|_| {});
    let c = &scene.cameras[0];
    let header = serde_json::json!({
        "camera": CameraOut {
            label: c.label.clone(),
            position_m: c.position_m.to_array(),
            look_at_m: c.look_at_m.to_array(),
            fov_deg: c.fov_deg,
            nx: c.nx,
            ny: c.ny,
        },
        "cameras": labels,
        "seat": seated,
        "medium": scene.medium.is_some(),
        "exposure": scene.settings.exposure,
        "rgba_u8": 0,
    });
    Ok(Binary {
        header,
        block: view_rgba(&img, scene.settings.exposure),
    })
}

#[derive(Deserialize)]
struct TimeReq {
    scene: serde_json::Value,
    time_s: f64,
}

/// The labels as the timeline takes them.
fn strs(labels: &[String]) -> Vec<&str> {
    labels.iter().map(String::as_str).collect()
}

/// The file, its resolved labels and its timeline.
fn timeline(
    value: &serde_json::Value,
) -> Result<(SceneFile, Vec<String>, Vec<String>, Timeline), Failure> {
    let file = file_of(value)?;
    let scene = resolve_scene(&file, &NoFiles).map_err(|e| Failure::scene(&e))?;
    let s: Vec<String> = scene.sources.iter().map(|s| s.label.clone()).collect();
    let o: Vec<String> = scene.occluders.iter().map(|o| o.label.clone()).collect();
    let tl = Timeline::of(&file, &strs(&s), &strs(&o)).map_err(|e| Failure::scene(&e))?;
    Ok((file, s, o, tl))
}

fn time_of(t: f64) -> Result<f64, Failure> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(Failure::bad(format!(
            "time_s: a finite number of seconds, 0 or more, got {t}"
        )))
    }
}

fn at(r: &TimeReq) -> Result<serde_json::Value, Failure> {
    let t = time_of(r.time_s)?;
    let (file, _, _, tl) = timeline(&r.scene)?;
    let still = tl.file_at(&file, t);
    let mut sources: Vec<usize> = tl.follows.iter().map(|f| f.source).collect();
    let mut occluders = Vec::new();
    for track in &tl.tracks {
        match track.field {
            Field::SourcePosition(i) | Field::SourceAim(i) | Field::SourceIntensity(i) => {
                sources.push(i)
            }
            Field::OccluderPosition(i) => occluders.push(i),
        }
    }
    sources.sort_unstable();
    sources.dedup();
    occluders.sort_unstable();
    occluders.dedup();
    let sources: Vec<serde_json::Value> = sources
        .iter()
        .filter_map(|&i| {
            let s = still.sources.get(i)?;
            Some(serde_json::json!({
                "index": i,
                "position_m": s.position_m,
                "aim_at_m": s.aim_at_m,
                "intensity": s.intensity,
            }))
        })
        .collect();
    let occluders: Vec<serde_json::Value> = occluders
        .iter()
        .filter_map(|&i| {
            Some(serde_json::json!({ "index": i, "occluder": still.occluders.get(i)? }))
        })
        .collect();
    Ok(serde_json::json!({
        "time_s": t,
        "end_s": tl.end_s(),
        "moving": !tl.is_empty(),
        "sources": sources,
        "occluders": occluders,
    }))
}

fn carry(r: &TimeReq) -> Result<serde_json::Value, Failure> {
    let t = time_of(r.time_s)?;
    let (file, s, o, _) = timeline(&r.scene)?;
    let (out, moved) =
        carry_edits(&file, t, &strs(&s), &strs(&o)).map_err(|e| Failure::scene(&e))?;
    Ok(serde_json::json!({ "moved": moved, "keyframe": out.keyframes }))
}

fn json(v: &serde_json::Value) -> Vec<u8> {
    v.to_string().into_bytes()
}

/// Run one view operation. `Ok` bytes are the answer, `Err` an error answer.
///
/// # Errors
/// Bad input of any kind, with the library's messages.
pub fn handle(op: ViewOp, input: &[u8]) -> Result<Vec<u8>, Failure> {
    match op {
        ViewOp::Image => Ok(image(request(input)?)?.to_bytes()),
        ViewOp::At => Ok(json(&at(&request(input)?)?)),
        ViewOp::Carry => Ok(json(&carry(&request(input)?)?)),
    }
}

/// Run view operation `op` on the request in the input buffer (the one
/// [`crate::scaena_input`] gives). 0: the output holds the answer; 1: it
/// holds an error (JSON); 2: no such operation.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn scaena_view_call(op: u32) -> u32 {
    crate::call(ViewOp::from_u32(op), handle)
}
