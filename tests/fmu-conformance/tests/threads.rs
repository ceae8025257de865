//! Instances stepped from several threads give the sequential results, through
//! FMI 2.0 and FMI 3.0; and both versions give the same results.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use fmu_conformance::{Fmu, LoadedFmu, LoadedFmu3, Stepping};

/// Four plants with noise, stepped sequentially and then two per thread; the
/// sequential trajectories.
fn threads_give_the_sequential_results<F: Fmu>() -> Vec<Vec<f64>> {
    let fmu = F::open_model("PiezoBeam").unwrap_or_else(|e| panic!("{e}"));
    let (u, ym) = (fmu.vr("u"), fmu.vr("ym"));
    let trajectory = |inst: &mut F::Instance<'_>| -> Vec<f64> {
        (0..5000)
            .map(|k| {
                let x = if k > 100 { -0.3 * k as f64 * 1e-4 } else { 1.0 };
                assert_eq!(inst.step(k, 1e-4, (u, x)), 0);
                inst.get(ym)
            })
            .collect()
    };
    let starts = |i: usize| {
        vec![
            ("k", 0.2 + 0.1 * i as f64),
            ("noise_sigma", 1e-3),
            ("noise_seed", i as f64),
        ]
    };
    let sequential: Vec<Vec<f64>> = (0..4)
        .map(|i| trajectory(&mut fmu.instance(&starts(i)).unwrap()))
        .collect();
    let mut instances: Vec<F::Instance<'_>> =
        (0..4).map(|i| fmu.instance(&starts(i)).unwrap()).collect();
    let (a, b) = instances.split_at_mut(2);
    let parallel: Vec<Vec<f64>> = std::thread::scope(|s| {
        let ha = s.spawn(|| a.iter_mut().map(trajectory).collect::<Vec<_>>());
        let hb = s.spawn(|| b.iter_mut().map(trajectory).collect::<Vec<_>>());
        let mut out = ha.join().unwrap();
        out.extend(hb.join().unwrap());
        out
    });
    assert_eq!(sequential, parallel);
    sequential
}

#[test]
fn threads_give_the_sequential_results_in_both_versions_and_the_same_numbers() {
    let v2 = threads_give_the_sequential_results::<LoadedFmu>();
    let v3 = threads_give_the_sequential_results::<LoadedFmu3>();
    assert_eq!(v2, v3);
}
