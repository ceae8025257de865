//! PiezoBeam through its C ABI: exactness against an independent modal solution
//! of Eq. (5), call-order and argument checks, FMU state.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use beam::BeamParams;
use fmu_export::abi::{STATUS_ERROR, STATUS_OK};
use fmu_export::testing::Driver;
use fmu_plant::{fault_mode, PiezoBeam, Vr};
use num_complex::Complex64;

type Plant = Driver<PiezoBeam>;

/// Step response of Eq. (5) from its poles and residues (partial fractions),
/// independent of the state-space realization and matrix exponential:
/// y(t) = P(0) + sum_i r_i exp(p_i t) / p_i, r_i = k N(p_i) / D'(p_i).
struct ModalStep {
    dc: f64,
    terms: Vec<(Complex64, Complex64)>,
}

impl ModalStep {
    fn new(p: &BeamParams) -> Self {
        let quad = |s: Complex64, w: f64, z: f64| s * s / (w * w) + s * (2.0 * z / w) + 1.0;
        let dquad = |s: Complex64, w: f64, z: f64| s * (2.0 / (w * w)) + 2.0 * z / w;
        let roots = |w: f64, z: f64| {
            let wd = w * (1.0 - z * z).sqrt();
            [Complex64::new(-z * w, wd), Complex64::new(-z * w, -wd)]
        };
        let mut terms = Vec::new();
        for pole in roots(p.w1, p.z1) {
            let r =
                p.k * quad(pole, p.w3, p.z3) / (dquad(pole, p.w1, p.z1) * quad(pole, p.w2, p.z2));
            terms.push((pole, r / pole));
        }
        for pole in roots(p.w2, p.z2) {
            let r =
                p.k * quad(pole, p.w3, p.z3) / (dquad(pole, p.w2, p.z2) * quad(pole, p.w1, p.z1));
            terms.push((pole, r / pole));
        }
        ModalStep { dc: p.k, terms }
    }

    fn at(&self, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        self.dc
            + self
                .terms
                .iter()
                .map(|(p, c)| (c * (p * t).exp()).re)
                .sum::<f64>()
    }
}

fn set_params(plant: &mut Plant, p: &BeamParams) {
    for (vr, v) in [
        (Vr::K as u32, p.k),
        (Vr::W1 as u32, p.w1),
        (Vr::W2 as u32, p.w2),
        (Vr::W3 as u32, p.w3),
        (Vr::Z1 as u32, p.z1),
        (Vr::Z2 as u32, p.z2),
        (Vr::Z3 as u32, p.z3),
    ] {
        assert_eq!(plant.set_real(vr, v), STATUS_OK);
    }
}

fn parameter_points() -> Vec<BeamParams> {
    let set = beam::BeamSet::paper();
    let mut points = vec![set.nominal()];
    points.push(set.vertices()[0]);
    points.push(set.vertices()[127]);
    points.extend(set.sample(11, 2));
    points
}

/// Input steps applied at communication points: (time, new value).
const U_STEPS: [(f64, f64); 3] = [(0.0, 1.0), (0.3, -0.5), (0.7, 2.0)];

#[test]
fn open_loop_matches_modal_solution_at_every_step_size() {
    for p in parameter_points() {
        let modal = ModalStep::new(&p);
        for h in [1e-4f64, 1e-3, 1e-2] {
            let mut plant = Plant::instantiate("beam", false).unwrap();
            assert_eq!(plant.initialize_with(|d| set_params(d, &p)), STATUS_OK);
            let n = (6.0 / h).round() as usize;
            let change: Vec<(usize, f64)> = U_STEPS
                .iter()
                .map(|&(t, v)| ((t / h).round() as usize, v))
                .collect();
            let mut u = 0.0;
            let (mut worst, mut scale) = (0.0f64, 0.0f64);
            for k in 0..n {
                if let Some(&(_, v)) = change.iter().find(|(kc, _)| *kc == k) {
                    u = v;
                    assert_eq!(plant.set_real(Vr::U as u32, u), STATUS_OK);
                }
                assert_eq!(plant.do_step(k as f64 * h, h), STATUS_OK);
                let t = (k + 1) as f64 * h;
                // Reference: superposed input steps, the applied input halved
                // from the fixed fault at 5 s, the 0.1 disturbance from 0.5 s.
                let mut y = 0.0;
                let mut previous = 0.0;
                for &(tc, v) in &U_STEPS {
                    y += (v - previous) * modal.at(t - tc);
                    previous = v;
                }
                y += (0.5 - 1.0) * 2.0 * modal.at(t - 5.0);
                y += if t >= 0.5 - 1e-12 { 0.1 } else { 0.0 };
                let ks = if t >= 5.0 - 1e-12 { 0.5 } else { 1.0 };
                let got_y = plant.get_real(Vr::Y as u32).unwrap();
                let got_ym = plant.get_real(Vr::Ym as u32).unwrap();
                worst = worst.max((got_y - y).abs()).max((got_ym - ks * y).abs());
                scale = scale.max(y.abs());
            }
            assert!(u == 2.0);
            assert!(
                worst <= 1e-9 * scale,
                "h = {h}, {p:?}: max error {worst:e} against max |y| {scale}"
            );
        }
    }
}

#[test]
fn fault_outputs_follow_the_ramp() {
    let mut plant = Plant::instantiate("beam", false).unwrap();
    let status = plant.initialize_with(|d| {
        d.set_integer(Vr::FaultMode as u32, fault_mode::RAMP);
        d.set_real(Vr::KaStart as u32, 0.6);
        d.set_real(Vr::KsStart as u32, 0.6);
    });
    assert_eq!(status, STATUS_OK);
    assert_eq!(plant.set_real(Vr::U as u32, 3.0), STATUS_OK);
    let h = 1e-3;
    for k in 0..7000 {
        plant.do_step(k as f64 * h, h);
        let t = (k + 1) as f64 * h;
        let expected = if t < 5.0 - 1e-9 {
            1.0
        } else if t < 6.0 {
            0.6 - 0.1 * (t - 5.0)
        } else {
            0.5
        };
        let ka = plant.get_real(Vr::Ka as u32).unwrap();
        assert!(
            (ka - expected).abs() < 1e-12,
            "t = {t}: ka = {ka}, expected {expected}"
        );
        assert_eq!(plant.get_real(Vr::Ks as u32).unwrap(), ka);
        assert!((plant.get_real(Vr::UApplied as u32).unwrap() - 3.0 * ka).abs() < 1e-12);
    }
}

#[test]
fn external_inputs_feed_through_before_the_next_step() {
    let mut plant = Plant::instantiate("beam", false).unwrap();
    assert_eq!(plant.initialize(), STATUS_OK);
    assert_eq!(plant.get_real(Vr::Y as u32).unwrap(), 0.0);
    assert_eq!(plant.set_real(Vr::D as u32, 0.25), STATUS_OK);
    assert_eq!(plant.set_real(Vr::KsExt as u32, 0.5), STATUS_OK);
    assert_eq!(plant.get_real(Vr::Y as u32).unwrap(), 0.25);
    assert_eq!(plant.get_real(Vr::Ym as u32).unwrap(), 0.125);
}

#[test]
fn call_order_and_argument_errors_are_reported_and_survivable() {
    let mut plant = Plant::instantiate("beam", true).unwrap();
    // doStep before initialization.
    assert_eq!(plant.do_step(0.0, 1e-4), STATUS_ERROR);
    assert!(plant.logged("fmi2DoStep: not allowed in state Instantiated"));
    assert_eq!(plant.initialize(), STATUS_OK);
    // Unknown value reference, wrong type.
    assert_eq!(plant.set_real(999, 1.0), STATUS_ERROR);
    assert!(plant.logged("unknown value reference 999"));
    assert_eq!(plant.set_integer(Vr::U as u32, 1), STATUS_ERROR);
    assert!(plant.logged("\"u\", a Real variable, not Integer"));
    // NaN and infinite inputs.
    assert_eq!(plant.set_real(Vr::U as u32, f64::NAN), STATUS_ERROR);
    assert!(plant.logged("\"u\" = NaN: an input must be finite"));
    assert_eq!(plant.set_real(Vr::D as u32, f64::INFINITY), STATUS_ERROR);
    // A fixed parameter after initialization.
    assert_eq!(plant.set_real(Vr::K as u32, 0.3), STATUS_ERROR);
    assert!(plant.logged("cannot set \"k\""));
    // Null pointers.
    let status = unsafe {
        fmu_export::abi::get_real::<PiezoBeam>(plant.c, std::ptr::null(), 1, std::ptr::null_mut())
    };
    assert_eq!(status, STATUS_ERROR);
    assert!(plant.logged("null"));
    // Wrong communication point, non-positive step.
    assert_eq!(plant.do_step(0.5, 1e-4), STATUS_ERROR);
    assert!(plant.logged("does not match"));
    assert_eq!(plant.do_step(0.0, 0.0), STATUS_ERROR);
    assert_eq!(plant.do_step(0.0, -1e-3), STATUS_ERROR);
    // Still usable.
    assert_eq!(plant.set_real(Vr::U as u32, 1.0), STATUS_OK);
    assert_eq!(plant.do_step(0.0, 1e-3), STATUS_OK);
    assert!(plant.get_real(Vr::Y as u32).unwrap() > 0.0);
    // Null instance.
    let status =
        unsafe { fmu_export::abi::do_step::<PiezoBeam>(std::ptr::null_mut(), 0.0, 1.0, 0) };
    assert_eq!(status, STATUS_ERROR);
}

#[test]
fn wrong_guid_is_refused() {
    let guid: &'static str = Box::leak(fmu_export::guid::<PiezoBeam>().into_boxed_str());
    assert!(Driver::<PiezoBeam>::instantiate_with("beam", guid, "{not-the-guid}", false).is_none());
}

/// Every Real parameter at its invalid edges: NaN and infinity for all; zero,
/// negative and absurdly large where the physics forbids them.
#[test]
fn every_parameter_is_checked_at_its_invalid_edges() {
    use fmu_export::{Causality, Kind};
    let positive = ["k", "w1", "w2", "w3"];
    let non_negative = [
        "z1",
        "z2",
        "z3",
        "ka_start",
        "ka_end",
        "ks_start",
        "ks_end",
        "noise_sigma",
    ];
    let mut checked = 0;
    for var in fmu_plant::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let mut bad: Vec<f64> = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        if positive.contains(&var.name) {
            bad.extend([0.0, -1.0, -1e300]);
        }
        if non_negative.contains(&var.name) {
            bad.extend([-1e-9, -1e300]);
        }
        // Any integer is a valid noise seed.
        if var.name == "noise_seed" {
            continue;
        }
        for value in bad {
            let mut plant = Plant::instantiate("beam", false).unwrap();
            let mut set_status = STATUS_OK;
            let status = plant.initialize_with(|d| {
                set_status = match var.kind {
                    Kind::Real { .. } => d.set_real(var.vr, value),
                    _ => d.set_integer(var.vr, if value.is_nan() { 0 } else { -7 }),
                };
            });
            // Refused when set (enumerations) or at initialization (the rest).
            assert!(
                set_status == STATUS_ERROR || status == STATUS_ERROR,
                "{} = {value} was accepted",
                var.name
            );
            assert!(
                plant.logged(&format!("{} = ", var.name))
                    || plant.logged(&format!("\"{}\"", var.name)),
                "{} = {value}: {:?}",
                var.name,
                plant.messages()
            );
            checked += 1;
        }
    }
    assert!(checked >= 55, "{checked} cases");
}

#[test]
fn bad_parameters_fail_initialization_with_their_name() {
    let cases: [(u32, f64, &str); 4] = [
        (Vr::K as u32, 0.0, "k = 0"),
        (Vr::W2 as u32, -3.0, "w2 = -3"),
        (Vr::Z1 as u32, f64::NAN, "z1 = NaN"),
        (Vr::NoiseSigma as u32, -1.0, "noise_sigma = -1"),
    ];
    for (vr, value, needle) in cases {
        let mut plant = Plant::instantiate("beam", false).unwrap();
        let status = plant.initialize_with(|d| {
            d.set_real(vr, value);
        });
        assert_eq!(status, STATUS_ERROR, "{needle}");
        assert!(plant.logged(needle), "{needle}: {:?}", plant.messages());
    }
    let mut plant = Plant::instantiate("beam", false).unwrap();
    let status = plant.initialize_with(|d| {
        d.set_integer(Vr::FaultMode as u32, fault_mode::RAMP);
        d.set_real(Vr::FaultEnd as u32, 4.0);
    });
    assert_eq!(status, STATUS_ERROR);
    assert!(plant.logged("fault_end = 4"));
}

fn run(plant: &mut Plant, from: usize, steps: usize, h: f64) -> Vec<f64> {
    (from..from + steps)
        .map(|k| {
            plant.set_real(Vr::U as u32, (k as f64 * 0.37).sin());
            assert_eq!(plant.do_step(k as f64 * h, h), STATUS_OK);
            plant.get_real(Vr::Ym as u32).unwrap()
        })
        .collect()
}

#[test]
fn fmu_state_restores_bitwise_and_serializes() {
    let h = 1e-3;
    let mut plant = Plant::instantiate("beam", false).unwrap();
    let status = plant.initialize_with(|d| {
        d.set_real(Vr::NoiseSigma as u32, 1e-3);
    });
    assert_eq!(status, STATUS_OK);
    run(&mut plant, 0, 4000, h);
    let state = plant.get_state().unwrap();
    let first = run(&mut plant, 4000, 2000, h);
    assert_eq!(plant.set_state(state), STATUS_OK);
    let again = run(&mut plant, 4000, 2000, h);
    assert_eq!(first, again);

    let bytes = plant.serialize(state).unwrap();
    let mut other = Plant::instantiate("other", false).unwrap();
    let restored = other.deserialize(&bytes).unwrap();
    assert_eq!(other.set_state(restored), STATUS_OK);
    assert_eq!(run(&mut other, 4000, 2000, h), first);

    // Truncated or foreign bytes and freed states are refused.
    assert!(other.deserialize(&bytes[..bytes.len() / 2]).is_err());
    assert!(other.deserialize(&[7u8; 64]).is_err());
    assert_eq!(plant.free_state(state), STATUS_OK);
    assert_eq!(plant.set_state(state), STATUS_ERROR);
    assert_eq!(other.set_state(state), STATUS_ERROR);
}

#[test]
fn reset_returns_to_instantiated() {
    let mut plant = Plant::instantiate("beam", false).unwrap();
    assert_eq!(plant.initialize(), STATUS_OK);
    run(&mut plant, 0, 100, 1e-3);
    assert_eq!(plant.reset(), STATUS_OK);
    assert_eq!(plant.initialize(), STATUS_OK);
    assert_eq!(plant.get_real(Vr::Y as u32).unwrap(), 0.0);
    assert_eq!(plant.terminate(), STATUS_OK);
    assert_eq!(plant.do_step(0.0, 1e-3), STATUS_ERROR);
}
