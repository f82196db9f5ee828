#![no_main]
//! Fuzz the three r-table readers behind `surface::parse` (CSV, Radiance data file, RTable.v2):
//! any input must give Ok or an error with a line number, never a panic. On success the table
//! is looked up and written back, and must read again.
use roadlux::surface;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // every line end (LF, CR or CRLF) adds at most one line
    let lines = text.bytes().filter(|&b| b == b'\n' || b == b'\r').count() + 1;
    for keep in [false, true] {
        let opts = surface::ParseOptions {
            keep_padding_planes: keep,
        };
        match surface::parse_with(&text, &opts) {
            Ok(t) => {
                let _ = t.r(10.0, 1.0) + t.r_alpha(200.0, 3.3, 2.0);
                let _ = surface::descriptors(&t);
                let csv = surface::write_csv(&t);
                assert!(surface::read_csv(&csv).is_ok(), "own CSV must read back");
                let rad = surface::write_radiance(&t, keep);
                let _ = surface::read_radiance(&rad);
            }
            Err(e) => assert!(e.line >= 1 && e.line <= lines, "{e}"),
        }
    }
    // each reader directly, whatever the detected format
    let _ = surface::read_csv(&text);
    let _ = surface::read_radiance(&text);
    let _ = surface::read_rtb(&text);
});
