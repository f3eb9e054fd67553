//! The Lab's "Experiment" panel: a sweep of one field of the page's scene,
//! with the library's own sweep, measures and predictions
//! ([`scaena::experiment`], as `scaena sweep` runs them).
//!
//! The page asks for the runs a few at a time ([`runs`] with `runs =
//! [from, to)`, on both workers), so it can draw each point as it comes,
//! then for the files of the whole sweep ([`files`]: the CSV, the SVG plot
//! and the findings, the same text as `scaena sweep` writes) from the runs
//! it collected — nothing is rendered twice.

use crate::{Failure, checked_scene};
use scaena::experiment::measure::{Cell, Reading};
use scaena::experiment::sweep::{self, RunResult, SweepResult, law_name};
use scaena::experiment::{FieldPath, Measure, SweepSpec, Vary};
use scaena::scene::{NoFiles, SceneFile};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The field varied: `path` from `start` to `end` in `steps` values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VaryIn {
    pub path: String,
    pub start: f64,
    pub end: f64,
    pub steps: usize,
}

/// A sweep request of the page.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunsReq {
    pub scene: Value,
    pub vary: VaryIn,
    /// One or more measures, as `--measure` takes them.
    pub measure: String,
    /// The runs to do, `[from, to)`; all without it.
    #[serde(default)]
    pub runs: Option<[usize; 2]>,
}

/// What a measure is, for the page's plot.
#[derive(Debug, Clone, Serialize)]
pub struct MeasureOut {
    pub text: String,
    pub unit: String,
    pub has_prediction: bool,
    /// The law of the prediction, in words.
    pub law: &'static str,
}

/// One run on the wire: values, readings (`value`, `predicted` when the
/// measure has a prediction: a number, a text or null), distances.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunOut {
    pub values: Vec<f64>,
    pub readings: Vec<serde_json::Map<String, Value>>,
    pub distance_m: Vec<Option<f64>>,
}

/// The answer of [`runs`].
#[derive(Debug, Clone, Serialize)]
pub struct RunsOut {
    pub scene: String,
    pub path: String,
    /// How many runs the whole sweep has.
    pub total: usize,
    pub from: usize,
    pub measures: Vec<MeasureOut>,
    pub runs: Vec<RunOut>,
}

/// A request of [`files`]: the sweep, and the runs the page collected.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilesReq {
    pub scene: Value,
    pub vary: VaryIn,
    pub measure: String,
    pub runs: Vec<RunOut>,
}

/// The sweep's files, as `scaena sweep` writes them.
#[derive(Debug, Clone, Serialize)]
pub struct FilesOut {
    pub csv: String,
    pub svg: String,
    pub md: String,
}

fn cell_out(c: &Cell) -> Value {
    match c {
        Cell::Number(x) if x.is_finite() => Value::from(*x),
        Cell::Number(_) | Cell::Empty => Value::Null,
        Cell::Text(t) => Value::from(t.clone()),
    }
}

fn cell_in(v: &Value) -> Cell {
    match v {
        Value::Number(n) => n.as_f64().map_or(Cell::Empty, Cell::Number),
        Value::String(t) => Cell::Text(t.clone()),
        _ => Cell::Empty,
    }
}

fn run_out(r: &RunResult) -> RunOut {
    RunOut {
        values: r.values.clone(),
        readings: r
            .readings
            .iter()
            .map(|rd| {
                let mut m = serde_json::Map::new();
                m.insert("value".into(), cell_out(&rd.value));
                if let Some(p) = &rd.predicted {
                    m.insert("predicted".into(), cell_out(p));
                }
                m
            })
            .collect(),
        distance_m: r.distance_m.clone(),
    }
}

fn run_in(r: &RunOut, measures: usize) -> Result<RunResult, Failure> {
    if r.readings.len() != measures || r.distance_m.len() != measures || r.values.len() != 1 {
        return Err(Failure::bad(format!(
            "a run has {} readings for {measures} measure(s)",
            r.readings.len()
        )));
    }
    Ok(RunResult {
        values: r.values.clone(),
        readings: r
            .readings
            .iter()
            .map(|m| Reading {
                value: m.get("value").map_or(Cell::Empty, cell_in),
                predicted: m.get("predicted").map(cell_in),
            })
            .collect(),
        distance_m: r.distance_m.clone(),
    })
}

/// The checked scene file and sweep of a request.
fn spec_of(scene: Value, vary: &VaryIn, measure: &str) -> Result<(SceneFile, SweepSpec), Failure> {
    // The scene as the page renders it: the same validation and limits.
    let checked = checked_scene(scene.clone())?;
    let file: SceneFile =
        serde_json::from_value(scene).map_err(|e| Failure::bad(format!("the scene: {e}")))?;
    let path = FieldPath::parse(&vary.path).map_err(|e| Failure::bad(e.0))?;
    let v = Vary::new(path, vary.start, vary.end, vary.steps).map_err(|e| Failure::bad(e.0))?;
    let measures = Measure::parse_list(measure).map_err(|e| Failure::bad(e.0))?;
    for m in &measures {
        m.check(&checked).map_err(|e| Failure::bad(e.0))?;
    }
    let spec = SweepSpec::new(
        format!("{} against {}", measure, vary.path),
        String::new(),
        vec![v],
        false,
        measures,
    )
    .map_err(|e| Failure::bad(e.0))?;
    Ok((file, spec))
}

/// Render, analyse and measure runs `[from, to)` of the sweep.
///
/// # Errors
/// A bad path, range or measure (the messages of `scaena sweep`), a value
/// the scene's validation refuses, a scene over the Lab's limits.
pub fn runs(req: RunsReq) -> Result<RunsOut, Failure> {
    let (file, spec) = spec_of(req.scene, &req.vary, &req.measure)?;
    let mut planned = sweep::plan(&file, &NoFiles, &spec).map_err(|e| Failure::bad(e.0))?;
    for p in &planned {
        crate::check_limits(&p.scene)?;
    }
    let total = planned.len();
    let [from, to] = req.runs.unwrap_or([0, total]);
    if from > to || to > total {
        return Err(Failure::bad(format!(
            "runs [{from}, {to}): the sweep has runs 0 to {total}"
        )));
    }
    let scene_name = planned
        .first()
        .map_or_else(String::new, |p| p.scene.name.clone());
    let measures = planned.first().map_or_else(Vec::new, |p| {
        spec.measures
            .iter()
            .map(|m| MeasureOut {
                text: m.text.clone(),
                unit: m.unit(&p.scene).to_string(),
                has_prediction: m.has_prediction(),
                law: law_name(m),
            })
            .collect()
    });
    let part: Vec<_> = planned.drain(from..to).collect();
    let r = sweep::run(&file, part, &spec, &|| {}).map_err(|e| Failure::bad(e.0))?;
    Ok(RunsOut {
        scene: scene_name,
        path: req.vary.path.clone(),
        total,
        from,
        measures,
        runs: r.runs.iter().map(run_out).collect(),
    })
}

/// The CSV, the SVG plot and the Markdown of a whole sweep, from its runs.
///
/// # Errors
/// As [`runs`], and runs that do not fit the sweep.
pub fn files(req: FilesReq) -> Result<FilesOut, Failure> {
    let (file, spec) = spec_of(req.scene, &req.vary, &req.measure)?;
    let planned = sweep::plan(&file, &NoFiles, &spec).map_err(|e| Failure::bad(e.0))?;
    if planned.len() != req.runs.len() {
        return Err(Failure::bad(format!(
            "{} runs given for a sweep of {}",
            req.runs.len(),
            planned.len()
        )));
    }
    let first = &planned[0].scene;
    let units = spec
        .measures
        .iter()
        .map(|m| m.unit(first).to_string())
        .collect();
    let runs = req
        .runs
        .iter()
        .map(|r| run_in(r, spec.measures.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let result = SweepResult {
        spec,
        scene_name: first.name.clone(),
        units,
        runs,
    };
    Ok(FilesOut {
        csv: result.csv(),
        svg: scaena::experiment::plot::svg(&result),
        md: result.markdown(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn note_a() -> Value {
        let p = scaena::presets::find("note-a").expect("note-a");
        let mut f = scaena::scene::parse_toml(p.toml).expect("preset");
        for s in &mut f.surfaces {
            s.resolution = [60, 30];
        }
        serde_json::to_value(&f).expect("json")
    }

    fn req(runs: Option<[usize; 2]>) -> RunsReq {
        RunsReq {
            scene: note_a(),
            vary: VaryIn {
                path: "source[0].position_m.z".into(),
                start: 1.0,
                end: 3.0,
                steps: 3,
            },
            measure: "E:wall:0,1.5".into(),
            runs,
        }
    }

    #[test]
    fn runs_in_parts_are_the_runs_of_the_whole_sweep() {
        let whole = runs(req(None)).expect("sweep");
        assert_eq!(whole.total, 3);
        assert_eq!(whole.runs.len(), 3);
        let a = runs(req(Some([0, 2]))).expect("part");
        let b = runs(req(Some([2, 3]))).expect("part");
        let joined: Vec<_> = a
            .runs
            .iter()
            .chain(&b.runs)
            .map(|r| serde_json::to_value(r).ok())
            .collect();
        let all: Vec<_> = whole
            .runs
            .iter()
            .map(|r| serde_json::to_value(r).ok())
            .collect();
        assert_eq!(joined, all);
        assert!(whole.measures[0].has_prediction);
        // E rises as the lamp comes towards the wall (z 1 → 3, r 4.7 → 3.2 m); the prediction is there.
        let e: Vec<f64> = whole
            .runs
            .iter()
            .filter_map(|r| r.readings[0]["value"].as_f64())
            .collect();
        assert!(e.len() == 3 && e[0] < e[1] && e[1] < e[2], "{e:?}");
        assert!(whole.runs[0].readings[0]["predicted"].is_number());
    }

    #[test]
    fn the_files_are_those_of_scaena_sweep() {
        let whole = runs(req(None)).expect("sweep");
        let f = files(FilesReq {
            scene: note_a(),
            vary: req(None).vary,
            measure: "E:wall:0,1.5".into(),
            runs: whole.runs,
        })
        .expect("files");
        assert!(
            f.csv.starts_with("source[0].position_m.z,E:wall:0,1.5")
                || f.csv.starts_with("source[0].position_m.z,\"E:wall:0,1.5"),
            "{}",
            f.csv
        );
        assert_eq!(f.csv.lines().count(), 4);
        assert!(f.svg.contains("<svg"));
        assert!(!f.md.is_empty());
    }

    #[test]
    fn bad_paths_ranges_and_measures_are_refused_with_what_is_allowed() {
        let mut r = req(None);
        r.vary.path = "source.nobody.position_m.z".into();
        assert!(runs(r).is_err());
        let mut r = req(None);
        r.vary.steps = 0;
        assert!(runs(r).expect_err("refused").error.contains("steps"));
        let mut r = req(None);
        r.measure = "brightness".into();
        assert!(
            runs(r)
                .expect_err("refused")
                .error
                .contains("the measures are")
        );
        assert!(runs(req(Some([2, 5]))).is_err());
    }
}
