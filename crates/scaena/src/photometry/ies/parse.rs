//! Reading IES LM-63 text into an [`IesProfile`] (LM-63-1986, -1991,
//! -1995, -2002 and -2019 layouts), with errors that name the line.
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
//! span one of the type-C symmetry layouts ([`HorizontalSymmetry`](super::HorizontalSymmetry)), candela
//! values must be `>= 0` and, after scaling, at most [`MAX_CANDELA`]. Extra
//! numbers after the candela block are an error (they mean the counts in the
//! header do not match the data).

use super::{IesHeader, IesProfile, classify};
use crate::photometry::angles::{self, AngleRange};
use crate::photometry::tokens::{self, Tokens, shown};
use crate::scene::num;

/// Largest accepted number of vertical or horizontal angles.
pub const MAX_ANGLES: usize = 10_000;

/// Largest accepted intensity after applying multiplier and ballast factor,
/// in candela. (The brightest real searchlights are around 1e9 cd; the
/// limit keeps all integrals far from floating-point overflow.)
pub const MAX_CANDELA: f64 = 1e20;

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

/// The numeric block: tokens split at whitespace and commas, each with its
/// line number.
struct Numbers<'a> {
    tokens: Tokens<'a>,
    end_line: usize,
}

/// A token as a number (possibly non-finite), or the error naming `what`.
fn read_number(line: usize, text: &str, what: &str) -> Result<f64, IesError> {
    text.parse::<f64>().map_err(|_| {
        IesError::new(
            line,
            format!("expected {what} (a number), found {}", shown(text)),
        )
    })
}

impl<'a> Numbers<'a> {
    fn new(lines: impl Iterator<Item = (usize, &'a str)>, end_line: usize) -> Self {
        Self {
            tokens: Tokens::new(lines, ',', end_line),
            end_line,
        }
    }

    /// Line of the next token, or the last line if none is left.
    fn line(&self) -> usize {
        self.tokens.line()
    }

    /// Next number (possibly non-finite) and its line, or `None` at end of
    /// input. Errors if the token is not a number.
    fn next_raw(&mut self, what: &str) -> Result<Option<(usize, f64)>, IesError> {
        let Some((line, text)) = self.tokens.next_token() else {
            return Ok(None);
        };
        read_number(line, text, what).map(|v| Some((line, v)))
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
        self.tokens.list(
            n,
            what,
            |line, text| read_number(line, text, what),
            IesError::new,
        )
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

/// Validates an angle list: finite, within `0..=max`, strictly increasing.
fn check_angles(values: &[(usize, f64)], what: &str, max: f64) -> Result<(), IesError> {
    let words = format!("between 0 and {max} degrees for type C photometry");
    let range = AngleRange {
        max,
        max_open: false,
        words: &words,
    };
    angles::check_angles(values, what, &range, IesError::new)
}

/// Parses the text of an IES LM-63 file (see the module documentation for
/// what is accepted).
///
/// # Errors
///
/// [`IesError`] with the 1-based line number and a description of what was
/// expected, for anything malformed or unsupported. Never panics.
pub fn parse_ies(text: &str) -> Result<IesProfile, IesError> {
    let text = tokens::without_bom(text);
    let mut lines = tokens::lines(text).enumerate().map(|(i, l)| (i + 1, l));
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
            format!(
                "candela multiplier must be >= 0, found {}",
                num(candela_multiplier)
            ),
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
            format!("ballast factor must be >= 0, found {}", num(ballast_factor)),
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
        let scaled = tokens::scaled_row(
            row,
            scale,
            |v| format!("candela values must be finite and >= 0, found {}", num(v)),
            |v, value| {
                format!(
                    "candela value {v} times multiplier and ballast factor is {value} cd, \
                     above the limit of {MAX_CANDELA:e} cd"
                )
            },
            IesError::new,
        )?;
        candela.push(scaled);
    }
    if let Some((line, extra)) = numbers.tokens.peek() {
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
