//! `harness simulate` and `harness info` with what users of fmusim and fmpy
//! expect: fmusim's option names, its FMI call log, fmpy's `dump` columns.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::Path;

use support::*;

/// `harness simulate` on the toy FMU, built in `dir`, with 0.01 s steps and `args`.
fn simulate_toy(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let fmu = toy_fmu(dir);
    let all: Vec<&str> = ["simulate", fmu.to_str().unwrap(), "--step-size", "0.01"]
        .into_iter()
        .chain(args.iter().copied())
        .collect();
    run_cli(&all)
}

#[test]
fn output_variable_is_fmusims_name_for_record() {
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("out.csv");
    let (code, stdout, stderr) = simulate_toy(
        dir.path(),
        &[
            "--stop-time",
            "0.1",
            "--output-variable",
            "steps",
            "--record",
            "y",
            "--output-file",
            csv_path.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (header, rows) = read_csv(&csv_path);
    assert_eq!(header, ["time", "steps", "y"]);
    assert_eq!(rows.len(), 11);
}

#[test]
fn a_run_failing_midway_keeps_its_rows_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("out.csv");
    let (code, stdout, stderr) = simulate_toy(
        dir.path(),
        &[
            "--stop-time",
            "0.1",
            "--start-value",
            "fail_at_step=5",
            "--output-file",
            csv_path.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 1, "{stdout}{stderr}");
    let note = format!(
        "the 6 rows computed before the failure are kept in {}",
        csv_path.display()
    );
    assert!(stderr.contains(&note), "{stderr}");
    let (_, rows) = read_csv(&csv_path);
    assert_eq!(rows.len(), 6);
}

#[test]
fn log_fmi_calls_logs_the_calls_with_arguments_and_status() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = simulate_toy(
        dir.path(),
        &[
            "--stop-time",
            "0.02",
            "--start-value",
            "u=-1",
            "--log-fmi-calls",
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    let expected = [
        "[fmu] fmi2SetupExperiment(toleranceDefined=fmi2False, tolerance=0, startTime=0, stopTimeDefined=fmi2True, stopTime=0.02) -> fmi2OK",
        "[fmu] fmi2SetReal(vr={2}, nvr=1, value={-1}) -> fmi2OK",
        "[fmu] fmi2EnterInitializationMode() -> fmi2OK",
        "[fmu] fmi2ExitInitializationMode() -> fmi2OK",
        "[fmu] fmi2DoStep(currentCommunicationPoint=0, communicationStepSize=0.01, noSetFMUStatePriorToCurrentPoint=fmi2True) -> fmi2OK",
        "[fmu] fmi2GetInteger(vr={10}, nvr=1, value={2}) -> fmi2OK",
        "[fmu] fmi2Terminate() -> fmi2OK",
        "[fmu] fmi2FreeInstance()",
    ];
    assert!(
        lines[0]
            .starts_with("[fmu] fmi2Instantiate(instanceName=\"fmu\", fmuType=fmi2CoSimulation, "),
        "{stderr}"
    );
    assert!(lines[0].contains("loggingOn=fmi2True) -> 0x"), "{stderr}");
    for line in expected {
        assert!(lines.contains(&line), "missing {line:?} in:\n{stderr}");
    }
    // Without the flag, nothing is logged.
    let (code, _, stderr) = simulate_toy(dir.path(), &["--stop-time", "0.02"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("fmi2"), "{stderr}");
}

#[test]
fn info_shows_item_names_and_descriptions() {
    let fmu = fmus_dir().join("SchedulingQFT.fmu");
    let (code, stdout, stderr) = run_cli(&["info", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let header = stdout.lines().find(|l| l.contains("causality")).unwrap();
    assert!(header.trim_end().ends_with("description"), "{header}");
    let mode = stdout.lines().find(|l| l.contains(" mode ")).unwrap();
    assert!(mode.contains("3 (scheduling)"), "{mode}");
    assert!(mode.contains("Which controller runs"), "{mode}");
    let ym = stdout.lines().find(|l| l.contains(" ym ")).unwrap();
    assert!(ym.contains("0.0 [mm]"), "{ym}");
}

#[test]
fn info_json_names_the_default_experiment_fields() {
    let fmu = fmus_dir().join("PiezoBeam.fmu");
    let (code, stdout, stderr) = run_cli(&["--json", "info", fmu.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let d = &json["default_experiment"];
    assert_eq!(d["start_time"], 0.0, "{d}");
    assert_eq!(d["stop_time"], 10.0, "{d}");
    assert_eq!(d["tolerance"], 1e-6, "{d}");
    assert_eq!(d["step_size"], 1e-4, "{d}");
    let k = &json["variables"][0];
    assert_eq!(k["name"], "k");
    assert!(
        k["description"]
            .as_str()
            .unwrap()
            .starts_with("Static gain"),
        "{k}"
    );
}
