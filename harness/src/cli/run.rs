//! `harness run`: a scenario file (TOML or SSP).

use std::path::{Path, PathBuf};

use super::{print_json, Failure, Outcome};
use cosim::scenario::{self, Scenario, ScenarioReport};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// CSV file (default: the scenario's `output_file`, else `<scenario>.csv`).
    #[arg(long)]
    pub output_file: Option<PathBuf>,
    /// Folder to find the scenario's FMUs in (by file name).
    #[arg(long)]
    pub fmus: Option<PathBuf>,
}

pub(super) fn execute(a: &RunArgs, json: bool) -> Outcome {
    let scn = cosim::ssp::load_any(&a.scenario, a.fmus.as_deref())?;
    let output = a
        .output_file
        .clone()
        .or_else(|| scn.output_file.clone())
        .unwrap_or_else(|| default_output(&a.scenario));
    let ordering = ordering_note(&scn);
    if json {
        if !scn.ordering_given {
            eprintln!("note: {ordering}");
        }
    } else {
        println!("{ordering}");
    }
    let report = scenario::run_scenario(&scn, Some(&output))?;
    let failed: Vec<String> = report
        .runs
        .iter()
        .filter_map(|r| r.error.as_ref().map(|e| format!("run {}: {e}", r.index)))
        .collect();
    if json {
        print_json(&report)?;
    } else {
        print_report(&a.scenario, &output, &report);
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::new(failed.join("\n")))
    }
}

/// Which ordering the run steps with, and whether the file chose it: a file without
/// one runs with the default, which changes results, so it is said.
fn ordering_note(scn: &Scenario) -> String {
    let name = scn.spec.ordering.name();
    if scn.ordering_given {
        format!("ordering: {name}")
    } else {
        format!(
            "ordering: {name} (the default; the file sets none: `ordering` in [experiment], \
             or the SSP annotation's ordering attribute)"
        )
    }
}

/// `<scenario>.csv` in the working folder.
fn default_output(scenario: &Path) -> PathBuf {
    PathBuf::from(format!(
        "{}.csv",
        scenario
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned())
    ))
}

fn print_report(scenario: &Path, output: &Path, report: &ScenarioReport) {
    println!(
        "{}: {} run(s) in {:.3} s, output {}",
        scenario.display(),
        report.runs.len(),
        report.wall_seconds,
        output.display()
    );
    for r in &report.runs {
        let point: Vec<String> = r.sweep.iter().map(|(n, v)| format!("{n} = {v}")).collect();
        match (&r.summary, &r.error) {
            (Some(s), _) => println!(
                "  run {}{}: {} steps to t = {}, {} rows",
                r.index,
                if point.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", point.join(", "))
                },
                s.steps,
                s.end_time,
                s.rows_written
            ),
            (None, Some(e)) => println!("  run {}: failed: {e}", r.index),
            (None, None) => {}
        }
    }
}
