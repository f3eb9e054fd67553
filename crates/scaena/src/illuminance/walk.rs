//! Step 3 of the fast method: the walk, for point sources and panels.
//! Each strip of the surface is walked in one continuous path with the
//! displacement sums known ahead, and each proved verdict (`clearance.rs`)
//! is kept for as long as it provably holds, then proved again at the next
//! pixel that needs it ([`Walker`]). Pixels of tiles decided whole
//! (`tiles.rs`) are left out of the path.
//!
//! **Invariant:** a kept verdict is used only while the lines of sight near
//! the solid have moved less than its certificate's room, so every verdict
//! is the exact test's. **Tests:** `tests/suite/fast_equals_naive.rs`
//! (`every_preset_at_its_own_size`, `hard_cases`, `random_scenes`,
//! `penumbra_heavy_scenes`), bit for bit against the naive method.

use super::clearance::{Cert, Cone, certify, classify, clearance, xz_y};
use super::naive::{lit_factor, see, shade_panel};
use super::plan::{Grid, Plan, strip_span};
use super::shadow_rect::Rect;
use super::solids::Solid;
use super::tally::Tally;
use super::tiles::{TILE_BLOCKED, TILE_CLEAR, TILE_UNSEEN, TileGrid, tile_cone};
use crate::occluder::segment_hits_shape;
use crate::scene::Shape;
use crate::source::{Pattern, orthonormal_basis};
use glam::DVec3;

/// Largest memo table per strip (sub-sources × solids); beyond it
/// sub-sources are tested exactly every time.
pub(super) const MEMO_CAP: usize = 1 << 20;

/// Outcome of classifying a pixel's cone against every candidate solid.
pub(super) enum Verdict {
    Clear,
    Blocked,
    /// Some solids undecided (listed in the walker).
    Undecided,
}

/// One pixel of a strip's walk.
#[derive(Debug, Clone, Copy)]
pub(super) struct Step {
    r: u32,
    c: u32,
    /// Index of the walk's line (column or row) in `Walker::lines`.
    line: u32,
    p: DVec3,
    /// Whether the source sends light here (else nothing to do).
    lit: bool,
    /// The source's directional factor here (panels).
    f: f64,
}

/// A solid that may shadow pixels of a line of the walk: its index, its
/// memo slot, the stretch `lo..=hi` of the line (rows of a column, columns
/// of a row) in its shadow rectangle, and the weight 1 − t₀ of the pixel's
/// displacement at the near end of its t-range (see [`Walker::moved`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct LineSolid {
    i: u32,
    slot: u32,
    lo: u32,
    hi: u32,
    wp: f64,
}

/// The solids of one line of the walk: `solids[a..b]` of the walker.
#[derive(Debug, Clone, Copy)]
pub(super) struct Line {
    a: u32,
    b: u32,
}

/// End of a bucket list.
pub(super) const NIL: u32 = u32::MAX;

/// The visibility pass over one strip of the surface.
///
/// The strip's pixels are walked in one continuous path (boustrophedon,
/// along the surface axis nearest to vertical), and every verdict proved at
/// one pixel is kept for as long as it provably holds. That rests on the
/// clearance G of a segment from a solid being 1-Lipschitz: a verdict
/// proved with room |G| − m holds while the segment points near the solid
/// (parameters in the solid's t-range [t₀, t₁]) have moved less than that.
/// Along the walk the points at parameter t of a segment p → q move by at
/// most (1 − t) Δp + t Δq, summed over the steps. q is the source's centre
/// (for cones) or a panel's sub-source: neither moves, so that is
/// (1 − t) Σ|Δp|. `sums` holds Σ|Δp| (prefix sums per step) split into
/// horizontal (xz) and vertical (y) parts, so that moving along a vertical
/// cylinder does not spend its radial room. A disc's sub-sources turn with
/// the pixel; they keep no verdicts but are classified whole at every pixel
/// that needs them (see [`silhouette`]), or tested exactly.
///
/// - `cone`: per solid, its verdict on the cone from the pixel to the whole
///   source, checked at every pixel;
/// - per solid and panel sub-source, its verdict on that one line of sight:
///   `bits` (hidden or not). When a verdict is proved, the step where it
///   expires is found at once (the sums are known ahead), and the entry
///   waits in that step's bucket; then it turns `stale`, and is proved
///   again at the next pixel that needs it.
pub(super) struct Walker<'a> {
    plan: &'a Plan<'a>,
    solids: &'a [Solid],
    steps: Vec<Step>,
    /// Per step, the sums of |Δp|: [xz, y].
    sums: Vec<[f64; 2]>,
    lines: Vec<Line>,
    /// Solid indices, per line (see [`Line`]).
    line_solids: Vec<LineSolid>,
    /// Memo slot of each solid (u32::MAX: none).
    slot_of: Vec<u32>,
    /// Solids undecided at this pixel.
    undecided: Vec<u32>,
    cone: Vec<Cert>,
    memo_on: bool,
    bits: Vec<u64>,
    /// Words of 64 bits per solid in `bits`.
    words: usize,
    /// Per slot, the sub-sources whose verdict expired (to prove again),
    /// one bit each.
    stale: Vec<u64>,
    /// Bucket lists: first entry to check again at each step, next entry.
    head: Vec<u32>,
    next: Vec<u32>,

    /// Sub-sources hidden at this pixel, one bit each.
    hidden: Vec<u64>,
    /// The walk runs down columns (else along rows).
    columns: bool,
    /// Pixels of the strip decided with their whole tile, with their
    /// visibility other than 1 (see [`tile_cone`]): not walked.
    decided: Vec<(u32, f32)>,
}

impl<'a> Walker<'a> {
    /// Plan the walk over lines `first..last` (columns if `columns`),
    /// leaving out the pixels of tiles decided whole ([`tile_cone`], whose
    /// verdicts `tally` counts as cone verdicts).
    fn new(
        plan: &'a Plan<'a>,
        grid: &'a Grid<'a>,
        solids: &'a [Solid],
        (first, last): (usize, usize),
        columns: bool,
        scratch: Scratch,
        tally: &mut impl Tally,
    ) -> Walker<'a> {
        let meets = |rc: &Rect, line: usize| {
            if columns {
                rc.c0 as usize <= line && line <= rc.c1 as usize
            } else {
                rc.r0 <= line && line <= rc.r1
            }
        };
        let mut slot_of = vec![u32::MAX; solids.len()];
        let mut slots = 0u32;
        let mut lines = Vec::new();
        let mut line_solids = Vec::new();
        let long = if columns {
            grid.surface.ny
        } else {
            grid.surface.nx
        };
        let Scratch {
            mut steps,
            mut sums,
            mut head,
        } = scratch;
        steps.clear();
        sums.clear();
        head.clear();
        steps.reserve((last - first) * long);
        sums.reserve((last - first) * long);
        let slack = 1.0 + 1.0e-9;
        let (mut sx, mut sy) = (0.0, 0.0);
        let mut last_p: Option<DVec3> = None;
        let n = grid.surface.normal;
        let nx = grid.surface.nx;
        let (tile_rows, tile_cols) = strip_span(grid.surface, columns, (first, last));
        // Whole tiles of pixels decided at once (see `tile_cone`).
        let cone_grid = TileGrid::new(tile_rows, tile_cols);
        let mut cone_of = vec![TILE_UNSEEN; cone_grid.count];
        let mut decided = Vec::new();
        for (k, line) in (first..last).enumerate() {
            let a = line_solids.len() as u32;
            let (mut lo, mut hi) = (usize::MAX, 0usize);
            for (i, rc) in plan.rects.iter().enumerate() {
                if let Some(rc) = rc
                    && meets(rc, line)
                {
                    if slot_of[i] == u32::MAX {
                        slot_of[i] = slots;
                        slots += 1;
                    }
                    let (l, h) = if columns {
                        (rc.r0, rc.r1)
                    } else {
                        (rc.c0 as usize, rc.c1 as usize)
                    };
                    line_solids.push(LineSolid {
                        i: i as u32,
                        slot: slot_of[i],
                        lo: l as u32,
                        hi: h as u32,
                        wp: 1.0 - plan.t_range[i][0],
                    });
                    lo = lo.min(l);
                    hi = hi.max(h);
                }
            }
            let li = lines.len() as u32;
            lines.push(Line {
                a,
                b: line_solids.len() as u32,
            });
            if lo > hi {
                continue;
            }
            // The line's pixels in the walk's order (forth, then back),
            // at `Grid::point`'s (centre + a u) + b v.
            let start = steps.len();
            let surface = grid.surface;
            let (o, u, v) = (surface.centre_m, surface.u, surface.v);
            // The part that stays along the line.
            let fixed = if columns {
                o + grid.a[line] * u
            } else {
                grid.b[line] * v
            };
            let step = |s: usize| {
                if columns {
                    Step {
                        r: s as u32,
                        c: line as u32,
                        line: li,
                        p: fixed + grid.b[s] * v,
                        lit: true,
                        f: 1.0,
                    }
                } else {
                    Step {
                        r: line as u32,
                        c: s as u32,
                        line: li,
                        p: (o + grid.a[s] * u) + fixed,
                        lit: true,
                        f: 1.0,
                    }
                }
            };
            let mut visit = |s: usize| {
                let (r, c) = if columns { (s, line) } else { (line, s) };
                let t = cone_grid.index(r, c);
                if cone_of[t] == TILE_UNSEEN {
                    cone_of[t] = tile_cone(plan, grid, solids, r, c, tally);
                }
                match cone_of[t] {
                    TILE_CLEAR => {}
                    TILE_BLOCKED => decided.push(((r * nx + c) as u32, 0.0f32)),
                    _ => steps.push(step(s)),
                }
            };
            if k % 2 == 0 {
                (lo..hi + 1).for_each(&mut visit);
            } else {
                (lo..hi + 1).rev().for_each(&mut visit);
            }
            if steps.len() == start {
                continue;
            }
            let new = &mut steps[start..];
            if !plan.all_lit {
                for st in new.iter_mut() {
                    let lit = lit_factor(plan.source, st.p, n);
                    st.lit = lit.is_some();
                    st.f = lit.unwrap_or(0.0);
                }
            }
            // Displacement sums along the walk. Sub-sources that move along
            // the walk are a disc's, whose verdicts are proved with their
            // own moves (tiles) or afresh at every pixel; a panel's
            // sub-sources stay put. So only p moves here.
            let mut lp = last_p.unwrap_or(new[0].p);
            sums.extend(new.iter().map(|st| {
                let (h, v) = xz_y(st.p - lp);
                lp = st.p;
                sx += h * slack;
                sy += v * slack;
                [sx, sy]
            }));
            last_p = Some(lp);
        }
        let len = steps.len();
        let slots = slots as usize;
        let nsub = plan.subsources;
        let words = nsub.div_ceil(64);
        let disc = matches!(plan.pattern, Pattern::Disc { .. });
        let memo_on = nsub > 1 && nsub * slots <= MEMO_CAP && !disc;
        let entries = if memo_on { nsub * slots } else { 0 };
        let mut stale = vec![0u64; if memo_on { words * slots } else { 0 }];
        for slot in stale.chunks_mut(words) {
            for (wi, word) in slot.iter_mut().enumerate() {
                let bits = (nsub - 64 * wi).min(64);
                *word = if bits == 64 {
                    u64::MAX
                } else {
                    (1u64 << bits) - 1
                };
            }
        }
        Walker {
            plan,
            solids,
            columns,
            decided,
            steps,
            sums,
            lines,
            line_solids,
            slot_of,
            undecided: Vec::new(),
            cone: vec![Cert::EXPIRED; slots],
            memo_on,
            bits: vec![0; if memo_on { words * slots } else { 0 }],
            words,
            stale,
            head: {
                head.resize(len + 1, NIL);
                head
            },
            next: vec![NIL; entries],

            hidden: vec![0; words],
        }
    }

    /// Displacement sums (dx, dy) at step k of the segment points whose
    /// weight of p is `wp` (1 − t at parameter t; for a solid, 1 − t₀ of its
    /// t-range bounds them all).
    #[inline]
    fn moved(&self, k: usize, wp: f64) -> (f64, f64) {
        let [px, py] = self.sums[k];
        (wp * px, wp * py)
    }

    /// Queue entry e, whose verdict `cert` was proved at step j, to be
    /// proved again at the first later step where the verdict no longer
    /// holds (found by galloping then bisecting on the monotone sums).
    fn schedule(&mut self, e: usize, j: usize, cert: Cert, wp: f64) {
        let n = self.steps.len();
        let holds = |k: usize| {
            let (x, y) = self.moved(k, wp);
            cert.holds(x, y)
        };
        let mut ok = j;
        let mut stride = 1;
        let mut bad = loop {
            let k = j + stride;
            if k >= n {
                break n;
            }
            if !holds(k) {
                break k;
            }
            ok = k;
            stride *= 2;
        };
        while bad - ok > 1 {
            let mid = ok + (bad - ok) / 2;
            if holds(mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        self.enqueue(e, bad);
    }

    /// Queue entry `e` (slot × N + sub-source) to be proved again at step k.
    fn enqueue(&mut self, e: usize, k: usize) {
        if k < self.steps.len() {
            self.next[e] = self.head[k];
            self.head[k] = e as u32;
        }
    }

    /// Mark the entries expiring at step j stale.
    fn drain(&mut self, j: usize) {
        let n = self.plan.subsources;
        let w = self.words;
        let mut e = self.head[j];
        self.head[j] = NIL;
        while e != NIL {
            let next = self.next[e as usize];
            let (slot, k) = (e as usize / n, e as usize % n);
            self.stale[slot * w + k / 64] |= 1 << (k % 64);
            e = next;
        }
    }

    fn is_hidden(&self, i: usize) -> bool {
        self.hidden[i / 64] >> (i % 64) & 1 == 1
    }

    /// Number of sub-sources hidden at this pixel.
    fn hidden_count(&self) -> usize {
        self.hidden.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The verdict of every solid covering step j's pixel on the cone from
    /// it to the whole source: Blocked if one blocks it, else the undecided
    /// ones are listed in `undecided`.
    fn classify_cone<T: Tally>(&mut self, j: usize, tally: &mut T) -> Verdict {
        self.undecided.clear();
        let plan = self.plan;
        let st = &self.steps[j];
        let p = st.p;
        let (s, rad, m) = (plan.source.position_m, plan.reach_m, plan.margin_m);
        let line = self.lines[st.line as usize];
        // The step's place along its line.
        let along = if self.columns { st.r } else { st.c };
        let [px, py] = self.sums[j];
        for ls in &self.line_solids[line.a as usize..line.b as usize] {
            let LineSolid {
                i,
                slot,
                lo,
                hi,
                wp,
            } = *ls;
            let (i, slot) = (i as usize, slot as usize);
            if along < lo || along > hi {
                continue;
            }
            let so = &self.solids[i];
            let tr = plan.t_range[i];
            let (dx, dy) = (wp * px, wp * py);
            let memo = &mut self.cone[slot];
            let verdict = if memo.holds(dx, dy) {
                if memo.blocked {
                    Cone::Blocked
                } else {
                    Cone::Clear
                }
            } else {
                tally.cone();
                // Every segment of the cone stays within t·R of the axis.
                match clearance(&so.shape, p, s) {
                    Some(b) => {
                        match certify(&b, tr[1] * rad, b.t * rad * (1.0 + 1.0e-9), m, dx, dy) {
                            Some(cert) => {
                                *memo = cert;
                                if cert.blocked {
                                    Cone::Blocked
                                } else {
                                    Cone::Clear
                                }
                            }
                            None => {
                                *memo = Cert::EXPIRED;
                                Cone::Undecided
                            }
                        }
                    }
                    None => classify(so, p, s, rad, m),
                }
            };
            match verdict {
                Cone::Clear => {}
                Cone::Blocked => return Verdict::Blocked,
                Cone::Undecided => self.undecided.push(i as u32),
            }
        }
        if self.undecided.is_empty() {
            Verdict::Clear
        } else {
            Verdict::Undecided
        }
    }

    /// Mark in `hidden` every sub-source i (at `q(i)`) of a point or a
    /// panel that an undecided solid hides from step j's pixel: by its
    /// kept verdict, or proved again (clearance bound, else the exact
    /// test) if that expired.
    fn mark_hidden<T: Tally>(&mut self, j: usize, q: impl Fn(usize) -> DVec3, tally: &mut T) {
        let plan = self.plan;
        let n = plan.subsources;
        let m = plan.margin_m;
        let w = self.words;
        let p = self.steps[j].p;
        if let [h] = self.hidden.as_mut_slice() {
            *h = 0;
        } else {
            self.hidden.fill(0);
        }
        for u in 0..self.undecided.len() {
            let i = self.undecided[u] as usize;
            let so = &self.solids[i];
            if !self.memo_on || matches!(so.shape, Shape::Box { .. }) {
                for k in 0..n {
                    tally.segment();
                    if segment_hits_shape(&so.shape, p, q(k)) {
                        self.hidden[k / 64] |= 1 << (k % 64);
                    }
                }
                continue;
            }
            let tr = plan.t_range[i];
            let (dx, dy) = self.moved(j, 1.0 - tr[0]);
            let slot = self.slot_of[i] as usize;
            // Sub-sources already hidden by an earlier solid need no verdict
            // from this one now: they stay stale.
            for wi in 0..w {
                let mut todo = self.stale[slot * w + wi] & !self.hidden[wi];
                self.stale[slot * w + wi] &= !todo;
                while todo != 0 {
                    let bit = todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let k = wi * 64 + bit;
                    let e = slot * n + k;
                    let qk = q(k);
                    tally.clearance();
                    let verdict = clearance(&so.shape, p, qk).and_then(|bd| {
                        let c = certify(&bd, 0.0, 0.0, m, dx, dy)?;
                        if c.blocked {
                            // A hidden verdict rests on one point, at bd.t.
                            let wp = 1.0 - bd.t;
                            let (bx, by) = self.moved(j, wp);
                            Some((certify(&bd, 0.0, 0.0, m, bx, by).unwrap_or(c), wp))
                        } else {
                            Some((c, 1.0 - tr[0]))
                        }
                    });
                    let hit = match verdict {
                        Some((c, wp)) => {
                            self.schedule(e, j, c, wp);
                            c.blocked
                        }
                        None => {
                            tally.segment();
                            self.enqueue(e, j + 1);
                            segment_hits_shape(&so.shape, p, qk)
                        }
                    };
                    let word = &mut self.bits[slot * w + wi];
                    if hit {
                        *word |= 1 << bit;
                    } else {
                        *word &= !(1 << bit);
                    }
                }
            }
            for (h, b) in self
                .hidden
                .iter_mut()
                .zip(&self.bits[slot * w..(slot + 1) * w])
            {
                *h |= *b;
            }
        }
    }

    /// Walk the strip; (pixel index, visibility) where it is not 1.
    fn run<T: Tally>(
        &mut self,
        nx: usize,
        normal: DVec3,
        eps: f64,
        tally: &mut T,
    ) -> Vec<(u32, f32)> {
        let plan = self.plan;
        let s = plan.source.position_m;
        // At most one entry per step: no regrowth (and no copying) on the way.
        let mut out = Vec::with_capacity(self.steps.len() + self.decided.len());
        out.append(&mut self.decided);
        for j in 0..self.steps.len() {
            if self.memo_on {
                self.drain(j);
            }
            let st = self.steps[j];
            if !st.lit {
                continue;
            }
            let verdict = self.classify_cone(j, tally);
            let v = match (&plan.pattern, verdict) {
                (Pattern::Panel { normal: pn, points }, v) => {
                    let shade = |blocked: &dyn Fn(usize) -> bool| {
                        shade_panel(
                            plan.source.intensity,
                            st.f,
                            *pn,
                            points,
                            st.p,
                            normal,
                            eps,
                            |i, _| blocked(i),
                        )
                        .1 as f32
                    };
                    match v {
                        Verdict::Clear => shade(&|_| false),
                        Verdict::Blocked => shade(&|_| true),
                        Verdict::Undecided => {
                            tally.undecided();
                            self.mark_hidden(j, |i| points[i], tally);
                            shade(&|i| self.is_hidden(i))
                        }
                    }
                }
                (_, Verdict::Clear) => 1.0f32,
                (_, Verdict::Blocked) => 0.0,
                (Pattern::Point, Verdict::Undecided) => {
                    let solids = self.solids;
                    let hit = self.undecided.iter().any(|&i| {
                        tally.segment();
                        segment_hits_shape(&solids[i as usize].shape, st.p, s)
                    });
                    if hit { 0.0 } else { 1.0 }
                }
                (Pattern::Disc { radius_m, offsets }, Verdict::Undecided) => {
                    // (A disc's strips take the tile pass of `discs`; this
                    // walk tests its sub-sources exactly.)
                    tally.undecided();
                    // The disc's basis here (`see` succeeded: the step is lit).
                    let (e1, e2) = see(plan.source, st.p, normal)
                        .map_or((DVec3::X, DVec3::Y), |seen| orthonormal_basis(seen.w));
                    let q = |k: usize| {
                        let [a, b] = offsets[k];
                        s + *radius_m * (a * e1 + b * e2)
                    };
                    self.mark_hidden(j, q, tally);
                    let clear = offsets.len() - self.hidden_count();
                    plan.fractions[clear]
                }
            };
            if v.to_bits() != 1.0f32.to_bits() {
                out.push((st.r * nx as u32 + st.c, v));
            }
        }
        out
    }
}

/// The walk's largest buffers, kept per thread from one strip to the next:
/// fresh ones cost a page fault every 4 KiB.
#[derive(Default)]
pub(super) struct Scratch {
    steps: Vec<Step>,
    sums: Vec<[f64; 2]>,
    head: Vec<u32>,
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// The walk over one strip (lines `first..last`, columns if `columns`):
/// (pixel index, visibility) where it differs from 1. The walk's largest
/// buffers come from, and go back to, the thread's [`SCRATCH`].
pub(super) fn walk_strip<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    (first, last): (usize, usize),
    columns: bool,
    eps: f64,
    tally: &mut T,
) -> Vec<(u32, f32)> {
    let scratch = SCRATCH.take();
    let mut walker = Walker::new(plan, grid, solids, (first, last), columns, scratch, tally);
    let out = walker.run(grid.surface.nx, grid.surface.normal, eps, tally);
    SCRATCH.set(Scratch {
        steps: walker.steps,
        sums: walker.sums,
        head: walker.head,
    });
    out
}
