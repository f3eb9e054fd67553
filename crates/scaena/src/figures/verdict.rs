//! The verdict panel: both criteria sets' answers on M1 and the measures
//! behind them.

use super::text::{esc, fmt_num};
use crate::analysis::{Analysis, SurfaceAnalysis};
use std::fmt::Write;

pub(super) fn verdict_panel(
    svg: &mut String,
    criteria: &crate::analysis::Criteria,
    analysis: &Analysis,
    sa: &SurfaceAnalysis,
    x0: f64,
    y0: f64,
    w: f64,
) {
    let _ = write!(
        svg,
        r##"<text x="{x0:.1}" y="{:.1}" font-size="14" font-weight="bold" fill="#222">Is this one ideal point source (M1)?</text>"##,
        y0 - 8.0
    );
    let mut y = y0 + 10.0;
    for (name, note, v) in [
        ("physical (default)", false, &analysis.verdict.physical),
        (
            "note-v0.1 (the note's rules as written)",
            true,
            &analysis.verdict.note_v0_1,
        ),
    ] {
        let refuted = v.m1 == "refuted";
        let fill = if refuted { "#fde0d0" } else { "#d9f0d3" };
        let mut fired = crate::report::rules_fired(criteria, note, v);
        if fired.is_empty() {
            fired.push("no rule fired".to_string());
        }
        let bh = 26.0 + 15.0 * fired.len() as f64;
        let _ = write!(
            svg,
            r##"<rect x="{x0:.1}" y="{y:.1}" width="{w:.1}" height="{bh:.1}" rx="6" fill="{fill}" stroke="#888"/><text x="{:.1}" y="{:.1}" font-size="13" font-weight="bold">{}: M1 {}</text>"##,
            x0 + 8.0,
            y + 18.0,
            esc(name),
            v.m1.to_uppercase(),
        );
        for (k, f) in fired.iter().enumerate() {
            let _ = write!(
                svg,
                r##"<text class="rule" x="{:.1}" y="{:.1}" font-size="11.5">{}</text>"##,
                x0 + 8.0,
                y + 34.0 + 15.0 * k as f64,
                esc(f)
            );
        }
        y += bh + 8.0;
    }
    let sh = &sa.shadows;
    let fmt = |x: Option<f64>| x.map_or("unbounded".to_string(), fmt_num);
    let lines = [
        format!(
            "shadows: {} region(s) from {}",
            sh.shadow_count,
            if sh.sources_casting_shadows.is_empty() {
                "no source".to_string()
            } else {
                sh.sources_casting_shadows.join(", ")
            }
        ),
        {
            let w: Vec<String> = sa
                .sources
                .iter()
                .filter_map(|s| {
                    s.penumbra_width.as_ref().map(|p| {
                        format!(
                            "{} {:.2} m (similar triangles: {:.2}–{:.2})",
                            s.label,
                            p.measured_mean_m,
                            p.predicted_band_m[0],
                            p.predicted_band_m[1]
                        )
                    })
                })
                .collect();
            if w.is_empty() {
                "penumbra: none (no extended source casts a shadow here)".to_string()
            } else {
                format!("penumbra width: {}", w.join("; "))
            }
        },
        format!(
            "colour mixing: {} ({:.2} m²)",
            if sa.colour_mixing.detected {
                "yes"
            } else {
                "no"
            },
            sa.colour_mixing.mixing_area_m2
        ),
        format!(
            "contrast: tonemapped max/min {}, lit/shadow {}, U0 = Emin/Eavg {}",
            fmt(sa.contrast.tonemapped_max_over_min),
            crate::report::lit_over_shadow_text(sa, fmt),
            fmt(sa.contrast.uniformity_u0)
        ),
        format!(
            "illuminance on \"{}\": Emin {}, Eavg {}, Emax {} {}",
            sa.surface,
            fmt_num(sa.illuminance.min),
            fmt_num(sa.illuminance.avg),
            fmt_num(sa.illuminance.max),
            sa.illuminance_unit
        ),
    ];
    for l in lines {
        let _ = write!(
            svg,
            r##"<text x="{x0:.1}" y="{:.1}" font-size="12">{}</text>"##,
            y + 12.0,
            esc(&l)
        );
        y += 18.0;
    }
    if sa.clipping.flagged {
        let _ = write!(
            svg,
            r##"<text x="{x0:.1}" y="{:.1}" font-size="12" fill="#b00">⚠ display saturates on {:.1} % of pixels: brightness differences there are hidden</text>"##,
            y + 12.0,
            sa.clipping.saturated_fraction * 100.0
        );
    }
}
