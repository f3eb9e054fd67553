//! Illuminance on the receiving surfaces: the note's M1–M4.
//!
//! For source k at a receiving point p with normal n̂ (facing the stage):
//!
//! E_k(p) = v_k(p) · I_k f_k(ω) cos θ_k / (r_k² + ε),
//! with r_k = |s_k − p|, cos θ_k = (s_k − p)·n̂ / r_k,
//!
//! where f_k is the directional factor (1 for the note's isotropic sources)
//! and v_k ∈ [0, 1] the visibility: 0 or 1 for a point source (M1), the mean
//! over the sub-sources of a soft source (M2). Sources add (M3) and each
//! carries its linear-RGB colour c_k (M4):
//!
//! E_RGB(p) = Σ_k v_k(p) · I_k f_k cos θ_k / (r_k² + ε) · c_k.
//!
//! The note prints M4 with cos θ in the *denominator*; that is a typo —
//! Lambert's cosine law multiplies (note §2.2, and M1 itself).
//! A source behind the surface (cos θ ≤ 0) contributes exactly nothing.
//!
//! # Two methods, one answer
//!
//! [`Method::Naive`] is the reference: one thread, and for every pixel,
//! every sub-source and every solid the exact segment test of
//! [`crate::occluder`]. [`Method::Fast`] gives bit-identical layers with
//! far fewer tests (see `docs/PERFORMANCE.md`):
//!
//! 1. per source and solid, a conservative rectangle of pixels that the
//!    solid can shadow at all (its bounding box projected from the whole
//!    source onto the receiving plane); other pixels test nothing;
//! 2. per pixel, source and solid, a conservative classification of the
//!    cone from the pixel to the whole source (or to a cluster of its
//!    sub-sources): certainly clear of the solid, certainly inside it, or
//!    undecided. Only undecided cases run the exact per-sub-source test,
//!    the same function the naive method calls. Both certainties keep a
//!    margin far larger than rounding, so they agree with the exact test;
//! 3. rows in parallel (rayon); every pixel is computed on its own, so
//!    the result does not depend on the number of threads.

use crate::occluder::{bounding_sphere, segment_hits_shape};
use crate::scene::{Emitter, Scene, Shape, Source, Surface};
use crate::source::{Pattern, directional_factor, orthonormal_basis};
use glam::DVec3;
use rayon::prelude::*;

/// One source's light on one surface, per pixel (row-major, row 0 at the top).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceLayer {
    /// Index of the source in [`Scene::sources`].
    pub source: usize,
    /// Illuminance without any occluder (scalar, before colour):
    /// I f cos θ / (r² + ε) summed over sub-sources.
    pub unoccluded: Vec<f32>,
    /// Visibility v ∈ [0, 1]: the fraction of the unoccluded light that
    /// arrives. 1 where the source sends nothing.
    pub visibility: Vec<f32>,
}

impl SourceLayer {
    /// Illuminance (scalar) that arrives at pixel i: v · E_unoccluded.
    #[must_use]
    pub fn arriving(&self, i: usize) -> f32 {
        self.visibility[i] * self.unoccluded[i]
    }
}

/// The light on one surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceRender {
    /// Index of the surface in [`Scene::surfaces`].
    pub surface: usize,
    pub nx: usize,
    pub ny: usize,
    /// One layer per enabled source, in scene order.
    pub layers: Vec<SourceLayer>,
    /// Linear RGB irradiance, 3 values per pixel, row-major.
    pub rgb: Vec<f32>,
}

impl SurfaceRender {
    /// Luminance-weighted illuminance Y = 0.2126 R + 0.7152 G + 0.0722 B per
    /// pixel (lux in photometric units).
    #[must_use]
    pub fn illuminance(&self) -> Vec<f32> {
        self.rgb
            .chunks_exact(3)
            .map(|c| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])
            .collect()
    }
}

/// A rendered scene: one [`SurfaceRender`] per surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Render {
    pub surfaces: Vec<SurfaceRender>,
}

/// How to render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Per pixel, per sub-source, per solid, on one thread; no shortcuts.
    /// The reference and the benchmark baseline.
    Naive,
    /// Tests only what can shadow (see the module docs), rows in
    /// parallel. Bit-identical to [`Method::Naive`].
    Fast,
}

/// How much work a render did (see [`render_counted`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Pixel × source pairs shaded.
    pub pixel_sources: u64,
    /// Exact segment-versus-solid tests ([`segment_hits_shape`] calls).
    pub segment_tests: u64,
    /// Conservative cone-versus-solid classifications (Fast only).
    pub cone_tests: u64,
    /// Pixel × source pairs where some sub-source needed an exact test
    /// (Fast, extended sources only): the penumbra, roughly.
    pub undecided_pixels: u64,
}

impl RenderStats {
    fn merge(self, o: RenderStats) -> RenderStats {
        RenderStats {
            pixel_sources: self.pixel_sources + o.pixel_sources,
            segment_tests: self.segment_tests + o.segment_tests,
            cone_tests: self.cone_tests + o.cone_tests,
            undecided_pixels: self.undecided_pixels + o.undecided_pixels,
        }
    }
}

/// Counting of work, compiled away when not wanted (no shared counters).
trait Tally: Default + Send {
    fn pixel(&mut self) {}
    fn segment(&mut self) {}
    fn cone(&mut self) {}
    fn undecided(&mut self) {}
    fn merge(self, other: Self) -> Self;
    fn stats(&self) -> RenderStats;
}

#[derive(Default)]
struct NoCount;

impl Tally for NoCount {
    fn merge(self, _: Self) -> Self {
        self
    }
    fn stats(&self) -> RenderStats {
        RenderStats::default()
    }
}

#[derive(Default)]
struct Count(RenderStats);

impl Tally for Count {
    fn pixel(&mut self) {
        self.0.pixel_sources += 1;
    }
    fn segment(&mut self) {
        self.0.segment_tests += 1;
    }
    fn cone(&mut self) {
        self.0.cone_tests += 1;
    }
    fn undecided(&mut self) {
        self.0.undecided_pixels += 1;
    }
    fn merge(self, o: Self) -> Self {
        Count(self.0.merge(o.0))
    }
    fn stats(&self) -> RenderStats {
        self.0
    }
}

/// An occluding solid with its bounds.
struct Solid {
    shape: Shape,
    /// Bounding sphere.
    centre: DVec3,
    radius: f64,
    /// Axis-aligned bounding box.
    lo: DVec3,
    hi: DVec3,
}

fn aabb(shape: &Shape) -> (DVec3, DVec3) {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => (centre_m - DVec3::splat(radius_m), centre_m + DVec3::splat(radius_m)),
        Shape::Cylinder { base_m, radius_m, height_m } => (
            base_m - DVec3::new(radius_m, 0.0, radius_m),
            base_m + DVec3::new(radius_m, height_m, radius_m),
        ),
        Shape::Box { min_m, max_m } => (min_m, max_m),
    }
}

fn solids_of(scene: &Scene) -> Vec<Solid> {
    scene
        .occluders
        .iter()
        .flat_map(|o| o.shapes.iter())
        .map(|sh| {
            let (centre, radius) = bounding_sphere(sh);
            let (lo, hi) = aabb(sh);
            Solid { shape: sh.clone(), centre, radius, lo, hi }
        })
        .collect()
}

/// Squared distance from `c` to the segment from `a` to `b`.
fn dist2_point_segment(c: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 { ((c - a).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (a + t * ab - c).length_squared()
}

/// The source seen from one receiving point, when it sends light there.
struct Seen {
    r2: f64,
    cos_t: f64,
    /// Unit direction from the source towards the point.
    w: DVec3,
    f: f64,
}

/// Geometry shared by both methods (same operations, same bits).
#[inline]
fn see(src: &Source, p: DVec3, n: DVec3) -> Option<Seen> {
    let to_src = src.position_m - p;
    let r2 = to_src.length_squared();
    let r = r2.sqrt();
    if r == 0.0 {
        return None;
    }
    let cos_t = to_src.dot(n) / r;
    if cos_t <= 0.0 {
        return None;
    }
    let w = -to_src / r;
    let f = directional_factor(&src.distribution, w);
    if f <= 0.0 {
        return None;
    }
    Some(Seen { r2, cos_t, w, f })
}

/// A panel: unoccluded light and visibility, with `blocked(i, q)` telling
/// whether sub-source i at q is hidden. Sums run in sub-source order.
#[inline]
fn shade_panel(
    intensity: f64,
    f: f64,
    normal: DVec3,
    points: &[DVec3],
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    mut blocked: impl FnMut(usize, DVec3) -> bool,
) -> (f64, f64) {
    let per = intensity * f / points.len() as f64;
    let (mut u, mut e) = (0.0, 0.0);
    for (i, &q) in points.iter().enumerate() {
        let d = q - p;
        let d2 = d.length_squared();
        let dl = d2.sqrt();
        if dl == 0.0 {
            continue;
        }
        let cos_recv = d.dot(n) / dl;
        let cos_emit = -d.dot(normal) / dl;
        if cos_recv <= 0.0 || cos_emit <= 0.0 {
            continue;
        }
        let c = per * cos_emit * cos_recv / (d2 + epsilon_m2);
        u += c;
        if !blocked(i, q) {
            e += c;
        }
    }
    if u > 0.0 { (u, (e / u).clamp(0.0, 1.0)) } else { (0.0, 1.0) }
}

// ---------------------------------------------------------------------------
// The naive reference.

/// Unoccluded illuminance and visibility of one source at one point, testing
/// every sub-source against every solid.
fn shade_naive<T: Tally>(
    source: &Source,
    pattern: &Pattern,
    solids: &[Solid],
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    tally: &mut T,
) -> (f64, f64) {
    let Some(seen) = see(source, p, n) else {
        return (0.0, 1.0);
    };
    let s = source.position_m;
    let mut blocked = |q: DVec3| {
        solids.iter().any(|so| {
            tally.segment();
            segment_hits_shape(&so.shape, p, q)
        })
    };
    match pattern {
        Pattern::Point => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            (u, if blocked(s) { 0.0 } else { 1.0 })
        }
        Pattern::Disc { radius_m, offsets } => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            if solids.is_empty() {
                return (u, 1.0);
            }
            let (e1, e2) = orthonormal_basis(seen.w);
            let clear = offsets.iter().filter(|[a, b]| !blocked(s + *radius_m * (*a * e1 + *b * e2))).count();
            (u, clear as f64 / offsets.len() as f64)
        }
        Pattern::Panel { normal, points } => {
            shade_panel(source.intensity, seen.f, *normal, points, p, n, epsilon_m2, |_, q| blocked(q))
        }
    }
}

// ---------------------------------------------------------------------------
// The fast method: conservative geometry that never changes a bit.

/// What a cone of lines of sight (from a point to every point of a ball)
/// does with one solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cone {
    /// Every line of sight certainly misses the solid.
    Clear,
    /// Every line of sight certainly passes through it.
    Blocked,
    /// Neither is certain: test each line of sight exactly.
    Undecided,
}

/// The solid grown by `d` on every side (a superset of its Minkowski sum
/// with a ball of radius d).
fn inflate(shape: &Shape, d: f64) -> Shape {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => Shape::Sphere { centre_m, radius_m: radius_m + d },
        Shape::Cylinder { base_m, radius_m, height_m } => Shape::Cylinder {
            base_m: base_m - DVec3::new(0.0, d, 0.0),
            radius_m: radius_m + d,
            height_m: height_m + 2.0 * d,
        },
        Shape::Box { min_m, max_m } => Shape::Box { min_m: min_m - DVec3::splat(d), max_m: max_m + DVec3::splat(d) },
    }
}

/// How deep `x` lies inside the solid: the radius of the largest ball
/// around x inside it (negative outside).
fn depth(shape: &Shape, x: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => radius_m - (x - centre_m).length(),
        Shape::Cylinder { base_m, radius_m, height_m } => {
            let radial = radius_m - (x.x - base_m.x).hypot(x.z - base_m.z);
            radial.min(x.y - base_m.y).min(base_m.y + height_m - x.y)
        }
        Shape::Box { min_m, max_m } => {
            let a = x - min_m;
            let b = max_m - x;
            a.min(b).min_element()
        }
    }
}

/// A parameter t in [0, 1] where the segment p + t·d runs deep inside the
/// solid, if it enters it (a good guess; [`classify`] checks it).
fn deep_param(shape: &Shape, p: DVec3, d: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, .. } => {
            let l2 = d.length_squared();
            if l2 > 0.0 { ((centre_m - p).dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 }
        }
        Shape::Cylinder { base_m, height_m, .. } => {
            // Where the y slab holds the segment...
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            if d.y != 0.0 {
                let t0 = (base_m.y - p.y) / d.y;
                let t1 = (base_m.y + height_m - p.y) / d.y;
                lo = lo.max(t0.min(t1));
                hi = hi.min(t0.max(t1));
            }
            if lo > hi {
                return 0.5;
            }
            // ... the closest approach to the axis.
            let a = d.x * d.x + d.z * d.z;
            let t = if a > 0.0 { -((p.x - base_m.x) * d.x + (p.z - base_m.z) * d.z) / a } else { 0.5 * (lo + hi) };
            let mid = 0.5 * (lo + hi);
            // Pull towards the middle of the slab when the axis is far from it.
            let t = t.clamp(lo, hi);
            if (t - mid).abs() > 0.25 * (hi - lo) { 0.5 * (t + mid) } else { t }
        }
        Shape::Box { min_m, max_m } => {
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for k in 0..3 {
                if d[k] != 0.0 {
                    let t0 = (min_m[k] - p[k]) / d[k];
                    let t1 = (max_m[k] - p[k]) / d[k];
                    lo = lo.max(t0.min(t1));
                    hi = hi.min(t0.max(t1));
                }
            }
            if lo > hi { 0.5 } else { 0.5 * (lo + hi) }
        }
    }
}

/// Classify the cone of segments from `p` to every point within `rad` of
/// `q` against one solid. `m` is a safety margin (metres) that dwarfs every
/// rounding error of the exact test and of this one, so that
/// [`Cone::Clear`] and [`Cone::Blocked`] agree with [`segment_hits_shape`]
/// on every segment of the cone.
///
/// A point of the segment p → q' (|q' − q| ≤ rad) at parameter t lies
/// within t·rad of the axis point p + t (q − p). Beyond t₁ (the axis
/// projection of the solid's bounding sphere, plus the margin) no segment
/// point can be in the solid; before it, the cone is at most ρ = t₁·rad
/// wide. So: the axis clear of the solid grown by ρ + 2m ⇒ Clear; an axis
/// point at parameter t that lies deeper than t·rad + m ⇒ Blocked.
fn classify(so: &Solid, p: DVec3, q: DVec3, rad: f64, m: f64) -> Cone {
    let d = q - p;
    let l2 = d.length_squared();
    let l = l2.sqrt();
    if !(l > rad + m) {
        return Cone::Undecided;
    }
    let proj_max = (so.centre - p).dot(d) / l + so.radius + m;
    let t1 = (proj_max / (l - rad)).clamp(0.0, 1.0);
    let rho = t1 * rad;
    let lim = so.radius + rho + 2.0 * m;
    if dist2_point_segment(so.centre, p, q) >= lim * lim {
        return Cone::Clear;
    }
    if !segment_hits_shape(&inflate(&so.shape, rho + 2.0 * m), p, q) {
        return Cone::Clear;
    }
    let t = deep_param(&so.shape, p, d);
    if depth(&so.shape, p + t * d) >= t * rad * (1.0 + 1.0e-9) + m {
        return Cone::Blocked;
    }
    Cone::Undecided
}

/// A pixel rectangle, rows r0..=r1 and columns c0..=c1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    r0: usize,
    r1: usize,
    c0: u32,
    c1: u32,
}

/// Range of (x − o)·dir over the box [lo, hi].
fn box_range(lo: DVec3, hi: DVec3, o: DVec3, dir: DVec3) -> (f64, f64) {
    let c = (lo + hi) * 0.5 - o;
    let h = (hi - lo) * 0.5;
    let mid = c.dot(dir);
    let ext = h.dot(dir.abs());
    (mid - ext, mid + ext)
}

/// The pixels of `surface` whose line of sight to some point within `rad`
/// of `s` may pass through the box [lo, hi]: a conservative rectangle, or
/// None when there is none.
///
/// A blocked segment p → q meets the box at x; with heights h above the
/// plane, p = x + (λ − 1)(x − q) and λ − 1 = (h_x − h_p)/(h_q − h_x), bounded
/// by interval arithmetic. When the box reaches the height of the source
/// (or the source reaches the plane) the shadow is unbounded: every pixel.
fn shadow_rect(surface: &Surface, s: DVec3, rad: f64, lo: DVec3, hi: DVec3, m: f64) -> Option<Rect> {
    let (nx, ny) = (surface.nx, surface.ny);
    if nx == 0 || ny == 0 {
        return None;
    }
    let all = Some(Rect { r0: 0, r1: ny - 1, c0: 0, c1: (nx - 1) as u32 });
    let o = surface.centre_m;
    let hs = (s - o).dot(surface.normal);
    let (hq_min, hq_max) = (hs - rad, hs + rad);
    if !(hq_min > 2.0 * m) {
        return all;
    }
    let (h_lo, h_hi) = box_range(lo, hi, o, surface.normal);
    if h_hi <= -m || h_lo >= hq_max + m {
        return None;
    }
    if h_hi >= hq_min - 2.0 * m {
        return all;
    }
    let lam_min = (h_lo - m).max(0.0) / (hq_max + m);
    let lam_max = (h_hi + m).max(0.0) / (hq_min - h_hi - m);
    let span = |dir: DVec3| {
        let (x_lo, x_hi) = box_range(lo, hi, o, dir);
        let sa = (s - o).dot(dir);
        let (d_lo, d_hi) = (x_lo - sa - rad, x_hi - sa + rad);
        let pr = [lam_min * d_lo, lam_min * d_hi, lam_max * d_lo, lam_max * d_hi];
        let p_lo = pr.iter().copied().fold(f64::INFINITY, f64::min);
        let p_hi = pr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let slack = 4.0 * m * (1.0 + lam_max);
        (x_lo + p_lo - slack, x_hi + p_hi + slack)
    };
    let (a_lo, a_hi) = span(surface.u);
    let (b_lo, b_hi) = span(surface.v);
    // Pixel centres: a = −w/2 + (c + ½) w/nx, b = h/2 − (r + ½) h/ny.
    let c_lo = (a_lo + surface.width_m / 2.0) * nx as f64 / surface.width_m - 0.5;
    let c_hi = (a_hi + surface.width_m / 2.0) * nx as f64 / surface.width_m - 0.5;
    let r_lo = (surface.height_m / 2.0 - b_hi) * ny as f64 / surface.height_m - 0.5;
    let r_hi = (surface.height_m / 2.0 - b_lo) * ny as f64 / surface.height_m - 0.5;
    if ![c_lo, c_hi, r_lo, r_hi].iter().all(|x| x.is_finite()) {
        return all;
    }
    let index = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
        let (lo, hi) = (lo.floor() - 1.0, hi.ceil() + 1.0);
        if hi < 0.0 || lo > (n - 1) as f64 {
            return None;
        }
        Some((lo.max(0.0) as usize, (hi.min((n - 1) as f64)) as usize))
    };
    let (c0, c1) = index(c_lo, c_hi, nx)?;
    let (r0, r1) = index(r_lo, r_hi, ny)?;
    Some(Rect { r0, r1, c0: c0 as u32, c1: c1 as u32 })
}

/// One source on one surface, prepared for the fast method.
struct Plan<'a> {
    source: &'a Source,
    pattern: Pattern,
    /// Radius of a ball around the source centre holding every sub-source.
    reach_m: f64,
    /// Safety margin of the conservative tests, metres.
    margin_m: f64,
    /// Per solid, the pixels it may shadow.
    rects: Vec<Option<Rect>>,
}

impl<'a> Plan<'a> {
    fn new(surface: &Surface, source: &'a Source, solids: &[Solid]) -> Plan<'a> {
        let reach_m = source.emitter.bounding_radius_m();
        // Largest coordinate involved: rounding errors scale with it.
        let mut scale = surface.centre_m.abs().max_element() + surface.width_m + surface.height_m;
        scale = scale.max(source.position_m.abs().max_element() + reach_m);
        for so in solids {
            scale = scale.max(so.lo.abs().max_element()).max(so.hi.abs().max_element());
        }
        let margin_m = 1.0e-6 * (1.0 + scale);
        let rects = solids
            .iter()
            .map(|so| shadow_rect(surface, source.position_m, reach_m, so.lo, so.hi, margin_m))
            .collect();
        Plan { source, pattern: Pattern::of(source), reach_m, margin_m, rects }
    }
}

/// A solid that may shadow part of the current row.
#[derive(Debug, Clone, Copy)]
struct Active {
    solid: u32,
    c0: u32,
    c1: u32,
}

/// Per-thread scratch, reused from pixel to pixel (no allocation per pixel).
#[derive(Default)]
struct Scratch {
    active: Vec<Active>,
    undecided: Vec<u32>,
}

/// Outcome of classifying a pixel's cone against every candidate solid.
enum Verdict {
    Clear,
    Blocked,
    /// Some solids undecided (listed in the scratch).
    Undecided,
}

fn classify_all<T: Tally>(
    plan: &Plan,
    solids: &[Solid],
    active: &[Active],
    undecided: &mut Vec<u32>,
    col: u32,
    p: DVec3,
    tally: &mut T,
) -> Verdict {
    undecided.clear();
    for a in active {
        if col < a.c0 || col > a.c1 {
            continue;
        }
        tally.cone();
        match classify(&solids[a.solid as usize], p, plan.source.position_m, plan.reach_m, plan.margin_m) {
            Cone::Clear => {}
            Cone::Blocked => return Verdict::Blocked,
            Cone::Undecided => undecided.push(a.solid),
        }
    }
    if undecided.is_empty() { Verdict::Clear } else { Verdict::Undecided }
}

/// The fast counterpart of [`shade_naive`]: same result, bit for bit.
fn shade_fast<T: Tally>(
    plan: &Plan,
    solids: &[Solid],
    scratch: &mut Scratch,
    col: u32,
    p: DVec3,
    n: DVec3,
    epsilon_m2: f64,
    tally: &mut T,
) -> (f64, f64) {
    let Some(seen) = see(plan.source, p, n) else {
        return (0.0, 1.0);
    };
    let source = plan.source;
    let s = source.position_m;
    let Scratch { active, undecided } = scratch;
    match &plan.pattern {
        Pattern::Point => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            let m = plan.margin_m;
            let blocked = active.iter().any(|a| {
                if col < a.c0 || col > a.c1 {
                    return false;
                }
                let so = &solids[a.solid as usize];
                let lim = so.radius + m;
                if dist2_point_segment(so.centre, p, s) >= lim * lim {
                    return false;
                }
                tally.segment();
                segment_hits_shape(&so.shape, p, s)
            });
            (u, if blocked { 0.0 } else { 1.0 })
        }
        Pattern::Disc { radius_m, offsets } => {
            let u = source.intensity * seen.f * seen.cos_t / (seen.r2 + epsilon_m2);
            match classify_all(plan, solids, active, undecided, col, p, tally) {
                Verdict::Clear => (u, 1.0),
                Verdict::Blocked => (u, 0.0),
                Verdict::Undecided => {
                    tally.undecided();
                    let (e1, e2) = orthonormal_basis(seen.w);
                    let clear = offsets
                        .iter()
                        .filter(|[a, b]| {
                            let q = s + *radius_m * (*a * e1 + *b * e2);
                            !undecided.iter().any(|&i| {
                                tally.segment();
                                segment_hits_shape(&solids[i as usize].shape, p, q)
                            })
                        })
                        .count();
                    (u, clear as f64 / offsets.len() as f64)
                }
            }
        }
        Pattern::Panel { normal, points } => {
            let verdict = classify_all(plan, solids, active, undecided, col, p, tally);
            match verdict {
                Verdict::Clear => shade_panel(source.intensity, seen.f, *normal, points, p, n, epsilon_m2, |_, _| false),
                Verdict::Blocked => shade_panel(source.intensity, seen.f, *normal, points, p, n, epsilon_m2, |_, _| true),
                Verdict::Undecided => {
                    tally.undecided();
                    shade_panel(source.intensity, seen.f, *normal, points, p, n, epsilon_m2, |_, q| {
                        undecided.iter().any(|&i| {
                            tally.segment();
                            segment_hits_shape(&solids[i as usize].shape, p, q)
                        })
                    })
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Driving the layers.

/// Render one source on one surface.
fn render_layer<T: Tally>(
    scene: &Scene,
    surface: &Surface,
    source_index: usize,
    solids: &[Solid],
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> (SourceLayer, T) {
    let source = &scene.sources[source_index];
    let (nx, ny) = (surface.nx, surface.ny);
    let mut unoccluded = vec![0.0f32; nx * ny];
    let mut visibility = vec![1.0f32; nx * ny];
    let eps = scene.settings.epsilon_m2;
    let n = surface.normal;
    let tally = match method {
        Method::Naive => {
            let pattern = Pattern::of(source);
            let mut tally = T::default();
            for (r, (urow, vrow)) in unoccluded.chunks_mut(nx).zip(visibility.chunks_mut(nx)).enumerate() {
                for c in 0..nx {
                    let p = surface.pixel_centre(r, c);
                    tally.pixel();
                    let (u, v) = shade_naive(source, &pattern, solids, p, n, eps, &mut tally);
                    urow[c] = u as f32;
                    vrow[c] = v as f32;
                }
                progress(1);
            }
            tally
        }
        Method::Fast => {
            let plan = Plan::new(surface, source, solids);
            let row = |scratch: &mut Scratch, (r, (urow, vrow)): (usize, (&mut [f32], &mut [f32]))| -> T {
                let mut tally = T::default();
                scratch.active.clear();
                for (i, rect) in plan.rects.iter().enumerate() {
                    if let Some(rc) = rect
                        && rc.r0 <= r
                        && r <= rc.r1
                    {
                        scratch.active.push(Active { solid: i as u32, c0: rc.c0, c1: rc.c1 });
                    }
                }
                for c in 0..nx {
                    let p = surface.pixel_centre(r, c);
                    tally.pixel();
                    let (u, v) = shade_fast(&plan, solids, scratch, c as u32, p, n, eps, &mut tally);
                    urow[c] = u as f32;
                    vrow[c] = v as f32;
                }
                progress(1);
                tally
            };
            if parallel {
                unoccluded
                    .par_chunks_mut(nx)
                    .zip(visibility.par_chunks_mut(nx))
                    .enumerate()
                    .map_init(Scratch::default, row)
                    .reduce(T::default, T::merge)
            } else {
                let mut scratch = Scratch::default();
                unoccluded
                    .chunks_mut(nx)
                    .zip(visibility.chunks_mut(nx))
                    .enumerate()
                    .map(|x| row(&mut scratch, x))
                    .fold(T::default(), T::merge)
            }
        }
    };
    (SourceLayer { source: source_index, unoccluded, visibility }, tally)
}

/// Number of rows a render of `scene` works through (for progress bars).
#[must_use]
pub fn work_rows(scene: &Scene) -> usize {
    let n = scene.enabled_sources().count();
    scene.surfaces.iter().map(|s| s.ny * n).sum()
}

/// Render every surface of the scene. `progress` is called with 1 after each
/// row of each source layer. The result does not depend on the number of
/// threads: every pixel is computed on its own, in a fixed order.
/// [`Method::Naive`] always runs on one thread.
#[must_use]
pub fn render(scene: &Scene, method: Method, progress: &(dyn Fn(usize) + Sync)) -> Render {
    render_with(scene, method, true, progress)
}

/// Like [`render`], on one thread when `parallel` is false.
#[must_use]
pub fn render_with(scene: &Scene, method: Method, parallel: bool, progress: &(dyn Fn(usize) + Sync)) -> Render {
    render_impl::<NoCount>(scene, method, parallel, progress).0
}

/// Like [`render_with`], also counting the work done (for benchmarks; the
/// counting costs a little time, the result is the same).
#[must_use]
pub fn render_counted(scene: &Scene, method: Method, parallel: bool) -> (Render, RenderStats) {
    let (r, t) = render_impl::<Count>(scene, method, parallel, &|_| {});
    (r, t.stats())
}

fn render_impl<T: Tally>(
    scene: &Scene,
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> (Render, T) {
    let solids = solids_of(scene);
    let mut total = T::default();
    let surfaces = scene
        .surfaces
        .iter()
        .enumerate()
        .map(|(si, surface)| {
            let mut layers = Vec::new();
            for (k, _) in scene.enabled_sources() {
                let (layer, t) = render_layer::<T>(scene, surface, k, &solids, method, parallel, progress);
                layers.push(layer);
                total = std::mem::take(&mut total).merge(t);
            }
            let rgb = composite(scene, surface.nx * surface.ny, &layers);
            SurfaceRender { surface: si, nx: surface.nx, ny: surface.ny, layers, rgb }
        })
        .collect();
    (Render { surfaces }, total)
}

/// E_RGB = Σ_k v_k E_k c_k, per pixel, in the order of the layers.
#[must_use]
pub fn composite(scene: &Scene, npix: usize, layers: &[SourceLayer]) -> Vec<f32> {
    let mut rgb = vec![0.0f32; npix * 3];
    for l in layers {
        let c = scene.sources[l.source].colour.map(|x| x as f32);
        for (i, px) in rgb.chunks_exact_mut(3).enumerate() {
            let e = l.arriving(i);
            px[0] += e * c[0];
            px[1] += e * c[1];
            px[2] += e * c[2];
        }
    }
    rgb
}

/// The unoccluded illuminance of `source` at point `p` on a surface with
/// normal `n`, without any occluder: I f cos θ / (r² + ε) (panels: the sum
/// over their sub-sources). For tests and read-outs.
#[must_use]
pub fn point_illuminance(scene: &Scene, source: &Source, p: DVec3, n: DVec3) -> f64 {
    shade_naive(source, &Pattern::of(source), &[], p, n, scene.settings.epsilon_m2, &mut NoCount).0
}

/// Whether an emitter is extended (has more than one sample point).
#[must_use]
pub fn is_extended(e: &Emitter) -> bool {
    !matches!(e, Emitter::Point)
}
