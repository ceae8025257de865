//! The importer and master on FMUs built from C by gcc (a third-party toolchain),
//! checked against closed-form solutions.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use cosim::experiment::{simulate_to, Experiment};
use cosim::fmi::v2::{Functions, Lenient, Strict};
use cosim::fmi::{Fmu, InstanceOptions, StepOutcome};
use cosim::master::{Ordering, System, SystemSpec, Value};
use support::*;

/// y(t) = u + (x0 - u) exp(-t / T) for a constant input: the FMU's exact
/// zero-order hold makes every sample exact up to rounding (a few ulp per step).
#[test]
fn lag_fmu_matches_the_analytic_solution() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let (t_const, x0, u) = (0.5, 1.0, 2.0);
    let spec = single(
        &fmu,
        &[
            ("T", Value::Real(t_const)),
            ("x0", Value::Real(x0)),
            ("u", Value::Real(u)),
        ],
        &["toy.y"],
    );
    let exp = Experiment {
        start: 0.0,
        stop: 2.0,
        step: 0.01,
        output_interval: Some(0.05),
        ..Experiment::default()
    };
    let csv_path = dir.path().join("lag.csv");
    let out = std::fs::File::create(&csv_path).unwrap();
    let summary = simulate_to(&spec, &exp, &["toy.y".to_owned()], Some(out)).unwrap();
    assert_eq!(summary.steps, 200);
    let (header, rows) = read_csv(&csv_path);
    assert_eq!(header, ["time", "toy.y"]);
    assert_eq!(rows.len(), 41, "t = 0, 0.05, ..., 2");
    for row in &rows {
        let exact = u + (x0 - u) * (-row[0] / t_const).exp();
        assert!(
            (row[1] - exact).abs() < 1e-12,
            "t = {}: {} vs {exact}",
            row[0],
            row[1]
        );
    }
    assert!((rows[40][0] - 2.0).abs() < 1e-12);
}

/// Clock (y = t) feeding an integrator with held input (x+ = x + u h).
/// Gauss-Seidel, clock first: the integrator sees t_{k+1}, so x_N = h^2 N (N+1) / 2.
/// Jacobi: it sees t_k, one step late, so x_N = h^2 N (N-1) / 2; the difference is
/// N h^2 = T h.
#[test]
fn gauss_seidel_and_jacobi_differ_by_one_step_of_delay() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let h = 0.01;
    let n = 100u64;
    let run = |ordering: Ordering| {
        let spec = SystemSpec {
            context: "test".to_owned(),
            instances: vec![
                toy_instance(&fmu, "clock", &[("kind", Value::Integer(2))]),
                toy_instance(&fmu, "integrator", &[("kind", Value::Integer(3))]),
            ],
            connections: vec![("clock.y".to_owned(), "integrator.u".to_owned())],
            probes: vec!["integrator.y".to_owned()],
            ordering,
            options: InstanceOptions::default(),
        };
        let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
        let probe = system.probe("integrator.y").unwrap();
        let mut trace = vec![system.real(probe)];
        for k in 0..n {
            assert_eq!(
                system.step(k as f64 * h, h).unwrap(),
                StepOutcome::Completed
            );
            trace.push(system.real(probe));
        }
        trace
    };
    let gs = run(Ordering::GaussSeidel);
    let jacobi = run(Ordering::Jacobi);
    for k in 0..=n as usize {
        let kf = k as f64;
        let expect_gs = h * h * kf * (kf + 1.0) / 2.0;
        let expect_j = h * h * kf * (kf - 1.0).max(0.0) / 2.0;
        assert!(
            (gs[k] - expect_gs).abs() < 1e-12,
            "GS k={k}: {} vs {expect_gs}",
            gs[k]
        );
        assert!(
            (jacobi[k] - expect_j).abs() < 1e-12,
            "Jacobi k={k}: {} vs {expect_j}",
            jacobi[k]
        );
    }
    assert!((gs[100] - jacobi[100] - 1.0 * h).abs() < 1e-12);
}

/// An FMU returning fmi2Error at step k: the error names the call, the status, the
/// time and carries the FMU's own (formatted) log message; the CSV keeps the rows
/// written before.
#[test]
fn error_at_step_k_is_reported_with_the_fmu_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let spec = single(
        &fmu,
        &[
            ("fail_at_step", Value::Integer(37)),
            ("u", Value::Real(1.0)),
        ],
        &["toy.y"],
    );
    let exp = Experiment {
        start: 0.0,
        stop: 1.0,
        step: 0.01,
        ..Experiment::default()
    };
    let csv_path = dir.path().join("partial.csv");
    let out = std::fs::File::create(&csv_path).unwrap();
    let err = simulate_to(&spec, &exp, &["toy.y".to_owned()], Some(out)).unwrap_err();
    let text = err.to_string();
    for needle in [
        "fmi2DoStep",
        "fmi2Error",
        "injected failure at step 37 (t = 0.37)",
        "instance 'toy'",
        "t = 0.37",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in: {text}");
    }
    let (_, rows) = read_csv(&csv_path);
    assert_eq!(
        rows.len(),
        38,
        "t = 0 .. 0.37 were written before the failure"
    );
    assert!((rows[37][0] - 0.37).abs() < 1e-12);
}

#[test]
fn fatal_error_is_reported_and_the_instance_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let spec = single(&fmu, &[("fatal_at_step", Value::Integer(3))], &["toy.y"]);
    let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
    for k in 0..3 {
        system.step(k as f64 * 0.1, 0.1).unwrap();
    }
    let err = system.step(0.3, 0.1).unwrap_err().to_string();
    assert!(
        err.contains("fmi2Fatal") && err.contains("injected fatal error at step 3"),
        "{err}"
    );
    assert_eq!(system.instances()[0].state(), cosim::fmi::State::Fatal);
}

/// fmi2Discard with fmi2Terminated = true ends the run at the last successful time.
#[test]
fn discard_with_terminate_ends_the_run_early() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let spec = single(&fmu, &[("discard_at_step", Value::Integer(10))], &["toy.y"]);
    let exp = Experiment {
        start: 0.0,
        stop: 1.0,
        step: 0.05,
        ..Experiment::default()
    };
    let summary = simulate_to::<std::io::Sink>(&spec, &exp, &[], None).unwrap();
    assert_eq!(summary.steps, 10);
    let at = summary.terminated_by_fmu_at.unwrap();
    assert!((at - 0.5).abs() < 1e-12, "{at}");
}

/// One binary, many instances: instances are independent and the binary is
/// loaded once (instances of one `Fmu` share it).
#[test]
fn many_instances_from_one_binary_are_independent() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let results: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = (1..=4)
            .map(|i| {
                let fmu = fmu.clone();
                s.spawn(move || {
                    let spec = single(&fmu, &[("u", Value::Real(f64::from(i)))], &["toy.y"]);
                    let mut system = System::new(&spec, 0.0, Some(1.0)).unwrap();
                    for k in 0..100 {
                        system.step(k as f64 * 0.01, 0.01).unwrap();
                    }
                    system.real(system.probe("toy.y").unwrap())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, y) in results.iter().enumerate() {
        let u = (i + 1) as f64;
        let exact = u * (1.0 - (-1.0f64).exp());
        assert!((y - exact).abs() < 1e-12, "{y} vs {exact}");
    }
    assert!(fmu.resources_uri().starts_with("file:///"));
    assert!(fmu.resources_uri().ends_with("/resources/"));
}

/// An unpacked folder works like the archive.
#[test]
fn unpacked_folder_opens_like_the_archive() {
    let dir = tempfile::tempdir().unwrap();
    let folder = toy_folder(
        &dir.path().join("unpacked"),
        &toy_description(TOY_GUID),
        &[],
    );
    let fmu = Fmu::open(&folder).unwrap();
    assert_eq!(fmu.model_identifier(), "Toy");
    assert_eq!(fmu.root(), folder.as_path());
    assert_eq!(fmu.variable("steps").unwrap().vr, 10);
}

/// A step schedule (0.02 s, then 0.005 s from t = 0.5) and a shortened last step:
/// the exact zero-order hold is exact for any step, so every sample matches.
#[test]
fn variable_step_schedule_hits_the_output_points() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(toy_fmu(dir.path())).unwrap();
    let spec = single(
        &fmu,
        &[("T", Value::Real(0.3)), ("u", Value::Real(1.0))],
        &["toy.y", "toy.steps"],
    );
    let exp = Experiment {
        start: 0.0,
        stop: 1.013,
        step: 0.02,
        step_schedule: vec![(0.5, 0.005)],
        variable_step: true,
        output_interval: Some(0.1),
        ..Experiment::default()
    };
    let csv_path = dir.path().join("var.csv");
    let out = std::fs::File::create(&csv_path).unwrap();
    let names = ["toy.y".to_owned(), "toy.steps".to_owned()];
    let summary = simulate_to(&spec, &exp, &names, Some(out)).unwrap();
    // 25 steps of 0.02 to 0.5, then 102 of 0.005 and a last one of 0.003 to 1.013.
    assert_eq!(summary.steps, 25 + 103);
    assert!((summary.end_time - 1.013).abs() < 1e-15);
    let (_, rows) = read_csv(&csv_path);
    assert_eq!(rows.len(), 12, "0, 0.1, ..., 1.0 and the stop time");
    assert!((rows[11][0] - 1.013).abs() < 1e-15);
    assert_eq!(rows[11][2], 128.0, "step counter");
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    for (i, t) in times.iter().take(11).enumerate() {
        assert!((t - 0.1 * i as f64).abs() < 1e-9, "output point {i} at {t}");
    }
    for row in &rows {
        let exact = 1.0 - (-row[0] / 0.3).exp();
        assert!((row[1] - exact).abs() < 1e-12, "{row:?}");
    }
}

/// A lenient table needs the functions the importer calls and keeps the others
/// optional; a strict one needs all of them. Either names every one missing.
#[test]
fn function_table_requires_what_its_requirement_says() {
    let dir = tempfile::tempdir().unwrap();
    let missing = |e: cosim::Error| match e {
        cosim::Error::MissingSymbols { symbols, .. } => symbols,
        other => panic!("{other}"),
    };
    let full = compile_toy(&dir.path().join("full/Toy.so"), &[]);
    assert!(Functions::<Strict>::load(&full).is_ok());
    let lenient = Functions::<Lenient>::load(&full).unwrap();
    assert!(lenient.get_string_status.is_some());

    let no_string_status = compile_toy(
        &dir.path().join("no_string_status/Toy.so"),
        &["-DOMIT_STRING_STATUS"],
    );
    let lenient = Functions::<Lenient>::load(&no_string_status).unwrap();
    assert!(lenient.get_string_status.is_none());
    let strict = Functions::<Strict>::load(&no_string_status).err().unwrap();
    assert_eq!(missing(strict), ["fmi2GetStringStatus"]);

    let neither = compile_toy(
        &dir.path().join("neither/Toy.so"),
        &["-DOMIT_STRING_STATUS", "-DOMIT_DOSTEP"],
    );
    let lenient = Functions::<Lenient>::load(&neither).err().unwrap();
    assert_eq!(missing(lenient), ["fmi2DoStep"]);
    let strict = Functions::<Strict>::load(&neither).err().unwrap();
    assert_eq!(missing(strict), ["fmi2DoStep", "fmi2GetStringStatus"]);
}
