//! The paper's scenario (section 5.3, docs/reading.md#scenario) with the beam simulated
//! here: fault-free G, passive Gf and the scheduling controller on several plants
//! of the set, for the fixed and the ramp fault.
// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use beam::{paper, BeamParams, BeamSet};
use common::*;
use fmu_controller::{SchedulingQft, Vr};
use fmu_export::Values;

/// Plants with a small gain k: for them the fault (ka ks = 0.25) takes G out of
/// its specification. (For k near 0.8 the faulty loop k ka ks G equals the
/// healthy loop at k = 0.2, which G is designed for, so G copes there.)
fn plants() -> Vec<BeamParams> {
    let set = BeamSet::paper();
    let v = set.vertices();
    let mut p = vec![v[0], v[126]];
    // The envelope's own random draw (seed 1), as the Monte Carlo uses it.
    p.extend(
        set.sample(1, 128)
            .into_iter()
            .filter(|p| p.k < 0.35)
            .take(2),
    );
    p
}

struct Models {
    fault_free: (SchedulingQft, Values),
    passive: (SchedulingQft, Values),
    scheduling: (SchedulingQft, Values),
}

fn models() -> Models {
    let init = |mode: f64| init_with(&[(Vr::Mode, mode)], Some(T_END), None).unwrap();
    Models {
        fault_free: init(1.0),
        passive: init(2.0),
        scheduling: init(3.0),
    }
}

fn run(m: &(SchedulingQft, Values), p: &BeamParams, fault: Fault) -> Run {
    let (mut model, mut values) = (m.0.clone(), m.1.clone());
    simulate(&mut model, &mut values, p, fault, H, T_END)
}

fn scenario(fault: Fault) {
    let m = models();
    for p in plants() {
        let ff = run(&m.fault_free, &p, fault);
        let pa = run(&m.passive, &p, fault);
        let sc = run(&m.scheduling, &p, fault);
        let settle = |r: &Run| {
            (
                settling_time(r, paper::DISTURBANCE_TIME, paper::FAULT_TIME),
                settling_time(r, paper::FAULT_TIME, T_END),
            )
        };
        let (ff_d, ff_f) = settle(&ff);
        let (pa_d, pa_f) = settle(&pa);
        let (sc_d, sc_f) = settle(&sc);
        let switch = first_switch(&sc).unwrap();
        println!(
            "k = {:.3}, w1 = {:.2}, {fault:?}: settling after disturbance / fault: \
             G {ff_d:?} / {ff_f:?}, Gf {pa_d:?} / {pa_f:?}, scheduling {sc_d:?} / {sc_f:?}; \
             switch at {switch}; peak after fault G {:.4}, Gf {:.4}, scheduling {:.4}",
            p.k,
            p.w1,
            peak(&ff, 5.0, T_END),
            peak(&pa, 5.0, T_END),
            peak(&sc, 5.0, T_END)
        );
        let meets = |s: Option<f64>| s.is_some_and(|s| s <= paper::SETTLE_WITHIN);
        assert!(meets(ff_d), "G after the disturbance: {ff_d:?}");
        assert!(!meets(ff_f), "G after the fault: {ff_f:?}");
        assert!(meets(pa_d) && meets(pa_f), "Gf: {pa_d:?} / {pa_f:?}");
        assert!(
            meets(sc_d) && meets(sc_f),
            "scheduling: {sc_d:?} / {sc_f:?}"
        );
        // Switches within a few milliseconds after the fault, never before.
        assert!((5.0..5.005).contains(&switch), "switch at {switch}");
        // The outputs at a point report the decision of the step that ended
        // there: the first row with Gf is one step after the detection time
        // (the step's start, as the FMU reached it: t_k + h; the driver: k h).
        assert!(
            (sc.detection_time + H - switch).abs() < 1e-12 * switch,
            "{} vs {switch}",
            sc.detection_time
        );
        assert!(sc.t.iter().zip(&sc.detected).all(|(&t, &d)| !d || t >= 5.0));
        // Latched: Gf from the switch to the end.
        assert!(sc
            .t
            .iter()
            .zip(&sc.active)
            .all(|(&t, &a)| (a == 1) == (t >= switch)));
        // Before the switch the scheduling controller is the fault-free design,
        // to the bit (u at the first row with Gf is Gf's first step).
        let i = sc.t.iter().position(|&t| t == switch).unwrap();
        assert_eq!(sc.u[..i], ff.u[..i]);
        assert_ne!(sc.u[i], ff.u[i]);
        assert!(ff.active.iter().all(|&a| a == 0));
        assert!(pa.active.iter().all(|&a| a == 1));
        // After the fault, Gf and scheduling hold the tip closer than G.
        assert!(peak(&sc, 5.0, T_END) < peak(&ff, 5.0, T_END));
    }
}

#[test]
fn fixed_fault_scenario() {
    scenario(Fault::Fixed);
}

#[test]
fn ramp_fault_scenario() {
    scenario(Fault::Ramp);
}

/// Transitions of the active controller, as (time, new value).
fn transitions(r: &Run) -> Vec<(f64, i32)> {
    r.active
        .windows(2)
        .zip(&r.t[1..])
        .filter(|(w, _)| w[0] != w[1])
        .map(|(w, &t)| (t, w[1]))
        .collect()
}

#[test]
fn latch_memoryless_and_hysteresis_in_the_loop() {
    let p = BeamSet::paper().vertices()[0];
    let init = |mode: f64, dwell: f64| {
        init_with(
            &[(Vr::LatchMode, mode), (Vr::DwellTime, dwell)],
            Some(T_END),
            None,
        )
        .unwrap()
    };
    let (latch, memoryless, hysteresis) = (init(1.0, 0.5), init(2.0, 0.5), init(3.0, 0.5));
    let r_latch = run(&latch, &p, Fault::Fixed);
    let r_mem = run(&memoryless, &p, Fault::Fixed);
    let r_hys = run(&hysteresis, &p, Fault::Fixed);
    let (tl, tm, th) = (
        transitions(&r_latch),
        transitions(&r_mem),
        transitions(&r_hys),
    );
    println!(
        "transitions: latch {}, memoryless {}, hysteresis {} ({:?})",
        tl.len(),
        tm.len(),
        th.len(),
        th
    );
    // Latch: one switch, to Gf, for good.
    assert_eq!(tl.len(), 1);
    assert_eq!(tl[0].1, 1);
    // Memoryless (Eq. (3) as written): back on G as soon as Gf has pulled the
    // residual under the threshold, so it chatters between the two.
    assert!(tm.len() >= 4, "{tm:?}");
    assert!(tm.iter().any(|&(_, a)| a == 0));
    // Hysteresis: released only after dwell_time at or below the threshold, so far
    // fewer switches than memoryless, and each release is preceded by 0.5 s quiet.
    assert!(!th.is_empty() && th.len() < tm.len(), "{th:?}");
    for &(t_release, a) in th.iter().filter(|&&(_, a)| a == 0) {
        assert_eq!(a, 0);
        let quiet = r_hys
            .t
            .iter()
            .zip(r_hys.residual.iter().zip(&r_hys.threshold))
            .filter(|(&t, _)| t < t_release && t >= t_release - 0.5 + 1e-9)
            .all(|(_, (r, thr))| r <= thr);
        assert!(
            quiet,
            "released at {t_release} without 0.5 s below the threshold"
        );
    }
    // All three detect at the same instant; only the memory differs.
    assert_eq!(r_latch.detection_time, r_mem.detection_time);
    assert_eq!(r_latch.detection_time, r_hys.detection_time);
}
