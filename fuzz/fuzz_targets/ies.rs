//! IES LM-63 profiles: parsing never panics, and a parsed profile answers
//! every direction with a finite, non-negative intensity.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scaena_fuzz_common::check_profile;

#[path = "common.rs"]
mod scaena_fuzz_common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = scaena::photometry::ies::parse_ies(text) {
        check_profile(&p);
    }
});
