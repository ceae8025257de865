//! Cost of RunAccumulator::on_step, which runs once per communication step of every
//! run (1e5 steps x 768 runs in the default study): a few ns on an idle machine.
//! Run: `cargo bench -p harness --bench study_speed`. A figure, not a test: a
//! loaded machine slows it without anything being wrong.

use harness::study::{RunAccumulator, StudyConfig};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let cfg = StudyConfig::default();
    let h = 1e-4;
    let steps = 100_000usize;
    // Precomputed signals, so the loop times the accumulator alone.
    let ys: Vec<f64> = (0..=steps)
        .map(|i| {
            let t = i as f64 * h;
            if t >= 0.5 {
                0.1 * (-2.5 * (t - 0.5)).exp() * (30.0 * t).cos()
            } else {
                0.0
            }
        })
        .collect();
    let us: Vec<f64> = ys.iter().map(|y| -3.0 * y).collect();
    let mut per_step = Vec::new();
    let mut checksum = 0.0;
    for _ in 0..7 {
        let mut acc = RunAccumulator::new(&cfg);
        let start = Instant::now();
        for i in 0..=steps {
            let t = i as f64 * h;
            acc.on_step(
                black_box(t),
                black_box(ys[i]),
                black_box(us[i]),
                black_box(t >= 5.0012),
            );
        }
        let elapsed = start.elapsed();
        let r = black_box(acc.finish());
        checksum += r.u_envelope_samples.iter().sum::<f64>();
        assert!(r.complete);
        per_step.push(elapsed.as_secs_f64() * 1e9 / (steps + 1) as f64);
    }
    // The same loop feeding the values to black_box only: the harness's own share.
    let mut baseline = Vec::new();
    for _ in 0..7 {
        let start = Instant::now();
        for i in 0..=steps {
            let t = i as f64 * h;
            black_box((
                black_box(t),
                black_box(ys[i]),
                black_box(us[i]),
                black_box(t >= 5.0012),
            ));
        }
        baseline.push(start.elapsed().as_secs_f64() * 1e9 / (steps + 1) as f64);
    }
    per_step.sort_by(f64::total_cmp);
    baseline.sort_by(f64::total_cmp);
    let median = per_step[per_step.len() / 2];
    println!(
        "RunAccumulator::on_step: median {median:.2} ns, min {:.2} ns per call over 7 runs of {} calls; the bare loop takes {:.2} ns (checksum {checksum:.3})",
        per_step[0],
        steps + 1,
        baseline[baseline.len() / 2]
    );
}
