//! The sweep's plot: each measure against the first varied field, one
//! panel per measure, the law's prediction overlaid as a dashed line.
//! With a second varied field (a grid), one line per value of it.
//!
//! Plain SVG with no fonts of its own beyond a generic family, so it
//! renders the same everywhere; axes in the measures' units, ticks at
//! round numbers. Checked by `tests/experiments.rs` (`plot_has_a_panel_per_measure`).

use super::measure::Kind;
use super::sweep::{SweepResult, fmt_sig};

const W: f64 = 760.0;
const PANEL_H: f64 = 250.0;
const LEFT: f64 = 78.0;
const RIGHT: f64 = 24.0;
const TOP: f64 = 34.0;
const BOTTOM: f64 = 46.0;

/// Colour-blind-safe line colours (Okabe–Ito), one per line of a grid.
const LINES: &[&str] = &[
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Round tick positions covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs();
    if span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut out = Vec::new();
    let mut t = first;
    while t <= hi + step * 1e-9 && out.len() < 12 {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    if hi - lo <= (hi.abs() + lo.abs()) * 1e-12 {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return Some((lo - pad, hi + pad));
    }
    Some((lo, hi))
}

/// The plot as an SVG document.
#[must_use]
pub fn svg(r: &SweepResult) -> String {
    let n = r.spec.measures.len();
    let h = TOP + n as f64 * (PANEL_H + 10.0) + 10.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{h:.0}\" viewBox=\"0 0 {W} {h:.0}\" \
         font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{LEFT}\" y=\"22\" font-size=\"15\" font-weight=\"bold\">{} — {}</text>\n",
        esc(&r.spec.title),
        esc(&r.scene_name)
    );
    let x_field = &r.spec.varies[0].path.text;
    // Lines of a grid: the runs grouped by their other fields' values.
    let key_of = |vals: &[f64]| -> String {
        vals[1..]
            .iter()
            .map(|v| fmt_sig(*v, 4))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut groups: Vec<String> = Vec::new();
    for run in &r.runs {
        let k = if r.spec.zip {
            String::new()
        } else {
            key_of(&run.values)
        };
        if !groups.contains(&k) {
            groups.push(k);
        }
    }
    for (i, m) in r.spec.measures.iter().enumerate() {
        let y0 = TOP + i as f64 * (PANEL_H + 10.0);
        let (px0, px1) = (LEFT, W - RIGHT);
        let (py0, py1) = (y0 + 8.0, y0 + PANEL_H - BOTTOM);
        let series = r.series(i);
        let xr = range(series.iter().map(|p| p.0));
        let yr = range(series.iter().flat_map(|p| [p.1, p.2]).flatten());
        let unit = r
            .units
            .get(i)
            .filter(|u| !u.is_empty())
            .map(|u| format!(" [{u}]"))
            .unwrap_or_default();
        let verdict = matches!(m.kind, Kind::Verdict | Kind::NoteVerdict);
        s.push_str(&format!(
            "<g class=\"panel\" data-measure=\"{}\">\n<rect x=\"{px0}\" y=\"{py0}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#888\"/>\n",
            esc(&m.text),
            px1 - px0,
            py1 - py0
        ));
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\n",
            (px0 + px1) / 2.0,
            py1 + 34.0,
            esc(x_field)
        ));
        s.push_str(&format!(
            "<text transform=\"translate(16 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}{}</text>\n",
            (py0 + py1) / 2.0,
            esc(&m.text),
            esc(&unit)
        ));
        let (Some((xa, xb)), Some((ya0, yb0))) = (xr, yr) else {
            s.push_str(&format!(
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#555\">nothing measured</text>\n</g>\n",
                (px0 + px1) / 2.0,
                (py0 + py1) / 2.0
            ));
            continue;
        };
        let (ya, yb) = if verdict {
            (-0.2, 1.2)
        } else {
            let pad = (yb0 - ya0) * 0.06;
            (
                if ya0 >= 0.0 && ya0 - pad < 0.0 {
                    0.0
                } else {
                    ya0 - pad
                },
                yb0 + pad,
            )
        };
        let fx = |x: f64| px0 + (x - xa) / (xb - xa) * (px1 - px0);
        let fy = |y: f64| py1 - (y - ya) / (yb - ya) * (py1 - py0);
        for t in ticks(xa, xb) {
            s.push_str(&format!(
                "<line x1=\"{0:.1}\" y1=\"{py1:.1}\" x2=\"{0:.1}\" y2=\"{1:.1}\" stroke=\"#888\"/><text x=\"{0:.1}\" y=\"{2:.1}\" text-anchor=\"middle\">{3}</text>\n",
                fx(t), py1 + 5.0, py1 + 18.0, fmt_sig(t, 4)
            ));
        }
        if verdict {
            for (v, label) in [(0.0, "supported"), (1.0, "refuted")] {
                s.push_str(&format!(
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{label}</text>\n",
                    px0 - 6.0,
                    fy(v) + 4.0
                ));
            }
        } else {
            for t in ticks(ya, yb) {
                s.push_str(&format!(
                    "<line x1=\"{px0:.1}\" y1=\"{0:.1}\" x2=\"{px1:.1}\" y2=\"{0:.1}\" stroke=\"#eee\"/><text x=\"{1:.1}\" y=\"{2:.1}\" text-anchor=\"end\">{3}</text>\n",
                    fy(t), px0 - 6.0, fy(t) + 4.0, fmt_sig(t, 4)
                ));
            }
        }
        for (g, key) in groups.iter().enumerate() {
            let colour = LINES[g % LINES.len()];
            let pts: Vec<&(f64, Option<f64>, Option<f64>)> = r
                .runs
                .iter()
                .zip(&series)
                .filter(|(run, _)| r.spec.zip || &key_of(&run.values) == key)
                .map(|(_, p)| p)
                .collect();
            let path = |sel: &dyn Fn(&(f64, Option<f64>, Option<f64>)) -> Option<f64>| -> String {
                let mut d = String::new();
                let mut pen = false;
                for p in &pts {
                    match sel(p) {
                        Some(y) if y.is_finite() => {
                            d.push_str(&format!(
                                "{}{:.1},{:.1} ",
                                if pen { "L" } else { "M" },
                                fx(p.0),
                                fy(y.clamp(ya, yb))
                            ));
                            pen = true;
                        }
                        _ => pen = false,
                    }
                }
                d
            };
            let pred = path(&|p| p.2);
            if !pred.is_empty() {
                s.push_str(&format!(
                    "<path class=\"predicted\" d=\"{pred}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.6\" stroke-dasharray=\"6 4\" opacity=\"0.8\"/>\n"
                ));
            }
            let meas = path(&|p| p.1);
            if !meas.is_empty() {
                s.push_str(&format!(
                    "<path class=\"measured\" d=\"{meas}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.8\"/>\n"
                ));
            }
            for p in &pts {
                if let Some(y) = p.1.filter(|y| y.is_finite()) {
                    s.push_str(&format!(
                        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.2\" fill=\"{colour}\"/>\n",
                        fx(p.0),
                        fy(y.clamp(ya, yb))
                    ));
                }
            }
        }
        // Legend.
        let mut ly = py0 + 16.0;
        let lx = px1 - 250.0;
        let others: Vec<&str> = r.spec.varies[1..]
            .iter()
            .map(|v| v.path.text.as_str())
            .collect();
        for (g, key) in groups.iter().enumerate() {
            let colour = LINES[g % LINES.len()];
            let name = if key.is_empty() {
                "measured".to_string()
            } else {
                format!("{} = {key}", others.join(", "))
            };
            s.push_str(&format!(
                "<line x1=\"{lx:.1}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"{colour}\" stroke-width=\"2\"/><circle cx=\"{2:.1}\" cy=\"{0:.1}\" r=\"3\" fill=\"{colour}\"/><text x=\"{3:.1}\" y=\"{4:.1}\">{5}</text>\n",
                ly, lx + 22.0, lx + 11.0, lx + 28.0, ly + 4.0, esc(&name)
            ));
            ly += 16.0;
            if groups.len() > 6 && g == 5 {
                break;
            }
        }
        if m.has_prediction() {
            s.push_str(&format!(
                "<line x1=\"{lx:.1}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"#333\" stroke-width=\"1.6\" stroke-dasharray=\"6 4\"/><text x=\"{2:.1}\" y=\"{3:.1}\">predicted: {4}</text>\n",
                ly, lx + 22.0, lx + 28.0, ly + 4.0, esc(short_law(&m.kind))
            ));
        }
        s.push_str("</g>\n");
    }
    s.push_str("</svg>\n");
    s
}

fn short_law(k: &Kind) -> &'static str {
    match k {
        Kind::PointE { .. } => "I cos θ / r²",
        Kind::Ratio { .. } => "ratio of I cos θ / r²",
        Kind::ShadowArea(_) => "projected silhouette",
        Kind::PenumbraWidth(_) => "similar triangles",
        _ => "",
    }
}
