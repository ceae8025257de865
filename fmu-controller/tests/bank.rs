//! The model-bank detector (`detector = bank`) in the loop with the beam
//! simulated here: no alarm on fault-free plants of the set, detection during
//! the disturbance transient, and the loop-gain estimate.
// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use beam::{BeamParams, BeamSet};
use common::*;
use fmu_controller::{SchedulingQft, Vr};
use fmu_export::{Model, Values};

/// What a bank run gives.
struct BankRun {
    detection: Option<f64>,
    /// `(loop_gain_estimate, loop_gain_valid)` 0.5 s after the detection.
    estimate: Option<(f64, bool)>,
    /// `loop_gain_estimate` at [`AFTER`] past the detection (NaN: not valid).
    estimates: Vec<f64>,
    /// Largest residual / threshold before the onset.
    closest: f64,
    /// How long after the detection `loop_gain_valid` was first set (s).
    valid_after: Option<f64>,
}

/// Times after the detection the estimate is recorded at (s).
const AFTER: [f64; 5] = [0.05, 0.1, 0.2, 0.3, 0.5];

/// The loop with `ka`, `ks` from `onset` on (no fault when `onset` is
/// infinite), the estimates valid as soon as they are determined.
fn run(p: &BeamParams, ka: f64, ks: f64, onset: f64, t_end: f64) -> BankRun {
    run_with(p, (ka, ks, onset), t_end, &[(Vr::EstimateWindow, 0.0)])
}

/// [`run`] with the controller's parameters `overrides`.
fn run_with(
    p: &BeamParams,
    (ka, ks, onset): (f64, f64, f64),
    t_end: f64,
    overrides: &[(Vr, f64)],
) -> BankRun {
    let mut params = vec![(Vr::Mode, 1.0), (Vr::Detector, 2.0)];
    params.extend_from_slice(overrides);
    let (mut model, mut values): (SchedulingQft, Values) = init_with(&params, None, None).unwrap();
    let mut beam = Beam::new(p, H);
    let steps = (t_end / H).round() as usize;
    let mut out = BankRun {
        detection: None,
        estimate: None,
        estimates: Vec::new(),
        closest: 0.0,
        valid_after: None,
    };
    for k in 0..steps {
        let t = k as f64 * H;
        let d = disturbance(t);
        let (fa, fs) = if t >= onset - 1e-9 {
            (ka, ks)
        } else {
            (1.0, 1.0)
        };
        values.set(Vr::Ym as u32, fs * (beam.output() + d));
        let u = values.real(Vr::U as u32);
        beam.step(fa * u);
        model.do_step(&mut values, t, H).unwrap();
        let (r, th) = (
            values.real(Vr::Residual as u32),
            values.real(Vr::Threshold as u32),
        );
        if t < onset {
            out.closest = out.closest.max(r / th);
        }
        if out.detection.is_none() && values.boolean(Vr::FaultDetected as u32) {
            out.detection = Some(t);
        }
        if let Some(td) = out.detection {
            if out.valid_after.is_none() && values.boolean(Vr::LoopGainValid as u32) {
                out.valid_after = Some(t - td);
            }
            if let Some(&after) = AFTER.get(out.estimates.len()) {
                if t >= td + after - 0.5 * H {
                    out.estimates
                        .push(if values.boolean(Vr::LoopGainValid as u32) {
                            values.real(Vr::LoopGainEstimate as u32)
                        } else {
                            f64::NAN
                        });
                }
            }
            if out.estimate.is_none() && t >= td + 0.5 - 0.5 * H {
                out.estimate = Some((
                    values.real(Vr::LoopGainEstimate as u32),
                    values.boolean(Vr::LoopGainValid as u32),
                ));
            }
        }
    }
    out
}

#[test]
fn no_alarm_on_fault_free_plants_of_the_set() {
    let set = BeamSet::paper();
    let v = set.vertices();
    let mut plants = vec![set.nominal(), v[0], v[127], v[42]];
    plants.extend(set.sample(77, 12));
    // On the faces: plants at the gain's ends, with the lightest damping, need
    // the gain interval's slack (0.58 s alarms without it).
    let iv = set.intervals();
    for (j, p) in set.sample(99, 12).iter().enumerate() {
        let mut a = p.to_array();
        for (i, (slot, int)) in a.iter_mut().zip(iv.iter()).enumerate() {
            if (j + i) % 3 != 0 {
                *slot = if (j >> (i % 3)) & 1 == 1 {
                    int.hi
                } else {
                    int.lo
                };
            }
        }
        plants.push(BeamParams::from_array(a));
    }
    plants.push(BeamParams {
        k: 0.8,
        w2: 121.6,
        z1: 0.03,
        ..set.nominal()
    });
    // Plants whose lightest damping drifted out of the band at 1.19 s, past
    // the horizon (seed 8015 of the detection study's draw).
    plants.extend(set.sample(8015, 113).into_iter().skip(54).step_by(58));
    for p in &plants {
        let r = run(p, 1.0, 1.0, f64::INFINITY, 2.0);
        assert_eq!(r.detection, None, "{p:?}");
    }
}

#[test]
fn faults_during_the_transient_are_detected_and_sized() {
    let set = BeamSet::paper();
    for (i, p) in set.sample(78, 4).iter().enumerate() {
        for (onset, ka, ks) in [(0.6, 0.5, 0.8), (1.0, 0.6, 0.6), (3.0, 0.4, 1.0)] {
            let r = run(p, ka, ks, onset, onset + 1.0);
            let td = r.detection.unwrap_or(f64::NAN);
            let (e, valid) = r.estimate.unwrap_or((f64::NAN, false));
            println!(
                "plant {i} k = {:.3}, onset {onset}, ka ks = {:.3}: delay {:.4} s, estimate {e:.3} ({valid}), closest {:.3}",
                p.k,
                ka * ks,
                td - onset,
                r.closest
            );
            let within = if onset < 0.7 { 0.005 } else { 0.06 };
            assert!(td >= onset && td < onset + within, "delay {}", td - onset);
            // Valid only when right (docs/reading.md#bank has the distribution).
            let error = (e - ka * ks).abs() / (ka * ks);
            assert!(!valid || error <= 0.1, "estimate {e}, error {error}");
        }
    }
}

/// The estimates are declared valid no earlier than `estimate_window` after
/// the detection, whatever the data say, and then only when right.
#[test]
fn the_estimates_are_not_valid_before_the_estimate_window() {
    let p = BeamSet::paper().nominal();
    for window in [0.2, 1.0] {
        let r = run_with(&p, (0.5, 0.6, 0.6), 3.0, &[(Vr::EstimateWindow, window)]);
        let after = r.valid_after.unwrap();
        assert!(after >= window - 1e-9, "{after}");
    }
}

/// ns per coupled step (this beam + the controller's `do_step`) over
/// `[from, to)` of the fault-free loop, default detector or bank.
fn step_cost(bank: bool, from: f64, to: f64) -> f64 {
    let detector = if bank { 2.0 } else { 1.0 };
    let (mut model, mut values): (SchedulingQft, Values) =
        init_with(&[(Vr::Detector, detector)], None, None).unwrap();
    let mut beam = Beam::new(&BeamSet::paper().nominal(), H);
    let (first, last) = ((from / H).round() as usize, (to / H).round() as usize);
    let mut timed = std::time::Duration::ZERO;
    for k in 0..last {
        let t = k as f64 * H;
        let clock = std::time::Instant::now();
        let d = disturbance(t);
        values.set(Vr::Ym as u32, beam.output() + d);
        beam.step(values.real(Vr::U as u32));
        model.do_step(&mut values, t, H).unwrap();
        if k >= first {
            timed += clock.elapsed();
        }
    }
    timed.as_nanos() as f64 / (last - first) as f64
}

/// `cargo test --release -p fmu-controller --test bank -- --ignored --nocapture`:
/// the cost of the bank, alternated with the default detector in one run.
#[test]
#[ignore = "a timing, run on demand in release"]
fn cost_per_step_alternated() {
    for (label, from, to) in [
        ("while the bank decides, 0.5 to 1.3 s", 0.5, 1.3),
        ("whole 10 s run", 0.0, 10.0),
    ] {
        let (mut env, mut bank) = (Vec::new(), Vec::new());
        for _ in 0..7 {
            env.push(step_cost(false, from, to));
            bank.push(step_cost(true, from, to));
        }
        env.sort_by(f64::total_cmp);
        bank.sort_by(f64::total_cmp);
        println!(
            "{label}: envelope median {:.0} ns, bank median {:.0} ns per step, ratio {:.2}",
            env[3],
            bank[3],
            bank[3] / env[3]
        );
    }
}

/// The next value of a xorshift generator, uniform in [0, 1).
fn xorshift(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// `cargo test --release -p fmu-controller --test bank -- --ignored --nocapture estimate`:
/// the loop-gain estimate's relative error at [`AFTER`] past the detection, on
/// plants drawn from the box, ka and ks drawn in [0.4, 0.8] (ka ks in [0.16, 0.64]).
#[test]
#[ignore = "a measurement, run on demand in release"]
fn estimate_error_over_time() {
    let set = BeamSet::paper();
    let plants = set.sample(4242, 40);
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * xorshift(&mut rng);
    for onset in [0.55, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0] {
        let mut errors = vec![Vec::new(); AFTER.len()];
        for p in &plants {
            let (ka, ks) = (uniform(0.4, 0.8), uniform(0.4, 0.8));
            let r = run(p, ka, ks, onset, onset + 0.7);
            for (e, list) in r.estimates.iter().zip(errors.iter_mut()) {
                list.push((e - ka * ks).abs() / (ka * ks));
            }
        }
        let line: Vec<String> = errors
            .iter_mut()
            .zip(AFTER)
            .map(|(list, after)| {
                list.sort_by(f64::total_cmp);
                let within = list.iter().filter(|&&e| e <= 0.1).count();
                let median = list.get(list.len() / 2).copied().unwrap_or(f64::NAN);
                let worst = list.last().copied().unwrap_or(f64::NAN);
                format!(
                    "{after} s: {within}/{} within 10%, median {median:.3}, max {worst:.3}",
                    list.len()
                )
            })
            .collect();
        println!("onset {onset}: {}", line.join("; "));
    }
}

/// `cargo test --release -p fmu-controller --test bank -- --ignored --nocapture tracking`:
/// the estimate's validity against the current ka ks, scheduling mode, 10 s
/// runs: ramps from ka, ks in [0.6, 0.9] to [0.3, 0.6] over 0.5 to 2 s and
/// fixed faults in [0.3, 0.6], onsets 0.6 to 5 s, on plants drawn from the box.
#[test]
#[ignore = "a measurement, run on demand in release"]
fn tracking_validity() {
    let set = BeamSet::paper();
    let plants = set.sample(4243, 40);
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * xorshift(&mut rng);
    // TRACKING_NOISE=<sigma>: Gaussian sensor noise on ym (Box-Muller).
    let sigma: f64 = std::env::var("TRACKING_NOISE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    let mut noise_state = 0x2545_f491_4f6c_dd1d_u64;
    let mut gauss = move || {
        let (a, b) = (1.0 - xorshift(&mut noise_state), xorshift(&mut noise_state));
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let (mut valid, mut right, mut bad_runs, mut runs) = (0usize, 0usize, 0usize, 0usize);
    let (mut fixed_ok, mut fixed_n) = (0usize, 0usize);
    for (i, p) in plants.iter().enumerate() {
        let ramp = i % 2 == 0;
        let onset = [0.6, 1.0, 2.0, 3.0, 5.0][i % 5];
        let (a0, s0) = if ramp {
            (uniform(0.6, 0.9), uniform(0.6, 0.9))
        } else {
            (1.0, 1.0)
        };
        let (a1, s1) = (uniform(0.3, 0.6), uniform(0.3, 0.6));
        let (a0, s0) = if ramp { (a0, s0) } else { (a1, s1) };
        let dur = uniform(0.5, 2.0);
        let gains = |t: f64| -> (f64, f64) {
            if t < onset - 1e-9 {
                (1.0, 1.0)
            } else if t >= onset + dur {
                (a1, s1)
            } else {
                let x = (t - onset) / dur;
                (a0 + (a1 - a0) * x, s0 + (s1 - s0) * x)
            }
        };
        let tol = std::env::var("TOL")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.08);
        let params = [
            (Vr::Mode, 3.0),
            (Vr::Detector, 2.0),
            (Vr::EstimateTolerance, tol),
        ];
        let (mut model, mut values): (SchedulingQft, Values) =
            init_with(&params, None, None).unwrap();
        let mut beam = Beam::new(p, H);
        let t_end = 10.0;
        let steps = (t_end / H).round() as usize;
        let (mut worst, mut n_valid, mut detection, mut at_half) = (0.0f64, 0usize, None, None);
        let mut first_valid = None;
        for k in 0..steps {
            let t = k as f64 * H;
            let (fa, fs) = gains(t);
            let n = sigma * gauss();
            values.set(Vr::Ym as u32, fs * (beam.output() + disturbance(t)) + n);
            let u = values.real(Vr::U as u32);
            beam.step(fa * u);
            model.do_step(&mut values, t, H).unwrap();
            // The outputs report the decision taken at t, on the gains there.
            let truth = fa * fs;
            if detection.is_none() && values.boolean(Vr::FaultDetected as u32) {
                detection = Some(t);
            }
            if values.boolean(Vr::LoopGainValid as u32) {
                let e = values.real(Vr::LoopGainEstimate as u32);
                if first_valid.is_none() {
                    first_valid = detection.map(|td: f64| t - td);
                }
                let err = (e - truth).abs() / truth;
                n_valid += 1;
                valid += 1;
                if err <= 0.1 {
                    right += 1;
                }
                worst = worst.max(err);
            }
            if let Some(td) = detection {
                if at_half.is_none() && t >= td + 0.5 - 0.5 * H {
                    at_half = Some((
                        values.boolean(Vr::LoopGainValid as u32),
                        values.real(Vr::LoopGainEstimate as u32),
                    ));
                }
            }
        }
        runs += 1;
        if worst > 0.25 {
            bad_runs += 1;
        }
        if !ramp {
            fixed_n += 1;
            if let Some((true, e)) = at_half {
                if (e - a1 * s1).abs() / (a1 * s1) <= 0.1 {
                    fixed_ok += 1;
                }
            }
        }
        println!(
            "{} onset {onset} ({a0:.2},{s0:.2})->({a1:.2},{s1:.2}) over {dur:.2}: detected {detection:?}, valid {n_valid} from {first_valid:?}, worst {worst:.3}, at 0.5 s {at_half:?}",
            if ramp { "ramp " } else { "fixed" }
        );
    }
    println!(
        "valid samples {valid}, within 10% {right} ({:.2}%), runs valid and more than 25% off {bad_runs}/{runs}; fixed faults valid and within 10% 0.5 s after the detection {fixed_ok}/{fixed_n}",
        100.0 * right as f64 / valid.max(1) as f64
    );
}
