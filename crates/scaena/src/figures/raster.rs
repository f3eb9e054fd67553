//! PNG figures for slides: an SVG figure rasterised with resvg.
//!
//! Text is drawn with DejaVu Sans (regular and bold), shipped in
//! `crates/scaena/assets/fonts/` with its licence and compiled into the
//! library: no system font is looked up, so the same figure gives the same
//! PNG on every machine. Every family the SVG names (`sans-serif`) maps to
//! it; a weight of 600 or more takes the bold face.
//!
//! Tested by `tests::png_has_text_and_the_figure_size` (the PNG has the
//! figure's size times the scale, and dark text pixels where the SVG has
//! only text).

use resvg::{tiny_skia, usvg};

/// DejaVu Sans, regular (licence: `assets/fonts/LICENSE-DejaVu.txt`).
const SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// DejaVu Sans, bold.
const SANS_BOLD: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-Bold.ttf");

/// The two shipped faces, whatever family the SVG asks for.
struct ShippedFonts;

impl usvg::FontResolver for ShippedFonts {
    fn select_font(&self, font: &usvg::Font) -> Option<usvg::FontKey> {
        Some(usvg::FontKey(u64::from(font.weight() >= 600)))
    }

    fn select_fallback(
        &self,
        _c: char,
        _font: &usvg::Font,
        _used: &[usvg::FontKey],
    ) -> Option<usvg::FontKey> {
        // One family: a glyph DejaVu Sans lacks is not drawn.
        None
    }

    fn load(&self, key: usvg::FontKey) -> Option<usvg::FontData> {
        Some(usvg::FontData::new(
            if key.0 == 1 { SANS_BOLD } else { SANS },
            0,
        ))
    }
}

/// The largest PNG side this makes, pixels (a figure asking for more is
/// drawn at a smaller scale).
pub const MAX_SIDE_PX: u32 = 8192;

/// Rasterise an SVG figure to PNG bytes at `scale` PNG pixels per SVG
/// pixel (2 gives a sharp slide from the 1280-pixel-wide figures), on the
/// figure's own (white) background.
///
/// # Errors
/// If the SVG does not parse (the figures here always do) or the PNG
/// cannot be encoded.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, String> {
    let opt = usvg::Options {
        font_family: "DejaVu Sans".into(),
        ..usvg::Options::default()
    };
    let resolvers = usvg::Resolvers {
        font: &ShippedFonts,
        ..usvg::Resolvers::default()
    };
    let tree = usvg::Tree::from_str(svg, &opt, &resolvers).map_err(|e| format!("SVG: {e}"))?;
    let size = tree.size();
    let longest = size.width().max(size.height()).max(1.0);
    // At most MAX_SIDE_PX a side, however long the figure (no floor on the
    // scale: a floor let a figure thousands of times taller than wide ask
    // for a pixmap of many gigabytes).
    let scale = scale.min(MAX_SIDE_PX as f32 / longest);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!(
            "SVG: a figure of {} × {} cannot be rasterised",
            size.width(),
            size.height()
        ));
    }
    let w = ((size.width() * scale).ceil() as u32).clamp(1, MAX_SIDE_PX);
    let h = ((size.height() * scale).ceil() as u32).clamp(1, MAX_SIDE_PX);
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| format!("no {w} × {h} pixel image"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| format!("PNG: {e}"))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_figure_far_taller_than_wide_is_rasterised_within_the_side_limit() {
        // (A scale floor once made this ask for a pixmap of gigabytes.)
        let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10000000"><rect width="100%" height="100%" fill="#000"/></svg>"##;
        let png = svg_to_png(svg, 2.0).unwrap();
        let img = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert!(
            img.height() <= MAX_SIDE_PX && img.width() >= 1,
            "{} × {}",
            img.width(),
            img.height()
        );
    }

    #[test]
    fn png_has_text_and_the_figure_size() {
        let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="50" font-family="sans-serif"><rect width="100%" height="100%" fill="#fff"/><text x="10" y="35" font-size="30">stage left</text></svg>"##;
        let png = svg_to_png(svg, 2.0).unwrap();
        let img = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((img.width(), img.height()), (400, 100));
        // Without a font the text would not be drawn and every pixel white.
        let dark = img
            .pixels()
            .iter()
            .filter(|p| p.red() < 100 && p.green() < 100 && p.blue() < 100)
            .count();
        assert!(dark > 500, "{dark} dark pixels");
        let bold = svg.replace("font-size", r#"font-weight="bold" font-size"#);
        let img_bold = tiny_skia::Pixmap::decode_png(&svg_to_png(&bold, 2.0).unwrap()).unwrap();
        let dark_bold = img_bold
            .pixels()
            .iter()
            .filter(|p| p.red() < 100 && p.green() < 100 && p.blue() < 100)
            .count();
        assert!(dark_bold > dark, "bold {dark_bold} vs regular {dark}");
    }
}
