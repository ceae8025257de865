//! `harness run --isolate`: the runs of a Monte Carlo scenario in worker
//! processes, so that an FMU that crashes (a toy built from C by gcc that aborts
//! at a chosen step) loses only its own runs, reported with the signal
//! and the run's parameters, and the study completes with the outputs of an
//! in-process run but for the failed rows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use support::*;

/// A lag whose `fail_at_step` is swept: the runs of the second point fail at step 3.
const CRASHING_STUDY: &str = r#"description = "a lag that fails at step 3 on the second sweep point"
[experiment]
stop = 0.5
step = 0.01

[[instance]]
name = "lag"
fmu = "Toy.fmu"
start = { kind = 1, u = 1.0 }

[sweep]
"lag.fail_at_step" = [-1, 3]

[monte_carlo]
runs = 3
seed = 11

[monte_carlo.vary]
"lag.T" = { dist = "uniform", lo = 0.1, hi = 1.0 }
"lag.x0" = { dist = "normal", mean = 0.0, sd = 0.5 }

[[metric]]
name = "y_final"
kind = "final"
signal = "lag.y"

[[metric]]
name = "y_norm2"
kind = "norm2"
signal = "lag.y"
interval = 0.05

[[metric]]
name = "y"
kind = "envelope"
signal = "lag.y"
interval = 0.1
"#;

/// `dir/Toy.fmu` built with the extra gcc flags.
fn toy_with(dir: &Path, flags: &[&str]) -> PathBuf {
    let folder = toy_folder(&dir.join("unpacked"), &toy_description(TOY_GUID), flags);
    zip_folder(&folder, &dir.join("Toy.fmu"));
    dir.to_path_buf()
}

fn run(args: &[&str]) -> (i32, String, String) {
    run_cli(args)
}

/// The rows of a CSV file (cells with line breaks included) as text cells.
fn records(path: &Path) -> Vec<Vec<String>> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect()
}

fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_crashing_fmu_loses_only_its_runs_under_isolate() {
    let dir = tempfile::tempdir().unwrap();
    let crashing = toy_with(&dir.path().join("crashing"), &["-DCRASH_ON_FAIL"]);
    let failing = toy_with(&dir.path().join("failing"), &[]);
    let scenario = dir.path().join("crash.toml");
    std::fs::write(&scenario, CRASHING_STUDY).unwrap();
    let s = scenario.to_str().unwrap();
    let out = |name: &str| dir.path().join(name);
    let with = |fmus: &Path, name: &str, extra: &[&str]| {
        let folder = out(name);
        let mut args = vec![
            "run",
            s,
            "--fmus",
            fmus.to_str().unwrap(),
            "--out",
            folder.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        run(&args)
    };

    // In process, the crash takes the harness with it.
    let (code, _, _) = with(&crashing, "plain_crash", &[]);
    assert_eq!(code, -1, "killed by a signal, no exit code");

    let (code, stdout, stderr) = with(&crashing, "isolated", &["--isolate", "--threads", "2"]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let isolated = records(&out("isolated").join("runs.csv"));
    assert_eq!(isolated.len(), 6);
    for row in &isolated[..3] {
        assert_eq!(row[6], "", "the first point completes: {row:?}");
    }
    for (r, row) in isolated.iter().enumerate().skip(3) {
        assert!(
            row[6].starts_with(&format!(
                "the worker process was killed by signal 6 (SIGABRT) during run {r} (lag.fail_at_step = 3, lag.T = "
            )),
            "{row:?}"
        );
    }
    assert!(stdout.contains("run 3 failed: the worker process was killed by signal 6 (SIGABRT)"));

    // The same study where the FMU returns fmi2Error instead: the same files
    // but for the failed rows' error cells.
    let (code, stdout, stderr) = with(&failing, "plain", &[]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let plain = records(&out("plain").join("runs.csv"));
    for (r, (a, b)) in plain.iter().zip(&isolated).enumerate() {
        let upto = if r < 3 { 7 } else { 6 };
        assert_eq!(a[..upto], b[..upto], "run {r}");
    }
    for file in ["summary.json", "envelope_y.csv"] {
        assert_eq!(
            text(&out("plain").join(file)),
            text(&out("isolated").join(file)),
            "{file}"
        );
    }

    // Without a crash, the isolated run writes the in-process bytes.
    let (code, _, stderr) = with(&failing, "isolated_plain", &["--isolate"]);
    assert_eq!(code, 0, "{stderr}");
    for file in ["runs.csv", "summary.json", "envelope_y.csv"] {
        assert_eq!(
            text(&out("plain").join(file)),
            text(&out("isolated_plain").join(file)),
            "{file}"
        );
    }
}

#[test]
fn a_hanging_worker_is_killed_at_the_job_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = toy_with(&dir.path().join("toy"), &[]);
    let scenario = dir.path().join("hang.toml");
    let study = CRASHING_STUDY
        .replace(
            "\"lag.fail_at_step\" = [-1, 3]",
            "\"lag.hang_at_step\" = [-1, 2]",
        )
        .replace("runs = 3", "runs = 1");
    std::fs::write(&scenario, study).unwrap();
    let out = dir.path().join("out");
    let clock = std::time::Instant::now();
    let (code, stdout, stderr) = run(&[
        "run",
        scenario.to_str().unwrap(),
        "--fmus",
        fmus.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--isolate",
        "--job-timeout",
        "1",
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(clock.elapsed().as_secs() < 30);
    let runs = text(&out.join("runs.csv"));
    let rows: Vec<&str> = runs.lines().collect();
    assert!(rows[1].ends_with(','), "{runs}");
    assert!(
        rows[2].contains("timed out after 1 s; its worker process was killed during run 1"),
        "{runs}"
    );
}
