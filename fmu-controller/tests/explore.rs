mod common;
use common::*;
use fmu_controller::Vr;
use qft::beam::BeamSet;

#[test]
fn explore() {
    let (sched, v0) = init_with(&[], Some(T_END), None).unwrap();
    let env = sched.envelope().unwrap();
    for tau in [0.0, 0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 4.5, 5.0, 7.0, 9.0] {
        let k = (tau / env.step()) as usize;
        println!("tau {tau}: E {:.3e} curv {:.3e} bound {:.3e} thr(t) {:.3e}", env.samples()[k], env.curvature()[k], env.bound_at(tau), sched.threshold_at(tau + 0.5).unwrap());
    }
    let maxc = env.curvature().iter().cloned().fold(0.0, f64::max);
    println!("max curvature {maxc:.3e}, h2/8*maxc = {:.3e}", maxc * env.step().powi(2) / 8.0);
    let (ff, vff) = init_with(&[(Vr::Mode, 1.0)], Some(T_END), None).unwrap();
    let (pa, vpa) = init_with(&[(Vr::Mode, 2.0)], Some(T_END), None).unwrap();
    let set = BeamSet::paper();
    let mut plants = vec![set.nominal(), set.vertices()[0], set.vertices()[127]];
    plants.extend(set.sample(777, 6));
    for p in &plants {
        for fault in [Fault::Fixed, Fault::Ramp] {
            let mut line = format!("k={:.3} w1={:.2} {:?}:", p.k, p.w1, fault);
            for (name, m, v) in [("ff", &ff, &vff), ("pa", &pa, &vpa), ("sc", &sched, &v0)] {
                let mut m = m.clone();
                let mut v = v.clone();
                let r = simulate(&mut m, &mut v, p, fault, H, T_END);
                line += &format!(" {name}: sd {:?} sf {:?} pk {:.4} det {:.4} sw {:?};", settling_time(&r, 0.5, 5.0), settling_time(&r, 5.0, 10.0), peak(&r, 5.0, 10.0), r.detection_time, first_switch(&r));
            }
            println!("{line}");
        }
    }
}
