//! The binary answers of the render operations: a JSON header and a block
//! of bytes the header points into (float32 little-endian layers, RGBA
//! display pixels), so the page gets the floats without JSON or base64:
//!
//! `u32` LE header length · the JSON header · zero padding to a multiple of
//! 4 bytes · the block. Offsets in the header count bytes from the start of
//! the block and are multiples of 4.

use scaena::exchange::SurfaceFrame;
use scaena::illuminance::{Render, SourceLayer};
use scaena::scene::Scene;
use serde::{Deserialize, Serialize};

/// A header and its block.
#[derive(Debug, Clone, PartialEq)]
pub struct Binary {
    pub header: serde_json::Value,
    pub block: Vec<u8>,
}

impl Binary {
    /// The answer's bytes.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = self.header.to_string().into_bytes();
        let start = (4 + header.len()).div_ceil(4) * 4;
        let mut out = Vec::with_capacity(start + self.block.len());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        out.resize(start, 0);
        out.extend_from_slice(&self.block);
        out
    }

    /// `n` float32 values at byte offset `at` of the block.
    ///
    /// # Errors
    /// If they are not all inside the block.
    pub fn floats(&self, at: usize, n: usize) -> Result<Vec<f32>, String> {
        let bytes = at
            .checked_add(4 * n)
            .and_then(|end| self.block.get(at..end))
            .ok_or_else(|| format!("floats {at}+{n} outside the block"))?;
        Ok(bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect())
    }
}

/// Split an answer's bytes into header and block.
///
/// # Errors
/// If the bytes are not such an answer.
pub fn split_binary(bytes: &[u8]) -> Result<Binary, String> {
    let n = bytes
        .get(..4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .ok_or("answer shorter than its header length")?;
    let header = bytes
        .get(4..4 + n)
        .ok_or("answer shorter than its header")?;
    let header: serde_json::Value =
        serde_json::from_slice(header).map_err(|e| format!("answer header: {e}"))?;
    let start = (4 + n).div_ceil(4) * 4;
    Ok(Binary {
        header,
        block: bytes.get(start..).unwrap_or_default().to_vec(),
    })
}

#[derive(Serialize, Deserialize)]
struct LayerOut {
    source: usize,
    #[serde(default)]
    label: String,
    #[serde(default)]
    colour_linear_rgb: [f64; 3],
    unoccluded_f32: usize,
    visibility_f32: usize,
}

#[derive(Serialize)]
struct SurfaceOut<'a> {
    /// Where the image is in the world (the server's answers carry the same).
    #[serde(flatten)]
    frame: SurfaceFrame<'a>,
    layers: Vec<LayerOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rgb_f32: Option<usize>,
    /// The display image: Reinhard per channel after the exposure, sRGB,
    /// 8 bits, alpha 255 — the pixels of the PNG `scaena render` writes.
    #[serde(skip_serializing_if = "Option::is_none")]
    rgba_u8: Option<usize>,
}

#[derive(Serialize, Deserialize)]
struct SurfaceIn {
    layers: Vec<LayerOut>,
}

#[derive(Deserialize)]
struct HeaderIn {
    surfaces: Vec<SurfaceIn>,
}

/// How the rows of an image go into an answer: as they are, or each row
/// reversed (`Mirror { nx }`, `nx` pixels a row; the page shows a surface
/// from its lit side, the mirror image of the raw pixel order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rows {
    AsTheyAre,
    Mirror { nx: usize },
}

/// Put `v` (`k` values a pixel) into the block as little-endian float32,
/// rows as `rows` says; returns where it starts.
fn put_f32(block: &mut Vec<u8>, v: &[f32], rows: Rows, k: usize) -> usize {
    let at = block.len();
    block.reserve(4 * v.len());
    match rows {
        Rows::Mirror { nx } if nx > 0 => {
            for row in v.chunks(nx * k) {
                for px in row.rchunks(k) {
                    for x in px {
                        block.extend_from_slice(&x.to_le_bytes());
                    }
                }
            }
        }
        _ => {
            for x in v {
                block.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    at
}

/// The answer of a render: every surface's layers (`layers`) and, for a
/// whole render (`whole`), its RGB irradiance and display RGBA. Worker 0
/// answers a joined render with `whole` only: the page has the layers
/// already, from the two shares' answers (no copy made twice).
#[must_use]
pub fn layers_out(scene: &Scene, render: &Render, layers: bool, whole: bool) -> Binary {
    answer(scene, render, layers, whole, false)
}

/// The answer of a whole frame: every surface's layers (unless not `layers`), RGB irradiance and
/// display RGBA in one answer, each row reversed with `mirror` (the header
/// says `"mirrored": true` then).
#[must_use]
pub fn frame_out(scene: &Scene, render: &Render, mirror: bool, layers: bool) -> Binary {
    answer(scene, render, layers, true, mirror)
}

fn answer(scene: &Scene, render: &Render, layers: bool, whole: bool, mirror: bool) -> Binary {
    let floats: usize = render
        .surfaces
        .iter()
        .map(|sr| {
            let n = sr.nx * sr.ny;
            (if layers { 2 * n * sr.layers.len() } else { 0 }) + if whole { 4 * n } else { 0 }
        })
        .sum();
    let mut block = Vec::with_capacity(4 * floats);
    let surfaces: Vec<SurfaceOut> = render
        .surfaces
        .iter()
        .map(|sr| {
            let s = &scene.surfaces[sr.surface];
            let rows = if mirror {
                Rows::Mirror { nx: sr.nx }
            } else {
                Rows::AsTheyAre
            };
            let list = if layers { &sr.layers[..] } else { &[] };
            let layers = list
                .iter()
                .map(|l| {
                    let src = &scene.sources[l.source];
                    LayerOut {
                        source: l.source,
                        label: src.label.clone(),
                        colour_linear_rgb: src.colour,
                        unoccluded_f32: put_f32(&mut block, &l.unoccluded, rows, 1),
                        visibility_f32: put_f32(&mut block, &l.visibility, rows, 1),
                    }
                })
                .collect();
            let (rgb_f32, rgba_u8) = if whole {
                let rgb = put_f32(&mut block, &sr.rgb, rows, 3);
                let tone = scaena::tonemap::tonemap_rgb(&sr.rgb, scene.settings.exposure);
                let srgb = scaena::tonemap::to_srgb8(&tone);
                let at = block.len();
                block.reserve(4 * sr.nx * sr.ny);
                let nx = sr.nx.max(1);
                for row in srgb.chunks(3 * nx) {
                    let mut put = |px: &[u8]| block.extend_from_slice(&[px[0], px[1], px[2], 255]);
                    if mirror {
                        row.rchunks_exact(3).for_each(&mut put);
                    } else {
                        row.chunks_exact(3).for_each(&mut put);
                    }
                }
                (Some(rgb), Some(at))
            } else {
                (None, None)
            };
            SurfaceOut {
                frame: SurfaceFrame::of(sr.surface, s),
                layers,
                rgb_f32,
                rgba_u8,
            }
        })
        .collect();
    let mut header = serde_json::json!({
        "scene": scene.name,
        "units": scene.settings.units.illuminance_label(),
        "intensity_unit": scene.settings.units.intensity_label(),
        "exposure": scene.settings.exposure,
        "source_colours": scene.sources.iter().map(|s| s.colour).collect::<Vec<_>>(),
        "surfaces": surfaces,
        "mirrored": mirror,
    });
    if whole {
        // What is valid but probably wrong, as `scaena check` says it (the
        // page shows these beside its own, which it sees before a render).
        header["warnings"] = serde_json::json!(scaena::scene::warnings(scene));
    }
    Binary { header, block }
}

/// Add the layers of another worker's answer to `parts` (one list per
/// surface of `scene`).
///
/// # Errors
/// If the answer does not fit the scene.
pub fn add_layers(
    scene: &Scene,
    other: &Binary,
    parts: &mut [Vec<SourceLayer>],
) -> Result<(), String> {
    let h: HeaderIn =
        serde_json::from_value(other.header.clone()).map_err(|e| format!("layers: {e}"))?;
    if h.surfaces.len() != parts.len() {
        return Err(format!(
            "layers of {} surfaces for a scene of {}",
            h.surfaces.len(),
            parts.len()
        ));
    }
    for ((s, part), surface) in h.surfaces.iter().zip(parts.iter_mut()).zip(&scene.surfaces) {
        let n = surface.pixel_count();
        for l in &s.layers {
            if l.source >= scene.sources.len() || part.iter().any(|p| p.source == l.source) {
                return Err(format!(
                    "layer of source {} given twice or unknown",
                    l.source
                ));
            }
            part.push(SourceLayer {
                source: l.source,
                unoccluded: other.floats(l.unoccluded_f32, n)?,
                visibility: other.floats(l.visibility_f32, n)?,
            });
        }
    }
    Ok(())
}
