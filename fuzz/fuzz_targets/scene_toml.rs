//! Scene files as TOML: parsing and resolving never panic, and a resolved
//! scene's file survives the trip through TOML.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scaena_fuzz_common::{OneProfile, check_scene_file};

#[path = "common.rs"]
mod scaena_fuzz_common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(file) = scaena::scene::parse_toml(text) {
        check_scene_file(&file, &OneProfile);
    }
});
