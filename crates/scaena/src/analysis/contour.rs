//! Iso-lines of a scalar field on the pixel grid (marching squares), and
//! their length. Used for the shadow edge (v = 0.5) and for figures.

/// Marching-squares segments of the level `level` of a row-major scalar
/// field, in (col, row) pixel-centre coordinates. Cells where `mask` is
/// false at any corner are skipped.
#[must_use]
pub fn contour_segments(
    f: &[f32],
    nx: usize,
    ny: usize,
    level: f32,
    mask: &impl Fn(usize) -> bool,
) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    if nx < 2 || ny < 2 {
        return out;
    }
    march(
        nx,
        ny,
        level,
        |r, row| row.copy_from_slice(&f[r * nx..(r + 1) * nx]),
        |r, c| mask(r * nx + c),
        |s| out.push(s),
    );
    out
}

/// The marching-squares walk behind [`contour_segments`] and
/// [`contour_length_m`], on a `nx` × `ny` grid whose rows are filled on
/// demand by `fill_row(row, buffer)` (so that the padded field of
/// [`contour_length_m`] never has to exist as a whole image). `masked(row,
/// col)` says whether a grid point takes part. Segments are emitted in cell
/// scan order (row-major), the order callers sum lengths in.
///
/// Most cells carry no line: those are rejected from their four values
/// alone, before the (costlier) mask is asked, which changes nothing in the
/// result since both tests only skip cells. The rejection itself works on
/// whole rows: each grid point's side of the level (`x < level`) is found
/// once per row, not once for each of the four cells it is a corner of,
/// and the cells of a row pair are skipped eight at a time where none
/// crosses the level — on a large image almost all of them.
fn march(
    nx: usize,
    ny: usize,
    level: f32,
    mut fill_row: impl FnMut(usize, &mut [f32]),
    masked: impl Fn(usize, usize) -> bool,
    mut emit: impl FnMut([f64; 4]),
) {
    if nx < 2 || ny < 2 {
        return;
    }
    let mut top = vec![0.0f32; nx];
    let mut bottom = vec![0.0f32; nx];
    // 1 where the grid point lies below the level, per row.
    let mut top_below = vec![0u8; nx];
    let mut bottom_below = vec![0u8; nx];
    // Per cell of the row pair: how many of its corners lie below the
    // level (0 to 4), padded with 0 to whole words of eight cells.
    let words = (nx - 1).div_ceil(8);
    let mut corners = vec![0u8; words * 8];
    let below_of = |row: &[f32], out: &mut [u8]| {
        for (b, &x) in out.iter_mut().zip(row) {
            *b = u8::from(x < level);
        }
    };
    fill_row(0, &mut top);
    below_of(&top, &mut top_below);
    for r in 0..ny - 1 {
        fill_row(r + 1, &mut bottom);
        below_of(&bottom, &mut bottom_below);
        for (c, n) in corners[..nx - 1].iter_mut().enumerate() {
            *n = top_below[c] + top_below[c + 1] + bottom_below[c] + bottom_below[c + 1];
        }
        for (w, word) in corners.chunks_exact(8).enumerate() {
            // Cells entirely on one side of the level carry no line: 0 or
            // 4 corners below, the counts with both low bits clear.
            let bits = u64::from_le_bytes(word.try_into().unwrap_or([0; 8]));
            if bits & 0x0303_0303_0303_0303 == 0 {
                continue;
            }
            for (k, &count) in word.iter().enumerate() {
                if count & 3 == 0 {
                    continue;
                }
                let c = w * 8 + k;
                if !(masked(r, c) && masked(r, c + 1) && masked(r + 1, c + 1) && masked(r + 1, c)) {
                    continue;
                }
                cell_segments(
                    level,
                    r,
                    c,
                    [top[c], top[c + 1], bottom[c + 1], bottom[c]],
                    &mut emit,
                );
            }
        }
        std::mem::swap(&mut top, &mut bottom);
        std::mem::swap(&mut top_below, &mut bottom_below);
    }
}

/// The segments of one marching-squares cell at row `r`, column `c` whose
/// corner values `v` are (top left, top right, bottom right, bottom left).
fn cell_segments(level: f32, r: usize, c: usize, v: [f32; 4], emit: &mut impl FnMut([f64; 4])) {
    let pos = [
        (c as f64, r as f64),
        (c as f64 + 1.0, r as f64),
        (c as f64 + 1.0, r as f64 + 1.0),
        (c as f64, r as f64 + 1.0),
    ];
    let mut pts = [(0.0f64, 0.0f64); 4];
    let mut np = 0;
    for e in 0..4 {
        let (a, b) = (e, (e + 1) % 4);
        let (va, vb) = (v[a], v[b]);
        if (va < level) != (vb < level) {
            let t = f64::from((level - va) / (vb - va));
            pts[np] = (
                pos[a].0 + t * (pos[b].0 - pos[a].0),
                pos[a].1 + t * (pos[b].1 - pos[a].1),
            );
            np += 1;
        }
    }
    if np == 2 {
        emit([pts[0].0, pts[0].1, pts[1].0, pts[1].1]);
    } else if np == 4 {
        emit([pts[0].0, pts[0].1, pts[1].0, pts[1].1]);
        emit([pts[2].0, pts[2].1, pts[3].0, pts[3].1]);
    }
}

/// Clip the segment [x0, y0, x1, y1] to the box [lo_x, hi_x] × [lo_y, hi_y]
/// (Liang–Barsky); None when nothing is left.
fn clip_segment(s: [f64; 4], lo_x: f64, hi_x: f64, lo_y: f64, hi_y: f64) -> Option<[f64; 4]> {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, s[0] - lo_x),
        (dx, hi_x - s[0]),
        (-dy, s[1] - lo_y),
        (dy, hi_y - s[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r)
            } else {
                t1 = t1.min(r)
            }
        }
    }
    (t1 > t0).then(|| {
        [
            s[0] + t0 * dx,
            s[1] + t0 * dy,
            s[0] + t1 * dx,
            s[1] + t1 * dy,
        ]
    })
}

/// Length in metres of the level-`level` iso-line within the window, with
/// pixel pitches `pu` (along columns) and `pv` (along rows). The field is
/// extended by one replicated pixel on every side so that the line runs to
/// the window's edge rather than stopping at the outermost pixel centres.
#[must_use]
pub fn contour_length_m(
    f: &[f32],
    nx: usize,
    ny: usize,
    level: f32,
    mask: &impl Fn(usize) -> bool,
    pu: f64,
    pv: f64,
) -> f64 {
    if nx == 0 || ny == 0 {
        return 0.0;
    }
    let (px, py) = (nx + 2, ny + 2);
    // Padded row or column k is the field's row or column k − 1, clamped.
    let src_row = |r: usize| r.saturating_sub(1).min(ny - 1);
    let src_col = |c: usize| c.saturating_sub(1).min(nx - 1);
    let mut segments = Vec::new();
    march(
        px,
        py,
        level,
        |r, row| {
            let line = &f[src_row(r) * nx..(src_row(r) + 1) * nx];
            row[0] = line[0];
            row[1..=nx].copy_from_slice(line);
            row[nx + 1] = line[nx - 1];
        },
        |r, c| mask(src_row(r) * nx + src_col(c)),
        |s| segments.push(s),
    );
    segments
        .into_iter()
        .filter_map(|s| {
            clip_segment(
                [s[0] - 1.0, s[1] - 1.0, s[2] - 1.0, s[3] - 1.0],
                -0.5,
                nx as f64 - 0.5,
                -0.5,
                ny as f64 - 0.5,
            )
        })
        .map(|s| ((s[2] - s[0]) * pu).hypot((s[3] - s[1]) * pv))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_and_diagonal_edges_have_their_true_length() {
        // Vertical step between columns 4 and 5 of a 10 x 6 field.
        let (nx, ny) = (10, 6);
        let f: Vec<f32> = (0..nx * ny)
            .map(|i| if i % nx < 5 { 0.0 } else { 1.0 })
            .collect();
        let l = contour_length_m(&f, nx, ny, 0.5, &|_| true, 0.1, 0.1);
        assert!((l - 0.6).abs() < 1e-9, "{l}"); // the full 6 rows
        // A linear ramp along the diagonal: iso-line at 45 degrees.
        let g: Vec<f32> = (0..nx * nx).map(|i| ((i % nx) + (i / nx)) as f32).collect();
        let l = contour_length_m(&g, nx, nx, 9.5, &|_| true, 1.0, 1.0);
        assert!(
            (l - 9.5 * 2f64.sqrt()).abs() < 0.05 * 9.5 * 2f64.sqrt(),
            "{l}"
        ); // x + y = 9.5 across the window (ends replicated)
    }
}
