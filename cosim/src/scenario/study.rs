//! Running a Monte Carlo scenario, its shards, and merging shard folders.
//!
//! Run `r` of a scenario with `G` sweep points and `M` Monte Carlo runs is sweep
//! point `r / M` with the draws of Monte Carlo run `r % M`: every point sees the
//! same draws. Shard `K/N` computes the runs `r` with `r % N == K - 1`, so each
//! shard gets a share of every sweep point. One unsharded run and the merge of
//! its shards write the same bytes: both write what [`StudyResult::write`] makes
//! of the same rows, and every number goes through text that reads back exactly.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use super::isolate::{Launcher, WorkerProcess};
use super::monte_carlo::{Metric, MetricKind, MonteCarlo};
use super::run::value_text;
use super::Scenario;
use crate::batch::{self, BatchOptions};
use crate::error::{Error, Result};
use crate::experiment::run_system_observed;
use crate::master::{Probe, System};
use crate::shards::read_shard_set;
pub use crate::shards::Shard;

/// One run's row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// The run number `r`.
    pub index: u64,
    /// The sweep point's values and the draws, as text, in column order.
    pub inputs: Vec<String>,
    /// Each scalar metric; `None` when it has no value (never true, never settled)
    /// or the run failed.
    pub metrics: Vec<Option<f64>>,
    /// Why the run failed.
    pub error: Option<String>,
}

/// The largest `|signal|` over the completed runs at each sample time.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    /// The metric's name.
    pub name: String,
    /// `instance.variable`.
    pub signal: String,
    /// Sample times.
    pub times: Vec<f64>,
    /// The largest `|signal|` so far; NaN before any completed run.
    pub max_abs: Vec<f64>,
}

impl Envelope {
    fn fold(&mut self, samples: &[f64]) {
        for (m, &x) in self.max_abs.iter_mut().zip(samples) {
            *m = m.max(x);
        }
    }
}

/// What a study (or a shard of it) computed.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyResult {
    /// The identity of the study and of this share of it.
    pub manifest: Manifest,
    /// The rows, in run order.
    pub rows: Vec<RunRow>,
    /// Each declared envelope.
    pub envelopes: Vec<Envelope>,
}

/// What a shard folder says about itself (`manifest.json`, written last).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// SHA-256 of the scenario file's text.
    pub scenario_sha256: String,
    /// `[monte_carlo] seed`.
    pub seed: u64,
    /// Runs of the whole study.
    pub runs: u64,
    /// The share this folder holds.
    pub shard: Shard,
    /// The columns of `runs.csv`.
    pub columns: Vec<String>,
    /// The scalar metrics' `(name, kind)`, in column order.
    pub metrics: Vec<(String, String)>,
    /// Each envelope's `(name, signal)`.
    pub envelopes: Vec<(String, String)>,
    /// The shard's runs that did not finish (an interrupted run): absent from
    /// `runs.csv`; empty (and not written) for a finished shard.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing_runs: Vec<u64>,
}

/// The file names of a study's output folder.
pub const RUNS_FILE: &str = "runs.csv";
/// See [`RUNS_FILE`].
pub const SUMMARY_FILE: &str = "summary.json";
pub use crate::shards::MANIFEST_FILE;

/// `envelope_<name>`: the stem of an envelope's CSV and figure.
pub fn envelope_stem(name: &str) -> String {
    format!("envelope_{name}")
}

fn kind_name(kind: &MetricKind) -> &'static str {
    match kind {
        MetricKind::Final => "final",
        MetricKind::Max => "max",
        MetricKind::Min => "min",
        MetricKind::FirstTrue => "first_true",
        MetricKind::SettlingTime { .. } => "settling_time",
        MetricKind::Norm1 { .. } => "norm1",
        MetricKind::Norm2 { .. } => "norm2",
        MetricKind::Envelope { .. } => "envelope",
    }
}

/// A metric's running state over one run.
enum Accumulator {
    Extreme(Option<f64>),
    Latest(Option<f64>),
    FirstTrue(Option<f64>),
    Settling(Option<f64>),
    Sampled { next: usize, samples: Vec<f64> },
}

struct Tracker<'a> {
    metric: &'a Metric,
    probe: Probe,
    times: Vec<f64>,
    acc: Accumulator,
    /// The first time (less the step tolerance) at which the metric can change:
    /// before it, a communication point costs one comparison. Every kind but
    /// `final` waits for its window or its next sample time, and for good once
    /// it can no longer change.
    due: f64,
}

impl Tracker<'_> {
    /// The metric at communication point `t`, where it is due.
    #[inline]
    fn observe(&mut self, t: f64, system: &System, eps: f64) {
        if t + eps < self.due {
            return;
        }
        let m = self.metric;
        let x = system.real(self.probe);
        // Past the window, the windowed kinds are done (time only increases).
        let past = t > m.to + eps;
        match (&mut self.acc, &m.kind) {
            (Accumulator::Latest(v), _) => *v = Some(x),
            (Accumulator::Extreme(_) | Accumulator::FirstTrue(_) | Accumulator::Settling(_), _)
                if past =>
            {
                self.due = f64::INFINITY;
            }
            (Accumulator::Extreme(v), MetricKind::Max) => {
                *v = Some(v.map_or(x, |y| y.max(x)));
            }
            (Accumulator::Extreme(v), MetricKind::Min) => {
                *v = Some(v.map_or(x, |y| y.min(x)));
            }
            (Accumulator::FirstTrue(v), _) if x != 0.0 => {
                *v = Some(t);
                self.due = f64::INFINITY;
            }
            (Accumulator::Settling(v), &MetricKind::SettlingTime { band, target, .. }) => {
                if (x - target).abs() <= band {
                    v.get_or_insert(t);
                } else {
                    *v = None;
                }
            }
            (Accumulator::Sampled { next, samples }, _) => {
                while *next < self.times.len() && t + eps >= self.times[*next] {
                    samples.push(x);
                    *next += 1;
                }
                self.due = self.times.get(*next).copied().unwrap_or(f64::INFINITY);
            }
            _ => {}
        }
    }

    /// The scalar value, or the envelope's samples.
    fn finish(self) -> (Option<f64>, Vec<f64>) {
        let dt = |k: &MetricKind| match *k {
            MetricKind::Norm1 { interval } | MetricKind::Norm2 { interval } => interval,
            _ => 0.0,
        };
        match (self.acc, &self.metric.kind) {
            (Accumulator::Extreme(v) | Accumulator::Latest(v) | Accumulator::FirstTrue(v), _) => {
                (v, Vec::new())
            }
            (Accumulator::Settling(v), &MetricKind::SettlingTime { after, .. }) => {
                (v.map(|t| (t - after).max(0.0)), Vec::new())
            }
            (Accumulator::Settling(_), _) => (None, Vec::new()),
            (Accumulator::Sampled { samples, .. }, MetricKind::Envelope { .. }) => {
                (None, samples.iter().map(|x| x.abs()).collect())
            }
            (Accumulator::Sampled { samples, .. }, k @ MetricKind::Norm1 { .. }) => {
                let v = (!samples.is_empty())
                    .then(|| samples.iter().map(|x| x.abs()).sum::<f64>() * dt(k));
                (v, Vec::new())
            }
            (Accumulator::Sampled { samples, .. }, k) => {
                let v = (!samples.is_empty())
                    .then(|| (samples.iter().map(|x| x * x).sum::<f64>() * dt(k)).sqrt());
                (v, Vec::new())
            }
        }
    }
}

fn tracker<'a>(metric: &'a Metric, system: &System) -> Result<Tracker<'a>> {
    let acc = match metric.kind {
        MetricKind::Final => Accumulator::Latest(None),
        MetricKind::Max | MetricKind::Min => Accumulator::Extreme(None),
        MetricKind::FirstTrue => Accumulator::FirstTrue(None),
        MetricKind::SettlingTime { .. } => Accumulator::Settling(None),
        _ => Accumulator::Sampled {
            next: 0,
            samples: Vec::new(),
        },
    };
    let times = metric.sample_times();
    let due = match (&acc, &metric.kind) {
        (Accumulator::Latest(_), _) => f64::NEG_INFINITY,
        (Accumulator::Settling(_), &MetricKind::SettlingTime { after, .. }) => after,
        (Accumulator::Sampled { .. }, _) => times.first().copied().unwrap_or(f64::INFINITY),
        _ => metric.from,
    };
    Ok(Tracker {
        metric,
        probe: system.probe(&metric.signal)?,
        times,
        acc,
        due,
    })
}

/// A completed run's scalar metrics and envelope samples.
pub(super) type Measured = (Vec<Option<f64>>, Vec<Vec<f64>>);

impl Scenario {
    /// The Monte Carlo settings; an error for a scenario without them.
    pub fn monte_carlo(&self) -> Result<&MonteCarlo> {
        self.monte_carlo.as_ref().ok_or_else(|| {
            Error::config(
                self.path.display().to_string(),
                "the scenario has no [monte_carlo] table",
            )
        })
    }

    /// Runs of the whole study: sweep points times Monte Carlo runs.
    pub fn study_runs(&self) -> u64 {
        let runs = self.monte_carlo.as_ref().map_or(1, |m| m.runs);
        self.run_count() as u64 * runs
    }

    /// The cells run `r` adds to `runs.csv` before its metrics: the sweep
    /// point's values, then the draws (empty when they fail; the row's error
    /// says why).
    fn run_inputs(&self, mc: &MonteCarlo, r: u64) -> Vec<String> {
        let point = (r / mc.runs) as usize;
        let mut cells: Vec<String> = self
            .sweep_point(point)
            .iter()
            .map(|(_, v)| value_text(v))
            .collect();
        match mc.draws(r % mc.runs) {
            Ok(draws) => cells.extend(draws.iter().map(|(_, v)| value_text(v))),
            Err(_) => cells.extend(mc.vary.iter().map(|_| String::new())),
        }
        cells
    }

    /// `plant.k = 0.3, plant.w1 = 33`: run `r`'s sweep point and draws, for messages.
    fn run_label(&self, mc: &MonteCarlo, r: u64) -> String {
        let point = (r / mc.runs) as usize;
        let names = self
            .sweep
            .iter()
            .map(|(n, _)| n)
            .chain(mc.vary.iter().map(|(n, _)| n));
        let shown: Vec<String> = names
            .zip(self.run_inputs(mc, r))
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        if shown.is_empty() {
            format!("sweep point {point}")
        } else {
            shown.join(", ")
        }
    }

    /// Run `r`: its metrics and envelope samples.
    pub(super) fn measure(&self, mc: &MonteCarlo, r: u64) -> Result<Measured> {
        let context = || format!("{}: run {r}", self.path.display());
        let mut spec = self.spec_for((r / mc.runs) as usize);
        let draws = mc
            .draws(r % mc.runs)
            .map_err(|m| Error::config(context(), m))?;
        for (name, value) in draws {
            super::set_start_value(&mut spec, &name, value);
        }
        let exp = &self.experiment;
        let mut system = System::instantiate(&spec, exp.start, Some(exp.stop), exp.tolerance)?;
        system.initialize()?;
        let mut trackers = mc
            .metrics
            .iter()
            .map(|m| tracker(m, &system))
            .collect::<Result<Vec<_>>>()?;
        let eps = 1e-9 * exp.step;
        run_system_observed(&mut system, exp, &mut |t, s| {
            for tr in &mut trackers {
                tr.observe(t, s, eps);
            }
        })?;
        system.terminate()?;
        let mut scalars = Vec::new();
        let mut envelopes = Vec::new();
        for tr in trackers {
            let scalar = tr.metric.is_scalar();
            let (v, samples) = tr.finish();
            if scalar {
                scalars.push(v);
            } else {
                envelopes.push(samples);
            }
        }
        Ok((scalars, envelopes))
    }

    /// The columns of `runs.csv`: `run`, the sweep keys, the varied variables,
    /// the scalar metrics, `error`.
    fn study_columns(&self, mc: &MonteCarlo) -> Vec<String> {
        std::iter::once("run".to_owned())
            .chain(self.sweep.iter().map(|(n, _)| n.clone()))
            .chain(mc.vary.iter().map(|(n, _)| n.clone()))
            .chain(
                mc.metrics
                    .iter()
                    .filter(|m| m.is_scalar())
                    .map(|m| m.name.clone()),
            )
            .chain(std::iter::once("error".to_owned()))
            .collect()
    }
}

/// Runs the share `shard` of a Monte Carlo scenario's runs on `options`' threads.
pub fn run_study(scenario: &Scenario, shard: Shard, options: &BatchOptions) -> Result<StudyResult> {
    study_with(
        scenario,
        shard,
        options,
        || (),
        |(), scn: &Scenario, mc: &MonteCarlo, r| scn.measure(mc, r).map_err(|e| e.to_string()),
    )
}

/// [`run_study`] with each run computed in a worker process that `launch`
/// starts (one per thread, replaced when it dies): an FMU that crashes or
/// aborts loses only its own run, reported failed with the signal and the
/// run's parameters. A run past `options.timeout` kills its worker. The
/// worker serves the runs with [`serve_runs`] on the same scenario file.
pub fn run_study_isolated(
    scenario: &Scenario,
    shard: Shard,
    options: &BatchOptions,
    launch: Launcher,
) -> Result<StudyResult> {
    let limit = options.timeout;
    let in_chunks = BatchOptions {
        timeout: None,
        ..options.clone()
    };
    study_with(
        scenario,
        shard,
        &in_chunks,
        || None,
        move |worker: &mut Option<WorkerProcess>, scn: &Scenario, mc: &MonteCarlo, r| {
            let outcome = match worker {
                Some(w) => w.run(r, limit),
                None => WorkerProcess::start(&launch).and_then(|w| worker.insert(w).run(r, limit)),
            };
            outcome.map_err(|lost| {
                *worker = None;
                format!("{lost} during run {r} ({})", scn.run_label(mc, r))
            })?
        },
    )
}

/// Runs the jobs, folding each completed run's envelope samples into the
/// envelopes as it arrives (memory O(samples), not O(runs x samples)), and
/// builds the rows in run order.
fn study_with<S>(
    scenario: &Scenario,
    shard: Shard,
    options: &BatchOptions,
    state: impl Fn() -> S + Send + Sync + 'static,
    measure: impl Fn(&mut S, &Scenario, &MonteCarlo, u64) -> std::result::Result<Measured, String>
        + Send
        + Sync
        + 'static,
) -> Result<StudyResult> {
    let mc = scenario.monte_carlo()?.clone();
    let total = scenario.study_runs();
    let indices: Arc<[u64]> = (shard.index - 1..total)
        .step_by(usize::try_from(shard.count).unwrap_or(usize::MAX))
        .collect();
    let envelopes: Vec<Envelope> = mc
        .metrics
        .iter()
        .filter(|m| !m.is_scalar())
        .map(|m| {
            let times = m.sample_times();
            Envelope {
                name: m.name.clone(),
                signal: m.signal.clone(),
                max_abs: vec![f64::NAN; times.len()],
                times,
            }
        })
        .collect();
    let folded = Arc::new(Mutex::new(envelopes));
    let shared = Arc::new((scenario.clone(), mc.clone()));
    let sink = folded.clone();
    let results = batch::run_kept(
        indices.clone(),
        options,
        state,
        move |s, &r| {
            let (scn, mc) = &*shared;
            measure(s, scn, mc, r)
        },
        move |result| {
            result.map(|(metrics, samples)| {
                if let Ok(mut envelopes) = sink.lock() {
                    for (e, s) in envelopes.iter_mut().zip(&samples) {
                        e.fold(s);
                    }
                }
                metrics
            })
        },
    )?;
    let envelopes = std::mem::take(
        &mut *folded
            .lock()
            .map_err(|_| Error::config("study", "a worker thread panicked"))?,
    );
    let scalar_count = mc.metrics.iter().filter(|m| m.is_scalar()).count();
    let rows = indices
        .iter()
        .zip(results)
        .map(|(&r, result)| {
            let (metrics, error) = match result {
                Ok(metrics) => (metrics, None),
                Err(error) => (vec![None; scalar_count], Some(error)),
            };
            RunRow {
                index: r,
                inputs: scenario.run_inputs(&mc, r),
                metrics,
                error,
            }
        })
        .collect();
    Ok(StudyResult {
        manifest: Manifest {
            scenario_sha256: mc.source_sha256.clone(),
            seed: mc.seed,
            runs: total,
            shard,
            columns: scenario.study_columns(&mc),
            metrics: mc
                .metrics
                .iter()
                .filter(|m| m.is_scalar())
                .map(|m| (m.name.clone(), kind_name(&m.kind).to_owned()))
                .collect(),
            envelopes: envelopes
                .iter()
                .map(|e| (e.name.clone(), e.signal.clone()))
                .collect(),
            missing_runs: Vec::new(),
        },
        rows,
        envelopes,
    })
}

fn number_text(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| format!("{x}"))
}

fn csv_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::config(path.display().to_string(), format!("CSV: {e}"))
}

/// Statistics of one scalar metric over the completed runs.
#[derive(serde::Serialize)]
struct MetricSummary<'a> {
    name: &'a str,
    kind: &'a str,
    /// Completed runs where the metric has a value.
    count: usize,
    /// Completed runs where it has none (never true, never settled).
    missing: usize,
    mean: Option<f64>,
    min: Option<f64>,
    max: Option<f64>,
    /// Linear interpolation between order statistics.
    quantiles: Quantiles,
}

#[derive(serde::Serialize)]
struct Quantiles {
    p05: Option<f64>,
    p25: Option<f64>,
    p50: Option<f64>,
    p75: Option<f64>,
    p95: Option<f64>,
}

#[derive(serde::Serialize)]
struct Summary<'a> {
    scenario_sha256: &'a str,
    seed: u64,
    runs: u64,
    completed: usize,
    failures: usize,
    failed_runs: Vec<u64>,
    metrics: Vec<MetricSummary<'a>>,
    envelopes: Vec<EnvelopeSummary<'a>>,
}

#[derive(serde::Serialize)]
struct EnvelopeSummary<'a> {
    name: &'a str,
    signal: &'a str,
    file: String,
    max: Option<f64>,
}

/// The `q` quantile of sorted values, linear between order statistics.
fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let pos = q * last as f64;
    let (lo, frac) = (pos.floor() as usize, pos - pos.floor());
    let hi = (lo + 1).min(last);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * frac)
}

impl StudyResult {
    fn runs_csv(&self, path: &Path) -> Result<Vec<u8>> {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(&self.manifest.columns)
            .map_err(|e| csv_error(path, e))?;
        for row in &self.rows {
            let cells = std::iter::once(row.index.to_string())
                .chain(row.inputs.iter().cloned())
                .chain(row.metrics.iter().map(|&x| number_text(x)))
                .chain(std::iter::once(row.error.clone().unwrap_or_default()));
            w.write_record(cells).map_err(|e| csv_error(path, e))?;
        }
        w.into_inner().map_err(|e| csv_error(path, e))
    }

    fn envelope_csv(envelope: &Envelope, path: &Path) -> Result<Vec<u8>> {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(["time", "max_abs"])
            .map_err(|e| csv_error(path, e))?;
        for (t, m) in envelope.times.iter().zip(&envelope.max_abs) {
            w.write_record([format!("{t}"), format!("{m}")])
                .map_err(|e| csv_error(path, e))?;
        }
        w.into_inner().map_err(|e| csv_error(path, e))
    }

    fn summary_json(&self) -> Result<Vec<u8>> {
        let failed_runs: Vec<u64> = self
            .rows
            .iter()
            .filter(|r| r.error.is_some())
            .map(|r| r.index)
            .collect();
        let completed = self.rows.len() - failed_runs.len();
        let metrics = self
            .manifest
            .metrics
            .iter()
            .enumerate()
            .map(|(k, (name, kind))| {
                let mut values: Vec<f64> = self
                    .rows
                    .iter()
                    .filter(|r| r.error.is_none())
                    .filter_map(|r| r.metrics.get(k).copied().flatten())
                    .collect();
                let count = values.len();
                let mean = (count > 0).then(|| values.iter().sum::<f64>() / count as f64);
                values.sort_by(f64::total_cmp);
                let q = |p| quantile(&values, p);
                MetricSummary {
                    name,
                    kind,
                    count,
                    missing: completed - count,
                    mean,
                    min: values.first().copied(),
                    max: values.last().copied(),
                    quantiles: Quantiles {
                        p05: q(0.05),
                        p25: q(0.25),
                        p50: q(0.5),
                        p75: q(0.75),
                        p95: q(0.95),
                    },
                }
            })
            .collect();
        let envelopes = self
            .envelopes
            .iter()
            .map(|e| EnvelopeSummary {
                name: &e.name,
                signal: &e.signal,
                file: format!("{}.csv", envelope_stem(&e.name)),
                max: e
                    .max_abs
                    .iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .reduce(f64::max),
            })
            .collect();
        let summary = Summary {
            scenario_sha256: &self.manifest.scenario_sha256,
            seed: self.manifest.seed,
            runs: self.manifest.runs,
            completed,
            failures: failed_runs.len(),
            failed_runs,
            metrics,
            envelopes,
        };
        let mut text = serde_json::to_vec_pretty(&summary)
            .map_err(|e| Error::config(SUMMARY_FILE, format!("JSON: {e}")))?;
        text.push(b'\n');
        Ok(text)
    }

    /// Writes `runs.csv`, `envelope_<name>.csv` and `summary.json` of the whole
    /// study into `dir`; returns the paths written.
    pub fn write_outputs(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let summary = self.summary_json()?;
        self.write_files(dir, Some((SUMMARY_FILE, summary)))
    }

    /// Writes a shard folder: `runs.csv`, `envelope_<name>.csv` and, last,
    /// `manifest.json`, whose presence says the shard finished.
    pub fn write_shard(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        let mut text = serde_json::to_vec_pretty(&self.manifest)
            .map_err(|e| Error::config(MANIFEST_FILE, format!("JSON: {e}")))?;
        text.push(b'\n');
        self.write_files(dir, Some((MANIFEST_FILE, text)))
    }

    /// Drops the rows of runs that never ran (the batch was interrupted) and
    /// lists them in the manifest's `missing_runs`: the shard folder then keeps
    /// every finished run, and merge refuses it naming what is missing.
    pub fn keep_finished(&mut self) {
        let interrupted = Error::Interrupted.to_string();
        let (missing, finished): (Vec<RunRow>, Vec<RunRow>) = std::mem::take(&mut self.rows)
            .into_iter()
            .partition(|r| r.error.as_deref() == Some(interrupted.as_str()));
        self.rows = finished;
        self.manifest.missing_runs = missing.iter().map(|r| r.index).collect();
    }

    fn write_files(&self, dir: &Path, last: Option<(&str, Vec<u8>)>) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::io(dir, "cannot create the output folder", e))?;
        let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
        let runs = dir.join(RUNS_FILE);
        files.push((runs.clone(), self.runs_csv(&runs)?));
        for e in &self.envelopes {
            let path = dir.join(format!("{}.csv", envelope_stem(&e.name)));
            files.push((path.clone(), Self::envelope_csv(e, &path)?));
        }
        if let Some((name, bytes)) = last {
            files.push((dir.join(name), bytes));
        }
        for (path, bytes) in &files {
            std::fs::write(path, bytes)
                .map_err(|e| Error::io(path, "cannot write the study output", e))?;
        }
        Ok(files.into_iter().map(|(p, _)| p).collect())
    }
}

fn shard_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::Scenario {
        path: path.to_path_buf(),
        line,
        column: 1,
        message: message.into(),
    }
}

/// The manifest fields every shard of one scenario study shares.
const IDENTITY: [&str; 7] = [
    "study",
    "scenario_sha256",
    "seed",
    "runs",
    "columns",
    "metrics",
    "envelopes",
];

/// Combines shard folders (every shard of one study, in any order) into the
/// whole study's result, which [`StudyResult::write_outputs`] writes as one
/// unsharded run does. A missing, unfinished or repeated shard, shards of
/// different studies (see [`read_shard_set`]), and a shard folder whose rows are
/// not its share are errors.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<StudyResult> {
    let set = read_shard_set(dirs, &IDENTITY)?;
    let manifests = set
        .iter()
        .map(|f| {
            serde_json::from_value::<Manifest>(f.manifest.clone())
                .map_err(|e| f.error("shard", format!("not a shard manifest: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    let Some(first) = manifests.first() else {
        return Err(Error::config("merge", "no shard folder given"));
    };
    let mut rows = Vec::new();
    let mut envelopes: Vec<Envelope> = Vec::new();
    for (m, dir) in manifests.iter().zip(set.iter().map(|f| &f.dir)) {
        rows.extend(read_rows(&dir.join(RUNS_FILE), m)?);
        for (k, (name, signal)) in m.envelopes.iter().enumerate() {
            let path = dir.join(format!("{}.csv", envelope_stem(name)));
            let (times, max_abs) = read_envelope(&path)?;
            match envelopes.get_mut(k) {
                None => envelopes.push(Envelope {
                    name: name.clone(),
                    signal: signal.clone(),
                    times,
                    max_abs,
                }),
                Some(e) if e.times == times => e.fold(&max_abs),
                Some(_) => {
                    return Err(Error::config(
                        path.display().to_string(),
                        "its sample times differ from the other shards'",
                    ))
                }
            }
        }
    }
    rows.sort_by_key(|r| r.index);
    Ok(StudyResult {
        manifest: Manifest {
            shard: Shard::WHOLE,
            ..first.clone()
        },
        rows,
        envelopes,
    })
}

/// A shard's `runs.csv`, checked to hold exactly the shard's runs.
fn read_rows(path: &Path, m: &Manifest) -> Result<Vec<RunRow>> {
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| Error::config(path.display().to_string(), format!("cannot read: {e}")))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(path, e))?
        .iter()
        .map(str::to_owned)
        .collect();
    if header != m.columns {
        return Err(shard_error(
            path,
            1,
            "the header differs from the manifest's columns",
        ));
    }
    let metrics = m.metrics.len();
    let inputs = m.columns.len().saturating_sub(2 + metrics);
    let mut expected =
        (m.shard.index - 1..m.runs).step_by(usize::try_from(m.shard.count).unwrap_or(usize::MAX));
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(path, e))?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        let bad = |what: &str| shard_error(path, line, what.to_owned());
        let cell = |k: usize| record.get(k).unwrap_or("");
        let index: u64 = cell(0)
            .parse()
            .map_err(|_| bad("field \"run\": not a run number"))?;
        if expected.next() != Some(index) {
            return Err(bad(&format!(
                "field \"run\": run {index} is not the next run of shard {}",
                m.shard
            )));
        }
        let values = (0..metrics)
            .map(|k| {
                let text = cell(1 + inputs + k);
                if text.is_empty() {
                    Ok(None)
                } else {
                    text.parse::<f64>().map(Some).map_err(|_| {
                        bad(&format!(
                            "field \"{}\": not a number: {text}",
                            m.metrics[k].0
                        ))
                    })
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let error = cell(1 + inputs + metrics);
        rows.push(RunRow {
            index,
            inputs: (1..=inputs).map(|k| cell(k).to_owned()).collect(),
            metrics: values,
            error: (!error.is_empty()).then(|| error.to_owned()),
        });
    }
    if let Some(next) = expected.next() {
        return Err(shard_error(
            path,
            rows.len() + 1,
            format!("ends before run {next}: the shard's runs are incomplete"),
        ));
    }
    Ok(rows)
}

fn read_envelope(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| Error::config(path.display().to_string(), format!("cannot read: {e}")))?;
    let (mut times, mut max_abs) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(path, e))?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        let number = |k: usize| {
            record
                .get(k)
                .and_then(|t| t.parse::<f64>().ok())
                .ok_or_else(|| shard_error(path, line, "not a number"))
        };
        times.push(number(0)?);
        max_abs.push(number(1)?);
    }
    Ok((times, max_abs))
}
