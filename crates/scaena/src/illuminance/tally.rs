//! Counting the work a render does ([`RenderStats`]), compiled away when
//! nobody asks: the render's functions are generic over [`Tally`], and
//! [`NoCount`] does nothing.
//!
//! **Invariant:** counting never changes a value. **Test:**
//! `tests/suite/fast_equals_naive.rs` (`counting_does_not_change_the_result`).

use super::RenderStats;

impl RenderStats {
    fn merge(self, o: RenderStats) -> RenderStats {
        RenderStats {
            pixel_sources: self.pixel_sources + o.pixel_sources,
            segment_tests: self.segment_tests + o.segment_tests,
            cone_tests: self.cone_tests + o.cone_tests,
            clearance_tests: self.clearance_tests + o.clearance_tests,
            undecided_pixels: self.undecided_pixels + o.undecided_pixels,
            disc_batches: self.disc_batches + o.disc_batches,
            disc_verdicts: self.disc_verdicts + o.disc_verdicts,
            tile_batches: self.tile_batches + o.tile_batches,
        }
    }
}

/// Counting of work, compiled away when not wanted (no shared counters).
pub(super) trait Tally: Default + Send {
    fn pixel(&mut self) {}
    fn pixels(&mut self, _n: u64) {}
    fn segment(&mut self) {}
    fn cone(&mut self) {}
    fn clearance(&mut self) {}
    fn undecided(&mut self) {}
    fn batch(&mut self, _subsources: u64) {}
    fn tile(&mut self) {}
    fn merge(self, other: Self) -> Self;
    fn stats(&self) -> RenderStats;
}

#[derive(Default)]
pub(super) struct NoCount;

impl Tally for NoCount {
    fn merge(self, _: Self) -> Self {
        self
    }
    fn stats(&self) -> RenderStats {
        RenderStats::default()
    }
}

#[derive(Default)]
pub(super) struct Count(RenderStats);

impl Tally for Count {
    fn pixel(&mut self) {
        self.0.pixel_sources += 1;
    }
    fn pixels(&mut self, n: u64) {
        self.0.pixel_sources += n;
    }
    fn segment(&mut self) {
        self.0.segment_tests += 1;
    }
    fn cone(&mut self) {
        self.0.cone_tests += 1;
    }
    fn clearance(&mut self) {
        self.0.clearance_tests += 1;
    }
    fn undecided(&mut self) {
        self.0.undecided_pixels += 1;
    }
    fn batch(&mut self, subsources: u64) {
        self.0.disc_batches += 1;
        self.0.disc_verdicts += subsources;
    }
    fn tile(&mut self) {
        self.0.tile_batches += 1;
    }
    fn merge(self, o: Self) -> Self {
        Count(self.0.merge(o.0))
    }
    fn stats(&self) -> RenderStats {
        self.0
    }
}
