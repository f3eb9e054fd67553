//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::file::OccluderFile;
use scaena::scene::{NoFiles, Scene, SceneFile, parse_toml, resolve_scene};
use scaena::view::keyframe::Timeline;

/// Resolve a TOML scene or panic with the error.
pub fn scene(toml: &str) -> Scene {
    let f = parse_toml(toml).unwrap_or_else(|e| panic!("parse: {e}"));
    resolve_scene(&f, &NoFiles).unwrap_or_else(|e| panic!("resolve: {e}"))
}

/// A wall at z = `z`, `w` × `h` m centred at (0, `cy`), `nx` × `ny` pixels.
pub fn wall(z: f64, w: f64, h: f64, cy: f64, nx: usize, ny: usize) -> String {
    format!(
        "[[surface]]\nlabel = \"wall\"\ncentre_m = [0.0, {cy}, {z}]\nnormal = [0.0, 0.0, -1.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [{w}, {h}]\nresolution = [{nx}, {ny}]\n"
    )
}

/// The message with which a scene that must be refused is refused.
pub fn refusal(toml: &str) -> String {
    let f = parse_toml(toml).unwrap_or_else(|e| panic!("parse: {e}"));
    match resolve_scene(&f, &NoFiles) {
        Ok(_) => panic!("accepted, but should be refused:\n{toml}"),
        Err(e) => e.to_string(),
    }
}

pub fn render(s: &Scene) -> scaena::illuminance::Render {
    scaena::illuminance::render(s, scaena::illuminance::Method::Fast, &|_| {})
}

// ---------------------------------------------------------------- profiles
// Builders shared by the photometric tests (tests/suite/photometric_frame.rs,
// tests/suite/eulumdat.rs): a downlight over a floor, and the (C, γ) convention
// written without the library.

/// An LM-63 file with γ = 0, 45, 90° and one candela value per C plane
/// (the same at every γ).
pub fn ies_profile(horizontal: &[f64], candela: &[f64]) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let rows: Vec<String> = candela.iter().map(|&c| list(&[c, c, c])).collect();
    format!(
        "IESNA:LM-63-2002\n[TEST] generated\nTILT=NONE\n1 -1 1 3 {} 1 2 0 0 0\n1 1 0\n0 45 90\n{}\n{}\n",
        horizontal.len(),
        list(horizontal),
        rows.join("\n")
    )
}

/// The scene text of a fixture 3 m above a 4 × 4 m floor (4 × 4 pixels)
/// at (0, 3, 0), aimed at `aim_at_m`, its profile inline; `extra` is added
/// to the source (e.g. `"roll_deg = 90.0\n"`).
pub fn fixture_text(profile: &str, aim_at_m: [f64; 3], extra: &str) -> String {
    let [x, y, z] = aim_at_m;
    format!(
        "schema = 1\n[settings]\nunits = \"photometric\"\nepsilon_m2 = 0.0\n[[surface]]\nlabel = \"floor\"\ncentre_m = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nu_axis = [1.0, 0.0, 0.0]\nsize_m = [4.0, 4.0]\nresolution = [4, 4]\n[[source]]\nposition_m = [0.0, 3.0, 0.0]\naim_at_m = [{x:?}, {y:?}, {z:?}]\n{extra}ies_data = '''\n{profile}'''\n"
    )
}

/// [`fixture_text`] aimed straight down.
pub fn downlight_text(profile: &str, extra: &str) -> String {
    fixture_text(profile, [0.0, 0.0, 0.0], extra)
}

/// A downlight 3 m above a floor, aimed straight down: its C0 plane points
/// towards +z (the default frame for a vertical aim).
pub fn downlight(profile: &str) -> Scene {
    scene(&downlight_text(profile, ""))
}

/// The illuminance the (C, γ) convention gives at the floor point `p`
/// from the downlight at (0, 3, 0), written without the library: C0
/// towards +z, C counter-clockwise seen from above, so C90 towards +x
/// (stage right), C180 towards −z, C270 towards −x; `i_of_c` is the
/// profile's I(C) unfolded on the circle (the same at every γ).
pub fn downlight_e(p: glam::DVec3, i_of_c: &dyn Fn(f64) -> f64) -> f64 {
    let d = p - glam::DVec3::new(0.0, 3.0, 0.0);
    let c = d.x.atan2(d.z).to_degrees().rem_euclid(360.0);
    let r2 = d.length_squared();
    i_of_c(c) * (3.0 / r2.sqrt()) / r2
}

/// Linear interpolation of (C, I) pairs that cover [0, 360].
pub fn interp(table: &[(f64, f64)]) -> impl Fn(f64) -> f64 + '_ {
    move |c: f64| {
        for w in table.windows(2) {
            let ((c0, i0), (c1, i1)) = (w[0], w[1]);
            if c >= c0 && c <= c1 {
                return i0 + (i1 - i0) * (c - c0) / (c1 - c0);
            }
        }
        table[0].1
    }
}

/// The labels of a scene file's sources and occluders, as resolved.
pub fn labels(file: &SceneFile) -> (Vec<String>, Vec<String>) {
    let scene = resolve_scene(file, &NoFiles).expect("scene resolves");
    (
        scene.sources.iter().map(|s| s.label.clone()).collect(),
        scene.occluders.iter().map(|o| o.label.clone()).collect(),
    )
}

/// A scene file's keyframes, read against its labels.
pub fn timeline(file: &SceneFile) -> Timeline {
    let (s, o) = labels(file);
    let s: Vec<&str> = s.iter().map(String::as_str).collect();
    let o: Vec<&str> = o.iter().map(String::as_str).collect();
    Timeline::of(file, &s, &o).expect("keyframes valid")
}

/// Where the first occluder, a person (the walking singer), stands.
pub fn singer(file: &SceneFile) -> [f64; 3] {
    match &file.occluders[0] {
        OccluderFile::Person { position_m, .. } => *position_m,
        _ => panic!("the singer is a person"),
    }
}
