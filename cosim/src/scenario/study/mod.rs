//! Running a Monte Carlo scenario, its shards, and merging shard folders.
//!
//! Run `r` of a scenario with `G` sweep points and `M` Monte Carlo runs is sweep
//! point `r / M` with the draws of Monte Carlo run `r % M`: every point sees the
//! same draws. Shard `K/N` computes the runs `r` with `r % N == K - 1`, so each
//! shard gets a share of every sweep point. One unsharded run and the merge of
//! its shards write the same bytes: both write what [`StudyResult::write`] makes
//! of the same rows, and every number goes through text that reads back exactly.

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

mod merge;
mod metrics;
mod output;

pub use merge::merge_shards;
pub(crate) use metrics::Measured;
use metrics::{kind_name, tracker};
use output::csv_error;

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
