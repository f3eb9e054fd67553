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
    // Pieces of 16 Ki values each go through a plain loop (no per-value
    // work of the parallel iterator).
    const PIECE: usize = 1 << 14;
    let lut = crate::tonemap::Srgb8::get();
    let mut px = vec![0u8; sr.rgb.len()];
    px.par_chunks_mut(PIECE)
        .zip(sr.rgb.par_chunks(PIECE))
        .for_each(|(out, rgb)| {
            for (o, &x) in out.iter_mut().zip(rgb) {
                *o = lut.code(crate::tonemap::reinhard(f64::from(x) * exposure) as f32);
            }
        });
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

/// Room for the rows of the CSV formatted as one block, into one reusable
/// buffer: as many rows as their longest possible text fits in 64 KB, and
/// at least one (one row of a surface 800 pixels wide, many of a small
/// one; the text itself is usually about half that). Small blocks keep the
/// buffers small: each is zeroed once, and fresh memory costs a page fault
/// every 4 KB (256 KB blocks cost 600 more faults on note-b at 800 × 400).
const CSV_BLOCK_BYTES: usize = 1 << 16;

/// Blocks formatted at a time by [`write_surface_csv`] (in parallel) while
/// the blocks before them are written, so that a large CSV streams through
/// a few megabytes instead of being held whole.
const CSV_WINDOW_BLOCKS: usize = 8;

/// Write the CSV of [`surface_csv`] to `w`.
///
/// The text is formatted a window of blocks at a time, in parallel, into
/// buffers that are reused from window to window; while one window is
/// written to `w` (on the calling thread), the next is being formatted.
/// Each block reaches `w` in one `write_all` (about 40 KB, one row, for a
/// surface 800 pixels wide), so `w` needs no buffering of its own.
///
/// # Errors
/// Whatever `w` returns.
pub fn write_surface_csv(
    surface: &Surface,
    sr: &SurfaceRender,
    w: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    let rows = CsvRows::new(surface, sr);
    w.write_all(rows.header.as_bytes())?;
    let row_bytes = rows.max_row_bytes();
    let per_block = (CSV_BLOCK_BYTES / row_bytes.max(1)).max(1);
    let per_window = per_block * CSV_WINDOW_BLOCKS;
    // The blocks of the window that starts at row `first`, into `bufs`
    // (one buffer and the length of its text per block).
    let format = |bufs: &mut Vec<(Vec<u8>, usize)>, first: usize| {
        let last = (first + per_window).min(sr.ny);
        let blocks = (last - first).div_ceil(per_block);
        bufs.resize_with(blocks, Default::default);
        bufs.par_iter_mut().enumerate().for_each(|(b, (buf, len))| {
            let start = first + b * per_block;
            let end = (start + per_block).min(last);
            // Room for the longest text the rows can take (zeroed once:
            // the buffers are reused from window to window).
            let room = (end - start) * row_bytes;
            if buf.len() < room {
                buf.resize(room, 0);
            }
            *len = (start..end).fold(0, |at, r| rows.write_row(r, buf, at));
        });
    };
    let mut ready = Vec::new();
    let mut next = Vec::new();
    format(&mut ready, 0);
    let mut first = per_window;
    while !ready.is_empty() {
        let written = rayon::in_place_scope(|s| {
            if first < sr.ny {
                let next = &mut next;
                s.spawn(move |_| format(next, first));
            } else {
                next.clear();
            }
            ready
                .iter()
                .try_for_each(|(buf, len)| w.write_all(&buf[..*len]))
        });
        written?;
        std::mem::swap(&mut ready, &mut next);
        first += per_window;
    }
    Ok(())
}

/// What [`write_surface_csv`] needs to write any row of the CSV: the header,
/// and the coordinates as text, formatted once per column and per row when
/// the surface is axis-aligned.
struct CsvRows<'a> {
    surface: &'a Surface,
    sr: &'a SurfaceRender,
    /// World axes of the coordinate columns, in order.
    axes: Vec<usize>,
    /// `x_m,y_m,r,g,b` and the like, with its newline.
    header: String,
    /// For an axis-aligned surface, each pixel's line starts with
    /// `first[i]` and `second[j]` (each with its comma), where (i, j) is
    /// (column, row) when u's axis comes first and (row, column) otherwise:
    /// the coordinate along u is the same down a column, the one along v
    /// the same along a row. Both are empty for any other surface, whose
    /// pixels' coordinates are formatted one by one.
    first: Vec<Vec<u8>>,
    second: Vec<Vec<u8>>,
    /// Whether `first` is indexed by column.
    u_first: bool,
}

impl<'a> CsvRows<'a> {
    fn new(surface: &'a Surface, sr: &'a SurfaceRender) -> Self {
        const NAMES: [&str; 3] = ["x_m", "y_m", "z_m"];
        let axes: Vec<usize> = match (world_axis(surface.u), world_axis(surface.v)) {
            (Some(a), Some(b)) => {
                let mut v = vec![a, b];
                v.sort_unstable();
                v
            }
            _ => vec![0, 1, 2],
        };
        let mut header = String::new();
        for &k in &axes {
            header.push_str(NAMES[k]);
            header.push(',');
        }
        header.push_str("r,g,b\n");
        let aligned = axes.len() == 2;
        let along_u = |k: usize| world_axis(surface.u) == Some(k);
        // The coordinates of `p` on the axes along u (or not), joined by
        // commas, and a comma.
        let text = |p: glam::DVec3, on_u: bool| -> Vec<u8> {
            let mut t = Vec::new();
            for (n, &k) in axes.iter().filter(|&&k| along_u(k) == on_u).enumerate() {
                if n > 0 {
                    t.push(b',');
                }
                push_coordinate(p[k], &mut t);
            }
            t.push(b',');
            t
        };
        let (mut first, mut second) = (Vec::new(), Vec::new());
        let u_first = aligned && along_u(axes[0]);
        if aligned {
            let cols = (0..sr.nx).map(|c| text(surface.pixel_centre(0, c), true));
            let rows = (0..sr.ny).map(|r| text(surface.pixel_centre(r, 0), false));
            (first, second) = if u_first {
                (cols.collect(), rows.collect())
            } else {
                (rows.collect(), cols.collect())
            };
        }
        CsvRows {
            surface,
            sr,
            axes,
            header,
            first,
            second,
            u_first,
        }
    }

    /// The most bytes a row can take: [`Self::write_row`] needs that much
    /// room after where it starts.
    fn max_row_bytes(&self) -> usize {
        let longest = |t: &[Vec<u8>]| t.iter().map(Vec::len).max().unwrap_or(0);
        // The coordinates, then three values, each of at most
        // `MAX_NUMBER` bytes and its separator.
        let coords = if self.first.is_empty() {
            (MAX_NUMBER + 1) * self.axes.len()
        } else {
            longest(&self.first) + longest(&self.second)
        };
        self.sr.nx * (coords + 3 * (MAX_NUMBER + 1))
    }

    /// Write the lines of row `r` (one per pixel) into `buf` from `at` on,
    /// and return where they end. `buf` must have [`Self::max_row_bytes`]
    /// of room from `at`.
    fn write_row(&self, r: usize, buf: &mut [u8], at: usize) -> usize {
        let nx = self.sr.nx;
        let mut num = ShortestF32::new();
        let mut coords = ryu::Buffer::new();
        let mut at = at;
        let rgb = &self.sr.rgb[3 * r * nx..3 * (r + 1) * nx];
        for (c, px) in rgb.chunks_exact(3).enumerate() {
            if self.first.is_empty() {
                let p = self.surface.pixel_centre(r, c);
                for &k in &self.axes {
                    at = put(buf, at, coords.format(coordinate(p[k])).as_bytes());
                    buf[at] = b',';
                    at += 1;
                }
            } else {
                let (i, j) = if self.u_first { (c, r) } else { (r, c) };
                at = put(buf, at, &self.first[i]);
                at = put(buf, at, &self.second[j]);
            }
            for (&x, end) in px.iter().zip([b',', b',', b'\n']) {
                at = put(buf, at, num.format(x).as_bytes());
                buf[at] = end;
                at += 1;
            }
        }
        at
    }
}

/// The longest number [`write_surface_csv`] writes: ryu's and zmij's
/// buffers hold 24 bytes.
const MAX_NUMBER: usize = 24;

/// Copy `s` into `buf` at `at` and return where it ends. The short texts
/// of the CSV (numbers, coordinates) go as two overlapping 8-byte copies,
/// which cost a few instructions instead of a call to `memcpy`.
#[inline]
fn put(buf: &mut [u8], at: usize, s: &[u8]) -> usize {
    let n = s.len();
    if (8..=16).contains(&n) {
        buf[at..at + 8].copy_from_slice(&s[..8]);
        buf[at + n - 8..at + n].copy_from_slice(&s[n - 8..]);
    } else {
        buf[at..at + n].copy_from_slice(s);
    }
    at + n
}

/// A coordinate as the CSV writes it: metres rounded to 0.01 mm (pixel
/// centres are exact to that), with no minus sign on zero, for ryu's
/// shortest round-trip text.
fn coordinate(v: f64) -> f64 {
    let v = (v * 1e5).round() / 1e5;
    if v == 0.0 { 0.0 } else { v }
}

/// Append [`coordinate`]`(v)` as text to `out`.
fn push_coordinate(v: f64, out: &mut Vec<u8>) {
    out.extend_from_slice(ryu::Buffer::new().format(coordinate(v)).as_bytes());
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

    #[inline]
    fn format(&mut self, x: f32) -> &str {
        // NaN fails the comparison and goes to ryu.
        if x.abs() < Self::ZMIJ_BELOW {
            self.zmij.format_finite(x)
        } else {
            self.ryu.format(x)
        }
    }
}

/// Standard base64, with padding (for data URIs in self-contained SVG and
/// HTML).
#[must_use]
pub fn base64(bytes: &[u8]) -> String {
    let mut out = String::new();
    base64_into(bytes, &mut out);
    out
}

/// [`base64()`], appended to `out` (no copy of the text on the way).
pub fn base64_into(bytes: &[u8], out: &mut String) {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode_string(bytes, out);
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

    /// The CSV as it was first written: a `String` per row, one value at a
    /// time (the reference for the buffered writer).
    fn csv_reference(surface: &Surface, sr: &SurfaceRender) -> String {
        let names = ["x_m", "y_m", "z_m"];
        let axes: Vec<usize> = match (world_axis(surface.u), world_axis(surface.v)) {
            (Some(a), Some(b)) => {
                let mut v = vec![a, b];
                v.sort_unstable();
                v
            }
            _ => vec![0, 1, 2],
        };
        let mut out: String = axes.iter().map(|&k| format!("{},", names[k])).collect();
        out.push_str("r,g,b\n");
        let fmt = |v: f64| ryu::Buffer::new().format(coordinate(v)).to_string();
        for r in 0..sr.ny {
            for c in 0..sr.nx {
                let p = surface.pixel_centre(r, c);
                for &k in &axes {
                    out.push_str(&fmt(p[k]));
                    out.push(',');
                }
                let i = 3 * (r * sr.nx + c);
                for ch in 0..3 {
                    out.push_str(ryu::Buffer::new().format(sr.rgb[i + ch]));
                    out.push(if ch == 2 { '\n' } else { ',' });
                }
            }
        }
        out
    }

    #[test]
    fn csv_equals_the_reference() {
        use glam::DVec3;
        let odd = [
            0.0,
            -0.0,
            f32::NAN,
            f32::INFINITY,
            1e13,
            -2.5e20,
            1e-7,
            f32::from_bits(1),
            123_456_790.0,
        ];
        // Front wall, side wall (v's axis comes first), tilted panel; the
        // first spans several windows of blocks.
        let surfaces = [
            (DVec3::X, DVec3::Y, 37, 1000),
            (DVec3::Z, DVec3::Y, 5, 7),
            (DVec3::X, DVec3::new(0.0, 0.6, 0.8), 9, 4),
        ];
        for (u, v, nx, ny) in surfaces {
            let surface = Surface {
                label: "s".into(),
                centre_m: DVec3::new(0.25, 3.0, -1.0),
                normal: u.cross(v),
                u,
                v,
                width_m: 6.0,
                height_m: 4.0,
                nx,
                ny,
                reflectance: 0.5,
            };
            let rgb = (0..3 * nx * ny)
                .map(|i| match i % 101 {
                    k if k < odd.len() => odd[k],
                    k => (i as f32).sqrt() * 0.137 + k as f32 * 1e-3,
                })
                .collect();
            let sr = SurfaceRender {
                surface: 0,
                nx,
                ny,
                layers: Vec::new(),
                rgb,
            };
            assert_eq!(surface_csv(&surface, &sr), csv_reference(&surface, &sr));
        }
    }

    #[test]
    fn base64_is_the_standard_alphabet_with_padding() {
        const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let bytes: Vec<u8> = (0..=255u8).chain((0..=255u8).rev().step_by(3)).collect();
        for n in [0, 1, 2, 3, 100, 254, bytes.len()] {
            let mut want = String::new();
            for ch in bytes[..n].chunks(3) {
                let b = [ch[0], *ch.get(1).unwrap_or(&0), *ch.get(2).unwrap_or(&0)];
                let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
                for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
                    let c = T[(v >> shift) as usize & 63] as char;
                    want.push(if i <= ch.len() { c } else { '=' });
                }
            }
            assert_eq!(base64(&bytes[..n]), want);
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
