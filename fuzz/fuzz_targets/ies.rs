#![no_main]
// placeholder: the ies reader target is written with the reader
libfuzzer_sys::fuzz_target!(|_data: &[u8]| {});
