//! Automatic loop shaping on a small general problem.

use qft::problem::Problem;
use qft::shaping::{band_gain, shape, ShapeOptions};

#[test]
fn shaping_meets_every_spec_with_no_more_high_frequency_gain() {
    let src = include_str!("../problems/two_lags.toml")
        .replace("random_plants = 2000", "random_plants = 100")
        .replace("points = 2000", "points = 600");
    let p = Problem::from_toml(&src, "two_lags.toml").unwrap();
    let opts = ShapeOptions {
        grid_points: 400,
        starts: 2,
        iterations: 200,
        ..ShapeOptions::default()
    };
    let s = shape(&p, 1, &opts).unwrap();
    assert!(s.meets_all, "{}", s.controller);
    // every specification checked on the dense grid and at the design frequencies
    assert!(s
        .validation
        .specs
        .iter()
        .all(|c| c.passes_dense && c.passes_design));
    assert_eq!(s.validation.all_stable, Some(true));
    // the search starts from the problem's controller, which is feasible here, so the
    // result cannot be worse than it (at its own smallest feasible gain or above)
    assert!(s.hf_gain_ratio <= 1.0 + 1e-9, "{}", s.hf_gain_ratio);
    assert!((band_gain(&s.factored, s.hf_band) - s.hf_gain).abs() <= 1e-12 * s.hf_gain);
    assert!(s.evaluations > 100);
}
