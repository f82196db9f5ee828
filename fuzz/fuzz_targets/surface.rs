#![no_main]
// placeholder: the surface reader target is written with the reader
libfuzzer_sys::fuzz_target!(|_data: &[u8]| {});
