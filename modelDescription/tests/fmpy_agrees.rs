//! fmpy as an independent judge: what this crate writes, fmpy must accept when the
//! strict check passes and reject when it fails. Runs where `python3` can import fmpy;
//! elsewhere it says so and checks nothing.

// A test crate: its helpers fail the test by panicking.
#![allow(clippy::panic)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use model_description::*;

/// Reads each file with fmpy's full validation; prints "OK" or "ERR <problems>" per file.
const JUDGE: &str = r#"
import sys
from fmpy import read_model_description
for path in sys.argv[1:]:
    try:
        read_model_description(path, validate=True, validate_variable_names=True,
                               validate_model_structure=True)
        print("OK")
    except Exception as e:
        print("ERR " + " | ".join(str(e).splitlines()))
"#;

/// The Python with fmpy: `FMPY_PYTHON` (set by `cargo xtask test`, which then
/// requires the cross-check to run), else `python3` if it can import fmpy.
fn python() -> String {
    std::env::var("FMPY_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

fn fmpy_available() -> bool {
    Command::new(python())
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn judge(paths: &[PathBuf]) -> Vec<String> {
    let out = Command::new(python())
        .arg("-c")
        .arg(JUDGE)
        .args(paths)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3: {e}"));
    assert!(
        out.status.success(),
        "fmpy judge failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect()
}

fn write(dir: &Path, name: &str, md: &ModelDescription) -> PathBuf {
    let path = dir.join(name);
    let xml = md.to_xml().unwrap_or_else(|e| panic!("{name}: {e}"));
    std::fs::write(&path, xml).unwrap_or_else(|e| panic!("{name}: {e}"));
    path
}

#[test]
fn fmpy_accepts_exactly_what_the_strict_check_accepts() {
    if !fmpy_available() {
        assert!(
            std::env::var_os("FMPY_PYTHON").is_none(),
            "FMPY_PYTHON is set but cannot import fmpy"
        );
        eprintln!("fmpy is not importable by python3: cross-check skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut cases: Vec<(String, ModelDescription)> = vec![
        ("everything".into(), everything()),
        ("minimal".into(), minimal()),
    ];
    for name in FIXTURES {
        let md =
            ModelDescription::from_xml(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        cases.push((name.into(), md));
    }
    // Broken on purpose, each in one way fmpy also checks.
    let mut missing_output = minimal();
    missing_output.model_structure.outputs.clear();
    cases.push(("output not in Outputs".into(), missing_output));
    let mut no_start = minimal();
    no_start.model_variables[0].kind = real(None);
    cases.push(("constant without start".into(), no_start));
    let mut bad_unit = minimal();
    bad_unit.model_variables[0].kind = VariableKind::Real(RealVar {
        start: Some(1.0),
        unit: Some("furlong".into()),
        ..Default::default()
    });
    cases.push(("undefined unit".into(), bad_unit));
    let mut duplicate = everything();
    duplicate.model_variables[4].name = "u".into();
    cases.push(("duplicate name".into(), duplicate));
    let mut bad_initial = everything();
    bad_initial.model_variables[4].initial = Some(Initial::Calculated);
    cases.push(("parameter with initial=calculated".into(), bad_initial));

    // Structured names, legal and not.
    let structured = [
        ("x", true),
        ("a.b[1].c[2,3]", true),
        ("der(a.b[1],2)", true),
        ("'quoted (name) [x]'", true),
        ("'it\\'s'", true),
        ("a.'b c'.d", true),
        ("1x", false),
        ("a..b", false),
        ("a[]", false),
        ("der(x", false),
        ("a b", false),
        ("''", false),
        ("x-y", false),
    ];
    for (name, legal) in structured {
        let mut md = minimal();
        md.variable_naming_convention = Some("structured".into());
        md.model_variables[0].name = name.into();
        assert_eq!(md.validate_strict().is_ok(), legal, "{name}");
        cases.push((format!("structured name {name}"), md));
    }
    let structured_legal = structured.iter().filter(|(_, legal)| *legal).count();

    let paths: Vec<PathBuf> = cases
        .iter()
        .enumerate()
        .map(|(i, (_, md))| write(dir.path(), &format!("case{i}.xml"), md))
        .collect();
    let verdicts = judge(&paths);
    assert_eq!(verdicts.len(), cases.len(), "{verdicts:?}");

    let mut accepted = 0;
    for ((name, md), verdict) in cases.iter().zip(&verdicts) {
        let ours = md.validate_strict();
        match (&ours, verdict.starts_with("OK")) {
            (Ok(()), true) => accepted += 1,
            (Err(_), false) => {}
            _ => panic!("{name}: strict check says {ours:?}, fmpy says {verdict}"),
        }
    }
    // everything, minimal, decay, oscillator, passthrough, tool_export, legal names.
    assert_eq!(accepted, 6 + structured_legal, "{verdicts:?}");
}
