//! RunAccumulator against hand-made signals with known answers.

use harness::study::{envelope_max, norms, RunAccumulator, RunResult, StudyConfig};

/// Calls `on_step` at t = i * h for i = 0..=stop/h, as a master with integer step
/// counting does.
fn drive(cfg: &StudyConfig, h: f64, f: impl Fn(f64) -> (f64, f64, bool)) -> RunResult {
    let mut acc = RunAccumulator::new(cfg);
    let n = (cfg.stop_time / h).round() as usize;
    for i in 0..=n {
        let t = i as f64 * h;
        let (y, u, fd) = f(t);
        acc.on_step(t, y, u, fd);
    }
    acc.finish()
}

/// Same, with the time accumulated as t += h (drifts by many ulps over 1e5 steps).
fn drive_accumulated(
    cfg: &StudyConfig,
    h: f64,
    steps: usize,
    f: impl Fn(f64) -> (f64, f64, bool),
) -> RunResult {
    let mut acc = RunAccumulator::new(cfg);
    let mut t = 0.0;
    let (y, u, fd) = f(t);
    acc.on_step(t, y, u, fd);
    for _ in 0..steps {
        t += h;
        let (y, u, fd) = f(t);
        acc.on_step(t, y, u, fd);
    }
    acc.finish()
}

/// 0 before the disturbance, 0.1 exp(-2.5 (t - 0.5)) until the fault, then
/// 0.08 exp(-2 (t - 5)).
fn two_exponentials(t: f64) -> f64 {
    if t < 0.5 {
        0.0
    } else if t < 5.0 {
        0.1 * (-2.5 * (t - 0.5)).exp()
    } else {
        0.08 * (-2.0 * (t - 5.0)).exp()
    }
}

#[test]
fn settle_time_of_exponentials() {
    let cfg = StudyConfig::default();
    let r = drive(&cfg, 1e-4, |t| (two_exponentials(t), 0.0, false));
    // |y| = 0.005: 0.1 e^{-2.5 s} = 0.005 -> s = ln(20) / 2.5; 0.08 e^{-2 s} = 0.005 -> s = ln(16) / 2.
    // Linear interpolation between points h = 1e-4 apart errs by at most
    // h^2 / 8 * |y''| / |y'| = 1e-8 / 8 * 2.5 ~ 3e-9 s.
    let exact_d = 20f64.ln() / 2.5;
    let exact_f = 16f64.ln() / 2.0;
    let sd = r.settle_after_disturbance.unwrap();
    let sf = r.settle_after_fault.unwrap();
    assert!((sd - exact_d).abs() < 1e-8, "{sd} vs {exact_d}");
    assert!((sf - exact_f).abs() < 1e-8, "{sf} vs {exact_f}");
    assert!((r.peak_y_after_disturbance - 0.1).abs() < 1e-15);
    assert!((r.peak_y_after_fault - 0.08).abs() < 1e-15);
    assert!(r.complete);
    assert_eq!(r.steps, 100_001);
    assert!((r.min_step - 1e-4).abs() < 1e-12 && (r.max_step - 1e-4).abs() < 1e-12);
    assert_eq!(r.detection_time, None);
    assert!(!r.false_detection);
    assert_eq!(r.first_non_finite, None);
}

#[test]
fn settle_time_of_a_damped_oscillation() {
    // y = 0.1 e^{-s t} cos(w t) after the disturbance; the reference last exit from the
    // band is found by a scan 100 times finer than the step, then bisection to 1e-13.
    let cfg = StudyConfig::default();
    let (s, w) = (1.7, 23.0);
    let y = move |t: f64| {
        if (0.5..5.0).contains(&t) {
            let tau = t - 0.5;
            0.1 * (-s * tau).exp() * (w * tau).cos()
        } else {
            0.0
        }
    };
    let r = drive(&cfg, 1e-4, |t| (y(t), 0.0, false));
    let band = 0.005;
    let fine = 1e-6;
    let mut last_out = 0.5;
    let mut t = 0.5;
    while t < 5.0 {
        if y(t).abs() > band {
            last_out = t;
        }
        t += fine;
    }
    let (mut lo, mut hi) = (last_out, last_out + fine);
    while hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        if y(mid).abs() > band {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let exact = 0.5 * (lo + hi) - 0.5;
    let got = r.settle_after_disturbance.unwrap();
    // The crossing is on a flank of the cosine, |y'| ~ 0.005 * w; curvature adds
    // h^2 / 8 * |y''| / |y'| ~ 1e-8 / 8 * w ~ 3e-8 s.
    assert!((got - exact).abs() < 2e-7, "{got} vs {exact}");
    assert_eq!(
        r.settle_after_fault,
        Some(0.0),
        "never outside after the fault"
    );
}

#[test]
fn not_settled_and_never_outside() {
    let cfg = StudyConfig::default();
    // Outside the band until the end after the fault; never outside after the disturbance.
    let r = drive(&cfg, 1e-3, |t| {
        (if t >= 5.0 { 0.02 } else { 0.001 }, 0.0, false)
    });
    assert_eq!(r.settle_after_disturbance, Some(0.0));
    assert_eq!(r.settle_after_fault, None);
    assert!((r.peak_y_after_fault - 0.02).abs() < 1e-15);
    // Outside just before the fault: the disturbance window did not settle.
    let r = drive(&cfg, 1e-3, |t| {
        (if t > 4.99 { 0.01 } else { 0.0 }, 0.0, false)
    });
    assert_eq!(r.settle_after_disturbance, None);
    // Negative excursions count through |y|.
    let r = drive(&cfg, 1e-3, |t| {
        (
            if (6.0..6.5).contains(&t) { -0.05 } else { 0.0 },
            0.0,
            false,
        )
    });
    let s = r.settle_after_fault.unwrap();
    assert!(s > 1.499 && s < 1.5 + 1e-3, "{s}");
    assert!((r.peak_y_after_fault - 0.05).abs() < 1e-15);
}

#[test]
fn envelope_samples_count_and_times() {
    let cfg = StudyConfig::default();
    // u(t) = t + 1 makes every sample read back the time it was taken at.
    for (h, steps) in [(1e-4, 100_000usize), (1e-3, 10_000), (7e-4, 14_286)] {
        let r = drive_accumulated(&cfg, h, steps, |t| (0.0, t + 1.0, false));
        assert_eq!(r.u_envelope_samples.len(), 1001);
        assert!(r.complete, "h = {h}");
        for (k, &v) in r.u_envelope_samples.iter().enumerate() {
            let s = k as f64 * 0.01;
            // The nearest communication point: within half a step of the sample time.
            assert!(
                (v - 1.0 - s).abs() <= 0.5 * h + 1e-9,
                "h = {h}, k = {k}: sampled at {} instead of {s}",
                v - 1.0
            );
        }
        assert_eq!(r.y_trace.len(), 5001);
        assert_eq!(r.u_trace.len(), 5001);
        for (k, &u) in r.u_trace.iter().enumerate() {
            let s = k as f64 * 2e-3;
            assert!(
                (f64::from(u) - 1.0 - s).abs() <= 0.5 * h + 1e-5,
                "trace k = {k}"
            );
        }
    }
    // With t = i * h and h dividing the interval, the samples are at the exact points.
    let r = drive(&cfg, 1e-4, |t| (0.0, t, false));
    for (k, &v) in r.u_envelope_samples.iter().enumerate() {
        assert!((v - k as f64 * 0.01).abs() < 1e-12, "k = {k}");
    }
}

#[test]
fn steps_coarser_than_the_interval_fill_every_sample() {
    let cfg = StudyConfig::default();
    let h = 0.03;
    let r = drive_accumulated(&cfg, h, 334, |t| (0.0, t, false));
    assert!(r.complete);
    assert!(r.u_envelope_samples.iter().all(|v| v.is_finite()));
    // Each sample comes from the point nearest to it, also inside the first step.
    for (k, &v) in r.u_envelope_samples.iter().enumerate() {
        let s = k as f64 * 0.01;
        let nearest = (s / h).round() * h;
        assert!((v - nearest).abs() < 1e-9, "k = {k}: {v} vs {nearest}");
    }
}

#[test]
fn incomplete_run_leaves_nan_and_says_so() {
    let cfg = StudyConfig::default();
    let mut acc = RunAccumulator::new(&cfg);
    for i in 0..=5000 {
        acc.on_step(f64::from(i) * 1e-3, 0.0, 1.0, false);
    }
    let r = acc.finish();
    assert!(!r.complete);
    assert_eq!(r.last_time, 5.0);
    let filled = r
        .u_envelope_samples
        .iter()
        .filter(|v| v.is_finite())
        .count();
    assert_eq!(filled, 501);
    assert!(r.u_envelope_samples[501..].iter().all(|v| v.is_nan()));
}

/// Deterministic pseudo-random plant signals: u_p(t) = a_p sin(w_p t + phi_p) + c_p t.
fn plant_u(p: usize, t: f64) -> f64 {
    let x = p as f64;
    (0.3 + 0.1 * x) * (3.0 + 1.3 * x * t + 0.7 * x).sin() - 0.05 * x * t
}

#[test]
fn norms_match_brute_force() {
    let cfg = StudyConfig::default();
    let runs: Vec<RunResult> = (0..7)
        .map(|p| drive(&cfg, 1e-4, |t| (0.0, plant_u(p, t), false)))
        .collect();
    let env = envelope_max(runs.iter().map(|r| r.u_envelope_samples.as_slice()));
    assert_eq!(env.len(), 1001);
    // Brute force: at each sample time the largest |u| over plants, from the formula.
    let mut s1 = 0.0;
    let mut s2 = 0.0;
    for (k, &e) in env.iter().enumerate() {
        let t = k as f64 * 0.01;
        let m = (0..7).map(|p| plant_u(p, t).abs()).fold(0.0, f64::max);
        // t from i * h differs from k * 0.01 by a few ulps; |du/dt| < 10.
        assert!((e - m).abs() < 1e-12, "k = {k}: {e} vs {m}");
        s1 += m;
        s2 += m * m;
    }
    let n = norms(&env);
    assert!((n.norm1 - s1).abs() < 1e-9 * s1, "{} vs {s1}", n.norm1);
    assert!((n.norm2 - s2.sqrt()).abs() < 1e-9 * s2.sqrt());
    // Full-rate max |u| is at least every sample.
    for r in &runs {
        let smax = r.u_envelope_samples.iter().copied().fold(0.0, f64::max);
        assert!(r.max_abs_u >= smax);
    }
}

#[test]
fn detection_time_and_false_detection() {
    let cfg = StudyConfig::default();
    let h = 1e-4;
    // The flag at a point reports the decision taken at the previous point.
    let decided = |at: fn(f64) -> bool| move |t: f64| (0.0, 0.0, t > 0.0 && at(t - h));
    // Detected 12.3 ms after the onset, latched.
    let r = drive(&cfg, h, decided(|t| t >= 5.0123 - 1e-9));
    let d = r.detection_time.unwrap();
    assert!((d - 5.0123).abs() < 1e-9, "{d}");
    assert!(!r.false_detection);
    assert_eq!(r.detection_count, 1);
    assert!(r.detected_at_end);
    // Detected at the onset itself: not false.
    let r = drive(&cfg, h, decided(|t| t >= 5.0 - 1e-9));
    assert!((r.detection_time.unwrap() - 5.0).abs() < 1e-9);
    assert!(!r.false_detection);
    // One step before the onset: false.
    let r = drive(&cfg, h, decided(|t| t >= 5.0 - 1e-4 - 1e-9));
    assert!(r.false_detection);
    // A blip at 3 s, then the real detection: the first counts, two rising edges.
    let r = drive(&cfg, h, decided(|t| (3.0..3.001).contains(&t) || t >= 5.2));
    assert!((r.detection_time.unwrap() - 3.0).abs() < 1e-9);
    assert!(r.false_detection);
    assert_eq!(r.detection_count, 2);
    // Memoryless flag dropping at the end.
    let r = drive(&cfg, h, decided(|t| (5.1..6.0).contains(&t)));
    assert!(!r.detected_at_end);
    assert!(!r.false_detection);
    // Never detected.
    let r = drive(&cfg, h, |_| (0.0, 0.0, false));
    assert_eq!(r.detection_time, None);
    assert!(!r.false_detection);
}

#[test]
fn non_finite_signals_are_flagged() {
    let cfg = StudyConfig::default();
    let r = drive(&cfg, 1e-3, |t| {
        let y = if t >= 7.0 - 1e-9 { f64::NAN } else { 0.0 };
        (y, 0.0, false)
    });
    assert!((r.first_non_finite.unwrap() - 7.0).abs() < 1e-9);
    // NaN counts as outside the band: not settled.
    assert_eq!(r.settle_after_fault, None);
}

#[test]
fn pointwise_tolerance_curve() {
    let cfg = StudyConfig::default();
    // Decays faster than 0.1 e^{-2.5 (t - 0.5)}: no violation.
    let fast = drive(&cfg, 1e-4, |t| {
        let y = if t >= 0.5 {
            0.1 * (-3.0 * (t - 0.5)).exp()
        } else {
            0.0
        };
        (y, 0.0, false)
    });
    assert_eq!(fast.pointwise_violation, None);
    // Decays slower: above the curve once 0.1 (e^{-2 s} - e^{-2.5 s}) exceeds the
    // allowance 1e-7, i.e. from the first trace sample after the step (s = 2 ms).
    let slow = drive(&cfg, 1e-4, |t| {
        let y = if t >= 0.5 {
            0.1 * (-2.0 * (t - 0.5)).exp()
        } else {
            0.0
        };
        (y, 0.0, false)
    });
    let v = slow.pointwise_violation.unwrap();
    assert!((v - 0.502).abs() < 1e-9, "{v}");
}

#[test]
fn invalid_config_is_rejected_by_try_new() {
    let cfg = StudyConfig {
        settle_band: 0.0,
        ..StudyConfig::default()
    };
    let err = RunAccumulator::try_new(&cfg).unwrap_err();
    assert!(err.contains("settle_band"), "{err}");
}

#[test]
fn spikes_between_trace_samples_are_kept_in_the_bins() {
    let cfg = StudyConfig::default();
    let h = 1e-4;
    // One point at 1.0011 s, between the trace samples 1.000 and 1.002 s.
    let r = drive(&cfg, h, |t| {
        let u = if (t - 1.0011).abs() < 0.5 * h {
            5.0
        } else if (t - 3.0013).abs() < 0.5 * h {
            -4.0
        } else {
            0.25
        };
        (0.0, u, false)
    });
    assert_eq!(r.u_trace_min.len(), 5001);
    assert_eq!(r.u_trace[501], 0.25, "point sample misses the spike");
    assert_eq!(r.u_trace_max[501], 5.0);
    assert_eq!(r.u_trace_min[501], 0.25);
    assert_eq!(r.u_trace_max[500], 0.25, "the bin before holds no spike");
    assert_eq!(r.u_trace_min[1501], -4.0);
    assert_eq!(r.u_trace_max[1501], 0.25);
    assert!((r.max_abs_u - 5.0).abs() < 1e-15);
    for k in 0..5001 {
        assert!(
            r.u_trace_min[k] <= r.u_trace[k] && r.u_trace[k] <= r.u_trace_max[k],
            "k = {k}"
        );
    }
}
