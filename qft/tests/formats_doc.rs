//! docs/formats.md documents every key the problem reader accepts, and nothing else.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeSet;
use std::path::Path;

use qft::problem::Problem;

fn doc() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/formats.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The keys of the table rows (`` | `key` | ``) under the `### ` heading `heading`
/// of the QFT part, up to the next heading.
fn rows(doc: &str, heading: &str) -> BTreeSet<String> {
    doc.lines()
        .skip_while(|l| !l.starts_with("## QFT problem files"))
        .skip_while(|l| *l != heading)
        .skip(1)
        .take_while(|l| !l.starts_with('#'))
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(str::to_owned)
        .collect()
}

/// The fields the reader lists when the paper's file has an unknown key: `at` is
/// replaced by `by`, which holds `zz_unknown`.
fn accepted(at: &str, by: &str) -> BTreeSet<String> {
    assert!(Problem::PAPER_TOML.contains(at), "{at}");
    let src = Problem::PAPER_TOML.replacen(at, by, 1);
    let e = Problem::from_toml(&src, "p.toml").unwrap_err().to_string();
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

fn section(name: &str) -> BTreeSet<String> {
    let header = format!("{name}\n");
    accepted(&header, &format!("{header}zz_unknown = 1\n"))
}

#[test]
fn every_problem_key_is_documented_and_every_documented_key_accepted() {
    let doc = doc();
    let top = accepted("name = ", "zz_unknown = 1\nname = ");
    let parameter = accepted(
        "{ name = \"k\",  range = [0.2, 0.8] }",
        "{ name = \"k\", range = [0.2, 0.8], zz_unknown = 1 }",
    );
    let quadratic = accepted(
        "{ w = 27.89, zeta = 0.1992 }",
        "{ w = 27.89, zeta = 0.1992, zz_unknown = 1 }",
    );
    assert!(top.contains("validation") && parameter.contains("nominal"));
    let sections = [
        ("### Top level", top),
        ("### `[plant]`", &section("[plant]") | &parameter),
        ("### `[template]`", section("[template]")),
        ("### `[[spec]]`", section("[[spec]]")),
        ("### `[controller]`", &section("[controller]") | &quadratic),
        ("### `[[case]]`", section("[[case]]")),
        ("### `[switching]`", section("[switching]")),
        ("### `[validation]`", section("[validation]")),
    ];
    for (heading, keys) in sections {
        assert_eq!(rows(&doc, heading), keys, "{heading}");
    }
}
