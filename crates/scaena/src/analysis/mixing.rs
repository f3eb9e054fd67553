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

/// Measure colour mixing on a surface.
#[must_use]
pub fn measure(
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
    // Which pairs of layers differ in colour, precomputed.
    let differ: Vec<Vec<bool>> = (0..nl)
        .map(|a| {
            (0..nl)
                .map(|b| {
                    let (p, q) = (chroma[a], chroma[b]);
                    (p[0] - q[0]).hypot(p[1] - q[1]) >= c.mixing_min_chroma_distance
                })
                .collect()
        })
        .collect();
    // Zones keyed by the sorted set of significant layers.
    let mut zones: std::collections::BTreeMap<Vec<usize>, (usize, [f64; 3])> = Default::default();
    let mut contrib = vec![0.0f64; nl];
    let mut sig: Vec<usize> = Vec::with_capacity(nl);
    let mut last: Option<(Vec<usize>, usize, [f64; 3])> = None;
    for i in 0..n {
        let mut total = 0.0;
        for (k, l) in sr.layers.iter().enumerate() {
            contrib[k] = f64::from(l.arriving(i)) * weight[k];
            total += contrib[k];
        }
        if total <= 0.0 {
            continue;
        }
        sig.clear();
        sig.extend((0..nl).filter(|&k| contrib[k] >= c.mixing_min_share * total));
        let mixes = sig
            .iter()
            .enumerate()
            .any(|(a, &ka)| sig[a + 1..].iter().any(|&kb| differ[ka][kb]));
        if mixes {
            mixing += 1;
        }
        // Neighbouring pixels mostly share a zone: keep a running entry.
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
                    let e = zones.entry(set).or_insert((0, [0.0; 3]));
                    e.0 += count;
                    for (a, b) in e.1.iter_mut().zip(sum) {
                        *a += b;
                    }
                }
                last = Some((sig.clone(), 1, t));
            }
        }
    }
    if let Some((set, count, sum)) = last.take() {
        let e = zones.entry(set).or_insert((0, [0.0; 3]));
        e.0 += count;
        for (a, b) in e.1.iter_mut().zip(sum) {
            *a += b;
        }
    }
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
