//! The text reading both photometric formats share (IES LM-63 and
//! EULUMDAT): the lines of a file, its numbers as tokens with their line,
//! lists of numbers, the scaled candela rows and the shortened token an
//! error quotes. Each reader keeps its own error type, number syntax and
//! wording, so their messages stay as they were.

/// The text without a leading byte-order mark.
pub(crate) fn without_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The lines of `text`, split at `\n`, each without a trailing `\r`.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = &str> {
    text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l))
}

/// Shortens a token for an error message.
pub(crate) fn shown(token: &str) -> String {
    const LIMIT: usize = 24;
    if token.chars().count() > LIMIT {
        let head: String = token.chars().take(LIMIT).collect();
        format!("\"{head}…\"")
    } else {
        format!("\"{token}\"")
    }
}

/// The tokens of a numeric block, each with its 1-based line.
pub(crate) struct Tokens<'a> {
    tokens: Vec<(usize, &'a str)>,
    pos: usize,
    end_line: usize,
}

impl<'a> Tokens<'a> {
    /// Splits numbered lines into tokens at whitespace and at `separator`;
    /// `end_line` is the line an error names once no token is left.
    pub(crate) fn new(
        lines: impl Iterator<Item = (usize, &'a str)>,
        separator: char,
        end_line: usize,
    ) -> Self {
        let tokens = lines
            .flat_map(|(line, text)| {
                text.split(move |c: char| c.is_whitespace() || c == separator)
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

    /// Line of the next token, or the end line if none is left.
    pub(crate) fn line(&self) -> usize {
        self.tokens
            .get(self.pos)
            .map_or(self.end_line, |&(line, _)| line)
    }

    /// The next token, without taking it.
    pub(crate) fn peek(&self) -> Option<(usize, &'a str)> {
        self.tokens.get(self.pos).copied()
    }

    /// Takes the next token.
    pub(crate) fn next_token(&mut self) -> Option<(usize, &'a str)> {
        let token = self.peek()?;
        self.pos += 1;
        Some(token)
    }

    /// `n` numbers of a list; `what` is the plural description. `read`
    /// turns a token (with its line) into a number or the reader's error;
    /// if the file ends early, the error names the line the list starts
    /// on.
    pub(crate) fn list<E>(
        &mut self,
        n: usize,
        what: &str,
        mut read: impl FnMut(usize, &str) -> Result<f64, E>,
        error: impl Fn(usize, String) -> E,
    ) -> Result<Vec<(usize, f64)>, E> {
        let start_line = self.line();
        let mut out = Vec::with_capacity(n.min(self.tokens.len().saturating_sub(self.pos)));
        for found in 0..n {
            let Some((line, text)) = self.next_token() else {
                return Err(error(
                    start_line,
                    format!("expected {n} {what}, found {found} numbers before end of file"),
                ));
            };
            out.push((line, read(line, text)?));
        }
        Ok(out)
    }
}

/// A row of candela values times `scale`. A value that is not finite or is
/// below 0 gets the message `negative(v)`; one whose product is not finite
/// or exceeds [`MAX_CANDELA`](super::ies::MAX_CANDELA) gets
/// `too_bright(v, product)`. `error` makes the reader's error from the
/// value's line and the message.
pub(crate) fn scaled_row<E>(
    row: Vec<(usize, f64)>,
    scale: f64,
    negative: impl Fn(f64) -> String,
    too_bright: impl Fn(f64, f64) -> String,
    error: impl Fn(usize, String) -> E,
) -> Result<Vec<f64>, E> {
    let mut scaled = Vec::with_capacity(row.len());
    for (line, v) in row {
        if !v.is_finite() || v < 0.0 {
            return Err(error(line, negative(v)));
        }
        let value = v * scale;
        if !value.is_finite() || value > super::ies::MAX_CANDELA {
            return Err(error(line, too_bright(v, value)));
        }
        scaled.push(value);
    }
    Ok(scaled)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_keep_their_lines_and_lists_name_where_they_start() {
        let text = "1 2,3\n\n4";
        let mut t = Tokens::new(lines(text).enumerate().map(|(i, l)| (i + 1, l)), ',', 3);
        let read = |_: usize, s: &str| s.parse::<f64>().map_err(|_| (0, String::new()));
        assert_eq!(
            t.list(2, "numbers", read, |l, m| (l, m)),
            Ok(vec![(1, 1.0), (1, 2.0)])
        );
        assert_eq!(t.peek(), Some((1, "3")));
        assert_eq!(
            t.list(3, "angles", read, |l, m| (l, m)),
            Err((
                1,
                "expected 3 angles, found 2 numbers before end of file".into()
            ))
        );
        assert_eq!(t.line(), 3);
        assert_eq!(shown(&"x".repeat(30)), format!("\"{}…\"", "x".repeat(24)));
    }
}
