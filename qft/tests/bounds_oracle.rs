//! The quadratic (Chait–Yaniv) bounds against the brute-force grid oracle.

use beam::Interval;
use lti::{db, from_db, Complex64};
use qft::bounds::{brute_force, MagSet, Prepared};
use qft::spec::SpecKind;
use qft::template::Template;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Magnitude grid: -60..+60 dB in 0.01 dB steps.
const STEP_DB: f64 = 0.01;

fn grid() -> Vec<f64> {
    (0..=12000)
        .map(|i| from_db(-60.0 + STEP_DB * i as f64))
        .collect()
}

fn random_template(
    rng: &mut ChaCha8Rng,
    max_points: usize,
    loop_gain: Interval,
    kappa0: f64,
) -> Template {
    let n = rng.random_range(1..max_points);
    let p0 = Complex64::from_polar(
        10f64.powf(rng.random_range(-1.0..1.0)),
        rng.random_range(-3.1..3.1),
    );
    // points scattered around the nominal: up to +-12 dB and +-60 degrees
    let points = (0..n)
        .map(|_| {
            p0 * Complex64::from_polar(
                10f64.powf(rng.random_range(-0.6..0.6)),
                rng.random_range(-1.0..1.0),
            )
        })
        .collect();
    Template {
        w: 1.0,
        nominal: p0 * kappa0,
        points,
        loop_gain,
        nominal_loop_gain: kappa0,
    }
}

/// Grid points where the two disagree, beyond one grid step from the set's endpoints.
fn disagreements(set: &MagSet, oracle: &[bool], mags: &[f64], step_db: f64) -> Vec<f64> {
    let edges: Vec<f64> = set
        .0
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .filter(|x| *x > 0.0 && x.is_finite())
        .map(db)
        .collect();
    mags.iter()
        .zip(oracle)
        .filter(|(m, o)| set.contains(**m) != **o)
        .map(|(m, _)| db(*m))
        .filter(|db| edges.iter().all(|e| (e - db).abs() > step_db))
        .collect()
}

fn random_weight(rng: &mut ChaCha8Rng, kind: SpecKind) -> f64 {
    match kind {
        SpecKind::RobustStability => from_db(rng.random_range(-3.0..9.0)),
        SpecKind::OutputDisturbance => from_db(rng.random_range(-20.0..6.0)),
        SpecKind::InputDisturbance | SpecKind::ControlEffort => {
            from_db(rng.random_range(-20.0..20.0))
        }
    }
}

#[test]
fn quadratic_bounds_equal_brute_force_on_random_templates() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mags = grid();
    let mut buf = Vec::new();
    let mut nonempty = 0;
    for case in 0..160 {
        let kind = SpecKind::ALL[case % 4];
        let t = random_template(&mut rng, 40, Interval::point(1.0), 1.0);
        let wt = random_weight(&mut rng, kind);
        let prep = Prepared::new(&t, &[1.0]);
        for _ in 0..4 {
            let phi = rng.random_range(-2.0 * std::f64::consts::PI..0.0);
            let set = prep.forbidden(kind, wt, phi, &mut buf);
            let oracle = brute_force(&t, kind, wt, phi, &mags, &[1.0]);
            nonempty += usize::from(!set.is_empty());
            let bad = disagreements(&set, &oracle, &mags, STEP_DB);
            assert!(
                bad.is_empty(),
                "case {case} {kind:?} W={wt} phi={phi}: {} disagreements, first at {} dB; set {:?}",
                bad.len(),
                bad[0],
                set
            );
        }
    }
    // the test exercises real bounds, not only empty sets
    assert!(nonempty > 200, "only {nonempty} non-empty bounds");
}

#[test]
fn loop_gain_interval_is_exact_for_loop_only_specs() {
    // The union over kappa in [0.16, 0.36] equals the oracle sampled at 400 gains
    // (log spacing 0.018 dB, finer than the 0.1 dB magnitude grid used here).
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mags: Vec<f64> = grid().into_iter().step_by(10).collect();
    let lg = Interval::new(0.16, 0.36);
    let kappas: Vec<f64> = (0..400)
        .map(|i| 0.16 * (0.36f64 / 0.16).powf(i as f64 / 399.0))
        .collect();
    let mut buf = Vec::new();
    for case in 0..16 {
        let kind = [SpecKind::RobustStability, SpecKind::OutputDisturbance][case % 2];
        let t = random_template(&mut rng, 8, lg, 0.25);
        let wt = random_weight(&mut rng, kind);
        let prep = Prepared::new(&t, &[]);
        for _ in 0..2 {
            let phi = rng.random_range(-2.0 * std::f64::consts::PI..0.0);
            let set = prep.forbidden(kind, wt, phi, &mut buf);
            let oracle = brute_force(&t, kind, wt, phi, &mags, &kappas);
            let bad = disagreements(&set, &oracle, &mags, 10.0 * STEP_DB);
            assert!(
                bad.is_empty(),
                "case {case} {kind:?}: {} disagreements, first at {} dB",
                bad.len(),
                bad[0]
            );
        }
    }
}

#[test]
fn sampled_loop_gains_match_oracle_for_plant_dependent_specs() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mags = grid();
    let lg = Interval::new(0.16, 0.36);
    let samples = [0.16, 0.24, 0.36];
    let mut buf = Vec::new();
    for case in 0..40 {
        let kind = [SpecKind::InputDisturbance, SpecKind::ControlEffort][case % 2];
        let t = random_template(&mut rng, 40, lg, 0.25);
        let wt = random_weight(&mut rng, kind);
        let prep = Prepared::new(&t, &samples);
        let phi = rng.random_range(-2.0 * std::f64::consts::PI..0.0);
        let set = prep.forbidden(kind, wt, phi, &mut buf);
        let oracle = brute_force(&t, kind, wt, phi, &mags, &samples);
        let bad = disagreements(&set, &oracle, &mags, STEP_DB);
        assert!(bad.is_empty(), "case {case} {kind:?}: {bad:?}");
    }
}

#[test]
fn union_over_specs_is_union_of_each() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut buf = Vec::new();
    for _ in 0..50 {
        let t = random_template(&mut rng, 40, Interval::point(1.0), 1.0);
        let prep = Prepared::new(&t, &[1.0]);
        let specs = [
            (SpecKind::RobustStability, 1.2),
            (SpecKind::OutputDisturbance, 0.3),
        ];
        let phi = rng.random_range(-std::f64::consts::TAU..0.0);
        let all = prep.forbidden_all(&specs, phi, &mut buf);
        for m in grid().iter().step_by(37) {
            let each = specs
                .iter()
                .any(|&(k, w)| prep.forbidden(k, w, phi, &mut buf).contains(*m));
            assert_eq!(all.contains(*m), each);
        }
    }
}
