//! The controller itself: realization, parameters, scheduling, limits, FMU state.
// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use beam::{paper, BeamSet};
use common::*;
use fmu_controller::{SchedulingQft, Vr, INFO, VARIABLES};
use fmu_export::{Kind, Model, Values};
use lti::Complex64;

/// `s²/w² + 2 ζ s/w + 1`, written out here rather than taken from lti.
fn quad(s: Complex64, w: f64, zeta: f64) -> Complex64 {
    s * s / (w * w) + s * (2.0 * zeta / w) + 1.0
}

/// Eq. (8)/(9) with the integrator, evaluated directly from the printed numbers.
fn eq_8_9(gain: f64, w: f64) -> Complex64 {
    let s = Complex64::new(0.0, w);
    gain * quad(s, 233.5, 0.189) * quad(s, 27.89, 0.1992)
        / (s * quad(s, 188.0, 0.3126) * quad(s, 3490.0, 0.6715))
}

#[test]
fn realization_matches_eq_8_and_9_at_the_design_frequencies() {
    let (model, _) = init_with(&[], Some(1.0), None).unwrap();
    let mut worst = 0.0f64;
    for &w in &paper::DESIGN_FREQUENCIES {
        for (faulty, gain) in [(false, 13.5), (true, 83.0)] {
            let got = model.controller_response(w, faulty).unwrap();
            let want = eq_8_9(gain, w);
            let rel = (got - want).norm() / want.norm();
            worst = worst.max(rel);
            assert!(
                rel < 1e-9,
                "w = {w}, faulty = {faulty}: {got} vs {want} ({rel:e})"
            );
        }
    }
    assert_eq!(paper::DESIGN_FREQUENCIES.len(), 17);
    // Without the integrator the response loses exactly the factor 1/(jw). (Its
    // sampled fault-free loop is unstable at 1e-4 s, so no envelope: margin 0.)
    let (plain, _) =
        init_with(&[(Vr::Integrator, 0.0), (Vr::Margin, 0.0)], Some(1.0), None).unwrap();
    for &w in &paper::DESIGN_FREQUENCIES {
        let got = plain.controller_response(w, false).unwrap();
        let want = eq_8_9(13.5, w) * Complex64::new(0.0, w);
        assert!((got - want).norm() / want.norm() < 1e-9, "w = {w}");
    }
    println!("worst relative error over 17 frequencies, G and Gf: {worst:e}");
}

#[test]
fn defaults_are_the_papers_and_the_table_is_well_formed() {
    fmu_export::description::check_table(VARIABLES).unwrap();
    assert_eq!(INFO.model_identifier, "SchedulingQFT");
    assert_eq!(INFO.model_name, "SchedulingQFT");
    let (model, values) = init_with(&[], Some(1.0), None).unwrap();
    let p = model.params().unwrap();
    assert_eq!(p.gain_nominal, paper::NOMINAL_GAIN);
    assert_eq!(p.gain_faulty, paper::FAULTY_GAIN);
    assert_eq!(p.zeros, paper::CONTROLLER_ZEROS);
    assert_eq!(p.poles, paper::CONTROLLER_POLES);
    assert_eq!(p.bd_pole, paper::BD_POLE);
    assert_eq!(p.disturbance_amplitude, paper::DISTURBANCE_AMPLITUDE);
    assert_eq!(p.disturbance_time, paper::DISTURBANCE_TIME);
    assert_eq!(p.plant_set, BeamSet::paper());
    assert!(p.integrator && p.u_max.is_none() && p.n_random == 128);
    // The detector's defaults are not the paper's (Eq. (3) as written is margin 1,
    // no floor, no filter) but the ones `harness detect-study` recommends.
    assert_eq!((p.margin, p.floor, p.residual_filter), (1.2, 5e-4, 5e-4));
    assert_eq!(p.mode, fmu_controller::Mode::Scheduling);
    assert_eq!(p.latch_mode, fmu_controller::LatchMode::Latch);
    // Outputs at the start time: nothing detected, G active, threshold = floor.
    assert_eq!(values.real(Vr::U as u32), 0.0);
    assert!(!values.boolean(Vr::FaultDetected as u32));
    assert_eq!(values.integer(Vr::ActiveController as u32), 0);
    assert_eq!(values.real(Vr::DetectionTime as u32), -1.0);
    assert_eq!(values.real(Vr::Threshold as u32), p.floor);
    // Enumerations number their items from 1.
    for v in VARIABLES {
        if let Kind::Enumeration { items, start, .. } = v.kind {
            assert!(start >= 1 && start as usize <= items.len(), "{}", v.name);
        }
    }
}

#[test]
fn invalid_parameters_fail_initialize_naming_the_parameter() {
    let nan = f64::NAN;
    let cases: &[(Vr, f64, &str)] = &[
        (Vr::GainNominal, -1.0, "gain_nominal = -1"),
        (Vr::GainFaulty, 0.0, "gain_faulty = 0"),
        (Vr::Zero1W, 0.0, "zero1_w = 0"),
        (Vr::Zero2Zeta, nan, "zero2_zeta = NaN"),
        (Vr::Pole1W, -188.0, "pole1_w = -188"),
        (Vr::Pole2Zeta, -0.1, "pole2_zeta = -0.1"),
        (Vr::PlantKMin, 0.9, "plant_k_min = 0.9 > plant_k_max = 0.8"),
        (
            Vr::PlantW2Max,
            100.0,
            "plant_w2_min = 121.6 > plant_w2_max = 100",
        ),
        (Vr::PlantW1Min, nan, "plant_w1_min = NaN"),
        (Vr::PlantKMin, 0.0, "plant_k_min = 0"),
        (Vr::PlantZeta3Min, -0.01, "plant_zeta3_min = -0.01"),
        (Vr::Mode, 4.0, "mode = 4"),
        (Vr::LatchMode, 0.0, "latch_mode = 0"),
        (Vr::ThresholdSource, 3.0, "threshold_source = 3"),
        (Vr::UMax, -1.0, "u_max = -1"),
        (Vr::UMax, nan, "u_max = NaN"),
        (Vr::NRandom, -3.0, "n_random = -3"),
        (Vr::Seed, -1.0, "seed = -1"),
        (Vr::BdPole, 0.0, "bd_pole = 0"),
        (Vr::DisturbanceTime, nan, "disturbance_time = NaN"),
        (
            Vr::DisturbanceAmplitude,
            f64::INFINITY,
            "disturbance_amplitude = inf",
        ),
        (Vr::Margin, nan, "margin = NaN"),
        (Vr::ThresholdFloor, -1e-3, "threshold_floor = -0.001"),
        (Vr::DwellTime, -1.0, "dwell_time = -1"),
        (Vr::EnvelopeStep, 0.0, "envelope_step = 0"),
        (Vr::EnvelopeSampling, -1e-4, "envelope_sampling = -0.0001"),
        (Vr::EnvelopeWindow, f64::INFINITY, "envelope_window = inf"),
        (Vr::EnvelopeHorizon, -1.0, "envelope_horizon = -1"),
        // A design that destabilizes the fault-free loop has no y_max.
        (Vr::GainNominal, 1e5, "gain_nominal"),
        // No resources folder given.
        (Vr::ThresholdSource, 2.0, "threshold_source = tabulated"),
    ];
    for &(vr, value, needle) in cases {
        match init_with(&[(vr, value)], Some(1.0), None) {
            Ok(_) => panic!("{:?} = {value} was accepted", vr),
            Err(msg) => assert!(msg.contains(needle), "{vr:?} = {value}: message \"{msg}\""),
        }
    }
    // Stepping an uninitialized model is an error, not a crash.
    let mut m = SchedulingQft::new();
    let mut v = Values::start(VARIABLES);
    assert!(m.do_step(&mut v, 0.0, H).is_err());
    // A non-finite input never reaches the model: the FMI layer refuses it,
    // naming the input, and the instance steps on with its last good value.
    use fmu_export::abi::{STATUS_ERROR, STATUS_OK};
    let mut d = fmu_export::testing::Driver::<SchedulingQft>::instantiate("nan", true).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert_eq!(d.set_real(Vr::Ym as u32, nan), STATUS_ERROR);
    assert!(d.logged("\"ym\" = NaN: an input must be finite"));
    assert_eq!(d.do_step(0.0, H), STATUS_OK);
    assert!(d.get_real(Vr::U as u32).unwrap().is_finite());
}

#[test]
fn bad_parameter_fails_exit_initialization_through_the_c_abi() {
    use fmu_export::abi::STATUS_OK;
    use fmu_export::testing::Driver;
    let mut d = Driver::<SchedulingQft>::instantiate("bad", true).unwrap();
    let status = d.initialize_with(|d| {
        d.set_real(Vr::Pole2Zeta as u32, -0.5);
    });
    assert_ne!(status, STATUS_OK);
    assert!(d.logged("pole2_zeta = -0.5"), "{:?}", d.messages());
}

#[test]
fn tabulated_threshold_is_read_from_resources() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("threshold.csv");
    std::fs::write(
        &path,
        "time,threshold\n# user envelope\n0, 0.01\n1, 0.03\n2, 0\n",
    )
    .unwrap();
    let tab = [
        (Vr::ThresholdSource, 2.0),
        (Vr::DisturbanceAmplitude, 0.0),
        (Vr::ThresholdFloor, 0.001),
        (Vr::Margin, 1.0),
    ];
    let (model, _) = init_with(&tab, Some(5.0), Some(dir.path().to_path_buf())).unwrap();
    assert!(model.envelope().is_none());
    for (t, want) in [
        (0.25, 0.015),
        (1.0, 0.03),
        (1.5, 0.015),
        (2.0, 0.001),
        (3.0, 0.001),
    ] {
        let got = model.threshold_at(t).unwrap();
        assert!((got - want).abs() < 1e-15, "t = {t}: {got} vs {want}");
    }
    // Margin scales the table like the computed envelope.
    let mut scaled = tab.to_vec();
    scaled.push((Vr::Margin, 2.0));
    let (model, _) = init_with(&scaled, Some(5.0), Some(dir.path().to_path_buf())).unwrap();
    assert!((model.threshold_at(1.0).unwrap() - 0.06).abs() < 1e-15);

    for (text, needle) in [
        ("0,0.01\n1,abc\n", "line 2"),
        ("0,0.01\n0,0.02\n", "does not increase"),
        ("0,0.01\n1,-0.02\n", "not negative"),
        ("0,0.01\n", "at least two rows"),
        ("0,0.01,5\n1,0\n", "expected two numbers"),
    ] {
        std::fs::write(&path, text).unwrap();
        let err = init_with(&tab, Some(5.0), Some(dir.path().to_path_buf())).unwrap_err();
        assert!(
            err.contains(needle) && err.contains("threshold_source"),
            "{text:?}: {err}"
        );
    }
    std::fs::remove_file(&path).unwrap();
    let err = init_with(&tab, Some(5.0), Some(dir.path().to_path_buf())).unwrap_err();
    assert!(err.contains("cannot read"), "{err}");
}

/// |du| over the step at the switch, max |du| before it, and u at the switch.
fn switch_step(h: f64) -> (f64, f64, f64) {
    let (mut model, mut values) = init_with(&[], Some(T_END), None).unwrap();
    let plant = BeamSet::paper().vertices()[0];
    let run = simulate(&mut model, &mut values, &plant, Fault::Fixed, h, 5.05);
    // The first row on Gf ends the switching step: u there is Gf's first.
    let i = run.active.iter().position(|&a| a == 1).unwrap();
    assert!(run.t[i] > 5.0 && run.t[i] < 5.01, "switch at {}", run.t[i]);
    let normal = run.u[..i]
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0f64, f64::max);
    ((run.u[i] - run.u[i - 1]).abs(), normal, run.u[i - 1])
}

#[test]
fn switching_is_bumpless() {
    let (jump, normal, u) = switch_step(H);
    // Scheduling the gain at the output instead would jump by u (gf/g - 1).
    let output_side = u.abs() * (83.0 / 13.5 - 1.0);
    println!(
        "h = {H}: |du| at the switch {jump:e}, largest |du| per step before it {normal:e}, \
         a gain at the output would jump {output_side:e}"
    );
    assert!(jump <= normal, "{jump} > {normal}");
    // The step's change is h-small and grows with |e| at the switch, i.e. with the
    // detection delay (1.3% of the output-side jump at the default detector).
    assert!(jump < 0.02 * output_side);
    // u is continuous: the change over the switching step is the input's effect
    // over one step, so it halves with the step; a jump would not.
    let (half, _, _) = switch_step(H / 2.0);
    println!("h = {}: |du| at the switch {half:e}", H / 2.0);
    assert!((0.35..0.65).contains(&(half / jump)), "{half} / {jump}");
}

#[test]
fn outputs_report_only_the_committed_decision() {
    let (mut model, mut values) = init_with(&[], Some(1.0), None).unwrap();
    // A large ym set after initialization is no decision yet.
    values.set(Vr::Ym as u32, 0.05);
    model.update_outputs(&mut values, 0.1);
    assert!(!values.boolean(Vr::FaultDetected as u32));
    assert_eq!(values.integer(Vr::ActiveController as u32), 0);
    assert_eq!(values.real(Vr::Residual as u32), 0.0);
    assert_eq!(values.real(Vr::DetectionTime as u32), -1.0);
    // A step decides on the ym it was given, and the outputs say so.
    values.set(Vr::Ym as u32, -0.05);
    model.do_step(&mut values, 0.1, H).unwrap();
    let decided = values.clone();
    assert!(values.boolean(Vr::FaultDetected as u32));
    assert_eq!(values.integer(Vr::ActiveController as u32), 1);
    assert_eq!(values.real(Vr::DetectionTime as u32), 0.1);
    assert!((values.real(Vr::Residual as u32) - 0.05).abs() < 1e-12);
    // Whatever ym is set before the next step, they keep reporting that decision.
    for ym in [0.0, 0.2] {
        values.set(Vr::Ym as u32, ym);
        model.update_outputs(&mut values, 0.1 + H);
        for vr in fmu_controller::DECISION_OUTPUTS {
            assert_eq!(values.0[vr as usize], decided.0[vr as usize], "vr {vr}");
        }
    }
}

#[test]
fn decision_outputs_are_declared_without_feedthrough() {
    use model_description::Causality;
    let md = fmu_export::model_description::<SchedulingQft>();
    let outputs = &md.model_structure.outputs;
    assert_eq!(outputs.len(), fmu_controller::DECISION_OUTPUTS.len() + 1);
    for o in outputs {
        let v = &md.model_variables[o.index as usize - 1];
        assert_eq!(v.causality, Causality::Output);
        if v.name == "u" {
            // u has feedthrough when integrator = false.
            assert_eq!(o.dependencies, None);
        } else {
            assert!(fmu_controller::DECISION_OUTPUTS.contains(&v.value_reference));
            assert_eq!(o.dependencies, Some(vec![]), "{}", v.name);
        }
    }
}

/// Open-loop drive: constant ym for `steps` steps from `t0`, returns the u values.
fn drive(
    model: &mut SchedulingQft,
    values: &mut Values,
    ym: f64,
    t0: f64,
    steps: usize,
) -> Vec<f64> {
    (0..steps)
        .map(|k| {
            let t = t0 + k as f64 * H;
            values.set(Vr::Ym as u32, ym);
            model.do_step(values, t, H).unwrap();
            // The model defers its outputs to the next read, as an instance would.
            model.update_outputs(values, t + H);
            values.real(Vr::U as u32)
        })
        .collect()
}

#[test]
fn actuator_limit_holds_and_anti_windup_releases_at_once() {
    let common = [(Vr::Mode, 1.0), (Vr::Margin, 0.0)];
    let mut limited = common.to_vec();
    limited.push((Vr::UMax, 0.5));
    let (mut lim, mut lv) = init_with(&limited, Some(5.0), None).unwrap();
    let (mut free, mut fv) = init_with(&common, Some(5.0), None).unwrap();
    // e = +0.1 for 2 s: the integrator drives u far beyond 0.5 V without the limit.
    let u_lim = drive(&mut lim, &mut lv, -0.1, 0.0, 20_000);
    let xi = lim.controller_state().unwrap()[0];
    assert!(
        (xi - 0.5).abs() <= H * 13.5 * 0.1 + 1e-12,
        "integrator at {xi}"
    );
    let u_free = drive(&mut free, &mut fv, -0.1, 0.0, 20_000);
    assert!(u_lim.iter().all(|u| u.abs() <= 0.5));
    assert!(*u_free.last().unwrap() > 2.0);
    assert_eq!(*u_lim.last().unwrap(), 0.5);
    // The error reverses: with anti-windup u leaves the limit at once, while the
    // wound-up integrator of the unlimited controller needs over a second to come
    // back below the limit.
    let back_lim = drive(&mut lim, &mut lv, 0.1, 2.0, 20_000);
    let back_free = drive(&mut free, &mut fv, 0.1, 2.0, 20_000);
    for ms in [0usize, 1, 10, 50, 100, 300, 1000, 1500, 1999] {
        println!(
            "{ms} ms after the reversal: limited {:.4} V, unlimited {:.4} V",
            back_lim[ms * 10],
            back_free[ms * 10]
        );
    }
    // A plain clamp of the wound-up controller would still be at +0.5 V a second later.
    let clamp_held = back_free.iter().rposition(|&u| u >= 0.5).unwrap();
    assert!(clamp_held as f64 * H > 1.0, "{clamp_held}");
    // With anti-windup u is off the limit 1 ms after the reversal.
    assert!(back_lim[10] < 0.45, "{}", back_lim[10]);
    // The integrator (the cascade's first state, its DC share of u) never winds
    // past the limit by more than one step's worth of input.
    let xi = lim.controller_state().unwrap()[0];
    assert!(xi.abs() <= 0.5 + H * 13.5 * 0.1 + 1e-12, "{xi}");
    // A limit that is never reached changes nothing, to the bit.
    let mut loose = common.to_vec();
    loose.push((Vr::UMax, 1e6));
    let (mut a, mut av) = init_with(&loose, Some(5.0), None).unwrap();
    let (mut b, mut bv) = init_with(&common, Some(5.0), None).unwrap();
    assert_eq!(
        drive(&mut a, &mut av, -0.1, 0.0, 2000),
        drive(&mut b, &mut bv, -0.1, 0.0, 2000)
    );
}

#[test]
fn fmu_state_round_trip_reproduces_the_run() {
    // The filter's memory is part of the state: a restored run that lost it
    // would compare a different residual.
    let overrides = [
        (Vr::LatchMode, 3.0),
        (Vr::DwellTime, 0.01),
        (Vr::ResidualFilter, 5e-4),
    ];
    let (mut model, mut values) = init_with(&overrides, Some(2.0), None).unwrap();
    drive(&mut model, &mut values, 0.02, 0.0, 100);
    drive(&mut model, &mut values, 0.0, 100.0 * H, 50);
    let saved = model.save_state();
    let saved_values = values.clone();
    let n = model.controller_state().unwrap().len();
    assert_eq!(saved.len(), n + fmu_controller::STATE_EXTRA);
    let t1 = 150.0 * H;
    let first = drive(&mut model, &mut values, 0.0, t1, 200);
    let (mut other, _) = init_with(&overrides, Some(2.0), None).unwrap();
    other.restore_state(&saved).unwrap();
    let mut v2 = saved_values;
    let second = drive(&mut other, &mut v2, 0.0, t1, 200);
    assert_eq!(first, second);
    assert_eq!(values, v2);
    assert!(other
        .restore_state(&saved[..n])
        .unwrap_err()
        .contains("expected"));
}

#[test]
fn model_description_is_valid_and_round_trips() {
    let md = fmu_export::model_description::<SchedulingQft>();
    md.validate_strict().unwrap();
    let xml = md.to_xml().unwrap();
    let back = model_description::ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back.model_variables.len(), VARIABLES.len());
    for name in ["Mode", "LatchMode", "ThresholdSource"] {
        assert!(back.simple_type(name).is_some(), "{name}");
    }
    for v in VARIABLES {
        let sv = back.variable(v.name).unwrap();
        assert_eq!(sv.value_reference, v.vr);
    }
    assert!(xml.contains("modelIdentifier=\"SchedulingQFT\""));
}

#[test]
fn documentation_describes_every_variable() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/documentation/index.html");
    let html = std::fs::read_to_string(path).unwrap();
    for v in VARIABLES {
        assert!(
            html.contains(v.name),
            "documentation/index.html does not mention {}",
            v.name
        );
        if let Kind::Enumeration { items, .. } = v.kind {
            for (item, _) in items {
                assert!(html.contains(item), "{} item {item}", v.name);
            }
        }
    }
}

/// Closes the loop through the FMI layer for `steps` steps of `H` (output
/// disturbance 0.1 from 0.5 s, fixed fault 0.5 from 5 s) and returns u at
/// every point: read alone (`all_outputs = false`: it needs no detector
/// evaluation when `D = 0`) or after every other output was read.
fn u_through_the_fmi_layer(integrator: bool, all_outputs: bool, steps: usize) -> Vec<u64> {
    use fmu_export::abi::STATUS_OK;
    use fmu_export::testing::Driver;
    let mut d = Driver::<SchedulingQft>::instantiate("lazy", true).unwrap();
    let status = d.initialize_with(|d| {
        d.set_boolean(Vr::Integrator as u32, integrator);
        if !integrator {
            // No envelope: the fault-free loop without the integrator is not
            // the paper's and need not be stable over the whole run.
            d.set_real(Vr::Margin as u32, 0.0);
        }
    });
    assert_eq!(status, STATUS_OK, "{:?}", d.messages());
    let mut beam = Beam::new(&BeamSet::paper().nominal(), H);
    let mut us = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * H;
        let f = Fault::Fixed.gain(t);
        let y = beam.output()
            + if t >= paper::DISTURBANCE_TIME - 1e-9 {
                paper::DISTURBANCE_AMPLITUDE
            } else {
                0.0
            };
        assert_eq!(d.set_real(Vr::Ym as u32, f * y), STATUS_OK, "k = {k}");
        if all_outputs {
            d.get_real(Vr::Threshold as u32).unwrap();
            d.get_boolean(Vr::FaultDetected as u32).unwrap();
        }
        let u = d.get_real(Vr::U as u32).unwrap();
        us.push(u.to_bits());
        beam.step(f * u);
        assert_eq!(d.do_step(t, H), STATUS_OK);
    }
    us
}

#[test]
fn u_read_alone_is_the_u_of_a_full_update() {
    // Past the disturbance, the detection and the switch (7 s); without the
    // integrator (then u may depend on ym) past the disturbance.
    for (integrator, steps) in [(true, 70_000), (false, 5_600)] {
        let alone = u_through_the_fmi_layer(integrator, false, steps);
        let full = u_through_the_fmi_layer(integrator, true, steps);
        assert_eq!(alone, full, "integrator = {integrator}");
        assert!(
            alone.iter().any(|&u| f64::from_bits(u).abs() > 1e-3),
            "the loop did act"
        );
    }
}

#[test]
fn a_step_longer_than_the_envelopes_sampling_is_refused_at_the_next_decision() {
    let (mut model, mut values) = init_with(&[], Some(1.0), None).unwrap();
    // Steps up to envelope_sampling (1e-4 s) are the loop the envelope bounds or
    // finer; the decision after a longer step is refused, naming both.
    model.do_step(&mut values, 0.0, H).unwrap();
    model.do_step(&mut values, H, H / 2.0).unwrap();
    model.do_step(&mut values, 1.5 * H, 1e-3).unwrap();
    let err = model.do_step(&mut values, 1.5 * H + 1e-3, H).unwrap_err();
    assert!(
        err.contains("communication step 0.001 s") && err.contains("envelope_sampling = 0.0001"),
        "{err}"
    );
    // A last long step decides nothing, so it is not refused.
    let (mut model, mut values) = init_with(&[], Some(1.0), None).unwrap();
    model.do_step(&mut values, 0.0, H).unwrap();
    model.do_step(&mut values, H, 0.5).unwrap();
    // Without a sampled envelope nothing says which step is right.
    for overrides in [[(Vr::EnvelopeSampling, 0.0)], [(Vr::Margin, 0.0)]] {
        let (mut model, mut values) = init_with(&overrides, Some(1.0), None).unwrap();
        for k in 0..3 {
            model.do_step(&mut values, k as f64 * 1e-3, 1e-3).unwrap();
        }
    }
    // Through the C ABI the importer's logger gets the reason.
    use fmu_export::abi::{STATUS_ERROR, STATUS_OK};
    let mut d = fmu_export::testing::Driver::<SchedulingQft>::instantiate("coarse", true).unwrap();
    assert_eq!(d.initialize(), STATUS_OK);
    assert_eq!(d.do_step(0.0, 1e-3), STATUS_OK);
    assert_eq!(d.do_step(1e-3, 1e-3), STATUS_ERROR);
    assert!(
        d.logged("is longer than envelope_sampling"),
        "{:?}",
        d.messages()
    );
}

/// Without the integrator G and Gf are biproper: their high-frequency gain acts
/// through the loop's one step of delay on the feedthrough path (a master reads
/// u before it sets that point's ym), and the sampled fault-free loop is unstable
/// at every useful gain and step: initialization says so.
#[test]
fn integrator_off_is_refused_at_every_useful_gain_and_step() {
    // The 128 vertex plants decide stability (no random ones: a short step
    // costs many substeps).
    let off = |extra: &[(Vr, f64)]| {
        let mut o = vec![(Vr::Integrator, 0.0), (Vr::NRandom, 0.0)];
        o.extend_from_slice(extra);
        match init_with(&o, Some(1.0), None) {
            Ok(_) => panic!("{extra:?} accepted"),
            Err(e) => e,
        }
    };
    let err = off(&[]);
    assert!(err.contains("sampled every 0.0001 s is unstable"), "{err}");
    // gain 2 passed a check without the delay, and the loop then diverged
    // (docs/reading.md#integrator); gain 0.01 barely controls at all.
    for g in [2.0, 0.1, 0.01] {
        let err = off(&[(Vr::GainNominal, g)]);
        assert!(err.contains("is unstable (spectral radius"), "{g}: {err}");
    }
    for h in [2e-5, 1e-5] {
        let err = off(&[(Vr::EnvelopeSampling, h)]);
        assert!(
            err.contains(&format!("sampled every {h} s is unstable")),
            "{err}"
        );
    }
    // Without an envelope (margin 0) nothing is checked: the continuous loop is
    // stable, the co-simulated one is not.
    let mut o = vec![(Vr::Integrator, 0.0), (Vr::Margin, 0.0)];
    assert!(init_with(&o, Some(1.0), None).is_ok());
    o.push((Vr::EnvelopeSampling, 0.0));
    o[1] = (Vr::Margin, 1.2);
    assert!(init_with(&o, Some(1.0), None).is_ok());
}
