//! The best single point source: evidence for (or against) the M1 verdict.
//!
//! For a rendered surface, find the one isotropic point source at s with
//! intensity I (and, optionally, a colour) that explains the image best in
//! least squares, with every occluder in place, so that its shadow is part
//! of the fit:
//!
//! ```text
//! minimise  J(s, I) = Σ_p (E(p) − I g_s(p))²,   g_s(p) = v_s(p) cos θ / (r² + ε)
//! ```
//!
//! For a given s the best I is linear least squares, I = Σ g E / Σ g²
//! (per channel when the colour is fitted), so only s is searched
//! (Nelder–Mead from each source's position and from their
//! intensity-weighted centre; g_s is the renderer's own point-source
//! image, so v_s is the exact segment test). The residual E − I g_s is
//! the part of the picture no single ideal point source explains.
//!
//! The invariant: where M1 holds exactly (one point source) the fit finds
//! it again (to 1e-6, `tests/suite/experiments.rs`: `fit_recovers_a_point_source`);
//! where it cannot (note-b, note-c) the residual says by how much.

use crate::illuminance::{Method, Render, luma, render};
use crate::scene::{Distribution, Emitter, Scene};
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

/// A pixel counts as lit when its illuminance is at least this fraction of
/// the surface's maximum.
pub const LIT_FRACTION: f64 = 0.01;
/// The relative residual above which the point source "misses" a pixel.
pub const MISS_RELATIVE: f64 = 0.05;
/// Surfaces larger than this are fitted on a coarser copy (the residual
/// map is then computed at full resolution).
pub const FIT_MAX_PIXELS: usize = 20_000;
/// The search starts from at most this many points (the brightest
/// sources and their centre), so a scene of many lights stays quick.
pub const MAX_STARTS: usize = 8;
/// [`fit_scene`] fits at most this many surfaces (the first ones).
pub const MAX_FIT_SURFACES: usize = 4;

/// The best single point source for one surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointFit {
    /// The surface's label (the results give its index instead).
    #[serde(skip)]
    pub surface: String,
    /// Where the best point source stands, scene frame, m.
    #[serde(rename = "position_xyz_m")]
    pub position_m: [f64; 3],
    /// Its intensity, in the scene's intensity unit, for luminance Y.
    pub intensity: f64,
    /// Its linear-RGB colour normalised to luminance 1 (when fitted).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colour_linear_rgb: Option<[f64; 3]>,
    /// √(mean residual²) / mean E over the surface.
    pub rms_relative: f64,
    /// The largest |residual| / E over the lit pixels.
    pub worst_relative: f64,
    /// The fraction of the lit pixels where |residual| / E > 5 %.
    pub missed_fraction: f64,
    /// The fraction of the surface's pixels that are lit (E ≥ 1 % of Emax).
    pub lit_fraction: f64,
    /// Resolution the position was searched at (the residual map is at the
    /// surface's own).
    pub fit_resolution: [usize; 2],
    /// Point-source images evaluated.
    pub evaluations: usize,
    /// Residual E − Ê of luminance Y per pixel (row-major, the surface's
    /// pixel convention), in the surface's units.
    #[serde(skip)]
    pub residual: Vec<f32>,
    #[serde(skip)]
    pub nx: usize,
    #[serde(skip)]
    pub ny: usize,
}

impl PointFit {
    /// One sentence for the M1 verdict under `physical`.
    #[must_use]
    pub fn evidence(&self) -> String {
        let p = self.position_m;
        format!(
            "the best single point source (at ({}, {}, {}) m) misses by more than {} % over {} % \
             of the lit {} (RMS {} %, worst {} %)",
            super::sweep::fmt_sig(p[0], 3),
            super::sweep::fmt_sig(p[1], 3),
            super::sweep::fmt_sig(p[2], 3),
            (MISS_RELATIVE * 100.0).round(),
            super::sweep::fmt_sig(self.missed_fraction * 100.0, 3),
            self.surface,
            super::sweep::fmt_sig(self.rms_relative * 100.0, 3),
            super::sweep::fmt_sig(self.worst_relative * 100.0, 3),
        )
    }
}

/// The scene's light on surface `si` as the fit sees it: per pixel Y, or
/// R, G, B when fitting the colour.
fn target(r: &Render, si: usize, colour: bool) -> Option<Vec<f64>> {
    let sr = r.surfaces.iter().find(|s| s.surface == si)?;
    Some(if colour {
        sr.rgb.iter().map(|&x| f64::from(x)).collect()
    } else {
        sr.rgb.chunks_exact(3).map(|c| f64::from(luma(c))).collect()
    })
}

/// The scene reduced to surface `si` and one white isotropic point source
/// of intensity 1 at `s` (occluders kept).
fn probe_scene(scene: &Scene, si: usize, s: DVec3) -> Option<Scene> {
    let mut out = scene.clone();
    out.surfaces = vec![scene.surfaces.get(si)?.clone()];
    let mut src = scene.sources.first()?.clone();
    src.label = "fit".into();
    src.position_m = s;
    src.intensity = 1.0;
    src.colour = [1.0, 1.0, 1.0];
    src.emitter = Emitter::Point;
    src.distribution = Distribution::Isotropic;
    src.enabled = true;
    out.sources = vec![src];
    Some(out)
}

/// g_s per pixel (scalar): the point source's v cos θ / (r² + ε).
fn basis(scene: &Scene, si: usize, s: DVec3) -> Vec<f64> {
    let Some(ps) = probe_scene(scene, si, s) else {
        return Vec::new();
    };
    let r = render(&ps, Method::Fast, &|_| {});
    r.surfaces
        .first()
        .and_then(|sr| sr.layers.first())
        .map(|l| {
            (0..l.visibility.len())
                .map(|i| f64::from(l.arriving(i)))
                .collect()
        })
        .unwrap_or_default()
}

/// The best intensities for g (one per channel) and J.
fn solve(g: &[f64], e: &[f64], channels: usize) -> (Vec<f64>, f64) {
    if g.is_empty() {
        return (vec![0.0; channels], e.iter().map(|x| x * x).sum());
    }
    let gg: f64 = g.iter().map(|x| x * x).sum();
    let mut intensities = Vec::with_capacity(channels);
    for c in 0..channels {
        let ge: f64 = g
            .iter()
            .enumerate()
            .map(|(i, x)| x * e[i * channels + c])
            .sum();
        intensities.push(if gg > 0.0 { (ge / gg).max(0.0) } else { 0.0 });
    }
    let j = g
        .iter()
        .enumerate()
        .map(|(i, x)| {
            (0..channels)
                .map(|c| {
                    let d = e[i * channels + c] - intensities[c] * x;
                    d * d
                })
                .sum::<f64>()
        })
        .sum();
    (intensities, j)
}

/// Nelder–Mead over positions, from `start` with initial step `step` (m).
/// Returns the best position, its J and the number of evaluations.
fn nelder_mead(
    f: &dyn Fn(DVec3) -> f64,
    start: DVec3,
    step: f64,
    max_evals: usize,
) -> (DVec3, f64, usize) {
    let mut pts: Vec<(DVec3, f64)> = Vec::with_capacity(4);
    let mut evals = 0;
    let eval = |p: DVec3, evals: &mut usize| {
        *evals += 1;
        f(p)
    };
    pts.push((start, eval(start, &mut evals)));
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        let p = start + axis * step;
        pts.push((p, eval(p, &mut evals)));
    }
    while evals < max_evals {
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        let size = pts[1..]
            .iter()
            .map(|p| (p.0 - pts[0].0).length())
            .fold(0.0, f64::max);
        if size < 1e-10 {
            break;
        }
        let centroid = (pts[0].0 + pts[1].0 + pts[2].0) / 3.0;
        let worst = pts[3];
        let reflect = centroid + (centroid - worst.0);
        let fr = eval(reflect, &mut evals);
        if fr < pts[0].1 {
            let expand = centroid + 2.0 * (centroid - worst.0);
            let fe = eval(expand, &mut evals);
            pts[3] = if fe < fr { (expand, fe) } else { (reflect, fr) };
        } else if fr < pts[2].1 {
            pts[3] = (reflect, fr);
        } else {
            let contract = if fr < worst.1 {
                centroid + 0.5 * (reflect - centroid)
            } else {
                centroid + 0.5 * (worst.0 - centroid)
            };
            let fc = eval(contract, &mut evals);
            if fc < worst.1.min(fr) {
                pts[3] = (contract, fc);
            } else {
                let best = pts[0].0;
                for p in pts.iter_mut().skip(1) {
                    p.0 = best + 0.5 * (p.0 - best);
                    p.1 = eval(p.0, &mut evals);
                }
            }
        }
    }
    pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    (pts[0].0, pts[0].1, evals)
}

/// The starting points: every enabled source's position and the
/// intensity-weighted centre of them all.
fn starts(scene: &Scene) -> Vec<DVec3> {
    let mut bright: Vec<(f64, usize, DVec3)> = scene
        .enabled_sources()
        .map(|(i, s)| {
            (
                s.intensity * crate::colour::luminance(s.colour),
                i,
                s.position_m,
            )
        })
        .collect();
    bright.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    bright.truncate(MAX_STARTS - 1);
    let mut out: Vec<DVec3> = bright.into_iter().map(|b| b.2).collect();
    let w: f64 = scene.enabled_sources().map(|(_, s)| s.intensity).sum();
    if out.len() > 1 && w > 0.0 {
        let c = scene
            .enabled_sources()
            .map(|(_, s)| s.position_m * s.intensity)
            .fold(DVec3::ZERO, |a, b| a + b)
            / w;
        out.push(c);
    }
    out
}

/// A copy of `scene` whose surface `si` has at most [`FIT_MAX_PIXELS`].
fn coarse(scene: &Scene, si: usize) -> Scene {
    let mut s = scene.clone();
    let surf = &mut s.surfaces[si];
    let n = surf.nx * surf.ny;
    if n > FIT_MAX_PIXELS {
        let k = (n as f64 / FIT_MAX_PIXELS as f64).sqrt();
        surf.nx = ((surf.nx as f64 / k).floor() as usize).max(1);
        surf.ny = ((surf.ny as f64 / k).floor() as usize).max(1);
    }
    s
}

/// Fit the best single isotropic point source to surface `si` of `scene`,
/// whose render is `r` (at the scene's own resolution).
///
/// `colour`: fit an RGB intensity instead of luminance alone.
/// `from`: starting positions (None: every source and their centre).
/// Returns None when the surface receives no light or does not exist.
#[must_use]
pub fn fit_point_source_from(
    scene: &Scene,
    si: usize,
    r: &Render,
    colour: bool,
    from: Option<&[DVec3]>,
) -> Option<PointFit> {
    let surface = scene.surfaces.get(si)?;
    let full = target(r, si, colour)?;
    if !full.iter().any(|&x| x > 0.0) {
        return None;
    }
    let channels = if colour { 3 } else { 1 };
    let cs = coarse(scene, si);
    let (fit_scene, e) = if cs.surfaces[si].nx == surface.nx && cs.surfaces[si].ny == surface.ny {
        (scene.clone(), full.clone())
    } else {
        let one = {
            let mut x = cs.clone();
            x.surfaces = vec![cs.surfaces[si].clone()];
            x
        };
        let rr = render(&one, Method::Fast, &|_| {});
        (cs.clone(), target(&rr, 0, colour)?)
    };
    let objective = |s: DVec3| -> f64 {
        let g = basis(&fit_scene, si, s);
        solve(&g, &e, channels).1
    };
    let starts: Vec<DVec3> = from.map_or_else(|| starts(scene), <[DVec3]>::to_vec);
    let tries: Vec<(DVec3, f64, usize)> = starts
        .par_iter()
        .map(|&s0| {
            let (p, j, n) = nelder_mead(&objective, s0, 0.25, 600);
            // A second, finer pass from the first one's best point.
            let (p2, j2, n2) = nelder_mead(&objective, p, 0.01, 300);
            if j2 <= j {
                (p2, j2, n + n2)
            } else {
                (p, j, n + n2)
            }
        })
        .collect();
    let evaluations = tries.iter().map(|t| t.2).sum();
    let (best, _, _) = tries
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.x.total_cmp(&b.0.x)))?;
    // Residual at full resolution.
    let g = basis(scene, si, best);
    let (intensities, _) = solve(&g, &full, channels);
    let lum = |i: usize| -> f64 {
        if colour {
            0.2126 * full[3 * i] + 0.7152 * full[3 * i + 1] + 0.0722 * full[3 * i + 2]
        } else {
            full[i]
        }
    };
    let y_int = if colour {
        0.2126 * intensities[0] + 0.7152 * intensities[1] + 0.0722 * intensities[2]
    } else {
        intensities[0]
    };
    let n = surface.nx * surface.ny;
    let residual: Vec<f32> = (0..n)
        .map(|i| (lum(i) - y_int * g.get(i).copied().unwrap_or(0.0)) as f32)
        .collect();
    let emax = (0..n).map(lum).fold(0.0, f64::max);
    let mean = (0..n).map(lum).sum::<f64>() / n as f64;
    let rms = (residual.iter().map(|&d| f64::from(d).powi(2)).sum::<f64>() / n as f64).sqrt();
    let lit: Vec<usize> = (0..n)
        .filter(|&i| lum(i) >= LIT_FRACTION * emax && lum(i) > 0.0)
        .collect();
    let rel = |i: usize| (f64::from(residual[i]) / lum(i)).abs();
    let worst = lit.iter().map(|&i| rel(i)).fold(0.0, f64::max);
    let missed = lit.iter().filter(|&&i| rel(i) > MISS_RELATIVE).count();
    let colour_linear_rgb = colour.then(|| {
        if y_int > 0.0 {
            [
                intensities[0] / y_int,
                intensities[1] / y_int,
                intensities[2] / y_int,
            ]
        } else {
            [0.0; 3]
        }
    });
    let fs = &fit_scene.surfaces[si];
    Some(PointFit {
        surface: surface.label.clone(),
        position_m: best.to_array(),
        intensity: y_int,
        colour_linear_rgb,
        rms_relative: if mean > 0.0 { rms / mean } else { 0.0 },
        worst_relative: worst,
        missed_fraction: if lit.is_empty() {
            0.0
        } else {
            missed as f64 / lit.len() as f64
        },
        lit_fraction: lit.len() as f64 / n as f64,
        fit_resolution: [fs.nx, fs.ny],
        evaluations,
        residual,
        nx: surface.nx,
        ny: surface.ny,
    })
}

/// [`fit_point_source_from`] from the default starting points.
#[must_use]
pub fn fit_point_source(scene: &Scene, si: usize, r: &Render, colour: bool) -> Option<PointFit> {
    fit_point_source_from(scene, si, r, colour, None)
}

/// Whether the enabled sources differ in colour (then the fit is of an RGB
/// intensity, else of luminance alone).
#[must_use]
pub fn coloured(scene: &Scene) -> bool {
    let mut it = scene.enabled_sources().map(|(_, s)| {
        let y = crate::colour::luminance(s.colour).max(1e-12);
        s.colour.map(|c| c / y)
    });
    let Some(first) = it.next() else {
        return false;
    };
    it.any(|c| (0..3).any(|k| (c[k] - first[k]).abs() > 1e-6))
}

/// The best single point source of each of the first
/// [`MAX_FIT_SURFACES`] surfaces that receive light, by index in
/// `scene.surfaces` (an RGB fit when the sources differ in colour).
#[must_use]
pub fn fit_scene(scene: &Scene, r: &Render) -> Vec<(usize, PointFit)> {
    let colour = coloured(scene);
    (0..scene.surfaces.len().min(MAX_FIT_SURFACES))
        .filter_map(|si| fit_point_source(scene, si, r, colour).map(|f| (si, f)))
        .collect()
}

/// The residual map as an 8-bit RGB image: white where the point source
/// explains the light, red where the scene is brighter than the fit, blue
/// where it is darker, scaled to the largest |residual|.
#[must_use]
pub fn residual_rgb8(fit: &PointFit) -> Vec<u8> {
    let m = fit.residual.iter().fold(0.0f32, |a, &b| a.max(b.abs()));
    residual_rgb8_scaled(fit, m)
}

/// [`residual_rgb8`] with full colour at |residual| = `m`.
#[must_use]
pub fn residual_rgb8_scaled(fit: &PointFit, m: f32) -> Vec<u8> {
    let mut out = Vec::with_capacity(fit.residual.len() * 3);
    for &d in &fit.residual {
        let t = if m > 0.0 {
            (d / m).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let fade = |x: f32| (255.0 * (1.0 - x)).round() as u8;
        let (r, g, b) = if t >= 0.0 {
            (255, fade(t * 0.85), fade(t * 0.85))
        } else {
            (fade(-t * 0.85), fade(-t * 0.7), 255)
        };
        out.extend_from_slice(&[r, g, b]);
    }
    out
}
