//! Animated PNG (APNG) of a sequence of frames: what `scaena animate`
//! writes beside the frames, one per surface and one per camera.
//!
//! The frames are the display PNGs of the stills (each surface's
//! [`crate::encode::surface_png`], each camera's [`super::view_png`]):
//! decoded and written again as the frames of one APNG, so frame k of the
//! animation has exactly the pixels of the k-th still. Every frame shows
//! for the same delay (`numerator / denominator` s, the APNG's own unit),
//! and the animation loops for ever.

use std::io::Cursor;

/// Frame delay of an animation with frames `dt_s` seconds apart, as the
/// APNG's fraction of a second: 1/fps exactly for a whole number of frames
/// a second (up to 1000), else milliseconds (at least 1 ms).
#[must_use]
pub fn frame_delay(dt_s: f64) -> (u16, u16) {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return (1, 1000);
    }
    let fps = 1.0 / dt_s;
    let whole = fps.round();
    if (1.0..=1000.0).contains(&whole) && (fps - whole).abs() < 1e-9 * whole {
        return (1, whole as u16);
    }
    let ms = (dt_s * 1000.0).round().clamp(1.0, f64::from(u16::MAX));
    (ms as u16, 1000)
}

fn decode_rgb8(png_bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let dec = png::Decoder::new(Cursor::new(png_bytes));
    let mut reader = dec.read_info().map_err(|e| e.to_string())?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "a frame too large to decode".to_string())?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return Err(format!(
            "a frame is {:?} {:?}, not 8-bit RGB",
            info.color_type, info.bit_depth
        ));
    }
    buf.truncate(info.buffer_size());
    Ok((info.width, info.height, buf))
}

/// One APNG of the given display PNGs (8-bit RGB, all the same size), each
/// shown for `delay` = (numerator, denominator) seconds, looping.
///
/// # Errors
/// No frames, frames of different sizes, or a frame the decoder or the
/// encoder refuses.
pub fn apng(frames: &[Vec<u8>], delay: (u16, u16)) -> Result<Vec<u8>, String> {
    let first = frames
        .first()
        .ok_or("an animation needs at least one frame")?;
    let (w, h, _) = decode_rgb8(first)?;
    let n = u32::try_from(frames.len()).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.set_compression(png::Compression::Fast);
        enc.set_animated(n, 0).map_err(|e| e.to_string())?;
        enc.set_frame_delay(delay.0, delay.1)
            .map_err(|e| e.to_string())?;
        let mut wr = enc.write_header().map_err(|e| e.to_string())?;
        for (k, f) in frames.iter().enumerate() {
            let (fw, fh, px) = decode_rgb8(f)?;
            if (fw, fh) != (w, h) {
                return Err(format!(
                    "frame {k} is {fw} × {fh}, the first {w} × {h}; an animation's frames share one size"
                ));
            }
            wr.write_image_data(&px).map_err(|e| e.to_string())?;
        }
        wr.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
