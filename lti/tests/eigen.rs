//! Bounded eigenvalues and polynomial roots: equal to nalgebra's unbounded iteration
//! where that converges, and a prompt answer on input that could make it spin.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lti::{complex_eigenvalues_bounded, Complex64, LtiError, Poly, Rational};
use nalgebra::DMatrix;
use std::sync::mpsc;
use std::time::Duration;

/// Runs `f` on its own thread and fails the test if it has not answered within a
/// minute (each case takes well under a millisecond, so load cannot trip this).
fn within_a_minute<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("the computation did not return within 60 s")
}

fn bits(v: &[Complex64]) -> Vec<(u64, u64)> {
    v.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect()
}

#[test]
fn equals_the_unbounded_iteration_bit_for_bit() {
    let companion = |c: &[f64]| {
        let m = c.len();
        let mut a = DMatrix::<f64>::zeros(m, m);
        for i in 1..m {
            a[(i, i - 1)] = 1.0;
        }
        for (i, x) in c.iter().enumerate() {
            a[(i, m - 1)] = -x;
        }
        a
    };
    let matrices = vec![
        DMatrix::from_row_slice(1, 1, &[-3.0]),
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2500.0, -0.2]),
        DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0]),
        DMatrix::from_fn(9, 9, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { -20.0 } else { 0.0 }
        }),
        companion(&[2500.0, 0.2, 1.0, 1e-3, 7.0]),
        lti::Factored::new(13.5)
            .with_s_power(-1)
            .with_complex_zero(lti::Quadratic {
                w: 27.89,
                zeta: 0.1992,
            })
            .with_complex_pole(lti::Quadratic {
                w: 188.0,
                zeta: 0.3126,
            })
            .realize()
            .unwrap()
            .a,
    ];
    for m in matrices {
        let bounded = complex_eigenvalues_bounded(&m).unwrap();
        let unbounded: Vec<Complex64> = m.complex_eigenvalues().iter().copied().collect();
        assert_eq!(bits(&bounded), bits(&unbounded), "{m}");
    }
    assert!(complex_eigenvalues_bounded(&DMatrix::zeros(0, 0))
        .unwrap()
        .is_empty());
}

#[test]
fn refuses_non_finite_and_non_square_input() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut m = DMatrix::from_element(3, 3, 1.0);
        m[(1, 2)] = bad;
        let r = within_a_minute(move || complex_eigenvalues_bounded(&m));
        assert!(matches!(r, Err(LtiError::NonFinite { .. })), "{r:?}");
    }
    let r = complex_eigenvalues_bounded(&DMatrix::zeros(2, 3));
    assert!(matches!(r, Err(LtiError::Dimension { .. })), "{r:?}");
}

#[test]
fn hard_matrices_answer_promptly() {
    // Huge entries, a defective matrix (Jordan block), a nearly singular one.
    let huge = DMatrix::from_fn(4, 4, |i, j| 1e300 * (1.0 + i as f64 - 0.5 * j as f64));
    let mut jordan = DMatrix::<f64>::identity(6, 6) * 2.0;
    for i in 0..5 {
        jordan[(i, i + 1)] = 1.0;
    }
    let nearly_singular =
        DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0 + 1e-15, 1.0, 1.0, 1.0]);
    for m in [huge, jordan.clone(), nearly_singular] {
        let r = within_a_minute(move || complex_eigenvalues_bounded(&m));
        println!("{r:?}");
        // converged or refused, never hung
        if let Err(e) = &r {
            assert!(matches!(e, LtiError::NoConvergence { .. }), "{e}");
        }
    }
    let eig = complex_eigenvalues_bounded(&jordan).unwrap();
    assert!(eig
        .iter()
        .all(|z| (z - Complex64::new(2.0, 0.0)).norm() < 1e-2));
}

#[test]
fn polynomial_roots_and_stability() {
    // (s + 1)(s + 100)(s^2 + 0.2 s + 2500) with spread-out magnitudes
    let p = Poly(vec![1.0, 1.0])
        .mul(&Poly(vec![100.0, 1.0]))
        .mul(&Poly(vec![2500.0, 0.2, 1.0]));
    let mut roots = p.roots().unwrap();
    roots.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
    assert!((roots[0] - Complex64::new(-1.0, 0.0)).norm() < 1e-9);
    let wd = (2500f64 - 0.01).sqrt();
    assert!((roots[1] - Complex64::new(-0.1, -wd)).norm() < 1e-8);
    assert!((roots[3] - Complex64::new(-100.0, 0.0)).norm() < 1e-8);
    // 1/(s-1) with gain 2 feedback: s - 1 + 2 = s + 1 stable; gain 0.5 unstable
    let plant = Rational {
        num: Poly(vec![1.0]),
        den: Poly(vec![-1.0, 1.0]),
    };
    let ctrl = Rational {
        num: Poly(vec![1.0]),
        den: Poly(vec![1.0]),
    };
    assert!(plant.closed_loop_stable(&ctrl, 2.0));
    assert!(!plant.closed_loop_stable(&ctrl, 0.5));
    assert_eq!(Poly(vec![0.0, 0.0, 1.0]).roots().unwrap().len(), 2);
}

#[test]
fn polynomials_with_huge_coefficient_spread_answer_promptly() {
    let spread = Poly(vec![1e-300, 1.0, 1e150, 1e300, 1.0, 1e-200]);
    let r = within_a_minute(move || spread.roots());
    println!("{r:?}");
    if let Err(e) = &r {
        assert!(
            matches!(
                e,
                LtiError::NoConvergence { .. } | LtiError::NonFinite { .. }
            ),
            "{e}"
        );
    }
    // A non-finite coefficient is refused, and the loop counts as unstable.
    let nan = Poly(vec![1.0, f64::NAN, 1.0]);
    assert!(within_a_minute(move || nan.roots()).is_err());
    let plant = Rational {
        num: Poly(vec![f64::INFINITY]),
        den: Poly(vec![1.0, 1.0]),
    };
    let ctrl = Rational {
        num: Poly(vec![1.0]),
        den: Poly(vec![1.0]),
    };
    assert!(!within_a_minute(
        move || plant.closed_loop_stable(&ctrl, 1.0)
    ));
}
