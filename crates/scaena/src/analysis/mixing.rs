//! Additive colour mixing (physical rule).
//!
//! Additive mixing means light of different chromaticity from two or more
//! sources reaching the same point. A pixel *mixes* when at least two
//! sources each bring `mixing_min_share` of its light (R + G + B) and their
//! colours' rg chromaticities differ by at least
//! `mixing_min_chroma_distance`. Mixing is detected when those pixels cover
//! at least `min_region_area_m2`. A single warm-white source never mixes,
//! however white its light.

use crate::illuminance::SurfaceRender;
use crate::scene::{Scene, Surface};
use serde::Serialize;

/// Pixels reached (significantly) by one particular set of sources.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zone {
    /// Labels of the sources that bring at least the minimum share (the
    /// results give their indices).
    #[serde(skip)]
    pub sources: Vec<String>,
    /// Indices in the scene's sources of those that bring at least the
    /// minimum share.
    pub source_indices: Vec<usize>,
    pub area_m2: f64,
    /// Mean display colour of the zone (tonemapped, sRGB), "#rrggbb".
    pub mean_colour: String,
    /// A name for the mean hue: white, warm white, cool white, red,
    /// yellow, green, cyan, blue, magenta, or "dark".
    pub hue_name: String,
}

/// Colour mixing on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mixing {
    pub mixing_area_m2: f64,
    pub mixing_pixels: usize,
    pub detected: bool,
    /// Zones by the set of sources that reach them, largest first (the
    /// results list at most [`crate::report::results::MAX_LISTED`]).
    #[serde(serialize_with = "crate::report::results::first_listed")]
    pub zones: Vec<Zone>,
    /// How many zones there are.
    pub zone_count: usize,
}

/// rg chromaticity of a linear colour.
#[must_use]
pub fn chromaticity(c: [f64; 3]) -> [f64; 2] {
    let s = c[0] + c[1] + c[2];
    if s > 0.0 {
        [c[0] / s, c[1] / s]
    } else {
        [1.0 / 3.0, 1.0 / 3.0]
    }
}

/// A coarse hue name of a display colour (for reports).
#[must_use]
pub fn hue_name(rgb: [f64; 3]) -> &'static str {
    let mx = rgb[0].max(rgb[1]).max(rgb[2]);
    if mx < 0.05 {
        return "dark";
    }
    let n = rgb.map(|x| x / mx);
    // Near-neutral light (every encoded channel at least 55 % of the
    // largest) is a white: warm when red leads and blue trails, cool when
    // blue leads; a warm-white lamp is not "yellow".
    let e = n.map(|x| crate::colour::srgb_encode(x.clamp(0.0, 1.0)));
    let emax = e[0].max(e[1]).max(e[2]).max(1e-12);
    let e = e.map(|x| x / emax);
    if e[0].min(e[1]).min(e[2]) >= 0.55 {
        return if e[0] >= e[1] && e[1] >= e[2] && e[0] - e[2] > 0.15 {
            "warm white"
        } else if e[2] - e[0] > 0.15 {
            "cool white"
        } else {
            "white"
        };
    }
    let on = n.map(|x| x > 0.6);
    match on {
        [true, true, true] => "white",
        [true, false, false] => "red",
        [false, true, false] => "green",
        [false, false, true] => "blue",
        [true, true, false] => "yellow",
        [false, true, true] => "cyan",
        [true, false, true] => "magenta",
        [false, false, false] => "dark",
    }
}

/// A set of layers (indices into a render's layers), as the zones of
/// [`measure`] are keyed by. A scene's few sources fit one machine word,
/// which makes the per-pixel work a few bit operations; a rig of more
/// than 64 sources uses as many words as it needs.
trait LayerSet: Clone + Ord {
    /// The empty set, able to hold layers `0..nl`.
    fn empty(nl: usize) -> Self;
    /// Make the set empty.
    fn reset(&mut self);
    /// Put layer `k` in the set.
    fn add(&mut self, k: usize);
    /// Put layer `k` in the set if `yes` (without a branch where it can).
    fn add_if(&mut self, k: usize, yes: bool);
    /// Whether layer `k` is in the set.
    fn contains(&self, k: usize) -> bool;
    /// Whether the two sets share a layer.
    fn meets(&self, other: &Self) -> bool;
    /// Add the members of `other`.
    fn unite(&mut self, other: &Self);
    /// The members in increasing order.
    fn members(&self) -> Vec<usize>;
}

impl LayerSet for u64 {
    fn empty(_: usize) -> Self {
        0
    }
    fn reset(&mut self) {
        *self = 0;
    }
    fn add(&mut self, k: usize) {
        *self |= 1 << k;
    }
    fn add_if(&mut self, k: usize, yes: bool) {
        *self |= u64::from(yes) << k;
    }
    fn contains(&self, k: usize) -> bool {
        self >> k & 1 != 0
    }
    fn meets(&self, other: &Self) -> bool {
        self & other != 0
    }
    fn unite(&mut self, other: &Self) {
        *self |= other;
    }
    fn members(&self) -> Vec<usize> {
        (0..64).filter(|&k| self >> k & 1 != 0).collect()
    }
}

impl LayerSet for Vec<u64> {
    fn empty(nl: usize) -> Self {
        vec![0; nl.div_ceil(64)]
    }
    fn reset(&mut self) {
        self.fill(0);
    }
    fn add(&mut self, k: usize) {
        self[k / 64] |= 1 << (k % 64);
    }
    fn add_if(&mut self, k: usize, yes: bool) {
        self[k / 64] |= u64::from(yes) << (k % 64);
    }
    fn contains(&self, k: usize) -> bool {
        self[k / 64] >> (k % 64) & 1 != 0
    }
    fn meets(&self, other: &Self) -> bool {
        self.iter().zip(other).any(|(a, b)| a & b != 0)
    }
    fn unite(&mut self, other: &Self) {
        for (a, b) in self.iter_mut().zip(other) {
            *a |= b;
        }
    }
    fn members(&self) -> Vec<usize> {
        (0..self.len() * 64)
            .filter(|&k| self[k / 64] >> (k % 64) & 1 != 0)
            .collect()
    }
}

/// A zone's pixel count and the sum of its tonemapped colours.
type ZoneSum = (usize, [f64; 3]);

/// Measure colour mixing on a surface.
#[must_use]
pub fn measure(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    tone: &crate::tonemap::Tonemapped,
) -> Mixing {
    let mut mixer = Mixer::new(scene, sr);
    tone.for_each_block(|first, _, t| mixer.add(first, t));
    mixer.finish(scene, surface, sr)
}

/// Colour mixing measured a block of pixels at a time, in pixel order
/// (see `Tonemapped::for_each_block`).
#[derive(Debug, Clone)]
pub struct Mixer<'a>(Sets<'a>);

/// A [`Mixer`] for the number of layers: a scene's few sources fit one
/// machine word.
#[derive(Debug, Clone)]
enum Sets<'a> {
    One(MixerWith<'a, u64>),
    Many(MixerWith<'a, Vec<u64>>),
}

impl<'a> Mixer<'a> {
    /// Nothing seen yet of the surface render `sr`.
    #[must_use]
    pub fn new(scene: &Scene, sr: &'a SurfaceRender) -> Self {
        Mixer(if sr.layers.len() <= 64 {
            Sets::One(MixerWith::new(scene, sr))
        } else {
            Sets::Many(MixerWith::new(scene, sr))
        })
    }

    /// The pixels from `first` on, whose tonemapped channels are `tone`
    /// (three values a pixel); blocks must come in order, one after the
    /// other.
    pub fn add(&mut self, first: usize, tone: &[f32]) {
        match &mut self.0 {
            Sets::One(m) => m.add(first, tone),
            Sets::Many(m) => m.add(first, tone),
        }
    }

    /// The measures, once every pixel has been added.
    #[must_use]
    pub fn finish(self, scene: &Scene, surface: &Surface, sr: &SurfaceRender) -> Mixing {
        match self.0 {
            Sets::One(m) => m.finish(scene, surface, sr),
            Sets::Many(m) => m.finish(scene, surface, sr),
        }
    }
}

/// [`Mixer`] with the sets of significant layers held as `S`.
#[derive(Debug, Clone)]
struct MixerWith<'a, S> {
    layers: &'a [crate::illuminance::SourceLayer],
    min_share: f64,
    /// Per layer, the sum of its colour's channels.
    weight: Vec<f64>,
    /// Per layer a, the later layers b > a that differ from it in colour: a
    /// set of layers mixes when the union of these sets over its members
    /// meets it.
    differ: Vec<S>,
    /// Pixels that mix.
    mixing: usize,
    /// Zones by their set of significant layers.
    zones: std::collections::BTreeMap<S, ZoneSum>,
    /// The run of pixels being added up (see [`Self::add`]).
    run: Option<(S, usize, [f64; 3])>,
    /// Per layer, its contribution to each pixel of the block (layer k's
    /// at k × block length), and per pixel their total.
    contrib: Vec<f64>,
    total: Vec<f64>,
}

impl<'a, S: LayerSet> MixerWith<'a, S> {
    fn new(scene: &Scene, sr: &'a SurfaceRender) -> Self {
        let c = &scene.criteria;
        let nl = sr.layers.len();
        let chroma: Vec<[f64; 2]> = sr
            .layers
            .iter()
            .map(|l| chromaticity(scene.sources[l.source].colour))
            .collect();
        let differ = (0..nl)
            .map(|a| {
                let mut set = S::empty(nl);
                for b in a + 1..nl {
                    let (p, q) = (chroma[a], chroma[b]);
                    if (p[0] - q[0]).hypot(p[1] - q[1]) >= c.mixing_min_chroma_distance {
                        set.add(b);
                    }
                }
                set
            })
            .collect();
        MixerWith {
            layers: &sr.layers,
            min_share: c.mixing_min_share,
            weight: sr
                .layers
                .iter()
                .map(|l| scene.sources[l.source].colour.iter().sum::<f64>())
                .collect(),
            differ,
            mixing: 0,
            zones: Default::default(),
            run: None,
            contrib: Vec::new(),
            total: Vec::new(),
        }
    }

    /// Whether the set of significant layers `set` mixes.
    fn mixes(&self, set: &S) -> bool {
        let mut differing = S::empty(self.layers.len());
        for (k, d) in self.differ.iter().enumerate() {
            if set.contains(k) {
                differing.unite(d);
            }
        }
        differing.meets(set)
    }

    /// Close the current run: add it to its zone (and, if its set mixes,
    /// its pixels to the mixing ones).
    fn flush(&mut self) {
        if let Some((set, count, sum)) = self.run.take() {
            if self.mixes(&set) {
                self.mixing += count;
            }
            let e = self.zones.entry(set).or_insert((0, [0.0; 3]));
            e.0 += count;
            for (a, b) in e.1.iter_mut().zip(sum) {
                *a += b;
            }
        }
    }

    /// Pixels `first..` with tonemapped channels `tone`.
    ///
    /// A pixel takes part when some light reaches it; its significant
    /// layers bring at least `mixing_min_share` of its light. Neighbouring
    /// pixels mostly share a set of significant layers, so the pixels of a
    /// run with one set are added up first and the run then to its zone
    /// (the order of the sums is that of the pixels, whatever the set's
    /// representation); whether a set mixes is asked once per run.
    fn add(&mut self, first: usize, tone: &[f32]) {
        let m = tone.len() / 3;
        let nl = self.layers.len();
        self.contrib.resize(nl * m, 0.0);
        self.total.clear();
        self.total.resize(m, 0.0);
        // Each layer's contribution, SourceLayer::arriving × the colour's
        // weight, and the total in layer order, as pixel by pixel.
        for ((l, &w), x) in self
            .layers
            .iter()
            .zip(&self.weight)
            .zip(self.contrib.chunks_exact_mut(m.max(1)))
        {
            let (vs, us) = (
                &l.visibility[first..first + m],
                &l.unoccluded[first..first + m],
            );
            for (((x, total), &v), &u) in x.iter_mut().zip(&mut self.total).zip(vs).zip(us) {
                *x = f64::from(v * u) * w;
                *total += *x;
            }
        }
        let mut sig = S::empty(nl);
        for (p, t) in tone.chunks_exact(3).enumerate() {
            let total = self.total[p];
            if total <= 0.0 {
                continue;
            }
            let least = self.min_share * total;
            sig.reset();
            for k in 0..nl {
                sig.add_if(k, self.contrib[k * m + p] >= least);
            }
            let t = [t[0], t[1], t[2]].map(f64::from);
            match &mut self.run {
                Some((set, count, sum)) if *set == sig => {
                    *count += 1;
                    for (a, b) in sum.iter_mut().zip(t) {
                        *a += b;
                    }
                }
                _ => {
                    self.flush();
                    self.run = Some((sig.clone(), 1, t));
                }
            }
        }
    }

    fn finish(mut self, scene: &Scene, surface: &Surface, sr: &SurfaceRender) -> Mixing {
        let c = &scene.criteria;
        let area = surface.pixel_area_m2();
        self.flush();
        let mixing = self.mixing;
        // In the order of their layer lists, as the zones were always listed
        // before sorting (it decides between zones of equal area and labels).
        let mut zones: Vec<(Vec<usize>, ZoneSum)> = self
            .zones
            .into_iter()
            .map(|(set, zone)| (set.members(), zone))
            .collect();
        zones.sort_by(|a, b| a.0.cmp(&b.0));
        let mut zl: Vec<Zone> = zones
            .into_iter()
            .map(|(set, (count, sum))| {
                let mean = sum.map(|s| s / count as f64);
                let enc = mean.map(|x| (crate::colour::srgb_encode(x) * 255.0).round() as u8);
                Zone {
                    sources: set
                        .iter()
                        .map(|&k| scene.sources[sr.layers[k].source].label.clone())
                        .collect(),
                    source_indices: set.iter().map(|&k| sr.layers[k].source).collect(),
                    area_m2: count as f64 * area,
                    mean_colour: format!("#{:02x}{:02x}{:02x}", enc[0], enc[1], enc[2]),
                    hue_name: hue_name(mean).to_string(),
                }
            })
            .collect();
        zl.sort_by(|a, b| {
            b.area_m2
                .total_cmp(&a.area_m2)
                .then_with(|| a.sources.cmp(&b.sources))
        });
        let mixing_area = mixing as f64 * area;
        Mixing {
            mixing_area_m2: mixing_area,
            mixing_pixels: mixing,
            detected: mixing > 0 && mixing_area + 1e-12 >= c.min_region_area_m2,
            zone_count: zl.len(),
            zones: zl,
        }
    }
}

/// [`measure`] with the sets of significant layers held as `S`.
#[cfg(test)]
fn measure_with<S: LayerSet>(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    tone: &crate::tonemap::Tonemapped,
) -> Mixing {
    let mut mixer = MixerWith::<S>::new(scene, sr);
    tone.for_each_block(|first, _, t| mixer.add(first, t));
    mixer.finish(scene, surface, sr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_word_and_many_words_of_layers_agree() {
        // The followspot scene: sources of different colours, mixing in
        // several zones.
        let Some(preset) = crate::presets::find("followspot") else {
            panic!("followspot preset");
        };
        let scene = crate::presets::load(preset).unwrap_or_else(|e| panic!("{e}"));
        let r = crate::illuminance::render(&scene, crate::illuminance::Method::Fast, &|_| {});
        for sr in &r.surfaces {
            let surface = &scene.surfaces[sr.surface];
            let tone = crate::tonemap::Tonemapped {
                rgb: &sr.rgb,
                exposure: scene.settings.exposure,
            };
            let one = measure_with::<u64>(&scene, surface, sr, &tone);
            let many = measure_with::<Vec<u64>>(&scene, surface, sr, &tone);
            assert_eq!(one, many);
        }
        let mixes = |sr: &crate::illuminance::SurfaceRender| {
            let tone = crate::tonemap::Tonemapped {
                rgb: &sr.rgb,
                exposure: scene.settings.exposure,
            };
            measure(&scene, &scene.surfaces[sr.surface], sr, &tone)
                .zones
                .len()
        };
        assert!(r.surfaces.iter().any(|sr| mixes(sr) > 1));
    }

    #[test]
    fn layer_sets_list_their_members() {
        let mut a = <Vec<u64> as LayerSet>::empty(130);
        a.add(3);
        a.add(129);
        assert_eq!(a.members(), vec![3, 129]);
        let mut b = <u64 as LayerSet>::empty(5);
        b.add(4);
        b.add(0);
        assert_eq!(b.members(), vec![0, 4]);
        assert!(b.meets(&(1 << 4)) && !b.meets(&(1 << 2)));
    }
}
