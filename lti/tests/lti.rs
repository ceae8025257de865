//! Realization, discretization and feedback checked against closed forms.

use lti::{Complex64, Factored, LtiError, Quadratic, SisoStepper, StateSpace, ZohCache};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn q(w: f64, zeta: f64) -> Quadratic {
    Quadratic { w, zeta }
}

/// Eq. (5) of the paper at one parameter point.
fn beam(k: f64, w1: f64, w2: f64, w3: f64, z1: f64, z2: f64, z3: f64) -> Factored {
    Factored::new(k)
        .with_complex_zero(q(w3, z3))
        .with_complex_pole(q(w1, z1))
        .with_complex_pole(q(w2, z2))
}

/// Eq. (8) with the integrator.
fn controller(gain: f64) -> Factored {
    Factored::new(gain)
        .with_s_power(-1)
        .with_complex_zero(q(27.89, 0.1992))
        .with_complex_zero(q(233.5, 0.189))
        .with_complex_pole(q(188.0, 0.3126))
        .with_complex_pole(q(3490.0, 0.6715))
}

fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / (n - 1) as f64))
        .collect()
}

fn rel_err(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn realization_matches_factored_response_for_paper_plant_and_controller() {
    let systems = [
        beam(0.5, 33.0, 122.15, 75.75, 0.037, 0.1, 0.0545),
        beam(0.2, 30.0, 121.6, 71.5, 0.03, 0.09, 0.05),
        beam(0.8, 36.0, 122.7, 80.0, 0.044, 0.11, 0.059),
        controller(13.5),
        controller(83.0),
    ];
    for sys in &systems {
        let ss = sys.realize().unwrap();
        assert_eq!(ss.order(), sys.pole_count());
        for w in logspace(-2.0, 4.0, 600) {
            let a = ss.freq_response_siso(w);
            let b = sys.freq_response(w);
            assert!(rel_err(a, b) < 1e-9, "{sys} at w={w}: {a} vs {b}");
        }
    }
}

#[test]
fn loop_poles_are_the_roots_of_the_factors() {
    let ss = controller(13.5).realize().unwrap();
    let mut poles = ss.poles();
    // Independent roots: 0 and w(-zeta ± j sqrt(1 - zeta²)).
    let mut expected = vec![Complex64::new(0.0, 0.0)];
    for qd in [q(188.0, 0.3126), q(3490.0, 0.6715)] {
        let re = -qd.zeta * qd.w;
        let im = qd.w * (1.0 - qd.zeta * qd.zeta).sqrt();
        expected.push(Complex64::new(re, im));
        expected.push(Complex64::new(re, -im));
    }
    let key =
        |c: &Complex64| (c.re * 1e6).round() as i64 * 1_000_000_000 + (c.im * 1e3).round() as i64;
    poles.sort_by_key(key);
    expected.sort_by_key(key);
    for (p, e) in poles.iter().zip(&expected) {
        assert!((p - e).norm() <= 1e-9 * (1.0 + e.norm()), "{p} vs {e}");
    }
    assert!(
        !ss.is_stable(),
        "an integrator is not asymptotically stable"
    );
    assert!(beam(0.5, 33.0, 122.0, 75.0, 0.03, 0.1, 0.05)
        .realize()
        .unwrap()
        .is_stable());
}

#[test]
fn zoh_of_first_order_lag_is_exponential() {
    let a = 7.0;
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -a),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 0.0),
    )
    .unwrap();
    for h in [1e-4, 1e-3, 0.1, 1.0] {
        let d = ss.discretize(h).unwrap();
        let e = (-a * h).exp();
        // -expm1 avoids the cancellation in 1 - exp(-a h) for small steps.
        let bd = -(-a * h).exp_m1() / a;
        assert!((d.ad[(0, 0)] - e).abs() <= 2e-16);
        assert!(
            (d.bd[(0, 0)] - bd).abs() <= 1e-14 * bd,
            "h={h}: {} vs {bd}",
            d.bd[(0, 0)]
        );
    }
}

#[test]
fn zoh_of_double_integrator_is_polynomial() {
    let ss = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let h = 0.01;
    let d = ss.discretize(h).unwrap();
    let ad = DMatrix::from_row_slice(2, 2, &[1.0, h, 0.0, 1.0]);
    let bd = DMatrix::from_row_slice(2, 1, &[h * h / 2.0, h]);
    assert!((d.ad - ad).abs().max() < 1e-15);
    assert!((d.bd - bd).abs().max() < 1e-17);
}

#[test]
fn zoh_of_damped_oscillator_matches_closed_form() {
    let (w, zeta) = (33.0_f64, 0.037_f64);
    let ss = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let sigma = zeta * w;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    for h in [1e-4, 1e-3, 0.05] {
        let d = ss.discretize(h).unwrap();
        let (e, c, s) = ((-sigma * h).exp(), (wd * h).cos(), (wd * h).sin());
        let ad = DMatrix::from_row_slice(
            2,
            2,
            &[
                e * (c + sigma / wd * s),
                e * s / wd,
                -e * w * w / wd * s,
                e * (c - sigma / wd * s),
            ],
        );
        let bd = DMatrix::from_row_slice(
            2,
            1,
            &[(1.0 - e * (c + sigma / wd * s)) / (w * w), e * s / wd],
        );
        assert!((&d.ad - &ad).abs().max() < 1e-13, "h={h}");
        assert!((&d.bd - &bd).abs().max() < 1e-16, "h={h}");
    }
}

/// Roots of s²/w² + 2ζ s/w + 1 by the quadratic formula.
fn quad_roots(qd: Quadratic) -> [Complex64; 2] {
    let re = -qd.zeta * qd.w;
    let disc = Complex64::new(qd.zeta * qd.zeta - 1.0, 0.0).sqrt() * qd.w;
    [
        Complex64::new(re, 0.0) + disc,
        Complex64::new(re, 0.0) - disc,
    ]
}

/// Analytic step response of a strictly proper factored system with simple nonzero
/// poles: y(t) = P(0) + sum_i Res_{p_i} P(s) e^{st} / s.
fn analytic_step(sys: &Factored, t: f64) -> f64 {
    let poles: Vec<Complex64> = sys
        .complex_poles
        .iter()
        .flat_map(|&qd| quad_roots(qd))
        .collect();
    let num = sys.numerator();
    let den = sys.denominator();
    // derivative of the denominator polynomial
    let dden = lti::Poly(
        den.0
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, c)| c * i as f64)
            .collect(),
    );
    let mut y = sys.eval(Complex64::new(0.0, 0.0));
    for p in poles {
        y += num.eval(p) / (dden.eval(p) * p) * (p * t).exp();
    }
    y.re
}

#[test]
fn zoh_step_response_is_exact_at_sample_instants() {
    let sys = beam(0.5, 33.0, 122.15, 75.75, 0.037, 0.1, 0.0545);
    let h = 1e-3;
    let stepper = SisoStepper::new(&sys.realize().unwrap().discretize(h).unwrap()).unwrap();
    let mut x = vec![0.0; stepper.order()];
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 * h;
        let y = stepper.output(&x, 1.0);
        worst = worst.max((y - analytic_step(&sys, t)).abs());
        stepper.step(&mut x, 1.0);
    }
    assert!(worst < 1e-10, "worst step-response error {worst:e}");
}

#[test]
fn closed_loop_transfer_functions_match_direct_formulas() {
    let p = beam(0.3, 31.0, 122.0, 78.0, 0.04, 0.1, 0.055);
    let k = controller(13.5);
    let cl = StateSpace::closed_loop(&p.realize().unwrap(), &k.realize().unwrap()).unwrap();
    assert_eq!((cl.inputs(), cl.outputs()), (2, 2));
    assert!(cl.is_stable());
    for w in logspace(-2.0, 4.0, 300) {
        let s = Complex64::new(0.0, w);
        let l = p.eval(s) * k.eval(s);
        let sens = 1.0 / (1.0 + l);
        let g = cl.eval(s);
        assert!(rel_err(g[(0, 1)], sens) < 1e-8, "S at {w}");
        assert!(rel_err(g[(0, 0)], l * sens) < 1e-8, "T at {w}");
        assert!(rel_err(g[(1, 0)], k.eval(s) * sens) < 1e-8, "KS at {w}");
        assert!(rel_err(g[(1, 1)], -k.eval(s) * sens) < 1e-8, "-KS at {w}");
    }
}

#[test]
fn closed_loop_with_feedthrough_and_ill_posed_loop() {
    let p = Factored::new(2.0)
        .with_real_zero(5.0)
        .with_real_pole(1.0)
        .realize()
        .unwrap();
    let k = Factored::new(3.0)
        .with_real_zero(2.0)
        .with_real_pole(4.0)
        .realize()
        .unwrap();
    let cl = StateSpace::closed_loop(&p, &k).unwrap();
    for w in [0.1, 1.0, 10.0, 100.0] {
        let s = Complex64::new(0.0, w);
        let pv = p.eval(s)[(0, 0)];
        let kv = k.eval(s)[(0, 0)];
        assert!(rel_err(cl.eval(s)[(0, 1)], 1.0 / (1.0 + pv * kv)) < 1e-12);
    }
    let minus = StateSpace::gain(-1.0);
    let one = StateSpace::gain(1.0);
    assert!(matches!(
        StateSpace::closed_loop(&one, &minus),
        Err(LtiError::IllPosedLoop { .. })
    ));
}

#[test]
fn series_and_input_scaling_multiply_responses() {
    let a = controller(1.0).realize().unwrap();
    let b = beam(0.4, 32.0, 122.0, 76.0, 0.04, 0.1, 0.055)
        .realize()
        .unwrap();
    let ab = a.series(&b).scaled_input(2.5);
    for w in logspace(-1.0, 3.0, 50) {
        let expect = a.freq_response_siso(w) * b.freq_response_siso(w) * 2.5;
        assert!(rel_err(ab.freq_response_siso(w), expect) < 1e-10);
    }
    assert!(a
        .try_series(&StateSpace::closed_loop(&b, &a).unwrap())
        .is_err());
}

#[test]
fn zoh_cache_recomputes_only_when_the_step_changes() {
    let mut cache = ZohCache::new(controller(13.5).realize().unwrap()).unwrap();
    assert_eq!(cache.order(), 5);
    let first = cache.stepper(1e-4).unwrap().clone();
    assert_eq!(cache.stepper(1e-4).unwrap(), &first);
    assert_eq!(cache.discretizations(), 1);
    let second = cache.stepper(1e-3).unwrap().clone();
    assert_eq!(cache.discretizations(), 2);
    assert!((second.step_size() - 1e-3).abs() == 0.0);
    assert_ne!(second, first);
    cache.stepper(1e-4).unwrap();
    assert_eq!(cache.discretizations(), 3);
    assert!(cache.stepper(-1.0).is_err());
    assert!(cache.stepper(f64::NAN).is_err());
}

#[test]
fn stepper_rejects_mimo_and_oversized_systems() {
    let cl = StateSpace::closed_loop(&controller(1.0).realize().unwrap(), &StateSpace::gain(1.0))
        .unwrap();
    assert!(matches!(
        SisoStepper::new(&cl.discretize(1e-3).unwrap()),
        Err(LtiError::NotSiso { .. })
    ));
    let big = (0..17).fold(Factored::new(1.0), |f, i| {
        f.with_complex_pole(q(10.0 + i as f64, 0.5))
    });
    let ss = big.realize().unwrap();
    assert_eq!(ss.order(), 34);
    assert!(matches!(
        ZohCache::new(ss),
        Err(LtiError::OrderTooLarge { order: 34, max: 32 })
    ));
}

fn factored_strategy() -> impl Strategy<Value = Factored> {
    let freq = || 0.5f64..2000.0;
    let quad = || (0.5f64..2000.0, 0.0f64..1.5).prop_map(|(w, zeta)| q(w, zeta));
    (
        -10.0f64..10.0,
        -2i32..=1,
        prop::collection::vec(freq(), 0..3),
        prop::collection::vec(freq(), 0..3),
        prop::collection::vec(quad(), 0..3),
        prop::collection::vec(quad(), 0..3),
    )
        .prop_map(|(gain, s_power, rz, rp, cz, cp)| Factored {
            gain,
            s_power,
            real_zeros: rz,
            real_poles: rp,
            complex_zeros: cz,
            complex_poles: cp,
        })
        .prop_filter("proper", |f| f.relative_degree() >= 0)
}

/// How much rounding in the evaluations of `ss` and `f` at `jw` can be magnified:
/// the relative error of `G = c^T x + d` with `(jwI - A) x = b` under relative
/// perturbations of `A` (through `M = jwI - A`), `b`, `c` and `d` is, to first order,
/// `(|c||x| + |y||b| + |y||M||x| + |d|) / |G|` with `y = M^-T c` (norms; LU's
/// backward error is normwise), plus for the factored form the condition of each
/// factor, `(sum of its terms' magnitudes) / |factor|`. Near a lightly damped zero,
/// or at low frequency with a zero at the origin and fast poles, `G` is the small
/// difference of much larger terms and this is large: no double-precision
/// evaluation of these matrices can be accurate there.
fn response_condition(ss: &StateSpace, f: &Factored, w: f64, g: Complex64) -> f64 {
    let r = |corner: f64| w / corner;
    let quadratic = |q: &Quadratic| {
        let x = r(q.w);
        (1.0 + x * x + 2.0 * q.zeta * x) / Complex64::new(1.0 - x * x, 2.0 * q.zeta * x).norm()
    };
    let first_order = |corner: &f64| (1.0 + r(*corner)) / (1.0 + r(*corner).powi(2)).sqrt();
    let factors: f64 = f
        .complex_zeros
        .iter()
        .chain(&f.complex_poles)
        .map(quadratic)
        .chain(f.real_zeros.iter().chain(&f.real_poles).map(first_order))
        .sum();
    let n = ss.order();
    let d = ss.d[(0, 0)].abs();
    if n == 0 {
        return factors + d / g.norm();
    }
    let complex = |m: &DMatrix<f64>| m.map(|v| Complex64::new(v, 0.0));
    let m = DMatrix::<Complex64>::identity(n, n) * Complex64::new(0.0, w) - complex(&ss.a);
    let (Some(x), Some(y)) = (
        m.clone().lu().solve(&complex(&ss.b)),
        m.transpose().lu().solve(&complex(&ss.c).transpose()),
    ) else {
        return f64::INFINITY;
    };
    let realization =
        ss.c.norm() * x.norm() + y.norm() * ss.b.norm() + y.norm() * m.norm() * x.norm() + d;
    factors + realization / g.norm()
}

/// Close to an undamped zero the response is the small difference of terms near 1
/// (the kind of point where a fixed 1e-8 bound failed): the realization's error
/// there is what the condition predicts.
#[test]
fn realization_error_near_an_undamped_zero_is_within_its_condition() {
    let f = Factored::new(1.0)
        .with_complex_zero(q(0.5, 0.0))
        .with_complex_pole(q(1300.0, 0.0));
    let ss = f.realize().unwrap();
    let w = 0.500_01;
    let (a, b) = (ss.freq_response_siso(w), f.freq_response(w));
    let condition = response_condition(&ss, &f, w, b);
    assert!(condition > 1e11, "condition {condition:e}");
    assert!(rel_err(a, b) <= 64.0 * f64::EPSILON * condition);
}

proptest! {
    /// The error bound is the condition above times a constant for the few roundings
    /// per matrix entry and LU's backward error (order <= 12): over 2 million sampled
    /// cases the error stayed below eps times the condition; 64 leaves room. A
    /// fixed bound (1e-8 before) fails wherever the generator lands close to a zero.
    #[test]
    fn realization_matches_factored_form(f in factored_strategy(), lw in -1.5f64..3.5) {
        let ss = f.realize().unwrap();
        prop_assert_eq!(ss.order(), f.pole_count());
        let w = 10f64.powf(lw);
        let a = ss.freq_response_siso(w);
        let b = f.freq_response(w);
        if b.norm() > 0.0 && b.norm().is_finite() {
            let condition = response_condition(&ss, &f, w, b);
            let bound = 64.0 * f64::EPSILON * condition;
            prop_assert!(
                rel_err(a, b) <= bound,
                "{} at w={}: {} vs {} (relative error {:e}, bound {:e})",
                f, w, a, b, rel_err(a, b), bound
            );
        }
    }

    #[test]
    fn zoh_satisfies_semigroup_property(f in factored_strategy(), h in 1e-5f64..1e-2) {
        let ss = f.realize().unwrap();
        let d1 = ss.discretize(h).unwrap();
        let d2 = ss.discretize(2.0 * h).unwrap();
        let ad2 = &d1.ad * &d1.ad;
        let bd2 = &d1.ad * &d1.bd + &d1.bd;
        let scale_a = 1.0 + d2.ad.abs().max();
        let scale_b = 1e-300 + d2.bd.abs().max();
        prop_assert!((&ad2 - &d2.ad).abs().max() <= 1e-11 * scale_a);
        prop_assert!((&bd2 - &d2.bd).abs().max() <= 1e-9 * scale_b + 1e-14);
    }

    #[test]
    fn stepper_matches_dense_matrix_update(f in factored_strategy(), u in -5.0f64..5.0) {
        let d = f.realize().unwrap().discretize(1e-3).unwrap();
        let st = SisoStepper::new(&d).unwrap();
        let n = st.order();
        let x0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut x = x0.clone();
        let xv = nalgebra::DVector::from_vec(x0);
        let y_ref = (&d.c * &xv)[(0, 0)] + d.d[(0, 0)] * u;
        let x_ref = &d.ad * &xv + &d.bd * u;
        let y = st.output_then_step(&mut x, u);
        prop_assert!((y - y_ref).abs() <= 1e-12 * (1.0 + y_ref.abs()));
        for (a, b) in x.iter().zip(x_ref.iter()) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
        }
    }
}

#[test]
fn non_finite_systems_fail_fast_instead_of_spinning() {
    use nalgebra::DMatrix;
    let mut a = DMatrix::from_element(3, 3, 1.0);
    a[(1, 2)] = f64::NAN;
    // Built directly: arithmetic on valid systems (a closed loop of huge gains) can
    // overflow to such matrices even though `StateSpace::new` refuses them.
    let ss = lti::StateSpace {
        a,
        b: DMatrix::from_element(3, 1, 1.0),
        c: DMatrix::from_element(1, 3, 1.0),
        d: DMatrix::zeros(1, 1),
    };
    assert!(ss.poles().iter().all(|p| p.re.is_nan()));
    assert!(!ss.is_stable());
    assert!(ss.discretize(1e-3).is_err());
    let huge = lti::StateSpace::new(
        DMatrix::from_element(2, 2, 1e308),
        DMatrix::from_element(2, 1, 1.0),
        DMatrix::from_element(1, 2, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let started = std::time::Instant::now();
    let _ = huge.poles();
    assert!(huge.discretize(10.0).is_err());
    assert!(started.elapsed().as_secs_f64() < 5.0);
}

/// The unrolled output and state update agree bit for bit with the plain loops
/// they replace, for every order (unrolled up to 8, looped beyond).
#[test]
fn unrolled_orders_match_the_plain_loops() {
    for n in 0..=12usize {
        let c: Vec<f64> = (0..n).map(|i| 0.3 - 0.11 * i as f64).collect();
        let x: Vec<f64> = (0..n).map(|i| (1.7 * i as f64).sin()).collect();
        let plain = c.iter().zip(&x).fold(0.25, |acc, (c, x)| acc + c * x);
        assert_eq!(
            lti::affine(&c, &x, 0.25).to_bits(),
            plain.to_bits(),
            "n = {n}"
        );
        if n == 0 {
            continue;
        }
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                -1.0 - i as f64
            } else {
                0.1 * (i + 2 * j) as f64 / n as f64
            }
        });
        let b = DMatrix::from_fn(n, 1, |i, _| 1.0 / (1.0 + i as f64));
        let cm = DMatrix::from_fn(1, n, |_, j| c[j]);
        let ss = StateSpace::new(a, b, cm, DMatrix::from_element(1, 1, 0.5)).unwrap();
        let d = ss.discretize(1e-3).unwrap();
        let stepper = SisoStepper::new(&d).unwrap();
        let mut fast = x.clone();
        stepper.step(&mut fast, 0.7);
        let plain: Vec<f64> = (0..n)
            .map(|i| (0..n).fold(d.bd[(i, 0)] * 0.7, |acc, j| acc + d.ad[(i, j)] * x[j]))
            .collect();
        assert_eq!(fast, plain, "n = {n}");
        assert_eq!(
            stepper.output(&x, 0.7).to_bits(),
            lti::affine(&c, &x, 0.5 * 0.7).to_bits()
        );
        // The step with the state output after it: the same state, and the
        // output summed as `affine` sums it from 0.
        let mut fused = x.clone();
        let y = stepper.step_then_state_output(&mut fused, 0.7);
        assert_eq!(fused, plain, "n = {n}");
        assert_eq!(
            y.to_bits(),
            lti::affine(&c, &plain, 0.0).to_bits(),
            "n = {n}"
        );
    }
}
