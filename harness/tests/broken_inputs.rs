//! A corpus of broken FMUs, files and scenarios: each gives an error naming the
//! file and the problem, the CLI exits non-zero, and nothing panics.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use cosim::fmi::Fmu;
use cosim::scenario::Scenario;
use support::*;

/// Opens `path` through the library and the CLI; both must fail with every needle
/// in the message.
fn assert_open_fails(path: &Path, needles: &[&str]) {
    let err = Fmu::open(path).expect_err("opening must fail").to_string();
    for needle in needles {
        assert!(err.contains(needle), "missing {needle:?} in: {err}");
    }
    let (code, stdout, stderr) = run_cli(&["info", path.to_str().unwrap()]);
    assert_ne!(code, 0, "CLI must fail; stdout: {stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "CLI: missing {needle:?} in: {stderr}"
        );
    }
}

fn file_with(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let path = file_with(dir.path(), "text.fmu", b"this is not an archive\n");
    assert_open_fails(&path, &["text.fmu", "not an FMU", "zip"]);
}

#[test]
fn truncated_zip() {
    let dir = tempfile::tempdir().unwrap();
    let good = toy_fmu(dir.path());
    let bytes = std::fs::read(&good).unwrap();
    let path = file_with(dir.path(), "truncated.fmu", &bytes[..bytes.len() / 2]);
    assert_open_fails(&path, &["truncated.fmu", "not an FMU"]);
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    assert_open_fails(
        &dir.path().join("nowhere.fmu"),
        &["nowhere.fmu", "cannot open"],
    );
}

#[test]
fn no_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("empty");
    std::fs::create_dir_all(folder.join("binaries/linux64")).unwrap();
    std::fs::write(folder.join("readme.txt"), "nothing here").unwrap();
    let fmu = zip_folder(&folder, &dir.path().join("nomd.fmu"));
    assert_open_fails(&fmu, &["nomd.fmu", "no modelDescription.xml"]);
}

#[test]
fn xml_syntax_error_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let xml = toy_description(TOY_GUID).replace(
        r#"<ScalarVariable name="x0" valueReference="1""#,
        r#"<ScalarVariable name="x0" valueReference="1"<"#,
    );
    let line = xml
        .lines()
        .position(|l| l.contains(r#"name="x0""#))
        .unwrap()
        + 1;
    let folder = toy_folder(&dir.path().join("badxml"), &xml, &[]);
    let fmu = zip_folder(&folder, &dir.path().join("badxml.fmu"));
    assert_open_fails(
        &fmu,
        &[&format!(
            "badxml.fmu (modelDescription.xml): line {line}, column "
        )],
    );
}

#[test]
fn wrong_fmi_versions() {
    let dir = tempfile::tempdir().unwrap();
    let xml = description("1.0", TOY_GUID, &cs_element("Toy"), &toy_variables());
    let folder = toy_folder(&dir.path().join("v1.0"), &xml, &[]);
    let fmu = zip_folder(&folder, &dir.path().join("v1.0.fmu"));
    assert_open_fails(
        &fmu,
        &["fmiVersion is \"1.0\"", "reads FMI 2.0 and FMI 3.0"],
    );
    // An FMI 2.0 description that says 3.0 is read as FMI 3.0, which it is not.
    let xml = description("3.0", TOY_GUID, &cs_element("Toy"), &toy_variables());
    let folder = toy_folder(&dir.path().join("v3.0"), &xml, &[]);
    let fmu = zip_folder(&folder, &dir.path().join("v3.0.fmu"));
    assert_open_fails(&fmu, &["instantiationToken", "is missing"]);
}

#[test]
fn model_exchange_only() {
    let dir = tempfile::tempdir().unwrap();
    let me = r#"  <ModelExchange modelIdentifier="Toy"/>
"#;
    let xml = description("2.0", TOY_GUID, me, &toy_variables());
    let folder = toy_folder(&dir.path().join("me"), &xml, &[]);
    let fmu = zip_folder(&folder, &dir.path().join("me.fmu"));
    assert_open_fails(&fmu, &["me.fmu", "Co-Simulation", "Model Exchange only"]);
}

#[test]
fn no_linux64_binary() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("win");
    std::fs::create_dir_all(folder.join("binaries/win64")).unwrap();
    std::fs::write(folder.join("binaries/win64/Toy.dll"), b"MZ").unwrap();
    std::fs::write(
        folder.join("modelDescription.xml"),
        toy_description(TOY_GUID),
    )
    .unwrap();
    let fmu = zip_folder(&folder, &dir.path().join("win.fmu"));
    assert_open_fails(
        &fmu,
        &["win.fmu", "binaries/linux64/Toy.so", "win64/Toy.dll"],
    );
}

#[test]
fn binary_that_is_not_a_shared_library() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("garbage");
    std::fs::create_dir_all(folder.join("binaries/linux64")).unwrap();
    std::fs::write(folder.join("binaries/linux64/Toy.so"), b"\x7fELF garbage").unwrap();
    std::fs::write(
        folder.join("modelDescription.xml"),
        toy_description(TOY_GUID),
    )
    .unwrap();
    let fmu = zip_folder(&folder, &dir.path().join("garbage.fmu"));
    assert_open_fails(&fmu, &["garbage.fmu", "cannot load the binary"]);
}

#[test]
fn binary_missing_do_step() {
    let dir = tempfile::tempdir().unwrap();
    let folder = toy_folder(
        &dir.path().join("nostep"),
        &toy_description(TOY_GUID),
        &["-DOMIT_DOSTEP"],
    );
    let fmu = zip_folder(&folder, &dir.path().join("nostep.fmu"));
    assert_open_fails(
        &fmu,
        &[
            "nostep.fmu",
            "lacks required FMI 2.0 functions",
            "fmi2DoStep",
        ],
    );
}

#[test]
fn guid_mismatch_is_reported_with_the_fmu_message() {
    let dir = tempfile::tempdir().unwrap();
    let folder = toy_folder(
        &dir.path().join("guid"),
        &toy_description("{some-other-guid}"),
        &[],
    );
    let fmu_path = zip_folder(&folder, &dir.path().join("guid.fmu"));
    let fmu = Fmu::open(&fmu_path).unwrap();
    let err = fmu
        .instantiate("toy", Default::default())
        .err()
        .expect("instantiation must fail")
        .to_string();
    for needle in [
        "guid.fmu",
        "fmi2Instantiate",
        "GUID mismatch",
        "{some-other-guid}",
        TOY_GUID,
    ] {
        assert!(err.contains(needle), "missing {needle:?} in: {err}");
    }
    let (code, _, stderr) = run_cli(&["simulate", fmu_path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stderr.contains("GUID mismatch"), "{stderr}");
}

#[test]
fn duplicate_value_references() {
    let dir = tempfile::tempdir().unwrap();
    let xml = toy_description(TOY_GUID).replace(
        r#"<ScalarVariable name="x0" valueReference="1""#,
        r#"<ScalarVariable name="x0" valueReference="0""#,
    );
    let folder = toy_folder(&dir.path().join("dupvr"), &xml, &[]);
    let fmu = zip_folder(&folder, &dir.path().join("dupvr.fmu"));
    let err = Fmu::open(&fmu).unwrap_err().to_string();
    assert!(err.contains("dupvr.fmu"), "{err}");
    assert!(
        err.contains("value reference") || err.contains("valueReference"),
        "{err}"
    );
    let (code, _, stderr) = run_cli(&["info", fmu.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

// Scenarios

fn scenario_dir() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let fmu = toy_fmu(dir.path());
    (dir, fmu)
}

use support::TOY_LOOP as GOOD;

/// Writes `text` as a scenario next to Toy.fmu; loading it must fail with the
/// needles, at the given line and column, and `harness run` must exit non-zero.
fn assert_scenario_fails(text: &str, line: usize, column: Option<usize>, needles: &[&str]) {
    let (dir, _) = scenario_dir();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let err = Scenario::load(&path, None)
        .expect_err("loading must fail")
        .to_string();
    assert!(err.contains("bad.toml"), "{err}");
    let at = match column {
        Some(c) => format!("line {line}, column {c}"),
        None => format!("line {line},"),
    };
    assert!(err.contains(&at), "expected {at:?} in: {err}");
    for needle in needles {
        assert!(err.contains(needle), "missing {needle:?} in: {err}");
    }
    let (code, _, stderr) = run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--output-file",
        dir.path().join("o.csv").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains(&at) && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn good_scenario_runs() {
    let (dir, _) = scenario_dir();
    let path = dir.path().join("good.toml");
    std::fs::write(&path, GOOD).unwrap();
    let out = dir.path().join("good.csv");
    let (code, stdout, stderr) = run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--output-file",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (header, rows) = read_csv(&out);
    assert_eq!(header, ["time", "integrator.y"]);
    assert_eq!(rows.len(), 51);
    // Gauss-Seidel, clock first: x_N = h^2 N (N + 1) / 2.
    let last = rows[50][1];
    assert!((last - 1e-4 * 50.0 * 51.0 / 2.0).abs() < 1e-12, "{last}");
}

#[test]
fn scenario_with_unknown_key() {
    let text = GOOD.replace("stop = 0.5", "stop = 0.5\nstep_sise = 0.01");
    assert_scenario_fails(&text, 7, Some(1), &["unknown field `step_sise`"]);
}

#[test]
fn scenario_with_bad_value_type() {
    let text = GOOD.replace("stop = 0.5", "stop = \"half a second\"");
    assert_scenario_fails(&text, 6, Some(8), &["invalid type"]);
}

#[test]
fn scenario_with_unknown_variable() {
    let text = GOOD.replace(
        "record = [\"integrator.y\"]",
        "record = [\"integrator.yy\"]",
    );
    assert_scenario_fails(
        &text,
        3,
        Some(11),
        &["unknown variable 'yy'", "did you mean 'y'"],
    );
}

#[test]
fn scenario_with_unknown_start_variable() {
    let text = GOOD.replace("start = { kind = 2 }", "start = { knd = 2 }");
    assert_scenario_fails(&text, 12, Some(11), &["unknown variable 'knd'", "'kind'"]);
}

#[test]
fn scenario_with_bad_start_value() {
    let text = GOOD.replace("start = { kind = 2 }", "start = { kind = 2.5 }");
    assert_scenario_fails(&text, 12, Some(18), &["kind", "Integer", "2.5"]);
}

#[test]
fn connection_to_unknown_variable() {
    let text = GOOD.replace("clock.y -> integrator.u", "clock.y -> integrator.input");
    assert_scenario_fails(&text, 2, Some(16), &["unknown variable 'input'"]);
}

#[test]
fn connection_to_unknown_instance() {
    let text = GOOD.replace("clock.y -> integrator.u", "clock.y -> integrater.u");
    assert_scenario_fails(
        &text,
        2,
        Some(16),
        &[
            "no instance named 'integrater'",
            "did you mean 'integrator'",
        ],
    );
}

#[test]
fn connection_between_incompatible_types() {
    let text = GOOD.replace("clock.y -> integrator.u", "clock.positive -> integrator.u");
    assert_scenario_fails(
        &text,
        2,
        Some(16),
        &["incompatible types", "Boolean", "Real"],
    );
}

#[test]
fn connection_from_an_input() {
    let text = GOOD.replace("clock.y -> integrator.u", "clock.u -> integrator.u");
    assert_scenario_fails(&text, 2, Some(16), &["'clock.u' is not an output"]);
}

#[test]
fn scenario_syntax_error() {
    let text = GOOD.replace("[experiment]", "[experiment");
    assert_scenario_fails(&text, 5, None, &[]);
}

#[test]
fn scenario_with_missing_fmu() {
    let text = GOOD.replace(
        "fmu = \"Toy.fmu\"\nstart = { kind = 3 }",
        "fmu = \"Missing.fmu\"\nstart = { kind = 3 }",
    );
    assert_scenario_fails(&text, 16, Some(7), &["Missing.fmu", "cannot open the FMU"]);
}

#[test]
fn scenario_step_not_dividing_the_interval() {
    let text = GOOD.replace("step = 0.01", "step = 0.3");
    // The toy FMU accepts a variable step, but the scenario did not ask for one.
    assert_scenario_fails(&text, 5, Some(1), &["not a whole number of steps"]);
}

#[test]
fn scenario_output_interval_not_a_whole_number_of_steps() {
    let text = GOOD.replace("step = 0.01", "step = 0.01\noutput_interval = 0.025");
    assert_scenario_fails(
        &text,
        8,
        Some(19),
        &["output_interval = 0.025 is not a whole number of communication steps of 0.01"],
    );
    // Nor of a step of the schedule.
    let text = GOOD.replace(
        "step = 0.01",
        "step = 0.01\noutput_interval = 0.05\nstep_schedule = [{ from = 0.25, step = 0.02 }]",
    );
    assert_scenario_fails(
        &text,
        8,
        Some(19),
        &["0.05 is not a whole number", "of 0.02"],
    );
}

#[test]
fn scenario_step_schedule_stretch_not_a_whole_number_of_its_steps() {
    let schedule = "step = 0.01\nstep_schedule = [{ from = 0.25, step = 0.003 }]";
    let text = GOOD.replace("step = 0.01", schedule);
    // The toy FMU accepts a changing step; only variable_step shortens the last one.
    assert_scenario_fails(
        &text,
        5,
        Some(1),
        &["the interval [0.25, 0.5] is not a whole number of steps of 0.003"],
    );
    let (dir, _) = scenario_dir();
    let path = dir.path().join("variable.toml");
    let variable = format!("{schedule}\nvariable_step = true");
    std::fs::write(&path, GOOD.replace("step = 0.01", &variable)).unwrap();
    assert!(Scenario::load(&path, None).is_ok());
}

#[test]
fn simulate_with_unknown_start_variable() {
    let (_dir, fmu) = scenario_dir();
    let (code, _, stderr) = run_cli(&["simulate", fmu.to_str().unwrap(), "--start-value", "Tau=1"]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("unknown variable 'Tau'") && stderr.contains("'T'"),
        "{stderr}"
    );
    let (code, _, stderr) =
        run_cli(&["simulate", fmu.to_str().unwrap(), "--start-value", "T=fast"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("'fast' is not a number"), "{stderr}");
}

#[test]
fn sweep_runs_every_point_in_order() {
    let (dir, _) = scenario_dir();
    let text = format!("{GOOD}\n[sweep]\n\"integrator.x0\" = [0.0, 1.0, 2.0]\n");
    let path = dir.path().join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("sweep.csv");
    let (code, stdout, stderr) = run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--output-file",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (header, rows) = read_csv(&out);
    assert_eq!(header, ["run", "integrator.x0", "time", "integrator.y"]);
    assert_eq!(rows.len(), 3 * 51);
    for (run, chunk) in rows.chunks(51).enumerate() {
        assert_eq!(chunk[0][0], run as f64);
        assert_eq!(chunk[0][3], run as f64, "x0 is the start");
        assert!((chunk[50][3] - run as f64 - 1e-4 * 50.0 * 51.0 / 2.0).abs() < 1e-12);
    }
}
