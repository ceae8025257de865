//! The variables' declared ranges: shown by `harness info`, and a start value or a
//! Monte Carlo distribution outside one refused where the scenario gives it,
//! before any FMU is instantiated.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use support::*;

/// The paper's loop with `extra` start lines for the plant, and `tail` after.
fn scenario(dir: &std::path::Path, plant_start: &str, tail: &str) -> std::path::PathBuf {
    let fmus = fmus_dir();
    let text = format!(
        r#"connections = ["plant.ym -> controller.ym", "controller.u -> plant.u"]

[experiment]
stop = 0.01
step = 1e-4

[[instance]]
name = "plant"
fmu = "{plant}"

[instance.start]
{plant_start}

[[instance]]
name = "controller"
fmu = "{controller}"
{tail}"#,
        plant = fmus.join("PiezoBeam.fmu").display(),
        controller = fmus.join("SchedulingQFT.fmu").display(),
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn info_shows_ranges_items_and_the_default_experiment() {
    for (dir, token) in [("fmu", "GUID"), ("fmi3", "instantiation token")] {
        let fmu = fmus_dir().parent().unwrap().join(dir).join("PiezoBeam.fmu");
        let (code, stdout, stderr) = run_cli(&["info", fmu.to_str().unwrap()]);
        assert_eq!(code, 0, "{stderr}");
        let first = stdout.lines().next().unwrap();
        assert!(first.contains(&format!(", {token} {{")), "{first}");
        assert!(
            stdout.contains("default experiment: start 0, stop 10, step 0.0001"),
            "{stdout}"
        );
        let k = stdout.lines().find(|l| l.contains(" k ")).unwrap();
        assert!(k.contains("[0.000000001, 1000000000]"), "{k}");
        assert!(
            stdout.contains("items of fault_mode: 1 none, 2 fixed, 3 ramp"),
            "{stdout}"
        );
    }
}

#[test]
fn a_start_value_outside_the_declared_range_is_refused_at_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = scenario(dir.path(), "k = -0.3", "");
    let (code, _, stderr) = run_cli(&["run", path.to_str().unwrap()]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("line 12, column 5")
            && stderr.contains("plant.k")
            && stderr.contains("-0.3 is below the declared min = 0.000000001"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("fmi2"),
        "refused before the FMU saw it: {stderr}"
    );
}

#[test]
fn a_distribution_beyond_the_declared_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let tail = r#"
[monte_carlo]
runs = 2
seed = 1

[monte_carlo.vary]
"plant.k" = { dist = "normal", mean = 0.5, sd = 0.1 }

[[metric]]
name = "y_final"
kind = "final"
signal = "plant.y"
"#;
    let path = scenario(dir.path(), "k = 0.5", tail);
    let out = dir.path().join("mc");
    let (code, _, stderr) = run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("plant.k")
            && stderr.contains("draws in [-inf, inf], outside the range [0.000000001, 1000000000]"),
        "{stderr}"
    );
    // Truncated inside the range, the same distribution runs.
    let ok = tail.replace("sd = 0.1 }", "sd = 0.1, lo = 0.2, hi = 0.8 }");
    let path = scenario(dir.path(), "k = 0.5", &ok);
    let (code, _, stderr) = run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
}
