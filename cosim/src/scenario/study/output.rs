//! What a study writes: `runs.csv`, `summary.json`, the envelopes, a shard's manifest.

use std::path::{Path, PathBuf};

use super::*;
use crate::error::{Error, Result};

pub(super) fn number_text(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| format!("{x}"))
}

pub(super) fn csv_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::config(path.display().to_string(), format!("CSV: {e}"))
}

/// Statistics of one scalar metric over the completed runs.
#[derive(serde::Serialize)]
pub(super) struct MetricSummary<'a> {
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
pub(super) struct Quantiles {
    p05: Option<f64>,
    p25: Option<f64>,
    p50: Option<f64>,
    p75: Option<f64>,
    p95: Option<f64>,
}

#[derive(serde::Serialize)]
pub(super) struct Summary<'a> {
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
pub(super) struct EnvelopeSummary<'a> {
    name: &'a str,
    signal: &'a str,
    file: String,
    max: Option<f64>,
}

/// The `q` quantile of sorted values, linear between order statistics.
pub(super) fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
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
