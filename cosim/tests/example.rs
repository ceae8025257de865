//! The `couple` example's code path: on the project's FMUs when they are built,
//! and always on the toy FMU.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

#[allow(dead_code)]
#[path = "../examples/couple.rs"]
mod couple;

use std::path::PathBuf;

use support::*;

/// Runs the example on two FMUs; returns the CSV's header and rows.
fn couple_csv(a: &std::path::Path, b: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let summary = couple::couple([a, b], std::fs::File::create(&csv).unwrap()).unwrap();
    let (header, rows) = read_csv(&csv);
    assert_eq!(
        rows.len() as u64,
        summary.steps + 1,
        "every step and the start"
    );
    (header, rows)
}

#[test]
fn couple_runs_the_toy_fmu_with_itself() {
    let dir = tempfile::tempdir().unwrap();
    let toy = toy_fmu(dir.path());
    let (header, rows) = couple_csv(&toy, &toy);
    assert_eq!(
        header,
        [
            "time",
            "a.y",
            "a.positive",
            "a.steps",
            "b.y",
            "b.positive",
            "b.steps"
        ]
    );
    let last = rows.last().unwrap();
    assert_eq!(last[3], rows.len() as f64 - 1.0, "a's step counter");
}

/// The plant and controller in a loop through `ym` and `u`, as the doc comment
/// of the example shows (skipped until `cargo xtask fmu` has built them).
#[test]
fn couple_runs_the_projects_fmus_in_a_loop() {
    let fmus = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    let (plant, controller) = (fmus.join("PiezoBeam.fmu"), fmus.join("SchedulingQFT.fmu"));
    if !(plant.is_file() && controller.is_file()) {
        eprintln!("skipped: {} not built (cargo xtask fmu)", fmus.display());
        return;
    }
    let (header, rows) = couple_csv(&plant, &controller);
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (y, u) = (column("a.y"), column("b.u"));
    assert!(rows.iter().all(|r| r[y].is_finite() && r[u].is_finite()));
    assert!(
        rows.iter().any(|r| r[u] != 0.0),
        "the controller acts on the plant's disturbance"
    );
}
