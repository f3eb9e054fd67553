//! EULUMDAT (.ldt) profiles: parsing never panics, and a parsed profile answers
//! every direction with a finite, non-negative intensity.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = scaena::photometry::ldt::parse_ldt(text) {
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
});
