//! The sweep's plot: each measure against the first varied field, one
//! panel per measure, the law's prediction overlaid as a dashed line.
//! With a second varied field (a grid), one line per value of it.
//!
//! Plain SVG with no fonts of its own beyond a generic family, so it
//! renders the same everywhere; axes in the measures' units, ticks at
//! round numbers. Checked by `tests/suite/experiments.rs` (`plot_has_a_panel_per_measure`).

use super::measure::Kind;
use super::sweep::{SweepResult, fmt_sig};
use crate::figures::esc;

/// One point of a series: (x, measured, predicted).
type Point = (f64, Option<f64>, Option<f64>);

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

/// ` [unit]` of measure `i` for an axis title, or nothing if it has none.
fn unit_suffix(r: &SweepResult, i: usize) -> String {
    r.units
        .get(i)
        .filter(|u| !u.is_empty())
        .map(|u| format!(" [{u}]"))
        .unwrap_or_default()
}

/// A tick's label with as many decimals as its step needs.
fn tick_label(t: f64, ts: &[f64]) -> String {
    let step = if ts.len() > 1 {
        (ts[1] - ts[0]).abs()
    } else {
        1.0
    };
    let mut decimals = 0usize;
    while decimals < 9 {
        let scaled = step * 10f64.powi(decimals as i32);
        if (scaled.round() - scaled).abs() < 1e-6 * scaled.max(1.0) {
            break;
        }
        decimals += 1;
    }
    let s = format!("{t:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A logarithmic axis's tick label: at most six decimals, no trailing
/// zeros (`0.15`, not `0.15000000000000002`).
fn log_tick_label(t: f64) -> String {
    if t != 0.0 && t.abs() < 1e-4 {
        return format!("{t:.1e}");
    }
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Ticks for a logarithmic axis over [lo, hi] (lo > 0): 1, 2, 5 × 10^k.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if hi / lo < 5.0 {
        return ticks(lo, hi).into_iter().filter(|t| *t > 0.0).collect();
    }
    let mut out = Vec::new();
    let k0 = lo.log10().floor() as i32 - 1;
    let k1 = hi.log10().ceil() as i32 + 1;
    for k in k0..=k1 {
        for m in [1.0, 2.0, 5.0] {
            let t = m * 10f64.powi(k);
            if t >= lo * (1.0 - 1e-9) && t <= hi * (1.0 + 1e-9) {
                out.push(t);
            }
        }
    }
    out
}

/// A log-log panel of E against the distance from the moved source, with
/// the law's points dashed and the fitted exponent in the legend.
fn loglog_panel(s: &mut String, r: &SweepResult, i: usize, y0: f64) {
    let m = &r.spec.measures[i];
    let pts: Vec<Point> = r
        .runs
        .iter()
        .filter_map(|run| {
            let d = run.distance_m.get(i).copied().flatten()?;
            let rd = &run.readings[i];
            Some((
                d,
                rd.value.number(),
                rd.predicted.as_ref().and_then(super::measure::Cell::number),
            ))
        })
        .filter(|p| p.0 > 0.0)
        .collect();
    let (px0, px1) = (LEFT, W - RIGHT);
    let (py0, py1) = (y0 + 8.0, y0 + PANEL_H - BOTTOM);
    let ys: Vec<f64> = pts
        .iter()
        .flat_map(|p| [p.1, p.2])
        .flatten()
        .filter(|y| *y > 0.0)
        .collect();
    let (Some((xa, xb)), Some((ya, yb))) =
        (range(pts.iter().map(|p| p.0)), range(ys.iter().copied()))
    else {
        return;
    };
    if xa <= 0.0 || ya <= 0.0 {
        return;
    }
    let (lxa, lxb, lya, lyb) = (xa.ln(), xb.ln(), (ya * 0.8).ln(), (yb * 1.25).ln());
    let fx = |x: f64| px0 + (x.ln() - lxa) / (lxb - lxa) * (px1 - px0);
    let fy = |y: f64| py1 - (y.ln() - lya) / (lyb - lya) * (py1 - py0);
    s.push_str(&format!(
        "<g class=\"panel loglog\" data-measure=\"{}\">\n<rect x=\"{px0}\" y=\"{py0}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#888\"/>\n",
        esc(&m.text),
        px1 - px0,
        py1 - py0
    ));
    for t in log_ticks(xa, xb) {
        s.push_str(&format!(
            "<line x1=\"{0:.1}\" y1=\"{py1:.1}\" x2=\"{0:.1}\" y2=\"{1:.1}\" stroke=\"#888\"/><text x=\"{0:.1}\" y=\"{2:.1}\" text-anchor=\"middle\">{3}</text>\n",
            fx(t), py1 + 5.0, py1 + 18.0, log_tick_label(t)
        ));
    }
    for t in log_ticks(ya * 0.8, yb * 1.25) {
        s.push_str(&format!(
            "<line x1=\"{px0:.1}\" y1=\"{0:.1}\" x2=\"{px1:.1}\" y2=\"{0:.1}\" stroke=\"#eee\"/><text x=\"{1:.1}\" y=\"{2:.1}\" text-anchor=\"end\">{3}</text>\n",
            fy(t), px0 - 6.0, fy(t) + 4.0, log_tick_label(t)
        ));
    }
    s.push_str(&format!(
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">distance r from the moved source [m] (log scale)</text>\n",
        (px0 + px1) / 2.0,
        py1 + 34.0
    ));
    let unit = unit_suffix(r, i);
    s.push_str(&format!(
        "<text transform=\"translate(16 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}{} (log)</text>\n",
        (py0 + py1) / 2.0,
        esc(&m.text),
        esc(&unit)
    ));
    let line = |sel: &dyn Fn(&Point) -> Option<f64>| -> String {
        let mut v: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| Some((p.0, sel(p).filter(|y| *y > 0.0)?)))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v.iter()
            .enumerate()
            .map(|(k, (x, y))| {
                format!(
                    "{}{:.1},{:.1} ",
                    if k == 0 { "M" } else { "L" },
                    fx(*x),
                    fy(*y)
                )
            })
            .collect()
    };
    let meas = line(&|p| p.1);
    s.push_str(&format!("<path class=\"measured\" d=\"{meas}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"/>\n", LINES[0]));
    for p in &pts {
        if let Some(y) = p.1.filter(|y| *y > 0.0) {
            s.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.2\" fill=\"{}\"/>\n",
                fx(p.0),
                fy(y),
                LINES[0]
            ));
        }
    }
    let pred = line(&|p| p.2);
    s.push_str(&format!(
        "<path class=\"predicted\" d=\"{pred}\" fill=\"none\" stroke=\"#222\" stroke-width=\"1.4\" stroke-dasharray=\"6 4\"/>\n"
    ));
    let fitted: Vec<(f64, f64)> = pts.iter().filter_map(|p| Some((p.0, p.1?))).collect();
    let k = super::sweep::fit_power(&fitted)
        .map(|f| {
            format!(
                "measured: log-log slope k = {} ± {}",
                fmt_sig(f.slope, 5),
                fmt_sig(f.slope_stderr, 2)
            )
        })
        .unwrap_or_else(|| "measured".into());
    let (lx, ly) = (px1 - 330.0, py0 + 16.0);
    s.push_str(&format!(
        "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{}\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\">{}</text>\n",
        lx + 22.0, LINES[0], lx + 28.0, ly + 4.0, esc(&k)
    ));
    s.push_str(&format!(
        "<line x1=\"{lx:.1}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"#222\" stroke-width=\"1.4\" stroke-dasharray=\"6 4\"/><text x=\"{2:.1}\" y=\"{3:.1}\">predicted: I cos θ / r² (slope −2 on the normal)</text>\n</g>\n",
        ly + 16.0, lx + 22.0, lx + 28.0, ly + 20.0
    ));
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
    let loglog: Vec<usize> = (0..r.spec.measures.len())
        .filter(|&i| {
            matches!(r.spec.measures[i].kind, Kind::PointE { .. })
                && r.runs
                    .iter()
                    .filter(|run| run.distance_m.get(i).copied().flatten().is_some())
                    .count()
                    >= 2
        })
        .collect();
    let n = r.spec.measures.len() + loglog.len();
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
        let unit = unit_suffix(r, i);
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
        let xt = ticks(xa, xb);
        for &t in &xt {
            s.push_str(&format!(
                "<line x1=\"{0:.1}\" y1=\"{py1:.1}\" x2=\"{0:.1}\" y2=\"{1:.1}\" stroke=\"#888\"/><text x=\"{0:.1}\" y=\"{2:.1}\" text-anchor=\"middle\">{3}</text>\n",
                fx(t), py1 + 5.0, py1 + 18.0, tick_label(t, &xt)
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
            let yt = ticks(ya, yb);
            for &t in &yt {
                s.push_str(&format!(
                    "<line x1=\"{px0:.1}\" y1=\"{0:.1}\" x2=\"{px1:.1}\" y2=\"{0:.1}\" stroke=\"#eee\"/><text x=\"{1:.1}\" y=\"{2:.1}\" text-anchor=\"end\">{3}</text>\n",
                    fy(t), px0 - 6.0, fy(t) + 4.0, tick_label(t, &yt)
                ));
            }
        }
        for (g, key) in groups.iter().enumerate() {
            let colour = LINES[g % LINES.len()];
            let pts: Vec<&Point> = r
                .runs
                .iter()
                .zip(&series)
                .filter(|(run, _)| r.spec.zip || &key_of(&run.values) == key)
                .map(|(_, p)| p)
                .collect();
            let path = |sel: &dyn Fn(&Point) -> Option<f64>| -> String {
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
            let meas = path(&|p| p.1);
            if !meas.is_empty() {
                s.push_str(&format!(
                    "<path class=\"measured\" d=\"{meas}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.8\"/>\n"
                ));
            }
            let pred = path(&|p| p.2);
            if !pred.is_empty() {
                s.push_str(&format!(
                    "<path class=\"predicted\" d=\"{pred}\" fill=\"none\" stroke=\"#222\" stroke-width=\"1.4\" stroke-dasharray=\"6 4\"/>\n"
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
        // Legend, on a white ground so that lines under it do not hide it.
        let mut ly = py0 + 16.0;
        let lx = px1 - 250.0;
        let rows = groups.len().min(6) + usize::from(series.iter().any(|p| p.2.is_some()));
        s.push_str(&format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"244\" height=\"{:.1}\" fill=\"white\" opacity=\"0.85\"/>\n",
            lx - 6.0,
            py0 + 4.0,
            rows as f64 * 16.0 + 8.0
        ));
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
        if series.iter().any(|p| p.2.is_some()) {
            s.push_str(&format!(
                "<line x1=\"{lx:.1}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"#222\" stroke-width=\"1.4\" stroke-dasharray=\"6 4\"/><text x=\"{2:.1}\" y=\"{3:.1}\">predicted: {4}</text>\n",
                ly, lx + 22.0, lx + 28.0, ly + 4.0, esc(short_law(&m.kind))
            ));
        }
        s.push_str("</g>\n");
    }
    for (j, &i) in loglog.iter().enumerate() {
        let y0 = TOP + (r.spec.measures.len() + j) as f64 * (PANEL_H + 10.0);
        loglog_panel(&mut s, r, i, y0);
    }
    s.push_str("</svg>\n");
    s
}

fn short_law(k: &Kind) -> &'static str {
    match k {
        Kind::PointE { .. } => "I cos θ / r²",
        Kind::Ratio { .. } => "ratio of I cos θ / r²",
        Kind::ShadowArea(_) => "projected silhouette",
        Kind::PenumbraWidth(_) | Kind::ShadowWidth(..) => "similar triangles",
        _ => "",
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn log_tick_labels_are_short() {
        assert_eq!(super::log_tick_label(0.150_000_000_000_000_02), "0.15");
        assert_eq!(super::log_tick_label(50.0), "50");
        assert_eq!(super::log_tick_label(0.5), "0.5");
        assert_eq!(super::log_tick_label(2e-6), "2.0e-6");
    }
}
