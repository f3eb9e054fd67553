//! Measures: what a sweep reads off each run, and the law it is compared
//! with.
//!
//! | measure | what | prediction |
//! |---|---|---|
//! | `E:SURFACE:A,B` | illuminance at a point of a surface (its units) | inverse square and cosine law, I cos θ / r², no occluder |
//! | `E:SURFACE:A,B:SOURCE` | the same, from one source | the same, that source |
//! | `ratio:SURFACE:A,B:KEY/FILL` | lighting ratio (E_key + E_fill) / E_fill at the point | from the law |
//! | `shadow_area:SOURCE` | area where the source is in shadow (v < 0.5), m² | an extended source: the projected silhouette from its centre; a point source before spheres: the tangent cones' ellipses |
//! | `umbra_area:SOURCE`, `penumbra_area:SOURCE` | umbra and penumbra areas, m² | — |
//! | `penumbra_width:SOURCE` | measured penumbra band, m | similar triangles |
//! | `shadow_width:SOURCE:B` | the shadow's width along the row at height B, m | similar triangles for a vertical cylinder: 2 r D / √(d² − r²) |
//! | `Emin`, `Eavg`, `Emax`, `U0` (`:SURFACE`) | statistics of the surface | — |
//! | `contrast:NAME` (`:SURFACE`) | a named contrast ratio | — |
//! | `shadows` (`:SURFACE`), `note_shadows` | number of shadow regions (physical; the note's rule) | — |
//! | `verdict`, `note_verdict` | M1 under `physical`, under `note-v0.1` | — |
//!
//! SURFACE and SOURCE are labels or indices (`[0]`); without SURFACE a
//! measure reads the first surface. A, B are the two world coordinates the
//! surface spans (x, y on the note's wall; x, z on a floor), as in the CSV
//! output; on a surface whose axes run along no world axis they are the
//! in-plane offsets from its centre along u and v.
//!
//! The invariant: a measure is read from the same render and analysis the
//! command line writes; a point's illuminance is the renderer's own value
//! at that point (a one-pixel surface centred on it), not an interpolation.
//! Tested against closed forms in `tests/suite/experiments.rs`.

use super::num;
use crate::analysis::{Analysis, SurfaceAnalysis};
use crate::illuminance::{Method, Render, luma, point_illuminance, render};
use crate::scene::{Emitter, Scene, Surface, world_axis};
use glam::DVec3;
use std::fmt;

/// What is wrong with a measure, naming what is allowed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeasureError(pub String);

impl fmt::Display for MeasureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for MeasureError {}

/// The measures a sweep knows, for messages.
pub const KNOWN: &str = "E:SURFACE:A,B[:SOURCE], ratio:SURFACE:A,B:KEY/FILL, \
     shadow_area:SOURCE, umbra_area:SOURCE, penumbra_area:SOURCE, penumbra_width:SOURCE, \
     shadow_width:SOURCE:HEIGHT, \
     Emin, Eavg, Emax, U0, contrast:NAME, shadows, note_shadows, verdict, note_verdict \
     (add :SURFACE to the statistics, contrasts and counts)";

/// The contrast ratios by name.
pub const CONTRASTS: &[&str] = &[
    "max_over_min",
    "tonemapped_max_over_min",
    "lit_over_shadow",
    "lit_max_over_min",
    "uniformity_u0",
    "michelson_tonemapped",
];

/// An item named by label or index.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    Label(String),
    Index(usize),
}

impl Target {
    fn parse(s: &str) -> Target {
        let t = s.trim();
        if let Some(i) = t
            .strip_prefix('[')
            .and_then(|r| r.strip_suffix(']'))
            .and_then(|r| r.parse().ok())
        {
            Target::Index(i)
        } else {
            Target::Label(t.to_string())
        }
    }

    fn find<'a>(
        &self,
        labels: impl Iterator<Item = &'a str>,
        what: &str,
    ) -> Result<usize, MeasureError> {
        let labels: Vec<&str> = labels.collect();
        let found = match self {
            Target::Index(i) => (*i < labels.len()).then_some(*i),
            Target::Label(l) => labels.iter().position(|x| x == l),
        };
        found.ok_or_else(|| {
            let named = match self {
                Target::Index(i) => format!("[{i}]"),
                Target::Label(l) => format!("'{l}'"),
            };
            let list: Vec<String> = labels
                .iter()
                .enumerate()
                .map(|(i, l)| format!("{l} ([{i}])"))
                .collect();
            MeasureError(format!(
                "no {what} {named}; the {what}s are {}",
                if list.is_empty() {
                    "none".into()
                } else {
                    list.join(", ")
                }
            ))
        })
    }
}

/// Surface statistics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stat {
    Min,
    Avg,
    Max,
    U0,
}

/// What a measure reads.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    PointE {
        surface: Target,
        a: f64,
        b: f64,
        source: Option<Target>,
    },
    Ratio {
        surface: Target,
        a: f64,
        b: f64,
        key: Target,
        fill: Target,
    },
    ShadowArea(Target),
    UmbraArea(Target),
    PenumbraArea(Target),
    PenumbraWidth(Target),
    /// The width of a source's shadow along the row at height B of the
    /// first surface.
    ShadowWidth(Target, f64),
    Stat(Stat, Option<Target>),
    Contrast(String, Option<Target>),
    Shadows(Option<Target>),
    NoteShadows(Option<Target>),
    Verdict,
    NoteVerdict,
}

/// A parsed measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    /// As written.
    pub text: String,
    pub kind: Kind,
}

/// One cell of a sweep's table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Number(f64),
    Text(String),
    /// Nothing to measure here (no shadow edge, no light).
    Empty,
}

impl Cell {
    /// The number, if any.
    #[must_use]
    pub fn number(&self) -> Option<f64> {
        match self {
            Cell::Number(x) => Some(*x),
            _ => None,
        }
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cell::Number(x) => f.write_str(&num(*x)),
            Cell::Text(t) => f.write_str(t),
            Cell::Empty => Ok(()),
        }
    }
}

/// What one measure read in one run: the value, and the law's prediction
/// where one exists.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    pub value: Cell,
    pub predicted: Option<Cell>,
}

fn point_of(s: &str, whole: &str) -> Result<(f64, f64), MeasureError> {
    let parts: Vec<&str> = s.split(',').collect();
    let bad = || {
        MeasureError(format!(
            "`{whole}`: the point is two numbers A,B (the surface's two world coordinates, \
             e.g. E:wall:0,1.5), got `{s}`"
        ))
    };
    if parts.len() != 2 {
        return Err(bad());
    }
    let a: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let b: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite()) {
        return Err(bad());
    }
    Ok((a, b))
}

impl Measure {
    /// Parse one measure.
    ///
    /// # Errors
    /// A message listing the measures that exist.
    pub fn parse(text: &str) -> Result<Measure, MeasureError> {
        let t = text.trim();
        let unknown = || MeasureError(format!("unknown measure `{t}`; the measures are {KNOWN}"));
        let parts: Vec<&str> = t.split(':').collect();
        let opt = |i: usize| parts.get(i).map(|s| Target::parse(s));
        let need = |i: usize, what: &str| -> Result<Target, MeasureError> {
            parts
                .get(i)
                .filter(|s| !s.trim().is_empty())
                .map(|s| Target::parse(s))
                .ok_or_else(|| {
                    MeasureError(format!("`{t}`: name the {what}, e.g. {}:key", parts[0]))
                })
        };
        let max_parts = |n: usize| -> Result<(), MeasureError> {
            if parts.len() > n {
                Err(MeasureError(format!("`{t}`: too many `:` parts")))
            } else {
                Ok(())
            }
        };
        let kind = match parts[0] {
            "E" => {
                max_parts(4)?;
                if parts.len() < 3 {
                    return Err(MeasureError(format!(
                        "`{t}`: E takes a surface and a point, e.g. E:wall:0,1.5"
                    )));
                }
                let (a, b) = point_of(parts[2], t)?;
                Kind::PointE {
                    surface: Target::parse(parts[1]),
                    a,
                    b,
                    source: opt(3),
                }
            }
            "ratio" => {
                max_parts(4)?;
                let (Some(s), Some(p), Some(kf)) = (parts.get(1), parts.get(2), parts.get(3))
                else {
                    return Err(MeasureError(format!(
                        "`{t}`: ratio takes a surface, a point and two sources, \
                         e.g. ratio:wall:0,1.5:key/fill"
                    )));
                };
                let (a, b) = point_of(p, t)?;
                let Some((k, f)) = kf.split_once('/') else {
                    return Err(MeasureError(format!(
                        "`{t}`: write the two sources as KEY/FILL"
                    )));
                };
                Kind::Ratio {
                    surface: Target::parse(s),
                    a,
                    b,
                    key: Target::parse(k),
                    fill: Target::parse(f),
                }
            }
            "shadow_area" => {
                max_parts(2)?;
                Kind::ShadowArea(need(1, "source")?)
            }
            "umbra_area" => {
                max_parts(2)?;
                Kind::UmbraArea(need(1, "source")?)
            }
            "penumbra_area" => {
                max_parts(2)?;
                Kind::PenumbraArea(need(1, "source")?)
            }
            "penumbra_width" => {
                max_parts(2)?;
                Kind::PenumbraWidth(need(1, "source")?)
            }
            "shadow_width" => {
                max_parts(3)?;
                let src = need(1, "source")?;
                let b: f64 = parts
                    .get(2)
                    .and_then(|s| s.trim().parse().ok())
                    .filter(|x: &f64| x.is_finite())
                    .ok_or_else(|| {
                        MeasureError(format!(
                            "`{t}`: shadow_width takes a source and the height of the row, e.g. shadow_width:lamp:1.0"
                        ))
                    })?;
                Kind::ShadowWidth(src, b)
            }
            "Emin" | "Eavg" | "Emax" | "U0" => {
                max_parts(2)?;
                let s = match parts[0] {
                    "Emin" => Stat::Min,
                    "Eavg" => Stat::Avg,
                    "Emax" => Stat::Max,
                    _ => Stat::U0,
                };
                Kind::Stat(s, opt(1))
            }
            "contrast" => {
                max_parts(3)?;
                let name = parts.get(1).map(|s| s.trim()).unwrap_or("");
                if !CONTRASTS.contains(&name) {
                    return Err(MeasureError(format!(
                        "`{t}`: the contrast ratios are {}",
                        CONTRASTS.join(", ")
                    )));
                }
                Kind::Contrast(name.to_string(), opt(2))
            }
            "shadows" => {
                max_parts(2)?;
                Kind::Shadows(opt(1))
            }
            "note_shadows" => {
                max_parts(2)?;
                Kind::NoteShadows(opt(1))
            }
            "verdict" => {
                max_parts(1)?;
                Kind::Verdict
            }
            "note_verdict" => {
                max_parts(1)?;
                Kind::NoteVerdict
            }
            _ => return Err(unknown()),
        };
        Ok(Measure {
            text: t.to_string(),
            kind,
        })
    }

    /// Parse a comma-free list: measures are separated by `,` except inside
    /// a point (`E:wall:0,1.5` keeps its comma).
    ///
    /// # Errors
    /// The first bad measure.
    pub fn parse_list(text: &str) -> Result<Vec<Measure>, MeasureError> {
        let mut out: Vec<String> = Vec::new();
        for piece in text.split(',') {
            // A piece that is only a number continues the point before it.
            let is_coord = piece
                .split(':')
                .next()
                .is_some_and(|s| s.trim().parse::<f64>().is_ok());
            match out.last_mut() {
                Some(last) if is_coord && last.split(':').count() >= 3 && !last.contains(',') => {
                    last.push(',');
                    last.push_str(piece);
                }
                _ => out.push(piece.to_string()),
            }
        }
        let v: Vec<Measure> = out
            .iter()
            .filter(|s| !s.trim().is_empty())
            .map(|s| Measure::parse(s))
            .collect::<Result<_, _>>()?;
        if v.is_empty() {
            return Err(MeasureError(format!(
                "no measure given; the measures are {KNOWN}"
            )));
        }
        Ok(v)
    }

    /// The unit of the value, given the scene.
    #[must_use]
    pub fn unit(&self, scene: &Scene) -> &'static str {
        let e = scene.settings.units.illuminance_label();
        match &self.kind {
            Kind::PointE { .. } | Kind::Stat(Stat::Min | Stat::Avg | Stat::Max, _) => e,
            Kind::ShadowArea(_) | Kind::UmbraArea(_) | Kind::PenumbraArea(_) => "m²",
            Kind::PenumbraWidth(_) | Kind::ShadowWidth(..) => "m",
            _ => "",
        }
    }

    /// Whether the law gives a prediction for this measure.
    #[must_use]
    pub fn has_prediction(&self) -> bool {
        matches!(
            self.kind,
            Kind::PointE { .. }
                | Kind::Ratio { .. }
                | Kind::ShadowArea(_)
                | Kind::PenumbraWidth(_)
                | Kind::ShadowWidth(..)
        )
    }

    /// Check that the items the measure names exist in `scene`.
    ///
    /// # Errors
    /// Which item is missing, and which exist.
    pub fn check(&self, scene: &Scene) -> Result<(), MeasureError> {
        let surfaces = || scene.surfaces.iter().map(|s| s.label.as_str());
        let sources = || scene.sources.iter().map(|s| s.label.as_str());
        let with = |e: MeasureError| MeasureError(format!("`{}`: {}", self.text, e.0));
        match &self.kind {
            Kind::PointE {
                surface, source, ..
            } => {
                surface.find(surfaces(), "surface").map_err(with)?;
                if let Some(s) = source {
                    s.find(sources(), "source").map_err(with)?;
                }
            }
            Kind::Ratio {
                surface, key, fill, ..
            } => {
                surface.find(surfaces(), "surface").map_err(with)?;
                key.find(sources(), "source").map_err(with)?;
                fill.find(sources(), "source").map_err(with)?;
            }
            Kind::ShadowArea(s)
            | Kind::UmbraArea(s)
            | Kind::PenumbraArea(s)
            | Kind::PenumbraWidth(s)
            | Kind::ShadowWidth(s, _) => {
                s.find(sources(), "source").map_err(with)?;
            }
            Kind::Stat(_, s) | Kind::Contrast(_, s) | Kind::Shadows(s) | Kind::NoteShadows(s) => {
                if let Some(s) = s {
                    s.find(surfaces(), "surface").map_err(with)?;
                }
            }
            Kind::Verdict | Kind::NoteVerdict => {}
        }
        Ok(())
    }

    /// Read this measure off one run.
    ///
    /// # Errors
    /// An item the measure names is not in the scene.
    pub fn read(
        &self,
        scene: &Scene,
        render: &Render,
        analysis: &Analysis,
    ) -> Result<Reading, MeasureError> {
        self.check(scene)?;
        let surfaces = || scene.surfaces.iter().map(|s| s.label.as_str());
        let sources = || scene.sources.iter().map(|s| s.label.as_str());
        let surface_of = |t: &Option<Target>| -> Result<usize, MeasureError> {
            match t {
                Some(t) => t.find(surfaces(), "surface"),
                None => Ok(0),
            }
        };
        let sa = |i: usize| -> Option<&SurfaceAnalysis> { analysis.surfaces.get(i) };
        let source_shadows = |t: &Target| -> Result<
            Option<&crate::analysis::shadows::SourceShadows>,
            MeasureError,
        > {
            let k = t.find(sources(), "source")?;
            Ok(sa(0).and_then(|s| s.sources.iter().find(|x| x.source_index == k)))
        };
        let plain = |value: Cell| Reading {
            value,
            predicted: None,
        };
        let reading = match &self.kind {
            Kind::PointE {
                surface,
                a,
                b,
                source,
            } => {
                let si = surface.find(surfaces(), "surface")?;
                let only = match source {
                    Some(t) => Some(t.find(sources(), "source")?),
                    None => None,
                };
                let p = point_on(&scene.surfaces[si], *a, *b);
                let (e, law) = illuminance_at(scene, si, p, only);
                Reading {
                    value: Cell::Number(e),
                    predicted: Some(Cell::Number(law)),
                }
            }
            Kind::Ratio {
                surface,
                a,
                b,
                key,
                fill,
            } => {
                let si = surface.find(surfaces(), "surface")?;
                let k = key.find(sources(), "source")?;
                let f = fill.find(sources(), "source")?;
                let p = point_on(&scene.surfaces[si], *a, *b);
                let (ek, lk) = illuminance_at(scene, si, p, Some(k));
                let (ef, lf) = illuminance_at(scene, si, p, Some(f));
                let r = |x: f64, y: f64| {
                    if y > 0.0 {
                        Cell::Number((x + y) / y)
                    } else {
                        Cell::Empty
                    }
                };
                Reading {
                    value: r(ek, ef),
                    predicted: Some(r(lk, lf)),
                }
            }
            Kind::ShadowArea(t) => {
                let area =
                    source_shadows(t)?.map_or(Cell::Empty, |s| Cell::Number(s.shadow_area_m2));
                let k = t.find(sources(), "source")?;
                Reading {
                    value: area,
                    predicted: shadow_area_law(scene, k),
                }
            }
            Kind::ShadowWidth(t, b) => {
                let k = t.find(sources(), "source")?;
                let (value, predicted) = shadow_width(scene, render, k, *b);
                Reading {
                    value,
                    predicted: Some(predicted),
                }
            }
            Kind::UmbraArea(t) => {
                plain(source_shadows(t)?.map_or(Cell::Empty, |s| Cell::Number(s.umbra_area_m2)))
            }
            Kind::PenumbraArea(t) => {
                plain(source_shadows(t)?.map_or(Cell::Empty, |s| Cell::Number(s.penumbra_area_m2)))
            }
            Kind::PenumbraWidth(t) => {
                let w = source_shadows(t)?.and_then(|s| s.penumbra_width.as_ref());
                Reading {
                    value: w.map_or(Cell::Empty, |w| Cell::Number(w.measured_mean_m)),
                    // The band the measure sees, across the ray (the
                    // surface's obliquity widens it up to predicted_band_m[1]).
                    predicted: Some(w.map_or(Cell::Empty, |w| Cell::Number(w.predicted_band_m[0]))),
                }
            }
            Kind::Stat(stat, s) => {
                let i = surface_of(s)?;
                let v = sa(i).map_or(Cell::Empty, |a| {
                    let st = &a.illuminance;
                    match stat {
                        Stat::Min => Cell::Number(st.min),
                        Stat::Avg => Cell::Number(st.avg),
                        Stat::Max => Cell::Number(st.max),
                        Stat::U0 => st.uniformity_u0.map_or(Cell::Empty, Cell::Number),
                    }
                });
                plain(v)
            }
            Kind::Contrast(name, s) => {
                let i = surface_of(s)?;
                let v = sa(i).and_then(|a| {
                    let c = &a.contrast;
                    match name.as_str() {
                        "max_over_min" => c.max_over_min,
                        "tonemapped_max_over_min" => c.tonemapped_max_over_min,
                        "lit_over_shadow" => c.lit_over_shadow,
                        "lit_max_over_min" => c.lit_max_over_min,
                        "uniformity_u0" => c.uniformity_u0,
                        _ => c.michelson_tonemapped,
                    }
                });
                plain(v.map_or(Cell::Empty, Cell::Number))
            }
            Kind::Shadows(s) => {
                let i = surface_of(s)?;
                plain(sa(i).map_or(Cell::Empty, |a| Cell::Number(a.shadows.shadow_count as f64)))
            }
            Kind::NoteShadows(s) => {
                let i = surface_of(s)?;
                plain(sa(i).map_or(Cell::Empty, |a| {
                    Cell::Number(a.criteria.note_v0_1.shadow_count as f64)
                }))
            }
            Kind::Verdict => plain(Cell::Text(analysis.verdict.physical.m1.clone())),
            Kind::NoteVerdict => plain(Cell::Text(analysis.verdict.note_v0_1.m1.clone())),
        };
        Ok(reading)
    }
}

/// The point of `surface` at the two coordinates a measure names (see the
/// module docs).
#[must_use]
pub fn point_on(surface: &Surface, a: f64, b: f64) -> DVec3 {
    match (world_axis(surface.u), world_axis(surface.v)) {
        (Some((iu, _)), Some((iv, _))) => {
            let mut p = surface.centre_m;
            p[iu] = a;
            p[iv] = b;
            p
        }
        _ => surface.from_uv(a, b),
    }
}

/// The renderer's illuminance Y at `p` on surface `si` (a one-pixel
/// surface centred on `p`, every occluder in place), and the law's
/// prediction I f cos θ / r² × luma(colour) without occluders or ε, summed
/// over the enabled sources (or the one given).
#[must_use]
pub fn illuminance_at(scene: &Scene, si: usize, p: DVec3, only: Option<usize>) -> (f64, f64) {
    let base = &scene.surfaces[si];
    let probe = Surface {
        label: "probe".into(),
        centre_m: p,
        width_m: 1e-6,
        height_m: 1e-6,
        nx: 1,
        ny: 1,
        ..base.clone()
    };
    let mut s = scene.clone();
    s.surfaces = vec![probe];
    if let Some(k) = only {
        for (i, src) in s.sources.iter_mut().enumerate() {
            src.enabled = src.enabled && i == k;
        }
    }
    let r = render(&s, Method::Fast, &|_| {});
    let e = r
        .surfaces
        .first()
        .map_or(0.0, |sr| f64::from(luma(&sr.rgb[0..3])));
    let mut law = 0.0;
    let mut point_scene = s.clone();
    point_scene.settings.epsilon_m2 = 0.0;
    for (_, src) in s.enabled_sources() {
        let mut point = src.clone();
        if matches!(point.emitter, Emitter::SoftDisc { .. }) {
            point.emitter = Emitter::Point;
        }
        law += point_illuminance(&point_scene, &point, p, base.normal)
            * crate::colour::luminance(src.colour);
    }
    (e, law)
}

/// The law for a source's shadow area: for an extended source, the
/// shadow of an ideal point source at its centre (the projected
/// silhouette; M1's prediction); for a point source in front of spheres,
/// the exact conic sections of their tangent cones (similar triangles). A
/// point source's shadow is its projected silhouette by definition, so
/// other point-source scenes get no separate prediction.
fn shadow_area_law(scene: &Scene, k: usize) -> Option<Cell> {
    let src = scene.sources.get(k)?;
    if !matches!(src.emitter, Emitter::Point) {
        return Some(silhouette_area(scene, k));
    }
    let surface = scene.surfaces.first()?;
    let mut total = 0.0;
    for o in &scene.occluders {
        for shape in &o.shapes {
            match shape {
                crate::scene::Shape::Sphere { centre_m, radius_m } => {
                    total += sphere_shadow_area(src.position_m, *centre_m, *radius_m, surface)?;
                }
                _ => return None,
            }
        }
    }
    Some(Cell::Number(total))
}

/// The area of the shadow of a sphere (centre c, radius r) cast by a point
/// source at s on the plane of `surface`: the tangent cone (apex s,
/// half-angle α = asin(r/|c − s|)) cut by the plane at distance h from s,
/// with angle β between the cone's axis and the plane's normal, is an
/// ellipse of area π h² sin²α cos α / (cos²β − sin²α)^{3/2}. None when the
/// cut is not an ellipse or the source is inside the sphere.
#[must_use]
pub fn sphere_shadow_area(s: DVec3, c: DVec3, r: f64, surface: &Surface) -> Option<f64> {
    let axis = c - s;
    let d = axis.length();
    if d <= r {
        return None;
    }
    let h = surface.signed_distance_m(s);
    if h <= 0.0 {
        return None;
    }
    let sin_a = r / d;
    let cos_a = (1.0 - sin_a * sin_a).sqrt();
    let cos_b = -axis.dot(surface.normal) / d;
    let k = cos_b * cos_b - sin_a * sin_a;
    if cos_b <= 0.0 || k <= 0.0 {
        return None;
    }
    Some(std::f64::consts::PI * h * h * sin_a * sin_a * cos_a / k.powf(1.5))
}

/// The measured width of source `k`'s shadow along the row of the first
/// surface nearest to height `b` (pixels in shadow × pitch), and the law:
/// for a vertical cylinder before a vertical surface, the two tangent
/// lines from the source to the cylinder (seen from above) meet the
/// surface a distance w apart — similar triangles, w = 2 r D / √(d² − r²)
/// when the surface faces the source squarely, D and d the horizontal
/// distances from the source to the surface and to the axis. Exact where
/// the row's line of sight passes the cylinder's side (not its caps).
fn shadow_width(scene: &Scene, r: &Render, k: usize, b: f64) -> (Cell, Cell) {
    let Some(surface) = scene.surfaces.first() else {
        return (Cell::Empty, Cell::Empty);
    };
    let Some(sr) = r.surfaces.first() else {
        return (Cell::Empty, Cell::Empty);
    };
    let Some(li) = scene.enabled_sources().position(|(i, _)| i == k) else {
        return (Cell::Empty, Cell::Empty);
    };
    let layer = &sr.layers[li];
    let c = &scene.criteria;
    let t = layer.lit_threshold(c.lit_fraction);
    // The row whose centre is nearest to height b.
    let p0 = point_on(surface, 0.0, b);
    let (_, vb) = surface.to_uv(p0);
    let row = ((surface.height_m / 2.0 - vb) / surface.pitch_m().1 - 0.5).round();
    if !(0.0..sr.ny as f64).contains(&row) {
        return (Cell::Empty, Cell::Empty);
    }
    let row = row as usize;
    let n = (0..sr.nx)
        .filter(|&col| layer.shadows(row * sr.nx + col, t, c.shadow_visibility))
        .count();
    let measured = Cell::Number(n as f64 * surface.pitch_m().0);
    let y_row = surface.pixel_centre(row, 0);
    (measured, cylinder_shadow_width(scene, k, y_row.y, surface))
}

/// Similar triangles for the width of a vertical cylinder's shadow on a
/// vertical surface at height `y` (see [`shadow_width`]).
fn cylinder_shadow_width(scene: &Scene, k: usize, y: f64, surface: &Surface) -> Cell {
    let s = scene.sources[k].position_m;
    if surface.normal.y.abs() > 1e-9 {
        return Cell::Empty;
    }
    let n = DVec3::new(surface.normal.x, 0.0, surface.normal.z).normalize();
    let hs = surface.signed_distance_m(s);
    if hs <= 0.0 {
        return Cell::Empty;
    }
    let mut width = 0.0;
    let mut found = false;
    for o in &scene.occluders {
        for shape in &o.shapes {
            let crate::scene::Shape::Cylinder {
                base_m,
                radius_m,
                height_m,
            } = shape
            else {
                continue;
            };
            // Horizontal picture: source S, axis C, both in the xz plane.
            let sh = DVec3::new(s.x, 0.0, s.z);
            let ch = DVec3::new(base_m.x, 0.0, base_m.z);
            let to_c = ch - sh;
            let d = to_c.length();
            if d <= *radius_m {
                return Cell::Empty;
            }
            // Where along the line of sight to the row the axis is passed:
            // the cylinder's side must be there at that height.
            let hc = surface.signed_distance_m(DVec3::new(base_m.x, s.y, base_m.z));
            let frac = (hs - hc) / hs; // 0 at the source, 1 at the surface
            let y_at = s.y + (y - s.y) * frac;
            if y_at <= base_m.y || y_at >= base_m.y + height_m {
                continue;
            }
            let half = (radius_m / d).asin();
            let u = to_c / d;
            let perp = DVec3::new(-u.z, 0.0, u.x);
            let hit = |dir: DVec3| -> Option<DVec3> {
                // S + t dir on the plane (horizontal normal n).
                let den = dir.dot(n);
                if den >= 0.0 {
                    return None;
                }
                let t = hs / -den;
                Some(sh + dir * t)
            };
            let (Some(a), Some(b)) = (
                hit(u * half.cos() + perp * half.sin()),
                hit(u * half.cos() - perp * half.sin()),
            ) else {
                return Cell::Empty;
            };
            // Clipped to the surface's window along u.
            let half_w = surface.width_m / 2.0;
            let ua = surface
                .to_uv(DVec3::new(a.x, y, a.z))
                .0
                .clamp(-half_w, half_w);
            let ub = surface
                .to_uv(DVec3::new(b.x, y, b.z))
                .0
                .clamp(-half_w, half_w);
            width += (ua - ub).abs();
            found = true;
        }
    }
    if found {
        Cell::Number(width)
    } else {
        Cell::Empty
    }
}

/// The area of the shadow that source `k` would cast as an ideal point
/// source at its centre (the occluders' projected silhouette on the first
/// surface, lit part only), m².
fn silhouette_area(scene: &Scene, k: usize) -> Cell {
    let mut s = scene.clone();
    s.surfaces.truncate(1);
    for (i, src) in s.sources.iter_mut().enumerate() {
        src.enabled = src.enabled && i == k;
        if i == k {
            src.emitter = Emitter::Point;
        }
    }
    if !s.sources.get(k).is_some_and(|x| x.enabled) {
        return Cell::Empty;
    }
    let r = render(&s, Method::Fast, &|_| {});
    let Some(sr) = r.surfaces.first() else {
        return Cell::Empty;
    };
    let Some(layer) = sr.layers.first() else {
        return Cell::Empty;
    };
    let c = &s.criteria;
    let t = layer.lit_threshold(c.lit_fraction);
    let n = (0..layer.visibility.len())
        .filter(|&i| layer.shadows(i, t, c.shadow_visibility))
        .count();
    Cell::Number(n as f64 * s.surfaces[0].pixel_area_m2())
}
