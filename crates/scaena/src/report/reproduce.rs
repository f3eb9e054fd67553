//! `scaena reproduce`: the note's three scenarios, its Result table next to
//! SCAENA's, and for every cell that differs, the reason — derived from the
//! geometry and the physics of each run, not written by hand.

use super::doc::{Block, to_html, to_markdown};
use super::results::{Results, results};
use crate::analysis::{SurfaceAnalysis, analyse, geometry::Relation};
use crate::illuminance::{Method, render};
use crate::scene::Scene;
use serde::Serialize;

/// Name of the results file, as in the note.
pub const RESULTS_FILE: &str = "buehnenlicht_results.json";

/// One row of the note's Result table (§10), as printed.
#[derive(Debug, Clone, Serialize)]
pub struct NoteRow {
    pub scenario: &'static str,
    pub preset: &'static str,
    pub figure: &'static str,
    pub sources: usize,
    /// The "Shadows" cell as printed.
    pub shadows: &'static str,
    pub shadow_count: usize,
    pub penumbra: bool,
    pub colour_mixing: bool,
    /// The "M1" cell as printed.
    pub m1: &'static str,
    /// The contrast ratio of the note's text (no definition given).
    pub contrast: f64,
}

/// The note's Result table.
pub const NOTE_TABLE: [NoteRow; 3] = [
    NoteRow {
        scenario: "A",
        preset: "note-a",
        figure: "buehnenlicht_A_single.svg",
        sources: 1,
        shadows: "1",
        shadow_count: 1,
        penumbra: false,
        colour_mixing: false,
        m1: "supported",
        contrast: 14.2,
    },
    NoteRow {
        scenario: "B",
        preset: "note-b",
        figure: "buehnenlicht_B_3point.svg",
        sources: 3,
        shadows: "3",
        shadow_count: 3,
        penumbra: true,
        colour_mixing: false,
        m1: "refuted (penumbra + source count)",
        contrast: 8.7,
    },
    NoteRow {
        scenario: "C",
        preset: "note-c",
        figure: "buehnenlicht_C_RGB.svg",
        sources: 3,
        shadows: "0 (overlap)",
        shadow_count: 0,
        penumbra: false,
        colour_mixing: true,
        m1: "refuted (colour mixing)",
        contrast: 2.03,
    },
];

/// SCAENA's row for one scenario under one criteria set.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ScaenaRow {
    pub sources: usize,
    pub shadow_count: usize,
    pub penumbra: bool,
    pub colour_mixing: bool,
    pub m1: String,
    pub paths: Vec<String>,
    /// The rule behind each path, in words ("the note's rule 'shadow
    /// count ≥ 1' fired ...").
    pub rules: Vec<String>,
}

/// One cell of the comparison.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Difference {
    pub scenario: String,
    pub quantity: String,
    pub note: String,
    pub physical: String,
    #[serde(rename = "note-v0.1")]
    pub note_v0_1: String,
    /// Whether SCAENA's physical value differs from the note's.
    pub differs: bool,
    /// Whether the note's own rules, applied as written (note-v0.1),
    /// differ from the note's table.
    pub note_rules_differ: bool,
    /// The reason in one short sentence (the table's "why" cell).
    pub why_short: String,
    /// The whole derivation (folded below the table in the report).
    pub why: String,
}

/// The reproduction of one scenario.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub note: NoteRow,
    pub physical: ScaenaRow,
    #[serde(rename = "note-v0.1")]
    pub note_v0_1: ScaenaRow,
    pub results: Results,
}

/// The whole results file.
#[derive(Debug, Clone, Serialize)]
pub struct ReproductionResults {
    pub schema: &'static str,
    pub scaena_version: &'static str,
    pub scenarios: Vec<Scenario>,
    pub comparison: Vec<Difference>,
}

/// Everything `scaena reproduce` writes.
#[derive(Debug, Clone)]
pub struct Reproduction {
    pub results_json: String,
    /// (file name, SVG).
    pub figures: Vec<(String, String)>,
    pub report_md: String,
    pub report_html: String,
    /// A few lines for the terminal.
    pub summary: Vec<String>,
    pub data: ReproductionResults,
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn row_of(scene: &Scene, v: &crate::analysis::verdict::Verdict, note: bool) -> ScaenaRow {
    ScaenaRow {
        rules: super::rules_fired(&scene.criteria, note, v),
        sources: scene.enabled_sources().count(),
        shadow_count: v.shadow_count,
        penumbra: v.penumbra,
        colour_mixing: v.colour_mixing,
        m1: v.m1.clone(),
        paths: v.paths.clone(),
    }
}

fn m1_text(r: &ScaenaRow) -> String {
    if r.rules.is_empty() {
        format!("{}: no rule fired", r.m1)
    } else {
        format!("{}: {}", r.m1, r.rules.join("; "))
    }
}

/// A cell that differs from the note: "note 3 → SCAENA 2".
fn arrow(note: &str, scaena: &str) -> String {
    format!("note {note} → SCAENA {scaena}")
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("unbounded".into(), |v| format!("{v:.2}"))
}

/// Per-source statement of where its shadow falls and why.
fn shadow_reasons(scene: &Scene, sa: &SurfaceAnalysis) -> Vec<String> {
    let mut out = Vec::new();
    for s in &sa.sources {
        let geo: Vec<&crate::analysis::geometry::ShadowGeometry> =
            sa.geometry.iter().filter(|g| g.source == s.label).collect();
        let n = s.shadow_regions.len();
        let mut line = if n > 0 {
            format!(
                "**{}** casts {n} shadow region(s) on the window, {:.2} m² in all.",
                s.label, s.shadow_area_m2
            )
        } else if s.shadow_area_m2 > 0.0 {
            format!(
                "**{}** casts only {:.3} m² of shadow on the window, below the {:.3} m² a region needs.",
                s.label, s.shadow_area_m2, scene.criteria.min_region_area_m2
            )
        } else {
            format!("**{}** casts no shadow on the window.", s.label)
        };
        for g in geo {
            line.push(' ');
            line.push_str(&g.explanation);
            let surface = scene.surfaces.iter().find(|x| x.label == sa.surface);
            if let (Some(fp), Some(surface)) = (g.footprint_uv_m, surface) {
                let bottom_world = surface.from_uv(0.0, fp[2]).y;
                if g.relation != Relation::NotBetween && surface.v.y > 0.9 && bottom_world < 0.0 {
                    line.push_str(" Below y = 0 that shadow is cut off by the stage floor, which the note does not model (the preset `note-a-floor` shows it on the floor).");
                }
            }
        }
        out.push(line);
    }
    out
}

/// Where a shadow's side edge lies, in words: towards the world axis
/// nearest −u (`low`) or +u, and on which side of the figures, which show
/// a surface from its lit side (right = v × normal).
fn edge_place(surface: &crate::scene::Surface, low: bool) -> String {
    let toward = if low { -surface.u } else { surface.u };
    let axes = [("x", toward.x), ("y", toward.y), ("z", toward.z)];
    let (name, c) = axes
        .iter()
        .copied()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or(("x", 1.0));
    let sign = if c < 0.0 { "−" } else { "+" };
    let right = surface.v.cross(surface.normal);
    let hand = if toward.dot(right) > 0.0 {
        "right"
    } else {
        "left"
    };
    format!(
        "towards {sign}{name}: the {hand}-hand edge in the figures, which show the surface from its lit side"
    )
}

fn penumbra_reason(sa: &SurfaceAnalysis, scene: &Scene) -> String {
    let mut parts = Vec::new();
    for s in &sa.sources {
        match &s.penumbra_width {
            Some(p) => {
                parts.push(format!(
                    "{}: soft source s = {:.2} m, d_occluder = {:.2} m, d_wall = {:.2} m; similar triangles w = s (d_wall − d_occluder)/d_occluder = {:.2} m across the ray, up to {:.2} m on the oblique wall; the part with {} < v < {} is {:.0} % of that for a disc, {:.2}–{:.2} m; measured mean width of that band {:.2} m ({:.2} m² of penumbra).",
                    s.label, p.source_size_m, p.d_occluder_m, p.d_surface_m, p.predicted_perpendicular_m, p.predicted_on_surface_max_m, scene.criteria.umbra_visibility, scene.criteria.penumbra_visibility, p.band_fraction * 100.0, p.predicted_band_m[0], p.predicted_band_m[1], p.measured_mean_m, s.penumbra_area_m2
                ));
                let surface = scene.surfaces.iter().find(|x| x.label == sa.surface);
                let pitch = sa.pixel_pitch_m[0];
                let source = &scene.sources[s.source_index];
                let steps = if source.sampling == crate::scene::Sampling::Note {
                    format!(
                        "; with {} sub-sources v rises in steps, so the band's ends fall between them",
                        source.emitter.subsources()
                    )
                } else {
                    String::new()
                };
                for e in &p.edges {
                    let measured = e.measured_band_m.map_or(
                        "it runs off the window or into another shadow, so it is not measured"
                            .to_string(),
                        |m| format!("measured {m:.2} m (the pixels are {pitch:.3} m apart{steps})"),
                    );
                    let place = surface.map_or(String::new(), |sf| {
                        format!(" ({})", edge_place(sf, e.side == "u_min"))
                    });
                    let end = e.near_end_m.map_or(String::new(), |gap| {
                        format!(
                            " The ray passes the {} only {gap:.3} m from an end (a cylinder's cap), closer than its lines of sight to the source spread there, so part of the source is seen past that end and the band comes out narrower than similar triangles for a long edge say.",
                            e.occluder
                        )
                    });
                    parts.push(format!(
                        "{} edge at x = {:.2} m, y = {:.2} m{place}: along its own ray d_occluder = {:.2} m, d_wall = {:.2} m, so w = s (d_wall − d_occluder)/d_occluder = {:.2} m across the ray, with s = {:.2} m the source's width square to the plane that grazes the {}; the oblique wall stretches that to {:.2} m along the row, and the band {} < v < {} is {:.2} m of it; {measured}.{end}",
                        s.label, e.at_m[0], e.at_m[1], e.d_occluder_m, e.d_surface_m, e.predicted_across_m, e.source_extent_m, e.occluder, e.predicted_on_surface_m, scene.criteria.umbra_visibility, scene.criteria.penumbra_visibility, e.predicted_band_m
                    ));
                }
            }
            None if scene.sources[s.source_index].emitter == crate::scene::Emitter::Point => parts
                .push(format!(
                    "{}: a point source, so v is 0 or 1 and there is no penumbra.",
                    s.label
                )),
            None => parts.push(format!(
                "{}: extended, but casts no shadow region on the window, so no penumbra there.",
                s.label
            )),
        }
    }
    let nm = &sa.note_v0_1;
    let (pitch, _) = (sa.pixel_pitch_m[0], sa.pixel_pitch_m[1]);
    parts.push(format!(
        "The note's rule looks at the per-pixel gradient of the tonemapped luminance: {:.2} % of the pixels lie in the band [{}, {}] (largest gradient {:.3} per pixel), against the {:.0} % it requires.",
        nm.gradient_band_fraction * 100.0,
        scene.criteria.note_gradient_low,
        scene.criteria.note_gradient_high,
        nm.max_gradient,
        scene.criteria.note_penumbra_fraction * 100.0
    ));
    let widest = sa
        .sources
        .iter()
        .filter_map(|s| s.penumbra_width.as_ref())
        .map(|p| p.measured_mean_m)
        .fold(0.0, f64::max);
    if widest > 0.0 && !nm.penumbra_detected {
        parts.push(format!(
            "A penumbra {widest:.2} m wide spreads the brightness step over about {:.0} pixels of {pitch:.3} m, so the gradient per pixel stays small: the rule misses exactly the soft edges it is meant to find, while a hard edge (a step over one pixel) lands in its band.",
            widest / pitch
        ));
    }
    parts.join(" ")
}

fn mixing_reason(sa: &SurfaceAnalysis, scene: &Scene) -> String {
    let mx = &sa.colour_mixing;
    let colours: Vec<String> = sa
        .sources
        .iter()
        .map(|s| {
            format!(
                "{} = {}",
                s.label, scene.sources[s.source_index].colour_description
            )
        })
        .collect();
    let mut s = format!("Source colours: {}.", colours.join(", "));
    if mx.detected {
        let zones: Vec<String> = mx
            .zones
            .iter()
            .take(6)
            .map(|z| {
                let only_mean = z.colour_range_names[0] != z.colour_range_names[1];
                format!(
                    "{} → {} {} on {:.2} m², {}from {} {} to {} {}",
                    z.sources.join(" + "),
                    z.hue_name,
                    z.mean_colour,
                    z.area_m2,
                    if only_mean {
                        format!("{} only on average: the colours run ", z.hue_name)
                    } else {
                        "its colours running ".to_string()
                    },
                    z.colour_range_names[0],
                    z.colour_range[0],
                    z.colour_range_names[1],
                    z.colour_range[1]
                )
            })
            .collect();
        s.push_str(&format!(" Light of different chromaticity from two or more sources meets on {:.2} m² of the window (zones: {}).", mx.mixing_area_m2, zones.join("; ")));
        if mx.zones.len() == 1 && mx.zones[0].sources.len() == sa.sources.len() {
            s.push_str(" Every pixel gets all sources: the complementary colours the note expects where one source is missing (yellow, magenta, cyan) would be in the shadows, and no shadow reaches the window.");
        }
    } else {
        s.push_str(" No two sources of different chromaticity meet, so there is no additive colour mixing.");
    }
    let nm = &sa.note_v0_1;
    if nm.mixing_detected && !mx.detected {
        s.push_str(&format!(
            " The note's rule (all three tonemapped channels ≥ {} on more than {} pixels) counts {} pixels: warm-white light has all three channels, so the rule detects white light, not mixing.",
            scene.criteria.note_mixing_channel_min, scene.criteria.note_mixing_min_pixels, nm.mixing_pixels
        ));
    }
    s
}

fn contrast_reason(note: f64, sa: &SurfaceAnalysis) -> (String, bool) {
    let c = &sa.contrast;
    let named = [
        ("tonemapped max/min", c.tonemapped_max_over_min),
        ("Emax/Emin", c.max_over_min),
        ("lit/shadow", c.lit_over_shadow),
        ("lit Emax/Emin", c.lit_max_over_min),
        ("Michelson (tonemapped)", c.michelson_tonemapped),
    ];
    let close: Vec<&str> = named
        .iter()
        .filter(|(_, v)| v.is_some_and(|v| (v - note).abs() <= 0.05 * note))
        .map(|(n, _)| *n)
        .collect();
    let no_shadow = sa.shadows.union_area_m2 <= 0.0;
    let list: Vec<String> = named
        .iter()
        .map(|(n, v)| {
            if no_shadow && n.starts_with("lit") {
                format!("{n} — (no shadow on the window)")
            } else {
                format!("{n} {}", fmt_opt(*v))
            }
        })
        .collect();
    let mut s = format!(
        "The note gives no definition of its contrast ratio. SCAENA reports named ratios: {}; U0 = Emin/Eavg {}.",
        list.join(", "),
        fmt_opt(c.uniformity_u0)
    );
    if close.is_empty() {
        s.push_str(&format!(" None is within the note's ε = 5 % of {note}."));
    } else {
        s.push_str(&format!(
            " Within ε = 5 % of the note's {note}: {}.",
            close.join(", ")
        ));
    }
    if c.max_over_min.is_none() {
        s.push_str(" The umbra here is black (no ambient light and no inter-reflection, which the note leaves to K5 radiosity), so every ratio with the umbra in its denominator is unbounded.");
    }
    (s, close.is_empty())
}

fn m1_reason(note: &NoteRow, phys: &ScaenaRow, nv: &ScaenaRow, sa: &SurfaceAnalysis) -> String {
    let mut s = format!("Physical rules: M1 {}.", m1_text(phys));
    if nv.paths.iter().any(|p| p == "multiple_shadows") && nv.shadow_count == 1 {
        s.push_str(" The note's §6 criterion read literally (shadow count ≥ 1) refutes M1 with a single shadow — which M1 itself predicts; the note means more than one shadow, i.e. shadows from several sources.");
    }
    if nv.colour_mixing && !phys.colour_mixing {
        s.push_str(" The note's colour rule fires on white light (see colour mixing).");
    }
    if note.m1.contains("source count") && !phys.paths.iter().any(|p| p == "multiple_shadows") {
        s.push_str(" The note's \"source count\" path is not an observation of the image; SCAENA counts shadows from distinct sources instead.");
    } else if note.m1.contains("source count") {
        s.push_str(&format!(" The note's \"source count\" path corresponds to SCAENA's multiple-shadows path: shadows from {} distinct sources ({}).", sa.shadows.sources_casting_shadows.len(), sa.shadows.sources_casting_shadows.join(", ")));
    }
    s
}

fn compare(
    note: &NoteRow,
    phys: &ScaenaRow,
    nv: &ScaenaRow,
    scene: &Scene,
    sa: &SurfaceAnalysis,
) -> Vec<Difference> {
    let mut d = Vec::new();
    let sc = note.scenario.to_string();
    let mut push = |q: &str,
                    n: String,
                    p: String,
                    v: String,
                    differs: bool,
                    why_short: String,
                    why: String| {
        let note_rules_differ = match q {
            "contrast" => false,
            "M1" => !v.starts_with(n.split(' ').next().unwrap_or("")),
            "shadows" => n.split(' ').next() != Some(v.as_str()),
            _ => n != v,
        };
        d.push(Difference {
            scenario: sc.clone(),
            quantity: q.into(),
            note: n,
            physical: p,
            note_v0_1: v,
            differs,
            note_rules_differ,
            why_short,
            why,
        });
    };
    push(
        "sources",
        note.sources.to_string(),
        phys.sources.to_string(),
        nv.sources.to_string(),
        note.sources != phys.sources,
        "The same sources as the note's §4 table.".into(),
        "The sources are those of the note's §4 table.".into(),
    );
    let mut why = shadow_reasons(scene, sa).join(" ");
    if note.shadows.contains("overlap") && phys.shadow_count == 0 {
        why.push_str(" The count agrees with the note's, but not its reason: the shadows do not overlap on the wall — none reaches the window at all.");
    }
    why.push_str(&format!(
        " (note-v0.1 counts connected regions of ≥ {} pixels of the union of all shadows.)",
        scene.criteria.note_min_region_pixels
    ));
    let short = if sa.shadows.sources_casting_shadows.is_empty() {
        "No shadow region reaches the window.".to_string()
    } else {
        format!(
            "{} region(s), cast by {}.",
            phys.shadow_count,
            sa.shadows.sources_casting_shadows.join(", ")
        )
    };
    push(
        "shadows",
        note.shadows.into(),
        phys.shadow_count.to_string(),
        nv.shadow_count.to_string(),
        note.shadow_count != phys.shadow_count,
        short,
        why,
    );
    let widths: Vec<String> = sa
        .sources
        .iter()
        .filter_map(|s| {
            s.penumbra_width.as_ref().map(|p| {
                format!(
                    "{} {:.2} m wide (similar triangles {:.2}–{:.2} m)",
                    s.label, p.measured_mean_m, p.predicted_band_m[0], p.predicted_band_m[1]
                )
            })
        })
        .collect();
    let short = if widths.is_empty() {
        "No extended source casts a shadow region here.".to_string()
    } else {
        format!("Penumbra: {}.", widths.join("; "))
    };
    push(
        "penumbra",
        yes(note.penumbra).into(),
        yes(phys.penumbra).into(),
        yes(nv.penumbra).into(),
        note.penumbra != phys.penumbra,
        short,
        penumbra_reason(sa, scene),
    );
    push(
        "colour mixing",
        yes(note.colour_mixing).into(),
        yes(phys.colour_mixing).into(),
        yes(nv.colour_mixing).into(),
        note.colour_mixing != phys.colour_mixing,
        if sa.colour_mixing.detected {
            format!(
                "Light of different colours meets on {:.2} m².",
                sa.colour_mixing.mixing_area_m2
            )
        } else if nv.colour_mixing {
            "No two colours meet; the note's rule fires on white light.".to_string()
        } else {
            "No two sources of different colour meet.".to_string()
        },
        mixing_reason(sa, scene),
    );
    let note_m1 = if note.m1.starts_with("supported") {
        "supported"
    } else {
        "refuted"
    };
    push(
        "M1",
        note.m1.into(),
        m1_text(phys),
        m1_text(nv),
        note_m1 != phys.m1,
        if phys.rules.is_empty() {
            "No physical rule fired.".to_string()
        } else {
            format!("{}.", phys.rules.join("; "))
        },
        m1_reason(note, phys, nv, sa),
    );
    let (why, differs) = contrast_reason(note.contrast, sa);
    push(
        "contrast",
        format!("{}", note.contrast),
        format!(
            "tonemapped max/min {}",
            fmt_opt(sa.contrast.tonemapped_max_over_min)
        ),
        "—".into(),
        differs,
        "The note does not define its ratio; none of SCAENA's named ratios matches it.".into(),
        why,
    );
    if let Some(last) = d.last_mut().filter(|l| !l.differs) {
        last.why_short =
            "The note does not define its ratio; one of SCAENA's named ratios matches it.".into();
    }
    d
}

fn decisions() -> Vec<String> {
    vec![
        "Wall: plane z = 5 m facing −z; window x ∈ (−3, 3), y ∈ (0, 3) m at 100 × 50 pixel centres (0.06 m square pixels); row 0 is the top (largest y), column 0 the smallest x.".into(),
        "Person: closed cylinder r = 0.25 m from the floor to 1.80 m, plus a head sphere r = 0.12 m centred at y = 1.70 m, at (0, 0, 2.5); the occluder is their union; segment tests are exact.".into(),
        "\"Soft 0.3 m\" is the soft box's **diameter** (`diameter_m`).".into(),
        "The soft box is a disc perpendicular to the line from its centre to each receiving point (it looks like a uniformly bright sphere); shading uses the centre, visibility the mean over sub-sources (note M2). A fixed-orientation panel is a separate source type.".into(),
        "Sub-sources: a sunflower (Fibonacci) pattern of N points, N = 16 as in the note (the note's scenes give `subsources = 16`), configurable; convergence is tested. A soft source that gives no `subsources` (or `sampling = \"converged\"`) gets SCAENA's converged disc instead: the visible fraction of the disc, within 0.1 %.".into(),
        "M4 is implemented with Lambert's cos θ in the numerator: E = v I cos θ / (r² + ε) per channel. The printed division by cos θ is a typo.".into(),
        "ε = 1e-4 m² (1 cm²) in r² + ε, a scene setting (`settings.epsilon_m2`).".into(),
        "Warm white = a black body at 3200 K (tungsten), Planck's law × the CIE 1931 observer → linear sRGB, luminance 1. Scenario B's lamps are warm white too (the note gives no colours and predicts no mixing); C uses the linear-sRGB primaries.".into(),
        "Reinhard x/(1+x) per channel after the exposure factor, for display and for the note-v0.1 rules; the physical rules use linear visibility and illuminance.".into(),
        "Shadow of source k: pixels it lights (≥ 1 % of its maximum there) with visibility v_k < 0.5; umbra v_k ≤ 0.02; penumbra 0.02 < v_k < 0.98; regions 4-connected (as scipy.ndimage.label) of ≥ 0.108 m² (the note's 30 pixels at its pitch).".into(),
        "Penumbra detected when a source's mean penumbra width (area / edge length) is ≥ 0.01 m; compared with similar triangles w = s (d_wall − d_occluder)/d_occluder.".into(),
        "Colour mixing: pixels where ≥ 2 sources of different chromaticity each bring ≥ 10 % of the light, on ≥ 0.108 m².".into(),
        "M1 falls by multiple shadows when shadows come from ≥ 2 different sources (the note's \"shadow count ≥ 1\" read as intended); `note-v0.1` applies the literal rule.".into(),
        "Contrast: named ratios (tonemapped max/min, Emax/Emin, lit/shadow, U0 = Emin/Eavg, Michelson); unbounded ratios are null.".into(),
    ]
}

/// Run the three scenarios and build every output.
///
/// # Errors
/// Only if a shipped preset failed to load.
pub fn reproduce() -> Result<Reproduction, crate::SceneError> {
    let mut scenarios = Vec::new();
    let mut figures = Vec::new();
    let mut comparison = Vec::new();
    let mut per_scenario_blocks = Vec::new();
    let mut scenes = Vec::new();
    for note in NOTE_TABLE {
        let preset = crate::presets::find(note.preset).ok_or_else(|| {
            crate::SceneError::field("preset", format!("{} missing", note.preset))
        })?;
        let scene = crate::presets::load(preset)?;
        let r = render(&scene, Method::Fast, &|_| {});
        let analysis = analyse(&scene, &r);
        let title = format!("scenario {} ({})", note.scenario, scene.name);
        let svg = crate::figures::scene_figure(&scene, &r, &analysis, &title);
        let mut res = results(&scene, analysis);
        // The best single point source: evidence for the physical verdict.
        let fits = crate::experiment::fit_scene(&scene, &r);
        let fit_figure = fits.first().map(|(si, f)| {
            (
                format!("{}_point_fit.svg", note.figure.trim_end_matches(".svg")),
                crate::figures::point_fit_figure(&scene, *si, f, &title),
                f.evidence(),
            )
        });
        res.add_point_fits(fits.into_iter().map(|(si, f)| (si, f, None)).collect());
        let sa = &res.analysis.surfaces[0];
        let phys = row_of(&scene, &res.analysis.verdict.physical, false);
        let nv = row_of(&scene, &res.analysis.verdict.note_v0_1, true);
        let diffs = compare(&note, &phys, &nv, &scene, sa);
        per_scenario_blocks.push(Block::Heading(
            2,
            format!("Scenario {} — {}", note.scenario, scene.description),
        ));
        per_scenario_blocks.push(Block::Figure { file: note.figure.into(), caption: format!("Scenario {}: the wall with shadow outlines, plan and elevation with rays to the shadow edges, a profile across the shadow edge, and the verdicts. Regenerate with `scaena reproduce`.", note.scenario), svg: svg.clone() });
        per_scenario_blocks.push(Block::Table {
            head: vec![
                "quantity".into(),
                "note".into(),
                "SCAENA physical".into(),
                "SCAENA note-v0.1".into(),
                "why (short)".into(),
            ],
            rows: diffs
                .iter()
                .map(|d| {
                    vec![
                        d.quantity.clone(),
                        d.note.clone(),
                        if d.differs {
                            arrow(&d.note, &d.physical)
                        } else {
                            d.physical.clone()
                        },
                        if d.note_rules_differ {
                            arrow(&d.note, &d.note_v0_1)
                        } else {
                            d.note_v0_1.clone()
                        },
                        d.why_short.clone(),
                    ]
                })
                .collect(),
        });
        per_scenario_blocks.push(Block::Details {
            summary: format!("Scenario {}: how each answer was worked out", note.scenario),
            blocks: vec![Block::List(
                diffs
                    .iter()
                    .map(|d| format!("**{}**: {}", d.quantity, d.why))
                    .collect(),
            )],
        });
        if let Some((file, fsvg, evidence)) = fit_figure {
            per_scenario_blocks.push(Block::Para(format!(
                "**The best single point source.** Fitted in least squares to the wall with the person in place, {evidence}. {}",
                if res.point_source_fit.first().is_some_and(|f| f.fit.missed_fraction > 0.0) {
                    "No single ideal point source explains this wall: evidence against M1 under the physical criteria."
                } else {
                    "One ideal point source explains this wall exactly, as M1 says."
                }
            )));
            per_scenario_blocks.push(Block::Figure {
                file: file.clone(),
                caption: format!("Scenario {}: what the best single point source leaves unexplained (scene − fit; red brighter, blue darker, white explained).", note.scenario),
                svg: fsvg.clone(),
            });
            figures.push((file, fsvg));
        }
        figures.push((note.figure.to_string(), svg));
        scenes.push((scene.clone(), r));
        comparison.extend(diffs);
        scenarios.push(Scenario {
            note,
            physical: phys,
            note_v0_1: nv,
            results: res,
        });
    }
    let data = ReproductionResults {
        schema: "scaena-reproduction/1",
        scaena_version: crate::VERSION,
        scenarios,
        comparison,
    };
    let results_json = serde_json::to_string_pretty(&data)
        .map_err(|e| crate::SceneError::field("results", e.to_string()))?;

    let mut blocks = vec![
        Block::Heading(
            1,
            "SCAENA reproduction of the stage-lighting note (v0.1)".into(),
        ),
        Block::Heading(2, "In plain words".into()),
    ];
    blocks.extend(conclusion(&data));
    blocks.push(Block::Para(format!(
        "Generated by SCAENA {} with `scaena reproduce`. The results are in `{RESULTS_FILE}`; the figures are `buehnenlicht_A_single.svg`, `buehnenlicht_B_3point.svg` and `buehnenlicht_C_RGB.svg` (and the same as PNG for slides). Two criteria sets are computed on every run: **physical** (the default: rules that mean what the note means) and **note-v0.1** (the note's rules exactly as written). A cell that differs from the note reads \"note 3 → SCAENA 2\".",
        crate::VERSION
    )));
    blocks.push(Block::Heading(
        2,
        "The Result table: the note's and SCAENA's".into(),
    ));
    let mut rows = Vec::new();
    for (s, diffs) in data.scenarios.iter().zip(data.comparison.chunks(6)) {
        let n = &s.note;
        let cell = |q: &str, physical: bool| -> String {
            let Some(d) = diffs.iter().find(|d| d.quantity == q) else {
                return String::new();
            };
            let (val, differs) = if physical {
                (&d.physical, d.differs)
            } else {
                (&d.note_v0_1, d.note_rules_differ)
            };
            if differs {
                arrow(&d.note, val)
            } else {
                val.clone()
            }
        };
        rows.push(vec![
            format!("{} (note)", n.scenario),
            n.sources.to_string(),
            n.shadows.into(),
            yes(n.penumbra).into(),
            yes(n.colour_mixing).into(),
            n.m1.into(),
            format!("{}", n.contrast),
        ]);
        for (name, physical) in [("SCAENA physical", true), ("SCAENA note-v0.1", false)] {
            rows.push(vec![
                format!("{} ({name})", n.scenario),
                cell("sources", physical),
                cell("shadows", physical),
                cell("penumbra", physical),
                cell("colour mixing", physical),
                cell("M1", physical),
                cell("contrast", physical),
            ]);
        }
    }
    blocks.push(Block::Table {
        head: [
            "scenario",
            "sources",
            "shadows",
            "penumbra",
            "colour mixing",
            "M1",
            "contrast",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    let differing: Vec<String> = data
        .comparison
        .iter()
        .filter(|d| d.differs)
        .map(|d| {
            format!(
                "**{} / {}**: {}. {} (The derivation is under scenario {}.)",
                d.scenario,
                d.quantity,
                arrow(&d.note, &d.physical),
                d.why_short,
                d.scenario
            )
        })
        .collect();
    blocks.push(Block::Heading(
        2,
        "Where SCAENA differs from the note".into(),
    ));
    blocks.push(if differing.is_empty() {
        Block::Para("Nowhere.".into())
    } else {
        Block::List(differing)
    });
    let literal: Vec<String> = data
        .comparison
        .iter()
        .filter(|d| d.note_rules_differ)
        .map(|d| {
            format!(
                "**{} / {}**: the note's table says {}, its rules applied as written give {}.",
                d.scenario, d.quantity, d.note, d.note_v0_1
            )
        })
        .collect();
    blocks.push(Block::Heading(
        2,
        "Where the note's own rules contradict its table".into(),
    ));
    blocks.push(Block::Para("The `note-v0.1` criteria set applies §6 and §9 exactly as written. Where that disagrees with the note's Result table, the rule — not the physics — is at fault:".into()));
    blocks.push(if literal.is_empty() {
        Block::Para("Nowhere.".into())
    } else {
        Block::List(literal)
    });
    blocks.extend(trip_overs(&data, &scenes));
    blocks.push(Block::Heading(2, "How the note was read".into()));
    blocks.push(Block::Para("Every ambiguity listed in the project's reading of the note was decided as follows (all are settable in a scene file):".into()));
    blocks.push(Block::List(decisions()));
    blocks.extend(per_scenario_blocks);
    let report_md = to_markdown(&blocks);
    let report_html = to_html("SCAENA reproduction of the stage-lighting note", &blocks);
    let summary = data
        .scenarios
        .iter()
        .map(|s| {
            format!(
                "scenario {}: M1 physical {}, note-v0.1 {} (the note: {})",
                s.note.scenario,
                m1_text(&s.physical),
                m1_text(&s.note_v0_1),
                s.note.m1
            )
        })
        .collect();
    Ok(Reproduction {
        results_json,
        figures,
        report_md,
        report_html,
        summary,
        data,
    })
}

/// The report's opening: what the note claims, what SCAENA finds and why,
/// in a few sentences, before any table.
fn conclusion(data: &ReproductionResults) -> Vec<Block> {
    let mut items = Vec::new();
    for (s, diffs) in data.scenarios.iter().zip(data.comparison.chunks(6)) {
        let n = &s.note;
        let differ: Vec<String> = diffs
            .iter()
            .filter(|d| d.differs)
            .map(|d| format!("{} ({})", d.quantity, arrow(&d.note, &d.physical)))
            .collect();
        let rest = if differ.is_empty() {
            "Every cell of the note's row agrees.".to_string()
        } else {
            format!("It differs from the note in {}.", differ.join(", "))
        };
        let why = diffs
            .iter()
            .find(|d| d.quantity == "shadows")
            .map_or(String::new(), |d| d.why_short.clone());
        items.push(format!(
            "**Scenario {}** ({}): the note says M1 is {}; SCAENA finds it {}. {why} {rest}",
            n.scenario,
            s.results.description.trim_end_matches('.'),
            n.m1,
            m1_text(&s.physical)
        ));
    }
    let literal: Vec<String> = data
        .scenarios
        .iter()
        .map(|s| format!("{}: {}", s.note.scenario, m1_text(&s.note_v0_1)))
        .collect();
    vec![
        Block::Para("The note asks whether the light on a wall behind a person could come from one ideal point source (its hypothesis M1), and expects a single lamp (A) to support it and three lamps (B) or three coloured lamps (C) to refute it. SCAENA renders each scenario from the physics (inverse square, Lambert's cosine, the person's exact silhouette, soft sources as discs of sub-sources) and tests M1 with rules that say what the note means:".into()),
        Block::List(items),
        Block::Para(format!(
            "The note's rules applied exactly as written (note-v0.1) give {}; where they disagree with the note's own table, it is the rule, not the physics, that is at fault (see below).",
            literal.join("; ")
        )),
    ]
}

/// Share of a sphere's volume inside the other solids of its occluder
/// (the note's head inside its body), by a 24³ grid of points.
fn sphere_share_inside(o: &crate::scene::Occluder) -> Option<f64> {
    use crate::scene::Shape;
    let (k, c, r) = o.shapes.iter().enumerate().find_map(|(k, sh)| match *sh {
        Shape::Sphere { centre_m, radius_m } => Some((k, centre_m, radius_m)),
        _ => None,
    })?;
    let (mut inside, mut all) = (0usize, 0usize);
    let n = 24;
    for i in 0..n {
        for j in 0..n {
            for l in 0..n {
                let f = |t: usize| (t as f64 + 0.5) / n as f64 * 2.0 - 1.0;
                let d = glam::DVec3::new(f(i), f(j), f(l));
                if d.length_squared() > 1.0 {
                    continue;
                }
                all += 1;
                let p = c + d * r;
                if o.shapes
                    .iter()
                    .enumerate()
                    .any(|(m, sh)| m != k && crate::occluder::distance_to_shape(sh, p) == 0.0)
                {
                    inside += 1;
                }
            }
        }
    }
    (all > 0).then(|| inside as f64 / all as f64)
}

/// Share of the window's pixels whose tonemapped-luminance gradient lies in
/// the note's band when the band is read per metre instead of per pixel.
fn gradient_band_per_metre(scene: &Scene, sr: &crate::illuminance::SurfaceRender) -> f64 {
    let surface = &scene.surfaces[sr.surface];
    let pitch = surface.pitch_m().0;
    let e = scene.settings.exposure;
    let lum: Vec<f32> = sr
        .rgb
        .chunks_exact(3)
        .map(|c| {
            let t = [c[0], c[1], c[2]]
                .map(|x| crate::tonemap::reinhard(f64::from(x.max(0.0)) * e) as f32);
            crate::tonemap::Tonemapped::luminance_of(t)
        })
        .collect();
    let c = &scene.criteria;
    let (band, _) = crate::analysis::gradient::gradient_band(
        &lum,
        sr.nx,
        sr.ny,
        c.note_gradient_low * pitch,
        c.note_gradient_high * pitch,
    );
    band as f64 / (sr.nx * sr.ny).max(1) as f64
}

fn short_verdict(v: &crate::analysis::verdict::Verdict) -> String {
    if v.paths.is_empty() {
        v.m1.clone()
    } else {
        format!("{} ({})", v.m1, v.paths.join(" + ").replace('_', " "))
    }
}

/// What a student would trip over: the head inside the body, A's one
/// small shadow and how the counts change with resolution and
/// sub-sources, the gradient rule's unit, where the floor shadows are.
fn trip_overs(
    data: &ReproductionResults,
    scenes: &[(Scene, crate::illuminance::Render)],
) -> Vec<Block> {
    let mut out = vec![Block::Heading(2, "What a student may trip over".into())];
    let mut items = Vec::new();
    if let Some(share) = scenes
        .first()
        .and_then(|(s, _)| s.occluders.first())
        .and_then(sphere_share_inside)
    {
        items.push(format!("**The head is inside the body.** The note's head sphere (r = 0.12 m at y = 1.70 m) sits on a cylinder that reaches y = 1.80 m: {:.0} % of the sphere lies inside the cylinder, so only a 2 cm cap shows and no shadow in any scenario has a visible head.", share * 100.0));
    }
    if let Some(a) = data.scenarios.first() {
        let sa = &a.results.analysis.surfaces[0];
        let c = &a.results.criteria;
        let px: Vec<String> = sa
            .note_v0_1
            .shadow_region_pixels
            .iter()
            .map(|p| {
                format!(
                    "{p} px = {:.2} m²",
                    *p as f64 * sa.pixel_pitch_m[0] * sa.pixel_pitch_m[1]
                )
            })
            .collect();
        if !px.is_empty() {
            items.push(format!("**A's only wall shadow is small.** Most of the person's shadow falls below the floor line; what reaches the wall is {}, just over the note's minimum of {} px. At a coarser resolution it drops under that minimum and the note's rules count no shadow at all: see the table below.", px.join(", "), c.note_min_region_pixels));
        }
    }
    let grad: Vec<String> = data
        .scenarios
        .iter()
        .zip(scenes)
        .map(|(s, (scene, r))| {
            let sa = &s.results.analysis.surfaces[0];
            format!(
                "{} {:.2} % per pixel, {:.0} % per metre",
                s.note.scenario,
                sa.note_v0_1.gradient_band_fraction * 100.0,
                gradient_band_per_metre(scene, &r.surfaces[0]) * 100.0
            )
        })
        .collect();
    items.push(format!("**The gradient rule has no unit.** The note's penumbra rule (§9.7: gradient in [0.03, 0.2] on ≥ 2 % of the pixels) does not say per pixel or per metre. Pixels in the band: {}. The verdicts use **per pixel** (the note's code works on pixel differences); per metre the rule would fire everywhere.", grad.join("; ")));
    items.extend(scenes.iter().filter_map(|(sc, r)| sampling_error(sc, r)));
    items.push("**Where the floor shadows are.** The wall misses much of each shadow. `scaena render note-a-floor` shows A's on the stage floor; `scaena render scenes/note_b_floor.toml` and `scaena render scenes/note_c_floor.toml` show B's and C's (the same scenes with the floor as a second surface).".into());
    out.push(Block::List(items));
    // How the note's counts and verdicts move with resolution and sub-sources.
    let mut rows = Vec::new();
    for (s, (scene, _)) in data.scenarios.iter().zip(scenes) {
        let mut runs: Vec<(usize, usize, Option<usize>)> =
            vec![(50, 25, None), (100, 50, None), (200, 100, None)];
        if scene.sources.iter().any(|x| x.emitter.subsources() > 1) {
            runs.push((100, 50, Some(64)));
        }
        for (nx, ny, n) in runs {
            let mut sc = scene.clone();
            if let Some(w) = sc.surfaces.first_mut() {
                w.nx = nx;
                w.ny = ny;
            }
            if let Some(n) = n {
                for src in &mut sc.sources {
                    match &mut src.emitter {
                        crate::scene::Emitter::SoftDisc { subsources, .. }
                        | crate::scene::Emitter::Panel { subsources, .. } => *subsources = n,
                        crate::scene::Emitter::Point => {}
                    }
                }
            }
            let r = render(&sc, Method::Fast, &|_| {});
            let a = analyse(&sc, &r);
            let subs = sc
                .sources
                .iter()
                .map(|x| x.emitter.subsources())
                .max()
                .unwrap_or(1);
            rows.push(vec![
                s.note.scenario.to_string(),
                format!("{nx} × {ny}"),
                subs.to_string(),
                a.surfaces[0].note_v0_1.shadow_count.to_string(),
                short_verdict(&a.verdict.note_v0_1),
                a.verdict.physical.shadow_count.to_string(),
                short_verdict(&a.verdict.physical),
            ]);
        }
    }
    out.push(Block::Para("How the counts and verdicts change with the wall's resolution and the soft sources' sub-sources (the note uses 100 × 50 and 16):".into()));
    out.push(Block::Table {
        head: [
            "scenario",
            "resolution",
            "sub-sources",
            "note-v0.1 shadows",
            "note-v0.1 M1",
            "physical shadows",
            "physical M1",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    out
}

/// The error of the note's sub-sources in a scene with soft discs: its
/// visibilities against the converged sampling's over the pixels in either
/// one's penumbra (max, 99th percentile), in words; None without soft
/// discs that use sub-sources.
fn sampling_error(scene: &Scene, r: &crate::illuminance::Render) -> Option<String> {
    use crate::scene::{Emitter, Sampling};
    let soft = |x: &crate::scene::Source| {
        matches!(x.emitter, Emitter::SoftDisc { .. }) && x.sampling == Sampling::Note
    };
    let n = scene
        .sources
        .iter()
        .filter(|x| soft(x))
        .map(|x| x.emitter.subsources())
        .max()?;
    let mut sc = scene.clone();
    sc.sources
        .iter_mut()
        .filter(|x| soft(x))
        .for_each(|x| x.sampling = Sampling::Converged);
    let exact = render(&sc, Method::Fast, &|_| {});
    let mut errs: Vec<f64> = Vec::new();
    for (a, b) in r.surfaces[0].layers.iter().zip(&exact.surfaces[0].layers) {
        if !soft(&scene.sources[a.source]) {
            continue;
        }
        let pen = |v: f32| v > 0.001 && v < 0.999;
        errs.extend(
            a.visibility
                .iter()
                .zip(&b.visibility)
                .filter(|(x, y)| pen(**x) || pen(**y))
                .map(|(x, y)| f64::from((x - y).abs())),
        );
    }
    errs.sort_by(f64::total_cmp);
    let max = *errs.last()?;
    let p99 = errs[errs.len() * 99 / 100];
    Some(format!(
        "**Sub-sources are an approximation.** Scenario {}: the note's {n} sub-sources per soft source are off by up to {:.1} % of the light in the penumbra on the wall (99th percentile {:.1} %) against the converged disc (`sampling = \"converged\"`, within 0.1 %). The reproduction keeps the note's sub-sources; for the error at 64, 256, 1024 of them see docs/PERFORMANCE.md.",
        scene.name.trim_start_matches("note-").to_uppercase(),
        max * 100.0,
        p99 * 100.0
    ))
}
