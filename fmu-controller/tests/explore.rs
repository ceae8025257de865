mod common;
use common::*;
use fmu_controller::Vr;
use qft::beam::BeamSet;

#[test]
fn explore() {
    let (ff, vff) = init_with(&[(Vr::Mode, 1.0)], Some(T_END), None).unwrap();
    let set = BeamSet::paper();
    for (name, plants) in [("seed777", set.sample(777, 300)), ("seed5", set.sample(5, 300)), ("vertices", set.vertices())] {
        let mut alarms = vec![];
        let mut worst = 0.0f64;
        for p in &plants {
            let mut m = ff.clone();
            let mut v = vff.clone();
            let r = simulate(&mut m, &mut v, p, Fault::None, H, 5.0);
            for (&t, &y) in r.t.iter().zip(&r.y) { if t >= 0.5 { let b = m.y_max_at(t).unwrap(); if b > 2e-4 { worst = worst.max(y.abs()/b); } } }
            if r.detection_time >= 0.0 { alarms.push(r.detection_time); }
        }
        println!("{name}: false alarms {:?} of {}, worst ratio where y_max > floor {worst:.4}", alarms, plants.len());
    }
    let env = ff.envelope().unwrap();
    for tau in [0.0, 0.5, 1.0, 2.0, 3.0, 3.5, 4.0, 4.5] { println!("tau {tau}: y_max {:.3e}", 0.1 * env.bound_at(tau)); }
}
