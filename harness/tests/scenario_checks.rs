//! Scenario mistakes caught before running, and what a failed run leaves behind.
// Helpers of these tests stop the test with a message on a failed step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::{Path, PathBuf};

use cosim::scenario::Scenario;
use support::*;

/// Writes `text` as `s.toml` next to Toy.fmu.
fn scenario(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    toy_fmu(dir.path());
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// `harness run` into `out`: (exit code, stdout, stderr).
fn run(path: &Path, out: &Path) -> (i32, String, String) {
    run_cli(&[
        "run",
        path.to_str().unwrap(),
        "--output-file",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_start_value_on_an_output_is_refused_when_read() {
    let text = TOY_LOOP.replace("start = { kind = 3 }", "start = { kind = 3, y = 1.0 }");
    let (dir, path) = scenario(&text);
    let err = Scenario::load(&path, None).unwrap_err().to_string();
    assert!(err.contains("s.toml: line 17, column 21"), "{err}");
    assert!(
        err.contains("'integrator.y'") && err.contains("is an output"),
        "{err}"
    );
    let out = dir.path().join("o.csv");
    let (code, _, stderr) = run(&path, &out);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("line 17, column 21"), "{stderr}");
    assert!(!out.exists(), "no output file after a refused scenario");
}

#[test]
fn a_run_failing_before_any_row_leaves_no_file() {
    // T = 0 is refused by the FMU when initialization ends.
    let text = TOY_LOOP.replace("start = { kind = 3 }", "start = { kind = 3, T = 0.0 }");
    let (dir, path) = scenario(&text);
    let out = dir.path().join("o.csv");
    let (code, stdout, stderr) = run(&path, &out);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(stderr.contains("run 0: failed:"), "{stderr}");
    assert!(stdout.contains("output none"), "{stdout}");
    assert!(!out.exists(), "a failed run must not leave an empty CSV");
}

#[test]
fn a_failed_sweep_run_is_named_by_its_values_and_keeps_its_rows() {
    let text = format!("{TOY_LOOP}\n[sweep]\n\"integrator.fail_at_step\" = [-1, 10]\n");
    let (dir, path) = scenario(&text);
    let out = dir.path().join("o.csv");
    let (code, stdout, stderr) = run(&path, &out);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stderr.contains("run 1 (integrator.fail_at_step = 10): failed: "),
        "{stderr}"
    );
    assert!(
        stdout.contains("failed after 11 rows (kept in the output)"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "run,integrator.fail_at_step,time,integrator.y");
    assert_eq!(lines.len(), 1 + 51 + 11, "{csv}");
    assert!(lines[52].starts_with("1,10,"), "{}", lines[52]);
}

#[test]
fn an_unconnected_input_is_named_once_per_scenario() {
    let text = format!("{TOY_LOOP}\n[sweep]\n\"integrator.x0\" = [0.0, 1.0, 2.0]\n");
    let (dir, path) = scenario(&text);
    let (code, stdout, stderr) = run(&path, &dir.path().join("o.csv"));
    assert_eq!(code, 0, "{stdout}{stderr}");
    let warning =
        "not connected and given no start value, so held at the FMU's start value: clock.u\n";
    assert_eq!(stderr.matches(warning).count(), 1, "{stderr}");
    // Given a start value, it is no longer reported.
    let started = TOY_LOOP.replace("start = { kind = 2 }", "start = { kind = 2, u = 0.0 }");
    let scn = Scenario::load(&scenario(&started).1, None).unwrap();
    assert!(scn.unconnected_inputs().is_empty());
}

#[test]
fn an_abbreviated_recorded_variable_gets_a_suggestion() {
    let text = TOY_LOOP.replace("[\"integrator.y\"]", "[\"integrator.pos\"]");
    let (_dir, path) = scenario(&text);
    let err = Scenario::load(&path, None).unwrap_err().to_string();
    assert!(err.contains("line 3, column 11"), "{err}");
    assert!(err.contains("did you mean 'positive'"), "{err}");
}

#[test]
fn sweep_labels_name_enumeration_items() {
    let dir = fmus_dir();
    let text = format!(
        r#"connections = ["plant.ym -> controller.ym", "controller.u -> plant.u"]
[[instance]]
name = "plant"
fmu = "{plant}"
[[instance]]
name = "controller"
fmu = "{controller}"
[sweep]
"controller.mode" = ["scheduling", "passive"]
"plant.k" = [0.3]
"#,
        plant = dir.join("PiezoBeam.fmu").display(),
        controller = dir.join("SchedulingQFT.fmu").display(),
    );
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    let scn = Scenario::load(&path, None).unwrap();
    assert_eq!(
        scn.sweep_label(1),
        "controller.mode = passive, plant.k = 0.3"
    );
    assert_eq!(
        scn.unconnected_inputs(),
        ["plant.d", "plant.ka_ext", "plant.ks_ext", "controller.r"]
    );
}

/// The scenario `text` exported as `loop.ssp` into a new folder.
fn exported(text: &str) -> (tempfile::TempDir, PathBuf) {
    let (dir, path) = scenario(text);
    let ssp = dir.path().join("loop.ssp");
    let (code, _, stderr) = run_cli(&[
        "export-ssp",
        path.to_str().unwrap(),
        "--output-file",
        ssp.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    (dir, ssp)
}

/// A copy of the package `ssp` as `name`, each entry's bytes passed through `edit`
/// with the entry's name.
fn edited_ssp(ssp: &Path, name: &str, edit: impl Fn(&str, Vec<u8>) -> Vec<u8>) -> PathBuf {
    use std::io::{Read, Write};
    let mut archive = zip::ZipArchive::new(std::fs::File::open(ssp).unwrap()).unwrap();
    let edited = ssp.with_file_name(name);
    let mut out = zip::ZipWriter::new(std::fs::File::create(&edited).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        let mut data = Vec::new();
        entry.read_to_end(&mut data).unwrap();
        let data = edit(&name, data);
        out.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        out.write_all(&data).unwrap();
    }
    out.finish().unwrap();
    edited
}

/// The SSD of a package, edited as text.
fn edited_ssd(ssp: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    edited_ssp(ssp, name, |entry, data| {
        if entry == "SystemStructure.ssd" {
            edit(String::from_utf8(data).unwrap()).into_bytes()
        } else {
            data
        }
    })
}

#[test]
fn an_ssp_binding_on_an_output_is_refused_when_read() {
    let (_dir, ssp) = exported(TOY_LOOP);
    // The same package with the integrator's binding of `kind` moved to its output y.
    let edited = edited_ssd(&ssp, "edited.ssp", |text| {
        assert!(
            text.contains(r#"name="kind""#),
            "the exported SSD binds kind"
        );
        text.replace(r#"name="kind""#, r#"name="y""#)
    });
    let err = cosim::ssp::load_any(&edited, None).unwrap_err().to_string();
    assert!(
        err.contains("edited.ssp")
            && err.contains(".y: the variable is an output")
            && err.contains("line "),
        "{err}"
    );
}

/// As a scenario's `output_interval`, the annotation's `outputInterval` must be a
/// whole number of steps.
#[test]
fn an_ssp_output_interval_that_is_not_a_whole_number_of_steps_is_refused() {
    let (_dir, ssp) = exported(TOY_LOOP);
    let edited = edited_ssd(&ssp, "uneven.ssp", |text| {
        assert!(text.contains(r#"stepSize="0.01""#), "{text}");
        text.replacen(
            r#"stepSize="0.01""#,
            r#"stepSize="0.01" outputInterval="0.025""#,
            1,
        )
    });
    let (code, _, stderr) = run_cli(&["run", edited.to_str().unwrap()]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("uneven.ssp (SystemStructure.ssd): line ")
            && stderr.contains(
                r#"outputInterval="0.025" is not a whole number of communication steps of 0.01"#
            ),
        "{stderr}"
    );
}

/// A truncated package is said to be an invalid SSP, and an FMU of it that cannot
/// be opened is named by its entry in the package, not by where it was unpacked.
#[test]
fn a_broken_ssp_is_named_as_a_package_and_by_its_entries() {
    let (dir, ssp) = exported(TOY_LOOP);
    let bytes = std::fs::read(&ssp).unwrap();
    let truncated = dir.path().join("truncated.ssp");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let (code, _, stderr) = run_cli(&["run", truncated.to_str().unwrap()]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("truncated.ssp: not a valid SSP package") && !stderr.contains("FMU"),
        "{stderr}"
    );
    let broken = edited_ssp(&ssp, "broken.ssp", |entry, data| {
        if entry.ends_with(".fmu") {
            b"not an archive".to_vec()
        } else {
            data
        }
    });
    let (code, _, stderr) = run_cli(&["run", broken.to_str().unwrap()]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("component 'clock': resources/Toy.fmu: not an FMU")
            && !stderr.contains("harness-ssp-"),
        "{stderr}"
    );
}

/// A run of a package's FMU that fails names the FMU by its entry in the package.
#[test]
fn a_failed_ssp_run_names_the_fmu_by_its_entry() {
    let failing = TOY_LOOP.replace(
        "start = { kind = 3 }",
        "start = { kind = 3, fail_at_step = 2 }",
    );
    let (dir, ssp) = exported(&failing);
    let (code, stdout, stderr) = run(&ssp, &dir.path().join("o.csv"));
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stderr.contains("instance 'integrator' (Toy (resources/Toy.fmu in ")
            && stderr.contains("loop.ssp))")
            && !stderr.contains("harness-ssp-"),
        "{stderr}"
    );
}

/// `harness run` prints the scenario's description and says it takes SSP packages.
#[test]
fn run_prints_the_description_and_its_help_names_ssp() {
    let (dir, path) = scenario(TOY_LOOP);
    let (code, stdout, stderr) = run(&path, &dir.path().join("o.csv"));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.starts_with("clock into integrator\n"), "{stdout}");
    let (_, help, _) = run_cli(&["run", "--help"]);
    assert!(help.contains("SSP package (.ssp"), "{help}");
    let (_, help, _) = run_cli(&["merge", "--help"]);
    assert!(
        help.contains("Monte Carlo scenario, `harness reproduce` or `harness detect-study`"),
        "{help}"
    );
}
