//! Parsing colours from text: names, `#rrggbb` / `#rgb` hex, and colour
//! temperatures such as `3200K`.
//!
//! All results are **linear sRGB** ([`Rgb`]).
//!
//! | name | value |
//! |---|---|
//! | `white` | `[1, 1, 1]` (D65) |
//! | `black` | `[0, 0, 0]` |
//! | `red`, `green`, `blue` | the sRGB primaries, e.g. `[1, 0, 0]` |
//! | `cyan`, `magenta`, `yellow` | `[0, 1, 1]`, `[1, 0, 1]`, `[1, 1, 0]` |
//! | `amber` | sRGB `#FFBF00` decoded to linear: `[1, 0.5209, 0]` |
//! | `warm-white` | 3200 K tungsten, `cct_to_linear_srgb(3200)`, luminance 1 |
//! | `cool-white` | 5600 K, `cct_to_linear_srgb(5600)`, luminance 1 |
//! | `daylight` | 6504 K Planckian, `cct_to_linear_srgb(6504)`, luminance 1 |
//!
//! Note that the primaries do **not** have luminance 1 (red is 0.2126);
//! the white-ish names do. Names ignore ASCII case, surrounding whitespace,
//! and spaces/hyphens/underscores inside (`"Warm White"`, `"warm_white"`).

use super::{Rgb, planck::cct_to_linear_srgb, srgb_decode};

/// Every colour name [`parse_colour_name`] knows, in its canonical spelling.
pub const COLOUR_NAMES: &[&str] = &[
    "white",
    "warm-white",
    "cool-white",
    "daylight",
    "red",
    "green",
    "blue",
    "cyan",
    "magenta",
    "yellow",
    "amber",
    "black",
];

/// Lower-cases ASCII and drops whitespace, hyphens and underscores.
fn normalise(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, '-' | '_') && !c.is_whitespace())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// Black-body colour for names defined by a temperature; all such
/// temperatures are within the valid range, so the fallback is unreachable.
fn planckian(kelvin: f64) -> Rgb {
    cct_to_linear_srgb(kelvin).unwrap_or([1.0, 1.0, 1.0])
}

/// Looks up a colour name from the table in the module documentation.
/// Returns `None` for unknown names.
pub fn parse_colour_name(s: &str) -> Option<Rgb> {
    let rgb = match normalise(s).as_str() {
        "white" => [1.0, 1.0, 1.0],
        "black" => [0.0, 0.0, 0.0],
        "red" => [1.0, 0.0, 0.0],
        "green" => [0.0, 1.0, 0.0],
        "blue" => [0.0, 0.0, 1.0],
        "cyan" => [0.0, 1.0, 1.0],
        "magenta" => [1.0, 0.0, 1.0],
        "yellow" => [1.0, 1.0, 0.0],
        "amber" => [1.0, srgb_decode(191.0 / 255.0), 0.0],
        "warmwhite" => planckian(3200.0),
        "coolwhite" => planckian(5600.0),
        "daylight" => planckian(6504.0),
        _ => return None,
    };
    Some(rgb)
}

/// Value of one ASCII hex digit.
fn hex_digit(c: char) -> Option<u32> {
    c.to_digit(16)
}

/// Parses `#rrggbb` or `#rgb` (surrounding whitespace allowed, digits in
/// either case) as an **sRGB-encoded** colour and returns it decoded to
/// linear sRGB with [`srgb_decode`]: channel = `srgb_decode(n / 255)`, where
/// for `#rgb` each digit `d` means `n = 17·d` (`#f80` = `#ff8800`).
/// Returns `None` for anything else.
pub fn parse_hex(s: &str) -> Option<Rgb> {
    let digits: Vec<u32> = s
        .trim()
        .strip_prefix('#')?
        .chars()
        .map(hex_digit)
        .collect::<Option<Vec<u32>>>()?;
    let bytes: [u32; 3] = match digits.as_slice() {
        [r, g, b] => [r * 17, g * 17, b * 17],
        [r1, r0, g1, g0, b1, b0] => [r1 * 16 + r0, g1 * 16 + g0, b1 * 16 + b0],
        _ => return None,
    };
    Some(bytes.map(|n| srgb_decode(f64::from(n) / 255.0)))
}

/// Parses a colour temperature such as `"3200K"`, `"3200 K"` or `"5600k"`
/// into `cct_to_linear_srgb` (luminance 1); `None` if malformed or outside
/// 1000–40000 K.
fn parse_kelvin(s: &str) -> Option<Rgb> {
    let t = s.trim();
    let number = t.strip_suffix('K').or_else(|| t.strip_suffix('k'))?;
    let kelvin: f64 = number.trim_end().parse().ok()?;
    cct_to_linear_srgb(kelvin).ok()
}

/// Convenience parser accepting any of: a colour name
/// ([`parse_colour_name`]), a hex colour ([`parse_hex`]) or a colour
/// temperature with a `K` suffix (`"3200K"`, `"5600 K"`, valid range
/// 1000–40000 K, result of luminance 1).
pub fn parse_colour(s: &str) -> Option<Rgb> {
    parse_colour_name(s)
        .or_else(|| parse_hex(s))
        .or_else(|| parse_kelvin(s))
}

#[cfg(test)]
mod tests {
    use super::super::luminance;
    use super::*;

    fn close(a: Rgb, b: Rgb) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn basic_names() {
        assert_eq!(parse_colour_name("white"), Some([1.0, 1.0, 1.0]));
        assert_eq!(parse_colour_name("red"), Some([1.0, 0.0, 0.0]));
        assert_eq!(parse_colour_name("green"), Some([0.0, 1.0, 0.0]));
        assert_eq!(parse_colour_name("blue"), Some([0.0, 0.0, 1.0]));
        assert_eq!(parse_colour_name("cyan"), Some([0.0, 1.0, 1.0]));
        assert_eq!(parse_colour_name("magenta"), Some([1.0, 0.0, 1.0]));
        assert_eq!(parse_colour_name("yellow"), Some([1.0, 1.0, 0.0]));
        assert_eq!(parse_colour_name("  WHITE "), Some([1.0, 1.0, 1.0]));
        assert_eq!(parse_colour_name("mauve"), None);
        assert_eq!(parse_colour_name(""), None);
    }

    #[test]
    fn amber_is_orange_yellow() {
        let a = parse_colour_name("Amber").expect("known");
        assert_eq!(a[0], 1.0);
        assert!((a[1] - 0.5209).abs() < 1e-3, "{a:?}");
        assert_eq!(a[2], 0.0);
    }

    #[test]
    fn whites_are_planckian_with_unit_luminance() {
        let cases = [
            ("warm-white", 3200.0),
            ("cool-white", 5600.0),
            ("daylight", 6504.0),
        ];
        for (name, kelvin) in cases {
            let c = parse_colour_name(name).expect("known");
            assert!(
                close(c, cct_to_linear_srgb(kelvin).expect("in range")),
                "{name}"
            );
            assert!((luminance(c) - 1.0).abs() < 1e-12, "{name}");
        }
        assert_eq!(
            parse_colour_name("Warm White"),
            parse_colour_name("warm_white")
        );
        let warm = parse_colour_name("warm-white").expect("known");
        let cool = parse_colour_name("cool-white").expect("known");
        assert!(warm[0] > cool[0] && warm[2] < cool[2]);
    }

    #[test]
    fn hex_long_and_short() {
        assert_eq!(parse_hex("#ffffff"), Some([1.0, 1.0, 1.0]));
        assert_eq!(parse_hex("#000000"), Some([0.0, 0.0, 0.0]));
        assert_eq!(parse_hex("#FF0000"), Some([1.0, 0.0, 0.0]));
        assert_eq!(parse_hex("#f80"), parse_hex("#ff8800"));
        let grey = parse_hex(" #808080 ").expect("valid");
        let expected = srgb_decode(128.0 / 255.0);
        assert!(close(grey, [expected; 3]));
        assert!((expected - 0.2158605).abs() < 1e-6);
    }

    #[test]
    fn hex_rejects_malformed() {
        for s in [
            "",
            "#",
            "ffffff",
            "#ff",
            "#ffff",
            "#fffffff",
            "#gggggg",
            "#+f+f+f",
            "#ff ff ff",
            "#ééé",
            "##fff",
            "#-1-1-1",
        ] {
            assert_eq!(parse_hex(s), None, "{s:?}");
        }
    }

    #[test]
    fn general_parser() {
        assert_eq!(parse_colour("red"), Some([1.0, 0.0, 0.0]));
        assert_eq!(parse_colour("#00ff00"), Some([0.0, 1.0, 0.0]));
        let k = parse_colour("3200K").expect("valid");
        assert!(close(k, cct_to_linear_srgb(3200.0).expect("in range")));
        assert_eq!(parse_colour("3200 K"), parse_colour("3200k"));
        assert_eq!(parse_colour("500K"), None);
        assert_eq!(parse_colour("NaNK"), None);
        assert_eq!(parse_colour("K"), None);
        assert_eq!(parse_colour("banana"), None);
    }
}

#[cfg(test)]
mod names_tests {
    use super::*;

    #[test]
    fn every_listed_name_parses() {
        for n in COLOUR_NAMES {
            assert!(parse_colour_name(n).is_some(), "{n}");
        }
    }
}
