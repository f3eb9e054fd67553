//! A small library of common theatrical colour filters ("gels").
//!
//! A gel is modelled as a per-channel **linear sRGB transmission** in `[0, 1]`
//! that multiplies the colour of the light passing through it
//! ([`Gel::apply`]). Real gels have spectral transmission curves; a
//! three-channel factor is an approximation that is exact only for the source
//! spectrum it was derived for. All values here are **approximations** chosen
//! to look and measure plausibly, not manufacturer data.
//!
//! # Colour-temperature gels
//!
//! The CTB/CTO family is *computed* from the Planckian colours of
//! [`cct_to_linear_srgb`] so that it is consistent with the rest of SCAENA:
//! for a conversion from source temperature `Ts` to target temperature `Tt`
//! with nominal luminous transmission `τ`,
//!
//! `t_i = k · rgb(Tt)_i / rgb(Ts)_i`,  `k = min(τ, 1 / max_i(rgb(Tt)_i / rgb(Ts)_i))`
//!
//! where `rgb(T)` is `cct_to_linear_srgb(T)` (luminance 1). A `Ts` source
//! through the gel therefore has exactly the chromaticity of `Tt` and
//! luminance `k` (= τ unless a channel would exceed 1).
//!
//! | gel | conversion | τ |
//! |---|---|---|
//! | Full CTB | 3200 K → 5600 K | 0.36 |
//! | Half CTB | 3200 K → 4100 K | 0.52 |
//! | Quarter CTB | 3200 K → 3500 K | 0.70 |
//! | Full CTO | 5600 K → 3200 K | 0.55 |
//! | Half CTO | 5600 K → 3800 K | 0.73 |
//! | Quarter CTO | 5600 K → 4500 K | 0.83 |
//!
//! The colour gels use fixed triples whose luminance is close to the
//! published luminous transmission of typical gels of that name.
//!
//! # Lookup
//!
//! [`gel_by_name`] ignores ASCII case, spaces, hyphens and underscores, so
//! `"full CTO"`, `"Full-CTO"` and `"fullcto"` all find "Full CTO". A few
//! shorthands are accepted too: `"CTO"`/`"CTB"` (full), `"1/2 CTB"`,
//! `"1/4 CTO"`, `"+green"`.

use std::sync::LazyLock;

use super::{Rgb, luminance, planck::cct_to_linear_srgb};

/// A colour filter: a name, a short description and a linear sRGB
/// per-channel transmission (each in `[0, 1]`, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gel {
    /// Display name, e.g. `"Full CTB"`.
    pub name: &'static str,
    /// One-line human description, including that it is an approximation.
    pub description: &'static str,
    /// Linear sRGB transmission per channel, each in `[0, 1]`.
    pub transmission: Rgb,
}

impl Gel {
    /// The colour of `light` after passing through the gel:
    /// `out_i = light_i · transmission_i`.
    pub fn apply(&self, light: Rgb) -> Rgb {
        [
            light[0] * self.transmission[0],
            light[1] * self.transmission[1],
            light[2] * self.transmission[2],
        ]
    }

    /// Luminous transmission for a D65-white source, i.e.
    /// `luminance(transmission) = 0.2126 t_R + 0.7152 t_G + 0.0722 t_B`.
    /// (For the CT gels the transmission *for their design source* is the
    /// τ in the module table, which differs slightly from this value.)
    pub fn luminous_transmission(&self) -> f64 {
        luminance(self.transmission)
    }
}

/// Definition of a colour-temperature conversion gel.
struct CtGel {
    name: &'static str,
    description: &'static str,
    source_k: f64,
    target_k: f64,
    luminous_transmission: f64,
}

const CT_GELS: [CtGel; 6] = [
    CtGel {
        name: "Full CTO",
        description: "full colour temperature orange: 5600 K daylight to 3200 K tungsten look (approximation)",
        source_k: 5600.0,
        target_k: 3200.0,
        luminous_transmission: 0.55,
    },
    CtGel {
        name: "Half CTO",
        description: "half colour temperature orange: 5600 K to about 3800 K (approximation)",
        source_k: 5600.0,
        target_k: 3800.0,
        luminous_transmission: 0.73,
    },
    CtGel {
        name: "Quarter CTO",
        description: "quarter colour temperature orange: 5600 K to about 4500 K (approximation)",
        source_k: 5600.0,
        target_k: 4500.0,
        luminous_transmission: 0.83,
    },
    CtGel {
        name: "Full CTB",
        description: "full colour temperature blue: 3200 K tungsten to 5600 K daylight look (approximation)",
        source_k: 3200.0,
        target_k: 5600.0,
        luminous_transmission: 0.36,
    },
    CtGel {
        name: "Half CTB",
        description: "half colour temperature blue: 3200 K to about 4100 K (approximation)",
        source_k: 3200.0,
        target_k: 4100.0,
        luminous_transmission: 0.52,
    },
    CtGel {
        name: "Quarter CTB",
        description: "quarter colour temperature blue: 3200 K to about 3500 K (approximation)",
        source_k: 3200.0,
        target_k: 3500.0,
        luminous_transmission: 0.70,
    },
];

/// Fixed-triple gels (approximate linear sRGB transmissions).
const FIXED_GELS: [Gel; 10] = [
    Gel {
        name: "Plus Green",
        description: "plus green: adds green to match fluorescent/discharge sources, luminous transmission about 0.79 (approximation)",
        transmission: [0.62, 0.86, 0.55],
    },
    Gel {
        name: "Minus Green",
        description: "minus green (magenta): removes green from discharge sources, luminous transmission about 0.56 (approximation)",
        transmission: [0.85, 0.45, 0.80],
    },
    Gel {
        name: "Primary Red",
        description: "saturated primary red, luminous transmission about 0.11 (approximation)",
        transmission: [0.50, 0.010, 0.010],
    },
    Gel {
        name: "Primary Green",
        description: "saturated primary green, luminous transmission about 0.12 (approximation)",
        transmission: [0.020, 0.16, 0.030],
    },
    Gel {
        name: "Medium Blue",
        description: "medium blue, luminous transmission about 0.09 (approximation)",
        transmission: [0.010, 0.060, 0.60],
    },
    Gel {
        name: "Congo Blue",
        description: "deep violet-blue (congo blue), luminous transmission about 0.02 (approximation)",
        transmission: [0.020, 0.003, 0.22],
    },
    Gel {
        name: "Lavender",
        description: "lavender, luminous transmission about 0.42 (approximation)",
        transmission: [0.55, 0.35, 0.75],
    },
    Gel {
        name: "Straw",
        description: "pale straw yellow, luminous transmission about 0.83 (approximation)",
        transmission: [0.95, 0.82, 0.50],
    },
    Gel {
        name: "Amber",
        description: "medium amber, luminous transmission about 0.57 (approximation)",
        transmission: [0.95, 0.50, 0.080],
    },
    Gel {
        name: "Bastard Amber",
        description: "bastard amber (pale warm pink-amber), luminous transmission about 0.78 (approximation)",
        transmission: [0.95, 0.75, 0.55],
    },
];

/// Shorthand spellings (already normalised) and the gel name they mean.
const ALIASES: [(&str, &str); 9] = [
    ("cto", "Full CTO"),
    ("ctb", "Full CTB"),
    ("1/2cto", "Half CTO"),
    ("1/4cto", "Quarter CTO"),
    ("1/2ctb", "Half CTB"),
    ("1/4ctb", "Quarter CTB"),
    ("+green", "Plus Green"),
    ("plusgreen", "Plus Green"),
    ("minusgreen", "Minus Green"),
];

/// Transmission of a CT conversion gel (see the module documentation).
fn ct_transmission(source_k: f64, target_k: f64, tau: f64) -> Rgb {
    let (Ok(source), Ok(target)) = (cct_to_linear_srgb(source_k), cct_to_linear_srgb(target_k))
    else {
        return [tau; 3];
    };
    let mut ratio = [0.0; 3];
    for ((r, s), t) in ratio.iter_mut().zip(source).zip(target) {
        *r = if s > 0.0 { t / s } else { 0.0 };
    }
    let max = ratio.iter().copied().fold(0.0, f64::max);
    let k = if max * tau > 1.0 { 1.0 / max } else { tau };
    ratio.map(|r| (k * r).clamp(0.0, 1.0))
}

static GELS: LazyLock<Vec<Gel>> = LazyLock::new(|| {
    CT_GELS
        .iter()
        .map(|g| Gel {
            name: g.name,
            description: g.description,
            transmission: ct_transmission(g.source_k, g.target_k, g.luminous_transmission),
        })
        .chain(FIXED_GELS)
        .collect()
});

/// All built-in gels (CT gels first, then colours). Built on first use.
pub fn gels() -> &'static [Gel] {
    &GELS
}

/// All built-in gels as a list of references, in [`gels`] order (for
/// listing them, e.g. `for g in all_gels() { … }`).
pub fn all_gels() -> Vec<&'static Gel> {
    gels().iter().collect()
}

/// Display names of all built-in gels, in [`gels`] order.
pub fn gel_names() -> impl Iterator<Item = &'static str> {
    gels().iter().map(|g| g.name)
}

/// Lower-cases ASCII and drops spaces, hyphens and underscores.
fn normalise(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '-' | '_') && !c.is_whitespace())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// Looks up a built-in gel by name, ignoring ASCII case, whitespace, hyphens
/// and underscores (`"half-ctb"`, `"Half CTB"` and `"HALF_CTB"` are equal).
/// Also accepts the shorthands listed in the module documentation.
pub fn gel_by_name(name: &str) -> Option<&'static Gel> {
    let key = normalise(name);
    let target = ALIASES
        .iter()
        .find(|(alias, _)| *alias == key)
        .map(|(_, canonical)| normalise(canonical))
        .unwrap_or(key);
    gels().iter().find(|g| normalise(g.name) == target)
}

#[cfg(test)]
mod tests {
    use super::super::planck::{linear_srgb_to_xyz, xyz_to_xy};
    use super::*;

    fn xy_of(rgb: Rgb) -> [f64; 2] {
        xyz_to_xy(linear_srgb_to_xyz(rgb))
    }

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    fn cct(t: f64) -> Rgb {
        cct_to_linear_srgb(t).expect("in range")
    }

    fn gel(name: &str) -> &'static Gel {
        gel_by_name(name).expect("known gel")
    }

    #[test]
    fn names_resolve_case_and_separator_insensitively() {
        for spelling in [
            "Full CTO",
            "full cto",
            "FULL-CTO",
            "full_cto",
            "fullcto",
            " Full  CTO ",
            "cto",
        ] {
            assert_eq!(
                gel_by_name(spelling).map(|g| g.name),
                Some("Full CTO"),
                "{spelling}"
            );
        }
        assert_eq!(gel_by_name("half-ctb").map(|g| g.name), Some("Half CTB"));
        assert_eq!(gel_by_name("1/4 CTB").map(|g| g.name), Some("Quarter CTB"));
        assert_eq!(
            gel_by_name("congo_blue").map(|g| g.name),
            Some("Congo Blue")
        );
        assert_eq!(gel_by_name("PlusGreen").map(|g| g.name), Some("Plus Green"));
        assert_eq!(
            gel_by_name("minus green").map(|g| g.name),
            Some("Minus Green")
        );
        assert!(gel_by_name("no such gel").is_none());
        assert!(gel_by_name("").is_none());
    }

    #[test]
    fn every_name_resolves_to_itself_and_names_are_unique() {
        let names: Vec<&str> = gel_names().collect();
        assert!(names.len() >= 12);
        assert_eq!(all_gels().len(), names.len());
        for n in &names {
            assert_eq!(gel_by_name(n).map(|g| g.name), Some(*n));
        }
        let mut keys: Vec<String> = names.iter().map(|n| normalise(n)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), names.len());
        for required in [
            "Full CTO",
            "Half CTO",
            "Quarter CTO",
            "Full CTB",
            "Half CTB",
            "Quarter CTB",
            "Plus Green",
            "Minus Green",
            "Primary Red",
            "Congo Blue",
            "Medium Blue",
            "Primary Green",
            "Lavender",
            "Straw",
            "Amber",
        ] {
            assert!(names.contains(&required), "{required}");
        }
    }

    #[test]
    fn all_transmissions_are_in_unit_range() {
        for g in gels() {
            for t in g.transmission {
                assert!(
                    t.is_finite() && (0.0..=1.0).contains(&t),
                    "{}: {:?}",
                    g.name,
                    g.transmission
                );
            }
            assert!(g.luminous_transmission() > 0.0, "{}", g.name);
            assert!(!g.description.is_empty());
        }
    }

    #[test]
    fn full_ctb_turns_tungsten_into_daylight() {
        let tungsten = cct(3200.0);
        let through = gel("Full CTB").apply(tungsten);
        let target = xy_of(cct(5600.0));
        let before = dist(xy_of(tungsten), target);
        let after = dist(xy_of(through), target);
        assert!(before > 0.05, "{before}");
        assert!(after < 1e-9, "{after}");
        // Luminous transmission on its design source.
        assert!((luminance(through) - 0.36).abs() < 1e-9);
    }

    #[test]
    fn partial_ctb_lands_between() {
        let tungsten = cct(3200.0);
        let target = xy_of(cct(5600.0));
        let d_full = dist(xy_of(gel("Full CTB").apply(tungsten)), target);
        let d_half = dist(xy_of(gel("Half CTB").apply(tungsten)), target);
        let d_quarter = dist(xy_of(gel("Quarter CTB").apply(tungsten)), target);
        let d_none = dist(xy_of(tungsten), target);
        assert!(d_full < d_half && d_half < d_quarter && d_quarter < d_none);
        assert!(dist(xy_of(gel("Half CTB").apply(tungsten)), xy_of(cct(4100.0))) < 1e-9);
    }

    #[test]
    fn full_cto_turns_daylight_into_tungsten() {
        let daylight = cct(5600.0);
        let through = gel("Full CTO").apply(daylight);
        assert!(dist(xy_of(through), xy_of(cct(3200.0))) < 1e-9);
        assert!((luminance(through) - 0.55).abs() < 1e-9);
        let half = gel("Half CTO").apply(daylight);
        assert!(dist(xy_of(half), xy_of(cct(3800.0))) < 1e-9);
        let quarter = gel("Quarter CTO").apply(daylight);
        assert!(dist(xy_of(quarter), xy_of(cct(4500.0))) < 1e-9);
    }

    #[test]
    fn ctb_is_blue_and_cto_is_orange() {
        let ctb = gel("Full CTB").transmission;
        assert!(ctb[2] > ctb[1] && ctb[1] > ctb[0]);
        let cto = gel("Full CTO").transmission;
        assert!(cto[0] > cto[1] && cto[1] > cto[2]);
    }

    #[test]
    fn colour_gels_have_expected_dominant_channel() {
        let dominant = |name: &str| {
            let t = gel(name).transmission;
            (0..3).fold(0, |best, i| if t[i] > t[best] { i } else { best })
        };
        assert_eq!(dominant("Primary Red"), 0);
        assert_eq!(dominant("Primary Green"), 1);
        assert_eq!(dominant("Medium Blue"), 2);
        assert_eq!(dominant("Congo Blue"), 2);
        assert_eq!(dominant("Amber"), 0);
        let plus = gel("Plus Green").transmission;
        let minus = gel("Minus Green").transmission;
        assert!(plus[1] > plus[0] && plus[1] > plus[2]);
        assert!(minus[1] < minus[0] && minus[1] < minus[2]);
    }
}
