#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    robustness::fmu_state::<fmu_controller::SchedulingQft>(data);
});
