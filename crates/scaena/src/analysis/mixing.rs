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
    /// Labels of the sources that bring at least the minimum share.
    pub sources: Vec<String>,
    pub area_m2: f64,
    /// Mean display colour of the zone (tonemapped, sRGB), "#rrggbb".
    pub mean_colour: String,
    /// A name for the mean hue: white, red, yellow, green, cyan, blue,
    /// magenta, or "dark".
    pub hue_name: String,
}

/// Colour mixing on a surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mixing {
    pub mixing_area_m2: f64,
    pub mixing_pixels: usize,
    pub detected: bool,
    /// Zones by the set of sources that reach them, largest first.
    pub zones: Vec<Zone>,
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
    if sr.layers.len() <= 64 {
        measure_with::<u64>(scene, surface, sr, tone)
    } else {
        measure_with::<Vec<u64>>(scene, surface, sr, tone)
    }
}

/// [`measure`] with the sets of significant layers held as `S`.
fn measure_with<S: LayerSet>(
    scene: &Scene,
    surface: &Surface,
    sr: &SurfaceRender,
    tone: &crate::tonemap::Tonemapped,
) -> Mixing {
    let c = &scene.criteria;
    let n = sr.nx * sr.ny;
    let area = surface.pixel_area_m2();
    let chroma: Vec<[f64; 2]> = sr
        .layers
        .iter()
        .map(|l| chromaticity(scene.sources[l.source].colour))
        .collect();
    let weight: Vec<f64> = sr
        .layers
        .iter()
        .map(|l| scene.sources[l.source].colour.iter().sum::<f64>())
        .collect();
    let mut mixing = 0usize;
    let nl = sr.layers.len();
    // Per layer a, the later layers b > a that differ from it in colour: a
    // pixel mixes when the union of these sets over its significant layers
    // meets its significant layers.
    let differ: Vec<S> = (0..nl)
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
    // Zones by their set of significant layers. Neighbouring pixels mostly
    // share a zone, so the pixels of a run are added up first and the run
    // then to its zone (the order of the sums is that of the pixels,
    // whatever the set's representation).
    let mut zones: std::collections::BTreeMap<S, ZoneSum> = Default::default();
    let flush = |zones: &mut std::collections::BTreeMap<S, ZoneSum>,
                 set: S,
                 count: usize,
                 sum: [f64; 3]| {
        let e = zones.entry(set).or_insert((0, [0.0; 3]));
        e.0 += count;
        for (a, b) in e.1.iter_mut().zip(sum) {
            *a += b;
        }
    };
    let mut contrib = vec![0.0f64; nl];
    let mut sig = S::empty(nl);
    // The layers that differ in colour from some significant layer.
    let mut differing = S::empty(nl);
    let mut last: Option<(S, usize, [f64; 3])> = None;
    for i in 0..n {
        let mut total = 0.0;
        for ((x, l), w) in contrib.iter_mut().zip(&sr.layers).zip(&weight) {
            *x = f64::from(l.arriving(i)) * w;
            total += *x;
        }
        if total <= 0.0 {
            continue;
        }
        let least = c.mixing_min_share * total;
        sig.reset();
        differing.reset();
        for (k, (&x, d)) in contrib.iter().zip(&differ).enumerate() {
            if x >= least {
                sig.add(k);
                differing.unite(d);
            }
        }
        if differing.meets(&sig) {
            mixing += 1;
        }
        let t = tone.at(i).map(f64::from);
        match &mut last {
            Some((set, count, sum)) if *set == sig => {
                *count += 1;
                for (a, b) in sum.iter_mut().zip(t) {
                    *a += b;
                }
            }
            _ => {
                if let Some((set, count, sum)) = last.take() {
                    flush(&mut zones, set, count, sum);
                }
                last = Some((sig.clone(), 1, t));
            }
        }
    }
    if let Some((set, count, sum)) = last.take() {
        flush(&mut zones, set, count, sum);
    }
    // In the order of their layer lists, as the zones were always listed
    // before sorting (it decides between zones of equal area and labels).
    let mut zones: Vec<(Vec<usize>, ZoneSum)> = zones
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
        zones: zl,
    }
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
