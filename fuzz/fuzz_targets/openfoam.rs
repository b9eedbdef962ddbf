#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tetvr_fuzz::fuzz("openfoam", data));
