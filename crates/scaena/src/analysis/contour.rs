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
    for r in 0..ny - 1 {
        for c in 0..nx - 1 {
            let idx = [
                r * nx + c,
                r * nx + c + 1,
                (r + 1) * nx + c + 1,
                (r + 1) * nx + c,
            ];
            if !idx.iter().all(|&i| mask(i)) {
                continue;
            }
            let v = idx.map(|i| f[i]);
            // Cells entirely on one side of the level carry no line.
            let below = v.iter().filter(|&&x| x < level).count();
            if below == 0 || below == 4 {
                continue;
            }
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
                out.push([pts[0].0, pts[0].1, pts[1].0, pts[1].1]);
            } else if np == 4 {
                out.push([pts[0].0, pts[0].1, pts[1].0, pts[1].1]);
                out.push([pts[2].0, pts[2].1, pts[3].0, pts[3].1]);
            }
        }
    }
    out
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
    let src = |i: usize| {
        let (r, c) = (i / px, i % px);
        let rr = r.saturating_sub(1).min(ny - 1);
        let cc = c.saturating_sub(1).min(nx - 1);
        rr * nx + cc
    };
    let padded: Vec<f32> = (0..px * py).map(|i| f[src(i)]).collect();
    let pmask = |i: usize| mask(src(i));
    contour_segments(&padded, px, py, level, &pmask)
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
