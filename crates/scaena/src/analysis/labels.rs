//! Connected-component labelling of a binary mask (what the note does with
//! `scipy.ndimage.label`, whose default structuring element is
//! 4-connected).
//!
//! The mask is read row by row as *runs* (maximal horizontal stretches of
//! set pixels); runs of neighbouring rows that touch are joined with a
//! union-find. The work is one read of the mask plus a little per run, and
//! no image of labels is ever made: a shadow is a few hundred runs however
//! many pixels it covers.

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
    label_where(nx, ny, eight, |i| i < n && mask[i])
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
    Runs::where_set(nx, ny, eight, is_set).regions(nx)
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
    Runs::where_set(nx, ny, eight, is_set).sizes()
}

/// [`label`] of the pixels of a byte mask (`nx` × `ny`, row-major) that
/// have `bit` set: the masks the analysis keeps, several bits a pixel.
/// Pixels beyond the end of a short mask are not set.
#[must_use]
pub fn label_bits(mask: &[u8], bit: u8, nx: usize, ny: usize, eight: bool) -> Vec<Region> {
    Runs::of_bits(mask, bit, nx, ny, eight).regions(nx)
}

/// The sizes of the regions [`label_bits`] finds, in the same order.
#[must_use]
pub fn region_sizes_bits(mask: &[u8], bit: u8, nx: usize, ny: usize, eight: bool) -> Vec<usize> {
    Runs::of_bits(mask, bit, nx, ny, eight).sizes()
}

/// A run: columns `start..end` of row `row`, all set.
#[derive(Debug, Clone, Copy)]
struct Run {
    row: usize,
    start: usize,
    end: usize,
}

/// The runs of a mask, in row-major scan order, each with the number of
/// its region. Regions are numbered from 0 in the order of their first run,
/// which is the order of their first pixel in a row-major scan.
struct Runs {
    runs: Vec<Run>,
    region: Vec<usize>,
    count: usize,
}

impl Runs {
    /// The runs of the rows `0..ny` that `row_runs(row, push)` reports by
    /// calling `push(start, end)` left to right, joined into regions.
    fn find(
        nx: usize,
        ny: usize,
        eight: bool,
        mut row_runs: impl FnMut(usize, &mut dyn FnMut(usize, usize)),
    ) -> Self {
        let mut runs: Vec<Run> = Vec::new();
        // parent[i]: a run of the same region found no later than run i;
        // a region's root is its first run (see `join`).
        let mut parent: Vec<usize> = Vec::new();
        let mut prev = 0..0;
        if nx > 0 {
            for row in 0..ny {
                let first = runs.len();
                row_runs(row, &mut |start, end| {
                    parent.push(runs.len());
                    runs.push(Run { row, start, end });
                });
                // Join each run with the runs of the row above that touch
                // it: that share a column, or with 8-connectivity are
                // diagonal neighbours at an end. Both rows' runs are sorted
                // and disjoint, so one walk along the row above will do.
                let mut p = prev.start;
                for j in first..runs.len() {
                    let Run { start, end, .. } = runs[j];
                    let (lo, hi) = if eight {
                        (start.saturating_sub(1), end + 1)
                    } else {
                        (start, end)
                    };
                    while p < prev.end && runs[p].end <= lo {
                        p += 1;
                    }
                    let mut q = p;
                    while q < prev.end && runs[q].start < hi {
                        join(&mut parent, j, q);
                        q += 1;
                    }
                }
                prev = first..runs.len();
            }
        }
        let mut region = vec![0; runs.len()];
        let mut count = 0;
        for i in 0..runs.len() {
            let root = root_of(&mut parent, i);
            if root == i {
                region[i] = count;
                count += 1;
            } else {
                // The root is an earlier run, numbered already.
                region[i] = region[root];
            }
        }
        Runs {
            runs,
            region,
            count,
        }
    }

    /// The runs of the pixels `i` where `is_set(i)`.
    fn where_set(nx: usize, ny: usize, eight: bool, is_set: impl Fn(usize) -> bool) -> Self {
        Runs::find(nx, ny, eight, |r, push| {
            runs_where(nx, |c| is_set(r * nx + c), push);
        })
    }

    /// The runs of the pixels of `mask` with `bit` set.
    fn of_bits(mask: &[u8], bit: u8, nx: usize, ny: usize, eight: bool) -> Self {
        Runs::find(nx, ny, eight, |r, push| {
            let first = (r * nx).min(mask.len());
            let row = &mask[first..(first + nx).min(mask.len())];
            runs_of_bits(row, bit, push);
        })
    }

    /// The pixel count of each region.
    fn sizes(&self) -> Vec<usize> {
        let mut sizes = vec![0; self.count];
        for (run, &k) in self.runs.iter().zip(&self.region) {
            sizes[k] += run.end - run.start;
        }
        sizes
    }

    /// Each region with its bounds and its pixels in scan order (the order
    /// of the runs).
    fn regions(&self, nx: usize) -> Vec<Region> {
        let mut out: Vec<Region> = self
            .sizes()
            .into_iter()
            .map(|size| Region {
                pixels: Vec::with_capacity(size),
                min_row: usize::MAX,
                max_row: 0,
                min_col: usize::MAX,
                max_col: 0,
            })
            .collect();
        for (run, &k) in self.runs.iter().zip(&self.region) {
            let reg = &mut out[k];
            reg.min_row = reg.min_row.min(run.row);
            reg.max_row = reg.max_row.max(run.row);
            reg.min_col = reg.min_col.min(run.start);
            reg.max_col = reg.max_col.max(run.end - 1);
            let first = run.row * nx;
            reg.pixels.extend(first + run.start..first + run.end);
        }
        out
    }
}

/// The root of run `i`'s region (halving the path to it on the way).
fn root_of(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Put runs `a` and `b` in one region, whose root is the earlier of the
/// two roots: so a region's root is always its first run.
fn join(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (root_of(parent, a), root_of(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

/// Report the runs of columns `0..nx` where `is_set(col)`.
fn runs_where(nx: usize, is_set: impl Fn(usize) -> bool, push: &mut dyn FnMut(usize, usize)) {
    let mut open = None;
    for c in 0..nx {
        step(&mut open, c, is_set(c), push);
    }
    if let Some(s) = open {
        push(s, nx);
    }
}

/// Report the runs of bytes of `row` that have `bit` set. Eight bytes at a
/// time are passed over where none changes the state (all clear outside a
/// run, all set inside one): on a shadow mask, nearly everywhere.
fn runs_of_bits(row: &[u8], bit: u8, push: &mut dyn FnMut(usize, usize)) {
    let all = u64::from_le_bytes([bit; 8]);
    let mut open = None;
    let words = row.chunks_exact(8);
    let tail = words.remainder();
    let mut c = 0;
    for word in words {
        let bits = u64::from_le_bytes(word.try_into().unwrap_or([0; 8])) & all;
        let steady = if open.is_some() { all } else { 0 };
        if bits != steady {
            for (k, &b) in word.iter().enumerate() {
                step(&mut open, c + k, b & bit != 0, push);
            }
        }
        c += 8;
    }
    for (k, &b) in tail.iter().enumerate() {
        step(&mut open, c + k, b & bit != 0, push);
    }
    if let Some(s) = open {
        push(s, row.len());
    }
}

/// One pixel of a row scan: column `c`, set or not, with `open` the start
/// of the run the scan is in; a run that ends is pushed.
fn step(open: &mut Option<usize>, c: usize, set: bool, push: &mut dyn FnMut(usize, usize)) {
    match (set, *open) {
        (true, None) => *open = Some(c),
        (false, Some(s)) => {
            push(s, c);
            *open = None;
        }
        _ => {}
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

    /// The plain flood fill the runs replace: regions in order of their
    /// first pixel, pixels sorted.
    fn flood(mask: &[bool], nx: usize, ny: usize, eight: bool) -> Vec<Region> {
        let mut seen = vec![false; nx * ny];
        let mut out = Vec::new();
        for start in 0..nx * ny {
            if seen[start] || !mask[start] {
                continue;
            }
            seen[start] = true;
            let mut stack = vec![start];
            let mut pixels = Vec::new();
            while let Some(i) = stack.pop() {
                pixels.push(i);
                let (r, c) = ((i / nx) as i64, (i % nx) as i64);
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        if (dr == 0 && dc == 0) || (!eight && dr != 0 && dc != 0) {
                            continue;
                        }
                        let (rr, cc) = (r + dr, c + dc);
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
            pixels.sort_unstable();
            out.push(Region {
                min_row: pixels.iter().map(|&i| i / nx).min().unwrap_or(0),
                max_row: pixels.iter().map(|&i| i / nx).max().unwrap_or(0),
                min_col: pixels.iter().map(|&i| i % nx).min().unwrap_or(0),
                max_col: pixels.iter().map(|&i| i % nx).max().unwrap_or(0),
                pixels,
            });
        }
        out
    }

    #[test]
    fn runs_find_what_a_flood_fill_finds() {
        let mut next = crate::testing::xorshift64(0x9e37_79b9_7f4a_7c15u64);
        for case in 0..400 {
            let nx = 1 + (next() % 40) as usize;
            let ny = 1 + (next() % 12) as usize;
            // From sparse speckle to nearly full, and long runs.
            let density = next() % 100;
            let mask: Vec<bool> = (0..nx * ny).map(|_| next() % 100 < density).collect();
            let bytes: Vec<u8> = mask.iter().map(|&b| u8::from(b) << 2 | 1).collect();
            for eight in [false, true] {
                let want = flood(&mask, nx, ny, eight);
                assert_eq!(label(&mask, nx, ny, eight), want, "case {case}");
                assert_eq!(label_bits(&bytes, 4, nx, ny, eight), want, "case {case}");
                let sizes: Vec<usize> = want.iter().map(|r| r.pixels.len()).collect();
                assert_eq!(region_sizes_bits(&bytes, 4, nx, ny, eight), sizes);
                assert_eq!(region_sizes_where(nx, ny, eight, |i| mask[i]), sizes);
            }
        }
    }

    #[test]
    fn short_masks_end_unset() {
        let r = label(&[true; 4], 3, 2, false);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].pixels, vec![0, 1, 2, 3]);
        assert_eq!(region_sizes_bits(&[1; 4], 1, 3, 2, false), vec![4]);
    }

    #[test]
    fn empty_and_full() {
        assert!(label(&[false; 6], 3, 2, false).is_empty());
        assert_eq!(label(&[true; 6], 3, 2, false).len(), 1);
    }
}
