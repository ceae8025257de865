#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| robustness::ssp_package(data));
