//! Encoders to bytes and text (the callers write them to files or sockets).

use crate::illuminance::SurfaceRender;
use crate::scene::Surface;

/// PNG (8-bit sRGB, RGB) of an sRGB-encoded image, `nx` × `ny`.
///
/// # Errors
/// If the encoder fails (it does not for valid sizes).
pub fn png_rgb8(pixels: &[u8], nx: usize, ny: usize) -> Result<Vec<u8>, String> {
    if pixels.len() != nx * ny * 3 || nx == 0 || ny == 0 {
        return Err(format!(
            "PNG of {nx} × {ny} needs {} bytes, got {}",
            nx * ny * 3,
            pixels.len()
        ));
    }
    let mut out = Vec::new();
    {
        let w = u32::try_from(nx).map_err(|e| e.to_string())?;
        let h = u32::try_from(ny).map_err(|e| e.to_string())?;
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        enc.set_compression(png::Compression::Fast);
        let mut wr = enc.write_header().map_err(|e| e.to_string())?;
        wr.write_image_data(pixels).map_err(|e| e.to_string())?;
        wr.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// The display PNG of a rendered surface: per-channel Reinhard, sRGB.
///
/// # Errors
/// See [`png_rgb8`].
pub fn surface_png(sr: &SurfaceRender, exposure: f64) -> Result<Vec<u8>, String> {
    use rayon::prelude::*;
    // Tonemapping and the sRGB look-up cost more than the compression:
    // done in parallel (each byte depends only on its own value).
    let lut = crate::tonemap::Srgb8::get();
    let px: Vec<u8> = sr
        .rgb
        .par_iter()
        .with_min_len(1 << 14)
        .map(|&x| lut.code(crate::tonemap::reinhard(f64::from(x) * exposure) as f32))
        .collect();
    png_rgb8(&px, sr.nx, sr.ny)
}

/// NumPy `.npy` (format 1.0) of float32 data with the given C-order shape.
#[must_use]
pub fn npy_f32(data: &[f32], shape: &[usize]) -> Vec<u8> {
    let dims = shape.iter().map(|d| d.to_string()).collect::<Vec<_>>();
    let shape_txt = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_txt}, }}");
    // Magic (6) + version (2) + header length (2) + header + '\n' ≡ 0 mod 64.
    let used = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - used % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Write a NumPy `.npy` of float32 data to `w` without copying the data.
///
/// # Errors
/// Whatever `w` returns.
pub fn write_npy_f32(
    data: &[f32],
    shape: &[usize],
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let header = npy_f32(&[], shape);
    // The header of an empty array differs only in the shape it names.
    w.write_all(&header)?;
    // Each value's four bytes go into their place in a fixed buffer (no
    // growth check per value, so the loop is little more than a copy).
    let mut buf = vec![0u8; 1 << 16];
    for chunk in data.chunks(1 << 14) {
        let bytes = &mut buf[..4 * chunk.len()];
        for (b, v) in bytes.chunks_exact_mut(4).zip(chunk) {
            b.copy_from_slice(&v.to_le_bytes());
        }
        w.write_all(bytes)?;
    }
    Ok(())
}

/// Stream the linear irradiance of a surface as `.npy` (see [`surface_npy`]).
///
/// # Errors
/// Whatever `w` returns.
pub fn write_surface_npy(sr: &SurfaceRender, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    write_npy_f32(&sr.rgb, &[sr.ny, sr.nx, 3], w)
}

/// The linear irradiance of a surface as `.npy`: float32, shape (H, W, 3),
/// row 0 = top of the window (largest v), column 0 = smallest u.
#[must_use]
pub fn surface_npy(sr: &SurfaceRender) -> Vec<u8> {
    npy_f32(&sr.rgb, &[sr.ny, sr.nx, 3])
}

/// Index of the world axis a unit vector runs along, if any.
fn world_axis(a: glam::DVec3) -> Option<usize> {
    crate::scene::world_axis(a).map(|(k, _)| k)
}

/// CSV of the linear irradiance: one line per pixel centre, in the order of
/// the .npy (row-major from the top). When the surface's u and v run along
/// world axes (the note's wall: x and y) the columns are those two
/// coordinates and r, g, b — for the wall `x_m,y_m,r,g,b`; otherwise
/// `x_m,y_m,z_m,r,g,b`.
#[must_use]
pub fn surface_csv(surface: &Surface, sr: &SurfaceRender) -> String {
    let mut out = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = write_surface_csv(surface, sr, &mut out);
    String::from_utf8(out).unwrap_or_default()
}

/// Rows formatted at a time by [`write_surface_csv`] (in parallel), so that
/// a large CSV streams through a few megabytes instead of being held whole.
const CSV_CHUNK_ROWS: usize = 32;

/// Write the CSV of [`surface_csv`] to `w`, a chunk of rows at a time.
///
/// # Errors
/// Whatever `w` returns.
pub fn write_surface_csv(
    surface: &Surface,
    sr: &SurfaceRender,
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    const NAMES: [&str; 3] = ["x_m", "y_m", "z_m"];
    let axes: Vec<usize> = match (world_axis(surface.u), world_axis(surface.v)) {
        (Some(a), Some(b)) => {
            let mut v = vec![a, b];
            v.sort_unstable();
            v
        }
        _ => vec![0, 1, 2],
    };
    let mut head = String::new();
    for &k in &axes {
        head.push_str(NAMES[k]);
        head.push(',');
    }
    head.push_str("r,g,b\n");
    // Coordinates to 0.01 mm (pixel centres are exact to that), formatted once
    // per row and per column where the axis follows only one of them.
    let fmt = |v: f64| {
        let v = (v * 1e5).round() / 1e5;
        ryu::Buffer::new()
            .format(if v == 0.0 { 0.0 } else { v })
            .to_string()
    };
    let aligned = axes.len() == 2;
    let along_u = |k: usize| world_axis(surface.u) == Some(k);
    let col_txt: Vec<String> = (0..sr.nx)
        .map(|c| {
            let p = surface.pixel_centre(0, c);
            axes.iter()
                .filter(|&&k| aligned && along_u(k))
                .map(|&k| fmt(p[k]))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let row_txt: Vec<String> = (0..sr.ny)
        .map(|r| {
            let p = surface.pixel_centre(r, 0);
            axes.iter()
                .filter(|&&k| aligned && !along_u(k))
                .map(|&k| fmt(p[k]))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let u_first = aligned && along_u(axes[0]);
    let row = |r: usize| -> String {
        let mut s = String::with_capacity(sr.nx * 48);
        let mut buf = ShortestF32::new();
        for (c, ctxt) in col_txt.iter().enumerate() {
            if aligned {
                let (a, b) = if u_first {
                    (ctxt, &row_txt[r])
                } else {
                    (&row_txt[r], ctxt)
                };
                s.push_str(a);
                s.push(',');
                s.push_str(b);
                s.push(',');
            } else {
                let p = surface.pixel_centre(r, c);
                for &k in &axes {
                    s.push_str(&fmt(p[k]));
                    s.push(',');
                }
            }
            let i = 3 * (r * sr.nx + c);
            for ch in 0..3 {
                s.push_str(buf.format(sr.rgb[i + ch]));
                s.push(if ch == 2 { '\n' } else { ',' });
            }
        }
        s
    };
    w.write_all(head.as_bytes())?;
    let mut start = 0;
    while start < sr.ny {
        let end = (start + CSV_CHUNK_ROWS).min(sr.ny);
        let chunk: Vec<String> = (start..end).into_par_iter().map(row).collect();
        for line in chunk {
            w.write_all(line.as_bytes())?;
        }
        start = end;
    }
    Ok(())
}

/// Shortest round-trip text of an `f32`, exactly as `ryu::Buffer::format`
/// writes it (the CSV's numbers have always been ryu's), but faster: most
/// values go through zmij, which writes the same text as ryu for every
/// finite `f32` below 2^43 in magnitude (checked for all of them; see the
/// tests). From 1e13 on zmij spells the exponent "e+13" where ryu writes
/// "e13", so large values, infinities and NaN go to ryu.
struct ShortestF32 {
    zmij: zmij::Buffer,
    ryu: ryu::Buffer,
}

impl ShortestF32 {
    /// Below this magnitude zmij and ryu agree (2^43 ≈ 8.8e12).
    const ZMIJ_BELOW: f32 = 8_796_093_022_208.0;

    fn new() -> Self {
        ShortestF32 {
            zmij: zmij::Buffer::new(),
            ryu: ryu::Buffer::new(),
        }
    }

    fn format(&mut self, x: f32) -> &str {
        // NaN fails the comparison and goes to ryu.
        if x.abs() < Self::ZMIJ_BELOW {
            self.zmij.format_finite(x)
        } else {
            self.ryu.format(x)
        }
    }
}

/// Standard base64 (for data URIs in self-contained SVG and HTML).
#[must_use]
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for ch in bytes.chunks(3) {
        let b = [ch[0], *ch.get(1).unwrap_or(&0), *ch.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(T[(n >> 18) as usize & 63] as char);
        out.push(T[(n >> 12) as usize & 63] as char);
        out.push(if ch.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if ch.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_parsable() {
        let b = npy_f32(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &[1, 2, 3]);
        assert_eq!(&b[..6], b"\x93NUMPY");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hl]).unwrap_or("");
        assert!(h.contains("'shape': (1, 2, 3)") && h.ends_with('\n'));
        assert_eq!(b.len(), 10 + hl + 24);
        assert_eq!(
            f32::from_le_bytes([b[10 + hl], b[11 + hl], b[12 + hl], b[13 + hl]]),
            1.0
        );
    }

    #[test]
    fn streamed_npy_equals_the_bytes() {
        let data: Vec<f32> = (0..40_000).map(|i| i as f32 * 0.5).collect();
        let mut out = Vec::new();
        write_npy_f32(&data, &[100, 400], &mut out).unwrap_or_default();
        assert_eq!(out, npy_f32(&data, &[100, 400]));
    }

    #[test]
    fn shortest_f32_is_ryus_text() {
        // Every 997th bit pattern of both signs (the whole range was checked
        // once, exhaustively), plus the edges of the zmij range.
        let mut fast = ShortestF32::new();
        let mut reference = ryu::Buffer::new();
        let edge = ShortestF32::ZMIJ_BELOW;
        let specials = [
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            edge,
            -edge,
            f32::from_bits(edge.to_bits() - 1),
            1e13,
            1e-7,
        ];
        let sampled = (0..u32::MAX).step_by(997).map(f32::from_bits);
        for x in specials.into_iter().chain(sampled) {
            assert_eq!(fast.format(x), reference.format(x), "{x:e}");
        }
    }

    #[test]
    fn base64_known() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }
}
