//! Keyframes: a scene that moves over time (a walking performer, a
//! follow-spot that keeps her in its beam).
//!
//! ```toml
//! [[keyframe]]
//! time_s = 0.0
//! occluder = "singer"          # or source = "follow-spot"
//! position_m = [-2.0, 0.0, 2.2]
//!
//! [[keyframe]]
//! time_s = 4.0
//! occluder = "singer"
//! position_m = [2.0, 0.0, 2.2]
//!
//! [[follow]]                   # the spot's aim follows the singer
//! source = "follow-spot"
//! occluder = "singer"
//! height_m = 1.2               # aimed this far above her feet (default 1.2)
//! ```
//!
//! A keyframe names one source or one occluder (by its label) and sets some
//! of the fields that move: a source's `position_m`, `aim_at_m` and
//! `intensity`; an occluder's `position_m` (a person's feet, a cylinder's
//! base, a sphere's centre, a box's `min_m` corner: the box moves whole).
//!
//! **Interpolation** is field by field (a track: one item's one field),
//! between the two keyframes of the track that surround the time; before
//! a track's first keyframe the first value holds, after its last the last
//! value holds. At a keyframe's time the value is exactly the keyframe's.
//! A keyframe's `interpolation` chooses how its track runs:
//!
//! * `"linear"` (the default): straight between keys.
//! * `"smooth"`: a monotone cubic Hermite curve through the keys, each
//!   coordinate on its own (Fritsch–Carlson monotone piecewise-cubic
//!   interpolation with Fritsch–Butland tangents, as PCHIP): it passes
//!   through every key, its velocity is continuous at the keys (C1), and
//!   between two keys each coordinate stays between their values, so it
//!   never overshoots (a performer never walks past a stage edge, an
//!   intensity never goes below 0). Three keys on a line stay on the line;
//!   a coordinate that pauses (two equal keys) eases in and out of the
//!   pause with zero velocity. The tangent at a key is the weighted
//!   harmonic mean of the two neighbouring secants (0 when they differ in
//!   sign or one is 0), and the one-sided secant at the first and last key.
//!
//! A track is smooth if any of its keyframes says `"smooth"`; a track whose
//! keyframes say both `"smooth"` and `"linear"` is refused.
//! A `[[follow]]` then aims the source at the occluder's
//! interpolated position raised by `height_m` (pan and tilt are dropped).
//!
//! **Editing a moving scene** (the Lab, paused at a time t): the scene's
//! written values are those at t, and an item moved by hand moves at every
//! time: [`carry_edits`] shifts every key of a track whose written value
//! differs from the track's value at t by that difference (a dragged
//! performer walks the same path, displaced). A followed spot's aim is
//! not a track: it follows its performer whatever is written.
//!
//! `scaena render` draws the scene as written; `scaena animate` draws it at
//! each frame's time ([`Timeline::file_at`]: the file with the interpolated
//! values and no keyframes, resolved like any scene).

use crate::error::SceneError;
use crate::scene::SceneFile;
use crate::scene::file::OccluderFile;
use serde::{Deserialize, Serialize};

/// Most keyframes a scene may hold.
pub const MAX_KEYFRAMES: usize = 10_000;

/// Default height of a follow-spot's aim above the followed item's
/// position, m.
pub const DEFAULT_FOLLOW_HEIGHT_M: f64 = 1.2;

/// `[[keyframe]]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KeyframeFile {
    /// When, seconds (finite, 0 or more).
    pub time_s: f64,
    /// The label of the source it moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// The label of the occluder it moves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occluder: Option<String>,
    #[serde(
        default,
        deserialize_with = "crate::scene::file::exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub position_m: Option<[f64; 3]>,
    /// A source only.
    #[serde(
        default,
        deserialize_with = "crate::scene::file::exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    pub aim_at_m: Option<[f64; 3]>,
    /// A source only, and only one that sets `intensity` (not `flux_lm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<f64>,
    /// `"linear"` (default) or `"smooth"`: how the tracks of the fields this
    /// keyframe sets run (see the module's documentation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<String>,
}

/// How a track runs between its keys.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight between keys.
    #[default]
    Linear,
    /// Monotone cubic Hermite ([`interpolate_smooth`]).
    Smooth,
}

impl Interpolation {
    /// The name in a scene file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Smooth => "smooth",
        }
    }
}

/// `[[follow]]`: a source whose aim follows an occluder.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FollowFile {
    pub source: String,
    pub occluder: String,
    /// Height of the aim above the occluder's position, m. Default 1.2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
}

/// What a track moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    SourcePosition(usize),
    SourceAim(usize),
    SourceIntensity(usize),
    OccluderPosition(usize),
}

/// One field's keyframes, sorted by time: (time s, value).
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub field: Field,
    pub keys: Vec<(f64, [f64; 3])>,
    pub interpolation: Interpolation,
}

impl Track {
    /// The track's value at `t`, by its interpolation.
    #[must_use]
    pub fn value_at(&self, t: f64) -> [f64; 3] {
        match self.interpolation {
            Interpolation::Linear => interpolate(&self.keys, t),
            Interpolation::Smooth => interpolate_smooth(&self.keys, t),
        }
    }
}

/// A source aimed at an occluder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Follow {
    pub source: usize,
    pub occluder: usize,
    pub height_m: f64,
}

/// A scene's validated keyframes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeline {
    pub tracks: Vec<Track>,
    pub follows: Vec<Follow>,
}

/// Linear interpolation of sorted keys at `t` (held before the first and
/// after the last). Exact at a key's time.
#[must_use]
pub fn interpolate(keys: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    let Some(first) = keys.first() else {
        return [0.0; 3];
    };
    if t <= first.0 {
        return first.1;
    }
    for w in keys.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        if t == t1 {
            return b;
        }
        if t < t1 {
            let f = (t - t0) / (t1 - t0);
            return [0, 1, 2].map(|i| a[i] + f * (b[i] - a[i]));
        }
    }
    keys[keys.len() - 1].1
}

/// Secant of coordinate `i` over segment `k` of sorted keys.
fn secant(keys: &[(f64, [f64; 3])], k: usize, i: usize) -> f64 {
    (keys[k + 1].1[i] - keys[k].1[i]) / (keys[k + 1].0 - keys[k].0)
}

/// The tangent of coordinate `i` at key `k` (Fritsch–Butland: the weighted
/// harmonic mean of the neighbouring secants, 0 at a turn or a pause; the
/// one-sided secant at the ends).
fn tangent(keys: &[(f64, [f64; 3])], k: usize, i: usize) -> f64 {
    let n = keys.len();
    if n < 2 {
        return 0.0;
    }
    if k == 0 {
        return secant(keys, 0, i);
    }
    if k == n - 1 {
        return secant(keys, n - 2, i);
    }
    let (d0, d1) = (secant(keys, k - 1, i), secant(keys, k, i));
    if d0 * d1 <= 0.0 {
        return 0.0;
    }
    let h0 = keys[k].0 - keys[k - 1].0;
    let h1 = keys[k + 1].0 - keys[k].0;
    let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
    (w0 + w1) / (w0 / d0 + w1 / d1)
}

/// Monotone cubic Hermite interpolation of sorted keys at `t` (each
/// coordinate on its own; held before the first and after the last key).
/// Exact at a key's time; C1; between two keys each coordinate stays
/// between their values; keys on a line give the line.
#[must_use]
pub fn interpolate_smooth(keys: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    let Some(first) = keys.first() else {
        return [0.0; 3];
    };
    if t <= first.0 {
        return first.1;
    }
    for k in 0..keys.len().saturating_sub(1) {
        let ((t0, a), (t1, b)) = (keys[k], keys[k + 1]);
        if t == t1 {
            return b;
        }
        if t < t1 {
            let h = t1 - t0;
            let s = (t - t0) / h;
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = s3 - 2.0 * s2 + s;
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = s3 - s2;
            return [0, 1, 2].map(|i| {
                let (m0, m1) = (tangent(keys, k, i), tangent(keys, k + 1, i));
                let v = h00 * a[i] + h10 * h * m0 + h01 * b[i] + h11 * h * m1;
                // Rounding only: the curve lies between the keys.
                v.clamp(a[i].min(b[i]), a[i].max(b[i]))
            });
        }
    }
    keys[keys.len() - 1].1
}

fn list(labels: &[&str]) -> String {
    if labels.is_empty() {
        "none".into()
    } else {
        labels
            .iter()
            .map(|l| crate::scene::quoted(l))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn finite3(v: [f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// An occluder's anchor as written (what `position_m` of a keyframe moves).
fn occluder_anchor(o: &OccluderFile) -> [f64; 3] {
    match o {
        OccluderFile::Person { position_m, .. } => *position_m,
        OccluderFile::Cylinder { base_m, .. } => *base_m,
        OccluderFile::Sphere { centre_m, .. } => *centre_m,
        OccluderFile::Box { min_m, .. } => *min_m,
    }
}

fn set_occluder_anchor(o: &mut OccluderFile, p: [f64; 3]) {
    match o {
        OccluderFile::Person { position_m, .. } => *position_m = p,
        OccluderFile::Cylinder { base_m, .. } => *base_m = p,
        OccluderFile::Sphere { centre_m, .. } => *centre_m = p,
        OccluderFile::Box { min_m, max_m, .. } => {
            let d = [0, 1, 2].map(|i| p[i] - min_m[i]);
            *min_m = p;
            *max_m = [0, 1, 2].map(|i| max_m[i] + d[i]);
        }
    }
}

impl Timeline {
    /// Validate the file's keyframes and follows against the scene's
    /// labels (`sources` and `occluders`: the resolved labels, in the
    /// file's order).
    ///
    /// # Errors
    /// The first bad keyframe or follow, naming its field.
    pub fn of(
        file: &SceneFile,
        sources: &[&str],
        occluders: &[&str],
    ) -> Result<Timeline, SceneError> {
        if file.keyframes.len() > MAX_KEYFRAMES {
            return Err(SceneError::field(
                "keyframe",
                format!(
                    "at most {MAX_KEYFRAMES} keyframes, got {}",
                    file.keyframes.len()
                ),
            ));
        }
        let mut tracks: Vec<Track> = Vec::new();
        // (field, time, keyframe index) to find duplicates.
        let mut seen: Vec<(Field, f64, usize)> = Vec::new();
        // Per track: the interpolation a keyframe chose, and which one.
        let mut chosen: Vec<Option<(Interpolation, usize)>> = Vec::new();
        for (i, k) in file.keyframes.iter().enumerate() {
            let at = |f: &str| format!("keyframe[{i}].{f}");
            if !(k.time_s.is_finite() && k.time_s >= 0.0) {
                return Err(SceneError::field(
                    at("time_s"),
                    format!(
                        "must be a finite number of seconds, 0 or more, got {}",
                        k.time_s
                    ),
                ));
            }
            let interpolation = match k.interpolation.as_deref() {
                None => None,
                Some("linear") => Some(Interpolation::Linear),
                Some("smooth") => Some(Interpolation::Smooth),
                Some(other) => {
                    return Err(SceneError::field(
                        at("interpolation"),
                        format!(
                            "must be \"linear\" or \"smooth\", got {}",
                            crate::scene::quoted(other)
                        ),
                    ));
                }
            };
            let mut fields: Vec<(Field, [f64; 3], &str)> = Vec::new();
            match (&k.source, &k.occluder) {
                (Some(_), Some(_)) => {
                    return Err(SceneError::field(
                        at("occluder"),
                        "a keyframe moves one item: give source or occluder, not both",
                    ));
                }
                (None, None) => {
                    return Err(SceneError::field(
                        format!("keyframe[{i}]"),
                        "name the item it moves: source = \"label\" or occluder = \"label\"",
                    ));
                }
                (Some(s), None) => {
                    let si = sources.iter().position(|l| l == s).ok_or_else(|| {
                        SceneError::field(
                            at("source"),
                            format!(
                                "no source {}; the sources are {}",
                                crate::scene::quoted(s),
                                list(sources)
                            ),
                        )
                    })?;
                    if let Some(p) = k.position_m {
                        fields.push((Field::SourcePosition(si), p, "position_m"));
                    }
                    if let Some(p) = k.aim_at_m {
                        fields.push((Field::SourceAim(si), p, "aim_at_m"));
                    }
                    if let Some(x) = k.intensity {
                        if !(x.is_finite() && x >= 0.0) {
                            return Err(SceneError::field(
                                at("intensity"),
                                format!("must be a finite number, 0 or more, got {x}"),
                            ));
                        }
                        if file.sources.get(si).is_some_and(|f| f.flux_lm.is_some()) {
                            return Err(SceneError::field(
                                at("intensity"),
                                format!(
                                    "source {} sets its light by flux_lm; only a source given an intensity can have it keyframed",
                                    crate::scene::quoted(s)
                                ),
                            ));
                        }
                        fields.push((Field::SourceIntensity(si), [x, 0.0, 0.0], "intensity"));
                    }
                }
                (None, Some(o)) => {
                    let oi = occluders.iter().position(|l| l == o).ok_or_else(|| {
                        SceneError::field(
                            at("occluder"),
                            format!(
                                "no occluder {}; the occluders are {}",
                                crate::scene::quoted(o),
                                list(occluders)
                            ),
                        )
                    })?;
                    if k.aim_at_m.is_some() {
                        return Err(SceneError::field(
                            at("aim_at_m"),
                            "an occluder has no aim; its keyframes move position_m only",
                        ));
                    }
                    if k.intensity.is_some() {
                        return Err(SceneError::field(
                            at("intensity"),
                            "an occluder gives no light; its keyframes move position_m only",
                        ));
                    }
                    if let Some(p) = k.position_m {
                        fields.push((Field::OccluderPosition(oi), p, "position_m"));
                    }
                }
            }
            if fields.is_empty() {
                return Err(SceneError::field(
                    format!("keyframe[{i}]"),
                    if k.source.is_some() {
                        "moves nothing: give position_m, aim_at_m or intensity"
                    } else {
                        "moves nothing: give position_m"
                    },
                ));
            }
            for (field, value, name) in fields {
                if !finite3(value) {
                    return Err(SceneError::field(
                        at(name),
                        "must be finite numbers".to_string(),
                    ));
                }
                if let Some((_, _, j)) = seen.iter().find(|(f, t, _)| *f == field && *t == k.time_s)
                {
                    return Err(SceneError::field(
                        at("time_s"),
                        format!(
                            "keyframe[{j}] already sets {name} of this item at {} s; one value per field and time",
                            k.time_s
                        ),
                    ));
                }
                seen.push((field, k.time_s, i));
                let ti = match tracks.iter().position(|t| t.field == field) {
                    Some(ti) => ti,
                    None => {
                        tracks.push(Track {
                            field,
                            keys: Vec::new(),
                            interpolation: Interpolation::Linear,
                        });
                        chosen.push(None);
                        tracks.len() - 1
                    }
                };
                tracks[ti].keys.push((k.time_s, value));
                if let Some(want) = interpolation {
                    match chosen[ti] {
                        Some((had, j)) if had != want => {
                            return Err(SceneError::field(
                                at("interpolation"),
                                format!(
                                    "keyframe[{j}] makes this track of {name} {}; one interpolation per item and field",
                                    had.name()
                                ),
                            ));
                        }
                        Some(_) => {}
                        None => {
                            chosen[ti] = Some((want, i));
                            tracks[ti].interpolation = want;
                        }
                    }
                }
            }
        }
        for t in &mut tracks {
            t.keys.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let mut follows = Vec::new();
        for (i, f) in file.follows.iter().enumerate() {
            let at = |x: &str| format!("follow[{i}].{x}");
            let source = sources.iter().position(|l| *l == f.source).ok_or_else(|| {
                SceneError::field(
                    at("source"),
                    format!(
                        "no source {}; the sources are {}",
                        crate::scene::quoted(&f.source),
                        list(sources)
                    ),
                )
            })?;
            let occluder = occluders
                .iter()
                .position(|l| *l == f.occluder)
                .ok_or_else(|| {
                    SceneError::field(
                        at("occluder"),
                        format!(
                            "no occluder {}; the occluders are {}",
                            crate::scene::quoted(&f.occluder),
                            list(occluders)
                        ),
                    )
                })?;
            let height_m = f.height_m.unwrap_or(DEFAULT_FOLLOW_HEIGHT_M);
            if !height_m.is_finite() {
                return Err(SceneError::field(
                    at("height_m"),
                    format!("must be a finite number of metres, got {height_m}"),
                ));
            }
            if let Some(j) = file.keyframes.iter().position(|k| {
                k.aim_at_m.is_some() && k.source.as_deref() == Some(f.source.as_str())
            }) {
                return Err(SceneError::field(
                    format!("keyframe[{j}].aim_at_m"),
                    format!(
                        "source {} follows occluder {} (follow[{i}]); its aim cannot also be keyframed",
                        crate::scene::quoted(&f.source),
                        crate::scene::quoted(&f.occluder)
                    ),
                ));
            }
            if follows.iter().any(|g: &Follow| g.source == source) {
                return Err(SceneError::field(
                    at("source"),
                    format!(
                        "source {} already follows an occluder; one follow per source",
                        crate::scene::quoted(&f.source)
                    ),
                ));
            }
            follows.push(Follow {
                source,
                occluder,
                height_m,
            });
        }
        Ok(Timeline { tracks, follows })
    }

    /// Whether anything moves.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// The time of the last keyframe, s (0 without keyframes).
    #[must_use]
    pub fn end_s(&self) -> f64 {
        self.tracks
            .iter()
            .filter_map(|t| t.keys.last().map(|k| k.0))
            .fold(0.0, f64::max)
    }

    /// The scene file at time `t`: every track's interpolated value
    /// written into its field, follows aimed, keyframes and follows
    /// removed (a still scene, to resolve like any other).
    #[must_use]
    pub fn file_at(&self, file: &SceneFile, t: f64) -> SceneFile {
        let mut out = file.clone();
        out.keyframes.clear();
        out.follows.clear();
        for track in &self.tracks {
            let v = track.value_at(t);
            match track.field {
                Field::SourcePosition(i) => {
                    if let Some(s) = out.sources.get_mut(i) {
                        s.position_m = v;
                    }
                }
                Field::SourceAim(i) => {
                    if let Some(s) = out.sources.get_mut(i) {
                        s.aim_at_m = Some(v);
                        s.pan_deg = None;
                        s.tilt_deg = None;
                    }
                }
                Field::SourceIntensity(i) => {
                    if let Some(s) = out.sources.get_mut(i) {
                        s.intensity = Some(v[0]);
                    }
                }
                Field::OccluderPosition(i) => {
                    if let Some(o) = out.occluders.get_mut(i) {
                        set_occluder_anchor(o, v);
                    }
                }
            }
        }
        for f in &self.follows {
            let Some(o) = out.occluders.get(f.occluder) else {
                continue;
            };
            let p = occluder_anchor(o);
            if let Some(s) = out.sources.get_mut(f.source) {
                s.aim_at_m = Some([p[0], p[1] + f.height_m, p[2]]);
                s.pan_deg = None;
                s.tilt_deg = None;
            }
        }
        out
    }
}

/// The value a track's field has as written in `file`, if it has one.
fn written(file: &SceneFile, field: Field) -> Option<[f64; 3]> {
    match field {
        Field::SourcePosition(i) => file.sources.get(i).map(|s| s.position_m),
        Field::SourceAim(i) => file.sources.get(i).and_then(|s| s.aim_at_m),
        Field::SourceIntensity(i) => file
            .sources
            .get(i)
            .and_then(|s| s.intensity)
            .map(|x| [x, 0.0, 0.0]),
        Field::OccluderPosition(i) => file.occluders.get(i).map(occluder_anchor),
    }
}

/// Shift the keyframes of every track whose value written in `file`
/// differs from the track's value at `t` by that difference, so that an
/// item moved by hand at time `t` moves at every time (see the module's
/// documentation). Returns the file with its keyframes shifted (the rest
/// unchanged) and how many tracks moved. `sources` and `occluders` are the
/// resolved labels, in the file's order, as for [`Timeline::of`].
///
/// # Errors
/// The keyframes' own errors ([`Timeline::of`]).
pub fn carry_edits(
    file: &SceneFile,
    t: f64,
    sources: &[&str],
    occluders: &[&str],
) -> Result<(SceneFile, usize), SceneError> {
    let tl = Timeline::of(file, sources, occluders)?;
    let mut out = file.clone();
    let mut moved = 0;
    for track in &tl.tracks {
        let Some(now) = written(file, track.field) else {
            continue;
        };
        let was = track.value_at(t);
        let d = [0, 1, 2].map(|i| now[i] - was[i]);
        let size = now.iter().fold(1.0f64, |a, b| a.max(b.abs()));
        if d.iter().all(|x| x.abs() <= 1e-12 * size) {
            continue;
        }
        moved += 1;
        for k in &mut out.keyframes {
            let (label, names, i) = match track.field {
                Field::SourcePosition(i) | Field::SourceAim(i) | Field::SourceIntensity(i) => {
                    (k.source.as_deref(), sources, i)
                }
                Field::OccluderPosition(i) => (k.occluder.as_deref(), occluders, i),
            };
            if label.is_none() || names.get(i).copied() != label {
                continue;
            }
            let add = |v: &mut [f64; 3]| {
                for j in 0..3 {
                    v[j] += d[j];
                }
            };
            match track.field {
                Field::SourcePosition(_) | Field::OccluderPosition(_) => {
                    if let Some(v) = k.position_m.as_mut() {
                        add(v);
                    }
                }
                Field::SourceAim(_) => {
                    if let Some(v) = k.aim_at_m.as_mut() {
                        add(v);
                    }
                }
                Field::SourceIntensity(_) => {
                    if let Some(x) = k.intensity.as_mut() {
                        *x = (*x + d[0]).max(0.0);
                    }
                }
            }
        }
    }
    Ok((out, moved))
}
