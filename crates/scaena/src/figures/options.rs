//! What a figure's surface panels show: the tonemapped image (the default,
//! today's figure), false-colour illuminance with isolux lines, one light
//! alone, or one light's visibility (the penumbra map) — the Lab's view
//! modes, so that a figure exported from the Lab shows what the user sees
//! and `scaena render --figure-view …` makes the same figure.
//!
//! The numbers follow the Lab's own view code (`web/view.js`) step by
//! step: the top of the false-colour scale (largest value, a percentile or
//! a manual value, rounded up to a round number), the isolux levels (about
//! six round steps below the top), the visibility levels (the criteria's
//! umbra, shadow and penumbra thresholds), the colour maps
//! ([`super::palette::ColourMap`]).

use super::palette::ColourMap;
use crate::illuminance::SurfaceRender;
use crate::scene::Scene;

/// The most isolux levels a figure draws ([`Isolux::Levels`] may name
/// no more).
pub const MAX_ISOLUX_LEVELS: usize = 32;

/// What the image of each surface shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FigureMode {
    /// The display image (Reinhard, sRGB), with the shadow edges: the
    /// figure as it has always been.
    #[default]
    Tonemapped,
    /// Illuminance E (luminance-weighted, lx or rel.) in false colour
    /// (viridis), with isolux lines and a colour bar.
    FalseColour,
    /// One light's visibility v (0 to 1, cividis), lines at the umbra,
    /// shadow and penumbra thresholds; needs [`FigureView::source`].
    Visibility,
}

impl FigureMode {
    /// `tonemapped`, `false-colour` (or `false-color`) or `visibility`.
    ///
    /// # Errors
    /// Any other word, with the allowed ones.
    pub fn parse(word: &str) -> Result<FigureMode, String> {
        match word.trim() {
            "tonemapped" => Ok(FigureMode::Tonemapped),
            "false-colour" | "false-color" => Ok(FigureMode::FalseColour),
            "visibility" => Ok(FigureMode::Visibility),
            other => Err(format!(
                "\"{other}\" is not a figure view; allowed: tonemapped, false-colour, visibility"
            )),
        }
    }

    /// The word [`Self::parse`] reads.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            FigureMode::Tonemapped => "tonemapped",
            FigureMode::FalseColour => "false-colour",
            FigureMode::Visibility => "visibility",
        }
    }
}

/// The top of the false-colour scale, before it is rounded up to a round
/// number (as the Lab does).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ScaleRange {
    /// The largest value on the surface.
    #[default]
    Max,
    /// This percentile of the surface's values (0 < p ≤ 100): a small hot
    /// spot is left out, so that the shadows get colours (the values above
    /// are drawn in the top colour, and the legend says so).
    Percentile(f64),
    /// This value (> 0), in the scene's illuminance unit.
    Manual(f64),
}

impl ScaleRange {
    /// `max`, `pNN` (a percentile, `p99`, `p95`, `p99.5`) or a number (the
    /// top, in the scene's illuminance unit).
    ///
    /// # Errors
    /// Anything else, or a percentile outside (0, 100], a top ≤ 0.
    pub fn parse(word: &str) -> Result<ScaleRange, String> {
        let w = word.trim();
        let allowed = "allowed: max, a percentile such as p99, or a number > 0";
        if w == "max" {
            return Ok(ScaleRange::Max);
        }
        if let Some(p) = w.strip_prefix('p') {
            return match p.parse::<f64>() {
                Ok(p) if p > 0.0 && p <= 100.0 => Ok(ScaleRange::Percentile(p)),
                _ => Err(format!(
                    "\"{w}\": a percentile is between p0 (excluded) and p100"
                )),
            };
        }
        match w.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(ScaleRange::Manual(v)),
            Ok(_) => Err(format!("\"{w}\": the top of the scale must be > 0")),
            Err(_) => Err(format!("\"{w}\" is not a scale range; {allowed}")),
        }
    }
}

/// The isolux lines (in the visibility view, the lines of equal v).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Isolux {
    /// In the false-colour views, about six round levels below the top of
    /// the scale (the Lab's); in the visibility view the criteria's
    /// thresholds; none on the tonemapped image.
    #[default]
    Auto,
    /// These levels (lx or rel.; v in the visibility view), also drawn on
    /// the tonemapped image. At most [`MAX_ISOLUX_LEVELS`], each > 0.
    Levels(Vec<f64>),
    /// No lines.
    Off,
}

impl Isolux {
    /// `auto`, `off`, or levels separated by commas (`50,100,200`).
    ///
    /// # Errors
    /// Anything else, a level that is not a number > 0, more than
    /// [`MAX_ISOLUX_LEVELS`].
    pub fn parse(word: &str) -> Result<Isolux, String> {
        let w = word.trim();
        match w {
            "auto" => return Ok(Isolux::Auto),
            "off" | "none" => return Ok(Isolux::Off),
            _ => {}
        }
        let mut levels = Vec::new();
        for part in w.split(',') {
            match part.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => levels.push(v),
                _ => {
                    return Err(format!(
                        "\"{}\" is not an isolux level; allowed: auto, off, or levels > 0 separated by commas (50,100,200)",
                        part.trim()
                    ));
                }
            }
        }
        let isolux = Isolux::Levels(levels);
        isolux.check()?;
        Ok(isolux)
    }

    fn check(&self) -> Result<(), String> {
        if let Isolux::Levels(l) = self {
            if l.is_empty() {
                return Err("no isolux level given".into());
            }
            if l.len() > MAX_ISOLUX_LEVELS {
                return Err(format!(
                    "{} isolux levels: at most {MAX_ISOLUX_LEVELS}",
                    l.len()
                ));
            }
            if let Some(v) = l.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(format!("isolux level {v}: levels are numbers > 0"));
            }
        }
        Ok(())
    }
}

/// What the surface panels of a figure show. The default is the figure as
/// it has always been (byte for byte): the tonemapped image with the
/// shadow edges.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureView {
    pub mode: FigureMode,
    /// One light alone (its index in [`Scene::sources`]): its own light
    /// (tonemapped or in false colour) or its visibility. `None`: all the
    /// lights together (the visibility view needs one).
    pub source: Option<usize>,
    /// The top of the false-colour scale.
    pub range: ScaleRange,
    pub isolux: Isolux,
}

impl FigureView {
    /// Whether this is the default view (the figure as it has always been).
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == FigureView::default()
    }

    /// Whether the view fits `scene`.
    ///
    /// # Errors
    /// A source index out of range, the visibility view without a source,
    /// bad levels or range, with what is wrong.
    pub fn check(&self, scene: &Scene) -> Result<(), String> {
        if let Some(i) = self.source {
            if i >= scene.sources.len() {
                return Err(format!(
                    "source {i}: the scene has {} source(s)",
                    scene.sources.len()
                ));
            }
        } else if self.mode == FigureMode::Visibility {
            return Err("the visibility view shows one light: name its source".into());
        }
        match self.range {
            ScaleRange::Percentile(p) if !(p > 0.0 && p <= 100.0) => {
                return Err(format!("percentile {p}: between 0 (excluded) and 100"));
            }
            ScaleRange::Manual(v) if !(v.is_finite() && v > 0.0) => {
                return Err(format!("scale top {v}: a number > 0"));
            }
            _ => {}
        }
        self.isolux.check()
    }

    /// The source named `name` (its label, or its index) in `scene`.
    ///
    /// # Errors
    /// No such source, with the labels there are.
    pub fn source_named(scene: &Scene, name: &str) -> Result<usize, String> {
        if let Some(i) = scene.sources.iter().position(|s| s.label == name) {
            return Ok(i);
        }
        match name.parse::<usize>() {
            Ok(i) if i < scene.sources.len() => Ok(i),
            _ => Err(format!(
                "no source \"{name}\"; the scene has {}",
                scene
                    .sources
                    .iter()
                    .map(|s| format!("\"{}\"", s.label))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

/// "Nice" step for about `n` divisions of `range` (the Lab's `niceStep`):
/// 1, 2, 2.5 or 5 times a power of ten.
#[must_use]
pub fn nice_step(range: f64, n: f64) -> f64 {
    if range <= 0.0 || !range.is_finite() {
        return 1.0;
    }
    let raw = range / n;
    let p = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * p >= raw * 0.999 {
            return m * p;
        }
    }
    10.0 * p
}

/// A round number ≥ v, the top of a scale (the Lab's `niceCeil`).
#[must_use]
pub fn nice_ceil(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return 1.0;
    }
    let s = nice_step(v, 5.0);
    (v / s - 1e-9).ceil() * s
}

/// `v` to 6 significant digits (levels read 0.3, not 0.30000000000000004).
fn round6(v: f64) -> f64 {
    format!("{v:.5e}").parse().unwrap_or(v)
}

/// What one surface panel shows, worked out from the render.
pub(super) struct Shown {
    /// RGB bytes of the image, row-major in the raw pixel order (the panel
    /// mirrors it as the tonemapped image is mirrored).
    pub(super) pixels: Vec<u8>,
    /// The scalar field the lines follow, raw pixel order (NaN: no value).
    pub(super) field: Vec<f32>,
    /// The colour map, when the image is in false colour.
    pub(super) map: Option<ColourMap>,
    /// Top of the colour scale (bottom 0).
    pub(super) top: f64,
    /// The levels of the lines, ascending.
    pub(super) levels: Vec<f64>,
    /// A sentence for the legend ("values above … are in the top colour").
    pub(super) note: String,
    /// The one light's layer is missing (it is off).
    pub(super) off: bool,
    /// The largest channel of each pixel after tonemapping, where the
    /// image is the tonemapped light of one source (the display saturates
    /// at 0.98).
    pub(super) sat: Option<Vec<f32>>,
}

/// Illuminance Y of pixel values of one light: u · v · Y(colour).
fn layer_field(sr: &SurfaceRender, source: usize, colour: [f64; 3]) -> Option<Vec<f32>> {
    let l = sr.layers.iter().find(|l| l.source == source)?;
    let y = (0.2126 * colour[0] + 0.7152 * colour[1] + 0.0722 * colour[2]) as f32;
    Some(
        l.unoccluded
            .iter()
            .zip(&l.visibility)
            .map(|(u, v)| u * v * y)
            .collect(),
    )
}

/// The top of the scale of `field` (largest value `m`) for `range`, as the
/// Lab's `scaleTop` finds it, before rounding.
fn scale_top(field: &[f32], m: f64, range: ScaleRange) -> f64 {
    match range {
        ScaleRange::Max => m,
        ScaleRange::Manual(v) => v,
        ScaleRange::Percentile(p) => {
            if field.is_empty() {
                return m;
            }
            let mut sorted: Vec<f32> = field.to_vec();
            sorted.sort_by(f32::total_cmp);
            let q = p / 100.0;
            let i = ((q * sorted.len() as f64).floor() as usize).min(sorted.len() - 1);
            let v = f64::from(sorted[i]);
            if v > 0.0 { v } else { m }
        }
    }
}

/// The panel's image, field and levels for `view` (not the default
/// tonemapped image of all lights, which the panel embeds as it is).
pub(super) fn shown(scene: &Scene, sr: &SurfaceRender, view: &FigureView) -> Shown {
    let n = sr.nx * sr.ny;
    let exposure = scene.settings.exposure;
    let src = view
        .source
        .and_then(|i| scene.sources.get(i).map(|s| (i, s)));
    let off = Shown {
        pixels: vec![40; 3 * n],
        field: vec![f32::NAN; n],
        map: None,
        top: 1.0,
        levels: Vec::new(),
        note: "This light is off: it sends nothing.".into(),
        off: true,
        sat: None,
    };
    match view.mode {
        FigureMode::Tonemapped => {
            let lut = crate::tonemap::Srgb8::get();
            let (rgb, field): (Vec<f32>, Vec<f32>) = match src {
                // All the lights: the panel embeds the display PNG as it
                // is; only the field is needed (for isolux levels).
                None => (Vec::new(), sr.illuminance()),
                Some((i, s)) => {
                    let Some(l) = sr.layers.iter().find(|l| l.source == i) else {
                        return off;
                    };
                    let c = s.colour.map(|x| x as f32);
                    let mut rgb = Vec::with_capacity(3 * n);
                    for (u, v) in l.unoccluded.iter().zip(&l.visibility) {
                        let e = u * v;
                        rgb.extend_from_slice(&[e * c[0], e * c[1], e * c[2]]);
                    }
                    let field = rgb.chunks_exact(3).map(crate::illuminance::luma).collect();
                    (rgb, field)
                }
            };
            let pixels = rgb
                .iter()
                .map(|&x| lut.code(crate::tonemap::reinhard(f64::from(x) * exposure) as f32))
                .collect();
            let levels = match &view.isolux {
                Isolux::Levels(l) => sorted(l),
                _ => Vec::new(),
            };
            let sat = src.map(|_| {
                rgb.chunks_exact(3)
                    .map(|c| {
                        let m = c[0].max(c[1]).max(c[2]).max(0.0);
                        crate::tonemap::reinhard(f64::from(m) * exposure) as f32
                    })
                    .collect()
            });
            Shown {
                pixels,
                field,
                map: None,
                top: 1.0,
                levels,
                note: String::new(),
                off: false,
                sat,
            }
        }
        FigureMode::FalseColour => {
            let field = match src {
                None => sr.illuminance(),
                Some((i, s)) => match layer_field(sr, i, s.colour) {
                    Some(f) => f,
                    None => return off,
                },
            };
            let m = field
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(0.0f32, f32::max);
            let m = f64::from(m);
            let top = nice_ceil(scale_top(&field, m, view.range));
            let lut = ColourMap::Viridis.lut();
            let mut pixels = Vec::with_capacity(3 * n);
            for &x in &field {
                let k = ((f64::from(x) / top) * 255.0 + 0.5)
                    .floor()
                    .clamp(0.0, 255.0) as usize;
                pixels.extend_from_slice(&lut[k]);
            }
            let levels = match &view.isolux {
                Isolux::Auto => {
                    let step = nice_step(top, 6.0);
                    let mut v = step;
                    let mut out = Vec::new();
                    while v < top - 1e-9 * top && out.len() < MAX_ISOLUX_LEVELS {
                        out.push(round6(v));
                        v += step;
                    }
                    out
                }
                Isolux::Levels(l) => sorted(l),
                Isolux::Off => Vec::new(),
            };
            let note = if m > top {
                // Three significant digits, as the Lab says it.
                let sig3 = |v: f64| {
                    let r: f64 = format!("{v:.2e}").parse().unwrap_or(v);
                    format!("{r}")
                };
                format!(
                    "Values above {} (up to {}) are drawn in the top colour.",
                    sig3(top),
                    sig3(m)
                )
            } else {
                String::new()
            };
            Shown {
                pixels,
                field,
                map: Some(ColourMap::Viridis),
                top,
                levels,
                note,
                off: false,
                sat: None,
            }
        }
        FigureMode::Visibility => {
            let Some((i, _)) = src else { return off };
            let Some(l) = sr.layers.iter().find(|l| l.source == i) else {
                return off;
            };
            let lut = ColourMap::Cividis.lut();
            let mut pixels = Vec::with_capacity(3 * n);
            let mut field = Vec::with_capacity(n);
            for (j, (u, v)) in l.unoccluded.iter().zip(&l.visibility).enumerate() {
                if *u > 0.0 {
                    field.push(*v);
                    let k = (f64::from(*v) * 255.0 + 0.5).floor().clamp(0.0, 255.0) as usize;
                    pixels.extend_from_slice(&lut[k]);
                } else {
                    // Hatched grey: the light sends nothing here.
                    field.push(f32::NAN);
                    let (r, c) = (j / sr.nx, j % sr.nx);
                    let g = if (r + c) % 6 < 2 { 90 } else { 55 };
                    pixels.extend_from_slice(&[g, g, g]);
                }
            }
            let cr = &scene.criteria;
            let levels = match &view.isolux {
                Isolux::Auto => vec![
                    cr.umbra_visibility,
                    cr.shadow_visibility,
                    cr.penumbra_visibility,
                ],
                Isolux::Levels(l) => sorted(l),
                Isolux::Off => Vec::new(),
            };
            Shown {
                pixels,
                field,
                map: Some(ColourMap::Cividis),
                top: 1.0,
                levels,
                note: "Hatched grey: the light sends nothing there.".into(),
                off: false,
                sat: None,
            }
        }
    }
}

fn sorted(l: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = l.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.truncate(MAX_ISOLUX_LEVELS);
    v
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn round_steps_and_tops_as_the_lab_finds_them() {
        assert_eq!(nice_step(10.0, 6.0), 2.0);
        assert_eq!(nice_step(1.0, 6.0), 0.2);
        assert_eq!(nice_step(2.5, 6.0), 0.5);
        assert!((nice_ceil(2.3) - 2.5).abs() < 1e-12);
        assert!((nice_ceil(0.73) - 0.8).abs() < 1e-12);
        assert_eq!(nice_ceil(0.0), 1.0);
    }

    #[test]
    fn words_of_the_command_line_and_the_wire() {
        assert_eq!(
            FigureMode::parse("false-colour"),
            Ok(FigureMode::FalseColour)
        );
        assert_eq!(
            FigureMode::parse("false-color"),
            Ok(FigureMode::FalseColour)
        );
        assert!(FigureMode::parse("heat").unwrap_err().contains("allowed"));
        assert_eq!(ScaleRange::parse("p99"), Ok(ScaleRange::Percentile(99.0)));
        assert_eq!(ScaleRange::parse("2.5"), Ok(ScaleRange::Manual(2.5)));
        assert_eq!(ScaleRange::parse("max"), Ok(ScaleRange::Max));
        assert!(ScaleRange::parse("p0").is_err() && ScaleRange::parse("-1").is_err());
        assert!(ScaleRange::parse("p101").is_err() && ScaleRange::parse("x").is_err());
        assert_eq!(Isolux::parse("auto"), Ok(Isolux::Auto));
        assert_eq!(Isolux::parse("off"), Ok(Isolux::Off));
        assert_eq!(
            Isolux::parse("50, 100"),
            Ok(Isolux::Levels(vec![50.0, 100.0]))
        );
        assert!(Isolux::parse("0,1").is_err() && Isolux::parse("a").is_err());
        let many = vec!["1"; MAX_ISOLUX_LEVELS + 1].join(",");
        assert!(Isolux::parse(&many).unwrap_err().contains("at most"));
    }
}
