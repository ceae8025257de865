//! Many instances per process: create/free cycles without memory growth, through
//! FMI 2.0 and FMI 3.0.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use fmu_conformance::{heap_in_use, rss_kib, Fmu, LoadedFmu, LoadedFmu3, Stepping};

fn cycles<F: Fmu>(version: &str, model: &str, input: &str, output: &str) {
    let fmu = F::open_model(model).unwrap_or_else(|e| panic!("{e}"));
    let (vin, vout) = (fmu.vr(input), fmu.vr(output));
    let run = |n: usize| {
        for i in 0..n {
            let mut inst = fmu.instance(&[]).unwrap();
            for k in 0..20 {
                assert_eq!(inst.step(k, 1e-4, (vin, (i + k) as f64 * 1e-3)), 0);
            }
            // A state left for FreeInstance to release.
            assert_eq!(inst.leave_state(), 0);
            let _ = inst.get(vout);
        }
    };
    run(100);
    let (heap_before, rss_before) = (heap_in_use(), rss_kib());
    run(1000);
    let (heap_after, rss_after) = (heap_in_use(), rss_kib());
    let growth = heap_after as i64 - heap_before as i64;
    eprintln!(
        "{model} ({version}): 1000 create/initialize/step/free cycles: heap in use {heap_before} -> {heap_after} bytes ({growth:+}), RSS {rss_before} -> {rss_after} KiB"
    );
    // One leaked instance is hundreds of bytes at least (its variable values
    // alone): 1000 leaks would be 100 KiB or more.
    assert!(
        growth < 16 * 1024,
        "{model} ({version}): heap in use grew by {growth} bytes over 1000 cycles"
    );
}

/// One test for both FMUs and both versions, so no other test of this binary
/// allocates while the heap is measured.
#[test]
fn create_free_cycles_do_not_grow_memory() {
    cycles::<LoadedFmu>("FMI 2.0", "PiezoBeam", "u", "ym");
    cycles::<LoadedFmu>("FMI 2.0", "SchedulingQFT", "ym", "u");
    cycles::<LoadedFmu3>("FMI 3.0", "PiezoBeam", "u", "ym");
    cycles::<LoadedFmu3>("FMI 3.0", "SchedulingQFT", "ym", "u");
}
