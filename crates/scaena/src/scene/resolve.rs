//! From a scene file to a validated [`Scene`].

use super::file::{
    ColourSpec, GelSpec, OccluderFile, SCHEMA_VERSION, SceneFile, SourceFile, SurfaceFile,
};
use super::spans::{Format, Lines, Spans, plain};
use super::*;
use crate::colour::{self, Rgb};
use crate::error::SceneError;
use crate::photometry::{beam::BeamProfile, ies, ldt};

/// Gives the text of files a scene refers to (IES profiles). The library
/// does no I/O: the command-line tool reads files relative to the scene
/// file, the server refuses them.
pub trait FileLoader {
    /// The text of the file at `path`, or a message saying why not.
    fn load(&self, path: &str) -> Result<String, String>;
}

/// A loader that has no files (for scenes that must be self-contained).
pub struct NoFiles;

impl FileLoader for NoFiles {
    fn load(&self, path: &str) -> Result<String, String> {
        Err(format!(
            "cannot read \"{path}\" here: files are not available; put the profile inline with `ies_data`"
        ))
    }
}

/// The text of a scene file's bytes, or where it stops being UTF-8.
///
/// # Errors
/// The line and column of the first byte that is not UTF-8.
pub fn decode_text(bytes: &[u8]) -> Result<&str, SceneError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = e.valid_up_to();
        let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or_default();
        let (line, column) = Lines::new(prefix).at(good);
        SceneError::text(
            line,
            column,
            format!(
                "this is not UTF-8 text: byte 0x{:02X} here is not part of a UTF-8 character; save the file as UTF-8",
                bytes[good]
            ),
        )
    })
}

/// The text without a leading byte-order mark (some editors write one).
fn without_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Parse TOML text into a scene file (syntax and types only). An error in
/// a value names its field and gives the value's line and column.
pub fn parse_toml(text: &str) -> Result<SceneFile, SceneError> {
    let text = without_bom(text);
    toml::from_str::<SceneFile>(text).map_err(|e| {
        let msg = plain(e.message());
        let lines = Lines::new(text);
        let Some(span) = e.span() else {
            return SceneError::text(1, 1, msg);
        };
        let spans = Spans::of(text, Format::Toml);
        match spans.field_holding(span.start, span.end) {
            Some(path) => {
                let mut e = SceneError::field(path, msg);
                // The parser's own span: the value, or the key of an
                // unknown field, or the table that misses one.
                e.position = Some(lines.at(span.start));
                spans.locate(e)
            }
            None => {
                let (line, column) = lines.at(span.start);
                SceneError::text(line, column, msg)
            }
        }
    })
}

/// Parse JSON text into a scene file (syntax and types only). An error in
/// a value names its field and gives the value's line and column (columns
/// count characters from 1, as for TOML).
pub fn parse_json(text: &str) -> Result<SceneFile, SceneError> {
    let text = without_bom(text);
    serde_json::from_str::<SceneFile>(text).map_err(|e| {
        let msg = e.to_string();
        // serde_json appends " at line L column C"; keep the message alone.
        let msg = plain(
            msg.rsplit_once(" at line ")
                .map_or(msg.as_str(), |(m, _)| m),
        );
        let lines = Lines::new(text);
        let offset = lines.offset_of_byte_column(e.line(), e.column());
        if e.is_data() {
            let spans = Spans::of(text, Format::Json);
            if let Some(path) = spans.field_at(offset).filter(|p| !p.is_empty()) {
                let path = if msg.starts_with("needs ") && path.ends_with(']') {
                    // A list of the wrong length: the list, not its last element.
                    super::spans::parent(path)
                } else {
                    path
                };
                return spans.locate(SceneError::field(path, msg));
            }
        }
        let (line, column) = lines.at(offset);
        SceneError::text(line, column, msg)
    })
}

struct Ctx<'a> {
    loader: &'a dyn FileLoader,
}

pub(crate) fn finite(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SceneError::field(
            path,
            format!("must be a finite number, got {}", num(v)),
        ))
    }
}

/// A number as messages print it: short, in exponent form when very large
/// or very small (`1e308`, not a 309-digit number).
#[must_use]
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "infinity" } else { "-infinity" }.into()
    } else if a == 0.0 || (1.0e-4..1.0e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A value of a text field as messages quote it: at most 40 characters,
/// control characters escaped, so that a message stays short whatever the
/// field holds.
#[must_use]
pub fn quoted(s: &str) -> String {
    let mut out: String = s.chars().take(40).flat_map(char::escape_debug).collect();
    if s.chars().count() > 40 {
        out.push('…');
    }
    format!("\"{out}\"")
}

/// `v` must lie in `[lo, hi]`; `unit` (with its leading space) follows
/// the numbers in the message.
/// The largest intensity a source may have, from `intensity`, from
/// `flux_lm` in its beam or from an IES profile times `ies_multiplier`
/// (candela, or relative units): the brightest searchlights reach about
/// 1e9 cd, and with it every irradiance stays finite in the f32 layers.
const MAX_INTENSITY: f64 = 1.0e9;

pub(crate) fn in_range(
    path: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, SceneError> {
    let v = finite(path, v)?;
    if v < lo || v > hi {
        return Err(SceneError::field(
            path,
            format!(
                "must be between {} and {}{unit}, got {}",
                num(lo),
                num(hi),
                num(v)
            ),
        ));
    }
    Ok(v)
}

/// `v` must lie in `(0, hi]`, metres.
pub(crate) fn positive(path: &str, v: f64, hi: f64) -> Result<f64, SceneError> {
    let v = finite(path, v)?;
    if v <= 0.0 || v > hi {
        return Err(SceneError::field(
            path,
            format!(
                "must be more than 0 and at most {} m, got {}",
                num(hi),
                num(v)
            ),
        ));
    }
    Ok(v)
}

pub(crate) fn point(path: &str, p: [f64; 3]) -> Result<DVec3, SceneError> {
    for (i, &c) in p.iter().enumerate() {
        let name = AXIS_NAMES[i];
        let v = finite(&format!("{path}[{i}]"), c)?;
        if v.abs() > MAX_COORDINATE_M {
            return Err(SceneError::field(
                format!("{path}[{i}]"),
                format!(
                    "{name} = {} m is outside the stage: each coordinate must be between {} and {} m",
                    num(v),
                    num(-MAX_COORDINATE_M),
                    num(MAX_COORDINATE_M)
                ),
            ));
        }
    }
    Ok(DVec3::from_array(p))
}

/// A direction of any non-zero length, however large or small: it is
/// scaled by its largest component before it is normalised, so that
/// `[0, 0, -1e-300]` and `[0, 0, -1e308]` both mean −z.
pub(crate) fn direction(path: &str, d: [f64; 3]) -> Result<DVec3, SceneError> {
    for (k, &c) in d.iter().enumerate() {
        finite(&format!("{path}[{k}]"), c)?;
    }
    let largest = d.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if largest == 0.0 {
        return Err(SceneError::field(
            path,
            "is [0, 0, 0]: a direction needs a non-zero component",
        ));
    }
    (DVec3::from_array(d) / largest)
        .try_normalize()
        .ok_or_else(|| SceneError::field(path, "must be a non-zero direction"))
}

/// A `resolution = [columns, rows]` field (`path`, e.g.
/// `surface[0].resolution`): each count from 1 to 4096 pixels, and at most
/// [`MAX_PIXELS_PER_SURFACE`] pixels in all.
pub(crate) fn resolution(path: &str, r: [u64; 2]) -> Result<(usize, usize), SceneError> {
    let [nx, ny] = r;
    for (k, n) in [nx, ny].iter().enumerate() {
        if *n == 0 || *n > 4096 {
            return Err(SceneError::field(
                format!("{path}[{k}]"),
                format!("must be between 1 and 4096 pixels, got {n}"),
            ));
        }
    }
    let (nx, ny) = (nx as usize, ny as usize);
    if nx * ny > MAX_PIXELS_PER_SURFACE {
        return Err(SceneError::field(
            path,
            format!("{nx} × {ny} pixels is more than the limit of {MAX_PIXELS_PER_SURFACE}"),
        ));
    }
    Ok((nx, ny))
}

/// Whether the `ies` path names a EULUMDAT file (`.ldt`, any case): the
/// same field reads both formats, chosen by the file's extension.
fn is_ldt_path(path: &str) -> bool {
    std::path::Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ldt"))
}

/// Whether profile text has an IES `TILT=` line (every LM-63 file has one,
/// no EULUMDAT file does): how inline `ies_data` picks its format.
fn has_tilt_line(text: &str) -> bool {
    text.lines().any(|l| {
        let l = l.trim_start();
        l.get(..4).is_some_and(|h| h.eq_ignore_ascii_case("TILT"))
            && l.get(4..).is_some_and(|r| r.trim_start().starts_with('='))
    })
}

/// Shortest side of a receiving surface, metres.
pub const MIN_SURFACE_SIDE_M: f64 = 1.0e-3;

/// Largest IES profile, bytes (a file or `ies_data`).
pub const MAX_IES_BYTES: usize = 4 << 20;

/// Longest label of a surface, occluder or source, and of the scene's
/// name, in characters.
pub const MAX_LABEL_CHARS: usize = 64;
/// Longest description of a scene, in characters.
pub const MAX_DESCRIPTION_CHARS: usize = 4096;
/// Longest short text field (a type, a colour or gel name, a units or
/// shape word, an IES path), in characters.
pub const MAX_WORD_CHARS: usize = 256;

/// A label: 1 to [`MAX_LABEL_CHARS`] characters, not blank, no control
/// characters.
pub(crate) fn label_of(
    path: &str,
    given: Option<&String>,
    default: impl FnOnce() -> String,
) -> Result<String, SceneError> {
    let Some(l) = given else {
        return Ok(default());
    };
    let n = l.chars().count();
    if n > MAX_LABEL_CHARS {
        return Err(SceneError::field(
            path,
            format!("must have at most {MAX_LABEL_CHARS} characters, got {n}"),
        ));
    }
    if l.trim().is_empty() {
        return Err(SceneError::field(
            path,
            format!("must have 1 to {MAX_LABEL_CHARS} characters that are not all spaces"),
        ));
    }
    if l.chars().any(char::is_control) {
        return Err(SceneError::field(
            path,
            "must not contain control characters (tabs, line breaks, ...)",
        ));
    }
    Ok(l.clone())
}

/// A short text field: at most `max` characters.
fn short_text(path: &str, v: Option<&str>, max: usize) -> Result<(), SceneError> {
    match v {
        Some(t) if t.chars().count() > max => Err(SceneError::field(
            path,
            format!(
                "must have at most {max} characters, got {}",
                t.chars().count()
            ),
        )),
        _ => Ok(()),
    }
}

/// Direction from pan (about +y, 0 = +z, positive towards +x) and tilt
/// (below the horizontal), degrees.
#[must_use]
pub fn pan_tilt_direction(pan_deg: f64, tilt_deg: f64) -> DVec3 {
    let (p, t) = (pan_deg.to_radians(), tilt_deg.to_radians());
    DVec3::new(p.sin() * t.cos(), -t.sin(), p.cos() * t.cos())
}

/// The note's wall: z = 5 m, x in (−3, 3), y in (0, 3), 100 × 50 pixels.
#[must_use]
pub fn note_wall_file() -> SurfaceFile {
    SurfaceFile {
        label: Some("wall".into()),
        centre_m: [0.0, 1.5, 5.0],
        normal: [0.0, 0.0, -1.0],
        u_axis: Some([1.0, 0.0, 0.0]),
        size_m: [6.0, 3.0],
        resolution: [100, 50],
        reflectance: None,
        transmittance: None,
    }
}

fn resolve_surface(i: usize, s: &SurfaceFile) -> Result<Surface, SceneError> {
    let p = format!("surface[{i}]");
    let label = label_of(&format!("{p}.label"), s.label.as_ref(), || {
        format!("surface {}", i + 1)
    })?;
    let centre_m = point(&format!("{p}.centre_m"), s.centre_m)?;
    let normal = direction(&format!("{p}.normal"), s.normal)?;
    let u_raw = match s.u_axis {
        Some(u) => direction(&format!("{p}.u_axis"), u)?,
        None if normal.x.abs() > 0.9 => DVec3::Z,
        None => DVec3::X,
    };
    let u = (u_raw - u_raw.dot(normal) * normal)
        .try_normalize()
        .ok_or_else(|| {
            SceneError::field(format!("{p}.u_axis"), "must not be parallel to the normal")
        })?;
    let v = u.cross(normal);
    // (At least a millimetre a side: narrower, a figure of the surface would
    // be millions of times taller than wide.)
    let width_m = in_range(
        &format!("{p}.size_m[0]"),
        s.size_m[0],
        MIN_SURFACE_SIDE_M,
        1.0e3,
        " m",
    )?;
    let height_m = in_range(
        &format!("{p}.size_m[1]"),
        s.size_m[1],
        MIN_SURFACE_SIDE_M,
        1.0e3,
        " m",
    )?;
    let (nx, ny) = resolution(&format!("{p}.resolution"), s.resolution)?;
    let reflectance = in_range(
        &format!("{p}.reflectance"),
        s.reflectance.unwrap_or(1.0),
        0.0,
        1.0,
        "",
    )?;
    Ok(Surface {
        label,
        centre_m,
        normal,
        u,
        v,
        width_m,
        height_m,
        nx,
        ny,
        reflectance,
    })
}

/// The note's person: body cylinder radius and height, head radius.
pub const PERSON_BODY_RADIUS_M: f64 = 0.25;
pub const PERSON_HEIGHT_M: f64 = 1.80;
pub const PERSON_HEAD_RADIUS_M: f64 = 0.12;
/// The head centre lies this far below the top of the body cylinder
/// (1.70 m for the note's 1.80 m person).
pub const PERSON_HEAD_DROP_M: f64 = 0.10;

fn resolve_occluder(i: usize, o: &OccluderFile) -> Result<Occluder, SceneError> {
    let p = format!("occluder[{i}]");
    let f = |name: &str| format!("{p}.{name}");
    let (label, kind, shapes) = match o {
        OccluderFile::Person {
            label,
            position_m,
            height_m,
            body_radius_m,
            head_radius_m,
            ..
        } => {
            let base = point(&f("position_m"), *position_m)?;
            let h = positive(&f("height_m"), height_m.unwrap_or(PERSON_HEIGHT_M), 10.0)?;
            let r = positive(
                &f("body_radius_m"),
                body_radius_m.unwrap_or(PERSON_BODY_RADIUS_M),
                5.0,
            )?;
            let hr = positive(
                &f("head_radius_m"),
                head_radius_m.unwrap_or(PERSON_HEAD_RADIUS_M),
                5.0,
            )?;
            let head_centre = base + DVec3::new(0.0, h - PERSON_HEAD_DROP_M, 0.0);
            let shapes = vec![
                Shape::Cylinder {
                    base_m: base,
                    radius_m: r,
                    height_m: h,
                },
                Shape::Sphere {
                    centre_m: head_centre,
                    radius_m: hr,
                },
            ];
            (
                label_of(&f("label"), label.as_ref(), || format!("person {}", i + 1))?,
                "person",
                shapes,
            )
        }
        OccluderFile::Cylinder {
            label,
            base_m,
            radius_m,
            height_m,
            ..
        } => {
            let shapes = vec![Shape::Cylinder {
                base_m: point(&f("base_m"), *base_m)?,
                radius_m: positive(&f("radius_m"), *radius_m, 100.0)?,
                height_m: positive(&f("height_m"), *height_m, 100.0)?,
            }];
            (
                label_of(&f("label"), label.as_ref(), || {
                    format!("cylinder {}", i + 1)
                })?,
                "cylinder",
                shapes,
            )
        }
        OccluderFile::Sphere {
            label,
            centre_m,
            radius_m,
            ..
        } => {
            let shapes = vec![Shape::Sphere {
                centre_m: point(&f("centre_m"), *centre_m)?,
                radius_m: positive(&f("radius_m"), *radius_m, 100.0)?,
            }];
            (
                label_of(&f("label"), label.as_ref(), || format!("sphere {}", i + 1))?,
                "sphere",
                shapes,
            )
        }
        OccluderFile::Box {
            label,
            min_m,
            max_m,
            ..
        } => {
            let lo = point(&f("min_m"), *min_m)?;
            let hi = point(&f("max_m"), *max_m)?;
            if !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z) {
                return Err(SceneError::field(
                    f("max_m"),
                    "must be greater than min_m in x, y and z",
                ));
            }
            (
                label_of(&f("label"), label.as_ref(), || format!("box {}", i + 1))?,
                "box",
                vec![Shape::Box {
                    min_m: lo,
                    max_m: hi,
                }],
            )
        }
    };
    Ok(Occluder {
        label,
        kind: kind.to_string(),
        shapes,
        reflectance: crate::view::occluder_reflectance(&p, o)?,
    })
}

fn resolve_colour(path: &str, spec: Option<&ColourSpec>) -> Result<(Rgb, String), SceneError> {
    let Some(spec) = spec else {
        return Ok(([1.0, 1.0, 1.0], "white".into()));
    };
    let allowed = format!(
        "allowed: a name ({}), \"#rrggbb\", linear [r, g, b], or {{ cct_k = 3200 }}",
        colour::named::COLOUR_NAMES.join(", ")
    );
    match spec {
        ColourSpec::Name(n) => {
            let c = if n.starts_with('#') {
                colour::named::parse_hex(n)
            } else {
                colour::named::parse_colour_name(n)
            };
            c.map(|c| (c, n.clone())).ok_or_else(|| {
                SceneError::field(path, format!("unknown colour {}; {allowed}", quoted(n)))
            })
        }
        ColourSpec::Rgb(c) => {
            for (k, &x) in c.iter().enumerate() {
                in_range(&format!("{path}[{k}]"), x, 0.0, 1.0e6, "")?;
            }
            if c.iter().all(|&x| x == 0.0) {
                return Err(SceneError::field(
                    path,
                    "is black ([0, 0, 0]); turn the source off with enabled = false instead",
                ));
            }
            Ok((*c, format!("linear RGB [{}, {}, {}]", c[0], c[1], c[2])))
        }
        ColourSpec::Temperature(k) => {
            let k = finite(&format!("{path}.cct_k"), *k)?;
            colour::planck::cct_to_linear_srgb(k)
                .map(|c| (c, format!("black body {k} K")))
                .map_err(|e| SceneError::field(format!("{path}.cct_k"), e.to_string()))
        }
    }
}

fn resolve_gel(path: &str, spec: &GelSpec) -> Result<(Rgb, String), SceneError> {
    match spec {
        GelSpec::Name(n) => colour::gel::gel_by_name(n)
            .map(|g| (g.transmission, g.name.to_string()))
            .ok_or_else(|| SceneError::field(path, format!("unknown gel {} (`scaena gels` lists them), or give a transmission [r, g, b]", quoted(n)))),
        GelSpec::Transmission(t) => {
            for (k, &x) in t.iter().enumerate() {
                in_range(&format!("{path}[{k}]"), x, 0.0, 1.0, "")?;
            }
            Ok((*t, format!("transmission [{}, {}, {}]", t[0], t[1], t[2])))
        }
    }
}

fn only_for(path: &str, field: &str, present: bool, kinds: &str) -> Result<(), SceneError> {
    if present {
        Err(SceneError::field(
            format!("{path}.{field}"),
            format!("is only valid for {kinds}"),
        ))
    } else {
        Ok(())
    }
}

fn resolve_source(i: usize, s: &SourceFile, units: Units, ctx: &Ctx) -> Result<Source, SceneError> {
    let p = format!("source[{i}]");
    let f = |name: &str| format!("{p}.{name}");
    let label = label_of(&f("label"), s.label.as_ref(), || {
        format!("source {}", i + 1)
    })?;
    for (field, v) in [
        ("type", s.kind.as_deref()),
        ("panel_shape", s.panel_shape.as_deref()),
        ("ies", s.ies.as_deref()),
        (
            "colour",
            match &s.colour {
                Some(ColourSpec::Name(n)) => Some(n.as_str()),
                _ => None,
            },
        ),
        (
            "gel",
            match &s.gel {
                Some(GelSpec::Name(n)) => Some(n.as_str()),
                _ => None,
            },
        ),
    ] {
        short_text(&f(field), v, MAX_WORD_CHARS)?;
    }
    if s.ies_data.as_ref().is_some_and(|t| t.len() > MAX_IES_BYTES) {
        return Err(SceneError::field(
            f("ies_data"),
            "an IES profile may be at most 4 MiB",
        ));
    }
    let position_m = point(&f("position_m"), s.position_m)?;
    let kind = s.kind.as_deref().unwrap_or("point");
    let subsources = match s.subsources {
        None => 16,
        Some(n) if n >= 1 && n as usize <= MAX_SUBSOURCES => n as usize,
        Some(n) => {
            return Err(SceneError::field(
                f("subsources"),
                format!("must be between 1 and {MAX_SUBSOURCES}, got {n}"),
            ));
        }
    };
    // Aim: a target, or pan/tilt.
    let aim = match (s.aim_at_m, s.pan_deg, s.tilt_deg) {
        (Some(t), None, None) => {
            let t = point(&f("aim_at_m"), t)?;
            Some((t - position_m).try_normalize().ok_or_else(|| {
                SceneError::field(f("aim_at_m"), "must differ from the source position")
            })?)
        }
        (None, None, None) => None,
        (None, pan, tilt) => {
            let pan = in_range(&f("pan_deg"), pan.unwrap_or(0.0), -360.0, 360.0, " degrees")?;
            let tilt = in_range(&f("tilt_deg"), tilt.unwrap_or(0.0), -90.0, 90.0, " degrees")?;
            Some(pan_tilt_direction(pan, tilt))
        }
        (Some(_), _, _) => {
            return Err(SceneError::field(
                f("aim_at_m"),
                "give either aim_at_m or pan_deg/tilt_deg, not both",
            ));
        }
    };
    let emitter = match kind {
        "point" | "spot" => {
            only_for(&p, "diameter_m", s.diameter_m.is_some(), "soft sources")?;
            only_for(
                &p,
                "subsources",
                s.subsources.is_some(),
                "soft sources and panels",
            )?;
            only_for(&p, "panel_size_m", s.panel_size_m.is_some(), "panels")?;
            Emitter::Point
        }
        "soft" => {
            only_for(&p, "panel_size_m", s.panel_size_m.is_some(), "panels")?;
            let d = s.diameter_m.ok_or_else(|| {
                SceneError::field(
                    f("diameter_m"),
                    "a soft source needs its diameter in metres",
                )
            })?;
            Emitter::SoftDisc {
                diameter_m: positive(&f("diameter_m"), d, 50.0)?,
                subsources,
            }
        }
        "panel" => {
            only_for(
                &p,
                "diameter_m",
                s.diameter_m.is_some(),
                "soft sources (a panel has panel_size_m)",
            )?;
            let size = s.panel_size_m.ok_or_else(|| {
                SceneError::field(f("panel_size_m"), "a panel needs [width, height] in metres")
            })?;
            let w = positive(&format!("{p}.panel_size_m[0]"), size[0], 50.0)?;
            let h = positive(&format!("{p}.panel_size_m[1]"), size[1], 50.0)?;
            let disc = match s.panel_shape.as_deref().unwrap_or("rect") {
                "rect" => false,
                "disc" => true,
                other => {
                    return Err(SceneError::field(
                        f("panel_shape"),
                        format!("must be \"rect\" or \"disc\", got {}", quoted(other)),
                    ));
                }
            };
            let normal = aim.ok_or_else(|| {
                SceneError::field(
                    f("aim_at_m"),
                    "a panel needs a direction to face: aim_at_m or pan_deg/tilt_deg",
                )
            })?;
            let up = frame_c0(&p, s, normal)?;
            Emitter::Panel {
                normal,
                up,
                width_m: w,
                height_m: if disc { w } else { h },
                disc,
                subsources,
            }
        }
        other => {
            return Err(SceneError::field(
                f("type"),
                format!(
                    "unknown source type {}; allowed: point, soft, panel, spot",
                    quoted(other)
                ),
            ));
        }
    };
    if s.panel_shape.is_some() && kind != "panel" {
        only_for(&p, "panel_shape", true, "panels")?;
    }
    let has_frame = kind == "panel" || s.ies.is_some() || s.ies_data.is_some();
    for (field, given) in [
        ("roll_deg", s.roll_deg.is_some()),
        ("c0_towards", s.c0_towards.is_some()),
    ] {
        only_for(
            &p,
            field,
            given && !has_frame,
            "sources with an IES or EULUMDAT profile and panels (a spot's beam is round: turning it changes nothing)",
        )?;
    }
    let sampling = resolve_sampling(&p, s, &emitter)?;
    // Distribution and intensity.
    let has_beam = s.beam_angle_deg.is_some() || s.field_angle_deg.is_some();
    let has_ies = s.ies.is_some() || s.ies_data.is_some();
    if kind == "spot" && !has_beam && !has_ies {
        return Err(SceneError::field(
            f("beam_angle_deg"),
            "a spot needs beam_angle_deg and field_angle_deg (or an IES profile)",
        ));
    }
    if has_beam && has_ies {
        return Err(SceneError::field(
            f("ies"),
            "give either beam angles or an IES profile, not both",
        ));
    }
    if s.flux_lm.is_some() && s.intensity.is_some() {
        return Err(SceneError::field(
            f("flux_lm"),
            "give either intensity or flux_lm, not both",
        ));
    }
    let intensity_of = |default: Option<f64>| -> Result<f64, SceneError> {
        match (s.intensity, default) {
            (Some(v), _) => in_range(&f("intensity"), v, 0.0, MAX_INTENSITY, ""),
            (None, Some(d)) => Ok(d),
            (None, None) => Err(SceneError::field(
                f("intensity"),
                format!("is required ({} of the source)", units.intensity_label()),
            )),
        }
    };
    let (distribution, intensity) = if has_beam {
        let (b, fa) = match (s.beam_angle_deg, s.field_angle_deg) {
            (Some(b), Some(fa)) => (b, fa),
            _ => {
                return Err(SceneError::field(
                    f("field_angle_deg"),
                    "a beam needs both beam_angle_deg (50 %) and field_angle_deg (10 %)",
                ));
            }
        };
        finite(&f("beam_angle_deg"), b)?;
        finite(&f("field_angle_deg"), fa)?;
        let beam = BeamProfile::new(b, fa)
            .map_err(|e| SceneError::field(f("beam_angle_deg"), e.to_string()))?;
        let aim = aim.ok_or_else(|| {
            SceneError::field(
                f("aim_at_m"),
                "a spot needs an aim: aim_at_m or pan_deg/tilt_deg",
            )
        })?;
        let intensity = match s.flux_lm {
            Some(phi) => {
                if units != Units::Photometric {
                    return Err(SceneError::field(
                        f("flux_lm"),
                        "needs settings.units = \"photometric\"",
                    ));
                }
                let phi = in_range(&f("flux_lm"), phi, 0.0, 1.0e9, " lm")?;
                let peak = beam.peak_cd_for_flux(phi);
                if !(peak.is_finite() && peak <= MAX_INTENSITY) {
                    return Err(SceneError::field(
                        f("flux_lm"),
                        format!(
                            "{} lm in a {}° beam is a peak intensity of {}, more than the limit of {}; use a wider beam or less flux",
                            num(phi),
                            num(b),
                            num(peak),
                            num(MAX_INTENSITY)
                        ),
                    ));
                }
                peak
            }
            None => intensity_of(None)?,
        };
        (Distribution::Spot { aim, beam }, intensity)
    } else if has_ies {
        let text = match (&s.ies, &s.ies_data) {
            (Some(path), None) => ctx
                .loader
                .load(path)
                .map_err(|e| SceneError::field(f("ies"), e))?,
            (None, Some(t)) => t.clone(),
            _ => {
                return Err(SceneError::field(
                    f("ies"),
                    "give either ies (a path) or ies_data (the text), not both",
                ));
            }
        };
        // Errors name the field that holds the profile and, for a file,
        // the file as the scene names it.
        let (field, file) = match &s.ies {
            Some(path) => (f("ies"), format!(" {}", quoted(path))),
            None => (f("ies_data"), String::new()),
        };
        if text.len() > MAX_IES_BYTES {
            return Err(SceneError::field(
                field,
                "an IES profile may be at most 4 MiB",
            ));
        }
        let ldt_format = match &s.ies {
            Some(path) => is_ldt_path(path),
            None => !has_tilt_line(&text),
        };
        let profile = if ldt_format {
            let what = if s.ies.is_some() {
                format!("EULUMDAT profile{file}")
            } else {
                "EULUMDAT profile (ies_data has no TILT= line, so it is not IES)".to_string()
            };
            ldt::parse_ldt(&text)
                .map_err(|e| SceneError::field(field.clone(), format!("{what}: {e}")))?
        } else {
            ies::parse_ies(&text)
                .map_err(|e| SceneError::field(field.clone(), format!("IES profile{file}: {e}")))?
        };
        let aim = aim.unwrap_or(DVec3::NEG_Y);
        let up = frame_c0(&p, s, aim)?;
        let mult = in_range(
            &f("ies_multiplier"),
            s.ies_multiplier.unwrap_or(1.0),
            0.0,
            1.0e6,
            "",
        )?;
        if s.intensity.is_some() || s.flux_lm.is_some() {
            return Err(SceneError::field(
                f("intensity"),
                "an IES source takes its intensity from the profile; scale it with ies_multiplier",
            ));
        }
        let peak = profile.peak_cd();
        if peak.is_nan() || peak <= 0.0 {
            return Err(SceneError::field(
                f("ies"),
                "the IES profile has no light (all candela values are 0)",
            ));
        }
        let intensity = peak * mult;
        if !(intensity.is_finite() && intensity <= MAX_INTENSITY) {
            let field = if s.ies_multiplier.is_some() {
                "ies_multiplier"
            } else {
                "ies"
            };
            return Err(SceneError::field(
                f(field),
                format!(
                    "the IES profile's peak of {peak:.3e} cd times ies_multiplier {mult} is {intensity:.3e} cd, more than the limit of {MAX_INTENSITY:e} cd"
                ),
            ));
        }
        (
            Distribution::Ies {
                aim,
                up,
                profile: Arc::new(profile),
                peak_cd: peak,
            },
            intensity,
        )
    } else {
        if s.flux_lm.is_some() {
            return Err(SceneError::field(
                f("flux_lm"),
                "is only valid for spots (with beam angles)",
            ));
        }
        (Distribution::Isotropic, intensity_of(None)?)
    };
    let (mut colour, mut colour_description) = resolve_colour(&f("colour"), s.colour.as_ref())?;
    if units == Units::Photometric {
        let y = colour::luminance(colour);
        if y <= 0.0 {
            return Err(SceneError::field(
                f("colour"),
                "has no luminance, so it cannot carry photometric units",
            ));
        }
        colour = colour.map(|c| c / y);
    }
    if let Some(g) = &s.gel {
        let (t, name) = resolve_gel(&f("gel"), g)?;
        colour = [colour[0] * t[0], colour[1] * t[1], colour[2] * t[2]];
        colour_description = format!("{colour_description} through {name}");
    }
    let colour_temperature_k = match s.colour {
        Some(ColourSpec::Temperature(k)) => Some(k),
        _ => None,
    };
    Ok(Source {
        label,
        position_m,
        intensity,
        colour,
        colour_description,
        colour_temperature_k,
        emitter,
        distribution,
        enabled: s.enabled.unwrap_or(true),
        sampling,
    })
}

/// The C0 direction of a source's photometric frame around the unit `aim`
/// (an IES/EULUMDAT profile's C0, a panel's height): the continuous
/// default ([`crate::source::default_c0`]) turned by `roll_deg`, or
/// `c0_towards` projected across the aim.
fn frame_c0(p: &str, s: &SourceFile, aim: DVec3) -> Result<DVec3, SceneError> {
    match (s.roll_deg, s.c0_towards) {
        (Some(_), Some(_)) => Err(SceneError::field(
            format!("{p}.c0_towards"),
            "give either roll_deg or c0_towards, not both",
        )),
        (None, Some(t)) => {
            let path = format!("{p}.c0_towards");
            let t = direction(&path, t)?;
            let across = t - t.dot(aim) * aim;
            // At least 1° away from the aim's line (sin 1° = 0.01745).
            if across.length() < 0.017_452_406 {
                return Err(SceneError::field(
                    path,
                    "points along the aim (within 1°): C0 must point across the aim; give a direction at an angle to it, or use roll_deg",
                ));
            }
            Ok(across.normalize())
        }
        (roll, None) => {
            let roll = in_range(
                &format!("{p}.roll_deg"),
                roll.unwrap_or(0.0),
                -360.0,
                360.0,
                " degrees",
            )?;
            Ok(crate::source::rolled_c0(aim, roll))
        }
    }
}

/// A source's `sampling`: "converged" (the default of a soft disc or a
/// rectangular panel that gives no `subsources`: the limit of many
/// sub-sources) or "note" (its sub-sources, 16 unless `subsources` says;
/// the note's own scenes give `subsources = 16`; disc-shaped panels and
/// points always).
fn resolve_sampling(p: &str, s: &SourceFile, emitter: &Emitter) -> Result<Sampling, SceneError> {
    let field = format!("{p}.sampling");
    match (s.sampling.as_deref(), emitter) {
        (None, Emitter::SoftDisc { .. } | Emitter::Panel { disc: false, .. })
            if s.subsources.is_none() =>
        {
            Ok(Sampling::Converged)
        }
        (None | Some("note"), _) if !matches!(emitter, Emitter::Point) => Ok(Sampling::Note),
        (None, _) => Ok(Sampling::Note),
        (Some(_), Emitter::Point) => {
            only_for(p, "sampling", true, "soft sources and panels").map(|()| Sampling::Note)
        }
        (Some("converged"), Emitter::SoftDisc { .. } | Emitter::Panel { disc: false, .. }) => {
            if s.subsources.is_some() {
                Err(SceneError::field(
                    format!("{p}.subsources"),
                    "counts the sub-sources of sampling = \"note\"; the converged sampling has none (remove one of the two)",
                ))
            } else {
                Ok(Sampling::Converged)
            }
        }
        (Some("converged"), _) => Err(SceneError::field(
            field,
            "the converged sampling is for soft discs (type = \"soft\") and rectangular panels; a disc-shaped panel (panel_shape = \"disc\") uses sampling = \"note\" (its sub-sources)",
        )),
        (Some(other), _) => Err(SceneError::field(
            field,
            format!("must be \"converged\" or \"note\", got {}", quoted(other)),
        )),
    }
}

/// Surfaces must have different labels, and labels that give different
/// file names, also where upper and lower case are one (macOS, Windows).
fn unique_files(surfaces: &[Surface]) -> Result<(), SceneError> {
    for (i, s) in surfaces.iter().enumerate() {
        let stem = file_stem(&s.label).to_lowercase();
        for (j, o) in surfaces[..i].iter().enumerate() {
            if o.label == s.label {
                return Err(SceneError::field(
                    format!("surface[{i}].label"),
                    format!(
                        "{} is also the label of surface[{j}]; labels must be unique",
                        quoted(&s.label)
                    ),
                ));
            }
            if file_stem(&o.label).to_lowercase() == stem {
                return Err(SceneError::field(
                    format!("surface[{i}].label"),
                    format!(
                        "{} and surface[{j}].label {} give the same file name (…_{}.png); make them differ in letters or digits",
                        quoted(&s.label),
                        quoted(&o.label),
                        file_stem(&s.label)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Validate a scene file into a [`Scene`].
///
/// # Errors
/// The first problem found, with the field it concerns, what is allowed,
/// and the label of the source, surface or occluder it belongs to (give
/// the error to [`Spans::locate`] for the line and column).
pub fn resolve_scene(file: &SceneFile, loader: &dyn FileLoader) -> Result<Scene, SceneError> {
    resolve_unlabelled(file, loader).map_err(|mut e| {
        if let (None, Some(path)) = (&e.label, e.field_path()) {
            e.label = written_label(file, path).map(str::to_string);
        }
        e
    })
}

/// The label the file gives the item a field path belongs to.
fn written_label<'a>(file: &'a SceneFile, path: &str) -> Option<&'a str> {
    let (kind, rest) = path.split_once('[')?;
    let i: usize = rest.split_once(']')?.0.parse().ok()?;
    match kind {
        "source" => file.sources.get(i)?.label.as_deref(),
        "surface" => file.surfaces.get(i)?.label.as_deref(),
        "camera" => file.cameras.get(i)?.label.as_deref(),
        "occluder" => match file.occluders.get(i)? {
            OccluderFile::Person { label, .. }
            | OccluderFile::Cylinder { label, .. }
            | OccluderFile::Sphere { label, .. }
            | OccluderFile::Box { label, .. } => label.as_deref(),
        },
        _ => None,
    }
}

fn resolve_unlabelled(file: &SceneFile, loader: &dyn FileLoader) -> Result<Scene, SceneError> {
    if file.schema != SCHEMA_VERSION {
        return Err(SceneError::field(
            "schema",
            format!(
                "this SCAENA reads schema {SCHEMA_VERSION}, got {}",
                file.schema
            ),
        ));
    }
    let ctx = Ctx { loader };
    let st = &file.settings;
    let epsilon_m2 = in_range(
        "settings.epsilon_m2",
        st.epsilon_m2.unwrap_or(1.0e-4),
        0.0,
        1.0,
        " m²",
    )?;
    let exposure = positive("settings.exposure", st.exposure.unwrap_or(1.0), 1.0e6)?;
    let units = match st.units.as_deref().unwrap_or("relative") {
        "relative" => Units::Relative,
        "photometric" => Units::Photometric,
        other => {
            return Err(SceneError::field(
                "settings.units",
                format!(
                    "must be \"relative\" or \"photometric\", got {}",
                    quoted(other)
                ),
            ));
        }
    };
    let default_wall = [note_wall_file()];
    let surface_files: &[SurfaceFile] = if file.surfaces.is_empty() {
        &default_wall
    } else {
        &file.surfaces
    };
    for (what, n) in [
        ("surface", surface_files.len()),
        ("occluder", file.occluders.len()),
        ("source", file.sources.len()),
    ] {
        if n > MAX_ITEMS {
            return Err(SceneError::field(
                what,
                format!("at most {MAX_ITEMS} of them, got {n}"),
            ));
        }
    }
    let surfaces = surface_files
        .iter()
        .enumerate()
        .map(|(i, s)| resolve_surface(i, s))
        .collect::<Result<Vec<_>, _>>()?;
    let total: usize = surfaces.iter().map(Surface::pixel_count).sum();
    if total > MAX_PIXELS_TOTAL {
        return Err(SceneError::field(
            "surface",
            format!("{total} pixels in all is more than the limit of {MAX_PIXELS_TOTAL}"),
        ));
    }
    unique_files(&surfaces)?;
    let occluders = file
        .occluders
        .iter()
        .enumerate()
        .map(|(i, o)| resolve_occluder(i, o))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, o) in occluders.iter().enumerate() {
        if let Some(j) = occluders[..i].iter().position(|p| p.label == o.label) {
            return Err(SceneError::field(
                format!("occluder[{i}].label"),
                format!(
                    "{} is also the label of occluder[{j}]; the results name occluders by label, so labels must be unique",
                    quoted(&o.label)
                ),
            ));
        }
    }
    if file.sources.is_empty() {
        return Err(SceneError::field(
            "source",
            "a scene needs at least one [[source]]",
        ));
    }
    let sources = file
        .sources
        .iter()
        .enumerate()
        .map(|(i, s)| resolve_source(i, s, units, &ctx))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, s) in sources.iter().enumerate() {
        if sources[..i].iter().any(|o| o.label == s.label) {
            return Err(SceneError::field(
                format!("source[{i}].label"),
                format!(
                    "{} is used by another source; labels must be unique",
                    quoted(&s.label)
                ),
            ));
        }
        let reach = s.emitter.bounding_radius_m();
        for o in &occluders {
            for sh in &o.shapes {
                if crate::occluder::distance_to_shape(sh, s.position_m) <= reach {
                    let what = if reach > 0.0 {
                        "reaches into"
                    } else {
                        "is inside"
                    };
                    return Err(SceneError::field(
                        format!("source[{i}].position_m"),
                        format!(
                            "source {} {what} occluder {}; move it out",
                            quoted(&s.label),
                            quoted(&o.label)
                        ),
                    ));
                }
            }
        }
        for surf in &surfaces {
            let d = surf.signed_distance_m(s.position_m).abs();
            if d <= 1.0e-6 {
                return Err(SceneError::field(
                    format!("source[{i}].position_m"),
                    format!(
                        "source {} lies on the plane of surface {}; a source must be off the receiving plane",
                        quoted(&s.label),
                        quoted(&surf.label),
                    ),
                ));
            }
            // (A panel facing the plane reaches across it by less than its
            // size: only its reach along the plane's normal counts.)
            let across = s.emitter.reach_along_m(surf.normal);
            if d <= across {
                return Err(SceneError::field(
                    format!("source[{i}].position_m"),
                    format!(
                        "the {} source {} reaches {} m from its centre towards surface {} and crosses its plane, {} m away; move it at least {} m from the plane or make it smaller",
                        s.type_name(),
                        quoted(&s.label),
                        num(across),
                        quoted(&surf.label),
                        num((d * 1.0e6).round() / 1.0e6),
                        num(across)
                    ),
                ));
            }
        }
    }
    let enabled = sources.iter().filter(|s| s.enabled).count();
    if total.saturating_mul(enabled) > MAX_LAYER_PIXELS {
        return Err(SceneError::field(
            "source",
            format!(
                "{total} pixels × {enabled} sources is more than the limit of {MAX_LAYER_PIXELS} per-source pixels; use fewer pixels or sources"
            ),
        ));
    }
    let solids: usize = occluders.iter().map(|o| o.shapes.len()).sum();
    let work: f64 = sources
        .iter()
        .filter(|s| s.enabled)
        .map(|s| total as f64 * s.emitter.subsources() as f64 * solids.max(1) as f64)
        .sum();
    if work > MAX_WORK {
        return Err(SceneError::field(
            "source",
            format!(
                "this scene needs about {work:.1e} occlusion tests, more than the limit of {MAX_WORK:.0e}; use fewer pixels, sub-sources or occluders"
            ),
        ));
    }
    let mut criteria = file.analysis.clone().unwrap_or_default();
    criteria
        .validate()
        .map_err(|(field, msg)| SceneError::field(format!("analysis.{field}"), msg))?;
    criteria.normalise();
    let name = label_of("name", file.name.as_ref(), || "scene".into())?;
    if let Some(n) = file
        .description
        .as_ref()
        .map(|d| d.chars().count())
        .filter(|&n| n > MAX_DESCRIPTION_CHARS)
    {
        return Err(SceneError::field(
            "description",
            format!("must have at most {MAX_DESCRIPTION_CHARS} characters, got {n}"),
        ));
    }
    let task_areas = super::task_area::resolve_all(&file.task_areas, &surfaces)?;
    // The audience view: cameras and the medium (crate::view).
    let medium = crate::view::resolve_medium(st.medium.as_ref())?;
    let cameras = crate::view::resolve_cameras(&file.cameras, &surfaces, &occluders)?;
    let transmittance = crate::view::resolve_transmittance(surface_files, &surfaces)?;
    crate::view::check_work(&cameras, medium.as_ref(), &sources, &surfaces, &occluders)?;
    // Keyframes and follows name items by their labels (crate::view::keyframe).
    crate::view::keyframe::Timeline::of(
        file,
        &sources.iter().map(|s| s.label.as_str()).collect::<Vec<_>>(),
        &occluders
            .iter()
            .map(|o| o.label.as_str())
            .collect::<Vec<_>>(),
    )?;
    Ok(Scene {
        name,
        description: file.description.clone().unwrap_or_default(),
        settings: Settings {
            epsilon_m2,
            units,
            exposure,
        },
        surfaces,
        occluders,
        sources,
        criteria,
        task_areas,
        cameras,
        medium,
        transmittance,
    })
}
