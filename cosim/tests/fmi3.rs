//! The importer and master on an FMI 3.0 FMU built from C by gcc against the
//! standard's headers, alone and coupled with an FMI 2.0 one.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use cosim::experiment::{run_system, simulate_to, CsvRecorder, Experiment};
use cosim::fmi::{BaseType, Fmu, InstanceOptions};
use cosim::master::{Ordering, System, SystemSpec, Value};
use support::*;

#[test]
fn the_description_gives_each_variable_its_type() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy3_fmu(dir.path())).unwrap();
    let d = fmu.description();
    assert_eq!(d.fmi_version, "3.0");
    assert_eq!(d.guid, TOY3_TOKEN);
    assert_eq!(d.default_step, Some(0.01));
    let base = |n: &str| fmu.variable(n).unwrap().base;
    assert_eq!(base("y"), BaseType::Real);
    assert_eq!(base("steps"), BaseType::Integer);
    assert_eq!(base("positive"), BaseType::Boolean);
    assert_eq!(base("label"), BaseType::String);
    assert_eq!(base("mode"), BaseType::Enumeration);
    assert_eq!(fmu.variable("T").unwrap().unit.as_deref(), Some("s"));
    assert_eq!(
        fmu.variable("mode").unwrap().item_name(2),
        Some("integrator")
    );
    assert_eq!(fmu.variable("label").unwrap().start.as_deref(), Some("toy"));
    assert_eq!(d.units.len(), 1);
}

/// A type the importer does not exchange is refused with the variable and its type.
#[test]
fn a_type_not_exchanged_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy3_fmu(dir.path())).unwrap();
    let err = fmu.lookup("y32", "--record").unwrap_err().to_string();
    assert!(err.contains("'y32'") && err.contains("Float32"), "{err}");
    let spec = single(&fmu, &[], &["toy.y32"]);
    let err = System::new(&spec, 0.0, Some(1.0))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("'y32'") && err.contains("Float32"), "{err}");
}

/// Float64, Int32, Boolean, String and Enumeration values reach the FMU and come back.
#[test]
fn every_exchanged_type_reaches_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy3_fmu(dir.path())).unwrap();
    let (t_const, x0, u) = (0.5, 1.0, 2.0);
    let spec = single(
        &fmu,
        &[
            ("T", Value::Real(t_const)),
            ("x0", Value::Real(x0)),
            ("u", Value::Real(u)),
            ("offset", Value::Integer(-3)),
            ("label", Value::String("hello, FMI 3".to_owned())),
        ],
        &[
            "toy.y",
            "toy.steps",
            "toy.positive",
            "toy.label_length",
            "toy.mode",
        ],
    );
    let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
    let h = 0.01;
    for k in 0..100 {
        system.step(k as f64 * h, h).unwrap();
    }
    let value = |s: &System, n: &str| s.real(s.probe(n).unwrap());
    let exact = u + (x0 - u) * (-1.0f64 / t_const).exp() - 3.0;
    assert!((value(&system, "toy.y") - exact).abs() < 1e-12);
    assert_eq!(value(&system, "toy.steps"), 100.0);
    assert_eq!(value(&system, "toy.positive"), 0.0);
    assert_eq!(value(&system, "toy.label_length"), 12.0);
    assert_eq!(value(&system, "toy.mode"), 1.0);
    let instance = &mut system.instances_mut()[0];
    assert_eq!(instance.get_string(&[10]).unwrap(), ["hello, FMI 3"]);
    instance.set_boolean(&[9], &[1]).unwrap();
    let mut hold = [0];
    instance.get_boolean(&[9], &mut hold).unwrap();
    assert_eq!(hold, [1]);
    // More Booleans than the importer converts on the stack.
    instance.set_boolean(&[9; 10], &[0; 10]).unwrap();
    let mut many = [1; 10];
    instance.get_boolean(&[9; 10], &mut many).unwrap();
    assert_eq!(many, [0; 10]);

    // The enumeration travels as Int64, by item name or number.
    let spec = single(
        &fmu,
        &[
            ("mode", Value::String("integrator".to_owned())),
            ("u", Value::Real(2.0)),
        ],
        &["toy.y", "toy.mode"],
    );
    let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
    for k in 0..10 {
        system.step(k as f64 * 0.1, 0.1).unwrap();
    }
    assert_eq!(system.real(system.probe("toy.mode").unwrap()), 2.0);
    assert!((system.real(system.probe("toy.y").unwrap()) - 2.0).abs() < 1e-12);
    let spec = single(&fmu, &[("mode", Value::Integer(7))], &[]);
    let err = System::new(&spec, 0.0, Some(1.0))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("fmi3SetInt64") && err.contains("mode 7"),
        "{err}"
    );
}

/// `terminateSimulation` ends the run at the step that asked, and the last row
/// holds the values after that step (the Stair case of the Reference FMUs).
#[test]
fn terminate_simulation_ends_the_run_with_the_values_after_the_step() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy3_fmu(dir.path())).unwrap();
    let spec = single(&fmu, &[("stop_after", Value::Integer(10))], &["toy.steps"]);
    let exp = Experiment {
        start: 0.0,
        stop: 1.0,
        step: 0.05,
        ..Experiment::default()
    };
    let mut system = System::new(&spec, exp.start, Some(exp.stop)).unwrap();
    let variables = ["toy.steps".to_owned()];
    let mut recorder =
        Some(CsvRecorder::new(Vec::new(), &system, &variables, None, Vec::new()).unwrap());
    let summary = run_system(&mut system, &exp, &mut recorder).unwrap();
    assert_eq!(
        summary.steps, 9,
        "the step that ended the run is not counted"
    );
    let at = summary.terminated_by_fmu_at.unwrap();
    assert!((at - 0.5).abs() < 1e-12, "{at}");
    let csv = String::from_utf8(recorder.unwrap().into_inner().unwrap()).unwrap();
    let last = csv.lines().last().unwrap();
    assert_eq!(last, "0.5,10", "{csv}");
}

/// An FMI 2.0 and an FMI 3.0 instance step in one system: the FMI 2.0 lag drives
/// the FMI 3.0 integrator, y3(t) = integral of the lag's held output.
#[test]
fn fmi2_and_fmi3_instances_step_in_one_system() {
    let dir = tempfile::tempdir().unwrap();
    let fmu2 = Fmu::open(toy_fmu(dir.path())).unwrap();
    let fmu3 = Fmu::open(toy3_fmu(dir.path())).unwrap();
    let spec = SystemSpec {
        context: "test".to_owned(),
        instances: vec![
            toy_instance(
                &fmu2,
                "lag",
                &[("T", Value::Real(0.2)), ("u", Value::Real(1.0))],
            ),
            toy_instance(
                &fmu3,
                "sum",
                &[("mode", Value::String("integrator".to_owned()))],
            ),
        ],
        connections: vec![("lag.y".to_owned(), "sum.u".to_owned())],
        probes: vec!["lag.y".to_owned(), "sum.y".to_owned()],
        ordering: Ordering::Jacobi,
        options: InstanceOptions::default(),
    };
    let h = 0.01;
    let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
    let (mut lag, mut sum) = (0.0f64, 0.0f64);
    for k in 0..100 {
        system.step(k as f64 * h, h).unwrap();
        sum += lag * h;
        lag = 1.0 + (lag - 1.0) * (-h / 0.2f64).exp();
    }
    assert_eq!(system.real(system.probe("lag.y").unwrap()), lag);
    assert_eq!(system.real(system.probe("sum.y").unwrap()), sum);
    let summary = simulate_to::<std::io::Sink>(&spec, &Experiment::default(), &[], None).unwrap();
    assert_eq!(summary.steps, 10_000);
}
