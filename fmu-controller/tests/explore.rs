mod common;
use common::*;
use fmu_controller::Vr;
use qft::beam::BeamSet;

#[test]
fn explore() {
    let (ff, vff) = init_with(&[(Vr::Mode, 1.0)], Some(T_END), None).unwrap();
    let set = BeamSet::paper();
    let plants = set.sample(777, 300);
    let mut alarms = 0;
    let mut ratios = vec![];
    for (i, p) in plants.iter().enumerate() {
        let mut m = ff.clone();
        let mut v = vff.clone();
        let r = simulate(&mut m, &mut v, p, Fault::None, H, 5.0);
        let mut worst = (0.0f64, 0.0);
        for (&t, &y) in r.t.iter().zip(&r.y) {
            if t < 0.5 { continue; }
            let b = m.y_max_at(t).unwrap();
            if b > 2e-4 && y.abs() / b > worst.0 { worst = (y.abs() / b, t); }
        }
        if r.detection_time >= 0.0 { alarms += 1; }
        ratios.push((worst.0, worst.1, i, *p));
    }
    ratios.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    println!("false alarms with margin 1: {alarms} of {}", plants.len());
    for r in ratios.iter().take(12) { println!("{:.4} at t={:.3} plant {}: {:?}", r.0, r.1, r.2, r.3); }
}
