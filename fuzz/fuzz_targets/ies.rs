#![no_main]
//! IES reader fuzz target: no input may panic; an accepted file must give a usable model.
use libfuzzer_sys::fuzz_target;
use roadlux::photometry::{ParseOptions, parse_ies, write_ies};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // the first byte, when it is a digit, also drives the tilt angle option
    let opts = ParseOptions {
        tilt_data: Some("1\n2\n0 90\n1 0.5\n".into()),
        tilt_angle_deg: data.first().map(|b| f64::from(*b)),
    };
    if let Ok(p) = parse_ies(&text, &opts) {
        let ph = p.photometry;
        let d = ph.derived();
        assert!(d.flux_lm.is_finite() && d.flux_lm >= 0.0);
        let v = ph.intensity(123.4, 56.7);
        assert!(v.is_finite() && v >= 0.0);
        let _ = ph.default_street_side_c();
        let again = parse_ies(&write_ies(&ph), &ParseOptions::default());
        assert!(again.is_ok(), "written IES must read back");
    }
});
