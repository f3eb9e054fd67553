//! What the fuzz targets share.
#![allow(dead_code)]

use scaena::scene::{FileLoader, NoFiles, SceneFile, resolve_scene};

/// Gives every `ies = "…"` path the same small valid profile, so that the
/// rest of a scene that names files is resolved too.
pub struct OneProfile;

pub const PROFILE: &str = "IESNA:LM-63-2002\n[TEST] fuzz\nTILT=NONE\n1 -1 1 3 2 1 2 0 0 0\n1 1 0\n0 45 90\n0 90\n1000 800 100\n1000 700 50\n";

impl FileLoader for OneProfile {
    fn load(&self, _path: &str) -> Result<String, String> {
        Ok(PROFILE.to_string())
    }
}

/// Resolve the scene with and without files; a scene that resolves must
/// still resolve after a trip through TOML (what `export/toml` writes).
pub fn check_scene_file(file: &SceneFile, files: &dyn FileLoader) {
    let _ = resolve_scene(file, &NoFiles);
    if resolve_scene(file, files).is_ok()
        && let Ok(text) = toml::to_string_pretty(file)
    {
        let back = scaena::scene::parse_toml(&text);
        assert!(back.is_ok(), "exported TOML does not parse: {back:?}\n{text}");
    }
}

/// A parsed profile (IES LM-63 or EULUMDAT) answers every direction with a
/// finite, non-negative intensity, and its peak is finite and non-negative.
pub fn check_profile(p: &scaena::photometry::IesProfile) {
    let peak = p.peak_cd();
    assert!(peak.is_finite() && peak >= 0.0, "peak {peak}");
    for g in 0..=12 {
        for c in 0..=8 {
            let gamma = f64::from(g) * std::f64::consts::PI / 12.0;
            let cc = f64::from(c) * std::f64::consts::PI / 4.0;
            let i = p.intensity_cd(gamma, cc);
            assert!(i.is_finite() && i >= 0.0, "I({gamma}, {cc}) = {i}");
        }
    }
}
