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
//! 2. the unoccluded light in a row pass written to vectorise, with the
//!    naive expressions in the naive order (the same bits);
//! 3. visibility from *proved* verdicts: a clearance bound of a segment
//!    from a solid (its least signed distance, or for a vertical cylinder
//!    its radial and axial margins) decides a line of sight — or, widened
//!    by t·R, the whole cone from the pixel to the source — when it clears
//!    a margin m far above any rounding; what cannot be proved is tested
//!    exactly with the naive method's function;
//! 4. the clearance is 1-Lipschitz, so a proved verdict holds while the
//!    lines of sight move less than its room: each strip of the surface is
//!    walked in one continuous path with the displacement sums known ahead,
//!    and each verdict is proved again only when it may have expired
//!    (the private `Walker`); tiles of 4 × 4 pixels whose cones a verdict
//!    at the tile's centre decides with room for the corners are left out
//!    of the walk (clear, or hidden by one solid: the private `tile_cone`);
//! 5. a soft disc turns to face every pixel, so its verdicts are proved a
//!    tile of 4 × 4 pixels at a time instead of along a walk (the private
//!    `discs` module): the tile's cones per solid, then every sub-source
//!    against a sphere or a vertical cylinder at once — the lines of sight
//!    it hides are those within its radius of its centre or axis, a
//!    quadratic in the disc's coordinates evaluated eight sub-sources at a
//!    time, with margins that cover m and the rounding (the private
//!    `silhouette` module), widened by how far the lines of sight move
//!    within the tile; each pixel checks its own move, and tests the
//!    tile's unsure sub-sources exactly;
//! 6. layers, strips and rows in parallel (rayon); every pixel's value depends only
//!    on the pixel, so the result does not depend on the number of threads.
//!
//! [`render_counted`] reports the work done ([`RenderStats`]).

use crate::occluder::{bounding_sphere, segment_hits_shape};
use crate::scene::{Distribution, Emitter, Scene, Shape, Source, Surface};
use crate::source::{Pattern, directional_factor, orthonormal_basis};
use glam::DVec3;
use rayon::prelude::*;

mod discs;
mod silhouette;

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
    /// Smallest unoccluded illuminance at which this source counts as
    /// lighting a pixel: `lit_fraction` of its maximum on the surface.
    #[must_use]
    pub fn lit_threshold(&self, lit_fraction: f64) -> f32 {
        let umax = self.unoccluded.iter().copied().fold(0.0f32, f32::max);
        (f64::from(umax) * lit_fraction) as f32
    }

    /// Whether this source lights pixel `i`, given [`Self::lit_threshold`].
    #[must_use]
    pub fn lights(&self, i: usize, threshold: f32) -> bool {
        let u = self.unoccluded[i];
        u > 0.0 && u >= threshold
    }

    /// Whether pixel `i` lies in this source's shadow: lit, with visibility
    /// below `shadow_visibility`.
    #[must_use]
    pub fn shadows(&self, i: usize, threshold: f32, shadow_visibility: f64) -> bool {
        self.lights(i, threshold) && f64::from(self.visibility[i]) < shadow_visibility
    }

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
        self.rgb.chunks_exact(3).map(luma).collect()
    }
}

/// 0.2126 R + 0.7152 G + 0.0722 B of one pixel's three channels (the
/// first three values of `c`), in f32: the illuminance Y of an RGB
/// irradiance ([`SurfaceRender::illuminance`]), the luminance of a
/// tonemapped colour.
#[must_use]
pub fn luma(c: &[f32]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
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
    /// Clearance bounds of one line of sight from one solid (Fast only),
    /// computed when a sub-source's verdict from an earlier pixel of the
    /// row has run out.
    pub clearance_tests: u64,
    /// Pixel × source pairs where some sub-source needed an exact test
    /// (Fast, extended sources only): the penumbra, roughly.
    pub undecided_pixels: u64,
    /// Whole-disc classifications of every sub-source against one solid
    /// (Fast, soft discs: pixel × solid in a penumbra).
    pub disc_batches: u64,
    /// Sub-source verdicts those gave (disc_batches × sub-sources).
    pub disc_verdicts: u64,
    /// Whole-disc classifications proved once for a tile of pixels
    /// (Fast, soft discs: tile × solid in a penumbra).
    pub tile_batches: u64,
}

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
trait Tally: Default + Send {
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
        Shape::Sphere { centre_m, radius_m } => (
            centre_m - DVec3::splat(radius_m),
            centre_m + DVec3::splat(radius_m),
        ),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => (
            base_m - DVec3::new(radius_m, 0.0, radius_m),
            base_m + DVec3::new(radius_m, height_m, radius_m),
        ),
        Shape::Box { min_m, max_m } => (min_m, max_m),
    }
}

impl Solid {
    fn of(shape: &Shape) -> Solid {
        let (centre, radius) = bounding_sphere(shape);
        let (lo, hi) = aabb(shape);
        Solid {
            shape: *shape,
            centre,
            radius,
            lo,
            hi,
        }
    }
}

fn solids_of(scene: &Scene) -> Vec<Solid> {
    scene
        .occluders
        .iter()
        .flat_map(|o| o.shapes.iter())
        .map(Solid::of)
        .collect()
}

/// Squared distance from `c` to the segment from `a` to `b`.
fn dist2_point_segment(c: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((c - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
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

/// Whether point p (normal n) faces the source: (s − p, r², r, cos θ) if
/// so. The part of [`see`] that every caller needs.
#[inline]
fn facing(src: &Source, p: DVec3, n: DVec3) -> Option<(DVec3, f64, f64, f64)> {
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
    Some((to_src, r2, r, cos_t))
}

/// Geometry shared by both methods (same operations, same bits).
#[inline]
fn see(src: &Source, p: DVec3, n: DVec3) -> Option<Seen> {
    let (to_src, r2, r, cos_t) = facing(src, p, n)?;
    let w = -to_src / r;
    let f = directional_factor(&src.distribution, w);
    if f <= 0.0 {
        return None;
    }
    Some(Seen { r2, cos_t, w, f })
}

/// `see(src, p, n).map(|s| s.f)`: the same verdict and factor, without
/// the direction where the factor does not need it (isotropic sources).
#[inline]
fn lit_factor(src: &Source, p: DVec3, n: DVec3) -> Option<f64> {
    if matches!(src.distribution, Distribution::Isotropic) {
        facing(src, p, n).map(|_| 1.0)
    } else {
        see(src, p, n).map(|s| s.f)
    }
}

/// A panel: unoccluded light and visibility, with `blocked(i, q)` telling
/// whether sub-source i at q is hidden. Sums run in sub-source order.
#[inline]
#[allow(clippy::too_many_arguments)]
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
    if u > 0.0 {
        (u, (e / u).clamp(0.0, 1.0))
    } else {
        (0.0, 1.0)
    }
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
            let clear = offsets
                .iter()
                .filter(|[a, b]| !blocked(s + *radius_m * (*a * e1 + *b * e2)))
                .count();
            (u, clear as f64 / offsets.len() as f64)
        }
        Pattern::Panel { normal, points } => shade_panel(
            source.intensity,
            seen.f,
            *normal,
            points,
            p,
            n,
            epsilon_m2,
            |_, q| blocked(q),
        ),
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
        Shape::Sphere { centre_m, radius_m } => Shape::Sphere {
            centre_m,
            radius_m: radius_m + d,
        },
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => Shape::Cylinder {
            base_m: base_m - DVec3::new(0.0, d, 0.0),
            radius_m: radius_m + d,
            height_m: height_m + 2.0 * d,
        },
        Shape::Box { min_m, max_m } => Shape::Box {
            min_m: min_m - DVec3::splat(d),
            max_m: max_m + DVec3::splat(d),
        },
    }
}

/// How deep `x` lies inside the solid: the radius of the largest ball
/// around x inside it (negative outside).
fn depth(shape: &Shape, x: DVec3) -> f64 {
    match *shape {
        Shape::Sphere { centre_m, radius_m } => radius_m - (x - centre_m).length(),
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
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
            if l2 > 0.0 {
                ((centre_m - p).dot(d) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            }
        }
        Shape::Cylinder {
            base_m, height_m, ..
        } => {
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
            let t = if a > 0.0 {
                -((p.x - base_m.x) * d.x + (p.z - base_m.z) * d.z) / a
            } else {
                0.5 * (lo + hi)
            };
            let mid = 0.5 * (lo + hi);
            // Pull towards the middle of the slab when the axis is far from it.
            let t = t.clamp(lo, hi);
            if (t - mid).abs() > 0.25 * (hi - lo) {
                0.5 * (t + mid)
            } else {
                t
            }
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
/// within t·rad of the axis point p + t (q − p). Beyond t₁ (where the axis
/// projection of the solid ends, plus the margin) no segment point can be
/// in the solid; before it, the cone is at most ρ = t₁·rad wide. So: the
/// axis clear of the solid grown by ρ + 2m ⇒ Clear; an axis point at
/// parameter t that lies deeper than t·rad + m ⇒ Blocked.
fn classify(so: &Solid, p: DVec3, q: DVec3, rad: f64, m: f64) -> Cone {
    let d = q - p;
    let l = d.length();
    if l.is_nan() || l <= rad + m {
        return Cone::Undecided;
    }
    let dir = d / l;
    // Farthest projection on the axis of a point of the solid (bounding
    // sphere and bounding box both bound it).
    let by_sphere = (so.centre - p).dot(dir) + so.radius;
    let by_box = ((so.lo + so.hi) * 0.5 - p).dot(dir) + ((so.hi - so.lo) * 0.5).dot(dir.abs());
    let proj_max = by_sphere.min(by_box) + m;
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

/// The verdict on the cone from `p` to every point within `rad` of `s`
/// against one solid: by the clearance bound of the axis widened by t·R
/// (`t1`: the far end of the solid's t-range), or for a box by
/// [`classify`]. (The walk's `classify_cone` keeps the bound's
/// certificate to reuse it along the strip.)
fn pixel_cone(so: &Solid, t1: f64, p: DVec3, s: DVec3, rad: f64, m: f64) -> Cone {
    match clearance(&so.shape, p, s) {
        Some(b) => match certify(&b, t1 * rad, b.t * rad * (1.0 + 1.0e-9), m, 0.0, 0.0) {
            Some(c) if c.blocked => Cone::Blocked,
            Some(_) => Cone::Clear,
            None => Cone::Undecided,
        },
        None => classify(so, p, s, rad, m),
    }
}

/// What a clearance bound rests on (see [`Bounds`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A sphere: `a` is the clearance G itself; any displacement moves it.
    Iso,
    /// A vertical cylinder's least radial margin `a` along the segment: the
    /// segment misses the cylinder if it is positive, at any height, so
    /// only horizontal displacements move it. `b`: the axial margin there.
    Radial,
    /// Its least axial margin `b` (the segment misses the slab if it is
    /// positive); `a`: the radial margin there.
    Axial,
    /// Both margins at one parameter between the two minima: the segment
    /// misses if both are positive (one of A, B falls and the other rises
    /// around that point, so one of them stays above its value at every
    /// parameter); the point is inside if both are negative.
    Pair,
}

/// Clearance bounds of a segment from a solid: signed margins at the
/// segment point of parameter `t` (a cylinder: radial A = ρ − r, axial
/// B = |y − y_c| − h/2, and sd ≥ max(A, B) with equality inside; a sphere:
/// the signed distance, in both), chosen as `kind` says.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    kind: Kind,
    a: f64,
    b: f64,
    t: f64,
}

/// Clearance bounds of the segment p → q from a solid (None for boxes,
/// tested exactly). The clearance G, the least signed distance from a
/// point of the segment to the solid, is 1-Lipschitz: moving every point of
/// the segment by at most D changes it by at most D, which is what lets a
/// verdict be kept from one pixel to the next.
#[inline]
fn clearance(shape: &Shape, p: DVec3, q: DVec3) -> Option<Bounds> {
    let d = q - p;
    match *shape {
        Shape::Sphere { centre_m, radius_m } => {
            let l2 = d.length_squared();
            let t = if l2 > 0.0 {
                ((centre_m - p).dot(d) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let g = (p + t * d - centre_m).length() - radius_m;
            Some(Bounds {
                kind: Kind::Iso,
                a: g,
                b: g,
                t,
            })
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            let (ox, oz) = (p.x - base_m.x, p.z - base_m.z);
            let hh = 0.5 * height_m;
            let yc = base_m.y + hh;
            let fa = |t: f64| {
                let (x, z) = (ox + t * d.x, oz + t * d.z);
                (x * x + z * z).sqrt() - radius_m
            };
            let fb = |t: f64| (p.y + t * d.y - yc).abs() - hh;
            let alpha = d.x * d.x + d.z * d.z;
            let ta = if alpha > 0.0 {
                (-(ox * d.x + oz * d.z) / alpha).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a_ta, b_ta) = (fa(ta), fb(ta));
            if a_ta >= b_ta {
                // max(A, B) is least where A is.
                return Some(Bounds {
                    kind: Kind::Radial,
                    a: a_ta,
                    b: b_ta,
                    t: ta,
                });
            }
            let tb = if d.y != 0.0 {
                ((yc - p.y) / d.y).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a_tb, b_tb) = (fa(tb), fb(tb));
            if b_tb >= a_tb {
                return Some(Bounds {
                    kind: Kind::Axial,
                    a: a_tb,
                    b: b_tb,
                    t: tb,
                });
            }
            // Between ta and tb one of A, B rises while the other falls; B is
            // linear there, B = λt + μ'. Any τ between gives a valid pair;
            // take the crossing A = B (the deepest point, or the one farthest
            // out), i.e. radial(τ) = λτ + μ' + r.
            let (t_lo, t_hi) = if ta < tb { (ta, tb) } else { (tb, ta) };
            let sigma = if p.y + ta * d.y - yc >= 0.0 {
                1.0
            } else {
                -1.0
            };
            let lam = sigma * d.y;
            let mu = sigma * (p.y - yc) - hh + radius_m;
            let qa = alpha - lam * lam;
            let qb = ox * d.x + oz * d.z - lam * mu;
            let qc = ox * ox + oz * oz - mu * mu;
            let mid = 0.5 * (t_lo + t_hi);
            let tau = if qa.abs() > 1.0e-12 * (alpha + lam * lam) {
                let disc = (qb * qb - qa * qc).max(0.0).sqrt();
                let r1 = (-qb - disc) / qa;
                let r2 = (-qb + disc) / qa;
                if (t_lo..=t_hi).contains(&r1) {
                    r1
                } else if (t_lo..=t_hi).contains(&r2) {
                    r2
                } else {
                    mid
                }
            } else if qb != 0.0 {
                -qc / (2.0 * qb)
            } else {
                mid
            };
            let tau = if tau.is_finite() {
                tau.clamp(t_lo, t_hi)
            } else {
                mid
            };
            Some(Bounds {
                kind: Kind::Pair,
                a: fa(tau),
                b: fb(tau),
                t: tau,
            })
        }
        Shape::Box { .. } => None,
    }
}

/// A pixel rectangle, rows r0..=r1 and columns c0..=c1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    r0: usize,
    r1: usize,
    c0: u32,
    c1: u32,
}

impl Rect {
    /// Whether it holds pixel (r, c).
    #[inline]
    fn holds(&self, r: usize, c: usize) -> bool {
        self.r0 <= r && r <= self.r1 && self.c0 as usize <= c && c <= self.c1 as usize
    }

    /// Whether it meets the pixels of rows `r0..=r1` and columns `c0..=c1`.
    #[inline]
    fn meets(&self, (r0, r1): (usize, usize), (c0, c1): (usize, usize)) -> bool {
        self.r0 <= r1 && r0 <= self.r1 && self.c0 as usize <= c1 && c0 <= self.c1 as usize
    }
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
fn shadow_rect(
    surface: &Surface,
    s: DVec3,
    rad: f64,
    lo: DVec3,
    hi: DVec3,
    m: f64,
) -> Option<Rect> {
    let (nx, ny) = (surface.nx, surface.ny);
    if nx == 0 || ny == 0 {
        return None;
    }
    let all = Some(Rect {
        r0: 0,
        r1: ny - 1,
        c0: 0,
        c1: (nx - 1) as u32,
    });
    let o = surface.centre_m;
    let hs = (s - o).dot(surface.normal);
    let (hq_min, hq_max) = (hs - rad, hs + rad);
    if hq_min.is_nan() || hq_min <= 2.0 * m {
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
        let pr = [
            lam_min * d_lo,
            lam_min * d_hi,
            lam_max * d_lo,
            lam_max * d_hi,
        ];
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
    Some(Rect {
        r0,
        r1,
        c0: c0 as u32,
        c1: c1 as u32,
    })
}

/// What of a solid may hide a line of sight that no other solid hides.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Uncovered {
    /// No statement: all of it (its bounding box).
    Whole,
    /// At most what lies in this box.
    Part(DVec3, DVec3),
    /// Nothing: another solid holds all of it deep inside.
    Nothing,
}

/// The part of solid `i` that may matter on its own: points of it that
/// lie deeper than `delta` inside another solid never decide a line of
/// sight, as every segment through such a point also passes through that
/// solid (its exact test sees a chord at least `delta` long on either side
/// of the point, far beyond any rounding, where the first solid's exact
/// test may see a chord of rounding size only).
///
/// So the pixels where the solid's verdicts count are those whose lines of
/// sight may pass through the box returned (its shadow rectangle); at
/// every other pixel the other solid's verdicts already include the
/// solid's. For the note's person: the head sphere lies inside the body
/// cylinder but for the cap above the body's top, a box 13 cm wide and
/// 2 cm high instead of the head's 24 cm.
///
/// Worked out for a sphere inside a vertical cylinder (radially by more
/// than `delta`, and above its base): the part within `delta` of the
/// cylinder's top or above it. Every other pair says [`Uncovered::Whole`].
fn uncovered(solids: &[Solid], i: usize, delta: f64) -> Uncovered {
    let Shape::Sphere {
        centre_m: c,
        radius_m: rho,
    } = solids[i].shape
    else {
        return Uncovered::Whole;
    };
    for other in solids {
        let Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } = other.shape
        else {
            continue;
        };
        let off = ((c.x - base_m.x).powi(2) + (c.z - base_m.z).powi(2)).sqrt();
        let (y0, y1) = (base_m.y, base_m.y + height_m);
        // (Written so that NaN fails. Solid i is a sphere, so `other` is
        // another solid.)
        let inside = off + rho <= radius_m - 2.0 * delta && c.y - rho >= y0 + 2.0 * delta;
        if !inside {
            continue;
        }
        let cut = y1 - 2.0 * delta;
        if c.y + rho <= cut {
            return Uncovered::Nothing;
        }
        // The widest slice of the sphere at or above `cut`, and some room
        // for the rounding of this computation.
        let half = if cut >= c.y {
            (rho * rho - (cut - c.y).powi(2)).max(0.0).sqrt()
        } else {
            rho
        } + delta;
        return Uncovered::Part(
            DVec3::new(c.x - half, cut - delta, c.z - half),
            DVec3::new(c.x + half, c.y + rho + delta, c.z + half),
        );
    }
    Uncovered::Whole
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
    /// Number of sub-sources (1 for a point).
    subsources: usize,
    /// Per solid, parameters [t0, t1] outside which no point of a segment
    /// from the surface to a sub-source comes within 4m of the solid (by
    /// height above the surface).
    t_range: Vec<[f64; 2]>,
    /// A soft disc's pattern by coordinate, for whole-disc verdicts.
    disc: Option<silhouette::DiscPattern>,
    /// A soft disc's visibility with k sub-sources clear, at k:
    /// (k / n) as f32, the naive method's expression.
    fractions: Vec<f32>,
    /// The surface is vertical (its normal has no y component).
    vertical_plane: bool,
    /// Every pixel faces the source, which sends the same everywhere
    /// (isotropic, and far above the surface's plane next to any rounding):
    /// [`lit_factor`] is 1 everywhere.
    all_lit: bool,
}

impl<'a> Plan<'a> {
    fn new(surface: &Surface, source: &'a Source, solids: &[Solid]) -> Plan<'a> {
        let reach_m = source.emitter.bounding_radius_m();
        // Largest coordinate involved: rounding errors scale with it.
        let mut scale = surface.centre_m.abs().max_element() + surface.width_m + surface.height_m;
        scale = scale.max(source.position_m.abs().max_element() + reach_m);
        for so in solids {
            scale = scale
                .max(so.lo.abs().max_element())
                .max(so.hi.abs().max_element());
        }
        let margin_m = 1.0e-6 * (1.0 + scale);
        let uncovered: Vec<Uncovered> = (0..solids.len())
            .map(|i| uncovered(solids, i, 4.0 * margin_m))
            .collect();
        let rects = uncovered
            .iter()
            .zip(solids)
            .map(|(part, so)| {
                let (lo, hi) = match *part {
                    Uncovered::Whole => (so.lo, so.hi),
                    Uncovered::Part(lo, hi) => (lo, hi),
                    Uncovered::Nothing => return None,
                };
                shadow_rect(surface, source.position_m, reach_m, lo, hi, margin_m)
            })
            .collect();
        let pattern = Pattern::of(source);
        let subsources = match &pattern {
            Pattern::Point => 1,
            Pattern::Disc { offsets, .. } => offsets.len(),
            Pattern::Panel { points, .. } => points.len(),
        };
        let o = surface.centre_m;
        let hs = (source.position_m - o).dot(surface.normal);
        let t_range = solids
            .iter()
            .map(|so| {
                let (h_lo, h_hi) = box_range(so.lo, so.hi, o, surface.normal);
                let c = 4.0 * margin_m;
                let t0 = if hs + reach_m > 0.0 {
                    ((h_lo - c) / (hs + reach_m)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let t1 = if hs - reach_m > c {
                    ((h_hi + c) / (hs - reach_m)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                if t0 <= t1 { [t0, t1] } else { [0.0, 1.0] }
            })
            .collect();
        let fractions = match &pattern {
            Pattern::Disc { offsets, .. } => {
                let n = offsets.len();
                (0..=n).map(|k| (k as f64 / n as f64) as f32).collect()
            }
            _ => Vec::new(),
        };
        let disc = match &pattern {
            Pattern::Disc { offsets, .. } => Some(silhouette::DiscPattern::new(offsets)),
            _ => None,
        };
        Plan {
            source,
            pattern,
            reach_m,
            margin_m,
            rects,
            subsources,
            t_range,
            disc,
            fractions,
            vertical_plane: surface.normal.y == 0.0,
            all_lit: matches!(source.distribution, Distribution::Isotropic) && hs > margin_m,
        }
    }
}

/// Largest memo table per strip (sub-sources × solids); beyond it
/// sub-sources are tested exactly every time.
const MEMO_CAP: usize = 1 << 20;

/// Columns (or rows) per strip of the visibility pass when the strips run
/// in parallel. Shadows cover a few strips only, so narrow strips balance
/// the threads: 16 instead of 32 took one render of note-b at 800 × 400 ×
/// 64 on 2 threads from 29–31 to 20–21 ms (fastest of 15 interleaved runs);
/// 8 gains nothing more, and each strip starts its walk cold.
const STRIP: usize = 16;

/// Most pixels per strip when one thread walks (the walk keeps ~100 bytes
/// per pixel).
const WALK_STEPS: usize = 1 << 16;

/// Never expires.
const FOREVER: f64 = f64::INFINITY;

/// A verdict that holds while the lines of sight have moved less than its
/// thresholds: `dx < t[0]`, `dy < t[1]` and `dx + dy < t[2]`, where dx and
/// dy bound the horizontal (xz) and vertical (y) displacement of the
/// segment points near the solid (see [`Walker`]).
#[derive(Debug, Clone, Copy)]
struct Cert {
    blocked: bool,
    t: [f64; 3],
}

impl Cert {
    const EXPIRED: Cert = Cert {
        blocked: false,
        t: [f64::NEG_INFINITY; 3],
    };

    #[inline]
    fn holds(&self, dx: f64, dy: f64) -> bool {
        dx < self.t[0] && dy < self.t[1] && dx + dy < self.t[2]
    }
}

/// A certified verdict from clearance bounds, for segments that may lie
/// `ext_lo` (any of them) or `ext_hi` (at the bounded point) away from the
/// one bounded. `dx`, `dy`: current displacement sums of the solid.
#[inline]
fn certify(b: &Bounds, ext_lo: f64, ext_hi: f64, m: f64, dx: f64, dy: f64) -> Option<Cert> {
    let (ca, cb) = (b.a - ext_lo - m, b.b - ext_lo - m);
    let (ia, ib) = (-(b.a + ext_hi) - m, -(b.b + ext_hi) - m);
    let (blocked, t) = match b.kind {
        Kind::Iso if ca > 0.0 => (false, [FOREVER, FOREVER, dx + dy + ca]),
        Kind::Iso if ia > 0.0 => (true, [FOREVER, FOREVER, dx + dy + ia]),
        Kind::Radial if ca > 0.0 => (false, [dx + ca, FOREVER, FOREVER]),
        Kind::Axial if cb > 0.0 => (false, [FOREVER, dy + cb, FOREVER]),
        Kind::Pair if ca > 0.0 && cb > 0.0 => (false, [dx + ca, dy + cb, FOREVER]),
        Kind::Radial | Kind::Axial | Kind::Pair if ia > 0.0 && ib > 0.0 => {
            (true, [dx + ia, dy + ib, FOREVER])
        }
        _ => return None,
    };
    Some(Cert { blocked, t })
}

fn xz_y(v: DVec3) -> (f64, f64) {
    ((v.x * v.x + v.z * v.z).sqrt(), v.y.abs())
}

/// Outcome of classifying a pixel's cone against every candidate solid.
enum Verdict {
    Clear,
    Blocked,
    /// Some solids undecided (listed in the walker).
    Undecided,
}

/// One pixel of a strip's walk.
#[derive(Debug, Clone, Copy)]
struct Step {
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
struct LineSolid {
    i: u32,
    slot: u32,
    lo: u32,
    hi: u32,
    wp: f64,
}

/// The solids of one line of the walk: `solids[a..b]` of the walker.
#[derive(Debug, Clone, Copy)]
struct Line {
    a: u32,
    b: u32,
}

/// End of a bucket list.
const NIL: u32 = u32::MAX;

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
struct Walker<'a> {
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

/// Rows and columns of a tile of pixels (see [`tile_cone`] and the
/// private `discs` module).
const TILE_R: usize = 4;
const TILE_C: usize = 4;

/// The tiles of `TILE_R` × `TILE_C` pixels that cover a strip: rows
/// `r.0..r.1` and columns `c.0..c.1`.
struct TileGrid {
    /// First tile row and column, tile columns, tiles.
    tr0: usize,
    tc0: usize,
    ntc: usize,
    count: usize,
}

impl TileGrid {
    fn new(r: (usize, usize), c: (usize, usize)) -> TileGrid {
        let (tr0, tc0) = (r.0 / TILE_R, c.0 / TILE_C);
        let ntr = r.1.saturating_sub(1) / TILE_R + 1 - tr0;
        let ntc = c.1.saturating_sub(1) / TILE_C + 1 - tc0;
        TileGrid {
            tr0,
            tc0,
            ntc,
            count: ntr * ntc,
        }
    }

    /// The tile holding pixel (r, c) of the strip.
    #[inline]
    fn index(&self, r: usize, c: usize) -> usize {
        (r / TILE_R - self.tr0) * self.ntc + (c / TILE_C - self.tc0)
    }
}

/// What a whole tile's cones do (see [`tile_cone`]): not worked out yet,
/// every line of sight clear, every one hidden, or to be walked pixel by
/// pixel.
const TILE_UNSEEN: u8 = 0;
const TILE_CLEAR: u8 = 1;
const TILE_BLOCKED: u8 = 2;
const TILE_WALK: u8 = 3;

/// The verdict of the tile holding pixel (r, c) on the cones from all its
/// pixels to the whole source, against every solid whose shadow rectangle
/// meets it: proved once at the tile's centre c with room for the pixels'
/// distance from it.
///
/// A point at parameter t of a line of sight from pixel p to a point q'
/// of the source lies within (1 − t)|p − c| + t R of the point at t of the
/// axis from c to the source's centre, horizontally and vertically apart;
/// the axis's clearance bound covers t R (as the walk's cone verdicts do)
/// and must keep room for (1 − t₀)|p − c| (the walk's displacement, here
/// from the centre to the farthest corner). So a tile clear of every such
/// solid needs no walk (its visibility is 1); a tile one solid hides
/// wholly has visibility 0 at every pixel (a point or a disc, every pixel
/// lit; else it is walked). Clearance bounds need a sphere or a cylinder:
/// a box sends its tiles to the walk.
fn tile_cone(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    r: usize,
    c: usize,
    tally: &mut impl Tally,
) -> u8 {
    let surface = grid.surface;
    let (r0, c0) = (r / TILE_R * TILE_R, c / TILE_C * TILE_C);
    let r1 = (r0 + TILE_R - 1).min(surface.ny - 1);
    let c1 = (c0 + TILE_C - 1).min(surface.nx - 1);
    let span = discs::TileSpan::new(grid, (r0, r1), (c0, c1));
    let may_block = plan.all_lit && matches!(plan.pattern, Pattern::Point | Pattern::Disc { .. });
    let mut verdict = TILE_CLEAR;
    for (i, rc) in plan.rects.iter().enumerate() {
        let Some(rc) = rc else {
            continue;
        };
        if !rc.meets((r0, r1), (c0, c1)) {
            continue;
        }
        tally.cone();
        match whole_tile_cone(plan, &solids[i].shape, i, span.centre, span.reach) {
            Some(true) => return if may_block { TILE_BLOCKED } else { TILE_WALK },
            Some(false) => {}
            None => verdict = TILE_WALK,
        }
    }
    verdict
}

/// Solid i's verdict on the cones from every pixel of a tile (its
/// `centre`, and the farthest distance from it to a pixel horizontally and
/// vertically, `reach`) to the whole source, when one verdict holds for
/// all: `Some(true)` if every line of sight is hidden, `Some(false)` if
/// every one is clear (see [`tile_cone`] for why the room suffices).
#[inline]
fn whole_tile_cone(
    plan: &Plan,
    shape: &Shape,
    i: usize,
    centre: DVec3,
    reach: [f64; 2],
) -> Option<bool> {
    let slack = 1.0 + 1.0e-9;
    let (s, rad, m) = (plan.source.position_m, plan.reach_m, plan.margin_m);
    let tr = plan.t_range[i];
    let wp = 1.0 - tr[0];
    let cert = clearance(shape, centre, s)
        .and_then(|bd| certify(&bd, tr[1] * rad, bd.t * rad * (1.0 + 1.0e-9), m, 0.0, 0.0))?;
    cert.holds(wp * reach[0] * slack, wp * reach[1] * slack)
        .then_some(cert.blocked)
}

/// A |Δe₁| + B |Δe₂|, horizontally (xz) and vertically (y): bounds on how
/// far a sub-source (a, b) with |a| ≤ A, |b| ≤ B moves, in units of R,
/// when the basis changes by (Δe₁, Δe₂).
fn turn_of(extent: [f64; 2], de1: DVec3, de2: DVec3) -> [f64; 2] {
    let ((h1, v1), (h2, v2)) = (xz_y(de1), xz_y(de2));
    [
        extent[0] * h1 + extent[1] * h2,
        extent[0] * v1 + extent[1] * v2,
    ]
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

/// The pixel centres of a surface, with the arithmetic of
/// [`Surface::pixel_centre`] (so the same bits).
struct Grid<'a> {
    surface: &'a Surface,
    /// In-plane coordinate along u of each column, along v of each row.
    a: Vec<f64>,
    b: Vec<f64>,
}

impl<'a> Grid<'a> {
    fn new(surface: &'a Surface) -> Grid<'a> {
        Grid {
            surface,
            a: (0..surface.nx).map(|c| surface.pixel_uv(0, c).0).collect(),
            b: (0..surface.ny).map(|r| surface.pixel_uv(r, 0).1).collect(),
        }
    }
    #[inline]
    fn point(&self, r: usize, c: usize) -> DVec3 {
        self.surface.centre_m + self.a[c] * self.surface.u + self.b[r] * self.surface.v
    }
}

/// Unoccluded light of an isotropic point or disc source along one row:
/// `see` and I f cos θ / (r² + ε) with f = 1, written so that the compiler
/// can vectorise it (no branch, no call).
fn shade_row_isotropic(source: &Source, grid: &Grid, b: f64, eps: f64, urow: &mut [f32]) {
    let surface = grid.surface;
    let (o, u, v, n) = (surface.centre_m, surface.u, surface.v, surface.normal);
    let s = source.position_m;
    let intensity = source.intensity * 1.0;
    for (out, &a) in urow.iter_mut().zip(&grid.a) {
        let px = (o.x + a * u.x) + b * v.x;
        let py = (o.y + a * u.y) + b * v.y;
        let pz = (o.z + a * u.z) + b * v.z;
        let (tx, ty, tz) = (s.x - px, s.y - py, s.z - pz);
        let r2 = tx * tx + ty * ty + tz * tz;
        let r = r2.sqrt();
        let cos_t = (tx * n.x + ty * n.y + tz * n.z) / r;
        let e = intensity * cos_t / (r2 + eps);
        // r = 0 gives cos_t = NaN, which fails the test like the naive path.
        *out = if cos_t > 0.0 { e as f32 } else { 0.0 };
    }
}

/// The row pass: unoccluded light of every pixel of row r, and for
/// panels their visibility with nothing in the way (other sources leave
/// the row's visibility at 1).
fn shade_row(plan: &Plan, grid: &Grid, r: usize, eps: f64, urow: &mut [f32], vrow: &mut [f32]) {
    let source = plan.source;
    let n = grid.surface.normal;
    match &plan.pattern {
        Pattern::Panel { normal, points } => {
            for (c, (uo, vo)) in urow.iter_mut().zip(vrow.iter_mut()).enumerate() {
                let p = grid.point(r, c);
                let (u, v) = match see(source, p, n) {
                    Some(seen) => shade_panel(
                        source.intensity,
                        seen.f,
                        *normal,
                        points,
                        p,
                        n,
                        eps,
                        |_, _| false,
                    ),
                    None => (0.0, 1.0),
                };
                *uo = u as f32;
                *vo = v as f32;
            }
        }
        _ if matches!(source.distribution, Distribution::Isotropic) => {
            shade_row_isotropic(source, grid, grid.b[r], eps, urow)
        }
        _ => {
            for (c, uo) in urow.iter_mut().enumerate() {
                *uo = match see(source, grid.point(r, c), n) {
                    Some(seen) => (source.intensity * seen.f * seen.cos_t / (seen.r2 + eps)) as f32,
                    None => 0.0,
                };
            }
        }
    }
}

/// Which way the visibility pass walks: down the columns when the
/// surface's v axis is the more vertical one (a wall: the shadows of
/// vertical cylinders keep their radial margins along a column), else
/// along the rows. Either way is exact; this only decides how long kept
/// verdicts last.
fn walk_columns(surface: &Surface) -> bool {
    surface.v.y.abs() >= surface.u.y.abs()
}

/// The walk's largest buffers, kept per thread from one strip to the next:
/// fresh ones cost a page fault every 4 KiB.
#[derive(Default)]
struct Scratch {
    steps: Vec<Step>,
    sums: Vec<[f64; 2]>,
    head: Vec<u32>,
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// The pixels of the strip of lines `first..last` (columns if `columns`):
/// its rows `r.0..r.1` and columns `c.0..c.1`.
fn strip_span(
    surface: &Surface,
    columns: bool,
    (first, last): (usize, usize),
) -> ((usize, usize), (usize, usize)) {
    if columns {
        ((0, surface.ny), (first, last))
    } else {
        ((first, last), (0, surface.nx))
    }
}

/// The visibility pass over one strip (lines `first..last`): (pixel index,
/// visibility) where it differs from 1.
fn walk_strip<T: Tally>(
    plan: &Plan,
    grid: &Grid,
    solids: &[Solid],
    first: usize,
    last: usize,
    eps: f64,
) -> (Vec<(u32, f32)>, T) {
    let mut tally = T::default();
    let columns = walk_columns(grid.surface);
    if plan.disc.is_some() {
        let (rows, cols) = strip_span(grid.surface, columns, (first, last));
        let out = discs::disc_strip(plan, grid, solids, rows, cols, &mut tally);
        return (out, tally);
    }
    let scratch = SCRATCH.take();
    let mut walker = Walker::new(
        plan,
        grid,
        solids,
        (first, last),
        columns,
        scratch,
        &mut tally,
    );
    let out = walker.run(grid.surface.nx, grid.surface.normal, eps, &mut tally);
    SCRATCH.set(Scratch {
        steps: walker.steps,
        sums: walker.sums,
        head: walker.head,
    });
    (out, tally)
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
    // Zeroed memory comes lazily from the system, and the rows write every
    // value; the visibility starts at 1 (one pass, where zeroed memory
    // reused from an earlier render would take two).
    let mut unoccluded = vec![0.0f32; nx * ny];
    let mut visibility = vec![1.0f32; nx * ny];
    let eps = scene.settings.epsilon_m2;
    let tally = match method {
        Method::Naive => {
            let n = surface.normal;
            let pattern = Pattern::of(source);
            let mut tally = T::default();
            for (r, (urow, vrow)) in unoccluded
                .chunks_mut(nx)
                .zip(visibility.chunks_mut(nx))
                .enumerate()
            {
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
            let parallel = parallel && nx * ny >= PARALLEL_PIXELS;
            let plan = Plan::new(surface, source, solids);
            let grid = Grid::new(surface);
            let row = |(r, (urow, vrow)): (usize, (&mut [f32], &mut [f32]))| {
                shade_row(&plan, &grid, r, eps, urow, vrow);
                progress(1);
            };
            let (lines, long) = if walk_columns(surface) {
                (nx, ny)
            } else {
                (ny, nx)
            };
            // Narrow strips balance the threads; on one thread, wide ones
            // start cold less often (within a bound on the walk's memory).
            let width = if parallel {
                STRIP
            } else {
                // (A multiple of the tiles' size, 4 either way, so that no tile of a
                // disc's pass straddles two strips.)
                (WALK_STEPS / long.max(1) / TILE_C * TILE_C)
                    .max(STRIP)
                    .min(lines.max(1))
            };
            let strips: Vec<(usize, usize)> = (0..lines)
                .step_by(width)
                .map(|a| (a, (a + width).min(lines)))
                .collect();
            let any = plan.rects.iter().any(Option::is_some);
            let walk = |&(a, b): &(usize, usize)| walk_strip::<T>(&plan, &grid, solids, a, b, eps);
            let results: Vec<(Vec<(u32, f32)>, T)> = if parallel {
                unoccluded
                    .par_chunks_mut(nx)
                    .zip(visibility.par_chunks_mut(nx))
                    .enumerate()
                    .for_each(row);
                if any {
                    strips.par_iter().map(walk).collect()
                } else {
                    Vec::new()
                }
            } else {
                unoccluded
                    .chunks_mut(nx)
                    .zip(visibility.chunks_mut(nx))
                    .enumerate()
                    .for_each(row);
                if any {
                    strips.iter().map(walk).collect()
                } else {
                    Vec::new()
                }
            };
            let mut tally = T::default();
            tally.pixels((nx * ny) as u64);
            for (changes, t) in results {
                for (i, v) in changes {
                    visibility[i as usize] = v;
                }
                tally = tally.merge(t);
            }
            tally
        }
    };
    (
        SourceLayer {
            source: source_index,
            unoccluded,
            visibility,
        },
        tally,
    )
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
pub fn render_with(
    scene: &Scene,
    method: Method,
    parallel: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Render {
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
            let sources: Vec<usize> = scene.enabled_sources().map(|(k, _)| k).collect();
            let one = |&k: &usize| {
                render_layer::<T>(scene, surface, k, &solids, method, parallel, progress)
            };
            // The fast method renders the layers side by side as well (their
            // rows and strips already run in parallel; several layers give
            // the threads more to balance). The naive one stays on one
            // thread. Either way the layers come back in source order.
            let done: Vec<(SourceLayer, T)> = if method == Method::Fast && parallel {
                sources.par_iter().map(one).collect()
            } else {
                sources.iter().map(one).collect()
            };
            let mut layers = Vec::with_capacity(done.len());
            for (layer, t) in done {
                layers.push(layer);
                total = std::mem::take(&mut total).merge(t);
            }
            let rgb = composite(scene, surface.nx * surface.ny, &layers);
            SurfaceRender {
                surface: si,
                nx: surface.nx,
                ny: surface.ny,
                layers,
                rgb,
            }
        })
        .collect();
    (Render { surfaces }, total)
}

/// E_RGB = Σ_k v_k E_k c_k, per pixel, in the order of the layers (in
/// parallel over blocks of pixels; each pixel sums in layer order).
///
/// Runs of `RUN` pixels are collected straight into the result (rayon
/// writes an indexed iterator's items into the vector's spare capacity):
/// no pass zeroes it first, as `vec![0.0; n]` on reused memory would, on
/// one thread, before the parallel part starts.
#[must_use]
pub fn composite(scene: &Scene, npix: usize, layers: &[SourceLayer]) -> Vec<f32> {
    const RUN: usize = 64;
    let colours: Vec<[f32; 3]> = layers
        .iter()
        .map(|l| scene.sources[l.source].colour.map(|x| x as f32))
        .collect();
    // Pixels start..start + out.len() (a layer shorter than the surface,
    // which none is, adds nothing past its end).
    let run = |start: usize, out: &mut [[f32; 3]]| {
        for (i, (l, c)) in layers.iter().zip(&colours).enumerate() {
            let end = start + out.len();
            let v = l.visibility.get(start..end).unwrap_or_default();
            let u = l.unoccluded.get(start..end).unwrap_or_default();
            for ((px, &v), &u) in out.iter_mut().zip(v).zip(u) {
                let e = v * u;
                if i == 0 {
                    // 0 + x: the same bits as adding to 0.
                    *px = [0.0 + e * c[0], 0.0 + e * c[1], 0.0 + e * c[2]];
                } else {
                    px[0] += e * c[0];
                    px[1] += e * c[1];
                    px[2] += e * c[2];
                }
            }
        }
    };
    let full = npix / RUN;
    let block = |k: usize| {
        let mut out = [[0.0f32; 3]; RUN];
        run(k * RUN, &mut out);
        out
    };
    let mut runs: Vec<[[f32; 3]; RUN]> = Vec::with_capacity(full + 1);
    if npix >= PARALLEL_PIXELS {
        (0..full)
            .into_par_iter()
            .with_min_len(128)
            .map(block)
            .collect_into_vec(&mut runs);
    } else {
        runs.extend((0..full).map(block));
    }
    let mut rgb = runs.into_flattened();
    let mut rest = vec![[0.0f32; 3]; npix - full * RUN];
    run(full * RUN, &mut rest);
    rgb.extend(rest);
    rgb.into_flattened()
}

/// Below this many pixels a layer is rendered on one thread: starting the
/// threads would cost more than it saves (the result is the same).
const PARALLEL_PIXELS: usize = 1 << 15;

/// The unoccluded illuminance of `source` at point `p` on a surface with
/// normal `n`, without any occluder: I f cos θ / (r² + ε) (panels: the sum
/// over their sub-sources). For tests and read-outs.
#[must_use]
pub fn point_illuminance(scene: &Scene, source: &Source, p: DVec3, n: DVec3) -> f64 {
    shade_naive(
        source,
        &Pattern::of(source),
        &[],
        p,
        n,
        scene.settings.epsilon_m2,
        &mut NoCount,
    )
    .0
}

/// Whether an emitter is extended (has more than one sample point).
#[must_use]
pub fn is_extended(e: &Emitter) -> bool {
    !matches!(e, Emitter::Point)
}

#[cfg(test)]
mod tests {
    //! The conservative tests must never disagree with the exact test.
    use super::*;
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = DVec3> {
        (-3.0f64..3.0, -0.5f64..3.5, -1.0f64..6.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    fn shape() -> impl Strategy<Value = Shape> {
        (0usize..3, v3(), 0.05f64..1.0, 0.1f64..2.0).prop_map(|(k, c, r, h)| match k {
            0 => Shape::Sphere {
                centre_m: c,
                radius_m: r,
            },
            1 => Shape::Cylinder {
                base_m: c,
                radius_m: r,
                height_m: h,
            },
            _ => Shape::Box {
                min_m: c,
                max_m: c + DVec3::new(r, h, r * 0.7),
            },
        })
    }

    /// A point within `r` of the origin.
    fn offset() -> impl Strategy<Value = DVec3> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| {
            let v = DVec3::new(x, y, z);
            if v.length() > 1.0 { v / v.length() } else { v }
        })
    }

    const M: f64 = 1.0e-5;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

        /// A verdict certified for a segment holds, for the exact test, on
        /// every segment whose points moved less than its thresholds, the
        /// horizontal and vertical parts apart.
        #[test]
        fn certified_verdicts_survive_displacements(
            sh in shape(), p in v3(), q in v3(), dp in offset(), dq in offset(), scale in 0.0f64..0.3,
        ) {
            let Some(b) = clearance(&sh, p, q) else { return Ok(()) };
            let Some(cert) = certify(&b, 0.0, 0.0, M, 0.0, 0.0) else { return Ok(()) };
            prop_assert_eq!(segment_hits_shape(&sh, p, q), cert.blocked);
            let (dp, dq) = (dp * scale, dq * scale);
            // Every point of the segment moves by at most max(|Δp|, |Δq|)
            // in each part (t-range [0, 1]); a hidden verdict's point by
            // (1 − t) Δp + t Δq.
            let (hp, vp) = xz_y(dp);
            let (hq, vq) = xz_y(dq);
            let (dx, dy) = if cert.blocked {
                ((1.0 - b.t) * hp + b.t * hq, (1.0 - b.t) * vp + b.t * vq)
            } else {
                (hp.max(hq), vp.max(vq))
            };
            if cert.holds(dx, dy) {
                prop_assert_eq!(segment_hits_shape(&sh, p + dp, q + dq), cert.blocked, "{:?} {:?}", b, cert);
            }
        }

        /// The cone verdicts (clearance of the axis, or `classify` for
        /// boxes) hold for every sub-source within R of the centre.
        #[test]
        fn cone_verdicts_hold_for_every_subsource(
            sh in shape(), p in v3(), s in v3(), rad in 0.0f64..0.8, offs in prop::collection::vec(offset(), 24),
        ) {
            let so = Solid::of(&sh);
            let verdict = pixel_cone(&so, 1.0, p, s, rad, M);
            for o in &offs {
                let q = s + *o * rad;
                match verdict {
                    Cone::Clear => prop_assert!(!segment_hits_shape(&sh, p, q)),
                    Cone::Blocked => prop_assert!(segment_hits_shape(&sh, p, q)),
                    Cone::Undecided => {}
                }
            }
            // `classify` on its own, for every shape.
            match classify(&so, p, s, rad, M) {
                Cone::Clear => for o in &offs { prop_assert!(!segment_hits_shape(&sh, p, s + *o * rad)) },
                Cone::Blocked => for o in &offs { prop_assert!(segment_hits_shape(&sh, p, s + *o * rad)) },
                Cone::Undecided => {}
            }
        }

        /// A sphere inside a vertical cylinder: a segment that hits the
        /// sphere but not the box of its uncovered part hits the cylinder
        /// (so the sphere can be left out wherever no line of sight meets
        /// that box). Segments from anywhere, aimed at points on or just
        /// off the sphere's surface and at points over the sphere at the
        /// height of the cylinder's top, just above or below it.
        #[test]
        fn a_sphere_adds_nothing_outside_its_uncovered_part(
            off in (0.0f64..1.0, 0.0f64..std::f64::consts::TAU),
            rho in 0.05f64..0.2, sink in -0.25f64..0.25,
            p in v3(), aims in prop::collection::vec((v3(), -1.0f64..1.0), 16),
        ) {
            let cylinder = Shape::Cylinder { base_m: DVec3::new(0.1, -1.0, -0.2), radius_m: 0.3, height_m: 1.6 };
            let delta = 4.0 * M;
            // The sphere's centre within reach of the cylinder's side, its
            // top from 0.25 below to 0.25 above the cylinder's (y₁ = 0.6).
            let room = 0.3 - rho - 2.0 * delta;
            let c = DVec3::new(0.1 + room * off.0 * off.1.cos(), 0.6 + sink - rho, -0.2 + room * off.0 * off.1.sin());
            let sphere = Shape::Sphere { centre_m: c, radius_m: rho };
            let solids = [Solid::of(&cylinder), Solid::of(&sphere)];
            let part = uncovered(&solids, 1, delta);
            prop_assert!(part != Uncovered::Whole);
            prop_assert_eq!(uncovered(&solids, 0, delta), Uncovered::Whole);
            let p = p * 3.0;
            for (aim, along) in &aims {
                // Through a point on (or just off) the sphere's surface,
                // or one over the sphere at (or just off) the height of the
                // cylinder's top, then beyond.
                let on = c + aim.normalize_or(DVec3::Y) * rho * (1.0 + 1.0e-7 * along);
                let rim = DVec3::new(c.x + aim.x * rho, 0.6 + 1.0e-7 * along, c.z + aim.z * rho);
                for target in [on, rim] {
                    let q = p + (target - p) * (1.5 + along.abs());
                    let through_part = match part {
                        Uncovered::Part(min_m, max_m) => segment_hits_shape(&Shape::Box { min_m, max_m }, p, q),
                        _ => false,
                    };
                    if segment_hits_shape(&sphere, p, q) && !through_part {
                        prop_assert!(segment_hits_shape(&cylinder, p, q), "{:?} {p} {q}", part);
                    }
                }
            }
        }

        /// No pixel outside a solid's shadow rectangle sees that solid in
        /// front of any sub-source.
        #[test]
        fn shadow_rectangles_are_conservative(
            sh in shape(), s in v3(), rad in 0.0f64..0.8, offs in prop::collection::vec(offset(), 8),
            near in proptest::bool::ANY,
            nx in 4usize..24, ny in 4usize..16, tilt in -0.5f64..0.5,
        ) {
            let surface = test_surface(false, nx, ny, tilt);
            // Half the cases: source in front, solid between it and the wall.
            let (sh, s) = if near {
                let sh = match sh {
                    Shape::Sphere { centre_m, radius_m } => Shape::Sphere { centre_m: DVec3::new(centre_m.x, centre_m.y, 2.0 + centre_m.z.abs() / 3.0), radius_m },
                    Shape::Cylinder { base_m, radius_m, height_m } => Shape::Cylinder { base_m: DVec3::new(base_m.x, 0.0, 2.0 + base_m.z.abs() / 3.0), radius_m, height_m },
                    Shape::Box { min_m, max_m } => Shape::Box { min_m: DVec3::new(min_m.x, min_m.y, 2.5), max_m: DVec3::new(max_m.x, max_m.y, 2.5 + (max_m.z - min_m.z)) },
                };
                (sh, DVec3::new(s.x, s.y, s.z.min(1.0) - 0.5))
            } else {
                (sh, s)
            };
            let so = Solid::of(&sh);
            let rect = shadow_rect(&surface, s, rad, so.lo, so.hi, M);
            for r in 0..ny {
                for c in 0..nx {
                    let inside = rect.is_some_and(|rc| rc.holds(r, c));
                    if inside {
                        continue;
                    }
                    let p = surface.pixel_centre(r, c);
                    for o in &offs {
                        prop_assert!(!segment_hits_shape(&sh, p, s + *o * rad), "pixel ({r}, {c}) outside {rect:?}");
                    }
                }
            }
        }
    }

    /// How far from the exact test a tile's verdicts were found: `Err` on
    /// the first pixel and sub-source where they disagree.
    fn check_tile_cones(
        sh: Shape,
        s: DVec3,
        diameter: f64,
        offs: &[DVec3],
        surface: &Surface,
        room: f64,
    ) -> Result<[usize; 2], String> {
        let emitter = if diameter > 0.0 {
            Emitter::SoftDisc {
                diameter_m: diameter,
                subsources: 16,
            }
        } else {
            Emitter::Point
        };
        let source = Source {
            label: "s".into(),
            position_m: s,
            intensity: 1.0,
            colour: [1.0; 3],
            colour_description: String::new(),
            emitter,
            distribution: Distribution::Isotropic,
            enabled: true,
        };
        let solids = [Solid::of(&sh)];
        let mut plan = Plan::new(surface, &source, &solids);
        let grid = Grid::new(surface);
        let rad = plan.reach_m;
        // The tile's room, scaled (1: as rendered; less: a test of the test).
        plan.t_range = plan
            .t_range
            .iter()
            .map(|&[t0, t1]| [1.0 - (1.0 - t0) * room, t1])
            .collect();
        let mut decided = [0usize; 2];
        for r in (0..surface.ny).step_by(TILE_R) {
            for c in (0..surface.nx).step_by(TILE_C) {
                let verdict = tile_cone(&plan, &grid, &solids, r, c, &mut NoCount);
                if verdict == TILE_WALK {
                    continue;
                }
                decided[usize::from(verdict == TILE_BLOCKED)] += 1;
                let r1 = (r + TILE_R).min(surface.ny);
                let c1 = (c + TILE_C).min(surface.nx);
                for (rr, cc) in (r..r1).flat_map(|rr| (c..c1).map(move |cc| (rr, cc))) {
                    let p = surface.pixel_centre(rr, cc);
                    for o in offs {
                        let hit = segment_hits_shape(&sh, p, s + *o * rad);
                        if hit != (verdict == TILE_BLOCKED) {
                            return Err(format!("tile ({r}, {c}) pixel ({rr}, {cc}): {verdict}"));
                        }
                    }
                }
            }
        }
        Ok(decided)
    }

    /// A 6 × 3 m wall 5 m from the origin, its normal tilted by `tilt`
    /// about the vertical, or a floor below the stage tilted the same way.
    fn test_surface(floor: bool, nx: usize, ny: usize, tilt: f64) -> Surface {
        let (centre_m, normal) = if floor {
            (
                DVec3::new(0.0, -0.6, 2.5),
                DVec3::new(tilt, 1.0, 0.0).normalize(),
            )
        } else {
            (
                DVec3::new(0.0, 1.5, 5.0),
                DVec3::new(tilt, 0.0, -1.0).normalize(),
            )
        };
        let up = if floor { DVec3::Z } else { DVec3::Y };
        let u = up.cross(normal).normalize();
        Surface {
            label: "s".into(),
            centre_m,
            normal,
            u,
            v: u.cross(normal),
            width_m: 6.0,
            height_m: 3.0,
            nx,
            ny,
            reflectance: 1.0,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

        /// A tile decided whole (clear, or hidden by one solid) is decided
        /// the same way by the exact test at every one of its pixels and
        /// every point of the source.
        #[test]
        fn tile_cones_hold_at_every_pixel(
            sh in shape(), s in v3(), diameter in 0.0f64..1.2, offs in prop::collection::vec(offset(), 12),
            floor in proptest::bool::ANY, nx in 4usize..40, ny in 4usize..24, tilt in -0.4f64..0.4,
        ) {
            let surface = test_surface(floor, nx, ny, tilt);
            // The source in front of the surface.
            let s = if floor { DVec3::new(s.x, s.y.abs() + 0.5, s.z) } else { DVec3::new(s.x, s.y, s.z.min(1.0) - 0.5) };
            let result = check_tile_cones(sh, s, diameter, &offs, &surface, 1.0);
            prop_assert!(result.is_ok(), "{:?}", result);
        }
    }

    /// The tiles' verdicts are tested where it matters: on the note's
    /// person under its key light, tiles are decided both ways, and
    /// without the room for the pixels' distance from the tile's centre
    /// some verdicts are wrong (so the test above can fail).
    #[test]
    fn tile_cones_need_their_room() {
        let body = Shape::Cylinder {
            base_m: DVec3::new(0.0, 0.0, 2.5),
            radius_m: 0.25,
            height_m: 1.8,
        };
        let key = DVec3::new(-1.5, 2.8, 0.5);
        let offs: Vec<DVec3> = (0..40)
            .map(|k| {
                let a = k as f64 * 2.399_963;
                let r = ((k as f64 + 0.5) / 40.0).sqrt();
                DVec3::new(r * a.cos(), r * a.sin(), 0.3 * (k as f64 / 40.0 - 0.5))
            })
            .collect();
        let fine = test_surface(false, 200, 100, 0.0);
        let decided = check_tile_cones(body, key, 0.3, &offs, &fine, 1.0).expect("verdicts hold");
        assert!(decided[0] > 0 && decided[1] > 0, "{decided:?}");
        // Tiles half a metre across.
        let coarse = test_surface(false, 48, 24, 0.0);
        assert!(check_tile_cones(body, key, 0.3, &offs, &coarse, 1.0).is_ok());
        let wrong = check_tile_cones(body, key, 0.3, &offs, &coarse, 0.0);
        assert!(wrong.is_err(), "{wrong:?}");
    }

    #[test]
    fn grid_points_are_the_pixel_centres_bit_for_bit() {
        let surface = Surface {
            label: "s".into(),
            centre_m: DVec3::new(0.1, 1.5, 5.0),
            normal: DVec3::new(0.3, 0.1, -1.0).normalize(),
            u: DVec3::X,
            v: DVec3::Y,
            width_m: 6.3,
            height_m: 2.9,
            nx: 37,
            ny: 23,
            reflectance: 1.0,
        };
        let grid = Grid::new(&surface);
        for r in 0..surface.ny {
            for c in 0..surface.nx {
                let (a, b) = (grid.point(r, c), surface.pixel_centre(r, c));
                assert_eq!(
                    a.to_array().map(f64::to_bits),
                    b.to_array().map(f64::to_bits)
                );
            }
        }
    }
}
