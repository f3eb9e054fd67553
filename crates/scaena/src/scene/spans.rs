//! Where each value of a scene file is in its text, so that an error about
//! a field (found while parsing or while validating) can give the line and
//! column of the value itself, and the label of the item it belongs to.
//!
//! The index is built from a second, lenient parse of the text: TOML with
//! `toml::de::DeTable` (which keeps the span of every key and value), JSON
//! with a small scanner of its own (serde_json keeps no spans of values).

use crate::error::{Location, SceneError};

/// The format of a scene text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Toml,
    Json,
}

#[derive(Debug, Clone)]
struct Entry {
    /// `source[1].intensity`, `surface[0].resolution[0]`, `source[2]`.
    path: String,
    /// Byte range from the key (or the element) to the end of the value.
    start: usize,
    end: usize,
    /// 1-based line and column (in characters) of the value.
    line: usize,
    column: usize,
}

/// Field paths of a scene text and where their values are.
#[derive(Debug, Clone, Default)]
pub struct Spans {
    entries: Vec<Entry>,
    /// (`source[1]`, its label) for every item that has one.
    labels: Vec<(String, String)>,
}

/// Byte offset → 1-based (line, column in characters).
pub(crate) struct Lines<'a> {
    text: &'a str,
    starts: Vec<usize>,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Lines { text, starts }
    }

    pub(crate) fn at(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let before = &self.text.as_bytes()[start..offset];
        // Count characters, not bytes (the offset may fall inside one).
        let column = before.iter().filter(|&&b| (b & 0xC0) != 0x80).count() + 1;
        (line, column)
    }

    /// The byte offset of a 1-based line and a 1-based *byte* column, as
    /// serde_json reports them (column 0 means the start of the line).
    pub(crate) fn offset_of_byte_column(&self, line: usize, column: usize) -> usize {
        let start = self
            .starts
            .get(line.max(1) - 1)
            .copied()
            .unwrap_or(self.text.len());
        (start + column.saturating_sub(1)).min(self.text.len())
    }
}

/// The item a field path belongs to: `source[1]` of `source[1].colour[0]`.
fn item_of(path: &str) -> Option<&str> {
    let end = path.find(']')?;
    let item = &path[..=end];
    ["source[", "surface[", "occluder["]
        .iter()
        .any(|p| item.starts_with(p))
        .then_some(item)
}

/// The path one step up: `a.b[2]` → `a.b`, `a.b` → `a`, `a` → ``.
pub(crate) fn parent(path: &str) -> &str {
    match path.rfind(['.', '[']) {
        Some(i) => &path[..i],
        None => "",
    }
}

impl Spans {
    /// The index of a text; empty where the text does not parse.
    #[must_use]
    pub fn of(text: &str, format: Format) -> Spans {
        let lines = Lines::new(text);
        let mut spans = Spans::default();
        match format {
            Format::Toml => {
                if let Ok(doc) = toml::de::DeTable::parse(text) {
                    spans.toml_table("", doc.get_ref(), &lines, 0);
                }
            }
            Format::Json => {
                let mut j = JsonScan {
                    b: text.as_bytes(),
                    text,
                    i: 0,
                    lines: &lines,
                    spans: &mut spans,
                };
                let _ = j.value(String::new(), 0, 0);
            }
        }
        spans
    }

    fn push(&mut self, path: String, start: usize, value: usize, end: usize, lines: &Lines) {
        let (line, column) = lines.at(value);
        self.entries.push(Entry {
            path,
            start,
            end,
            line,
            column,
        });
    }

    fn toml_table(&mut self, path: &str, t: &toml::de::DeTable, lines: &Lines, depth: usize) {
        if depth > 64 {
            return;
        }
        for (k, v) in t {
            let child = if path.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{path}.{}", k.get_ref())
            };
            self.toml_value(child, k.span().start, v, lines, depth + 1);
        }
    }

    fn toml_value(
        &mut self,
        path: String,
        start: usize,
        v: &toml::Spanned<toml::de::DeValue>,
        lines: &Lines,
        depth: usize,
    ) {
        if depth > 64 {
            return;
        }
        use toml::de::DeValue;
        let span = v.span();
        match v.get_ref() {
            DeValue::Table(t) => self.toml_table(&path, t, lines, depth + 1),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    self.toml_value(format!("{path}[{i}]"), e.span().start, e, lines, depth + 1);
                }
            }
            DeValue::String(s) if path.ends_with(".label") => {
                if let Some(item) = item_of(&path).filter(|i| i.len() + 6 == path.len()) {
                    self.labels.push((item.to_string(), s.to_string()));
                }
            }
            _ => {}
        }
        let (start, end) = (start.min(span.start), span.end.max(start));
        self.push(path, start, span.start, end, lines);
    }

    /// Line and column of the value at `path`, or of the nearest enclosing
    /// value that is written in the text (a missing field: its table).
    #[must_use]
    pub fn position(&self, path: &str) -> Option<(usize, usize)> {
        let mut p = path;
        while !p.is_empty() {
            if let Some(e) = self.entries.iter().find(|e| e.path == p) {
                return Some((e.line, e.column));
            }
            p = parent(p);
        }
        None
    }

    /// The innermost field whose key or value holds the byte `offset`.
    #[must_use]
    pub fn field_at(&self, offset: usize) -> Option<&str> {
        self.entries
            .iter()
            .filter(|e| e.start <= offset && offset < e.end.max(e.start + 1))
            .min_by_key(|e| e.end - e.start)
            .map(|e| e.path.as_str())
    }

    /// The innermost field whose key and value hold the whole byte range
    /// `start..end` (a parser's error span: a value, or a table).
    #[must_use]
    pub fn field_holding(&self, start: usize, end: usize) -> Option<&str> {
        self.entries
            .iter()
            .filter(|e| e.start <= start && end <= e.end)
            .min_by_key(|e| e.end - e.start)
            .map(|e| e.path.as_str())
    }

    /// The label written for an item (`source[1]`), if any.
    #[must_use]
    pub fn label(&self, item: &str) -> Option<&str> {
        self.labels
            .iter()
            .find(|(i, _)| i == item)
            .map(|(_, l)| l.as_str())
    }

    /// The error with the position of its field's value and the label of
    /// its item filled in, where the text has them.
    #[must_use]
    pub fn locate(&self, mut e: SceneError) -> SceneError {
        if let Location::Field(path) = &e.location {
            if e.position.is_none() {
                e.position = self.position(path);
            }
            if e.label.is_none() {
                e.label = item_of(path)
                    .and_then(|i| self.label(i))
                    .map(str::to_string);
            }
        }
        e
    }
}

/// A lenient JSON scanner that records the span of every value.
struct JsonScan<'a, 'b> {
    b: &'a [u8],
    text: &'a str,
    i: usize,
    lines: &'b Lines<'a>,
    spans: &'b mut Spans,
}

impl JsonScan<'_, '_> {
    fn ws(&mut self) {
        while self
            .b
            .get(self.i)
            .is_some_and(|c| matches!(c, b' ' | b'\t' | b'\r' | b'\n'))
        {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    /// A string token; returns its text with the quotes.
    fn string(&mut self) -> Option<&str> {
        let start = self.i;
        if self.peek() != Some(b'"') {
            return None;
        }
        self.i += 1;
        loop {
            match self.peek()? {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    return self.text.get(start..self.i);
                }
                _ => self.i += 1,
            }
        }
    }

    fn value(&mut self, path: String, start: usize, depth: usize) -> Option<()> {
        if depth > 256 {
            return None;
        }
        self.ws();
        let value = self.i;
        let start = if path.is_empty() { value } else { start };
        match self.peek()? {
            b'{' => {
                self.i += 1;
                loop {
                    self.ws();
                    if self.peek()? == b'}' {
                        self.i += 1;
                        break;
                    }
                    let ks = self.i;
                    let key: String = serde_json::from_str(self.string()?).ok()?;
                    self.ws();
                    if self.peek()? != b':' {
                        return None;
                    }
                    self.i += 1;
                    let child = if path.is_empty() {
                        key
                    } else {
                        format!("{path}.{key}")
                    };
                    self.value(child, ks, depth + 1)?;
                    self.ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b'}' => {
                            self.i += 1;
                            break;
                        }
                        _ => return None,
                    }
                }
            }
            b'[' => {
                self.i += 1;
                let mut k = 0;
                loop {
                    self.ws();
                    if self.peek()? == b']' {
                        self.i += 1;
                        break;
                    }
                    let es = self.i;
                    self.value(format!("{path}[{k}]"), es, depth + 1)?;
                    k += 1;
                    self.ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b']' => {
                            self.i += 1;
                            break;
                        }
                        _ => return None,
                    }
                }
            }
            b'"' => {
                let raw = self.string()?;
                let item = item_of(&path)
                    .filter(|i| path.ends_with(".label") && i.len() + 6 == path.len());
                if let (Some(item), Ok(s)) = (item, serde_json::from_str::<String>(raw)) {
                    self.spans.labels.push((item.to_string(), s));
                }
            }
            _ => {
                while self.peek().is_some_and(|c| {
                    !matches!(c, b',' | b']' | b'}' | b' ' | b'\t' | b'\r' | b'\n')
                }) {
                    self.i += 1;
                }
            }
        }
        let end = self.i;
        self.spans.push(path, start, value, end, self.lines);
        Some(())
    }
}

/// A parser's message in plain words: "a number", not "f64"; "a whole
/// number", not "u64"; no "as i128".
#[must_use]
pub fn plain(msg: &str) -> String {
    let msg = msg.trim();
    let msg = msg
        .replace(" as i128", "")
        .replace(" as u128", "")
        .replace(" as i64", "")
        .replace(" as u64", "");
    if let Some(field) = msg
        .strip_prefix("missing field `")
        .and_then(|r| r.strip_suffix('`'))
    {
        return format!("needs the field {field}");
    }
    if let Some((name, list)) = msg
        .strip_prefix("unknown field `")
        .and_then(|r| r.split_once("`, expected one of "))
    {
        return format!("unknown field {name}; allowed: {}", list.replace('`', ""));
    }
    if let Some((name, list)) = msg
        .strip_prefix("unknown field `")
        .and_then(|r| r.split_once("`, expected "))
    {
        return format!("unknown field {name}; allowed: {}", list.replace('`', ""));
    }
    if msg.starts_with("EOF while parsing") {
        return "the text ends too early: something is not closed".into();
    }
    let body = msg
        .strip_prefix("invalid type: ")
        .or_else(|| msg.strip_prefix("invalid value: "));
    if let Some((got, expected)) = body.and_then(|b| b.rsplit_once(", expected ")) {
        return format!(
            "must be {}, got {}",
            expected_words(expected),
            got_words(got)
        );
    }
    if let Some((n, expected)) = msg
        .strip_prefix("invalid length ")
        .and_then(|rest| rest.split_once(", expected "))
    {
        // (serde reads a list where a table was wanted as a table's fields in order)
        let what = if expected.starts_with("struct ") {
            "a list of"
        } else {
            ""
        };
        return format!(
            "must be {}, got {what} {n} values",
            expected_words(expected)
        )
        .replace("got  ", "got ");
    }
    msg
}

fn expected_words(e: &str) -> String {
    match e {
        "f64" | "f32" => "a number".into(),
        "u64" | "u32" | "u16" | "u8" | "usize" => "a whole number, 0 or more".into(),
        "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" | "string" => "text in quotes".into(),
        "a sequence" | "an array" => "a list [ ... ]".into(),
        _ if e.starts_with("struct SceneFile") => {
            "a scene: a table of fields (in JSON an object { ... })".into()
        }
        // serde's names for the file's other tables ("struct SourceFile
        // with 40 elements") are Rust's, not the user's.
        _ if e.starts_with("struct ") => "a table of fields".into(),
        _ => match e.strip_prefix("an array of length ") {
            Some(n) => format!("a list of {n} values"),
            None => e.to_string(),
        },
    }
}

fn got_words(g: &str) -> String {
    let inner = |prefix: &str| {
        g.strip_prefix(prefix)
            .map(|r| r.trim_matches('`').to_string())
    };
    if let Some(s) = g.strip_prefix("string ") {
        format!("the text {s}")
    } else if let Some(v) = inner("integer ")
        .or_else(|| inner("floating point "))
        .or_else(|| inner("boolean "))
    {
        v
    } else {
        match g {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            other => other.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_and_json_spans_find_values_and_labels() {
        let toml = "schema = 1\n[[source]]\nlabel = \"key\"\nposition_m = [0.0, 1.0, 2.0]\n";
        let s = Spans::of(toml, Format::Toml);
        assert_eq!(s.position("source[0].position_m"), Some((4, 14)));
        assert_eq!(s.position("source[0].position_m[1]"), Some((4, 20)));
        assert_eq!(s.position("source[0].intensity"), s.position("source[0]"));
        assert_eq!(s.label("source[0]"), Some("key"));
        let json =
            "{\"schema\": 1,\n \"source\": [{\"label\": \"k\\u00e9\", \"position_m\": [0, 1]}]}";
        let s = Spans::of(json, Format::Json);
        let line2 = json.lines().nth(1).unwrap_or_default();
        let col = line2[..line2.find("[0, 1]").unwrap_or(0)].chars().count() + 1;
        assert_eq!(s.position("source[0].position_m"), Some((2, col)));
        assert_eq!(s.label("source[0]"), Some("ké"));
        assert_eq!(
            s.field_at(json.find("[0, 1]").unwrap_or(0) + 1),
            Some("source[0].position_m[0]")
        );
    }

    #[test]
    fn parser_words_become_plain() {
        assert_eq!(
            plain("invalid type: string \"x\", expected f64"),
            "must be a number, got the text \"x\""
        );
        assert_eq!(
            plain("invalid value: integer `-40`, expected u64"),
            "must be a whole number, 0 or more, got -40"
        );
        assert_eq!(
            plain("missing field `position_m`"),
            "needs the field position_m"
        );
    }
}
