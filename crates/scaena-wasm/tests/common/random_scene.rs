//! Random stages for the tests that compare the Lab's engine with the
//! library: `tests/parity.rs` here (the engine's functions, natively) and
//! `crates/scaena-server/tests/browser/browser_wasm.rs` (the built module in the
//! page), which includes this file with `#[path]`. One generator, so both
//! draw their stages the same way; each says what it wants with
//! [`Stages`] (the same seed and options give the same scene).

use scaena::scene::{SceneFile, parse_toml};

/// A small deterministic generator (no dependency needed).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// What the random stages have besides people, a sphere and lights.
#[derive(Debug, Clone, Copy)]
pub struct Stages {
    /// The wall's pixels.
    pub resolution: (usize, usize),
    /// Sometimes (30 %) a floor of 48 × 40 pixels as a second surface.
    pub floor: bool,
    /// Sometimes (15 % of the lights) a light turned off.
    pub lights_off: bool,
}

/// A random stage: one or two people, maybe a sphere, one to four lights of
/// random kind, colour and size, on the note's wall (and what `o` asks for).
pub fn random_scene(seed: u64, o: Stages) -> SceneFile {
    let mut r = Lcg(seed);
    let mut t = format!(
        "schema = 1\nname = \"random\"\n[[surface]]\nlabel = \"wall\"\ncentre_m = [0.0, 1.5, 5.0]\nnormal = [0.0, 0.0, -1.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [6.0, 3.0]\nresolution = [{}, {}]\n",
        o.resolution.0, o.resolution.1
    );
    if o.floor && r.next() < 0.3 {
        t += "[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 2.5]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [6.0, 5.0]\nresolution = [48, 40]\n";
    }
    for _ in 0..(1 + (r.next() * 2.0) as usize) {
        t += &format!(
            "[[occluder]]\nkind = \"person\"\nposition_m = [{:.3}, 0.0, {:.3}]\n",
            r.range(-1.5, 1.5),
            r.range(1.5, 3.5)
        );
    }
    if r.next() < 0.5 {
        t += &format!(
            "[[occluder]]\nkind = \"sphere\"\ncentre_m = [{:.3}, {:.3}, {:.3}]\nradius_m = {:.3}\n",
            r.range(-2.0, 2.0),
            r.range(0.5, 2.5),
            r.range(3.0, 4.5),
            r.range(0.1, 0.4)
        );
    }
    let colours = ["warm-white", "red", "green", "blue", "white"];
    for k in 0..(1 + (r.next() * 4.0) as usize) {
        let kind = r.next();
        let (soft, panel) = (kind < 0.5, (0.5..0.65).contains(&kind));
        t += &format!(
            "[[source]]\nlabel = \"s{k}\"\ntype = \"{}\"\nposition_m = [{:.3}, {:.3}, {:.3}]\nintensity = {:.3}\ncolour = \"{}\"\n",
            if soft {
                "soft"
            } else if panel {
                "panel"
            } else {
                "point"
            },
            r.range(-3.0, 3.0),
            r.range(1.0, 4.0),
            r.range(-1.0, 1.0),
            r.range(1.0, 10.0),
            colours[(r.next() * colours.len() as f64) as usize % colours.len()]
        );
        if soft {
            t += &format!("diameter_m = {:.3}\n", r.range(0.1, 0.8));
            // a quarter with the converged sampling
            if r.next() < 0.25 {
                t += "sampling = \"converged\"\n";
            } else {
                t += &format!(
                    "subsources = {}\n",
                    [4, 8, 16, 32][(r.next() * 4.0) as usize % 4]
                );
            }
        }
        if panel {
            // a converged rectangular panel aimed at the stage
            t += &format!(
                "panel_size_m = [{:.3}, {:.3}]\naim_at_m = [0.0, 1.0, 3.5]\nsampling = \"converged\"\n",
                r.range(0.2, 1.0),
                r.range(0.2, 0.8)
            );
        }
        if o.lights_off && r.next() < 0.15 {
            t += "enabled = false\n";
        }
    }
    parse_toml(&t).unwrap_or_else(|e| panic!("{e}\n{t}"))
}
