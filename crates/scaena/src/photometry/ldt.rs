//! EULUMDAT (`.ldt`) photometric files, read into the same [`IesProfile`]
//! an IES LM-63 file becomes, so that everything downstream (rendering, the
//! flux integral, beam angles) treats both formats alike.
//!
//! # File layout (one field per line, as Stockmar's 1990 description)
//!
//! | line | field |
//! |---|---|
//! | 1 | company / databank / version (text) |
//! | 2 | type indicator `Ityp` (0–3) |
//! | 3 | symmetry indicator `Isym` (0–4) |
//! | 4 | `Mc`, number of C-planes from 0° to 360° |
//! | 5 | `Dc`, distance between C-planes (0 if not equidistant) |
//! | 6 | `Ng`, number of γ angles per C-plane |
//! | 7 | `Dg`, distance between γ angles (0 if not equidistant) |
//! | 8–12 | report number, luminaire name, luminaire number, file name, date/user (text) |
//! | 13–15 | luminaire length/diameter, width, height (mm) |
//! | 16–21 | luminous area length/diameter, width, heights at C0, C90, C180, C270 (mm) |
//! | 22 | downward flux fraction (%) |
//! | 23 | light output ratio (%) |
//! | 24 | conversion factor for the luminous intensities |
//! | 25 | tilt during measurement (°) |
//! | 26 | `n`, number of standard lamp sets (1–20) |
//! | then, `n` lines each | number of lamps, lamp type (text), total lamp flux (lm), colour, colour rendering (text), wattage (W) |
//! | then | 10 direct ratios, `Mc` C angles, `Ng` γ angles, the intensities |
//!
//! The numeric tail (direct ratios, angles, intensities) may be written one
//! value per line, as the format says, or several per line. Numbers may use
//! a decimal comma (`12,5`). Every number is checked; an error names the
//! line it is on.
//!
//! # Symmetry and which C-planes are stored
//!
//! * `Isym = 0`: no symmetry, all `Mc` planes (C0 … 360° − Dc).
//! * `Isym = 1`: rotationally symmetric, one plane.
//! * `Isym = 2`: symmetric about the C0–C180 plane, planes C0 … C180.
//! * `Isym = 3`: symmetric about the C90–C270 plane, planes C270 … C360/C0 …
//!   C90 (the `Mc1 = 3·Mc/4 + 1` … `Mc1 + Mc/2` of the format, wrapping
//!   round), read as `I(C) = I(180° − C)`.
//! * `Isym = 4`: symmetric about both planes, planes C0 … C90.
//!
//! # Units
//!
//! Intensities are given in cd per 1000 lm of lamp flux. SCAENA's profile
//! holds candela: `I = value · conversion factor · Φ / 1000`, with `Φ` the
//! total flux of the first lamp set (its absolute value: files with absolute
//! photometry write a negative lamp count and the luminaire's flux).
//!
//! # Orientation
//!
//! EULUMDAT and IES type C use the same (C, γ) system of CIE 121: γ = 0 along
//! the photometric axis (nadir for a downlight), C counted counter-clockwise
//! seen from above the luminaire, C0 along its length. SCAENA puts C0 along
//! the fixture's up and C90 along up × aim for both formats
//! (docs/STAGES.md, "EULUMDAT profiles").

use super::angles::{self, AngleRange};
use super::ies::{IesHeader, IesProfile, MAX_CANDELA};
use super::tokens::{self, Tokens, shown};
use crate::scene::num;

/// Largest accepted `Mc` or `Ng` (the format allows 721 and 361).
pub const MAX_LDT_ANGLES: usize = 10_000;

/// A EULUMDAT parse error, with the 1-based line it refers to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct LdtError {
    /// 1-based line number in the input text.
    pub line: usize,
    /// What was expected or what is wrong.
    pub message: String,
}

impl LdtError {
    fn new(line: usize, message: impl Into<String>) -> Self {
        Self {
            line,
            message: message.into(),
        }
    }
}

/// A number as EULUMDAT writers spell it: a decimal point or a decimal
/// comma.
fn number(text: &str) -> Option<f64> {
    let t = text.trim();
    if t.is_empty() {
        return None;
    }
    let parsed = if t.contains(',') && !t.contains('.') {
        t.replace(',', ".").parse::<f64>().ok()
    } else {
        t.parse::<f64>().ok()
    };
    parsed.filter(|v| v.is_finite())
}

/// The header: one field per line.
struct Lines<'a> {
    lines: Vec<&'a str>,
    pos: usize,
}

impl<'a> Lines<'a> {
    /// 1-based number of the next line.
    fn line_no(&self) -> usize {
        self.pos + 1
    }

    fn text(&mut self, what: &str) -> Result<(usize, &'a str), LdtError> {
        let no = self.line_no();
        let Some(&line) = self.lines.get(self.pos) else {
            return Err(LdtError::new(
                self.lines.len().max(1),
                format!("expected {what} on line {no}, found end of file"),
            ));
        };
        self.pos += 1;
        Ok((no, line.trim()))
    }

    fn value(&mut self, what: &str) -> Result<(usize, f64), LdtError> {
        let (no, t) = self.text(what)?;
        number(t).map(|v| (no, v)).ok_or_else(|| {
            LdtError::new(
                no,
                format!("expected {what} (a finite number), found {}", shown(t)),
            )
        })
    }

    fn int(&mut self, what: &str, min: i64, max: i64) -> Result<(usize, i64), LdtError> {
        let (no, v) = self.value(what)?;
        if v.fract() != 0.0 || v < min as f64 || v > max as f64 {
            return Err(LdtError::new(
                no,
                format!("{what} must be a whole number from {min} to {max}, found {v}"),
            ));
        }
        // Integral and in range, so exact.
        Ok((no, v as i64))
    }
}

/// `n` numbers of the numeric tail (decimal point or comma, finite).
fn tail_list(tail: &mut Tokens<'_>, n: usize, what: &str) -> Result<Vec<(usize, f64)>, LdtError> {
    tail.list(
        n,
        what,
        |line, t| {
            number(t).ok_or_else(|| {
                LdtError::new(
                    line,
                    format!("expected {what} (finite numbers), found {}", shown(t)),
                )
            })
        },
        LdtError::new,
    )
}

/// Checks angles: within `0..=max` (below `max` if `max_open`), strictly
/// increasing.
fn check_angles(
    values: &[(usize, f64)],
    what: &str,
    max: f64,
    max_open: bool,
) -> Result<(), LdtError> {
    let words = if max_open {
        format!("from 0 to below {max} degrees")
    } else {
        format!("from 0 to {max} degrees")
    };
    let range = AngleRange {
        max,
        max_open,
        words: &words,
    };
    angles::check_angles(values, what, &range, LdtError::new)
}

/// Parses the text of a EULUMDAT file (see the module documentation).
///
/// # Errors
///
/// [`LdtError`] with the 1-based line and what was expected, for anything
/// malformed or out of range. Never panics.
pub fn parse_ldt(text: &str) -> Result<IesProfile, LdtError> {
    let all: Vec<&str> = tokens::lines(tokens::without_bom(text)).collect();
    let mut h = Lines { lines: all, pos: 0 };
    let max_angles = MAX_LDT_ANGLES as i64;

    let (_, company) = h.text("the company identification")?;
    let (_, _ityp) = h.int("the type indicator Ityp", 0, 3)?;
    let (_, isym) = h.int("the symmetry indicator Isym", 0, 4)?;
    let (mc_line, mc) = h.int("Mc, the number of C-planes", 1, max_angles)?;
    let (dc_line, dc) = h.value("Dc, the distance between C-planes")?;
    if !(0.0..=360.0).contains(&dc) {
        return Err(LdtError::new(
            dc_line,
            format!("Dc must be from 0 to 360 degrees, found {}", num(dc)),
        ));
    }
    let (_, ng) = h.int("Ng, the number of gamma angles", 2, max_angles)?;
    let (dg_line, dg) = h.value("Dg, the distance between gamma angles")?;
    if !(0.0..=180.0).contains(&dg) {
        return Err(LdtError::new(
            dg_line,
            format!("Dg must be from 0 to 180 degrees, found {}", num(dg)),
        ));
    }
    let (_, report) = h.text("the measurement report number")?;
    let (_, name) = h.text("the luminaire name")?;
    let (_, number_text) = h.text("the luminaire number")?;
    let (_, file_name) = h.text("the file name")?;
    let (_, date) = h.text("the date/user")?;
    let mut dims = [0.0; 9];
    for (slot, what) in dims.iter_mut().zip([
        "the luminaire length/diameter (mm)",
        "the luminaire width (mm)",
        "the luminaire height (mm)",
        "the luminous area length/diameter (mm)",
        "the luminous area width (mm)",
        "the luminous area height at C0 (mm)",
        "the luminous area height at C90 (mm)",
        "the luminous area height at C180 (mm)",
        "the luminous area height at C270 (mm)",
    ]) {
        *slot = h.value(what)?.1;
    }
    let _dff = h.value("the downward flux fraction (%)")?;
    let _lor = h.value("the light output ratio (%)")?;
    let (cf_line, conversion) = h.value("the conversion factor for luminous intensities")?;
    if conversion < 0.0 {
        return Err(LdtError::new(
            cf_line,
            format!(
                "the conversion factor must be >= 0, found {}",
                num(conversion)
            ),
        ));
    }
    let _tilt = h.value("the tilt during measurement")?;
    let (_, sets) = h.int("n, the number of standard lamp sets", 1, 20)?;
    let mut first_set: Option<(i64, f64, usize, f64)> = None;
    for set in 1..=sets {
        let (_, lamps) = h.int(
            &format!("the number of lamps of set {set}"),
            -1_000_000,
            1_000_000,
        )?;
        let _ = h.text(&format!("the lamp type of set {set}"))?;
        let (flux_line, flux) = h.value(&format!("the total lamp flux of set {set} (lm)"))?;
        let _ = h.text(&format!("the colour of set {set}"))?;
        let _ = h.text(&format!("the colour rendering of set {set}"))?;
        let (_, watts) = h.value(&format!("the wattage of set {set} (W)"))?;
        if first_set.is_none() {
            first_set = Some((lamps, flux, flux_line, watts));
        }
    }
    let Some((lamps, flux, flux_line, watts)) = first_set else {
        return Err(LdtError::new(h.line_no(), "expected a lamp set"));
    };
    let flux = flux.abs();
    if flux == 0.0 || flux > 1e12 {
        return Err(LdtError::new(
            flux_line,
            format!(
                "the lamp flux scales the intensities (cd per 1000 lm) and must be between 0 and 1e12 lm, found {flux}"
            ),
        ));
    }

    let start = h.pos;
    let end_line = h.lines.len().max(1);
    let lines = h.lines.iter().enumerate().skip(start);
    let mut tail = Tokens::new(lines.map(|(i, l)| (i + 1, *l)), ';', end_line);
    let _ratios = tail_list(&mut tail, 10, "direct ratios")?;
    // Both at most MAX_LDT_ANGLES.
    let mc = usize::try_from(mc).unwrap_or(MAX_LDT_ANGLES);
    let ng = usize::try_from(ng).unwrap_or(MAX_LDT_ANGLES);
    let c_angles = tail_list(&mut tail, mc, "C angles")?;
    check_angles(&c_angles, "C angles", 360.0, true)?;
    let g_angles = tail_list(&mut tail, ng, "gamma angles")?;
    check_angles(&g_angles, "gamma angles", 180.0, false)?;
    let c_at = |i: usize| c_angles.get(i).map_or(f64::NAN, |&(_, c)| c);
    let c_first_line = c_angles.first().map_or(end_line, |&(l, _)| l);
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-6;

    // Indices of the stored planes, in file order.
    let stored: Vec<usize> = match isym {
        0 => (0..mc).collect(),
        1 => vec![0],
        2 | 3 => {
            if mc % 2 != 0 || mc < 2 {
                return Err(LdtError::new(
                    mc_line,
                    format!("Isym {isym} needs an even number of C-planes Mc, found {mc}"),
                ));
            }
            if isym == 2 {
                (0..=mc / 2).collect()
            } else {
                if mc % 4 != 0 {
                    return Err(LdtError::new(
                        mc_line,
                        format!("Isym 3 needs Mc divisible by 4 (C270 to C90), found {mc}"),
                    ));
                }
                (3 * mc / 4..mc).chain(0..=mc / 4).collect()
            }
        }
        _ => {
            if mc % 4 != 0 {
                return Err(LdtError::new(
                    mc_line,
                    format!("Isym 4 needs Mc divisible by 4, found {mc}"),
                ));
            }
            (0..=mc / 4).collect()
        }
    };
    if !near(c_at(0), 0.0) {
        return Err(LdtError::new(
            c_first_line,
            format!("the C angles must start at 0, found {}", c_at(0)),
        ));
    }
    let needs: &[(usize, f64)] = match isym {
        2 => &[(mc / 2, 180.0)],
        3 => &[(mc / 4, 90.0), (3 * mc / 4, 270.0)],
        4 => &[(mc / 4, 90.0)],
        _ => &[],
    };
    for &(i, want) in needs {
        if !near(c_at(i), want) {
            let line = c_angles.get(i).map_or(c_first_line, |&(l, _)| l);
            return Err(LdtError::new(
                line,
                format!(
                    "with Isym {isym} and Mc {mc}, C angle number {} must be {want}, found {}",
                    i + 1,
                    c_at(i)
                ),
            ));
        }
    }

    let scale = conversion * flux / 1000.0;
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(stored.len());
    for &i in &stored {
        let c = c_at(i);
        let values = tail_list(&mut tail, ng, &format!("intensities for C{c}"))?;
        let row = tokens::scaled_row(
            values,
            scale,
            |v| format!("intensities must be >= 0 cd/klm, found {}", num(v)),
            |v, cd| {
                format!(
                    "intensity {} cd/klm times {} lm is {cd:e} cd, above the limit of {MAX_CANDELA:e} cd",
                    num(v),
                    num(flux)
                )
            },
            LdtError::new,
        )?;
        rows.push(row);
    }
    if let Some((line, extra)) = tail.peek() {
        return Err(LdtError::new(
            line,
            format!(
                "expected end of data after {} × {ng} intensities, found {} (do Mc, Ng and Isym match the data?)",
                stored.len(),
                shown(extra)
            ),
        ));
    }

    // Onto the IES profile's layouts.
    let (horizontal_deg, candela): (Vec<f64>, Vec<Vec<f64>>) = match isym {
        1 => (vec![0.0], rows),
        3 => {
            // Stored C270…C0…C90 becomes C90…C270 by I(C) = I(180° − C).
            let mut planes: Vec<(f64, Vec<f64>)> = stored
                .iter()
                .zip(rows)
                .map(|(&i, row)| ((180.0 - c_at(i)).rem_euclid(360.0), row))
                .collect();
            planes.sort_by(|a, b| a.0.total_cmp(&b.0));
            planes.into_iter().unzip()
        }
        0 if mc >= 2 => {
            // Close the circle with C360 = C0 so every layout reads as full.
            let mut angles: Vec<f64> = stored.iter().map(|&i| c_at(i)).collect();
            let mut rows = rows;
            angles.push(360.0);
            if let Some(first) = rows.first().cloned() {
                rows.push(first);
            }
            (angles, rows)
        }
        0 => (vec![0.0], rows),
        _ => (stored.iter().map(|&i| c_at(i)).collect(), rows),
    };

    let mut keywords = vec![("MANUFAC".to_string(), company.to_string())];
    for (k, v) in [
        ("TEST", report),
        ("LUMINAIRE", name),
        ("LUMCAT", number_text),
        ("FILENAME", file_name),
        ("DATE", date),
    ] {
        if !v.is_empty() {
            keywords.push((k.to_string(), v.to_string()));
        }
    }
    let profile = IesProfile {
        vertical_deg: g_angles.iter().map(|&(_, g)| g).collect(),
        horizontal_deg,
        candela,
        keywords,
        header: IesHeader {
            standard: Some("EULUMDAT".to_string()),
            lamp_count: u32::try_from(lamps.unsigned_abs()).unwrap_or(u32::MAX),
            lumens_per_lamp: flux,
            candela_multiplier: scale,
            photometric_type: 1,
            units_type: 2,
            width_m: dims[4] / 1000.0,
            length_m: dims[3] / 1000.0,
            height_m: dims[5] / 1000.0,
            ballast_factor: 1.0,
            future_use: 1.0,
            input_watts: watts,
        },
    };
    if profile.symmetry().is_none() {
        return Err(LdtError::new(
            c_first_line,
            "the C angles do not cover the circle in a way this symmetry allows",
        ));
    }
    Ok(profile)
}
