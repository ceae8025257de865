//! `harness run`: a scenario file (TOML or SSP).

use std::path::{Path, PathBuf};

use super::{print_json, Failure, Outcome};
use cosim::scenario::{self, Scenario, ScenarioReport, ScenarioRun, Shard};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scenario: a TOML file (docs/formats.md) or an SSP package (.ssp, as
    /// `harness export-ssp` writes).
    pub scenario: PathBuf,
    /// CSV file (default: the scenario's `output_file`, else `<scenario>.csv`);
    /// not for a Monte Carlo scenario, which writes a folder (--out).
    #[arg(long)]
    pub output_file: Option<PathBuf>,
    /// Folder to find the scenario's FMUs in (by file name).
    #[arg(long)]
    pub fmus: Option<PathBuf>,
    /// Monte Carlo scenario: the output folder (default `<scenario>_runs`, with
    /// `--shard K/N` `<scenario>_shard_K_of_N`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Monte Carlo scenario: compute only the runs r with r mod N = K - 1 and
    /// write a shard folder for `harness merge`.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Monte Carlo scenario: worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Monte Carlo scenario: compute the runs in worker processes (one per
    /// thread), so that an FMU that crashes loses only its own run.
    #[arg(long)]
    pub isolate: bool,
    /// Monte Carlo scenario: per-run wall-clock limit in seconds; a run past it
    /// is reported as failed (with --isolate its worker process is killed).
    #[arg(long, allow_hyphen_values = true)]
    pub job_timeout: Option<f64>,
}

pub(super) fn execute(a: &RunArgs, json: bool) -> Outcome {
    let scn = cosim::ssp::load_any(&a.scenario, a.fmus.as_deref())?;
    if let (Some(_), Some(file)) = (&scn.monte_carlo, &a.output_file) {
        return Err(Failure::new(format!(
            "{}: --output-file {}: a Monte Carlo scenario keeps no traces and writes a folder of results; name it with --out DIR",
            a.scenario.display(),
            file.display()
        )));
    }
    if !json {
        if let Some(description) = &scn.description {
            println!("{description}");
        }
    }
    if scn.monte_carlo.is_some() {
        return super::monte_carlo::run(a, &scn, json);
    }
    if a.shard.is_some() || a.out.is_some() || a.isolate || a.job_timeout.is_some() {
        return Err(Failure::new(format!(
            "{}: --shard, --out, --isolate and --job-timeout are for Monte Carlo scenarios (a [monte_carlo] table)",
            a.scenario.display()
        )));
    }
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
    let unset = scn.unconnected_inputs();
    if !unset.is_empty() {
        eprintln!(
            "harness: warning: {}: not connected and given no start value, so held at the FMU's start value: {}",
            a.scenario.display(),
            unset.join(", ")
        );
    }
    let report = scenario::run_scenario(&scn, Some(&output))?;
    let failed: Vec<String> = report
        .runs
        .iter()
        .filter_map(|r| {
            r.error
                .as_ref()
                .map(|e| format!("{}: failed: {e}", run_name(&scn, r)))
        })
        .collect();
    if json {
        print_json(&report)?;
    } else {
        print_report(&a.scenario, &scn, &report);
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
    PathBuf::from(format!("{}.csv", stem(scenario)))
}

/// The scenario file's name without its extension.
pub(super) fn stem(scenario: &Path) -> String {
    scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".to_owned())
}

/// `run 1 (controller.mode = passive, plant.k = 0.3)`: the run and its sweep point.
fn run_name(scn: &Scenario, run: &ScenarioRun) -> String {
    if scn.sweep.is_empty() {
        format!("run {}", run.index)
    } else {
        format!("run {} ({})", run.index, scn.sweep_label(run.index))
    }
}

fn print_report(path: &Path, scn: &Scenario, report: &ScenarioReport) {
    println!(
        "{}: {} run(s) in {:.3} s, output {}",
        path.display(),
        report.runs.len(),
        report.wall_seconds,
        report.output_file.as_ref().map_or_else(
            || "none (no run produced a row)".to_owned(),
            |p| p.display().to_string()
        )
    );
    for r in &report.runs {
        match (&r.summary, &r.error) {
            (Some(s), _) => println!(
                "  {}: {} steps to t = {}, {} rows",
                run_name(scn, r),
                s.steps,
                s.end_time,
                s.rows_written
            ),
            (None, Some(e)) if r.rows_before_failure > 0 => println!(
                "  {}: failed after {} rows (kept in the output): {e}",
                run_name(scn, r),
                r.rows_before_failure
            ),
            (None, Some(e)) => println!("  {}: failed: {e}", run_name(scn, r)),
            (None, None) => {}
        }
    }
}
