#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| robustness::qft_problem(data));
