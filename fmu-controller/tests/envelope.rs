//! y_max inside the FMU against an independent computation: the plant of Eq. (5)
//! and the controller of Eq. (8) realized here in controllable canonical sections,
//! discretized with this file's own matrix exponential (Taylor series with scaling
//! and squaring), the reference itself checked against RK4.
// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use beam::{paper, BeamParams, BeamSet};
use common::*;
use fmu_controller::Vr;
use nalgebra::DMatrix;

/// exp(M) by scaling and squaring of a 20-term Taylor series.
fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = (0..n)
        .map(|i| m.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = if norm > 0.25 {
        (norm / 0.25).log2().ceil() as i32
    } else {
        0
    };
    let a = m / 2f64.powi(s);
    let mut term = DMatrix::identity(n, n);
    let mut sum = DMatrix::identity(n, n);
    for k in 1..=20 {
        term = &term * &a / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

/// (Ad, Bd) of the exact zero-order hold.
fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::zeros(n + m, n + m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    big.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = expm(&big);
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

#[derive(Clone)]
struct Ss {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: f64,
}

/// `(n2 s² + n1 s + n0) / (d2 s² + d1 s + d0)` in controllable canonical form,
/// its first state scaled by `w = sqrt(d0/d2)` so the entries are O(w), not O(w²).
fn biquad(n: [f64; 3], d: [f64; 3]) -> Ss {
    let (a1, a0) = (d[1] / d[2], d[0] / d[2]);
    let (b2, b1, b0) = (n[2] / d[2], n[1] / d[2], n[0] / d[2]);
    let w = a0.sqrt();
    Ss {
        a: DMatrix::from_row_slice(2, 2, &[0.0, w, -w, -a1]),
        b: DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        c: DMatrix::from_row_slice(1, 2, &[(b0 - b2 * a0) / w, b1 - b2 * a1]),
        d: b2,
    }
}

/// Coefficients `[1, 2ζ/w, 1/w²]` (ascending) of `s²/w² + 2ζ s/w + 1`.
fn q(w: f64, zeta: f64) -> [f64; 3] {
    [1.0, 2.0 * zeta / w, 1.0 / (w * w)]
}

/// `first` then `second`.
fn series(first: &Ss, second: &Ss) -> Ss {
    let (n1, n2) = (first.a.nrows(), second.a.nrows());
    let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
    a.view_mut((0, 0), (n1, n1)).copy_from(&first.a);
    a.view_mut((n1, 0), (n2, n1))
        .copy_from(&(&second.b * &first.c));
    a.view_mut((n1, n1), (n2, n2)).copy_from(&second.a);
    let mut b = DMatrix::zeros(n1 + n2, 1);
    b.view_mut((0, 0), (n1, 1)).copy_from(&first.b);
    b.view_mut((n1, 0), (n2, 1))
        .copy_from(&(&second.b * first.d));
    let mut c = DMatrix::zeros(1, n1 + n2);
    c.view_mut((0, 0), (1, n1))
        .copy_from(&(&first.c * second.d));
    c.view_mut((0, n1), (1, n2)).copy_from(&second.c);
    Ss {
        a,
        b,
        c,
        d: first.d * second.d,
    }
}

fn plant(p: &BeamParams) -> Ss {
    let s1 = biquad(q(p.w3, p.z3), q(p.w1, p.z1));
    let s2 = biquad([p.k, 0.0, 0.0], q(p.w2, p.z2));
    series(&s1, &s2)
}

/// G of Eq. (8) with the integrator and gain 13.5.
fn controller() -> Ss {
    let integrator = Ss {
        a: DMatrix::zeros(1, 1),
        b: DMatrix::from_element(1, 1, 13.5),
        c: DMatrix::from_element(1, 1, 1.0),
        d: 0.0,
    };
    let s1 = biquad(q(233.5, 0.189), q(188.0, 0.3126));
    let s2 = biquad(q(27.89, 0.1992), q(3490.0, 0.6715));
    series(&series(&integrator, &s1), &s2)
}

/// The continuous loop y = P u + d, u = G(-y): `(A, B_d, C)` with y = C x + d.
fn continuous_loop(p: &Ss, g: &Ss) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (np, nc) = (p.a.nrows(), g.a.nrows());
    assert!(p.d == 0.0 && g.d == 0.0);
    let n = np + nc;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (np, np)).copy_from(&p.a);
    a.view_mut((0, np), (np, nc)).copy_from(&(&p.b * &g.c));
    a.view_mut((np, 0), (nc, np)).copy_from(&(-(&g.b * &p.c)));
    a.view_mut((np, np), (nc, nc)).copy_from(&g.a);
    let mut b = DMatrix::zeros(n, 1);
    b.view_mut((np, 0), (nc, 1)).copy_from(&(-&g.b));
    let mut c = DMatrix::zeros(1, n);
    c.view_mut((0, 0), (1, np)).copy_from(&p.c);
    (a, b, c)
}

fn rows(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::new();
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

fn matvec(a: &[f64], x: &[f64], plus: &[f64], out: &mut [f64]) {
    let n = x.len();
    for (i, o) in out.iter_mut().enumerate() {
        *o = plus[i]
            + a[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .map(|(a, x)| a * x)
                .sum::<f64>();
    }
}

/// |y| of the continuous loop's unit disturbance step response at k h, k = 0..=m.
fn continuous_response(p: &BeamParams, h: f64, m: usize) -> Vec<f64> {
    let (a, b, c) = continuous_loop(&plant(p), &controller());
    let (ad, bd) = zoh(&a, &b, h);
    let (ad, bd, c) = (rows(&ad), rows(&bd), rows(&c));
    let n = bd.len();
    let mut x = vec![0.0; n];
    let mut next = vec![0.0; n];
    (0..=m)
        .map(|_| {
            let y = 1.0 + c.iter().zip(&x).map(|(c, x)| c * x).sum::<f64>();
            matvec(&ad, &x, &bd, &mut next);
            std::mem::swap(&mut x, &mut next);
            y.abs()
        })
        .collect()
}

/// |y| of the sampled-data loop (each side exact over `period` with its input
/// held) at every `per_grid`-th communication point, m + 1 points.
fn sampled_response(p: &BeamParams, period: f64, per_grid: usize, m: usize) -> Vec<f64> {
    let (ps, gs) = (plant(p), controller());
    let (pa, pb) = zoh(&ps.a, &ps.b, period);
    let (ga, gb) = zoh(&gs.a, &gs.b, period);
    let (pa, pb, pc) = (rows(&pa), rows(&pb), rows(&ps.c));
    let (ga, gb, gc) = (rows(&ga), rows(&gb), rows(&gs.c));
    let (mut xp, mut xc) = (vec![0.0; pb.len()], vec![0.0; gb.len()]);
    let (mut np, mut nc) = (xp.clone(), xc.clone());
    let mut out = Vec::with_capacity(m + 1);
    for k in 0..=(m * per_grid) {
        let y = 1.0 + pc.iter().zip(&xp).map(|(c, x)| c * x).sum::<f64>();
        if k % per_grid == 0 {
            out.push(y.abs());
        }
        let u: f64 = gc.iter().zip(&xc).map(|(c, x)| c * x).sum();
        let bu: Vec<f64> = pb.iter().map(|b| b * u).collect();
        let be: Vec<f64> = gb.iter().map(|b| -b * y).collect();
        matvec(&pa, &xp, &bu, &mut np);
        matvec(&ga, &xc, &be, &mut nc);
        std::mem::swap(&mut xp, &mut np);
        std::mem::swap(&mut xc, &mut nc);
    }
    out
}

fn plant_set(seed: u64, n: usize) -> Vec<BeamParams> {
    let set = BeamSet::paper();
    let mut plants = set.vertices();
    plants.extend(set.sample(seed, n));
    plants
}

fn max_over(responses: &[Vec<f64>]) -> Vec<f64> {
    let len = responses[0].len();
    (0..len)
        .map(|k| responses.iter().map(|r| r[k]).fold(0.0, f64::max))
        .collect()
}

#[test]
fn reference_exact_discretization_agrees_with_rk4() {
    let p = BeamSet::paper().vertices()[0];
    let (a, b, c) = continuous_loop(&plant(&p), &controller());
    let exact = continuous_response(&p, 1e-3, 200);
    let f = |x: &DMatrix<f64>| &a * x + &b;
    let mut x = DMatrix::zeros(a.nrows(), 1);
    let h = 1e-5;
    let per = 100;
    let mut worst = 0.0f64;
    for k in 0..=(200 * per) {
        if k % per == 0 {
            let y = (1.0 + (&c * &x)[(0, 0)]).abs();
            worst = worst.max((y - exact[k / per]).abs());
        }
        let k1 = f(&x);
        let k2 = f(&(&x + &k1 * (h / 2.0)));
        let k3 = f(&(&x + &k2 * (h / 2.0)));
        let k4 = f(&(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    println!("exact ZOH reference vs RK4 (h = 1e-5) over 0.2 s: {worst:e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn sampled_y_max_matches_an_independent_computation() {
    let (seed, n_random) = (3u64, 8usize);
    let overrides = [(Vr::Seed, seed as f64), (Vr::NRandom, n_random as f64)];
    // Stop time 2 s: the envelope covers 1.5 s after the disturbance at 0.5 s.
    let (model, _) = init_with(&overrides, Some(2.0), None).unwrap();
    let env = model.envelope().unwrap();
    assert_eq!(env.plants(), 128 + n_random);
    assert!((env.step() - 1e-3).abs() < 1e-15);
    let m = env.samples().len() - 1;
    let responses: Vec<Vec<f64>> = plant_set(seed, n_random)
        .iter()
        .map(|p| sampled_response(p, 1e-4, 10, m))
        .collect();
    let reference = max_over(&responses);
    let worst = env
        .samples()
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "sampled envelope vs independent ({} points): {worst:e}",
        m + 1
    );
    assert!(worst < 1e-6, "{worst}");
    // y_max(t) in mm bounds the reference at every grid point.
    for (k, r) in reference.iter().enumerate() {
        let t = 0.5 + k as f64 * env.step();
        assert!(model.y_max_at(t).unwrap() >= 0.1 * r, "t = {t}");
    }
}

#[test]
fn continuous_y_max_matches_an_independent_computation() {
    let overrides = [(Vr::EnvelopeSampling, 0.0), (Vr::NRandom, 4.0)];
    let (model, _) = init_with(&overrides, Some(3.5), None).unwrap();
    let env = model.envelope().unwrap();
    let m = env.samples().len() - 1;
    let responses: Vec<Vec<f64>> = plant_set(1, 4)
        .iter()
        .map(|p| continuous_response(p, env.step(), m))
        .collect();
    let reference = max_over(&responses);
    let worst = env
        .samples()
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "continuous envelope vs independent ({} points): {worst:e}",
        m + 1
    );
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn threshold_covers_the_loop_at_every_communication_point() {
    // Fault-free mode, no fault: the detector must stay silent and |y| stay under
    // y_max between the grid points too, for plants of the envelope and for plants
    // drawn apart from it (the window covers those).
    let (model, values) = init_with(&[(Vr::Mode, 1.0)], Some(T_END), None).unwrap();
    let set = BeamSet::paper();
    let mut plants: Vec<BeamParams> = set.vertices().into_iter().step_by(8).collect();
    plants.extend(set.sample(1, 128).into_iter().step_by(16));
    plants.extend(set.sample(777, 40));
    let mut worst = 0.0f64;
    for p in &plants {
        let mut m = model.clone();
        let mut v = values.clone();
        let run = simulate(&mut m, &mut v, p, Fault::None, H, 4.0);
        assert_eq!(run.detection_time, -1.0, "false alarm for {p:?}");
        for (&t, &y) in run.t.iter().zip(&run.y) {
            let ymax = m.y_max_at(t).unwrap();
            if ymax > 0.0 {
                worst = worst.max(y.abs() / ymax);
            }
            assert!(
                y.abs() <= ymax || y.abs() <= 2e-4,
                "t = {t}: |y| {} > y_max {ymax} for {p:?}",
                y.abs()
            );
        }
    }
    println!("largest |y| / y_max over {} plants: {worst}", plants.len());
}

#[test]
fn envelope_timing_and_shape() {
    let (model, _) = init_with(&[], Some(T_END), None).unwrap();
    let env = model.envelope().unwrap();
    // The output disturbance reaches y at once: y_max(t_d) is the full step.
    assert!((env.samples()[0] - 1.0).abs() < 1e-12);
    // Nothing before the disturbance beyond the timing window, nothing after the horizon.
    assert_eq!(model.y_max_at(0.5 - 0.2).unwrap(), 0.0);
    assert!(model.y_max_at(0.5 - 0.05).unwrap() > 0.09);
    assert_eq!(model.y_max_at(0.5 + env.horizon() + 0.2).unwrap(), 0.0);
    // Tolerance of Bd: 0.1 exp(-2.5 (t - 0.5)); the threshold is never below it or the floor.
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        let thr = model.threshold_at(t).unwrap();
        let tol = if t >= paper::DISTURBANCE_TIME {
            paper::tolerance_curve(
                paper::DISTURBANCE_AMPLITUDE,
                paper::BD_POLE,
                paper::DISTURBANCE_TIME,
                t,
            )
        } else {
            0.0
        };
        assert!(thr >= tol && thr >= 2e-4 && thr >= model.y_max_at(t).unwrap());
    }
}

#[test]
fn bound_ranges_and_the_memo_give_the_lookup_bit_for_bit() {
    let (model, _) = init_with(&[], Some(T_END), None).unwrap();
    let env = model.envelope().unwrap();
    let (amplitude, t_d) = (paper::DISTURBANCE_AMPLITUDE, paper::DISTURBANCE_TIME);
    let h = env.step();
    // Every range holds what it claims: its ends, their neighbours inside, and
    // the middle give the same bound.
    let mut taus: Vec<f64> = (-300..12_000).map(|k| k as f64 * 1.37e-4).collect();
    for k in [-5i32, 0, 1, 7, 100, 9_000] {
        let g = k as f64 * h;
        let mut t = g;
        for _ in 0..8 {
            t = t.next_down();
        }
        for _ in 0..16 {
            taus.push(t);
            t = t.next_up();
        }
    }
    taus.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e9, -1e9]);
    let mut ranged = 0;
    for &tau in &taus {
        let (b, lo, hi) = env.bound_with_range(tau);
        assert_eq!(b.to_bits(), env.bound_at(tau).to_bits(), "tau = {tau}");
        if tau.is_nan() {
            continue;
        }
        assert!(lo <= tau && tau <= hi, "tau = {tau}: range [{lo}, {hi}]");
        if hi > lo {
            ranged += 1;
        }
        let mid = if lo.is_finite() && hi.is_finite() {
            0.5 * (lo + hi)
        } else {
            tau
        };
        for probe in [lo, lo.next_up(), mid, hi.next_down(), hi] {
            if probe.is_finite() && probe >= lo && probe <= hi {
                assert_eq!(
                    env.bound_at(probe).to_bits(),
                    b.to_bits(),
                    "tau = {tau}, probe {probe} in [{lo}, {hi}]"
                );
            }
        }
    }
    assert!(
        ranged > taus.len() / 2,
        "{ranged} of {} lookups had a range",
        taus.len()
    );
    // Through the model's memo, in the orders importers use: k h, a running
    // sum, and jumps back and forth.
    let direct = |t: f64| amplitude * env.bound_at(t - t_d);
    let mut sum = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * 1e-4;
        assert_eq!(
            model.y_max_at(t).unwrap().to_bits(),
            direct(t).to_bits(),
            "t = {t}"
        );
        assert_eq!(
            model.y_max_at(sum).unwrap().to_bits(),
            direct(sum).to_bits(),
            "sum {sum}"
        );
        sum += 1e-4;
    }
    for &t in &[3.0, 0.2, 2.9995, 3.0005, 0.5, 0.4999999, 9.99, 0.0, 3.0] {
        assert_eq!(
            model.y_max_at(t).unwrap().to_bits(),
            direct(t).to_bits(),
            "t = {t}"
        );
    }
}

#[test]
fn threshold_memo_gives_the_formula_bit_for_bit() {
    let (model, _) = init_with(&[], Some(T_END), None).unwrap();
    let env = model.envelope().unwrap();
    let p = model.params().unwrap();
    let (amplitude, t_d) = (p.disturbance_amplitude.abs(), p.disturbance_time);
    // Eq. (3) with the floor, term by term, every lookup direct.
    let direct = |t: f64| {
        let tolerance = if t >= t_d {
            amplitude * (-p.bd_pole * (t - t_d)).exp()
        } else {
            0.0
        };
        let y = if p.margin > 0.0 {
            p.margin * (amplitude * env.bound_at(t - t_d))
        } else {
            0.0
        };
        tolerance.max(y).max(p.floor)
    };
    let check = |t: f64| {
        assert_eq!(
            model.threshold_at(t).unwrap().to_bits(),
            direct(t).to_bits(),
            "t = {t}"
        );
    };
    // k h, a running sum, each point asked twice (outputs, then the step).
    let mut sum = 0.0;
    for k in 0..(T_END / 1e-4) as usize {
        let t = k as f64 * 1e-4;
        check(t);
        check(t);
        check(sum);
        sum += 1e-4;
    }
    // Jumps back and forth, grid points of the envelope and their neighbours.
    let h = env.step();
    for k in [0i32, 1, 7, 100, 1_000, 9_000] {
        let mut t = t_d + k as f64 * h;
        for _ in 0..8 {
            t = t.next_down();
        }
        for _ in 0..16 {
            check(t);
            t = t.next_up();
        }
    }
    for &t in &[
        3.0, 0.2, 2.9995, 3.0005, 0.5, 0.4999999, 9.99, 0.0, 3.0, 1e9,
    ] {
        check(t);
    }
}
