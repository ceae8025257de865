#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| robustness::scenario_toml(data));
