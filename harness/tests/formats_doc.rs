//! docs/formats.md documents every key the scenario reader, the QFT problem reader and
//! the SSP annotation reader accept, and nothing else; a missing FMU's error says how
//! its path resolves.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::collections::BTreeSet;
use std::path::Path;

use cosim::scenario::Scenario;
use cosim::ssp::ANNOTATION_ATTRIBUTES;
use qft::problem::Problem;

fn doc() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/formats.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The lines of the `## ` part whose heading starts with `heading`.
fn part<'a>(doc: &'a str, heading: &str) -> Vec<&'a str> {
    let mut lines = doc.lines().skip_while(|l| !l.starts_with(heading));
    let first = lines.next().unwrap_or_else(|| panic!("no part {heading}"));
    std::iter::once(first)
        .chain(lines.take_while(|l| !l.starts_with("## ")))
        .collect()
}

/// The keys of the table rows (`` | `key` | ``) between the line starting with
/// `start` and the next line starting with `end`.
fn rows(lines: &[&str], start: &str, end: &str) -> BTreeSet<String> {
    lines
        .iter()
        .skip_while(|l| !l.starts_with(start))
        .skip(1)
        .take_while(|l| !l.starts_with(end))
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(str::to_owned)
        .collect()
}

/// The fields a reader lists in its error `e` about the unknown key `zz_unknown`.
fn expected_fields(e: &str) -> BTreeSet<String> {
    let (_, expected) = e
        .split_once("zz_unknown")
        .and_then(|(_, rest)| rest.split_once("expected"))
        .unwrap_or_else(|| panic!("no list of fields in: {e}"));
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect()
}

/// The fields the scenario reader accepts where `text` has `zz_unknown`.
fn scenario_keys(text: &str) -> BTreeSet<String> {
    let e = Scenario::parse(Path::new("t.toml"), text, None)
        .expect_err("an unknown key is an error")
        .to_string();
    expected_fields(&e)
}

const INSTANCE: &str = "[[instance]]\nname = \"a\"\nfmu = \"a.fmu\"\n";

#[test]
fn every_scenario_key_is_documented_and_every_documented_key_accepted() {
    let doc = doc();
    let scenario = part(&doc, "## Scenario files");
    let top = scenario_keys(&format!("zz_unknown = 1\n{INSTANCE}"));
    let experiment = scenario_keys(&format!("[experiment]\nzz_unknown = 1\n{INSTANCE}"));
    let step_change = scenario_keys(&format!(
        "[experiment]\nstep_schedule = [{{ from = 1.0, step = 1e-4, zz_unknown = 1 }}]\n{INSTANCE}"
    ));
    let instance = scenario_keys(&format!("{INSTANCE}zz_unknown = 1\n"));
    let monte_carlo = scenario_keys(&format!("[monte_carlo]\nzz_unknown = 1\n{INSTANCE}"));
    let distribution = scenario_keys(&format!(
        "[monte_carlo]\nruns = 1\nvary = {{ \"a.x\" = {{ dist = \"uniform\", zz_unknown = 1 }} }}\n{INSTANCE}"
    ));
    let metric = scenario_keys(&format!("{INSTANCE}[[metric]]\nzz_unknown = 1\n"));
    assert!(top.contains("sweep") && experiment.contains("step_schedule"));
    assert!(monte_carlo.contains("vary") && distribution.contains("sd") && metric.contains("band"));
    let sections = [
        ("### Top level", top, "### "),
        ("### `[experiment]`", &experiment | &step_change, "### "),
        ("### `[[instance]]`", instance, "### "),
        ("### `[monte_carlo]`", monte_carlo, "Each distribution"),
        ("Each distribution", distribution, "### "),
        ("### `[[metric]]`", metric, "### "),
    ];
    for (heading, keys, end) in sections {
        assert_eq!(rows(&scenario, heading, end), keys, "{heading}");
    }
}

/// The fields the problem reader accepts when `at` in the paper's file is replaced by
/// `by`, which holds `zz_unknown`.
fn problem_keys(at: &str, by: &str) -> BTreeSet<String> {
    assert!(Problem::PAPER_TOML.contains(at), "{at}");
    let src = Problem::PAPER_TOML.replacen(at, by, 1);
    expected_fields(&Problem::from_toml(&src, "p.toml").unwrap_err().to_string())
}

/// The same for an unknown key right under the table header `name`.
fn problem_section_keys(name: &str) -> BTreeSet<String> {
    let header = format!("{name}\n");
    problem_keys(&header, &format!("{header}zz_unknown = 1\n"))
}

#[test]
fn every_problem_key_is_documented_and_every_documented_key_accepted() {
    let doc = doc();
    let problem = part(&doc, "## QFT problem files");
    let top = problem_keys("name = ", "zz_unknown = 1\nname = ");
    let parameter = problem_keys(
        "{ name = \"k\",  range = [0.2, 0.8] }",
        "{ name = \"k\", range = [0.2, 0.8], zz_unknown = 1 }",
    );
    let quadratic = problem_keys(
        "{ w = 27.89, zeta = 0.1992 }",
        "{ w = 27.89, zeta = 0.1992, zz_unknown = 1 }",
    );
    assert!(top.contains("validation") && parameter.contains("nominal"));
    let sections = [
        ("### Top level", top),
        (
            "### `[plant]`",
            &problem_section_keys("[plant]") | &parameter,
        ),
        ("### `[template]`", problem_section_keys("[template]")),
        ("### `[[spec]]`", problem_section_keys("[[spec]]")),
        (
            "### `[controller]`",
            &problem_section_keys("[controller]") | &quadratic,
        ),
        ("### `[[case]]`", problem_section_keys("[[case]]")),
        ("### `[switching]`", problem_section_keys("[switching]")),
        ("### `[validation]`", problem_section_keys("[validation]")),
    ];
    for (heading, keys) in sections {
        assert_eq!(rows(&problem, heading, "#"), keys, "{heading}");
    }
}

#[test]
fn every_annotation_attribute_is_documented_and_every_documented_one_read() {
    let doc = doc();
    let ssp = part(&doc, "## The harness annotation");
    for (element, attributes) in ANNOTATION_ATTRIBUTES {
        let documented = rows(&ssp, &format!("`<h:{element}>`"), "`<h:");
        let read: BTreeSet<String> = attributes.iter().map(|a| a.to_string()).collect();
        assert_eq!(documented, read, "<h:{element}>");
    }
}

/// A copied scenario whose relative FMU path no longer resolves: the error says the
/// path is relative to the scenario file, where that led, and how to point elsewhere.
#[test]
fn a_missing_fmu_names_the_resolved_path_and_the_ways_out() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("copy.toml");
    let text = "[[instance]]\nname = \"plant\"\nfmu = \"../target/fmu/PiezoBeam.fmu\"\n";
    std::fs::write(&scenario, text).unwrap();
    let e = Scenario::load(&scenario, None).unwrap_err().to_string();
    let parent = std::path::absolute(dir.path()).unwrap();
    let resolved = parent.parent().unwrap().join("target/fmu/PiezoBeam.fmu");
    for needle in [
        "instance 'plant'",
        "cannot open the FMU",
        "relative to the scenario file",
        &resolved.display().to_string(),
        "absolute path",
        "--fmus DIR",
    ] {
        assert!(e.contains(needle), "missing {needle:?} in: {e}");
    }
    let fmus = dir.path().join("fmus");
    let e = Scenario::load(&scenario, Some(&fmus))
        .unwrap_err()
        .to_string();
    let looked = std::path::absolute(fmus.join("PiezoBeam.fmu")).unwrap();
    assert!(
        e.contains("--fmus") && e.contains(&looked.display().to_string()),
        "{e}"
    );
}

/// The input file of the doc is read as the doc says, and a column of a type the
/// importer does not exchange is refused by name.
#[test]
fn the_input_file_example_reads() {
    let doc = doc();
    let lines = part(&doc, "## Input files");
    let csv: Vec<&str> = lines
        .iter()
        .skip_while(|l| !l.starts_with("```csv"))
        .skip(1)
        .take_while(|l| !l.starts_with("```"))
        .copied()
        .collect();
    assert!(csv.len() > 1, "the part has a csv example");
    let dir = tempfile::tempdir().unwrap();
    let fmu = cosim::fmi::Fmu::open(support::toy3_fmu(dir.path())).unwrap();
    let path = dir.path().join("in.csv");
    std::fs::write(&path, csv.join("\n")).unwrap();
    cosim::experiment::InputSignals::read(&path, &fmu, 0).unwrap();
    std::fs::write(&path, "time,y32\n0,1\n").unwrap();
    let e = cosim::experiment::InputSignals::read(&path, &fmu, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("'y32'") && e.contains("Float32"), "{e}");
}
