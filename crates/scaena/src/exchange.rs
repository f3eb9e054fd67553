//! # What the Lab's two engines share
//!
//! The Lab runs the library in two places: behind the server's HTTP API
//! (`scaena-server`) and in the page itself, compiled to WebAssembly
//! (`scaena-wasm`, for the offline file). Both answer the same questions
//! with the same words, so that a scene refused, imported, exported or
//! reported reads the same in the served page and in the offline file.
//! This module holds those answers once:
//!
//! - [`WireError`]: an error answer (`{ error, message, location, status }`);
//! - [`import`]: a scene file's text (TOML or JSON) → [`Imported`];
//! - [`scene_toml`]: a scene as a TOML scene file;
//! - [`report`]: the scene's figure (SVG, the same as `scaena render`
//!   writes) or a short report around it (Markdown, HTML);
//! - [`SurfaceFrame`]: where a surface's image is in the world (the fields
//!   every image answer carries);
//! - [`display_hex`]: the swatch colour of a linear colour.
//!
//! Like the rest of the library it does no I/O: text in, values and text out.

use crate::analysis::Analysis;
use crate::illuminance::Render;
use crate::scene::{
    FileLoader, NoFiles, Scene, SceneFile, Surface, parse_json, parse_toml, resolve_scene,
};
use crate::{Location, SceneError};
use serde::{Deserialize, Serialize};

/// Where an error is, on the wire: `{ "line", "column" }` in the request
/// text, `{ "field" }` for a scene field, or `null`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum WireLocation {
    Text { line: usize, column: usize },
    Field { field: String },
}

/// An error answer, as the API and the page's engine send it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct WireError {
    /// The whole sentence, as `scaena check` prints it
    /// (`source[0].intensity: ...`).
    pub error: String,
    /// The message without its location.
    pub message: String,
    pub location: Option<WireLocation>,
    /// The HTTP status of the answer (400, 404, 413, 500, 503).
    pub status: u16,
}

impl WireError {
    /// An error with no location.
    pub fn new(status: u16, message: impl Into<String>) -> WireError {
        let message = message.into();
        WireError {
            error: message.clone(),
            message,
            location: None,
            status,
        }
    }
    /// 400: the request is wrong.
    pub fn bad(message: impl Into<String>) -> WireError {
        WireError::new(400, message)
    }
    /// 500: the library could not answer (it should not happen).
    pub fn internal(message: impl Into<String>) -> WireError {
        WireError::new(500, message)
    }
    /// 413: more than the Lab renders, at `field` when one is to blame.
    pub fn too_large(field: Option<&str>, message: impl Into<String>) -> WireError {
        let message = message.into();
        WireError {
            error: field.map_or_else(|| message.clone(), |f| format!("{f}: {message}")),
            message,
            location: field.map(|f| WireLocation::Field {
                field: f.to_string(),
            }),
            status: 413,
        }
    }
    /// 400: a scene that cannot be parsed or validated, with its location
    /// and the command line's sentence.
    #[must_use]
    pub fn scene(e: &SceneError) -> WireError {
        let location = match &e.location {
            Location::Text { line, column } => WireLocation::Text {
                line: *line,
                column: *column,
            },
            Location::Field(f) => WireLocation::Field { field: f.clone() },
        };
        WireError {
            error: e.to_string(),
            message: e.message.clone(),
            location: Some(location),
            status: 400,
        }
    }
}

impl std::fmt::Display for WireError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.error)
    }
}

impl std::error::Error for WireError {}

/// A scene file as TOML text, with a header comment.
///
/// # Errors
/// If the TOML encoder refuses the scene (it should not).
pub fn scene_toml(file: &SceneFile) -> Result<String, WireError> {
    let body = toml::to_string_pretty(file)
        .map_err(|e| WireError::internal(format!("could not write TOML: {e}")))?;
    Ok(format!(
        "# SCAENA scene, exported from SCAENA Lab {}\n{body}",
        crate::VERSION
    ))
}

/// An imported scene file.
#[derive(Debug, Clone, Serialize)]
pub struct Imported {
    /// `json` or `toml`.
    pub format: &'static str,
    pub scene: SceneFile,
    /// Files the scene refers to (IES profiles by path), which the Lab does
    /// not read: the page asks for them. The scene is valid otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub missing_files: Vec<MissingFile>,
}

/// A file an imported scene refers to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MissingFile {
    /// `source[i].ies`.
    pub field: String,
    pub path: String,
}

/// A one-value IES profile (1 cd everywhere), standing in for the files a
/// scene refers to while the rest of it is validated.
pub const PLACEHOLDER_IES: &str =
    "IESNA:LM-63-2002\n[TEST] placeholder\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n";

/// Gives every file as [`PLACEHOLDER_IES`].
struct PlaceholderFiles;

impl FileLoader for PlaceholderFiles {
    fn load(&self, _path: &str) -> Result<String, String> {
        Ok(PLACEHOLDER_IES.to_string())
    }
}

/// A scene file's text → the scene, validated. The format is `format`
/// (`json` or `toml`) when given, else guessed from the first character.
/// A scene whose only problem is that it refers to IES files by path is
/// accepted, with the files it needs.
///
/// # Errors
/// An unknown format, an empty text, a scene that does not parse or
/// validate (with the library's message and location).
pub fn import(text: &str, format: Option<&str>) -> Result<Imported, WireError> {
    let format = match format {
        Some("json") => "json",
        Some("toml") => "toml",
        Some(other) => {
            return Err(WireError::bad(format!(
                "format={other}: allowed json or toml"
            )));
        }
        None if text.trim_start().starts_with('{') => "json",
        None => "toml",
    };
    if text.trim().is_empty() {
        return Err(WireError::bad("the file is empty"));
    }
    let file = if format == "json" {
        parse_json(text)
    } else {
        parse_toml(text)
    }
    .map_err(|e| WireError::scene(&e))?;
    let missing_files = check_import(&file)?;
    Ok(Imported {
        format,
        scene: file,
        missing_files,
    })
}

fn check_import(file: &SceneFile) -> Result<Vec<MissingFile>, WireError> {
    let error = match resolve_scene(file, &NoFiles) {
        Ok(_) => return Ok(Vec::new()),
        Err(e) => WireError::scene(&e),
    };
    let missing: Vec<MissingFile> = file
        .sources
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            s.ies.as_ref().map(|p| MissingFile {
                field: format!("source[{i}].ies"),
                path: p.clone(),
            })
        })
        .collect();
    if missing.is_empty() {
        return Err(error);
    }
    resolve_scene(file, &PlaceholderFiles).map_err(|e| WireError::scene(&e))?;
    Ok(missing)
}

/// What [`report`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    /// The scene's figure, as `scaena render` writes it.
    Svg,
    /// A short report (verdicts, per-surface table) with the figure.
    Markdown,
    /// The same report as one HTML file, the figure inline.
    Html,
}

impl ReportFormat {
    /// `svg`, `md` or `html`.
    ///
    /// # Errors
    /// Any other name, with the allowed ones.
    pub fn parse(name: &str) -> Result<ReportFormat, WireError> {
        match name {
            "svg" | "" => Ok(ReportFormat::Svg),
            "md" => Ok(ReportFormat::Markdown),
            "html" => Ok(ReportFormat::Html),
            other => Err(WireError::bad(format!(
                "format \"{other}\" is not known; allowed: svg, md, html"
            ))),
        }
    }

    /// The media type of the text.
    #[must_use]
    pub fn mime(self) -> &'static str {
        match self {
            ReportFormat::Svg => "image/svg+xml; charset=utf-8",
            ReportFormat::Markdown => "text/markdown; charset=utf-8",
            ReportFormat::Html => "text/html; charset=utf-8",
        }
    }
}

/// What the figure's images show, as a request says it (the `view` of the
/// engine's figure request, the query of `POST /api/figure`), in the words
/// of `scaena render`'s options: every field may be left out, and a
/// request without it gets the default figure.
///
/// ```json
/// { "mode": "false-colour", "source": 1, "range": "p99", "isolux": "auto" }
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureViewRequest {
    /// `tonemapped` (the default), `false-colour` or `visibility`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<String>,
    /// One light alone: its index in the scene's sources (the visibility
    /// view needs it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<usize>,
    /// Top of the false-colour scale: `max` (the default), `pNN` (a
    /// percentile) or a number (in the scene's illuminance unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<String>,
    /// `auto` (the default), `off`, or levels separated by commas.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub isolux: Option<String>,
}

impl FigureViewRequest {
    /// The view it asks for, checked against `scene`.
    ///
    /// # Errors
    /// 400, naming the field (`view.mode`, …) and what is allowed.
    pub fn resolve(&self, scene: &Scene) -> Result<crate::figures::FigureView, WireError> {
        use crate::figures::{FigureMode, FigureView, Isolux, ScaleRange};
        let field = |name: &str, e: String| WireError::bad(format!("view.{name}: {e}"));
        let view = FigureView {
            mode: self
                .mode
                .as_deref()
                .map_or(Ok(FigureMode::Tonemapped), FigureMode::parse)
                .map_err(|e| field("mode", e))?,
            source: self.source,
            range: self
                .range
                .as_deref()
                .map_or(Ok(ScaleRange::Max), ScaleRange::parse)
                .map_err(|e| field("range", e))?,
            isolux: self
                .isolux
                .as_deref()
                .map_or(Ok(Isolux::Auto), Isolux::parse)
                .map_err(|e| field("isolux", e))?,
        };
        view.check(scene)
            .map_err(|e| WireError::bad(format!("view: {e}")))?;
        Ok(view)
    }

    /// The format and the view from a query string
    /// (`format=svg&mode=false-colour&source=1&range=p99&isolux=50,100`),
    /// every key optional.
    ///
    /// # Errors
    /// 400 for a key that is not known, a bad format or source.
    pub fn from_query(q: &str) -> Result<(ReportFormat, FigureViewRequest), WireError> {
        let mut format = ReportFormat::Svg;
        let mut view = FigureViewRequest::default();
        for pair in q.split('&').filter(|p| !p.is_empty()) {
            let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
            // Commas may come percent-encoded.
            let v = v.replace("%2C", ",").replace("%2c", ",");
            match k {
                "format" => format = ReportFormat::parse(&v)?,
                "mode" => view.mode = Some(v),
                "source" => {
                    view.source = Some(v.parse().map_err(|_| {
                        WireError::bad(format!("source={v}: the index of a source (0, 1, …)"))
                    })?);
                }
                "range" => view.range = Some(v),
                "isolux" => view.isolux = Some(v),
                other => {
                    return Err(WireError::bad(format!(
                        "query \"{other}\" is not understood; allowed: format, mode, source, range, isolux"
                    )));
                }
            }
        }
        Ok((format, view))
    }
}

/// The scene's figure (the library's `figures`, the same SVG as `scaena
/// render` writes), or a short report around it (Markdown, or one HTML
/// file with the figure inline), from the library's report blocks.
#[must_use]
pub fn report(scene: &Scene, render: &Render, analysis: &Analysis, format: ReportFormat) -> String {
    report_in_view(
        scene,
        render,
        analysis,
        format,
        &crate::figures::FigureView::default(),
    )
}

/// [`report`] with the figure's images in `view`
/// ([`crate::figures::scene_figure_in_view`]): what the Lab shows.
#[must_use]
pub fn report_in_view(
    scene: &Scene,
    render: &Render,
    analysis: &Analysis,
    format: ReportFormat,
    view: &crate::figures::FigureView,
) -> String {
    use crate::figures::fmt_num;
    use crate::report::doc::{Block, to_html, to_markdown};
    let svg = crate::figures::scene_figure_in_view(scene, render, analysis, &scene.name, &[], view);
    if format == ReportFormat::Svg {
        return svg;
    }
    let v = &analysis.verdict;
    let verdict = |x: &crate::analysis::verdict::Verdict| {
        if x.paths.is_empty() {
            format!("M1 {} (no rule fired)", x.m1)
        } else {
            format!("M1 {} by {}", x.m1, x.paths.join(", ").replace('_', " "))
        }
    };
    let mut blocks = vec![
        Block::Heading(1, format!("SCAENA — {}", scene.name)),
        Block::Para(scene.description.clone()),
        Block::List(vec![
            format!("Physical criteria: {}.", verdict(&v.physical)),
            format!(
                "note-v0.1 (the note's rules as written): {}.",
                verdict(&v.note_v0_1)
            ),
        ]),
    ];
    for sa in &analysis.surfaces {
        let rows = sa
            .sources
            .iter()
            .map(|x| {
                vec![
                    x.label.clone(),
                    format!("{:.1} %", x.share_of_light * 100.0),
                    x.shadow_regions.len().to_string(),
                    fmt_num(x.shadow_area_m2),
                ]
            })
            .collect();
        blocks.push(Block::Heading(2, format!("Surface “{}”", sa.surface)));
        blocks.push(Block::Para(format!(
            "E min / avg / max: {} / {} / {} {}; {} shadow region(s).",
            fmt_num(sa.illuminance.min),
            fmt_num(sa.illuminance.avg),
            fmt_num(sa.illuminance.max),
            sa.illuminance_unit,
            sa.shadows.shadow_count
        )));
        blocks.push(Block::Table {
            head: ["Light", "Share of light", "Shadow regions", "Shadow (m²)"]
                .map(String::from)
                .to_vec(),
            rows,
        });
    }
    blocks.push(Block::Figure {
        file: format!("{}.svg", scene.name),
        caption: "The figure of the scene (as scaena render writes it).".into(),
        svg,
    });
    if format == ReportFormat::Markdown {
        to_markdown(&blocks)
    } else {
        to_html(&format!("SCAENA — {}", scene.name), &blocks)
    }
}

/// Where a surface's image lies in the world: the fields every image
/// answer of the Lab carries for a surface (flattened into it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceFrame<'a> {
    pub index: usize,
    pub label: &'a str,
    pub nx: usize,
    pub ny: usize,
    pub width_m: f64,
    pub height_m: f64,
    pub centre_m: [f64; 3],
    pub normal: [f64; 3],
    pub u: [f64; 3],
    pub v: [f64; 3],
}

impl<'a> SurfaceFrame<'a> {
    /// The frame of surface `index`, `s`.
    #[must_use]
    pub fn of(index: usize, s: &'a Surface) -> SurfaceFrame<'a> {
        SurfaceFrame {
            index,
            label: &s.label,
            nx: s.nx,
            ny: s.ny,
            width_m: s.width_m,
            height_m: s.height_m,
            centre_m: s.centre_m.to_array(),
            normal: s.normal.to_array(),
            u: s.u.to_array(),
            v: s.v.to_array(),
        }
    }
}

/// `#rrggbb` of a linear colour normalised to its largest channel (the
/// swatch of a colour or gel).
#[must_use]
pub fn display_hex(c: [f64; 3]) -> String {
    let m = c.iter().copied().fold(0.0, f64::max);
    let byte = |x: f64| {
        let v = if m > 0.0 { x / m } else { 0.0 };
        (crate::colour::srgb_encode(v) * 255.0)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    format!("#{:02x}{:02x}{:02x}", byte(c[0]), byte(c[1]), byte(c[2]))
}

/// A built-in scene, as the Lab lists it.
#[derive(Debug, Clone, Serialize)]
pub struct PresetOut {
    pub name: &'static str,
    pub summary: &'static str,
    pub scene: SceneFile,
}

/// A preset as a scene file.
///
/// # Errors
/// If the built-in text does not parse (a test keeps them valid).
pub fn preset_out(p: &'static crate::presets::Preset) -> Result<PresetOut, WireError> {
    let scene =
        parse_toml(p.toml).map_err(|e| WireError::internal(format!("preset {}: {e}", p.name)))?;
    Ok(PresetOut {
        name: p.name,
        summary: p.summary,
        scene,
    })
}

/// Every built-in scene, in the library's order.
///
/// # Errors
/// As [`preset_out`].
pub fn presets_out() -> Result<Vec<PresetOut>, WireError> {
    crate::presets::PRESETS.iter().map(preset_out).collect()
}

/// A gel of the library, as the Lab lists it.
#[derive(Debug, Clone, Serialize)]
pub struct GelOut {
    pub name: &'static str,
    pub description: &'static str,
    /// Linear sRGB transmission per channel, each in [0, 1].
    pub transmission: [f64; 3],
    /// Rec. 709 luminance of the transmission (for a D65-white source).
    pub luminous_transmission: f64,
}

/// The library's named gels, in its order.
#[must_use]
pub fn gels_out() -> Vec<GelOut> {
    crate::colour::gel::gels()
        .iter()
        .map(|g| GelOut {
            name: g.name,
            description: g.description,
            transmission: g.transmission,
            luminous_transmission: g.luminous_transmission(),
        })
        .collect()
}

/// A named colour, as the Lab lists it.
#[derive(Debug, Clone, Serialize)]
pub struct NamedColourOut {
    pub name: &'static str,
    /// Linear sRGB, as the library resolves the name.
    pub linear_rgb: [f64; 3],
    /// Rec. 709 luminance of `linear_rgb`.
    pub luminance: f64,
    /// The colour normalised to its largest channel, sRGB-encoded (for
    /// swatches); black for black.
    pub display_hex: String,
}

/// The colour names of scene files and the range of colour temperatures.
#[derive(Debug, Clone, Serialize)]
pub struct ColoursOut {
    pub named: Vec<NamedColourOut>,
    /// Colour temperatures `colour = { cct_k = … }` accepts, kelvin.
    pub cct_k_range: [f64; 2],
}

/// The colour names and temperatures scene files accept.
#[must_use]
pub fn colours_out() -> ColoursOut {
    let named = crate::colour::named::COLOUR_NAMES
        .iter()
        .filter_map(|&name| {
            crate::colour::named::parse_colour_name(name).map(|c| NamedColourOut {
                name,
                linear_rgb: c,
                luminance: crate::colour::luminance(c),
                display_hex: display_hex(c),
            })
        })
        .collect();
    ColoursOut {
        named,
        cct_k_range: [crate::colour::MIN_CCT_K, crate::colour::MAX_CCT_K],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_placeholder_profile_is_valid() {
        assert!(crate::photometry::ies::parse_ies(PLACEHOLDER_IES).is_ok());
    }

    #[test]
    fn a_scene_with_ies_paths_imports_with_the_files_it_needs() {
        let text = include_str!("../../../scenes/ies_wash.toml");
        let i = import(text, None).expect("imports");
        assert_eq!(i.format, "toml");
        assert_eq!(
            i.missing_files,
            vec![MissingFile {
                field: "source[0].ies".into(),
                path: "ies/asymmetric_wash.ies".into()
            }]
        );
        // Another problem is still an error.
        let mut bad = i.scene.clone();
        bad.sources[0].intensity = Some(3.0);
        assert!(check_import(&bad).is_err());
    }

    #[test]
    fn bad_formats_and_empty_files_are_refused_with_what_is_allowed() {
        assert!(
            import("x", Some("yaml"))
                .expect_err("refused")
                .error
                .contains("allowed json or toml")
        );
        assert_eq!(import("  ", None).expect_err("refused").status, 400);
        assert!(
            ReportFormat::parse("pdf")
                .expect_err("refused")
                .error
                .contains("svg, md, html")
        );
    }

    #[test]
    fn the_report_holds_the_figure_and_the_verdicts() {
        let p = crate::presets::PRESETS
            .iter()
            .find(|p| p.name == "note-b")
            .expect("note-b");
        let mut file = parse_toml(p.toml).expect("preset");
        for s in &mut file.surfaces {
            s.resolution = [40, 20];
        }
        let scene = resolve_scene(&file, &NoFiles).expect("valid");
        let r = crate::illuminance::render(&scene, crate::illuminance::Method::Fast, &|_| {});
        let a = crate::analysis::analyse(&scene, &r);
        let svg = report(&scene, &r, &a, ReportFormat::Svg);
        assert!(
            svg.starts_with("<svg") || svg.starts_with("<?xml"),
            "{}",
            &svg[..40]
        );
        let md = report(&scene, &r, &a, ReportFormat::Markdown);
        assert!(md.contains("Physical criteria: M1"), "{md}");
        let html = report(&scene, &r, &a, ReportFormat::Html);
        assert!(
            html.contains("<svg"),
            "the HTML report has the figure inline"
        );
    }
}
