//! `harness reproduce`: the paper's Monte Carlo study, its outputs and Table 1
//! beside the paper's.

use std::path::{Path, PathBuf};
use std::time::Duration;

use super::{print_json, Failure, Outcome};
use crate::paper::{self, StudyOptions, StudyRun};
use crate::shards::{self, ReproduceIdentity};
use crate::study::{paper_table1, FaultCase, JobKey, Mode, StudyConfig, Summary, Table1};
use cosim::error::{Error, Result};
use cosim::master::Ordering;
use cosim::scenario::{self, Shard};

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Output folder (default `target/reproduce`, with `--shard K/N`
    /// `target/reproduce_shard_K_of_N`).
    #[arg(long)]
    pub out: Option<PathBuf>,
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
    #[arg(long, default_value_t = paper::DEFAULT_STEP, allow_hyphen_values = true)]
    pub step: f64,
    /// Master ordering: jacobi (the sampled-data loop, see `harness::paper`) or
    /// gauss-seidel (plant first).
    #[arg(long, default_value = "jacobi")]
    pub ordering: Ordering,
    /// Per-job wall-clock limit in seconds; a job past it is reported as failed.
    #[arg(long, allow_hyphen_values = true)]
    pub job_timeout: Option<f64>,
    /// Restore an instance whose parameters did not change since the worker's
    /// previous job from its snapshot after initialization (fmi2SetFMUstate)
    /// instead of creating and initializing it again.
    #[arg(long)]
    pub reuse_initialized: bool,
    /// Leave out the frequency-domain section (QFT design and checks, Figures 3-6).
    #[arg(long)]
    pub skip_qft: bool,
    /// Leave out the scheduling design's runs with the model-bank detector
    /// (table1_bank.json, summary_bank.json and their report section).
    #[arg(long)]
    pub skip_bank: bool,
    /// Study settings (TOML, fields of the study configuration; missing ones
    /// take the paper's values).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Compute only the jobs j with j mod N = K - 1 and write a shard folder for
    /// `harness merge` (which also writes the frequency-domain section).
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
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
    table1: Table1,
    differences: Vec<Difference>,
    failures: Vec<String>,
}

/// Scheduling minus passive, here and in the paper.
#[derive(serde::Serialize)]
struct Difference {
    case: FaultCase,
    norm1: Option<f64>,
    norm2: Option<f64>,
    paper_norm1: f64,
    paper_norm2: f64,
}

pub(super) fn execute(a: &ReproduceArgs, json: bool) -> Outcome {
    crate::interrupt::install_handler();
    let options = study_options(a, json)?;
    if let Some(shard) = a.shard {
        return run_shard(a, &options, shard, json);
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let (run, summary) = paper::reproduce(&a.fmus, &out, &options, !a.skip_qft)?;
    report_study(&out, &options, &run, &summary, json)
}

const DEFAULT_OUT: &str = "target/reproduce";

/// Prints what the study (or the merge of its shards) computed; exit 130 when
/// interrupted, 1 when a job failed.
pub(super) fn report_study(
    out: &Path,
    options: &StudyOptions,
    run: &StudyRun,
    summary: &Summary,
    json: bool,
) -> Outcome {
    let report = ReproduceReport {
        out_dir: out.to_path_buf(),
        plants: options.plants,
        seed: options.seed,
        jobs: run.jobs,
        failed: run.failed,
        interrupted: run.interrupted,
        threads: run.threads,
        wall_seconds: run.wall_seconds,
        table1: summary.table1,
        differences: differences(&summary.table1),
        failures: failures(summary),
    };
    if json {
        print_json(&report)?;
    } else {
        print_report(out, options, run, summary, &report);
    }
    outcome(out, run, &report.failures)
}

/// `--shard K/N`: runs the share and writes its shard folder.
fn run_shard(a: &ReproduceArgs, options: &StudyOptions, shard: Shard, json: bool) -> Outcome {
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{DEFAULT_OUT}_shard_{}_of_{}",
            shard.index, shard.count
        ))
    });
    let fmus = paper::PaperFmus::open(&a.fmus)?;
    let run = paper::run_study_share(&fmus, options, shard)?;
    let identity = ReproduceIdentity {
        plants: options.plants,
        seed: options.seed,
        step: options.step,
        ordering: options.ordering,
        reuse_initialized: options.reuse_initialized,
        frequency_domain: !a.skip_qft,
        bank: options.bank,
        config: options.config.clone(),
        fmus: paper::FmuIdentity::of(&fmus, &a.fmus),
    };
    let files = shards::write_reproduce_shard(&out, &identity, shard, &run)?;
    let failures: Vec<String> = run
        .results
        .iter()
        .filter_map(|(k, r)| r.as_ref().err().map(|e| failure_text(k, e)))
        .collect();
    super::merge::report_shard(&files, shard, run.jobs, &failures, run.wall_seconds, json)?;
    if run.interrupted {
        return Err(super::merge::interrupted_shard(&out));
    }
    outcome(&out, &run, &failures)
}

/// `harness merge` of `harness reproduce` shards: the outputs of the whole
/// study, written as [`paper::reproduce`] writes them.
pub(super) fn merge(out: &Path, dirs: &[PathBuf], json: bool) -> Outcome {
    let (identity, run) = shards::merge_reproduce(dirs)?;
    let options = identity.options();
    let summary = paper::write_reproduction(
        out,
        &identity.fmus,
        &options,
        &run,
        identity.frequency_domain,
    )?;
    report_study(out, &options, &run, &summary, json)
}

fn study_options(a: &ReproduceArgs, json: bool) -> Result<StudyOptions> {
    let mut config = load_config(a.config.as_deref())?;
    config.seed = Some(a.seed);
    if let Some(t) = a.job_timeout {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::config(
                "--job-timeout",
                format!("must be a positive number of seconds, got {t}"),
            ));
        }
    }
    Ok(StudyOptions {
        config,
        plants: a.plants,
        seed: a.seed,
        step: a.step,
        ordering: a.ordering,
        threads: a.threads,
        job_timeout: a.job_timeout.map(Duration::from_secs_f64),
        progress: !json,
        reuse_initialized: a.reuse_initialized,
        bank: !a.skip_bank,
    })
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

fn differences(table1: &Table1) -> Vec<Difference> {
    FaultCase::ALL
        .iter()
        .filter_map(|&case| {
            let (p, s) = (
                paper_table1(Mode::Passive, case)?,
                paper_table1(Mode::Scheduling, case)?,
            );
            let (mp, ms) = (
                table1.get(Mode::Passive, case),
                table1.get(Mode::Scheduling, case),
            );
            Some(Difference {
                case,
                norm1: mp.zip(ms).map(|(p, s)| s.norm1 - p.norm1),
                norm2: mp.zip(ms).map(|(p, s)| s.norm2 - p.norm2),
                paper_norm1: s.norm1 - p.norm1,
                paper_norm2: s.norm2 - p.norm2,
            })
        })
        .collect()
}

fn failures(summary: &Summary) -> Vec<String> {
    summary
        .failed_jobs
        .iter()
        .map(|f| failure_text(&f.key, &f.error))
        .collect()
}

fn failure_text(key: &JobKey, error: &str) -> String {
    format!(
        "{} {} plant {}: {error}",
        key.mode.name(),
        key.case.name(),
        key.plant
    )
}

fn print_report(
    out: &Path,
    options: &StudyOptions,
    run: &StudyRun,
    summary: &Summary,
    report: &ReproduceReport,
) {
    println!(
        "{} jobs ({} plants x 2 cases x 3 designs{}, seed {}) in {:.2} s on {} thread(s); outputs in {}",
        run.jobs,
        options.plants,
        if options.bank {
            ", and the scheduling design with the bank detector"
        } else {
            ""
        },
        options.seed,
        run.wall_seconds,
        run.threads,
        out.display()
    );
    print_table1(&summary.table1);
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

fn print_table1(table1: &Table1) {
    println!("Table 1: norms of the control envelope (this run | paper)");
    println!(
        "  {:<12} {:<8} {:>10} {:>10} | {:>8} {:>8}",
        "design", "case", "1-norm", "2-norm", "1-norm", "2-norm"
    );
    for mode in [Mode::Passive, Mode::Scheduling, Mode::FaultFree] {
        for case in FaultCase::ALL {
            let ours = table1.get(mode, case);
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
}

/// Exit 130 when interrupted, 1 when a job failed.
fn outcome(out: &Path, run: &StudyRun, failures: &[String]) -> Outcome {
    if run.interrupted {
        return Err(Failure {
            message: format!(
                "interrupted; the outputs in {} cover the jobs that finished",
                out.display()
            ),
            code: 130,
        });
    }
    if !failures.is_empty() {
        return Err(Failure::new(format!(
            "{} job(s) failed:\n  {}",
            failures.len(),
            failures.join("\n  ")
        )));
    }
    Ok(())
}
