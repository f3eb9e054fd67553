//! Helpers shared by the CLI's integration tests and the unit tests of its
//! output staging (`src/io.rs`).

use std::path::Path;

/// The names of the entries of `dir`, sorted (none if it cannot be read),
/// but for the marker of a folder SCAENA made (`.scaena-outputs`).
pub fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n != ".scaena-outputs")
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}
