//! `harness simulate` on an FMU built from C by gcc (a third-party toolchain).
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use support::*;

/// y(t) = u + (x0 - u) exp(-t / T) through `harness simulate`, with fmusim's option
/// names.
#[test]
fn simulate_command_runs_a_third_party_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy_fmu(dir.path());
    let csv_path = dir.path().join("out.csv");
    let (code, stdout, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--start-time",
        "0",
        "--stop-time",
        "1",
        "--step-size",
        "0.001",
        "--output-interval",
        "0.1",
        "--start-value",
        "T=0.25",
        "--start-value",
        "u=-1",
        "--output-file",
        csv_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "stdout: {stdout}\nstderr: {stderr}");
    let (header, rows) = read_csv(&csv_path);
    assert_eq!(header, ["time", "y", "positive", "steps"]);
    assert_eq!(rows.len(), 11);
    for row in &rows {
        let exact = -1.0 + (0.0 + 1.0) * (-row[0] / 0.25).exp();
        assert!((row[1] - exact).abs() < 1e-12, "{row:?} vs {exact}");
        assert_eq!(row[2], 0.0, "y < 0 so positive is false");
        assert!(
            (row[3] - (row[0] / 0.001).round()).abs() < 0.5,
            "step counter"
        );
    }
    // --json gives the same final value, machine-readably.
    let (code, stdout, _) = run_cli(&[
        "--json",
        "simulate",
        fmu.to_str().unwrap(),
        "--stop-time",
        "1",
        "--step-size",
        "0.001",
        "--start-value",
        "T=0.25",
        "--start-value",
        "u=-1",
    ]);
    assert_eq!(code, 0);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let finals = report["final_values"].as_array().unwrap();
    let y = finals.iter().find(|v| v[0] == "y").unwrap()[1]
        .as_f64()
        .unwrap();
    assert!((y - (-1.0 + (-4.0f64).exp())).abs() < 1e-12, "{y}");
}

/// An FMU returning fmi2Error at step k: the CLI exits non-zero with the FMU's message.
#[test]
fn simulate_command_reports_an_fmu_error() {
    let dir = tempfile::tempdir().unwrap();
    let fmu_path = toy_fmu(dir.path());
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu_path.to_str().unwrap(),
        "--step-size",
        "0.01",
        "--start-value",
        "fail_at_step=5",
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("injected failure at step 5"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// As fmusim and fmpy: an output interval without a step is the communication
/// step; with a step, it must be a whole number of steps.
#[test]
fn the_output_interval_is_the_step_unless_a_step_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy_fmu(dir.path());
    let csv_path = dir.path().join("out.csv");
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--stop-time",
        "1",
        "--output-interval",
        "0.001",
        "--output-file",
        csv_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (_, rows) = read_csv(&csv_path);
    assert_eq!(rows.len(), 1001, "not the description's 0.01 s step");
    assert_eq!(rows[1000][3], 1000.0, "one doStep per output point");
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--step-size",
        "0.003",
        "--output-interval",
        "0.01",
    ]);
    assert_ne!(code, 0);
    assert!(
        stderr.contains("--output-interval") && stderr.contains("whole number"),
        "{stderr}"
    );
}

/// A bad step or interval is refused before the output file is created, a
/// negative value read as one (not as an option).
#[test]
fn argument_errors_leave_no_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy_fmu(dir.path());
    let csv = dir.path().join("s3.csv");
    for (args, needle) in [
        (
            &["--step-size", "0"][..],
            "--step-size: must be a positive number, got 0",
        ),
        (&["--step-size", "-1e-4"][..], "got -0.0001"),
        (&["--step-size=-1e-4"][..], "got -0.0001"),
        (
            &["--output-interval", "0"][..],
            "--output-interval: must be a positive number",
        ),
        (
            &["--stop-time", "-1"][..],
            "stop time -1 must be after start time 0",
        ),
    ] {
        let mut all = vec!["simulate", fmu.to_str().unwrap()];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--output-file", csv.to_str().unwrap()]);
        let (code, _, stderr) = run_cli(&all);
        assert_eq!(code, 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("kept in"), "{args:?}: {stderr}");
        assert!(!csv.exists(), "{args:?} created {}", csv.display());
    }
}

/// An output of gigabytes is refused up front, with its size and the option that
/// allows it; a run shows its progress (here as lines, as on a log).
#[test]
fn a_huge_output_is_refused_and_a_run_shows_its_progress() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy_fmu(dir.path());
    let csv = dir.path().join("big.csv");
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--stop-time",
        "1e12",
        "--output-file",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("about 8.0e6 GB (1.000e14 rows of 4 columns")
            && stderr.contains("--allow-large-output"),
        "{stderr}"
    );
    assert!(!csv.exists());
    let out = harness()
        .args(["simulate", fmu.to_str().unwrap(), "--stop-time", "1"])
        .env("HARNESS_PROGRESS", "lines")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("simulated 50% (t = 0.5 s)") && stderr.contains("simulated 100% (t = 1 s)"),
        "{stderr}"
    );
}

/// `--input-file`: a continuous Real input interpolated at each communication
/// point, an Int32 input held from the row at or before it (FMI 3.0 toy as an
/// integrator, y = x + offset).
#[test]
fn the_input_file_interpolates_continuous_and_holds_discrete_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy3_fmu(dir.path());
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,u,offset\n0,0,0\n0.5,1,5\n1,2,5\n").unwrap();
    let csv_path = dir.path().join("out.csv");
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--start-value",
        "mode=integrator",
        "--input-file",
        input.to_str().unwrap(),
        "--record",
        "y",
        "--output-file",
        csv_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (_, rows) = read_csv(&csv_path);
    assert_eq!(rows.len(), 101);
    let (h, mut x) = (0.01, 0.0f64);
    for (k, row) in rows.iter().enumerate().skip(1) {
        let t = (k - 1) as f64 * h;
        let (t0, t1, v0, v1) = if t < 0.5 {
            (0.0, 0.5, 0.0, 1.0)
        } else {
            (0.5, 1.0, 1.0, 2.0)
        };
        let w0 = (t1 - t) / (t1 - t0);
        let u = if t == 0.0 || t == 0.5 {
            v0
        } else {
            w0 * v0 + (1.0 - w0) * v1
        };
        x += u * h;
        let offset = if t >= 0.5 { 5.0 } else { 0.0 };
        assert_eq!(row[1], x + offset, "row {k}: {row:?}");
    }
    std::fs::write(&input, "time,y32\n0,0\n").unwrap();
    let (code, _, stderr) = run_cli(&[
        "simulate",
        fmu.to_str().unwrap(),
        "--input-file",
        input.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(
        stderr.contains("'y32'") && stderr.contains("Float32"),
        "{stderr}"
    );
}

/// A scenario coupling an FMI 2.0 and an FMI 3.0 FMU runs, and so does the SSP
/// package exported from it, with the same rows.
#[test]
fn a_scenario_mixing_fmi_versions_runs_directly_and_as_ssp() {
    let dir = tempfile::tempdir().unwrap();
    let toy = toy_fmu(dir.path());
    let toy3 = toy3_fmu(dir.path());
    let scenario = dir.path().join("mixed.toml");
    std::fs::write(
        &scenario,
        format!(
            r#"connections = ["lag.y -> sum.u"]
record = ["lag.y", "sum.y", "sum.steps"]

[experiment]
stop = 1.0
step = 0.01
ordering = "jacobi"

[[instance]]
name = "lag"
fmu = "{}"
start = {{ T = 0.2, u = 1.0 }}

[[instance]]
name = "sum"
fmu = "{}"
start = {{ mode = "integrator" }}
"#,
            toy.display(),
            toy3.display()
        ),
    )
    .unwrap();
    let direct = dir.path().join("direct.csv");
    let (code, _, stderr) = run_cli(&[
        "run",
        scenario.to_str().unwrap(),
        "--output-file",
        direct.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let ssp = dir.path().join("mixed.ssp");
    let (code, _, stderr) = run_cli(&[
        "export-ssp",
        scenario.to_str().unwrap(),
        "--output-file",
        ssp.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let packaged = dir.path().join("ssp.csv");
    let (code, _, stderr) = run_cli(&[
        "run",
        ssp.to_str().unwrap(),
        "--output-file",
        packaged.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (_, a) = read_csv(&direct);
    let (_, b) = read_csv(&packaged);
    assert_eq!(a.len(), 101);
    assert_eq!(a, b);
    assert_eq!(a[100][3], 100.0);
    assert!(
        a[100][2] > 0.5,
        "the FMI 3.0 integrator sums the FMI 2.0 lag: {:?}",
        a[100]
    );
}
