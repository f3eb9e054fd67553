//! Connected-component labelling of a binary mask (what the note does with
//! `scipy.ndimage.label`, whose default structuring element is
//! 4-connected).

/// A connected region of a mask.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Pixel indices (row-major), in scan order of discovery.
    pub pixels: Vec<usize>,
    pub min_row: usize,
    pub max_row: usize,
    pub min_col: usize,
    pub max_col: usize,
}

/// Label the `true` pixels of a `nx` × `ny` row-major mask into connected
/// regions, 4- or 8-connected. Regions come in the order of their first
/// pixel in a row-major scan, so the result is deterministic.
#[must_use]
pub fn label(mask: &[bool], nx: usize, ny: usize, eight: bool) -> Vec<Region> {
    let n = mask.len().min(nx * ny);
    let mut out = Vec::new();
    flood(n, nx, ny, eight, |i| mask[i], |f| out.push(f.region), true);
    out
}

/// [`label`] of the pixels `i < nx * ny` where `is_set(i)`, without a mask
/// image.
#[must_use]
pub fn label_where(
    nx: usize,
    ny: usize,
    eight: bool,
    is_set: impl Fn(usize) -> bool,
) -> Vec<Region> {
    let mut out = Vec::new();
    flood(nx * ny, nx, ny, eight, is_set, |f| out.push(f.region), true);
    out
}

/// Sizes (pixel counts) of the regions [`label_where`] finds, in the same
/// order, for callers that need nothing else: the pixel lists are never
/// built.
#[must_use]
pub fn region_sizes_where(
    nx: usize,
    ny: usize,
    eight: bool,
    is_set: impl Fn(usize) -> bool,
) -> Vec<usize> {
    let mut out = Vec::new();
    flood(nx * ny, nx, ny, eight, is_set, |f| out.push(f.size), false);
    out
}

/// A region as the flood fill finds it.
struct Found {
    size: usize,
    region: Region,
}

/// The flood fill behind [`label`]: scans pixels `0..n` in row-major
/// order and hands each new region to `found`. With `with_pixels`, each
/// region's pixel list is filled and put in row-major order; without, the
/// region's bounds and size are still exact but its pixel list is empty.
fn flood(
    n: usize,
    nx: usize,
    ny: usize,
    eight: bool,
    is_set: impl Fn(usize) -> bool,
    mut found: impl FnMut(Found),
    with_pixels: bool,
) {
    // Number (from 1) of the region each pixel belongs to; 0: not seen yet.
    // Knowing which region a pixel belongs to lets a region's pixels be
    // collected in scan order from its bounding box instead of by sorting.
    // Written before it is read: `vec![0; n]` would map the shared zero
    // page, and every page's first write would then need a TLB flush on
    // every core (an interrupt to each, costly on a virtual machine).
    #[allow(clippy::slow_vector_initialization)]
    let mut seen = {
        let mut v = Vec::with_capacity(n);
        v.resize(n, 0u32);
        v
    };
    let mut stack = Vec::new();
    let mut pixels = Vec::new();
    let mut number = 0u32;
    for start in 0..n {
        if seen[start] != 0 || !is_set(start) {
            continue;
        }
        number += 1;
        seen[start] = number;
        stack.push(start);
        pixels.clear();
        let mut reg = Region {
            pixels: Vec::new(),
            min_row: usize::MAX,
            max_row: 0,
            min_col: usize::MAX,
            max_col: 0,
        };
        let mut size = 0;
        while let Some(i) = stack.pop() {
            let (r, c) = (i / nx, i % nx);
            size += 1;
            if with_pixels {
                pixels.push(i);
            }
            reg.min_row = reg.min_row.min(r);
            reg.max_row = reg.max_row.max(r);
            reg.min_col = reg.min_col.min(c);
            reg.max_col = reg.max_col.max(c);
            // The order neighbours are visited in changes neither a
            // region's pixels (they are put in scan order) nor its bounds.
            let mut visit = |j: usize| {
                if j < n && seen[j] == 0 && is_set(j) {
                    seen[j] = number;
                    stack.push(j);
                }
            };
            let (left, right, up, down) = (c > 0, c + 1 < nx, r > 0, r + 1 < ny);
            if left {
                visit(i - 1);
            }
            if right {
                visit(i + 1);
            }
            if up {
                visit(i - nx);
            }
            if down {
                visit(i + nx);
            }
            if eight {
                if up && left {
                    visit(i - nx - 1);
                }
                if up && right {
                    visit(i - nx + 1);
                }
                if down && left {
                    visit(i + nx - 1);
                }
                if down && right {
                    visit(i + nx + 1);
                }
            }
        }
        if with_pixels {
            let box_area = (reg.max_row - reg.min_row + 1) * (reg.max_col - reg.min_col + 1);
            // Reading the bounding box row by row yields the pixels already
            // in scan order; a long thin diagonal region has a box far
            // larger than itself, and is sorted instead.
            if box_area <= 8 * size {
                reg.pixels.reserve_exact(size);
                for r in reg.min_row..=reg.max_row {
                    let first = r * nx + reg.min_col;
                    let row = &seen[first..=r * nx + reg.max_col];
                    for (k, _) in row.iter().enumerate().filter(|&(_, &s)| s == number) {
                        reg.pixels.push(first + k);
                    }
                }
            } else {
                pixels.sort_unstable();
                reg.pixels.extend_from_slice(&pixels);
            }
        }
        found(Found { size, region: reg });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        let ny = rows.len();
        let nx = rows[0].len();
        (
            rows.iter()
                .flat_map(|r| r.chars().map(|c| c == '#'))
                .collect(),
            nx,
            ny,
        )
    }

    #[test]
    fn four_versus_eight_connectivity() {
        let (m, nx, ny) = mask(&["#..", ".#.", "..#"]);
        assert_eq!(label(&m, nx, ny, false).len(), 3);
        assert_eq!(label(&m, nx, ny, true).len(), 1);
    }

    #[test]
    fn regions_and_bounds() {
        let (m, nx, ny) = mask(&["##..#", "##..#", ".....", "..###"]);
        let r = label(&m, nx, ny, false);
        assert_eq!(r.len(), 3);
        assert_eq!(r[0].pixels.len(), 4);
        assert_eq!(
            (r[0].min_row, r[0].max_row, r[0].min_col, r[0].max_col),
            (0, 1, 0, 1)
        );
        assert_eq!(r[1].pixels, vec![4, 9]);
        assert_eq!(r[2].pixels.len(), 3);
    }

    #[test]
    fn empty_and_full() {
        assert!(label(&[false; 6], 3, 2, false).is_empty());
        assert_eq!(label(&[true; 6], 3, 2, false).len(), 1);
    }
}
