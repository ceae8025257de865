//! PiezoBeam's Model Exchange interface through its C ABI: the state machine,
//! the time events, and the derivatives integrated against the Co-Simulation
//! interface's exact zero-order hold.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use fmu_export::abi::{STATUS_ERROR, STATUS_OK};
use fmu_export::testing::Driver;
use fmu_plant::{fault_mode, PiezoBeam, Vr};

type Plant = Driver<PiezoBeam>;
const NX: usize = 4;

fn me(set: impl FnOnce(&mut Plant)) -> Plant {
    let mut p = Plant::instantiate_model_exchange("me", true).unwrap();
    assert_eq!(p.initialize_with(set), STATUS_OK, "{:?}", p.messages());
    p
}

/// The time events an importer is told of, from t = 0 on.
fn events(p: &mut Plant) -> Vec<f64> {
    let mut found = Vec::new();
    let mut t = 0.0;
    while let Some(next) = p.new_discrete_states().unwrap() {
        assert!(next > t && found.len() < 10);
        found.push(next);
        t = next;
        assert_eq!(p.set_time(t), STATUS_OK);
    }
    found
}

#[test]
fn time_events_are_the_disturbance_and_the_fault_schedule() {
    let mut fixed = me(|_| {});
    assert_eq!(events(&mut fixed), [0.5, 5.0]);
    let mut ramp = me(|p| {
        p.set_integer(Vr::FaultMode as u32, fault_mode::RAMP);
    });
    assert_eq!(events(&mut ramp), [0.5, 5.0, 6.0]);
    let mut none = me(|p| {
        p.set_integer(Vr::FaultMode as u32, fault_mode::NONE);
    });
    assert_eq!(events(&mut none), [0.5]);
}

#[test]
fn each_interface_refuses_the_others_functions() {
    let mut m = me(|_| {});
    assert_eq!(m.do_step(0.0, 1e-3), STATUS_ERROR);
    // continuous states are set in continuous-time mode only
    assert_eq!(m.set_continuous_states(&[0.0; NX]), STATUS_ERROR);
    assert_eq!(m.enter_continuous_time_mode(), STATUS_OK);
    assert_eq!(m.set_continuous_states(&[0.0; 3]), STATUS_ERROR);
    assert_eq!(
        m.set_continuous_states(&[0.0, f64::NAN, 0.0, 0.0]),
        STATUS_ERROR
    );
    assert!(m.logged("not finite"));
    assert_eq!(m.set_continuous_states(&[0.0; NX]), STATUS_OK);
    assert_eq!(m.enter_event_mode(), STATUS_OK);
    assert_eq!(m.terminate(), STATUS_OK);

    let mut cs = Plant::instantiate("cs", true).unwrap();
    assert_eq!(cs.initialize(), STATUS_OK);
    assert_eq!(cs.set_time(0.0), STATUS_ERROR);
    assert_eq!(cs.enter_event_mode(), STATUS_ERROR);
    assert_eq!(cs.new_discrete_states(), Err(STATUS_ERROR));
}

#[test]
fn sensor_noise_is_refused_under_model_exchange_only() {
    let mut m = Plant::instantiate_model_exchange("me", true).unwrap();
    let s = m.initialize_with(|p| {
        p.set_real(Vr::NoiseSigma as u32, 1e-4);
    });
    assert_eq!(s, STATUS_ERROR);
    assert!(m.logged("noise_sigma = 0.0001"), "{:?}", m.messages());
    let mut cs = Plant::instantiate("cs", true).unwrap();
    assert_eq!(
        cs.initialize_with(|p| {
            p.set_real(Vr::NoiseSigma as u32, 1e-4);
        }),
        STATUS_OK
    );
}

/// RK4 on the ME derivatives with u held against the CS exact ZOH over the
/// same interval: the same system.
#[test]
fn integrated_derivatives_follow_the_co_simulation_step() {
    let (u, h_cs, stop): (f64, f64, f64) = (0.7, 1e-3, 0.4);
    let mut cs = Plant::instantiate("cs", false).unwrap();
    assert_eq!(cs.initialize(), STATUS_OK);
    let mut m = me(|_| {});
    assert_eq!(m.enter_continuous_time_mode(), STATUS_OK);
    assert_eq!(cs.set_real(Vr::U as u32, u), STATUS_OK);
    assert_eq!(m.set_real(Vr::U as u32, u), STATUS_OK);
    let mut x = m.continuous_states(NX).unwrap();
    assert_eq!(x, [0.0; NX]);
    let mut f = |t: f64, x: &[f64]| {
        assert_eq!(m.set_time(t), STATUS_OK);
        assert_eq!(m.set_continuous_states(x), STATUS_OK);
        m.derivatives(NX).unwrap()
    };
    let h: f64 = 1e-5;
    let n = (stop / h_cs) as usize;
    let sub = (h_cs / h).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 0..n {
        assert_eq!(cs.do_step(k as f64 * h_cs, h_cs), STATUS_OK);
        for j in 0..sub {
            let t = k as f64 * h_cs + j as f64 * h;
            let k1 = f(t, &x);
            let at = |x: &[f64], k: &[f64], c: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(x, k)| x + c * h * k).collect()
            };
            let k2 = f(t + h / 2.0, &at(&x, &k1, 0.5));
            let k3 = f(t + h / 2.0, &at(&x, &k2, 0.5));
            let k4 = f(t + h, &at(&x, &k3, 1.0));
            for i in 0..NX {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let states: Vec<f64> = [Vr::X1, Vr::X2, Vr::X3, Vr::X4]
            .iter()
            .map(|v| cs.get_real(*v as u32).unwrap())
            .collect();
        for (a, b) in states.iter().zip(&x) {
            worst = worst.max((a - b).abs());
        }
    }
    let y_cs = cs.get_real(Vr::Y as u32).unwrap();
    let y_me = read_y(&mut m, stop, &x);
    assert!(
        (y_me - y_cs).abs() < 1e-10 * y_cs.abs().max(1e-3),
        "{y_me} {y_cs}"
    );
    assert!(worst < 1e-10, "states differ by {worst}");
}

/// y through ME at `t` and state `x`; the derivative variables read as
/// fmi2GetDerivatives gives them.
fn read_y(m: &mut Plant, t: f64, x: &[f64]) -> f64 {
    assert_eq!(m.set_time(t), STATUS_OK);
    assert_eq!(m.set_continuous_states(x), STATUS_OK);
    let y = m.get_real(Vr::Y as u32).unwrap();
    let dx = m.get_real(Vr::DerX1 as u32).unwrap();
    assert_eq!(dx, m.derivatives(NX).unwrap()[0]);
    y
}
