//! The paper's problem end to end: the numbers docs/reading.md gives.

use qft::analysis::{analyze_case, analyze_switching};
use qft::problem::Problem;
use qft::spec::SpecKind;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn fault_free_design_and_validation() {
    let p = Problem::paper();
    let a = analyze_case(&p, 0).unwrap();
    let g = a.design.min_gain.unwrap();
    // smallest gain meeting |S| <= Bd with this structure: 12.5 (the low-frequency
    // limit 2.5 / k_min, approached from below at w = 0.1)
    assert!(close(g, 12.5, 0.005), "min gain {g}");
    assert_eq!(a.design.nominally_stable, Some(true));
    // dense-grid robust stability caps the gain at about 16.5 (docs/reading.md#gains)
    let cap = a.design.dense_max_gain_robust_stability.unwrap();
    assert!(close(cap, 16.5, 0.05), "dense cap {cap}");
    assert!(a.loop_check.passes, "{:?}", a.loop_check.worst_margin_db);
    let v = &a.validation;
    assert_eq!(v.all_stable, Some(true));
    let t = &v.specs[0];
    let s = &v.specs[1];
    assert!(t.passes_design && s.passes_design);
    let td = t.design.as_ref().unwrap();
    assert!(
        td.value_db <= 0.0 + 1e-9 || close(td.value_db, 0.0, 0.005),
        "{}",
        td.value_db
    );
    let tx = t.dense.as_ref().unwrap();
    assert!(close(tx.value_db, 1.21, 0.01), "max |T| {} dB", tx.value_db);
    assert!(tx.w > 30.0 && tx.w < 34.0, "at {}", tx.w);
    assert!(t.passes_dense);
    let sx = s.dense.as_ref().unwrap();
    assert!(close(sx.ratio, 0.946, 0.001), "max |S|/Bd {}", sx.ratio);
    assert!(v.plants >= 2128);
    assert!(v.dense_points >= 2000);
}

#[test]
fn faulty_design_and_validation() {
    let p = Problem::paper();
    let a = analyze_case(&p, 1).unwrap();
    let g = a.design.min_gain.unwrap();
    // 12.5 / min(ka ks) = 12.5 / 0.16
    assert!(close(g, 78.125, 0.03), "min gain {g}");
    assert!(a.loop_check.passes);
    let v = &a.validation;
    assert_eq!(v.all_stable, Some(true));
    let t = &v.specs[0];
    let s = &v.specs[1];
    assert!(t.passes_design && s.passes_design);
    // the dense grid shows the violation between design frequencies
    let tx = t.dense.as_ref().unwrap();
    assert!(close(tx.value_db, 1.96, 0.01), "max |T| {} dB", tx.value_db);
    assert!(close(tx.loop_gain, 0.36, 1e-12));
    assert!(!t.passes_dense);
    let sx = s.dense.as_ref().unwrap();
    assert!(close(sx.ratio, 0.956, 0.001), "max |S|/Bd {}", sx.ratio);
    assert!(s.passes_dense);
    // no gain of this structure meets robust stability on the dense grid at 78.1
    assert!(!a.design.dense_allowed.contains(g));
    assert_eq!(p.specs[0].kind, SpecKind::RobustStability);
}

#[test]
fn switching_condition_holds_at_about_42_7_degrees() {
    let p = Problem::paper();
    let s = analyze_switching(&p).unwrap().unwrap();
    assert!(close(s.max_deg, 42.7, 0.05), "{}", s.max_deg);
    assert!(s.holds);
    // shared denominators: the arg((D + dD)/D) term vanishes
    assert!(s.denominator_term_max_deg < 1e-9);
    assert_eq!(s.loop_gain_1, 1.0);
    assert_eq!(s.curve.len(), p.validation.points);
}
