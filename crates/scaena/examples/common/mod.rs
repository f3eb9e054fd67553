//! What the development examples share: their arguments, the preset scene
//! they load, and the median of repeated runs.

use std::time::{Duration, Instant};

/// The command line after the program name.
pub struct Args(Vec<String>);

impl Args {
    pub fn from_env() -> Args {
        Args(std::env::args().skip(1).collect())
    }

    /// Argument `i`, or `default`.
    pub fn text(&self, i: usize, default: &str) -> String {
        self.0
            .get(i)
            .cloned()
            .unwrap_or_else(|| default.to_string())
    }

    /// Argument `i` as a number, or `default`.
    pub fn num(&self, i: usize, default: u64) -> u64 {
        self.0
            .get(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    }

    /// The scene of arguments 0–3: preset (note-b), width (800), height
    /// (400), sub-sources (64, or `converged` for the converged sampling).
    /// None, with a message, if it cannot be had.
    pub fn scene(&self) -> Option<scaena::scene::Scene> {
        let Some(p) = scaena::presets::find(&self.text(0, "note-b")) else {
            eprintln!("unknown preset; try {}", scaena::presets::names());
            return None;
        };
        let mut file = scaena::scene::parse_toml(p.toml).ok()?;
        let size = (self.num(1, 800), self.num(2, 400));
        if self.text(3, "64") == "converged" {
            file.apply_overrides(Some(size), None);
            converged(&mut file);
        } else {
            file.apply_overrides(Some(size), Some(self.num(3, 64)));
        }
        scaena::scene::resolve_scene(&file, &scaena::scene::NoFiles)
            .map_err(|e| eprintln!("{e}"))
            .ok()
    }
}

/// Every soft disc and panel of `file` takes the converged sampling (and
/// no sub-source count).
pub fn converged(file: &mut scaena::scene::SceneFile) {
    for s in &mut file.sources {
        if matches!(s.kind.as_deref(), Some("soft" | "panel")) {
            s.subsources = None;
            s.sampling = Some("converged".into());
        }
    }
}

/// Run `f` `runs` times (at least once); the median time and the last
/// result.
pub fn median<T>(runs: u64, mut f: impl FnMut() -> T) -> (Duration, T) {
    let timed = |f: &mut dyn FnMut() -> T| {
        let t = Instant::now();
        let r = f();
        (t.elapsed(), r)
    };
    let (first, mut last) = timed(&mut f);
    let mut times = vec![first];
    for _ in 1..runs {
        let (t, r) = timed(&mut f);
        times.push(t);
        last = r;
    }
    times.sort();
    (times[times.len() / 2], last)
}
