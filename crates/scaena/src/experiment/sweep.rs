//! Sweeps: vary one or more fields of a scene, render and analyse each
//! run, read measures off it, and compare them with the law.
//!
//! The data flow: a [`SweepSpec`] (fields to vary, measures) and a scene
//! file → [`plan`] (the list of runs, each a full scene file checked by the
//! resolver before anything is rendered) → [`run`] (each run rendered and
//! analysed exactly as `scaena render` does, in parallel; results in run
//! order, so they do not depend on the thread count) → a [`SweepResult`],
//! written as CSV ([`SweepResult::csv`]), Markdown with fits
//! ([`SweepResult::markdown`]) and a plot ([`super::plot::svg`]).
//!
//! Tests: `tests/suite/experiments.rs` (the inverse-square exponent is −2 within
//! 1e-3; penumbra widths against similar triangles; CSV columns; bad
//! paths and ranges refused).

use super::measure::{Cell, Kind, Measure, MeasureError, Reading};
use super::num;
use super::path::{FieldPath, PathError};
use crate::analysis::analyse;
use crate::illuminance::{Method, render};
use crate::scene::{FileLoader, Scene, SceneFile, resolve_scene};
use rayon::prelude::*;
use serde::Deserialize;
use std::fmt;

/// At most this many runs in one sweep.
pub const MAX_RUNS: usize = 10_000;
/// At most this many steps along one field.
pub const MAX_STEPS: usize = 1000;
/// At most this many fields varied at once.
pub const MAX_VARIES: usize = 4;
/// At most this many measures.
pub const MAX_MEASURES: usize = 32;

/// Everything that can be wrong with a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepError(pub String);

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SweepError {}

impl From<PathError> for SweepError {
    fn from(e: PathError) -> Self {
        SweepError(e.0)
    }
}

impl From<MeasureError> for SweepError {
    fn from(e: MeasureError) -> Self {
        SweepError(e.0)
    }
}

/// One field varied from `start` to `end` in `steps` equal steps (both ends
/// included; one step is `start` alone).
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    pub path: FieldPath,
    pub start: f64,
    pub end: f64,
    pub steps: usize,
}

impl Vary {
    /// Parse `PATH=START:END:STEPS`.
    ///
    /// # Errors
    /// What the form is, and what is wrong.
    pub fn parse(text: &str) -> Result<Vary, SweepError> {
        let form = "write --vary PATH=START:END:STEPS, e.g. source.key.diameter_m=0:0.6:7";
        let Some((path, range)) = text.split_once('=') else {
            return Err(SweepError(format!("`{text}`: {form}")));
        };
        let parts: Vec<&str> = range.split(':').collect();
        if parts.len() != 3 {
            return Err(SweepError(format!("`{text}`: {form}")));
        }
        let number = |s: &str, what: &str| -> Result<f64, SweepError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| SweepError(format!("`{text}`: {what} `{s}` is not a number")))
        };
        let start = number(parts[0], "START")?;
        let end = number(parts[1], "END")?;
        let steps: usize = parts[2].trim().parse().map_err(|_| {
            SweepError(format!(
                "`{text}`: STEPS `{}` must be a whole number between 1 and {MAX_STEPS}",
                parts[2]
            ))
        })?;
        Vary::new(FieldPath::parse(path)?, start, end, steps)
    }

    /// A checked range.
    ///
    /// # Errors
    /// Steps outside 1..=MAX_STEPS, non-finite ends.
    pub fn new(path: FieldPath, start: f64, end: f64, steps: usize) -> Result<Vary, SweepError> {
        if !(1..=MAX_STEPS).contains(&steps) {
            return Err(SweepError(format!(
                "{}: steps must be between 1 and {MAX_STEPS}, got {steps}",
                path.text
            )));
        }
        if !(start.is_finite() && end.is_finite()) {
            return Err(SweepError(format!(
                "{}: start and end must be numbers",
                path.text
            )));
        }
        Ok(Vary {
            path,
            start,
            end,
            steps,
        })
    }

    /// The values, in order.
    #[must_use]
    pub fn values(&self) -> Vec<f64> {
        if self.steps == 1 {
            return vec![self.start];
        }
        let n = (self.steps - 1) as f64;
        (0..self.steps)
            .map(|i| {
                if i + 1 == self.steps {
                    self.end
                } else {
                    self.start + (self.end - self.start) * i as f64 / n
                }
            })
            .collect()
    }
}

/// A sweep: what to vary, what to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    pub title: String,
    /// What to expect (for a lesson), shown in `sweep.md`.
    pub description: String,
    pub varies: Vec<Vary>,
    /// Vary the fields together (all the same number of steps) instead of
    /// over their grid.
    pub zip: bool,
    pub measures: Vec<Measure>,
}

/// A sweep file (TOML), for lessons: `scaena sweep experiments/NAME.toml`.
///
/// ```toml
/// title = "Inverse square"
/// description = "Move the lamp away from the wall ..."
/// scene = "note-a"          # a preset, or a scene file beside this one
/// measure = ["E:wall:0,1.5"]
/// size = [100, 50]          # optional, as `render --size`
/// [[vary]]
/// path = "source.lamp.position_m.z"
/// start = 1.0
/// end = 4.0
/// steps = 7
/// ```
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    #[serde(default)]
    pub title: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    pub scene: String,
    pub measure: Vec<String>,
    #[serde(default)]
    pub zip: bool,
    #[serde(default)]
    pub size: Option<[u64; 2]>,
    #[serde(default)]
    pub subsources: Option<u64>,
    /// Fields set before the sweep, as PATH = value (for example
    /// `"occluder.person.position_m.z" = 4.0`).
    #[serde(default)]
    pub set: std::collections::BTreeMap<String, f64>,
    pub vary: Vec<VaryFile>,
}

/// `[[vary]]` of a sweep file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VaryFile {
    pub path: String,
    pub start: f64,
    pub end: f64,
    pub steps: usize,
}

impl SweepFile {
    /// Whether a TOML text is a sweep file (it has `[[vary]]`) rather than a
    /// scene file.
    #[must_use]
    pub fn looks_like(text: &str) -> bool {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        text.parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("vary"))
    }

    /// Parse a sweep file.
    ///
    /// # Errors
    /// TOML errors with their line and column; bad paths, ranges, measures.
    pub fn parse(text: &str) -> Result<SweepFile, SweepError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| {
                    let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                    let col = text[..s.start.min(text.len())]
                        .rsplit('\n')
                        .next()
                        .map_or(0, |l| l.chars().count())
                        + 1;
                    format!("{line}:{col}: ")
                })
                .unwrap_or_default();
            SweepError(format!("{at}{}", e.message()))
        })
    }

    /// `file` with the sweep file's `[set]` fields applied.
    ///
    /// # Errors
    /// A path that does not exist.
    pub fn apply_set(&self, file: &SceneFile) -> Result<SceneFile, SweepError> {
        let mut f = file.clone();
        for (path, value) in &self.set {
            f = FieldPath::parse(path)?.set(&f, *value)?;
        }
        Ok(f)
    }

    /// The spec it describes.
    ///
    /// # Errors
    /// Bad paths, ranges, measures.
    pub fn spec(&self) -> Result<SweepSpec, SweepError> {
        let varies = self
            .vary
            .iter()
            .map(|v| Vary::new(FieldPath::parse(&v.path)?, v.start, v.end, v.steps))
            .collect::<Result<Vec<_>, SweepError>>()?;
        let measures = self
            .measure
            .iter()
            .map(|m| Measure::parse(m))
            .collect::<Result<Vec<_>, _>>()?;
        SweepSpec::new(
            self.title.clone().unwrap_or_else(|| "sweep".into()),
            self.description.clone().unwrap_or_default(),
            varies,
            self.zip,
            measures,
        )
    }
}

impl SweepSpec {
    /// A checked spec.
    ///
    /// # Errors
    /// No field or measure, too many, zipped fields of different lengths,
    /// too many runs.
    pub fn new(
        title: String,
        description: String,
        varies: Vec<Vary>,
        zip: bool,
        measures: Vec<Measure>,
    ) -> Result<SweepSpec, SweepError> {
        if varies.is_empty() {
            return Err(SweepError(
                "nothing to vary: give --vary PATH=START:END:STEPS (or [[vary]] in a sweep file)"
                    .into(),
            ));
        }
        if varies.len() > MAX_VARIES {
            return Err(SweepError(format!(
                "at most {MAX_VARIES} fields can be varied at once, got {}",
                varies.len()
            )));
        }
        if measures.is_empty() || measures.len() > MAX_MEASURES {
            return Err(SweepError(format!(
                "give between 1 and {MAX_MEASURES} measures, got {}; the measures are {}",
                measures.len(),
                super::measure::KNOWN
            )));
        }
        if zip && varies.iter().any(|v| v.steps != varies[0].steps) {
            return Err(SweepError(
                "--zip varies the fields together: give them all the same number of steps".into(),
            ));
        }
        let runs = if zip {
            varies[0].steps
        } else {
            varies.iter().map(|v| v.steps).product()
        };
        if runs > MAX_RUNS {
            return Err(SweepError(format!(
                "{runs} runs: a sweep may have between 1 and {MAX_RUNS} runs"
            )));
        }
        Ok(SweepSpec {
            title,
            description,
            varies,
            zip,
            measures,
        })
    }

    /// The varied values of every run (grid: the last field fastest).
    #[must_use]
    pub fn points(&self) -> Vec<Vec<f64>> {
        let values: Vec<Vec<f64>> = self.varies.iter().map(Vary::values).collect();
        if self.zip {
            return (0..values[0].len())
                .map(|i| values.iter().map(|v| v[i]).collect())
                .collect();
        }
        let mut out: Vec<Vec<f64>> = vec![Vec::new()];
        for v in &values {
            out = out
                .into_iter()
                .flat_map(|prefix| {
                    v.iter().map(move |x| {
                        let mut p = prefix.clone();
                        p.push(*x);
                        p
                    })
                })
                .collect();
        }
        out
    }
}

/// One planned run: its values and its resolved scene.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    pub values: Vec<f64>,
    pub scene: Scene,
}

/// Every run of a sweep, resolved (nothing rendered yet).
///
/// # Errors
/// A path that does not exist, a value the resolver refuses (with the
/// run's values), a measure naming a missing item.
pub fn plan(
    file: &SceneFile,
    loader: &dyn FileLoader,
    spec: &SweepSpec,
) -> Result<Vec<PlannedRun>, SweepError> {
    // Check every path once on the scene as given, for a clear message.
    for v in &spec.varies {
        v.path.set(file, v.start)?;
    }
    spec.points()
        .into_iter()
        .map(|values| {
            let mut f = file.clone();
            for (v, x) in spec.varies.iter().zip(&values) {
                f = v.path.set(&f, *x)?;
            }
            let scene = resolve_scene(&f, loader).map_err(|e| {
                let at: Vec<String> = spec
                    .varies
                    .iter()
                    .zip(&values)
                    .map(|(v, x)| format!("{} = {}", v.path.text, num(*x)))
                    .collect();
                SweepError(format!("at {}: {e}", at.join(", ")))
            })?;
            for m in &spec.measures {
                m.check(&scene)?;
            }
            Ok(PlannedRun { values, scene })
        })
        .collect()
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    pub values: Vec<f64>,
    pub readings: Vec<Reading>,
    /// Per measure: the distance from the varied source to the measured
    /// point, m (E and ratio measures when a source's position is varied).
    pub distance_m: Vec<Option<f64>>,
}

/// A finished sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    pub spec: SweepSpec,
    pub scene_name: String,
    /// The unit of each measure.
    pub units: Vec<String>,
    pub runs: Vec<RunResult>,
}

/// Render, analyse and measure every run (in parallel; the results are in
/// run order). `progress` is called once per finished run.
///
/// # Errors
/// A measure that cannot be read.
pub fn run(
    file: &SceneFile,
    planned: Vec<PlannedRun>,
    spec: &SweepSpec,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepResult, SweepError> {
    let varied_source = spec
        .varies
        .first()
        .and_then(|v| v.path.source_position(file));
    let scene_name = planned
        .first()
        .map_or_else(|| "scene".to_string(), |r| r.scene.name.clone());
    let units = planned.first().map_or_else(Vec::new, |r| {
        spec.measures
            .iter()
            .map(|m| m.unit(&r.scene).to_string())
            .collect()
    });
    let runs = planned
        .into_par_iter()
        .map(|p| -> Result<RunResult, SweepError> {
            let r = render(&p.scene, Method::Fast, &|_| {});
            let a = analyse(&p.scene, &r);
            let readings = spec
                .measures
                .iter()
                .map(|m| m.read(&p.scene, &r, &a))
                .collect::<Result<Vec<_>, _>>()?;
            let distance_m = spec
                .measures
                .iter()
                .map(|m| distance(&p.scene, m, varied_source))
                .collect();
            progress();
            Ok(RunResult {
                values: p.values,
                readings,
                distance_m,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SweepResult {
        spec: spec.clone(),
        scene_name,
        units,
        runs,
    })
}

fn distance(scene: &Scene, m: &Measure, source: Option<usize>) -> Option<f64> {
    let k = source?;
    let (surface, a, b) = match &m.kind {
        Kind::PointE { surface, a, b, .. } | Kind::Ratio { surface, a, b, .. } => (surface, *a, *b),
        _ => return None,
    };
    let si = match surface {
        super::measure::Target::Index(i) => *i,
        super::measure::Target::Label(l) => scene.surfaces.iter().position(|s| &s.label == l)?,
    };
    let p = super::measure::point_on(scene.surfaces.get(si)?, a, b);
    Some((scene.sources.get(k)?.position_m - p).length())
}

/// A least-squares straight line y = a + b x with the standard error of b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    pub intercept: f64,
    pub slope: f64,
    pub slope_stderr: f64,
    pub points: usize,
}

/// Fit a straight line to (x, y). None with fewer than 2 distinct x.
#[must_use]
pub fn fit_line(pts: &[(f64, f64)]) -> Option<LineFit> {
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 || !sxx.is_finite() {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let slope_stderr = if n > 2 {
        (rss / (nf - 2.0) / sxx).sqrt()
    } else {
        0.0
    };
    Some(LineFit {
        intercept,
        slope,
        slope_stderr,
        points: n,
    })
}

/// A power law y ∝ x^k fitted on logarithms (positive points only).
#[must_use]
pub fn fit_power(pts: &[(f64, f64)]) -> Option<LineFit> {
    let logs: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    if logs.len() < pts.len() {
        return None;
    }
    fit_line(&logs)
}

impl SweepResult {
    /// The column headers: varied fields, then each measure (with its unit)
    /// and its prediction.
    #[must_use]
    pub fn headers(&self) -> Vec<String> {
        let mut h: Vec<String> = self
            .spec
            .varies
            .iter()
            .map(|v| v.path.text.clone())
            .collect();
        for (i, (m, u)) in self.spec.measures.iter().zip(&self.units).enumerate() {
            let unit = if u.is_empty() {
                String::new()
            } else {
                format!(" [{u}]")
            };
            h.push(format!("{}{unit}", m.text));
            if m.has_prediction() {
                h.push(format!("{} predicted{unit}", m.text));
            }
            if self.has_distance(i) {
                h.push(format!("{} distance [m]", m.text));
            }
        }
        h
    }

    /// Whether measure i has a distance column.
    #[must_use]
    pub fn has_distance(&self, i: usize) -> bool {
        self.runs
            .iter()
            .any(|r| r.distance_m.get(i).is_some_and(Option::is_some))
    }

    /// The table as CSV: one row per run, the varied values then the
    /// measures, header first. Fields with commas are quoted.
    #[must_use]
    pub fn csv(&self) -> String {
        let quote = |s: &str| {
            if s.contains(',') || s.contains('"') {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = self
            .headers()
            .iter()
            .map(|h| quote(h))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        let has_distance: Vec<bool> = (0..self.spec.measures.len())
            .map(|i| self.has_distance(i))
            .collect();
        for r in &self.runs {
            let mut cells: Vec<String> = r.values.iter().map(|x| num(*x)).collect();
            for (i, (m, rd)) in self.spec.measures.iter().zip(&r.readings).enumerate() {
                cells.push(quote(&rd.value.to_string()));
                if m.has_prediction() {
                    cells.push(
                        rd.predicted
                            .as_ref()
                            .map_or(String::new(), ToString::to_string),
                    );
                }
                if has_distance[i] {
                    cells.push(r.distance_m[i].map_or(String::new(), num));
                }
            }
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// (varied value of the first field, measured, predicted) for measure i.
    #[must_use]
    pub fn series(&self, i: usize) -> Vec<(f64, Option<f64>, Option<f64>)> {
        self.runs
            .iter()
            .map(|r| {
                let rd = &r.readings[i];
                (
                    r.values[0],
                    number_of(&rd.value),
                    rd.predicted.as_ref().and_then(Cell::number),
                )
            })
            .collect()
    }

    /// What the fits and comparisons say, per measure, in sentences.
    #[must_use]
    pub fn findings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, m) in self.spec.measures.iter().enumerate() {
            let s = self.series(i);
            // Against the distance from the varied source: the inverse-square exponent.
            let by_r: Vec<(f64, f64)> = self
                .runs
                .iter()
                .filter_map(|r| Some((r.distance_m[i]?, number_of(&r.readings[i].value)?)))
                .collect();
            if matches!(m.kind, Kind::PointE { .. }) && by_r.len() >= 3 {
                if let Some(f) = fit_power(&by_r).filter(|f| f.slope_stderr > 0.05) {
                    out.push(format!(
                        "`{}` does not follow one power of the distance r here (log-log slope {} ± {}): \
                         the angle of incidence changes as the source moves, and the cosine law with it.",
                        m.text,
                        fmt_sig(f.slope, 3),
                        fmt_sig(f.slope_stderr, 2)
                    ));
                } else if let Some(f) = fit_power(&by_r) {
                    out.push(format!(
                        "`{}` against the distance r from the moved source: E ∝ r^k with \
                         k = {} ± {} (log-log fit over {} runs; the inverse-square law says −2 \
                         where the light arrives along the normal, ε is negligible and nothing \
                         is in the way).",
                        m.text,
                        fmt_sig(f.slope, 5),
                        fmt_sig(f.slope_stderr, 2),
                        f.points
                    ));
                } else {
                    out.push(format!(
                        "`{}`: no power-law fit against the distance (some runs measured no light).",
                        m.text
                    ));
                }
            }
            let both: Vec<(f64, f64, f64)> = s
                .iter()
                .filter_map(|(x, a, p)| Some((*x, (*a)?, (*p)?)))
                .collect();
            if !both.is_empty() {
                let rel = |a: f64, p: f64| {
                    if p.abs() > 0.0 {
                        (a - p).abs() / p.abs()
                    } else if a == 0.0 {
                        0.0
                    } else {
                        f64::INFINITY
                    }
                };
                let worst = both.iter().map(|(x, a, p)| (*x, rel(*a, *p))).fold(
                    (both[0].0, -1.0),
                    |acc, v| if v.1 > acc.1 { v } else { acc },
                );
                let parted: Vec<String> = both
                    .iter()
                    .filter(|(_, a, p)| rel(*a, *p) > 0.05)
                    .map(|(x, _, _)| fmt_sig(*x, 4))
                    .collect();
                let law = law_name(m);
                if parted.is_empty() {
                    out.push(format!(
                        "`{}` follows {law} within 5 % in every run (largest difference {} at {} = {}).",
                        m.text,
                        percent(worst.1),
                        self.spec.varies[0].path.text,
                        fmt_sig(worst.0, 4)
                    ));
                } else {
                    out.push(format!(
                        "`{}` parts from {law} by more than 5 % at {} = {} (largest difference {} at {}).",
                        m.text,
                        self.spec.varies[0].path.text,
                        parted.join(", "),
                        percent(worst.1),
                        fmt_sig(worst.0, 4)
                    ));
                }
            }
            let pts: Vec<(f64, f64)> = s.iter().filter_map(|(x, a, _)| Some((*x, (*a)?))).collect();
            if pts.len() >= 3
                && matches!(m.kind, Kind::PenumbraWidth(_) | Kind::ShadowWidth(..))
                && let Some(f) = fit_line(&pts)
            {
                out.push(format!(
                    "`{}` against {}: a straight line of slope {} ± {} (intercept {}).",
                    m.text,
                    self.spec.varies[0].path.text,
                    fmt_sig(f.slope, 4),
                    fmt_sig(f.slope_stderr, 2),
                    fmt_sig(f.intercept, 4)
                ));
            }
        }
        out
    }

    /// `sweep.md`: what was varied, the table, the fits, where measurement
    /// and prediction part.
    #[must_use]
    pub fn markdown(&self) -> String {
        let mut md = format!("# {}\n\n", self.spec.title);
        if !self.spec.description.trim().is_empty() {
            md.push_str(self.spec.description.trim());
            md.push_str("\n\n");
        }
        md.push_str(&format!("Scene: `{}`. ", self.scene_name));
        let varied: Vec<String> = self
            .spec
            .varies
            .iter()
            .map(|v| {
                format!(
                    "`{}` from {} to {} in {} steps",
                    v.path.text,
                    num(v.start),
                    num(v.end),
                    v.steps
                )
            })
            .collect();
        md.push_str(&format!(
            "Varied {}{}; {} runs.\n\n",
            varied.join(" and "),
            if self.spec.varies.len() > 1 {
                if self.spec.zip {
                    " (together)"
                } else {
                    " (every combination)"
                }
            } else {
                ""
            },
            self.runs.len()
        ));
        md.push_str("## What the measures show\n\n");
        for f in self.findings() {
            md.push_str(&format!("- {f}\n"));
        }
        md.push_str("\n## The predictions\n\n");
        for m in &self.spec.measures {
            if m.has_prediction() {
                md.push_str(&format!("- `{}`: {}.\n", m.text, law_name(m)));
            }
        }
        md.push_str("\n## Every run\n\n");
        let h = self.headers();
        md.push_str(&format!("| {} |\n", h.join(" | ")));
        md.push_str(&format!("|{}\n", "---|".repeat(h.len())));
        for line in self.csv().lines().skip(1) {
            md.push_str(&format!("| {} |\n", split_csv(line).join(" | ")));
        }
        md.push_str("\nThe same table is in `sweep.csv`; the plot in `sweep.svg`.\n");
        md
    }
}

fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

fn number_of(c: &Cell) -> Option<f64> {
    match c {
        Cell::Number(x) => Some(*x),
        Cell::Text(t) => match t.as_str() {
            "refuted" => Some(1.0),
            "supported" => Some(0.0),
            _ => None,
        },
        Cell::Empty => None,
    }
}

/// The law a measure's prediction comes from, in words.
#[must_use]
pub fn law_name(m: &Measure) -> &'static str {
    match m.kind {
        Kind::PointE { .. } => "the inverse-square and cosine law (I cos θ / r², no occluder)",
        Kind::Ratio { .. } => "the ratio of the two sources' I cos θ / r²",
        Kind::ShadowArea(_) => {
            "the projected silhouette (an extended source: the shadow of an ideal point source at its \
             centre; a point source before spheres: the ellipses of their tangent cones)"
        }
        Kind::PenumbraWidth(_) => {
            "similar triangles (the band of the penumbra w = s (d_surface − d_occluder) / d_occluder, \
             across the ray; an oblique surface stretches it by up to 1 / cos θ)"
        }
        Kind::ShadowWidth(..) => {
            "similar triangles for a vertical cylinder (w = 2 r D / √(d² − r²) on a surface facing \
             the source)"
        }
        _ => "the law",
    }
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{} %", fmt_sig(100.0 * x, 3))
    } else {
        "unbounded".into()
    }
}

/// `x` with `sig` significant digits, compactly.
#[must_use]
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return num(x);
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.starts_with("-0") && s.trim_start_matches(['-', '0', '.']).is_empty() {
        s[1..].to_string()
    } else {
        s
    }
}
