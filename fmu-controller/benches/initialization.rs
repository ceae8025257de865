//! Initialization cost: the default parameter set and the most expensive sets the
//! work budget accepts, each dominated by one term of the estimate (fixed work per
//! plant, substeps of a sampled grid step, grid points). Each repetition changes
//! `envelope_window` by a few ulps, which leaves the work unchanged but misses the
//! envelope memo, so every figure is a real computation.
//!
//! `cargo bench -p fmu-controller --bench initialization`

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::Instant;

use beam::paper;
use fmu_controller::envelope::{estimated_work, WORK_BUDGET};
use fmu_controller::{SchedulingQft, Vr, VARIABLES};
use fmu_export::{Context, LogCategory, Model, Values};

fn quiet(_: LogCategory, _: &str) {}

/// Seconds of one initialization with `overrides`, and its outcome.
fn initialize(overrides: &[(Vr, f64)], rep: usize) -> (f64, Result<(), String>) {
    let mut values = Values::start(VARIABLES);
    for &(vr, x) in overrides {
        values.set(vr as u32, x);
    }
    let window = values.real(Vr::EnvelopeWindow as u32);
    values.set(
        Vr::EnvelopeWindow as u32,
        window * (1.0 + rep as f64 * f64::EPSILON),
    );
    let ctx = Context {
        resource_dir: None,
        start_time: 0.0,
        stop_time: Some(paper::STOP_TIME),
        log: &quiet,
    };
    let mut model = SchedulingQft::new();
    let started = Instant::now();
    let outcome = model.initialize(&mut values, &ctx);
    (started.elapsed().as_secs_f64(), outcome)
}

fn main() {
    // Grid points over the paper's stop time after its disturbance time.
    let horizon = paper::STOP_TIME - paper::DISTURBANCE_TIME;
    let points = |step: f64| (horizon / step).ceil() + 2.0;
    // (name, overrides, plants, substeps, points); closed-loop order 9.
    type Set = (&'static str, Vec<(Vr, f64)>, usize, f64, f64);
    let sets: Vec<Set> = vec![
        ("default", vec![], 256, 10.0, points(1e-3)),
        (
            "detection study's dense envelope: n_random 2000",
            vec![(Vr::NRandom, 2000.0), (Vr::EnvelopeWindow, 0.02)],
            2128,
            10.0,
            points(1e-3),
        ),
        (
            "fixed work: continuous, envelope_step 10 s, n_random 16000",
            vec![
                (Vr::EnvelopeSampling, 0.0),
                (Vr::EnvelopeStep, 10.0),
                (Vr::NRandom, 16000.0),
            ],
            16128,
            0.0,
            points(10.0),
        ),
        (
            "substeps: envelope_step 0.6 s over 1e-4 s",
            vec![(Vr::EnvelopeStep, 0.6)],
            256,
            6000.0,
            points(0.6),
        ),
        (
            "points: continuous, envelope_step 4.7e-5 s, n_random 0",
            vec![
                (Vr::EnvelopeSampling, 0.0),
                (Vr::EnvelopeStep, 4.7e-5),
                (Vr::NRandom, 0.0),
            ],
            128,
            0.0,
            points(4.7e-5),
        ),
    ];
    let reps: usize = std::env::var("BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    println!("work budget {WORK_BUDGET:.3e} operations");
    for (name, overrides, plants, substeps, pts) in sets {
        let work = estimated_work(plants, 9, substeps, pts);
        let mut times = Vec::new();
        for rep in 0..reps {
            let (t, outcome) = initialize(&overrides, rep + 1);
            if let Err(e) = outcome {
                println!("{name}: refused: {e}");
                break;
            }
            times.push(t);
        }
        times.sort_by(f64::total_cmp);
        if let (Some(min), Some(max)) = (times.first(), times.last()) {
            let median = times[times.len() / 2];
            println!(
                "{name}: estimated {work:.3e} operations ({:.0}% of the budget); \
                 median {:.1} ms, min {:.1} ms, max {:.1} ms over {} runs; {:.3} ns per operation",
                100.0 * work / WORK_BUDGET,
                median * 1e3,
                min * 1e3,
                max * 1e3,
                times.len(),
                median * 1e9 / work
            );
        }
    }
}
