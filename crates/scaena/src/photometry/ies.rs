//! Parser and evaluator for IES LM-63 photometric data files (LM-63-1986,
//! -1991, -1995, -2002 and -2019 layouts).
//!
//! # File layout accepted
//!
//! 1. Optional first line naming the standard: `IESNA:LM-63-1995`,
//!    `IESNA:LM-63-2002`, `IES:LM-63-2019`, `IESNA91`, … (absent in 1986
//!    files). Stored in [`IesHeader::standard`].
//! 2. Keyword lines `[KEYWORD] value` (`[TEST]`, `[MANUFAC]`, …), stored in
//!    [`IesProfile::keywords`] in file order, keyword upper-cased. `[MORE]`
//!    continues the previous keyword (its text is appended after a newline).
//!    Other non-empty header lines (free-form LM-63-1986 text) are stored with
//!    an empty keyword.
//! 3. `TILT=NONE`. `TILT=INCLUDE` and `TILT=<file>` (lamp-tilt tables) are
//!    **not supported** and give an error.
//! 4. The numeric block, as numbers separated by whitespace and/or commas and
//!    split across lines arbitrarily:
//!    number of lamps, lumens per lamp (`-1` = absolute photometry), candela
//!    multiplier, number of vertical angles, number of horizontal angles,
//!    photometric type (only `1` = type C is supported), units type (`1` feet,
//!    `2` metres), width, length, height of the luminous opening, ballast
//!    factor, future use (the "ballast-lamp photometric factor" of
//!    LM-63-1995, the "file generation type" of LM-63-2019), input watts;
//!    then the vertical angles, the horizontal angles and the candela values
//!    (horizontal-major: for each horizontal angle, all vertical values).
//!
//! Every number must be finite (`NaN`/`inf` are rejected), each direction may
//! have at most [`MAX_ANGLES`] angles, vertical angles must strictly increase
//! within 0°–180°, horizontal angles must strictly increase within 0°–360° and
//! span one of the type-C symmetry layouts ([`HorizontalSymmetry`]), candela
//! values must be `>= 0` and, after scaling, at most [`MAX_CANDELA`]. Extra
//! numbers after the candela block are an error (they mean the counts in the
//! header do not match the data).
//!
//! # Angles (type C)
//!
//! `γ` (gamma, the vertical angle) is measured from the luminaire's
//! photometric axis: `γ = 0` is straight along the axis (what the type-C
//! convention calls nadir for a downlight), `γ = 90°` is perpendicular to it.
//! `C` (the horizontal angle, azimuth) is measured around the axis from the
//! luminaire's C0 reference half-plane. The candela table stored in
//! [`IesProfile::candela`] already includes the candela multiplier and the
//! ballast factor: `I = value · multiplier · ballast_factor` (cd). The
//! "future use" factor is stored but not applied.

use std::f64::consts::PI;

/// Largest accepted number of vertical or horizontal angles.
pub const MAX_ANGLES: usize = 10_000;

/// Largest accepted intensity after applying multiplier and ballast factor,
/// in candela. (The brightest real searchlights are around 1e9 cd; the
/// limit keeps all integrals far from floating-point overflow.)
pub const MAX_CANDELA: f64 = 1e20;

/// Tolerance for recognising the symmetry end angles, degrees.
const ANGLE_EPS_DEG: f64 = 1e-6;

/// A parse error, with the 1-based line number it refers to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct IesError {
    /// 1-based line number in the input text.
    pub line: usize,
    /// What was expected or what is wrong.
    pub message: String,
}

impl IesError {
    fn new(line: usize, message: impl Into<String>) -> Self {
        Self {
            line,
            message: message.into(),
        }
    }
}

/// How the horizontal (C) angles of a type-C file cover the full circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HorizontalSymmetry {
    /// A single horizontal angle (0°): the distribution is the same in every
    /// C-plane (rotationally symmetric about the axis).
    Rotational,
    /// C from 0° to 90°: symmetric in each quadrant (mirrored about the
    /// 0–180 and 90–270 planes).
    Quadrant,
    /// C from 0° to 180°: mirrored about the 0–180 plane (`C ↦ 360° − C`).
    Bilateral,
    /// C from 90° to 270°: mirrored about the 90–270 plane (`C ↦ 180° − C`).
    Bilateral90To270,
    /// C from 0° to more than 180° (normally 360°): no symmetry; between the
    /// last angle and 360° the data wrap round to the 0° plane.
    Full,
}

/// The numeric header of an IES file, plus the standard line.
#[derive(Debug, Clone, PartialEq)]
pub struct IesHeader {
    /// The first line if it names the standard (e.g. `"IESNA:LM-63-2002"`),
    /// `None` for LM-63-1986 files.
    pub standard: Option<String>,
    /// Number of lamps.
    pub lamp_count: u32,
    /// Rated lumens per lamp; `-1` means absolute photometry (e.g. LEDs).
    pub lumens_per_lamp: f64,
    /// Candela multiplier (already applied to [`IesProfile::candela`]).
    pub candela_multiplier: f64,
    /// Photometric type code (always `1`, type C, for parsed files).
    pub photometric_type: u8,
    /// Units type code: `1` feet, `2` metres.
    pub units_type: u8,
    /// Width of the luminous opening in metres (converted from feet when
    /// `units_type == 1`; negative values denote round shapes per LM-63).
    pub width_m: f64,
    /// Length of the luminous opening in metres (sign as in the file).
    pub length_m: f64,
    /// Height of the luminous opening in metres (sign as in the file).
    pub height_m: f64,
    /// Ballast factor (already applied to [`IesProfile::candela`]).
    pub ballast_factor: f64,
    /// The "future use" / ballast-lamp factor / file-generation-type field,
    /// stored but **not** applied.
    pub future_use: f64,
    /// Input power in watts.
    pub input_watts: f64,
}

/// A parsed type-C photometric distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct IesProfile {
    /// Vertical angles γ in degrees, strictly increasing within `[0, 180]`.
    pub vertical_deg: Vec<f64>,
    /// Horizontal angles C in degrees, strictly increasing within `[0, 360]`.
    pub horizontal_deg: Vec<f64>,
    /// Intensities in candela, indexed `[h][v]` (one row per horizontal
    /// angle), with the candela multiplier and ballast factor applied.
    pub candela: Vec<Vec<f64>>,
    /// Header keywords in file order, e.g. `("TEST", "ABC-123")`; keyword
    /// names upper-cased, values trimmed.
    pub keywords: Vec<(String, String)>,
    /// The numeric header and standard line.
    pub header: IesHeader,
}

/// A token of the numeric block with its line number.
struct Numbers<'a> {
    tokens: Vec<(usize, &'a str)>,
    pos: usize,
    end_line: usize,
}

/// Shortens a token for an error message.
fn shown(token: &str) -> String {
    const LIMIT: usize = 24;
    if token.chars().count() > LIMIT {
        let head: String = token.chars().take(LIMIT).collect();
        format!("\"{head}…\"")
    } else {
        format!("\"{token}\"")
    }
}

impl<'a> Numbers<'a> {
    fn new(lines: impl Iterator<Item = (usize, &'a str)>, end_line: usize) -> Self {
        let tokens = lines
            .flat_map(|(line, text)| {
                text.split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|t| !t.is_empty())
                    .map(move |t| (line, t))
            })
            .collect();
        Self {
            tokens,
            pos: 0,
            end_line,
        }
    }

    /// Line of the next token, or the last line if none is left.
    fn line(&self) -> usize {
        self.tokens
            .get(self.pos)
            .map_or(self.end_line, |&(line, _)| line)
    }

    /// Next number (possibly non-finite) and its line, or `None` at end of
    /// input. Errors if the token is not a number.
    fn next_raw(&mut self, what: &str) -> Result<Option<(usize, f64)>, IesError> {
        let Some(&(line, text)) = self.tokens.get(self.pos) else {
            return Ok(None);
        };
        self.pos += 1;
        match text.parse::<f64>() {
            Ok(v) => Ok(Some((line, v))),
            Err(_) => Err(IesError::new(
                line,
                format!("expected {what} (a number), found {}", shown(text)),
            )),
        }
    }

    /// Next finite number of the header.
    fn header_value(&mut self, what: &str) -> Result<(usize, f64), IesError> {
        match self.next_raw(what)? {
            None => Err(IesError::new(
                self.end_line,
                format!("expected {what}, found end of file"),
            )),
            Some((line, v)) if !v.is_finite() => Err(IesError::new(
                line,
                format!("{what} must be a finite number, found {v}"),
            )),
            Some(found) => Ok(found),
        }
    }

    /// Next whole number of the header within `min..=max`.
    fn header_int(&mut self, what: &str, min: u64, max: u64) -> Result<(usize, u64), IesError> {
        let (line, v) = self.header_value(what)?;
        let in_range = v.fract() == 0.0 && v >= min as f64 && v <= max as f64;
        if !in_range {
            return Err(IesError::new(
                line,
                format!("{what} must be a whole number from {min} to {max}, got {v}"),
            ));
        }
        // In range and integral, so the conversion is exact.
        Ok((line, v as u64))
    }

    /// `n` numbers of a list; `what` is the plural description. Errors carry
    /// the line of the offending token, or of the start of the list if the
    /// file ends early.
    fn list(&mut self, n: usize, what: &str) -> Result<Vec<(usize, f64)>, IesError> {
        let start_line = self.line();
        let mut out = Vec::with_capacity(n.min(self.tokens.len().saturating_sub(self.pos)));
        for found in 0..n {
            match self.next_raw(what)? {
                Some(v) => out.push(v),
                None => {
                    return Err(IesError::new(
                        start_line,
                        format!("expected {n} {what}, found {found} numbers before end of file"),
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// If `line` is a `TILT=` line, its value (trimmed).
fn tilt_value(line: &str) -> Option<&str> {
    let head = line.get(..4)?;
    if !head.eq_ignore_ascii_case("TILT") {
        return None;
    }
    let rest = line.get(4..)?.trim_start().strip_prefix('=')?;
    Some(rest.trim())
}

/// Whether the first line names the standard (`IESNA…` or `IES:…`).
fn is_standard_line(line: &str) -> bool {
    let starts = |prefix: &str| {
        line.get(..prefix.len())
            .is_some_and(|h| h.eq_ignore_ascii_case(prefix))
    };
    starts("IESNA") || starts("IES:")
}

/// Classifies horizontal angles (assumed increasing) into a symmetry layout.
fn classify(horizontal: &[f64]) -> Option<HorizontalSymmetry> {
    let (&first, &last) = (horizontal.first()?, horizontal.last()?);
    let near = |a: f64, b: f64| (a - b).abs() <= ANGLE_EPS_DEG;
    if horizontal.len() == 1 {
        near(first, 0.0).then_some(HorizontalSymmetry::Rotational)
    } else if near(first, 0.0) && near(last, 90.0) {
        Some(HorizontalSymmetry::Quadrant)
    } else if near(first, 0.0) && near(last, 180.0) {
        Some(HorizontalSymmetry::Bilateral)
    } else if near(first, 90.0) && near(last, 270.0) {
        Some(HorizontalSymmetry::Bilateral90To270)
    } else if near(first, 0.0) && last > 180.0 && last <= 360.0 + ANGLE_EPS_DEG {
        Some(HorizontalSymmetry::Full)
    } else {
        None
    }
}

/// Validates an angle list: finite, within `0..=max`, strictly increasing.
fn check_angles(values: &[(usize, f64)], what: &str, max: f64) -> Result<(), IesError> {
    let mut previous: Option<f64> = None;
    for &(line, v) in values {
        if !v.is_finite() {
            return Err(IesError::new(
                line,
                format!("{what} must be finite numbers, found {v}"),
            ));
        }
        if !(0.0..=max).contains(&v) {
            return Err(IesError::new(
                line,
                format!(
                    "{what} must be between 0 and {max} degrees for type C photometry, found {v}"
                ),
            ));
        }
        if let Some(p) = previous.filter(|&p| v <= p) {
            return Err(IesError::new(
                line,
                format!("{what} must increase, found {v} after {p}"),
            ));
        }
        previous = Some(v);
    }
    Ok(())
}

/// Parses the text of an IES LM-63 file (see the module documentation for
/// what is accepted).
///
/// # Errors
///
/// [`IesError`] with the 1-based line number and a description of what was
/// expected, for anything malformed or unsupported. Never panics.
pub fn parse_ies(text: &str) -> Result<IesProfile, IesError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate()
        .map(|(i, l)| (i + 1, l));
    let end_line = text.lines().count().max(1);

    let mut standard = None;
    let mut keywords: Vec<(String, String)> = Vec::new();
    loop {
        let Some((no, raw)) = lines.next() else {
            return Err(IesError::new(
                end_line,
                "expected a TILT= line (e.g. TILT=NONE) before end of file",
            ));
        };
        let line = raw.trim();
        if no == 1 && is_standard_line(line) {
            standard = Some(line.to_string());
            continue;
        }
        if let Some(value) = tilt_value(line) {
            if value.eq_ignore_ascii_case("NONE") {
                break;
            }
            let shown_value = if value.eq_ignore_ascii_case("INCLUDE") {
                "INCLUDE".to_string()
            } else {
                shown(value)
            };
            return Err(IesError::new(
                no,
                format!("TILT={shown_value} is not supported; only TILT=NONE is"),
            ));
        }
        if line.is_empty() {
            continue;
        }
        let keyword = line
            .strip_prefix('[')
            .and_then(|rest| rest.split_once(']'))
            .map(|(k, v)| (k.trim().to_ascii_uppercase(), v.trim().to_string()));
        match keyword {
            Some((k, v)) if k == "MORE" && !keywords.is_empty() => {
                if let Some((_, previous)) = keywords.last_mut() {
                    previous.push('\n');
                    previous.push_str(&v);
                }
            }
            Some(pair) => keywords.push(pair),
            None => keywords.push((String::new(), line.to_string())),
        }
    }

    let mut numbers = Numbers::new(lines, end_line);
    let max_angles = MAX_ANGLES as u64;

    let (_, lamp_count) = numbers.header_int("number of lamps", 0, u64::from(u32::MAX))?;
    let (_, lumens_per_lamp) = numbers.header_value("lumens per lamp")?;
    let (line, candela_multiplier) = numbers.header_value("candela multiplier")?;
    if candela_multiplier < 0.0 {
        return Err(IesError::new(
            line,
            format!("candela multiplier must be >= 0, found {candela_multiplier}"),
        ));
    }
    let (_, n_vertical) = numbers.header_int("number of vertical angles", 2, max_angles)?;
    let (_, n_horizontal) = numbers.header_int("number of horizontal angles", 1, max_angles)?;
    let (line, photometric_type) = numbers.header_int("photometric type", 0, 1000)?;
    match photometric_type {
        1 => {}
        2 | 3 => {
            let name = if photometric_type == 2 { "B" } else { "A" };
            return Err(IesError::new(
                line,
                format!(
                    "photometric type {photometric_type} (type {name}) is not supported; only type C (1) is"
                ),
            ));
        }
        other => {
            return Err(IesError::new(
                line,
                format!("photometric type must be 1 (type C), 2 (B) or 3 (A), found {other}"),
            ));
        }
    }
    let (line, units_type) = numbers.header_value("units type")?;
    let metres_per_unit = if units_type == 1.0 {
        0.3048
    } else if units_type == 2.0 {
        1.0
    } else {
        return Err(IesError::new(
            line,
            format!("units type must be 1 (feet) or 2 (metres), found {units_type}"),
        ));
    };
    let (_, width) = numbers.header_value("luminous width")?;
    let (_, length) = numbers.header_value("luminous length")?;
    let (_, height) = numbers.header_value("luminous height")?;
    let (line, ballast_factor) = numbers.header_value("ballast factor")?;
    if ballast_factor < 0.0 {
        return Err(IesError::new(
            line,
            format!("ballast factor must be >= 0, found {ballast_factor}"),
        ));
    }
    let (_, future_use) = numbers.header_value("ballast-lamp factor (future use)")?;
    let (_, input_watts) = numbers.header_value("input watts")?;

    // Both counts are at most MAX_ANGLES, so they fit in usize.
    let n_v = usize::try_from(n_vertical).unwrap_or(MAX_ANGLES);
    let n_h = usize::try_from(n_horizontal).unwrap_or(MAX_ANGLES);

    let vertical = numbers.list(n_v, "vertical angles")?;
    check_angles(&vertical, "vertical angles", 180.0)?;
    let horizontal_start = numbers.line();
    let horizontal = numbers.list(n_h, "horizontal angles")?;
    check_angles(&horizontal, "horizontal angles", 360.0)?;
    let horizontal_deg: Vec<f64> = horizontal.iter().map(|&(_, v)| v).collect();
    if classify(&horizontal_deg).is_none() {
        let first = horizontal_deg.first().copied().unwrap_or(0.0);
        let last = horizontal_deg.last().copied().unwrap_or(0.0);
        return Err(IesError::new(
            horizontal_start,
            format!(
                "horizontal angles must be the single angle 0, or run from 0 to 90, 0 to 180, \
                 90 to 270 or 0 to more than 180 (up to 360) degrees; found {first} to {last}"
            ),
        ));
    }

    let scale = candela_multiplier * ballast_factor;
    let mut candela = Vec::with_capacity(n_h);
    for h in &horizontal_deg {
        let row = numbers.list(n_v, &format!("candela values for horizontal angle {h}"))?;
        let mut scaled = Vec::with_capacity(n_v);
        for (line, v) in row {
            if !v.is_finite() || v < 0.0 {
                return Err(IesError::new(
                    line,
                    format!("candela values must be finite and >= 0, found {v}"),
                ));
            }
            let value = v * scale;
            if !value.is_finite() || value > MAX_CANDELA {
                return Err(IesError::new(
                    line,
                    format!(
                        "candela value {v} times multiplier and ballast factor is {value} cd, \
                         above the limit of {MAX_CANDELA:e} cd"
                    ),
                ));
            }
            scaled.push(value);
        }
        candela.push(scaled);
    }
    if let Some(&(line, extra)) = numbers.tokens.get(numbers.pos) {
        return Err(IesError::new(
            line,
            format!(
                "expected end of data after {n_h} × {n_v} candela values, found {} \
                 (do the angle counts in the header match the data?)",
                shown(extra)
            ),
        ));
    }

    Ok(IesProfile {
        vertical_deg: vertical.iter().map(|&(_, v)| v).collect(),
        horizontal_deg,
        candela,
        keywords,
        header: IesHeader {
            standard,
            // Range-checked to fit in u32 above.
            lamp_count: u32::try_from(lamp_count).unwrap_or(u32::MAX),
            lumens_per_lamp,
            candela_multiplier,
            photometric_type: 1,
            units_type: if metres_per_unit == 1.0 { 2 } else { 1 },
            width_m: width * metres_per_unit,
            length_m: length * metres_per_unit,
            height_m: height * metres_per_unit,
            ballast_factor,
            future_use,
            input_watts,
        },
    })
}

/// Bracketing indices and weight for `x` in the increasing `grid`:
/// `value = (1 − t)·v[i0] + t·v[i1]`. Clamps to the ends.
fn bracket(grid: &[f64], x: f64) -> (usize, usize, f64) {
    let n = grid.len();
    let k = grid.partition_point(|&g| g <= x);
    if k == 0 {
        return (0, 0, 0.0);
    }
    if k >= n {
        let last = n.saturating_sub(1);
        return (last, last, 0.0);
    }
    let (i0, i1) = (k - 1, k);
    let (g0, g1) = match (grid.get(i0), grid.get(i1)) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return (i0, i0, 0.0),
    };
    let t = if g1 > g0 {
        ((x - g0) / (g1 - g0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (i0, i1, t)
}

/// `∫_a^b I(γ) sin γ dγ` (γ in radians) for `I` linear from `ia` at `a` to
/// `ib` at `b`:
/// `= ia cos a − ib cos b + (ib − ia)(sin b − sin a)/(b − a)`,
/// evaluated with sum-to-product identities to limit cancellation.
fn linear_segment_sin_integral(a: f64, b: f64, ia: f64, ib: f64) -> f64 {
    let h = b - a;
    if h <= 0.0 {
        return 0.0;
    }
    let mid = 0.5 * (a + b);
    let s = (0.5 * h).sin();
    let cos_a_minus_cos_b = 2.0 * mid.sin() * s;
    let sin_b_minus_sin_a = 2.0 * mid.cos() * s;
    // ia cos a − ib cos b = ib (cos a − cos b) − (ib − ia) cos a
    ib * cos_a_minus_cos_b + (ib - ia) * (sin_b_minus_sin_a / h - a.cos())
}

impl IesProfile {
    /// The symmetry layout of [`horizontal_deg`](Self::horizontal_deg)
    /// (always `Some` for a profile returned by [`parse_ies`]).
    pub fn symmetry(&self) -> Option<HorizontalSymmetry> {
        classify(&self.horizontal_deg)
    }

    /// Value of the first keyword named `key` (ASCII case-insensitive,
    /// without brackets), e.g. `profile.keyword("MANUFAC")`.
    pub fn keyword(&self, key: &str) -> Option<&str> {
        self.keywords
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(key))
            .map(|(_, v)| v.as_str())
    }

    /// Maps an azimuth in degrees (`[0, 360)`) to `(i0, i1, t)` in the
    /// horizontal-angle table according to the symmetry.
    fn horizontal_lookup(&self, c_deg: f64) -> Option<(usize, usize, f64)> {
        let h = &self.horizontal_deg;
        let symmetry = self.symmetry()?;
        let c = match symmetry {
            HorizontalSymmetry::Rotational => return Some((0, 0, 0.0)),
            HorizontalSymmetry::Quadrant => {
                if c_deg <= 90.0 {
                    c_deg
                } else if c_deg <= 180.0 {
                    180.0 - c_deg
                } else if c_deg <= 270.0 {
                    c_deg - 180.0
                } else {
                    360.0 - c_deg
                }
            }
            HorizontalSymmetry::Bilateral => {
                if c_deg > 180.0 {
                    360.0 - c_deg
                } else {
                    c_deg
                }
            }
            HorizontalSymmetry::Bilateral90To270 => {
                if c_deg < 90.0 {
                    180.0 - c_deg
                } else if c_deg > 270.0 {
                    540.0 - c_deg
                } else {
                    c_deg
                }
            }
            HorizontalSymmetry::Full => {
                let last = *h.last()?;
                if c_deg > last {
                    let gap = 360.0 - last;
                    let t = if gap > 0.0 {
                        ((c_deg - last) / gap).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    return Some((h.len() - 1, 0, t));
                }
                c_deg
            }
        };
        Some(bracket(h, c))
    }

    /// Intensity of horizontal row `row` at vertical angle `gamma_deg`,
    /// linear in γ between vertical angles, 0 outside the vertical range.
    fn row_intensity(&self, row: usize, gamma_deg: f64) -> f64 {
        let Some(values) = self.candela.get(row) else {
            return 0.0;
        };
        let n = values.len().min(self.vertical_deg.len());
        let grid = self.vertical_deg.get(..n).unwrap_or(&[]);
        let (Some(&first), Some(&last)) = (grid.first(), grid.last()) else {
            return 0.0;
        };
        // A tiny tolerance absorbs degree/radian round-off at the ends.
        if gamma_deg < first - 1e-9 || gamma_deg > last + 1e-9 {
            return 0.0;
        }
        let (i0, i1, t) = bracket(grid, gamma_deg);
        let a = values.get(i0).copied().unwrap_or(0.0);
        let b = values.get(i1).copied().unwrap_or(0.0);
        a + (b - a) * t
    }

    /// Luminous intensity in candela in the direction (`gamma_rad`, `c_rad`):
    ///
    /// * `gamma_rad` — angle from the photometric axis in radians (0 = along
    ///   the axis, the type-C "nadir"); values outside `[0, π]` are folded
    ///   (a negative γ at azimuth C is the direction `|γ|` at `C + π`).
    /// * `c_rad` — azimuth around the axis in radians, from the C0
    ///   half-plane, any value (taken modulo 2π).
    ///
    /// Bilinear interpolation in (γ, C) measured in degrees, after mapping C
    /// into the file's range using its [`HorizontalSymmetry`]. Directions with
    /// γ below the first or beyond the last vertical angle have intensity 0.
    /// Returns 0 for non-finite input.
    pub fn intensity_cd(&self, gamma_rad: f64, c_rad: f64) -> f64 {
        let (gamma_deg, c_deg) = (gamma_rad.to_degrees(), c_rad.to_degrees());
        if !gamma_deg.is_finite() || !c_deg.is_finite() {
            return 0.0;
        }
        let mut gamma = gamma_deg.rem_euclid(360.0);
        let mut c = c_deg;
        if gamma > 180.0 {
            gamma = 360.0 - gamma;
            c += 180.0;
        }
        let mut c = c.rem_euclid(360.0);
        if c >= 360.0 {
            c = 0.0;
        }
        let Some((i0, i1, t)) = self.horizontal_lookup(c) else {
            return 0.0;
        };
        let a = self.row_intensity(i0, gamma);
        let b = self.row_intensity(i1, gamma);
        a + (b - a) * t
    }

    /// Largest tabulated intensity in candela (0 for an empty table).
    pub fn peak_cd(&self) -> f64 {
        self.candela
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
    }

    /// `∫ I(γ) sin γ dγ` over the vertical range for one horizontal row
    /// (exact for the piecewise-linear interpolant), in cd·sr per radian of C.
    fn row_integral(&self, row: usize) -> f64 {
        let Some(values) = self.candela.get(row) else {
            return 0.0;
        };
        let points: Vec<(f64, f64)> = self
            .vertical_deg
            .iter()
            .zip(values)
            .map(|(&g, &v)| (g.to_radians(), v))
            .collect();
        points
            .windows(2)
            .map(|w| match w {
                [(a, ia), (b, ib)] => linear_segment_sin_integral(*a, *b, *ia, *ib),
                _ => 0.0,
            })
            .sum()
    }

    /// Total luminous flux in lumens,
    ///
    /// `Φ = ∫∫ I(γ, C) sin γ dγ dC` over the whole sphere,
    ///
    /// integrating the same bilinear interpolant that
    /// [`intensity_cd`](Self::intensity_cd) evaluates: exactly per vertical
    /// segment (`I` linear in γ times `sin γ` has a closed form), then by the
    /// trapezoid rule in C (exact, since `I` is linear in C between planes),
    /// and multiplied out over the full circle by the symmetry.
    pub fn flux_lm(&self) -> f64 {
        let Some(symmetry) = self.symmetry() else {
            return self.flux_lm_brute_force();
        };
        let rows: Vec<f64> = (0..self.horizontal_deg.len())
            .map(|i| self.row_integral(i))
            .collect();
        let trapezoid = |from: usize, to: usize, span_rad: f64| {
            let a = rows.get(from).copied().unwrap_or(0.0);
            let b = rows.get(to).copied().unwrap_or(0.0);
            0.5 * span_rad * (a + b)
        };
        let over_table: f64 = self
            .horizontal_deg
            .windows(2)
            .enumerate()
            .map(|(i, w)| match w {
                [c0, c1] => trapezoid(i, i + 1, (c1 - c0).to_radians()),
                _ => 0.0,
            })
            .sum();
        match symmetry {
            HorizontalSymmetry::Rotational => 2.0 * PI * rows.first().copied().unwrap_or(0.0),
            HorizontalSymmetry::Quadrant => 4.0 * over_table,
            HorizontalSymmetry::Bilateral | HorizontalSymmetry::Bilateral90To270 => {
                2.0 * over_table
            }
            HorizontalSymmetry::Full => {
                let last = self.horizontal_deg.last().copied().unwrap_or(360.0);
                let n = self.horizontal_deg.len();
                over_table + trapezoid(n - 1, 0, (360.0 - last).max(0.0).to_radians())
            }
        }
    }

    /// Fallback for tables whose horizontal angles match no symmetry (only
    /// possible if the public fields were edited): midpoint rule on a
    /// 0.25° × 1° grid over the sphere.
    fn flux_lm_brute_force(&self) -> f64 {
        let (n_gamma, n_c) = (720, 360);
        let (d_gamma, d_c) = (PI / f64::from(n_gamma), 2.0 * PI / f64::from(n_c));
        let mut total = 0.0;
        for i in 0..n_gamma {
            let gamma = (f64::from(i) + 0.5) * d_gamma;
            let ring: f64 = (0..n_c)
                .map(|j| self.intensity_cd(gamma, (f64::from(j) + 0.5) * d_c))
                .sum();
            total += ring * gamma.sin() * d_gamma * d_c;
        }
        total
    }

    /// The vertical angle γ in degrees, in the half-plane at azimuth
    /// `c_rad`, at which the intensity first falls to `fraction` of that
    /// half-plane's maximum, searching outward from the angle of the
    /// maximum. Linear in γ between table angles, as
    /// [`intensity_cd`](Self::intensity_cd). `None` if `fraction` is not in
    /// `(0, 1)`, the half-plane is dark, or it never falls that far within
    /// the table (the end of the table counts as a fall to 0 only if the
    /// last angle is below 180°).
    pub fn angle_at_fraction_deg(&self, c_rad: f64, fraction: f64) -> Option<f64> {
        if fraction.is_nan() || fraction <= 0.0 || fraction >= 1.0 {
            return None;
        }
        let samples: Vec<(f64, f64)> = self
            .vertical_deg
            .iter()
            .map(|&g| (g, self.intensity_cd(g.to_radians(), c_rad)))
            .collect();
        let (peak_index, peak) =
            samples.iter().enumerate().fold(
                (0, 0.0),
                |best, (i, &(_, v))| if v > best.1 { (i, v) } else { best },
            );
        if peak <= 0.0 {
            return None;
        }
        let threshold = fraction * peak;
        let after_peak = samples.get(peak_index..)?;
        let crossing = after_peak.windows(2).find_map(|pair| match pair {
            [(g0, v0), (g1, v1)] if *v1 <= threshold => {
                let t = if v0 > v1 {
                    (v0 - threshold) / (v0 - v1)
                } else {
                    0.0
                };
                Some(g0 + t.clamp(0.0, 1.0) * (g1 - g0))
            }
            _ => None,
        });
        if crossing.is_some() {
            return crossing;
        }
        // Past the last vertical angle the intensity is 0.
        let &(last_gamma, _) = samples.last()?;
        (last_gamma < 180.0).then_some(last_gamma)
    }

    /// Full angle in degrees in the C0–C180 plane at which the intensity
    /// is `fraction` of the peak: `γ(C0) + γ(C180)` from
    /// [`angle_at_fraction_deg`](Self::angle_at_fraction_deg). For a
    /// distribution peaking on the axis, `fraction = 0.5` gives the beam
    /// angle and `0.1` the field angle as GDTF and IES define them.
    pub fn full_angle_at_fraction_deg(&self, fraction: f64) -> Option<f64> {
        let a = self.angle_at_fraction_deg(0.0, fraction)?;
        let b = self.angle_at_fraction_deg(PI, fraction)?;
        Some(a + b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const NARROW_SPOT: &str = include_str!("../../../../scenes/ies/narrow_spot.ies");
    const WIDE_FLOOD: &str = include_str!("../../../../scenes/ies/wide_flood.ies");
    const ASYMMETRIC_WASH: &str = include_str!("../../../../scenes/ies/asymmetric_wash.ies");

    fn parse(text: &str) -> IesProfile {
        match parse_ies(text) {
            Ok(p) => p,
            Err(e) => panic!("unexpected parse error: {e}"),
        }
    }

    fn parse_err(text: &str) -> IesError {
        match parse_ies(text) {
            Ok(_) => panic!("expected a parse error"),
            Err(e) => e,
        }
    }

    /// Independent check: midpoint rule over (γ, C) using only
    /// `intensity_cd`, `n` × `2n` cells.
    fn brute_flux(p: &IesProfile, n: u32) -> f64 {
        let d_gamma = PI / f64::from(n);
        let d_c = 2.0 * PI / f64::from(2 * n);
        let mut total = 0.0;
        for i in 0..n {
            let gamma = (f64::from(i) + 0.5) * d_gamma;
            for j in 0..2 * n {
                let c = (f64::from(j) + 0.5) * d_c;
                total += p.intensity_cd(gamma, c) * gamma.sin() * d_gamma * d_c;
            }
        }
        total
    }

    /// Builds an IES file from parts.
    fn ies(header: &str, vertical: &[f64], horizontal: &[f64], candela: &[Vec<f64>]) -> String {
        let join = |v: &[f64]| {
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut s = String::from("IESNA:LM-63-2002\n[TEST] unit test\nTILT=NONE\n");
        s.push_str(header);
        s.push('\n');
        s.push_str(&join(vertical));
        s.push('\n');
        s.push_str(&join(horizontal));
        s.push('\n');
        for row in candela {
            s.push_str(&join(row));
            s.push('\n');
        }
        s
    }

    fn header_line(n_v: usize, n_h: usize) -> String {
        format!("1 -1 1 {n_v} {n_h} 1 2 0 0 0\n1 1 10")
    }

    /// Uniform 1000 cd over a 0–30° cone (rotationally symmetric).
    fn uniform_cone() -> String {
        let vertical: Vec<f64> = (0..=6).map(|i| f64::from(i) * 5.0).collect();
        ies(&header_line(7, 1), &vertical, &[0.0], &[vec![1000.0; 7]])
    }

    #[test]
    fn uniform_cone_flux_matches_closed_form() {
        let p = parse(&uniform_cone());
        let expected = 2.0 * PI * 1000.0 * (1.0 - 30f64.to_radians().cos());
        assert!(
            (p.flux_lm() / expected - 1.0).abs() < 1e-12,
            "{} vs {expected}",
            p.flux_lm()
        );
        assert!((brute_flux(&p, 720) / expected - 1.0).abs() < 0.005);
        assert_eq!(p.peak_cd(), 1000.0);
        assert_eq!(p.intensity_cd(10f64.to_radians(), 1.0), 1000.0);
        assert_eq!(p.intensity_cd(30f64.to_radians(), 0.0), 1000.0);
        assert_eq!(p.intensity_cd(30.01f64.to_radians(), 0.0), 0.0);
        assert_eq!(p.intensity_cd(PI, 0.0), 0.0);
    }

    #[test]
    fn narrow_spot_example() {
        let p = parse(NARROW_SPOT);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Rotational));
        assert_eq!(p.header.standard.as_deref(), Some("IESNA:LM-63-2002"));
        assert_eq!(p.keyword("manufac"), Some("SCAENA examples"));
        assert!(p.keyword("TEST").is_some());
        assert!(p.keyword("LUMCAT").is_some());
        assert!(
            p.keyword("LUMINAIRE")
                .is_some_and(|v| v.to_lowercase().contains("synthetic"))
        );
        assert!((p.peak_cd() - 20000.0).abs() < 1e-9);
        assert!((p.intensity_cd(0.0, 0.0) - 20000.0).abs() < 1e-9);
        // Rotational symmetry: any azimuth gives the same value.
        let g = 7f64.to_radians();
        for c in [0.0, 1.0, 2.5, -4.0, 100.0] {
            assert_eq!(p.intensity_cd(g, c), p.intensity_cd(g, 0.0));
        }
        // I = I0 cos^n γ with 50 % at 10°: closed-form flux 2π I0 / (n + 1).
        let n = 0.5f64.ln() / 10f64.to_radians().cos().ln();
        let expected = 2.0 * PI * 20000.0 / (n + 1.0);
        assert!(
            (p.flux_lm() / expected - 1.0).abs() < 0.005,
            "{} vs {expected}",
            p.flux_lm()
        );
        let beam = p.full_angle_at_fraction_deg(0.5).expect("has a beam");
        assert!((beam - 20.0).abs() < 0.5, "beam {beam}");
    }

    #[test]
    fn wide_flood_example() {
        let p = parse(WIDE_FLOOD);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Rotational));
        assert_eq!(p.header.candela_multiplier, 10.0);
        // The file stores I/10; the multiplier restores 4000 cd.
        assert!((p.peak_cd() - 4000.0).abs() < 1e-9);
        let n = 0.5f64.ln() / 30f64.to_radians().cos().ln();
        let expected = 2.0 * PI * 4000.0 / (n + 1.0);
        assert!(
            (p.flux_lm() / expected - 1.0).abs() < 0.005,
            "{} vs {expected}",
            p.flux_lm()
        );
        let beam = p.full_angle_at_fraction_deg(0.5).expect("has a beam");
        assert!((beam - 60.0).abs() < 0.5, "beam {beam}");
        // Upper hemisphere is dark.
        assert_eq!(p.intensity_cd(120f64.to_radians(), 0.3), 0.0);
    }

    #[test]
    fn asymmetric_wash_example() {
        let p = parse(ASYMMETRIC_WASH);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral));
        assert_eq!(p.horizontal_deg.len(), 9);
        assert!(
            p.keyword("MORE").is_none(),
            "[MORE] is folded into the previous keyword"
        );
        assert!(p.keyword("OTHER").is_some_and(|v| v.contains('\n')));
        // Peak of the tilted lobe on the C0 side at γ = 15°.
        assert!((p.peak_cd() - 3000.0).abs() < 1e-9);
        assert!((p.intensity_cd(15f64.to_radians(), 0.0) - 3000.0).abs() < 1e-9);
        // Bilateral symmetry: C and 360° − C agree; C0 and C180 differ.
        for c_deg in [10.0, 45.0, 100.0, 170.0] {
            for g_deg in [5.0, 20.0, 47.0] {
                let a = p.intensity_cd(f64::to_radians(g_deg), f64::to_radians(c_deg));
                let b = p.intensity_cd(f64::to_radians(g_deg), f64::to_radians(360.0 - c_deg));
                assert!(
                    (a - b).abs() < 1e-9 * a.max(1.0),
                    "C = {c_deg}, γ = {g_deg}"
                );
            }
        }
        let toward = p.intensity_cd(40f64.to_radians(), 0.0);
        let away = p.intensity_cd(40f64.to_radians(), PI);
        assert!(toward > 2.0 * away, "{toward} vs {away}");
        // Negative gamma in the C0 plane is the C180 half-plane.
        let g = 30f64.to_radians();
        assert!((p.intensity_cd(-g, 0.0) - p.intensity_cd(g, PI)).abs() < 1e-9);
        // Flux agrees with an independent integration of the interpolant.
        let flux = p.flux_lm();
        let brute = brute_flux(&p, 720);
        assert!((flux / brute - 1.0).abs() < 0.005, "{flux} vs {brute}");
        // And with the analytic cos^n lobe it samples (22.5° C grid, 5° γ grid).
        let n = 0.5f64.ln() / 35f64.to_radians().cos().ln();
        let analytic = 2.0 * PI * 3000.0 / (n + 1.0);
        assert!(
            (flux / analytic - 1.0).abs() < 0.005,
            "{flux} vs {analytic}"
        );
    }

    /// A profile whose intensity depends on C, for the symmetry layouts.
    fn c_dependent(horizontal: &[f64]) -> IesProfile {
        let vertical = [0.0, 30.0, 60.0, 90.0];
        let rows: Vec<Vec<f64>> = horizontal
            .iter()
            .map(|h| vec![100.0 + h, 80.0 + h, 40.0 + h, 0.0])
            .collect();
        parse(&ies(
            &header_line(4, horizontal.len()),
            &vertical,
            horizontal,
            &rows,
        ))
    }

    #[test]
    fn quadrant_symmetry() {
        let p = c_dependent(&[0.0, 45.0, 90.0]);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Quadrant));
        let g = 30f64.to_radians();
        let at = |c_deg: f64| p.intensity_cd(g, c_deg.to_radians());
        assert!((at(30.0) - 110.0).abs() < 1e-9);
        for mirrored in [150.0, 210.0, 330.0, -30.0] {
            assert!((at(mirrored) - at(30.0)).abs() < 1e-9, "{mirrored}");
        }
        assert!((at(90.0) - 170.0).abs() < 1e-9);
        assert!((at(270.0) - 170.0).abs() < 1e-9);
        assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
    }

    #[test]
    fn bilateral_90_to_270_symmetry() {
        let p = c_dependent(&[90.0, 180.0, 270.0]);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Bilateral90To270));
        let g = 0.0;
        let at = |c_deg: f64| p.intensity_cd(g, c_deg.to_radians());
        // C = 0 mirrors to 180, C = 45 to 135, C = 315 to 225.
        assert!((at(0.0) - 280.0).abs() < 1e-9);
        assert!((at(45.0) - at(135.0)).abs() < 1e-9);
        assert!((at(315.0) - at(225.0)).abs() < 1e-9);
        assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
    }

    #[test]
    fn full_circle_wraps_round() {
        let p = c_dependent(&[0.0, 90.0, 180.0, 270.0]);
        assert_eq!(p.symmetry(), Some(HorizontalSymmetry::Full));
        let at = |c_deg: f64| p.intensity_cd(0.0, c_deg.to_radians());
        assert!((at(270.0) - 370.0).abs() < 1e-9);
        // Halfway between 270 (370 cd) and 360 ≡ 0 (100 cd).
        assert!((at(315.0) - 235.0).abs() < 1e-9);
        assert!((at(-45.0) - 235.0).abs() < 1e-9);
        assert!((p.flux_lm() / brute_flux(&p, 720) - 1.0).abs() < 0.005);
        let q = c_dependent(&[0.0, 120.0, 240.0, 360.0]);
        assert_eq!(q.symmetry(), Some(HorizontalSymmetry::Full));
        assert!((q.flux_lm() / brute_flux(&q, 720) - 1.0).abs() < 0.005);
    }

    #[test]
    fn multiplier_and_ballast_factor_are_applied() {
        let text = ies(
            "1 1000 2.5 2 1 1 1 1 2 0.5\n0.8 1 100",
            &[0.0, 90.0],
            &[0.0],
            &[vec![10.0, 0.0]],
        );
        let p = parse(&text);
        assert!((p.peak_cd() - 20.0).abs() < 1e-12);
        assert_eq!(p.header.units_type, 1);
        assert!((p.header.width_m - 0.3048).abs() < 1e-12);
        assert!((p.header.length_m - 0.6096).abs() < 1e-12);
        assert_eq!(p.header.lumens_per_lamp, 1000.0);
        assert_eq!(p.header.input_watts, 100.0);
        assert_eq!(p.header.ballast_factor, 0.8);
    }

    #[test]
    fn numbers_may_be_split_and_comma_separated() {
        let text = "TILT=NONE\r\n1,-1,1,3\r\n1 1 2 0 0 0 1\r\n1\r\n10 0,20,\r\n40 0\r\n5 ,5, 0\r\n";
        let p = parse(text);
        assert_eq!(p.header.standard, None);
        assert_eq!(p.vertical_deg, vec![0.0, 20.0, 40.0]);
        assert_eq!(p.candela, vec![vec![5.0, 5.0, 0.0]]);
        assert_eq!(p.header.input_watts, 10.0);
    }

    #[test]
    fn lm63_1986_free_text_and_2019_standard_line() {
        let p = parse(
            "Some lab\nSome luminaire\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 1\n",
        );
        assert_eq!(p.keywords.len(), 2);
        assert_eq!(p.keywords.first().map(|k| k.0.as_str()), Some(""));
        let p = parse(
            "IES:LM-63-2019\n[TEST] x\n[MORE] y\nTILT = none\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 1\n",
        );
        assert_eq!(p.header.standard.as_deref(), Some("IES:LM-63-2019"));
        assert_eq!(p.keyword("test"), Some("x\ny"));
    }

    #[test]
    fn malformed_inputs_give_line_numbers() {
        let good = uniform_cone();
        // Line 4 is the first numeric header line, 6 the vertical angles,
        // 7 the horizontal angles, 8 the candela values.
        let cases: Vec<(String, usize, &str)> = vec![
            (
                good.replace("TILT=NONE", "TILT=INCLUDE"),
                3,
                "TILT=INCLUDE is not supported",
            ),
            (
                good.replace("TILT=NONE", "TILT=lamp.tlt"),
                3,
                "only TILT=NONE",
            ),
            (good.replace("TILT=NONE\n", ""), 7, "expected a TILT= line"),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 7 x"),
                4,
                "expected number of horizontal angles (a number), found \"x\"",
            ),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 9 1"),
                7,
                "vertical angles must increase, found 0 after 30",
            ),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 7 2"),
                8,
                "horizontal angles must be between 0 and 360 degrees",
            ),
            (
                good.replace("1000 1000 1000 1000", "1000 1000 1000"),
                8,
                "expected 7 candela values for horizontal angle 0, found 6 numbers before end of file",
            ),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 5 1"),
                6,
                "horizontal angles must",
            ),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 10001 1"),
                4,
                "number of vertical angles must be a whole number from 2 to 10000",
            ),
            (
                good.replace("1 -1 1 7 1", "1 -1 1 7 20000"),
                4,
                "number of horizontal angles must be a whole number from 1 to 10000",
            ),
            (good.replace("1 -1 1 7 1 1", "1 -1 1 7 1 2"), 4, "type B"),
            (
                good.replace("1 -1 1 7 1 1 2", "1 -1 1 7 1 1 3"),
                4,
                "units type must be 1 (feet) or 2 (metres)",
            ),
            (
                good.replace("0 5 10", "0 10 5"),
                6,
                "vertical angles must increase",
            ),
            (
                good.replace("0 5 10", "0 NaN 10"),
                6,
                "vertical angles must be finite",
            ),
            (
                good.replace("1000 1000 1000", "1000 -3 1000"),
                8,
                "candela values must be finite and >= 0, found -3",
            ),
            (
                good.replace("1000 1000 1000", "1000 nan 1000"),
                8,
                "candela values must be finite and >= 0, found NaN",
            ),
            (
                good.replace("1000 1000 1000", "1000 inf 1000"),
                8,
                "candela values must be finite and >= 0, found inf",
            ),
            (
                good.replace("1000 1000 1000", "1000 1e400 1000"),
                8,
                "candela values must be finite",
            ),
            (
                good.replace("1000 1000 1000", "1000 1e25 1000"),
                8,
                "above the limit",
            ),
            (format!("{good}7\n"), 9, "expected end of data"),
            (
                good.replace("\n1 1 10\n", "\ninf 1 10\n"),
                5,
                "ballast factor must be a finite number",
            ),
        ];
        for (text, line, needle) in cases {
            let e = parse_err(&text);
            assert_eq!(e.line, line, "{e} (wanted line {line}: {needle})");
            assert!(e.to_string().contains(needle), "{e} (wanted {needle})");
            assert!(e.to_string().starts_with(&format!("line {line}: ")));
        }
    }

    #[test]
    fn truncated_file_reports_count_found() {
        let good = uniform_cone();
        // Cut in the middle of the vertical angles (after "0 5 10").
        let cut = good.find("0 5 10").map_or(0, |i| i + 6);
        let e = parse_err(good.get(..cut).unwrap_or(""));
        assert_eq!(
            e.to_string(),
            "line 6: expected 7 vertical angles, found 3 numbers before end of file"
        );
        // Every prefix of the file is an error or (for the whole file) a success.
        for end in 0..good.len() {
            let prefix = good.get(..end).unwrap_or("");
            if let Ok(p) = parse_ies(prefix) {
                // Only possible when just the final digits/newline are cut.
                assert_eq!(p.vertical_deg.len(), 7);
            }
        }
    }

    #[test]
    fn empty_and_garbage_inputs() {
        assert_eq!(parse_err("").line, 1);
        assert!(parse_err("").message.contains("TILT"));
        assert!(
            parse_err("TILT=NONE")
                .message
                .contains("expected number of lamps, found end of file")
        );
        assert!(
            parse_err("\u{feff}TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n")
                .message
                .contains("candela")
        );
        let huge = format!(
            "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 {}\n",
            "9".repeat(400)
        );
        assert!(parse_err(&huge).message.contains("finite"));
        let long_token = format!(
            "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0 1 1 0\n0 90\n0\n1 {}\n",
            "x".repeat(400)
        );
        assert!(parse_err(&long_token).to_string().len() < 200);
    }

    #[test]
    fn intensity_handles_odd_angles() {
        let p = parse(ASYMMETRIC_WASH);
        for (g, c) in [
            (f64::NAN, 0.0),
            (0.0, f64::INFINITY),
            (f64::MAX, 1.0),
            (1.0, -f64::MAX),
            (-1e-300, -1e-300),
            (7.0 * PI, 3.0),
        ] {
            let v = p.intensity_cd(g, c);
            assert!(v.is_finite() && v >= 0.0, "({g}, {c}) -> {v}");
        }
        assert_eq!(p.intensity_cd(f64::NAN, 0.0), 0.0);
        // γ = 2π + x is the same direction as x.
        let a = p.intensity_cd(0.3, 0.2);
        let b = p.intensity_cd(0.3 + 2.0 * PI, 0.2);
        assert!((a - b).abs() < 1e-6 * a);
    }

    #[test]
    fn edited_profiles_do_not_panic() {
        let mut p = parse(ASYMMETRIC_WASH);
        p.candela.truncate(2);
        if let Some(row) = p.candela.first_mut() {
            row.truncate(3);
        }
        let _ = p.intensity_cd(0.5, 2.0);
        let _ = p.flux_lm();
        p.horizontal_deg = vec![10.0, 20.0];
        assert_eq!(p.symmetry(), None);
        assert_eq!(p.intensity_cd(0.5, 2.0), 0.0);
        assert_eq!(p.flux_lm(), 0.0);
        p.vertical_deg.clear();
        p.horizontal_deg.clear();
        p.candela.clear();
        assert_eq!(p.peak_cd(), 0.0);
        assert_eq!(p.intensity_cd(0.0, 0.0), 0.0);
        assert_eq!(p.angle_at_fraction_deg(0.0, 0.5), None);
    }

    fn check_profile(p: &IesProfile) {
        let peak = p.peak_cd();
        for (g, c) in [(0.0, 0.0), (0.3, 1.0), (1.5, 4.0), (3.0, -2.0), (-0.7, 9.0)] {
            let v = p.intensity_cd(g, c);
            assert!(v.is_finite() && v >= 0.0 && v <= peak * (1.0 + 1e-12) + 1e-300);
        }
        let flux = p.flux_lm();
        assert!(flux.is_finite() && flux >= -1e-9 * peak.max(1.0));
        let _ = p.full_angle_at_fraction_deg(0.5);
    }

    #[derive(Debug, Clone)]
    enum Edit {
        Replace(usize, char),
        Delete(usize, usize),
        Insert(usize, String),
    }

    fn edit_strategy() -> impl Strategy<Value = Edit> {
        let interesting = prop::sample::select(vec![
            "0", "-", "-1", ",", " ", "\n", "nan", "inf", "1e999", "99999", "10001", "x", "[", "]",
            "TILT=", "INCLUDE", ".", "e", "\r", "\u{feff}", "é", "180", "360", "0.0",
        ]);
        prop_oneof![
            (any::<usize>(), any::<char>()).prop_map(|(i, c)| Edit::Replace(i, c)),
            (any::<usize>(), 0usize..40).prop_map(|(i, n)| Edit::Delete(i, n)),
            (any::<usize>(), interesting).prop_map(|(i, s)| Edit::Insert(i, s.to_string())),
        ]
    }

    fn apply(text: &str, edits: &[Edit]) -> String {
        let mut chars: Vec<char> = text.chars().collect();
        for e in edits {
            let len = chars.len().max(1);
            match e {
                Edit::Replace(i, c) => {
                    if let Some(slot) = chars.get_mut(i % len) {
                        *slot = *c;
                    }
                }
                Edit::Delete(i, n) => {
                    let start = (i % len).min(chars.len());
                    let end = (start + n).min(chars.len());
                    chars.drain(start..end);
                }
                Edit::Insert(i, s) => {
                    let at = (i % len).min(chars.len());
                    for (k, c) in s.chars().enumerate() {
                        chars.insert(at + k, c);
                    }
                }
            }
        }
        chars.into_iter().collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn random_strings_never_panic(s in ".{0,400}") {
            if let Ok(p) = parse_ies(&s) {
                check_profile(&p);
            }
        }

        #[test]
        fn random_numeric_soup_never_panics(s in "(TILT=NONE\n)?[0-9 ,.\\-e\n]{0,300}") {
            if let Ok(p) = parse_ies(&s) {
                check_profile(&p);
            }
        }

        #[test]
        fn mutated_valid_files_never_panic(
            which in 0usize..4,
            edits in prop::collection::vec(edit_strategy(), 1..6),
        ) {
            let base = match which {
                0 => NARROW_SPOT.to_string(),
                1 => WIDE_FLOOD.to_string(),
                2 => ASYMMETRIC_WASH.to_string(),
                _ => uniform_cone(),
            };
            let text = apply(&base, &edits);
            match parse_ies(&text) {
                Ok(p) => check_profile(&p),
                Err(e) => prop_assert!(e.line >= 1 && e.line <= text.split('\n').count().max(1)),
            }
        }

        #[test]
        fn intensity_is_finite_for_any_direction(g in any::<f64>(), c in any::<f64>()) {
            let p = parse(ASYMMETRIC_WASH);
            let v = p.intensity_cd(g, c);
            prop_assert!(v.is_finite() && v >= 0.0);
        }
    }
}
