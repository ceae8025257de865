//! Monte Carlo scenario files: the closed loop over the paper's plant box writes
//! runs.csv and summary.json, four shards merge into the same bytes, a run's
//! draws do not depend on which runs are computed with it, and bad input is an
//! error naming the file, line and field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use cosim::scenario::Scenario;
use support::*;

/// The shipped Monte Carlo scenario with `runs` runs, stopped at 6 s (the fault
/// is at 5 s), its FMU paths pointing at the built FMUs.
fn scenario_text(runs: u64) -> String {
    let text =
        std::fs::read_to_string(workspace().join("scenarios/fixed_scheduling_mc.toml")).unwrap();
    let fmus = fmus_dir();
    text.replace("runs = 200", &format!("runs = {runs}"))
        .replace("stop = 10.0", "stop = 6.0")
        .replace("../target/fmu", fmus.to_str().unwrap())
}

fn write_scenario(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("mc.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_ok(args: &[&str]) -> String {
    let (code, out, err) = run_cli(args);
    assert_eq!(code, 0, "harness {args:?}: {out}\n{err}");
    out
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_closed_loop_study_and_its_merged_shards_write_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario_text(200));
    let s = scenario.to_str().unwrap();
    let whole = dir.path().join("whole");
    run_ok(&["run", s, "--out", whole.to_str().unwrap()]);
    let runs = String::from_utf8(read(&whole.join("runs.csv"))).unwrap();
    assert_eq!(runs.lines().count(), 201, "a header and one row per run");
    assert!(runs.starts_with("run,plant.k,plant.w1,"), "{}", &runs[..80]);
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&whole.join("summary.json"))).unwrap();
    assert_eq!(summary["runs"], 200);
    assert_eq!(summary["failures"], 0);
    let detected = &summary["metrics"][2];
    assert_eq!(detected["name"], "detected_at");
    let first = detected["min"].as_f64().unwrap();
    assert!(
        (5.0..5.1).contains(&first),
        "the fault at 5 s is detected soon: {first}"
    );
    assert!(whole.join("envelope_y.svg").is_file() && whole.join("envelope_y.png").is_file());

    let mut shards = Vec::new();
    for k in [3, 1, 4, 2] {
        let out = dir.path().join(format!("shard{k}"));
        run_ok(&[
            "run",
            s,
            "--shard",
            &format!("{k}/4"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(out.join("manifest.json").is_file());
        shards.push(out.to_str().unwrap().to_owned());
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap()];
    args.extend(shards.iter().map(String::as_str));
    let out = run_ok(&args);
    // The merge says what it read; it computed no run.
    assert!(
        out.starts_with(&format!(
            "merged 4 shard folder(s) into {}: 200 run(s) of 200, 0 failed",
            merged.display()
        )) && !out.contains("runs/s"),
        "{out}"
    );
    for file in [
        "runs.csv",
        "summary.json",
        "envelope_y.csv",
        "envelope_y.svg",
    ] {
        assert!(
            read(&whole.join(file)) == read(&merged.join(file)),
            "{file} differs"
        );
    }

    // Run 137 alone (shard 138/200 holds only it) has the row of the full run.
    let alone = dir.path().join("alone");
    run_ok(&[
        "run",
        s,
        "--shard",
        "138/200",
        "--out",
        alone.to_str().unwrap(),
    ]);
    let alone_rows = String::from_utf8(read(&alone.join("runs.csv"))).unwrap();
    let row = alone_rows.lines().nth(1).unwrap();
    assert!(row.starts_with("137,"), "{row}");
    assert_eq!(runs.lines().nth(138).unwrap(), row);

    // Merge refuses a missing shard, an unfinished one, and another study's.
    let e = merge_error(&merged, &shards[..3]);
    assert!(e.contains("shard(s) 2/4") && e.contains("missing"), "{e}");
    let seed7 = dir.path().join("seed7");
    let other = write_scenario(
        dir.path(),
        &scenario_text(200).replace("seed = 2019", "seed = 7"),
    );
    run_ok(&[
        "run",
        other.to_str().unwrap(),
        "--shard",
        "2/4",
        "--out",
        seed7.to_str().unwrap(),
    ]);
    let mut mixed = shards.clone();
    mixed[3] = seed7.to_str().unwrap().to_owned();
    let e = merge_error(&merged, &mixed);
    assert!(
        e.contains("manifest.json: line") && e.contains("\"scenario_sha256\""),
        "{e}"
    );
    std::fs::remove_file(Path::new(&shards[0]).join("manifest.json")).unwrap();
    let e = merge_error(&merged, &shards);
    assert!(e.contains("shard3") && e.contains("did not finish"), "{e}");
}

fn merge_error(out: &Path, shards: &[String]) -> String {
    let mut args = vec!["merge", "--out", out.to_str().unwrap()];
    args.extend(shards.iter().map(String::as_str));
    let (code, _, err) = run_cli(&args);
    assert_eq!(code, 1, "{err}");
    err
}

#[test]
fn draws_depend_only_on_the_seed_and_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scenario(dir.path(), &scenario_text(50));
    let a = Scenario::load(&path, None).unwrap();
    let mc = a.monte_carlo.as_ref().unwrap();
    let d7 = mc.draws(7).unwrap();
    assert_eq!(d7, mc.draws(7).unwrap());
    assert_ne!(d7, mc.draws(8).unwrap());
    let more = write_scenario(dir.path(), &scenario_text(5000));
    let b = Scenario::load(&more, None).unwrap();
    assert_eq!(d7, b.monte_carlo.as_ref().unwrap().draws(7).unwrap());
    for (name, value) in &d7 {
        let cosim::master::Value::Real(x) = value else {
            panic!("{name}: {value:?}")
        };
        let (lo, hi) = match name.as_str() {
            "plant.k" => (0.2, 0.8),
            "plant.w1" => (30.0, 36.0),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        assert!((lo..hi).contains(x), "{name} = {x}");
    }
}

/// The error of the scenario with `from` replaced by `to`.
fn bad(from: &str, to: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let text = scenario_text(10);
    assert!(text.contains(from), "{from}");
    let path = write_scenario(dir.path(), &text.replacen(from, to, 1));
    Scenario::load(&path, None).unwrap_err().to_string()
}

#[test]
fn bad_monte_carlo_input_names_file_line_and_field() {
    let k = r#""plant.k" = { dist = "uniform", lo = 0.2, hi = 0.8 }"#;
    let cases = [
        (
            k,
            r#""plant.k" = { dist = "gamma", lo = 0.2, hi = 0.8 }"#,
            "unknown distribution 'gamma'",
        ),
        (
            k,
            r#""plant.y" = { dist = "uniform", lo = 0.2, hi = 0.8 }"#,
            "'plant.y'",
        ),
        (
            k,
            r#""plant.k" = { dist = "uniform", lo = 0.8, hi = 0.2 }"#,
            "hi: the bounds [0.8, 0.2] are reversed",
        ),
        (
            k,
            r#""plant.k" = { dist = "normal", mean = 0.5, sd = 0.1, lo = 0.9, hi = 0.3 }"#,
            "reversed",
        ),
        (
            k,
            r#""plant.k" = { dist = "log_uniform", lo = 0.0, hi = 0.8 }"#,
            "lo: a log-uniform distribution needs 0 < lo",
        ),
        (
            k,
            r#""plant.k" = { dist = "uniform", lo = 0.2 }"#,
            "needs the field hi",
        ),
        (
            k,
            r#""plant.k" = { dist = "uniform", lo = 0.2, hi = 0.8, sd = 1.0 }"#,
            "sd: not a field",
        ),
        (
            k,
            r#""plant.fault_mode" = { dist = "uniform", lo = 0.2, hi = 0.8 }"#,
            "needs a Real variable",
        ),
        (
            "from = 5.0",
            "from = 12.0",
            "from: 12 lies outside the experiment [0, 6]",
        ),
        (
            "after = 5.0",
            "after = -1.0",
            "after: -1 lies outside the window",
        ),
        (
            "kind = \"norm2\"",
            "kind = \"norm3\"",
            "kind: unknown metric 'norm3'",
        ),
        (
            "interval = 1e-3",
            "interval = -1e-3",
            "interval: must be a positive number",
        ),
        ("runs = 10", "runs = 0", "[monte_carlo] runs"),
    ];
    for (from, to, needle) in cases {
        let e = bad(from, to);
        assert!(
            e.contains("mc.toml: line ") && e.contains(needle),
            "{to}: {e}"
        );
    }
    let e = bad(k, r#""plant.y" = { dist = "uniform", lo = 0.2, hi = 0.8 }"#);
    assert!(e.contains("an output"), "{e}");
}

#[test]
fn every_sweep_point_runs_the_same_draws_and_a_failed_run_is_a_row() {
    let dir = tempfile::tempdir().unwrap();
    let text = scenario_text(3).replace(
        "[monte_carlo]",
        "[sweep]\n\"plant.disturbance_amplitude\" = [0.1, 0.2]\n\n[monte_carlo]",
    );
    let path = write_scenario(dir.path(), &text);
    let out = dir.path().join("grid");
    run_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let runs = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    let rows: Vec<Vec<&str>> = runs.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0][..3],
        ["run", "plant.disturbance_amplitude", "plant.k"]
    );
    assert_eq!(rows.len(), 7, "2 points x 3 runs and the header");
    for r in 0..3 {
        let (a, b) = (&rows[1 + r], &rows[4 + r]);
        assert_eq!((a[1], b[1]), ("0.1", "0.2"));
        assert_eq!(a[2..9], b[2..9], "run {r}: the same draws at both points");
    }

    // A truncation that keeps nothing: every run fails, each a row with its error.
    let never = scenario_text(4).replace(
        r#""plant.k" = { dist = "uniform", lo = 0.2, hi = 0.8 }"#,
        r#""plant.k" = { dist = "normal", mean = 0.5, sd = 1e-6, lo = 0.9, hi = 1.0 }"#,
    );
    let path = write_scenario(dir.path(), &never);
    let out = dir.path().join("failed");
    run_ok(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let runs = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    assert_eq!(runs.lines().count(), 5);
    assert!(
        runs.lines().skip(1).all(|l| l.contains("no draw inside")),
        "{runs}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(summary["failures"], 4);
    assert_eq!(summary["metrics"][0]["count"], 0);
}

#[test]
fn ctrl_c_keeps_the_finished_runs_and_merge_names_the_missing_ones() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario_text(2000));
    let out = dir.path().join("partial");
    let mut child = harness()
        .args(["run", scenario.to_str().unwrap(), "--shard", "1/2"])
        .args(["--threads", "1", "--out", out.to_str().unwrap()])
        .env("HARNESS_PROGRESS", "lines")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap().starts_with("5 of 1000 jobs finished") {
            break;
        }
    }
    let pid = child.id().to_string();
    let sent = std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap();
    assert!(sent.success());
    let rest: Vec<String> = lines.map(Result::unwrap).collect();
    assert_eq!(child.wait().unwrap().code(), Some(130), "{rest:?}");

    let manifest: serde_json::Value =
        serde_json::from_slice(&read(&out.join("manifest.json"))).unwrap();
    let missing: Vec<u64> = manifest["missing_runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_u64().unwrap())
        .collect();
    let runs = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    let finished: Vec<u64> = runs
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(finished.len() >= 5 && !missing.is_empty(), "{finished:?}");
    assert!(runs.lines().skip(1).all(|l| l.ends_with(',')), "{runs}");
    let mut all: Vec<u64> = finished.iter().chain(&missing).copied().collect();
    all.sort_unstable();
    assert_eq!(all, (0..2000).step_by(2).collect::<Vec<u64>>());

    let e = merge_error(
        &dir.path().join("merged"),
        &[out.to_str().unwrap().to_owned()],
    );
    assert!(
        e.contains("manifest.json: line")
            && e.contains("field \"missing_runs\": shard 1/2 was interrupted and misses")
            && e.contains(&format!("(runs {}, ", missing[0])),
        "{e}"
    );
}

/// A Monte Carlo scenario writes a folder: `--output-file` is refused, not
/// ignored, and `export-ssp` says what the package leaves out.
#[test]
fn a_monte_carlo_scenario_refuses_an_output_file_and_export_ssp_warns() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_scenario(dir.path(), &scenario_text(2));
    let s = scenario.to_str().unwrap();
    let csv = dir.path().join("x.csv");
    let (code, _, err) = run_cli(&["run", s, "--output-file", csv.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("mc.toml") && err.contains("--output-file") && err.contains("--out DIR"),
        "{err}"
    );
    assert!(!csv.exists() && !dir.path().join("mc_runs").exists());
    let ssp = dir.path().join("mc.ssp");
    let (code, _, err) = run_cli(&["export-ssp", s, "--output-file", ssp.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: ")
            && err.contains("[monte_carlo] (2 run(s), 7 drawn start value(s))")
            && err.contains("[[metric]](s) are not carried into the SSP"),
        "{err}"
    );
}
