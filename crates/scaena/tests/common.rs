//! Helpers shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use scaena::scene::{NoFiles, Scene, parse_toml, resolve_scene};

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

pub fn render(s: &Scene) -> scaena::illuminance::Render {
    scaena::illuminance::render(s, scaena::illuminance::Method::Fast, &|_| {})
}
