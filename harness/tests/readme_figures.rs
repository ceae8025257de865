//! The README's result figures are those of a fresh `harness reproduce` on its
//! defaults (128 plants, seed 2019), rounded as the README prints them, and the
//! report's Table 1 is the one in `table1.json`.
//!
//! The study runs once, as the README's command does: about 20 s in a release
//! build, a few minutes in a debug one. On a failure the message gives the phrase
//! the README should contain.
// Test scaffolding: a missing output or field should stop the test with its message.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use harness::study::{paper_table1, FaultCase, Mode, Norms};
use serde_json::Value;
use support::*;

/// The README section whose every decimal figure must come from the outputs.
const RESULTS_HEADING: &str = "## What the study gives";

/// Decimal numbers of that section that are the paper's problem, not results: the
/// fault range ka, ks in [0.4, 0.6] and the 1.6 dB M-circle of Eq. (6).
const PROBLEM_CONSTANTS: [&str; 3] = ["0.4", "0.6", "1.6"];

/// Table 1's columns in the README's order.
const COLUMNS: [(Mode, FaultCase); 4] = [
    (Mode::Passive, FaultCase::Fixed),
    (Mode::Passive, FaultCase::Varying),
    (Mode::Scheduling, FaultCase::Fixed),
    (Mode::Scheduling, FaultCase::Varying),
];

fn read_json(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs of whitespace become one space, so a phrase may wrap in the README.
fn normalize(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, got {v}"))
}

/// The outputs of one study.
struct Outputs {
    table1: Value,
    summary: Value,
    qft: Value,
    report: String,
    stdout: Value,
}

impl Outputs {
    fn norms(&self, mode: Mode, case: FaultCase) -> Norms {
        let n = &self.table1[mode.name()][case.name()];
        Norms {
            norm1: f(&n["norm1"]),
            norm2: f(&n["norm2"]),
        }
    }

    fn group(&self, mode: Mode, case: FaultCase) -> &Value {
        self.summary["groups"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["mode"] == mode.name() && g["case"] == case.name())
            .unwrap_or_else(|| panic!("summary.json lacks {mode:?}/{case:?}"))
    }

    /// Scheduling minus passive, computed here from `table1.json`.
    fn difference(&self, case: FaultCase) -> Norms {
        let (s, p) = (
            self.norms(Mode::Scheduling, case),
            self.norms(Mode::Passive, case),
        );
        Norms {
            norm1: s.norm1 - p.norm1,
            norm2: s.norm2 - p.norm2,
        }
    }

    fn qft_case(&self, name: &str) -> &Value {
        self.qft["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["case"] == name)
            .unwrap_or_else(|| panic!("qft_all.json lacks case {name}"))
    }
}

fn paper_difference(case: FaultCase) -> Norms {
    let s = paper_table1(Mode::Scheduling, case).unwrap();
    let p = paper_table1(Mode::Passive, case).unwrap();
    Norms {
        norm1: s.norm1 - p.norm1,
        norm2: s.norm2 - p.norm2,
    }
}

/// The validation of one spec (by the start of its label) in a qft case.
fn spec<'a>(case: &'a Value, label_start: &str) -> &'a Value {
    case["validation"]["specs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["label"].as_str().unwrap().starts_with(label_start))
        .unwrap_or_else(|| panic!("no spec {label_start} in {}", case["case"]))
}

/// Phrases of the results section, from the outputs.
fn results_phrases(o: &Outputs) -> Vec<String> {
    let mut out = Vec::new();
    let plants = o.summary["plants"].as_array().unwrap().len();
    out.push(format!(
        "(default draw: {plants} plants, seed {})",
        o.summary["config"]["seed"]
    ));

    let row = |name: &str, cell: &dyn Fn(Mode, FaultCase) -> String| {
        let cells: Vec<String> = COLUMNS.iter().map(|&(m, c)| cell(m, c)).collect();
        format!("| {name} | {} |", cells.join(" | "))
    };
    out.push(row("paper", &|m, c| {
        let n = paper_table1(m, c).unwrap();
        format!("{} / {}", n.norm1, n.norm2)
    }));
    out.push(row("this project", &|m, c| {
        let n = o.norms(m, c);
        format!("{:.2} / {:.3}", n.norm1, n.norm2)
    }));

    let (df, dv) = (
        o.difference(FaultCase::Fixed),
        o.difference(FaultCase::Varying),
    );
    let (pf, pv) = (
        paper_difference(FaultCase::Fixed),
        paper_difference(FaultCase::Varying),
    );
    out.push(format!(
        "Scheduling minus passive: {:.2} / {:.3} (fixed) and {:.2} / {:.3} (varying); the paper's {:.1} / {:.2} and {:.1} / {:.2}.",
        df.norm1, df.norm2, dv.norm1, dv.norm2, pf.norm1, pf.norm2, pv.norm1, pv.norm2
    ));

    let settle = |mode: Mode, label: &str| {
        let g = o.group(mode, FaultCase::Fixed);
        let (d, fault) = (&g["disturbance"], &g["fault"]);
        let violates = d["met"] != g["runs"] || fault["met"] != g["runs"];
        format!(
            "{label} {:.2} s / {:.2} s{}",
            f(&d["worst_settle"]),
            f(&fault["worst_settle"]),
            if violates { " (violates)" } else { "" }
        )
    };
    out.push(format!(
        "Worst settling over the {plants} plants after the disturbance / after the fixed fault: {}, {}, {};",
        settle(Mode::FaultFree, "fault-free G"),
        settle(Mode::Passive, "passive Gf"),
        settle(Mode::Scheduling, "scheduling"),
    ));

    let sched: Vec<&Value> = FaultCase::ALL
        .iter()
        .map(|&c| &o.group(Mode::Scheduling, c)["detection"])
        .collect();
    let min = sched
        .iter()
        .map(|d| f(&d["delay_min"]))
        .fold(f64::INFINITY, f64::min);
    let max = sched.iter().map(|d| f(&d["delay_max"])).fold(0.0, f64::max);
    let early: u64 = sched
        .iter()
        .map(|d| d["false_detections"].as_u64().unwrap() + d["missed"].as_u64().unwrap())
        .sum();
    out.push(format!(
        "the scheduling controller detects the fault {:.1}-{:.1} ms after its onset {}",
        1e3 * min,
        1e3 * max,
        if early == 0 {
            "and never before it.".to_owned()
        } else {
            format!("but {early} runs were detected early or not at all.")
        }
    ));

    let (free, faulty) = (o.qft_case("fault-free"), o.qft_case("faulty"));
    out.push(format!(
        "smallest gains {:.2} (fault-free) and {:.2} (faults in",
        f(&free["design"]["min_gain"]),
        f(&faulty["design"]["min_gain"])
    ));
    let passes = |c: &Value| {
        c["loop_check"]["passes"] == true
            && c["validation"]["specs"]
                .as_array()
                .unwrap()
                .iter()
                .all(|s| s["passes_design"] == true)
    };
    out.push(format!(
        "at the {} design frequencies G = {} and Gf = {} {}",
        free["design"]["per_frequency"].as_array().unwrap().len(),
        f(&free["gain"]),
        f(&faulty["gain"]),
        if passes(free) && passes(faulty) {
            "pass"
        } else {
            "do not both pass"
        }
    ));
    let (t_free, t_faulty) = (spec(free, "|L/(1+L)|"), spec(faulty, "|L/(1+L)|"));
    let relation = match (
        t_free["passes_dense"] == true,
        t_faulty["passes_dense"] == true,
    ) {
        (true, false) => "above",
        (true, true) => "both below",
        _ => "G also above",
    };
    out.push(format!(
        "a dense grid finds max |T| of {:.2} dB for G and {:.2} dB for Gf ({relation} the 1.6 dB M-circle",
        f(&t_free["dense"]["value_db"]),
        f(&t_faulty["dense"]["value_db"])
    ));
    out.push(format!(
        "max |S|/Bd {:.3} and {:.3}; switching condition (4) {:.1} degrees.",
        f(&spec(free, "|1/(1+L)|")["dense"]["ratio"]),
        f(&spec(faulty, "|1/(1+L)|")["dense"]["ratio"]),
        f(&o.qft["switching"]["max_deg"])
    ));
    out
}

/// Phrases of the paragraph under Figure 8.
fn figure8_phrases(o: &Outputs) -> Vec<String> {
    let cfg = &o.summary["config"];
    let free = o.group(Mode::FaultFree, FaultCase::Fixed);
    let leaves = f(&free["fault"]["worst_settle"]) > f(&cfg["settle_within"])
        || free["fault"]["not_settled"] != 0;
    let settle = [Mode::Passive, Mode::Scheduling]
        .iter()
        .map(|&m| f(&o.group(m, FaultCase::Fixed)["fault"]["worst_settle"]))
        .fold(0.0, f64::max);
    let sched = &o.group(Mode::Scheduling, FaultCase::Fixed)["detection"];
    vec![
        format!(
            "the fault-free design G {} the ±{:.3} band for more than {} s",
            if leaves { "leaves" } else { "does not leave" },
            f(&cfg["settle_band"]) * f(&cfg["disturbance_amplitude"]),
            f(&cfg["settle_within"])
        ),
        format!(
            "(which switched to Gf about {:.1} ms after the fault) settle within {settle:.2} s",
            1e3 * f(&sched["delay_median"])
        ),
    ]
}

/// `text` from `heading` to the next heading of the same level.
fn section<'a>(text: &'a str, heading: &str) -> &'a str {
    let start = text
        .find(heading)
        .unwrap_or_else(|| panic!("README.md has no section {heading:?}"));
    let rest = &text[start + heading.len()..];
    let end = rest
        .find("\n## ")
        .map_or(text.len(), |i| start + heading.len() + i);
    &text[start..end]
}

/// Byte ranges of the decimal numbers (`12.50`, `-0.230`) in `text`.
fn decimals(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_digit()) {
            let start = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
                i += 1;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

/// Every phrase occurs in `text`; returns the byte ranges they cover.
fn check_phrases(text: &str, phrases: &[String], missing: &mut Vec<String>) -> Vec<(usize, usize)> {
    let mut covered = Vec::new();
    for p in phrases {
        let mut found = false;
        for (i, _) in text.match_indices(p.as_str()) {
            covered.push((i, i + p.len()));
            found = true;
        }
        if !found {
            missing.push(p.clone());
        }
    }
    covered
}

/// The study's own report and the command's JSON give Table 1 and its differences as
/// `table1.json` does.
fn check_report(o: &Outputs) {
    for mode in [Mode::Passive, Mode::Scheduling, Mode::FaultFree] {
        for case in FaultCase::ALL {
            let n = o.norms(mode, case);
            let row = format!("| {} | {} | {:.2} | ", mode.name(), case.name(), n.norm1);
            let line = o
                .report
                .lines()
                .find(|l| l.starts_with(&row))
                .unwrap_or_else(|| panic!("report.md has no Table 1 row starting {row:?}"));
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            assert_eq!(cells[6], format!("{:.3}", n.norm2), "report.md: {line}");
        }
    }
    for case in FaultCase::ALL {
        let d = o.difference(case);
        let p = paper_difference(case);
        let row = format!(
            "| {} | {:.2} | {:.2} | {:.3} | {:.2} |",
            case.name(),
            d.norm1,
            p.norm1,
            d.norm2,
            p.norm2
        );
        assert!(
            o.report.contains(&row),
            "report.md lacks the difference row {row:?}"
        );
        let printed = o.stdout["differences"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["case"] == case.name())
            .unwrap();
        // Both from the same norms; JSON may round a last bit either way.
        for (got, want) in [(&printed["norm1"], d.norm1), (&printed["norm2"], d.norm2)] {
            assert!(
                (f(got) - want).abs() <= 1e-12 * want.abs(),
                "{case:?}: the command printed {got}, table1.json gives {want}"
            );
        }
    }
}

#[test]
fn readme_figures_are_those_of_a_fresh_study() {
    let out = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = run_cli(&[
        "--json",
        "reproduce",
        "--fmus",
        fmus_dir().to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let o = Outputs {
        table1: read_json(&out.path().join("table1.json")),
        summary: read_json(&out.path().join("summary.json")),
        qft: read_json(&out.path().join("qft/qft_all.json")),
        report: std::fs::read_to_string(out.path().join("report.md")).unwrap(),
        stdout: serde_json::from_str(&stdout).unwrap(),
    };
    assert_eq!(o.stdout["failed"], 0, "{stdout}");
    check_report(&o);

    let readme = std::fs::read_to_string(workspace().join("README.md")).unwrap();
    let mut missing = Vec::new();
    check_phrases(&normalize(&readme), &figure8_phrases(&o), &mut missing);
    let results = normalize(section(&readme, RESULTS_HEADING));
    let covered = check_phrases(&results, &results_phrases(&o), &mut missing);
    assert!(
        missing.is_empty(),
        "README.md should contain, from a fresh `harness reproduce`:\n{}",
        missing.join("\n")
    );
    let unchecked: Vec<&str> = decimals(&results)
        .into_iter()
        .filter(|&(a, b)| !covered.iter().any(|&(s, e)| s <= a && b <= e))
        .map(|(a, b)| &results[a..b])
        .filter(|n| !PROBLEM_CONSTANTS.contains(n))
        .collect();
    assert!(
        unchecked.is_empty(),
        "figures in README.md's {RESULTS_HEADING:?} that no output backs: {unchecked:?}"
    );
}

#[test]
fn decimals_are_found_with_their_extent() {
    let text = "a 12.50 / -0.230, 17 and 3.8-5.0 ms; 1.";
    let found: Vec<&str> = decimals(text)
        .into_iter()
        .map(|(a, b)| &text[a..b])
        .collect();
    assert_eq!(found, ["12.50", "0.230", "3.8", "5.0"]);
}
