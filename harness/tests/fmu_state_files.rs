//! `harness simulate --final-fmu-state-file` and `--initial-fmu-state-file`, as
//! fmusim names them: a run saved at 3 s and resumed from the file continues
//! exactly as one run to 6 s does, in FMI 2.0 and FMI 3.0; a state file of
//! another FMU, or one a FMU cannot read, is refused with its name.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::Path;

use support::*;

/// The CSV's rows as text without the time column (the resumed run's grid is
/// `3 + k h`, the whole run's `k h`: the same instants, other roundings).
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split_once(',').map_or(l, |(_, rest)| rest).to_owned())
        .collect()
}

/// `harness simulate` of `fmu` with a ramped fault, from `start` to `stop`.
fn simulate(fmu: &Path, start: &str, stop: &str, extra: &[&str], out: &Path) -> (i32, String) {
    let mut args = vec![
        "simulate",
        fmu.to_str().unwrap(),
        "--start-time",
        start,
        "--stop-time",
        stop,
        "--step-size",
        "1e-4",
        "--output-interval",
        "1e-2",
        "--start-value",
        "fault_mode=3",
        "--start-value",
        "disturbance_time=2.5",
        "--start-value",
        "u=0.5",
        "--output-file",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, _, stderr) = run_cli(&args);
    (code, stderr)
}

#[test]
fn a_saved_state_resumes_the_run_exactly() {
    for version in ["fmu", "fmi3"] {
        let dir = tempfile::tempdir().unwrap();
        let fmu = fmus_dir()
            .parent()
            .unwrap()
            .join(version)
            .join("PiezoBeam.fmu");
        let (whole, first, second) = (
            dir.path().join("whole.csv"),
            dir.path().join("first.csv"),
            dir.path().join("second.csv"),
        );
        let state = dir.path().join("at3.state");
        let s = state.to_str().unwrap();
        assert_eq!(simulate(&fmu, "0", "6", &[], &whole).0, 0);
        let (code, err) = simulate(&fmu, "0", "3", &["--final-fmu-state-file", s], &first);
        assert_eq!(code, 0, "{err}");
        assert!(std::fs::metadata(&state).unwrap().len() > 0);
        let (code, err) = simulate(&fmu, "3", "6", &["--initial-fmu-state-file", s], &second);
        assert_eq!(code, 0, "{err}");
        let (whole, second) = (rows(&whole), rows(&second));
        // 3 s is row 301 of the whole run (after the header); the resumed run's
        // values are the whole run's from there, to the last digit.
        assert_eq!(whole[0], second[0]);
        assert_eq!(&whole[301..], &second[1..], "{version}");
        assert_eq!(second.len(), 302);
        // The beam moves in the resumed half: the state carried its dynamics.
        assert!(second[1..].windows(2).any(|w| w[0] != w[1]), "{second:?}");
    }
}

#[test]
fn a_state_file_of_another_fmu_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let controller = fmus_dir().join("SchedulingQFT.fmu");
    let plant = fmus_dir().join("PiezoBeam.fmu");
    let state = dir.path().join("controller.state");
    let s = state.to_str().unwrap();
    let (code, _, stderr) = run_cli(&[
        "simulate",
        controller.to_str().unwrap(),
        "--stop-time",
        "0.01",
        "--final-fmu-state-file",
        s,
    ]);
    assert_eq!(code, 0, "{stderr}");
    let out = dir.path().join("plant.csv");
    let (code, err) = simulate(&plant, "0", "1", &["--initial-fmu-state-file", s], &out);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("DeSerializeFMUstate") && err.contains("PiezoBeam"),
        "{err}"
    );
    // A file that is not there is named.
    let missing = dir.path().join("missing.state");
    let (code, err) = simulate(
        &plant,
        "0",
        "1",
        &["--initial-fmu-state-file", missing.to_str().unwrap()],
        &out,
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("missing.state"), "{err}");
}
