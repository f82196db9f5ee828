#![no_main]
//! EULUMDAT reader fuzz target: no input may panic; an accepted file must give a usable model.
use libfuzzer_sys::fuzz_target;
use roadlux::photometry::{ParseOptions, parse, parse_ldt, write_ldt};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = parse(&text, &ParseOptions::default());
    if let Ok(p) = parse_ldt(&text, &ParseOptions::default()) {
        let ph = p.photometry;
        let d = ph.derived();
        assert!(d.flux_lm.is_finite() && d.flux_lm >= 0.0);
        let v = ph.intensity(-33.0, 89.5);
        assert!(v.is_finite() && v >= 0.0);
        let again = parse_ldt(&write_ldt(&ph), &ParseOptions::default());
        assert!(again.is_ok(), "written LDT must read back");
    }
});
