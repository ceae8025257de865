//! Shard folders read back and merged into the whole study's result.

use std::path::{Path, PathBuf};

use super::*;
use crate::error::{Error, Result};

pub(super) fn shard_error(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::Scenario {
        path: path.to_path_buf(),
        line,
        column: 1,
        message: message.into(),
    }
}

/// The manifest fields every shard of one scenario study shares.
pub(super) const IDENTITY: [&str; 7] = [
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
pub(super) fn read_rows(path: &Path, m: &Manifest) -> Result<Vec<RunRow>> {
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

pub(super) fn read_envelope(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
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
