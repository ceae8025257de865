//! `harness simulate`: one FMU alone, with fmusim's options.

use std::path::{Path, PathBuf};

use super::{print_json, Outcome};
use cosim::error::{Error, Result};
use cosim::fmi::{Causality, Fmu, InstanceOptions, WireType};
use cosim::master::{InstanceSpec, Ordering, System, SystemSpec};
use cosim::run::{self, CsvRecorder, Experiment, InputSignals};

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The FMU (.fmu archive or unpacked folder).
    pub fmu: PathBuf,
    /// Start time (default: the FMU's default experiment, else 0).
    #[arg(long, allow_hyphen_values = true)]
    pub start_time: Option<f64>,
    /// Stop time (default: the FMU's default experiment, else 1).
    #[arg(long, allow_hyphen_values = true)]
    pub stop_time: Option<f64>,
    /// Output interval (default: the step size); without --step-size, also the
    /// communication step, as in fmusim and fmpy.
    #[arg(long, allow_hyphen_values = true)]
    pub output_interval: Option<f64>,
    /// Communication step (default: the output interval, else the FMU's default
    /// stepSize, else (stop - start) / 500); the output interval must be a whole
    /// number of steps.
    #[arg(long, allow_hyphen_values = true)]
    pub step_size: Option<f64>,
    /// Start value, `name=value`; repeatable.
    #[arg(long = "start-value", value_name = "NAME=VALUE")]
    pub start_values: Vec<String>,
    /// Variables to record (default: all outputs); repeatable. `--output-variable`
    /// is fmusim's name for it.
    #[arg(
        long = "record",
        visible_alias = "output-variable",
        value_name = "NAME"
    )]
    pub record: Vec<String>,
    /// CSV file of input values over time (`time,<input>,...`; see docs/formats.md):
    /// continuous Real inputs interpolated, the others held, as fmusim and fmpy.
    #[arg(long)]
    pub input_file: Option<PathBuf>,
    /// CSV file to write the recorded variables to.
    #[arg(long)]
    pub output_file: Option<PathBuf>,
    /// Write an output file of more than 4 GB (refused without it: the size is
    /// estimated before the run).
    #[arg(long)]
    pub allow_large_output: bool,
    /// Tolerance passed to fmi2SetupExperiment.
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// Print every FMI call with its arguments and status on stderr, and turn on
    /// the FMU's debug logging and print its messages (as fmusim does).
    #[arg(long)]
    pub log_fmi_calls: bool,
    /// Start from this serialized FMU state (the bytes of `--final-fmu-state-file`
    /// of an earlier run of the same FMU), set after initialization; give
    /// `--start-time` the time the state was saved at.
    #[arg(long)]
    pub initial_fmu_state_file: Option<PathBuf>,
    /// Write the FMU's state at the end of the run to this file, serialized by the
    /// FMU (canSerializeFMUstate): the bytes alone, as fmusim writes them.
    #[arg(long)]
    pub final_fmu_state_file: Option<PathBuf>,
}

#[derive(serde::Serialize)]
struct SimulateReport {
    fmu: PathBuf,
    model_identifier: String,
    start_time: f64,
    stop_time: f64,
    step_size: f64,
    output_interval: Option<f64>,
    output_file: Option<PathBuf>,
    summary: run::RunSummary,
    final_values: Vec<(String, f64)>,
}

pub(super) fn execute(a: &SimulateArgs, json: bool) -> Outcome {
    let fmu = Fmu::open(&a.fmu)?;
    let experiment = experiment(a, &fmu)?;
    let record = recorded(a, &fmu)?;
    if let Some(path) = &a.output_file {
        check_output_size(path, &experiment, record.len(), a.allow_large_output)?;
    }
    let report = simulate(a, &fmu, &experiment, &record, json)?;
    if json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// The simulated instance, which must be able to serialize its state for the
/// option `flag`.
fn serializing<'a>(system: &'a mut System, flag: &str) -> Result<&'a mut cosim::fmi::Instance> {
    let instance = system
        .instances_mut()
        .first_mut()
        .ok_or_else(|| Error::config(flag, "no instance"))?;
    if !instance.can_serialize_state() {
        return Err(Error::config(
            flag,
            format!(
                "{} cannot serialize its state (its description has no canSerializeFMUstate, or the binary lacks the functions)",
                instance.fmu().label()
            ),
        ));
    }
    Ok(instance)
}

/// `--initial-fmu-state-file`: the FMU's state from the file. Bytes of another
/// FMU are refused by the FMU's own deserialization, whose error and log name it.
fn restore_state(system: &mut System, path: &Path) -> Result<()> {
    let flag = format!("--initial-fmu-state-file {}", path.display());
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read the FMU state", e))?;
    let instance = serializing(system, &flag)?;
    let state = instance.deserialize_fmu_state(&bytes)?;
    let set = instance.set_fmu_state(&state);
    instance.free_fmu_state(state)?;
    set?;
    system.refresh_outputs()
}

/// `--final-fmu-state-file`: the FMU's state at the end of the run, written
/// whole or not at all.
fn save_state(system: &mut System, path: &Path) -> Result<()> {
    let flag = format!("--final-fmu-state-file {}", path.display());
    let instance = serializing(system, &flag)?;
    let state = instance.get_fmu_state()?;
    let bytes = instance.serialize_fmu_state(&state);
    instance.free_fmu_state(state)?;
    crate::files::write_atomic(path, &bytes?).map_err(|e| Error::config(flag, e))
}

/// The run's times: the options given, else the FMU's default experiment. An
/// output interval is the step unless a step is given, and then must be a whole
/// number of steps: the harness records at the times asked for or not at all.
fn experiment(a: &SimulateArgs, fmu: &Fmu) -> Result<Experiment> {
    let d = fmu.description();
    let start = a.start_time.or(d.default_start).unwrap_or(0.0);
    let stop = a.stop_time.or(d.default_stop).unwrap_or(1.0);
    let step = a
        .step_size
        .or(a.output_interval)
        .or(d.default_step)
        .unwrap_or((stop - start) / 500.0);
    for (given, flag) in [
        (a.step_size, "--step-size"),
        (a.output_interval, "--output-interval"),
    ] {
        match given {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                return Err(Error::config(
                    flag,
                    format!("must be a positive number, got {x}"),
                ))
            }
            _ => {}
        }
    }
    if let (Some(interval), Some(step)) = (a.output_interval, a.step_size) {
        if run::whole_steps(interval, step).is_none() {
            return Err(Error::config(
                "--output-interval",
                format!("{interval} is not a whole number of communication steps of {step} (--step-size)"),
            ));
        }
    }
    let experiment = Experiment {
        start,
        stop,
        step,
        step_schedule: Vec::new(),
        variable_step: d.can_handle_variable_step,
        output_interval: a.output_interval.filter(|_| a.step_size.is_some()),
        tolerance: a.tolerance.or(d.default_tolerance),
    };
    // Every number checked before the output file is created.
    experiment.segments(
        d.can_handle_variable_step,
        &format!("simulate {}", a.fmu.display()),
    )?;
    Ok(experiment)
}

/// The largest output file written without `--allow-large-output`.
const LARGE_OUTPUT_BYTES: f64 = 4e9;

/// Bytes a CSV value takes with its separator, about: the shortest decimal text
/// of a double is 1 to 24 characters, most signals' values near 20.
const BYTES_PER_VALUE: f64 = 20.0;

/// Refuses, before anything is written, an output that would fill gigabytes
/// unasked: `--stop-time 1e12` is more often a slip than meant.
fn check_output_size(
    path: &std::path::Path,
    experiment: &Experiment,
    variables: usize,
    allowed: bool,
) -> Result<()> {
    let span = experiment.stop - experiment.start;
    let interval = experiment.output_interval.unwrap_or(experiment.step);
    let rows = (span / interval).ceil() + 1.0;
    let bytes = rows * (variables + 1) as f64 * BYTES_PER_VALUE;
    if allowed || bytes <= LARGE_OUTPUT_BYTES {
        return Ok(());
    }
    Err(Error::config(
        format!("--output-file {}", path.display()),
        format!(
            "the run would write about {} ({rows:.3e} rows of {} columns, every {interval} s from {} to {} s), more than the {} written without --allow-large-output; give a shorter --stop-time, a longer --output-interval, fewer --record variables, or --allow-large-output",
            size_text(bytes),
            variables + 1,
            experiment.start,
            experiment.stop,
            size_text(LARGE_OUTPUT_BYTES)
        ),
    ))
}

/// `12.3 GB`, or `1.2e7 GB` past a million of them.
fn size_text(bytes: f64) -> String {
    let gb = bytes / 1e9;
    if gb < 1e6 {
        format!("{gb:.1} GB")
    } else {
        format!("{gb:.1e} GB")
    }
}

/// The variables to record: those named (each checked), else every output the
/// importer exchanges (the others are named on stderr).
fn recorded(a: &SimulateArgs, fmu: &Fmu) -> Result<Vec<String>> {
    if a.record.is_empty() {
        let skipped: Vec<String> = fmu
            .description()
            .not_exchanged
            .iter()
            .map(|n| format!("{} ({})", n.name, n.type_name))
            .collect();
        if !skipped.is_empty() {
            eprintln!(
                "harness: not recorded, of a type the importer does not exchange: {}",
                skipped.join(", ")
            );
        }
        return Ok(fmu
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Output && v.base.wire() != WireType::String)
            .map(|v| v.name.clone())
            .collect());
    }
    for r in &a.record {
        fmu.lookup(r, "--record")?;
    }
    Ok(a.record.clone())
}

/// Runs the FMU as the one instance `fmu` of a system and reads the recorded
/// variables at the end.
fn simulate(
    a: &SimulateArgs,
    fmu: &Fmu,
    experiment: &Experiment,
    record: &[String],
    json: bool,
) -> Result<SimulateReport> {
    let qualified: Vec<String> = record.iter().map(|r| format!("fmu.{r}")).collect();
    let spec = SystemSpec {
        context: format!("simulate {}", a.fmu.display()),
        instances: vec![InstanceSpec {
            name: "fmu".to_owned(),
            fmu: fmu.clone(),
            start_values: super::parse_assignments(fmu, &a.start_values, "--start-value")?,
        }],
        connections: Vec::new(),
        probes: qualified.clone(),
        ordering: Ordering::GaussSeidel,
        options: InstanceOptions {
            debug_logging: a.log_fmi_calls,
            echo_log: a.log_fmi_calls,
            log_calls: a.log_fmi_calls,
        },
    };
    let (start, stop) = (experiment.start, experiment.stop);
    let input = match &a.input_file {
        Some(path) => Some(InputSignals::read(path, fmu, 0)?),
        None => None,
    };
    let mut system = System::instantiate(&spec, start, Some(stop), experiment.tolerance)?;
    if let Some(input) = &input {
        input.apply(&mut system, start, false)?;
    }
    system.initialize()?;
    if let Some(path) = &a.initial_fmu_state_file {
        restore_state(&mut system, path)?;
    }
    let mut progress = crate::progress::RunProgress::new(experiment.start, experiment.stop, !json);
    let mut observe = |t: f64, _: &System| progress.at(t);
    let summary = match &a.output_file {
        Some(path) => {
            let out = run::create_output(path)?;
            // The header names variables as the FMU does, without the instance prefix.
            let header = Some(run::header(&[], record));
            let mut rec = Some(CsvRecorder::new(
                out,
                &system,
                &qualified,
                header,
                Vec::new(),
            )?);
            let summary = run::run_system_with_input(
                &mut system,
                experiment,
                &mut rec,
                input.as_ref(),
                Some(&mut observe),
            );
            if let (Err(_), Some(rec)) = (&summary, &rec) {
                // What was computed stays: say so, next to the error.
                eprintln!(
                    "harness: the {} rows computed before the failure are kept in {}",
                    rec.rows(),
                    path.display()
                );
            }
            summary
        }
        None => run::run_system_with_input::<std::io::Sink>(
            &mut system,
            experiment,
            &mut None,
            input.as_ref(),
            Some(&mut observe),
        ),
    };
    progress.finish();
    let summary = summary?;
    if let Some(path) = &a.final_fmu_state_file {
        save_state(&mut system, path)?;
    }
    let mut final_values = Vec::new();
    for (name, q) in record.iter().zip(&qualified) {
        final_values.push((name.clone(), system.real(system.probe(q)?)));
    }
    system.terminate()?;
    Ok(SimulateReport {
        fmu: a.fmu.clone(),
        model_identifier: fmu.model_identifier().to_owned(),
        start_time: start,
        stop_time: stop,
        step_size: experiment.step,
        output_interval: a.output_interval,
        output_file: a.output_file.clone(),
        summary,
        final_values,
    })
}

fn print_report(report: &SimulateReport) {
    println!(
        "simulated {} from {} to {} s with step {} s: {} steps in {:.3} s{}",
        report.model_identifier,
        report.start_time,
        report.summary.end_time,
        report.step_size,
        report.summary.steps,
        report.summary.wall_seconds,
        report
            .summary
            .terminated_by_fmu_at
            .map(|t| format!(" (the FMU ended the simulation at t = {t})"))
            .unwrap_or_default()
    );
    if let Some(path) = &report.output_file {
        println!(
            "wrote {} rows to {}",
            report.summary.rows_written,
            path.display()
        );
    }
    for (name, value) in &report.final_values {
        println!("  {name} = {value}");
    }
}
