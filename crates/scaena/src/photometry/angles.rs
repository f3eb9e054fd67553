//! The angle-list check both photometric formats share (IES LM-63 and
//! EULUMDAT): each reader gives its own words for the range and its own
//! error type, so their messages stay as they were.

/// The range an angle list must lie in, and how a format words it.
pub(crate) struct AngleRange<'a> {
    /// Largest allowed angle, degrees (the smallest is 0).
    pub max: f64,
    /// Whether `max` itself is refused (EULUMDAT's C angles stop below 360).
    pub max_open: bool,
    /// The allowed range in the format's words, e.g. "between 0 and 180
    /// degrees for type C photometry".
    pub words: &'a str,
}

/// Checks an angle list of `(line, value)` pairs: finite, within the
/// range, strictly increasing. `error` makes the reader's error from a
/// line and a message.
pub(crate) fn check_angles<E>(
    values: &[(usize, f64)],
    what: &str,
    range: &AngleRange<'_>,
    error: impl Fn(usize, String) -> E,
) -> Result<(), E> {
    let mut previous: Option<f64> = None;
    for &(line, v) in values {
        if !v.is_finite() {
            return Err(error(
                line,
                format!("{what} must be finite numbers, found {v}"),
            ));
        }
        if v < 0.0 || v > range.max || (range.max_open && v >= range.max) {
            return Err(error(
                line,
                format!("{what} must be {}, found {v}", range.words),
            ));
        }
        if let Some(p) = previous.filter(|&p| v <= p) {
            return Err(error(
                line,
                format!("{what} must increase, found {v} after {p}"),
            ));
        }
        previous = Some(v);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(values: &[f64], max_open: bool) -> Result<(), (usize, String)> {
        let numbered: Vec<(usize, f64)> = values
            .iter()
            .enumerate()
            .map(|(i, &v)| (i + 10, v))
            .collect();
        let range = AngleRange {
            max: 360.0,
            max_open,
            words: "from 0 to 360 degrees",
        };
        check_angles(&numbered, "C angles", &range, |l, m| (l, m))
    }

    #[test]
    fn one_check_words_every_fault_with_its_line() {
        assert_eq!(check(&[0.0, 90.0, 360.0], false), Ok(()));
        assert_eq!(
            check(&[0.0, 90.0, 360.0], true),
            Err((
                12,
                "C angles must be from 0 to 360 degrees, found 360".into()
            ))
        );
        assert_eq!(
            check(&[-1.0], false),
            Err((
                10,
                "C angles must be from 0 to 360 degrees, found -1".into()
            ))
        );
        assert_eq!(
            check(&[0.0, 90.0, 90.0], false),
            Err((12, "C angles must increase, found 90 after 90".into()))
        );
        assert_eq!(
            check(&[0.0, f64::NAN], false),
            Err((11, "C angles must be finite numbers, found NaN".into()))
        );
    }
}
