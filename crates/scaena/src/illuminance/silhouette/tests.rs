use super::*;
use crate::occluder::segment_hits_shape;
use crate::source::{orthonormal_basis, sunflower_disc};

/// Uniform numbers for the geometry, from the crate's test generator.
struct Rng(Box<dyn FnMut() -> u64>);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(Box::new(crate::testing::xorshift64(seed)))
    }
    fn next(&mut self) -> f64 {
        (self.0)() as f64 / u64::MAX as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The slots hold every sub-source once, and the cells of eight are
/// compact: far smaller than the disc.
#[test]
fn cells_of_eight_are_a_compact_permutation() {
    for n in [1usize, 7, 8, 9, 16, 50, 64, 100, 256] {
        let offsets = sunflower_disc(n);
        let order = cells_of_eight(&offsets);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..n).collect::<Vec<_>>(), "n = {n}");
        let pat = DiscPattern::new(&offsets);
        for (slot, &i) in order.iter().enumerate() {
            assert_eq!(pat.offset(slot), offsets[i], "n = {n}, slot {slot}");
        }
        if n >= 64 {
            // Mean squared radius of a cell about its centre: a whole
            // disc's is 1/2; a compact cell of 8 in n is about 4/n.
            let cells: Vec<f64> = order
                .chunks_exact(LANES)
                .map(|c| {
                    let m = c.iter().fold([0.0, 0.0], |m, &i| {
                        [m[0] + offsets[i][0] / 8.0, m[1] + offsets[i][1] / 8.0]
                    });
                    c.iter()
                        .map(|&i| (offsets[i][0] - m[0]).powi(2) + (offsets[i][1] - m[1]).powi(2))
                        .sum::<f64>()
                        / 8.0
                })
                .collect();
            let mean = cells.iter().sum::<f64>() / cells.len() as f64;
            assert!(mean < 8.0 / n as f64, "n = {n}: {mean}");
        }
    }
}

/// When nothing is certain, every real sub-source is to be tested but
/// those of vectors an earlier solid already hides.
#[test]
fn all_unsure_leaves_known_vectors_out() {
    let pat = DiscPattern::new(&sunflower_disc(70));
    let known = [0x0000_0000_0000_ff00u64 | 0x7f, u64::MAX];
    let (mut hidden, mut unsure) = ([1u64; 2], [0u64; 2]);
    all_unsure(&pat, &known, &mut hidden, &mut unsure);
    assert_eq!(hidden, [0, 0]);
    // Vector 1 of word 0 is wholly known; vector 0 only in part. Word 1
    // holds the 6 last sub-sources, all in a known vector.
    assert_eq!(unsure, [!0xff00u64, 0]);
}

/// A random penumbra: a point of a wall (z = 0, or a floor y = 0), a
/// disc in front of it and a sphere or a cylinder placed across the
/// lines of sight, with the context the plan would give.
fn penumbra(rng: &mut Rng, case: usize) -> (Shape, Frame, Context) {
    let floor = case % 3 == 2;
    // The receiving plane: z = 0 (a wall) or y = 0 (a floor).
    let (p, s) = if floor {
        let p = DVec3::new(rng.range(-3.0, 3.0), 0.0, rng.range(-3.0, 3.0));
        let s = DVec3::new(
            rng.range(-4.0, 4.0),
            rng.range(1.5, 6.0),
            rng.range(-4.0, 4.0),
        );
        (p, s)
    } else {
        let p = DVec3::new(rng.range(-3.0, 3.0), rng.range(0.0, 3.0), 0.0);
        let s = DVec3::new(
            rng.range(-4.0, 4.0),
            rng.range(0.0, 5.0),
            rng.range(1.5, 6.0),
        );
        (p, s)
    };
    let radius = rng.range(0.02, 0.5);
    let r = rng.range(0.05, 0.4);
    let h = rng.range(0.3, 2.0);
    // A solid near the line of sight to the centre, at 20–80 %.
    let t = rng.range(0.2, 0.8);
    let off = DVec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    let c = p + t * (s - p) + (r + radius * t) * off;
    let shape = if case.is_multiple_of(2) {
        Shape::Sphere {
            centre_m: c,
            radius_m: r,
        }
    } else {
        Shape::Cylinder {
            base_m: c - DVec3::new(0.0, rng.range(0.0, h), 0.0),
            radius_m: r,
            height_m: h,
        }
    };
    let (e1, e2) = orthonormal_basis((p - s).normalize());
    let frame = Frame {
        p,
        s,
        radius,
        e1,
        e2,
    };
    let m = 1.0e-6 * (1.0 + 10.0);
    // The t-range from heights above the plane, as the plan does.
    let normal = if floor { DVec3::Y } else { DVec3::Z };
    let (lo, hi) = match shape {
        Shape::Sphere { centre_m, radius_m } => {
            let hc = centre_m.dot(normal);
            (hc - radius_m, hc + radius_m)
        }
        Shape::Cylinder {
            base_m,
            radius_m,
            height_m,
        } => {
            if floor {
                (base_m.y, base_m.y + height_m)
            } else {
                (base_m.z - radius_m, base_m.z + radius_m)
            }
        }
        Shape::Box { .. } => unreachable!(),
    };
    let hs = s.dot(normal);
    let cc = 4.0 * m;
    let t0 = ((lo - cc) / (hs + radius)).clamp(0.0, 1.0);
    let t1 = if hs - radius > cc {
        ((hi + cc) / (hs - radius)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let ctx = Context {
        margin_m: m,
        t_range: if t0 <= t1 { [t0, t1] } else { [0.0, 1.0] },
        vertical_plane: !floor,
        reach_m: radius,
        widen_m: [0.0; 2],
    };
    (shape, frame, ctx)
}

/// Every certain verdict is the exact test's verdict, on points of a
/// wall (z = 0, or a floor y = 0), discs in front of it and spheres
/// and cylinders placed across the lines of sight, so that most cases
/// are penumbrae; and the verdicts are mostly certain.
#[test]
fn verdicts_agree_with_the_exact_test() {
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15 ^ 7);
    let (mut hidden_n, mut clear_n, mut unsure_n, mut batches) = (0u64, 0u64, 0u64, 0u64);
    let mut skipped_n = 0u64;
    for case in 0..6000 {
        let (shape, frame, ctx) = penumbra(&mut rng, case);
        let Frame {
            p,
            s,
            radius,
            e1,
            e2,
        } = frame;
        let offsets = sunflower_disc(1 + case % 150);
        let pat = DiscPattern::new(&offsets);
        let mut hidden = vec![0u64; pat.words()];
        let mut unsure = vec![0u64; pat.words()];
        // Every fourth case, some sub-sources count as hidden already:
        // a third of the vectors wholly, the others a random few.
        let known: Vec<u64> = (0..pat.words())
            .map(|_| {
                if case % 4 != 3 {
                    return 0;
                }
                (0..PER_WORD).fold(0u64, |word, j| {
                    let byte = if rng.next() < 1.0 / 3.0 {
                        VECTOR
                    } else {
                        (rng.next() * 255.0) as u64
                    };
                    word | byte << (LANES * j)
                })
            })
            .collect();
        if !classify(&shape, &frame, &ctx, &pat, &known, &mut hidden, &mut unsure) {
            continue;
        }
        batches += 1;
        for slot in 0..offsets.len() {
            let [a, b] = pat.offset(slot);
            let q = s + radius * (a * e1 + b * e2);
            let bit = |v: &[u64]| v[slot / 64] >> (slot % 64) & 1 == 1;
            if known_vector(known[slot / 64], slot % 64 / LANES) {
                assert!(
                    !bit(&hidden) && !bit(&unsure),
                    "case {case}: a known vector was classified"
                );
                skipped_n += 1;
                continue;
            }
            if bit(&unsure) {
                unsure_n += 1;
                continue;
            }
            let exact = segment_hits_shape(&shape, p, q);
            assert_eq!(
                bit(&hidden),
                exact,
                "case {case}, slot {slot}: {shape:?} p {p} q {q}"
            );
            if exact {
                hidden_n += 1;
            } else {
                clear_n += 1;
            }
        }
        for wi in 0..pat.words() {
            assert_eq!((hidden[wi] | unsure[wi]) & !pat.valid(wi), 0);
        }
    }
    // The test means something: many batches, both verdicts, few unsure.
    assert!(batches > 2000, "{batches} batches");
    assert!(
        hidden_n > 20_000 && clear_n > 20_000,
        "{hidden_n} hidden, {clear_n} clear"
    );
    assert!(unsure_n * 50 < hidden_n + clear_n, "{unsure_n} unsure");
    // ... and it passes over vectors an earlier solid hides.
    assert!(skipped_n > 10_000, "{skipped_n} known sub-sources skipped");
    eprintln!(
        "{batches} batches: {hidden_n} hidden, {clear_n} clear, {unsure_n} unsure, {skipped_n} skipped"
    );
}
/// Verdicts proved with widened margins hold for lines of sight moved
/// by up to the widening: the disc seen from pixels near the one
/// classified (its basis turned with them), every certain verdict of
/// the widened classification is the exact test's verdict there. This
/// is what lets a tile of pixels share one classification.
#[test]
fn widened_verdicts_hold_for_moved_lines_of_sight() {
    let mut rng = Rng::new(0x9e37_79b9_7f4a_7c15 ^ 11);
    let (mut certain, mut checked, mut batches) = (0u64, 0u64, 0u64);
    for case in 0..4000 {
        let (shape, centre, mut ctx) = penumbra(&mut rng, case);
        let floor = !ctx.vertical_plane;
        // Pixels up to 3 cm away in the receiving plane.
        let (u, v) = if floor {
            (DVec3::X, DVec3::Z)
        } else {
            (DVec3::X, DVec3::Y)
        };
        let moved: Vec<DVec3> = (0..6)
            .map(|_| centre.p + rng.range(-0.03, 0.03) * u + rng.range(-0.03, 0.03) * v)
            .collect();
        let offsets = sunflower_disc(8 + case % 120);
        let pat = DiscPattern::new(&offsets);
        let frames: Vec<Frame> = moved
            .iter()
            .map(|&p| {
                let (e1, e2) = orthonormal_basis((p - centre.s).normalize());
                Frame {
                    p,
                    e1,
                    e2,
                    ..centre
                }
            })
            .collect();
        // The largest move of a point of a line of sight in the t-range
        // from the centre's, horizontally and vertically (linear in t:
        // largest at an end), over every sub-source and pixel.
        let mut widen = [0.0f64; 2];
        for f in &frames {
            for &[a, b] in &offsets {
                let q0 = centre.s + centre.radius * (a * centre.e1 + b * centre.e2);
                let q1 = f.s + f.radius * (a * f.e1 + b * f.e2);
                for t in ctx.t_range {
                    let d = (1.0 - t) * (f.p - centre.p) + t * (q1 - q0);
                    let (h, vv) = ((d.x * d.x + d.z * d.z).sqrt(), d.y.abs());
                    widen = [widen[0].max(h), widen[1].max(vv)];
                }
            }
        }
        ctx.widen_m = widen.map(|w| w * (1.0 + 1.0e-9));
        let mut hidden = vec![0u64; pat.words()];
        let mut unsure = vec![0u64; pat.words()];
        let none = vec![0u64; pat.words()];
        if !classify(&shape, &centre, &ctx, &pat, &none, &mut hidden, &mut unsure) {
            continue;
        }
        batches += 1;
        for slot in 0..offsets.len() {
            let bit = |v: &[u64]| v[slot / 64] >> (slot % 64) & 1 == 1;
            if bit(&unsure) {
                continue;
            }
            certain += 1;
            let [a, b] = pat.offset(slot);
            for f in &frames {
                let q = f.s + f.radius * (a * f.e1 + b * f.e2);
                let exact = segment_hits_shape(&shape, f.p, q);
                assert_eq!(
                    bit(&hidden),
                    exact,
                    "case {case}, slot {slot}: {shape:?} p {} q {q}",
                    f.p
                );
                checked += 1;
            }
        }
    }
    assert!(batches > 1000, "{batches} batches");
    assert!(certain > 50_000, "{certain} certain verdicts");
    eprintln!("{batches} batches, {certain} certain verdicts, {checked} checked");
}
