#![no_main]
// placeholder: the ldt reader target is written with the reader
libfuzzer_sys::fuzz_target!(|_data: &[u8]| {});
