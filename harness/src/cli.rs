//! The `harness` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering as AtomicOrdering;
use std::time::Duration;

use clap::{Parser, Subcommand};

use crate::bench;
use crate::paper::{self, StudyOptions};
use crate::study::{paper_table1, FaultCase, Mode, StudyConfig};
use cosim::error::{Error, Result};
use cosim::fmi::{Causality, Fmu, InstanceOptions, WireType};
use cosim::master::{InstanceSpec, Ordering, System, SystemSpec, Value};
use cosim::run::{self, CsvRecorder, Experiment};
use cosim::scenario;

#[derive(Parser, Debug)]
#[command(
    name = "harness",
    version,
    about = "FMI 2.0 Co-Simulation harness: simulate FMUs, run scenarios, reproduce the paper's study"
)]
pub struct Cli {
    /// Print figures as JSON on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one FMI 2.0 Co-Simulation FMU alone (options as fmusim's).
    Simulate(SimulateArgs),
    /// Run a scenario file (TOML).
    Run(RunArgs),
    /// Run the paper's Monte Carlo study and write the report.
    Reproduce(ReproduceArgs),
    /// Co-simulation speed figures through the real FMU binaries.
    Bench(BenchArgs),
    /// Show an FMU's description and variables.
    Info(InfoArgs),
    /// Write the closed loop (or a scenario) as an SSP 1.0 package.
    ExportSsp(ExportSspArgs),
    /// Fault-detection quality of the scheduling controller (Monte Carlo).
    DetectStudy(crate::detect_study::cli::DetectStudyArgs),
    /// QFT design, bounds, validation and switching condition (Figures 3-6).
    Qft {
        #[command(subcommand)]
        cmd: crate::qft_cmd::QftCommand,
    },
}

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// The FMU (.fmu archive or unpacked folder).
    pub fmu: PathBuf,
    /// Start time (default: the FMU's default experiment, else 0).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Stop time (default: the FMU's default experiment, else 1).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Output interval (default: the step size).
    #[arg(long)]
    pub output_interval: Option<f64>,
    /// Communication step (default: the FMU's default stepSize, else
    /// (stop - start) / 500).
    #[arg(long)]
    pub step_size: Option<f64>,
    /// Start value, `name=value`; repeatable.
    #[arg(long = "start-value", value_name = "NAME=VALUE")]
    pub start_values: Vec<String>,
    /// Variables to record (default: all outputs); repeatable.
    #[arg(long = "record", value_name = "NAME")]
    pub record: Vec<String>,
    /// CSV file to write the recorded variables to.
    #[arg(long)]
    pub output_file: Option<PathBuf>,
    /// Tolerance passed to fmi2SetupExperiment.
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Turn on the FMU's debug logging and print its messages.
    #[arg(long)]
    pub log_fmi_calls: bool,
}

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

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "target/reproduce")]
    pub out: PathBuf,
    /// Folder holding PiezoBeam.fmu and SchedulingQFT.fmu.
    #[arg(long, default_value = "target/fmu")]
    pub fmus: PathBuf,
    /// Number of plants drawn from the plant set.
    #[arg(long, default_value_t = paper::DEFAULT_PLANTS)]
    pub plants: usize,
    /// Seed of the plant draw.
    #[arg(long, default_value_t = paper::DEFAULT_SEED)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Communication step (s).
    #[arg(long, default_value_t = paper::DEFAULT_STEP)]
    pub step: f64,
    /// Master ordering: jacobi (the sampled-data loop, see `harness::paper`) or
    /// gauss-seidel (plant first).
    #[arg(long, default_value = "jacobi")]
    pub ordering: Ordering,
    /// Per-job wall-clock limit in seconds; a job past it is reported as failed.
    #[arg(long)]
    pub job_timeout: Option<f64>,
    /// Restore an instance whose parameters did not change since the worker's
    /// previous job from its snapshot after initialization (fmi2SetFMUstate)
    /// instead of creating and initializing it again.
    #[arg(long)]
    pub reuse_initialized: bool,
    /// Leave out the frequency-domain section (QFT design and checks, Figures 3-6).
    #[arg(long)]
    pub skip_qft: bool,
    /// Study settings (TOML, fields of the study configuration; missing ones
    /// take the paper's values).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Folder holding PiezoBeam.fmu and SchedulingQFT.fmu.
    #[arg(long, default_value = "target/fmu")]
    pub fmus: PathBuf,
    /// Repeats of the 1e5-step run timed per step.
    #[arg(long, default_value_t = 7)]
    pub repeats: usize,
    /// Skip timing the whole default study.
    #[arg(long)]
    pub no_study: bool,
    /// Worker threads for the study (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also time fmpy driving the same FMUs with this Python (which must have
    /// fmpy installed), and compare its results.
    #[arg(long, value_name = "PYTHON")]
    pub fmpy: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct ExportSspArgs {
    /// Scenario file to export (default: the paper's loop on the centre plant).
    pub scenario: Option<PathBuf>,
    /// The .ssp file to write.
    #[arg(long, default_value = "loop.ssp")]
    pub output_file: PathBuf,
    /// Folder holding the FMUs (default for the paper's loop: target/fmu).
    #[arg(long)]
    pub fmus: Option<PathBuf>,
    /// Design of the paper's loop: fault_free, passive or scheduling.
    #[arg(long, default_value = "scheduling")]
    pub mode: String,
    /// Fault case of the paper's loop: fixed or varying.
    #[arg(long, default_value = "fixed")]
    pub case: String,
}

#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// The FMU (.fmu archive or unpacked folder).
    pub fmu: PathBuf,
}

/// Failure of a command: what to print and the exit code.
struct Failure {
    message: String,
    code: u8,
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        let code = if matches!(e, Error::Interrupted) {
            130
        } else {
            1
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

fn print_json(value: &impl serde::Serialize) -> std::result::Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Failure {
        message: format!("cannot write JSON: {e}"),
        code: 1,
    })?;
    println!("{text}");
    Ok(())
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    // Die quietly on a closed pipe (`harness info X.fmu | head`) like other
    // command-line tools, rather than failing a print.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("harness: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn dispatch(cli: &Cli) -> std::result::Result<(), Failure> {
    match &cli.command {
        Command::Simulate(a) => simulate(a, cli.json),
        Command::Run(a) => run_cmd(a, cli.json),
        Command::Reproduce(a) => reproduce(a, cli.json),
        Command::Bench(a) => bench_cmd(a, cli.json),
        Command::Info(a) => info(a, cli.json),
        Command::ExportSsp(a) => export_ssp_cmd(a, cli.json),
        Command::DetectStudy(a) => Ok(crate::detect_study::cli::command(a, cli.json)?),
        Command::Qft { cmd } => {
            crate::qft_cmd::execute(cmd, cli.json).map_err(|message| Failure { message, code: 1 })
        }
    }
}

fn parse_start_values(fmu: &Fmu, given: &[String]) -> Result<Vec<(String, Value)>> {
    let mut values = Vec::new();
    for item in given {
        let Some((name, text)) = item.split_once('=') else {
            return Err(Error::config(
                "--start-value",
                format!("'{item}' is not of the form name=value"),
            ));
        };
        let var = fmu.lookup(name.trim(), "--start-value")?;
        let value = Value::parse(var, text).map_err(|m| Error::Variable {
            context: format!("--start-value {item}"),
            message: m,
        })?;
        values.push((var.name.clone(), value));
    }
    Ok(values)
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

fn simulate(a: &SimulateArgs, json: bool) -> std::result::Result<(), Failure> {
    let fmu = Fmu::open(&a.fmu)?;
    let d = fmu.description();
    let start = a.start_time.or(d.default_start).unwrap_or(0.0);
    let stop = a.stop_time.or(d.default_stop).unwrap_or(1.0);
    let step = a
        .step_size
        .or(d.default_step)
        .or(a.output_interval)
        .unwrap_or((stop - start) / 500.0);
    let record: Vec<String> = if a.record.is_empty() {
        fmu.variables()
            .iter()
            .filter(|v| v.causality == Causality::Output && v.base.wire() != WireType::String)
            .map(|v| v.name.clone())
            .collect()
    } else {
        for r in &a.record {
            fmu.lookup(r, "--record")?;
        }
        a.record.clone()
    };
    let qualified: Vec<String> = record.iter().map(|r| format!("fmu.{r}")).collect();
    let spec = SystemSpec {
        context: format!("simulate {}", a.fmu.display()),
        instances: vec![InstanceSpec {
            name: "fmu".to_owned(),
            fmu: fmu.clone(),
            start_values: parse_start_values(&fmu, &a.start_values)?,
        }],
        connections: Vec::new(),
        probes: qualified.clone(),
        ordering: Ordering::GaussSeidel,
        options: InstanceOptions {
            debug_logging: a.log_fmi_calls,
            echo_log: a.log_fmi_calls,
        },
    };
    let experiment = Experiment {
        start,
        stop,
        step,
        step_schedule: Vec::new(),
        variable_step: d.can_handle_variable_step,
        output_interval: a.output_interval,
        tolerance: a.tolerance.or(d.default_tolerance),
    };
    let mut system = System::instantiate(&spec, start, Some(stop), experiment.tolerance)?;
    system.initialize()?;
    let summary = match &a.output_file {
        Some(path) => {
            let out = run::create_output(path)?;
            // The header names variables as the FMU does, without the instance prefix.
            let header = Some(run::header(&[], &record));
            let mut rec = Some(CsvRecorder::new(
                out,
                &system,
                &qualified,
                header,
                Vec::new(),
            )?);
            run::run_system(&mut system, &experiment, &mut rec)?
        }
        None => run::run_system::<std::io::Sink>(&mut system, &experiment, &mut None)?,
    };
    let mut final_values = Vec::new();
    for (name, q) in record.iter().zip(&qualified) {
        final_values.push((name.clone(), system.real(system.probe(q)?)));
    }
    system.terminate()?;
    let report = SimulateReport {
        fmu: a.fmu.clone(),
        model_identifier: fmu.model_identifier().to_owned(),
        start_time: start,
        stop_time: stop,
        step_size: step,
        output_interval: a.output_interval,
        output_file: a.output_file.clone(),
        summary,
        final_values,
    };
    if json {
        return print_json(&report);
    }
    println!(
        "simulated {} from {} to {} s with step {} s: {} steps in {:.3} s{}",
        report.model_identifier,
        start,
        report.summary.end_time,
        step,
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
    Ok(())
}

fn run_cmd(a: &RunArgs, json: bool) -> std::result::Result<(), Failure> {
    let scn = cosim::ssp::load_any(&a.scenario, a.fmus.as_deref())?;
    let default_output = PathBuf::from(format!(
        "{}.csv",
        a.scenario
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned())
    ));
    let output = a
        .output_file
        .clone()
        .or_else(|| scn.output_file.clone())
        .unwrap_or(default_output);
    let report = scenario::run_scenario(&scn, Some(&output))?;
    let failed: Vec<String> = report
        .runs
        .iter()
        .filter_map(|r| r.error.as_ref().map(|e| format!("run {}: {e}", r.index)))
        .collect();
    if json {
        print_json(&report)?;
    } else {
        println!(
            "{}: {} run(s) in {:.3} s, output {}",
            a.scenario.display(),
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
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure {
            message: failed.join("\n"),
            code: 1,
        })
    }
}

fn load_config(path: Option<&Path>) -> Result<StudyConfig> {
    let Some(path) = path else {
        return Ok(StudyConfig::default());
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::io(path, "cannot read the study configuration", e))?;
    toml::from_str::<StudyConfig>(&text).map_err(|e| {
        let (line, column) = scenario::line_column(&text, e.span().map_or(0, |s| s.start));
        Error::Scenario {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().trim_end().to_owned(),
        }
    })
}

#[derive(serde::Serialize)]
struct ReproduceReport {
    out_dir: PathBuf,
    plants: usize,
    seed: u64,
    jobs: usize,
    failed: usize,
    interrupted: bool,
    threads: usize,
    wall_seconds: f64,
    table1: crate::study::Table1,
    differences: Vec<Difference>,
    failures: Vec<String>,
}

#[derive(serde::Serialize)]
struct Difference {
    case: FaultCase,
    norm1: Option<f64>,
    norm2: Option<f64>,
    paper_norm1: f64,
    paper_norm2: f64,
}

fn reproduce(a: &ReproduceArgs, json: bool) -> std::result::Result<(), Failure> {
    install_interrupt_handler();
    let mut config = load_config(a.config.as_deref())?;
    config.seed = Some(a.seed);
    if let Some(t) = a.job_timeout {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::config(
                "--job-timeout",
                format!("must be a positive number of seconds, got {t}"),
            )
            .into());
        }
    }
    let options = StudyOptions {
        config,
        plants: a.plants,
        seed: a.seed,
        step: a.step,
        ordering: a.ordering,
        threads: a.threads,
        job_timeout: a.job_timeout.map(Duration::from_secs_f64),
        progress: !json,
        reuse_initialized: a.reuse_initialized,
    };
    let (run, summary) = paper::reproduce(&a.fmus, &a.out, &options, !a.skip_qft)?;
    let differences = FaultCase::ALL
        .iter()
        .filter_map(|&case| {
            let (p, s) = (
                paper_table1(Mode::Passive, case)?,
                paper_table1(Mode::Scheduling, case)?,
            );
            let (mp, ms) = (
                summary.table1.get(Mode::Passive, case),
                summary.table1.get(Mode::Scheduling, case),
            );
            Some(Difference {
                case,
                norm1: mp.zip(ms).map(|(p, s)| s.norm1 - p.norm1),
                norm2: mp.zip(ms).map(|(p, s)| s.norm2 - p.norm2),
                paper_norm1: s.norm1 - p.norm1,
                paper_norm2: s.norm2 - p.norm2,
            })
        })
        .collect();
    let failures: Vec<String> = summary
        .failed_jobs
        .iter()
        .map(|f| {
            format!(
                "{} {} plant {}: {}",
                f.key.mode.name(),
                f.key.case.name(),
                f.key.plant,
                f.error
            )
        })
        .collect();
    let report = ReproduceReport {
        out_dir: a.out.clone(),
        plants: a.plants,
        seed: a.seed,
        jobs: run.jobs,
        failed: run.failed,
        interrupted: run.interrupted,
        threads: run.threads,
        wall_seconds: run.wall_seconds,
        table1: summary.table1,
        differences,
        failures: failures.clone(),
    };
    if json {
        print_json(&report)?;
    } else {
        println!(
            "{} jobs ({} plants x 2 cases x 3 designs, seed {}) in {:.2} s on {} thread(s); outputs in {}",
            run.jobs,
            a.plants,
            a.seed,
            run.wall_seconds,
            run.threads,
            a.out.display()
        );
        println!("Table 1: norms of the control envelope (this run | paper)");
        println!(
            "  {:<12} {:<8} {:>10} {:>10} | {:>8} {:>8}",
            "design", "case", "1-norm", "2-norm", "1-norm", "2-norm"
        );
        for mode in [Mode::Passive, Mode::Scheduling, Mode::FaultFree] {
            for case in FaultCase::ALL {
                let ours = summary.table1.get(mode, case);
                let paper = paper_table1(mode, case);
                let f = |x: Option<f64>, w: usize, p: usize| {
                    x.map_or(format!("{:>w$}", "-"), |v| format!("{v:>w$.p$}"))
                };
                println!(
                    "  {:<12} {:<8} {} {} | {} {}",
                    mode.name(),
                    case.name(),
                    f(ours.map(|n| n.norm1), 10, 2),
                    f(ours.map(|n| n.norm2), 10, 3),
                    f(paper.map(|n| n.norm1), 8, 1),
                    f(paper.map(|n| n.norm2), 8, 2),
                );
            }
        }
        for d in &report.differences {
            println!(
                "  scheduling - passive, {}: 1-norm {} (paper {:.1}), 2-norm {} (paper {:.2})",
                d.case.name(),
                d.norm1.map_or("-".to_owned(), |x| format!("{x:.2}")),
                d.paper_norm1,
                d.norm2.map_or("-".to_owned(), |x| format!("{x:.3}")),
                d.paper_norm2
            );
        }
        for e in summary.output_errors() {
            println!("  not written: {e}");
        }
    }
    if run.interrupted {
        return Err(Failure {
            message: format!(
                "interrupted; the outputs in {} cover the jobs that finished",
                a.out.display()
            ),
            code: 130,
        });
    }
    if !failures.is_empty() {
        return Err(Failure {
            message: format!(
                "{} job(s) failed:\n  {}",
                failures.len(),
                failures.join("\n  ")
            ),
            code: 1,
        });
    }
    Ok(())
}

/// First Ctrl-C: let running jobs stop and write what finished; second: exit.
fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if paper::INTERRUPTED.swap(true, AtomicOrdering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("harness: interrupted; finishing the outputs of the completed jobs (Ctrl-C again to quit now)");
    });
}

fn bench_cmd(a: &BenchArgs, json: bool) -> std::result::Result<(), Failure> {
    let figures = bench::run_bench(
        &a.fmus,
        a.repeats,
        !a.no_study,
        a.threads,
        a.fmpy.as_deref(),
    )?;
    if json {
        return print_json(&figures);
    }
    println!(
        "coupled macro step (plant + controller, set/doStep/get of the connections, Gauss-Seidel, one core): median {:.1} ns, min {:.1} ns over {} runs of {} steps",
        figures.macro_step_ns_median, figures.macro_step_ns_min, figures.repeats, figures.steps_per_repeat
    );
    println!(
        "  reading the study's probes too (y, fault_detected; the fmpy loop): median {:.1} ns",
        figures.probed_step_ns_median
    );
    println!(
        "  feeding them to the study's per-step accumulator: median {:.1} ns",
        figures.study_step_ns_median
    );
    println!(
        "instantiating and initializing plant + controller (once per job): median {:.1} ms",
        figures.init_ms_median
    );
    if let (Some(w), Some(j), Some(s), Some(t)) = (
        figures.study_wall_seconds,
        figures.study_jobs,
        figures.study_coupled_steps,
        figures.study_threads,
    ) {
        println!("whole default study: {j} jobs, {s} coupled steps, outputs included: {w:.2} s wall on {t} thread(s)");
    }
    if let Some(m) = figures.peak_rss_mib {
        println!("peak resident memory: {m:.1} MiB");
    }
    if let Some(f) = &figures.fmpy {
        println!(
            "fmpy, same FMUs and probed loop in Python: {:.0} ns per step over {} steps, {:.0}x the harness on that loop; results differ by at most {:e}",
            f.ns_per_step, f.steps, f.ratio, f.max_abs_difference
        );
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct InfoReport<'a> {
    fmu: &'a Path,
    fmi_version: &'a str,
    model_name: &'a str,
    model_identifier: &'a str,
    guid: &'a str,
    can_handle_variable_communication_step_size: bool,
    default_experiment: [Option<f64>; 4],
    variables: &'a [cosim::fmi::VarInfo],
}

fn info(a: &InfoArgs, json: bool) -> std::result::Result<(), Failure> {
    let fmu = Fmu::open(&a.fmu)?;
    let d = fmu.description();
    if json {
        return print_json(&InfoReport {
            fmu: &a.fmu,
            fmi_version: &d.fmi_version,
            model_name: &d.model_name,
            model_identifier: &d.model_identifier,
            guid: &d.guid,
            can_handle_variable_communication_step_size: d.can_handle_variable_step,
            default_experiment: [
                d.default_start,
                d.default_stop,
                d.default_tolerance,
                d.default_step,
            ],
            variables: fmu.variables(),
        });
    }
    println!(
        "{} (FMI {}, model {}, GUID {})",
        d.model_identifier, d.fmi_version, d.model_name, d.guid
    );
    println!(
        "variable communication step: {}",
        d.can_handle_variable_step
    );
    for v in fmu.variables() {
        println!(
            "  {:>4} {:<24} {:<11} {:<19} {:<10} start {}{}",
            v.vr,
            v.name,
            v.base.name(),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            v.start.as_deref().unwrap_or("-"),
            v.unit
                .as_deref()
                .map(|u| format!(" [{u}]"))
                .unwrap_or_default()
        );
    }
    Ok(())
}

fn export_ssp_cmd(a: &ExportSspArgs, json: bool) -> std::result::Result<(), Failure> {
    let summary = crate::paper_ssp::export_command(
        a.scenario.as_deref(),
        a.fmus.as_deref(),
        &a.mode,
        &a.case,
        &a.output_file,
    )?;
    if json {
        return print_json(&summary);
    }
    println!(
        "wrote {}: {} components ({}), {} connections, {} parameter values",
        summary.path.display(),
        summary.components.len(),
        summary
            .components
            .iter()
            .map(|(n, f)| format!("{n}: {f}"))
            .collect::<Vec<_>>()
            .join(", "),
        summary.connections,
        summary.parameters
    );
    Ok(())
}
