//! A tiny document model rendered to Markdown and to self-contained HTML,
//! so that `report.md` and `report.html` say the same thing.

use crate::figures::esc;
use std::fmt::Write;

/// A block of a document.
#[derive(Debug, Clone)]
pub enum Block {
    Heading(u8, String),
    Para(String),
    List(Vec<String>),
    Table {
        head: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// A part folded away under a one-line summary (`<details>` in HTML and
    /// in Markdown, which GitHub and most viewers unfold on a click).
    Details {
        summary: String,
        blocks: Vec<Block>,
    },
    /// An SVG figure: file name (for Markdown) and the SVG text (inlined in HTML).
    Figure {
        file: String,
        caption: String,
        svg: String,
    },
}

/// Markdown.
#[must_use]
pub fn to_markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    markdown_into(&mut s, blocks);
    s
}

fn markdown_into(s: &mut String, blocks: &[Block]) {
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "{} {t}\n", "#".repeat(usize::from(*l)));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::List(items) => {
                for i in items {
                    let _ = writeln!(s, "- {i}");
                }
                s.push('\n');
            }
            Block::Table { head, rows } => {
                let cell = |c: &String| c.replace('|', "\\|");
                let _ = writeln!(
                    s,
                    "| {} |",
                    head.iter().map(cell).collect::<Vec<_>>().join(" | ")
                );
                let _ = writeln!(
                    s,
                    "|{}|",
                    head.iter().map(|_| "---").collect::<Vec<_>>().join("|")
                );
                for r in rows {
                    let _ = writeln!(
                        s,
                        "| {} |",
                        r.iter().map(cell).collect::<Vec<_>>().join(" | ")
                    );
                }
                s.push('\n');
            }
            Block::Details { summary, blocks } => {
                let _ = writeln!(s, "<details><summary>{}</summary>\n", esc(summary));
                markdown_into(s, blocks);
                s.push_str("</details>\n\n");
            }
            Block::Figure { file, caption, .. } => {
                let _ = writeln!(s, "![{caption}]({file})\n\n*{caption}*\n");
            }
        }
    }
}

/// Whether a table cell shows a value that differs from the note's
/// ("note 3 → SCAENA 2").
#[must_use]
pub fn is_diff_cell(c: &str) -> bool {
    c.starts_with("note ") && c.contains(" → SCAENA ")
}

/// Inline Markdown (`code`, **bold**) to HTML, after escaping.
fn inline(t: &str) -> String {
    let e = esc(t);
    let mut out = String::new();
    let mut code = false;
    let mut bold = false;
    let mut chars = e.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '`' {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        } else if c == '*' && chars.peek() == Some(&'*') && !code {
            chars.next();
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
        } else {
            out.push(c);
        }
    }
    if code {
        out.push_str("</code>");
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// Self-contained HTML (no external resources; figures inlined).
#[must_use]
pub fn to_html(title: &str, blocks: &[Block]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>\
body{{font-family:system-ui,sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}}\
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #bbb;padding:4px 8px;vertical-align:top}}th{{background:#eef}}\
td.diff{{background:#ffe9c7;font-weight:600}}details{{margin:.5em 0 1em}}summary{{cursor:pointer;color:#244}}code{{background:#f3f3f3;padding:0 3px}}figure{{margin:1.5em 0}}figure svg{{max-width:100%;height:auto;border:1px solid #ddd}}\
figcaption{{font-style:italic;color:#555}}</style></head><body>\n",
        esc(title)
    );
    html_into(&mut s, blocks);
    s.push_str("</body></html>\n");
    s
}

fn html_into(s: &mut String, blocks: &[Block]) {
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(s, "<h{l}>{}</h{l}>", inline(t));
            }
            Block::Para(t) => {
                let _ = writeln!(s, "<p>{}</p>", inline(t));
            }
            Block::List(items) => {
                s.push_str("<ul>");
                for i in items {
                    let _ = write!(s, "<li>{}</li>", inline(i));
                }
                s.push_str("</ul>\n");
            }
            Block::Table { head, rows } => {
                s.push_str("<table><tr>");
                for h in head {
                    let _ = write!(s, "<th>{}</th>", inline(h));
                }
                s.push_str("</tr>");
                for r in rows {
                    s.push_str("<tr>");
                    for c in r {
                        let class = if is_diff_cell(c) {
                            " class=\"diff\""
                        } else {
                            ""
                        };
                        let _ = write!(s, "<td{class}>{}</td>", inline(c));
                    }
                    s.push_str("</tr>");
                }
                s.push_str("</table>\n");
            }
            Block::Details { summary, blocks } => {
                let _ = writeln!(s, "<details><summary>{}</summary>", inline(summary));
                html_into(s, blocks);
                s.push_str("</details>\n");
            }
            Block::Figure { caption, svg, .. } => {
                let _ = writeln!(
                    s,
                    "<figure>{svg}<figcaption>{}</figcaption></figure>",
                    inline(caption)
                );
            }
        }
    }
}
