//! Running a scenario: every point of its sweep, into one CSV.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::Scenario;
use crate::batch::{self, BatchOptions};
use crate::error::{Error, Result};
use crate::experiment::{self, create_output, run_system, CsvRecorder, RunSummary};
use crate::master::{System, Value};

/// A value as the CSV writes it (Booleans as 0 or 1).
pub(super) fn value_text(v: &Value) -> String {
    match v {
        Value::Real(x) => format!("{x}"),
        Value::Integer(i) => format!("{i}"),
        Value::Boolean(b) => format!("{}", u8::from(*b)),
        Value::String(s) => s.clone(),
    }
}

/// What [`run_scenario`] did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScenarioReport {
    /// The scenario's file.
    pub scenario: PathBuf,
    /// Where the CSV went, if anywhere.
    pub output_file: Option<PathBuf>,
    /// Every run, in run order.
    pub runs: Vec<ScenarioRun>,
    /// Wall-clock time of all runs.
    pub wall_seconds: f64,
}

/// One run of a scenario: a point of its sweep.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScenarioRun {
    /// The run's number, from 0.
    pub index: usize,
    /// `(instance.variable, value)` of the sweep's point.
    pub sweep: Vec<(String, String)>,
    /// What the run did, if it completed.
    pub summary: Option<RunSummary>,
    /// Why it did not.
    pub error: Option<String>,
    /// Rows a failed run wrote before it failed; they are kept in the CSV.
    pub rows_before_failure: u64,
}

/// Runs every sweep point (in parallel, results in run order) and writes one CSV:
/// with a sweep, its leading columns are `run` and the swept variables. Rows of
/// the runs that completed, and those a failed run computed before it failed,
/// are written even when another run fails; when no run produced a row, no file
/// is written (the report's `output_file` is `None`), so that a failure does not
/// leave an empty file that looks like a result.
pub fn run_scenario(scenario: &Scenario, output: Option<&Path>) -> Result<ScenarioReport> {
    let clock = std::time::Instant::now();
    let shared = Arc::new(scenario.clone());
    let indices: Arc<[usize]> = (0..scenario.run_count()).collect();
    let results = batch::run(
        indices,
        &BatchOptions::default(),
        || (),
        move |(), &index| Ok::<_, String>(run_point(&shared, index)),
    )?;
    let runs: Vec<(ScenarioRun, Vec<u8>)> = results
        .into_iter()
        .enumerate()
        .map(|(index, r)| {
            r.unwrap_or_else(|error| {
                let run = ScenarioRun {
                    index,
                    sweep: sweep_text(scenario, index),
                    summary: None,
                    error: Some(error),
                    rows_before_failure: 0,
                };
                (run, Vec::new())
            })
        })
        .collect();

    let produced = runs.iter().any(|(_, bytes)| !bytes.is_empty());
    let output_file = output
        .map(Path::to_path_buf)
        .or_else(|| scenario.output_file.clone())
        .filter(|_| produced);
    if let Some(path) = &output_file {
        let mut out = create_output(path)?;
        out.write_all(&header(scenario)?)
            .map_err(|e| Error::io(path, "cannot write the output file", e))?;
        for (_, bytes) in &runs {
            out.write_all(bytes)
                .map_err(|e| Error::io(path, "cannot write the output file", e))?;
        }
        out.flush()
            .map_err(|e| Error::io(path, "cannot write the output file", e))?;
    }
    Ok(ScenarioReport {
        scenario: scenario.path.clone(),
        output_file,
        runs: runs.into_iter().map(|(r, _)| r).collect(),
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The swept values of run `index` as text.
fn sweep_text(scenario: &Scenario, index: usize) -> Vec<(String, String)> {
    scenario
        .sweep_point(index)
        .iter()
        .map(|(n, v)| (n.clone(), value_text(v)))
        .collect()
}

/// The CSV's header line: with a sweep, `run` and the swept variables first.
fn header(scenario: &Scenario) -> Result<Vec<u8>> {
    let prefix_columns: Vec<String> = if scenario.sweep.is_empty() {
        Vec::new()
    } else {
        std::iter::once("run".to_owned())
            .chain(scenario.sweep.iter().map(|(n, _)| n.clone()))
            .collect()
    };
    let mut writer = csv::WriterBuilder::new().from_writer(Vec::new());
    let context = || scenario.path.display().to_string();
    writer
        .write_record(experiment::header(&prefix_columns, &scenario.record))
        .map_err(|e| Error::config(context(), format!("writing CSV: {e}")))?;
    writer
        .into_inner()
        .map_err(|e| Error::config(context(), format!("writing CSV: {e}")))
}

/// Run `index`: its report and its CSV rows.
fn run_point(scenario: &Scenario, index: usize) -> (ScenarioRun, Vec<u8>) {
    let sweeping = !scenario.sweep.is_empty();
    let sweep = sweep_text(scenario, index);
    let prefix: Vec<String> = if sweeping {
        std::iter::once(index.to_string())
            .chain(sweep.iter().map(|(_, v)| v.clone()))
            .collect()
    } else {
        Vec::new()
    };
    let mut buffer = Vec::new();
    let outcome = run_one(scenario, index, prefix, &mut buffer);
    let (summary, error, rows_before_failure) = match outcome {
        Ok(s) => (Some(s), None, 0),
        // One line per row: the rows hold numbers only.
        Err(e) => (
            None,
            Some(scenario.in_messages(e.to_string())),
            line_count(&buffer),
        ),
    };
    let run = ScenarioRun {
        index,
        sweep,
        summary,
        error,
        rows_before_failure,
    };
    (run, buffer)
}

fn line_count(bytes: &[u8]) -> u64 {
    bytes.iter().filter(|&&b| b == b'\n').count() as u64
}

fn run_one(
    scenario: &Scenario,
    index: usize,
    prefix: Vec<String>,
    buffer: &mut Vec<u8>,
) -> Result<RunSummary> {
    let spec = scenario.spec_for(index);
    let exp = &scenario.experiment;
    let mut system = System::instantiate(&spec, exp.start, Some(exp.stop), exp.tolerance)?;
    system.initialize()?;
    let mut recorder = Some(CsvRecorder::new(
        &mut *buffer,
        &system,
        &scenario.record,
        None,
        prefix,
    )?);
    let summary = run_system(&mut system, exp, &mut recorder);
    drop(recorder);
    let summary = summary?;
    system.terminate()?;
    Ok(summary)
}
