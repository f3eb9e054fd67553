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
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len().min(nx * ny) {
        if !mask[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut reg = Region {
            pixels: Vec::new(),
            min_row: usize::MAX,
            max_row: 0,
            min_col: usize::MAX,
            max_col: 0,
        };
        while let Some(i) = stack.pop() {
            let (r, c) = (i / nx, i % nx);
            reg.pixels.push(i);
            reg.min_row = reg.min_row.min(r);
            reg.max_row = reg.max_row.max(r);
            reg.min_col = reg.min_col.min(c);
            reg.max_col = reg.max_col.max(c);
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    if (dr == 0 && dc == 0) || (!eight && dr != 0 && dc != 0) {
                        continue;
                    }
                    let (rr, cc) = (r as i64 + dr, c as i64 + dc);
                    if rr < 0 || cc < 0 || rr >= ny as i64 || cc >= nx as i64 {
                        continue;
                    }
                    let j = rr as usize * nx + cc as usize;
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        reg.pixels.sort_unstable();
        out.push(reg);
    }
    out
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
