#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| robustness::model_description(data));
