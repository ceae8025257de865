//! Shard folders of the paper's study (`harness reproduce --shard K/N`) and of the
//! detection study (`harness detect-study --shard K/N`), and their merge.
//!
//! A shard computes the jobs `j` of the study's fixed job list with
//! `j mod N = K - 1` and writes `records.cbor`, every job's result with the
//! study's inputs (CBOR keeps every number exactly, NaN included), then
//! `manifest.json` ([`cosim::shards`]): the study, the shard, the fields that
//! identify the study and the SHA-256 of `records.cbor`. The merge checks the set
//! of folders, puts the results back in job order and writes the outputs through
//! the code an unsharded run writes them with, so both give the same bytes.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::detect_study::{self, DetectOptions, DetectSummary, Job, JobOutcome, ShareRun};
use crate::files::write_atomic;
use crate::paper::{self, FmuIdentity, JobResults, StudyOptions, StudyRun};
use crate::study::{JobKey, StudyConfig};
use beam::BeamParams;
use cosim::error::{Error, Result};
use cosim::master::Ordering;
use cosim::scenario::Shard;
use cosim::shards::{read_shard_set, sha256_hex, ShardFolder, MANIFEST_FILE};

/// The per-job records of a shard.
pub const RECORDS_FILE: &str = "records.cbor";
/// `study` of a `harness reproduce` shard.
pub const REPRODUCE: &str = "reproduce";
/// `study` of a `harness detect-study` shard.
pub const DETECT_STUDY: &str = "detect-study";

/// `manifest.json` of a study shard: its identity (flattened) and what it did.
#[derive(Serialize, Deserialize)]
struct Manifest<I> {
    study: String,
    shard: Shard,
    #[serde(flatten)]
    identity: I,
    /// Jobs of this shard and how many failed.
    jobs: usize,
    failed: usize,
    threads: usize,
    wall_seconds: f64,
    records_sha256: String,
}

/// What a study shard did, as its manifest says.
struct ShardWork {
    shard: Shard,
    jobs: usize,
    failed: usize,
    threads: usize,
    wall_seconds: f64,
}

/// Writes `records.cbor`, then `manifest.json` (none when `finished` is false:
/// an interrupted shard, which the merge refuses). Returns the paths written.
fn write_shard<I: Serialize, R: Serialize>(
    dir: &Path,
    study: &str,
    identity: I,
    work: &ShardWork,
    records: &R,
    finished: bool,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io(dir, "cannot create the shard folder", e))?;
    let manifest_path = dir.join(MANIFEST_FILE);
    // A manifest left from an earlier run must not vouch for the new records.
    match std::fs::remove_file(&manifest_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(Error::io(
                &manifest_path,
                "cannot remove the earlier manifest",
                e,
            ))
        }
        _ => {}
    }
    let mut bytes = Vec::new();
    ciborium::into_writer(records, &mut bytes).map_err(|e| Error::Output {
        path: dir.join(RECORDS_FILE),
        message: format!("CBOR: {e}"),
    })?;
    let records_path = dir.join(RECORDS_FILE);
    write_atomic(&records_path, &bytes).map_err(|message| Error::Output {
        path: records_path.clone(),
        message,
    })?;
    let mut files = vec![records_path];
    if finished {
        let manifest = Manifest {
            study: study.to_owned(),
            shard: work.shard,
            identity,
            jobs: work.jobs,
            failed: work.failed,
            threads: work.threads,
            wall_seconds: work.wall_seconds,
            records_sha256: sha256_hex(&bytes),
        };
        let mut text = serde_json::to_vec_pretty(&manifest).map_err(|e| Error::Output {
            path: manifest_path.clone(),
            message: format!("JSON: {e}"),
        })?;
        text.push(b'\n');
        write_atomic(&manifest_path, &text).map_err(|message| Error::Output {
            path: manifest_path.clone(),
            message,
        })?;
        files.push(manifest_path);
    }
    Ok(files)
}

/// A shard's manifest and records, the records checked against the manifest's
/// digest.
fn read_shard<I: DeserializeOwned, R: DeserializeOwned>(
    folder: &ShardFolder,
) -> Result<(Manifest<I>, R)> {
    let manifest: Manifest<I> = serde_json::from_value(folder.manifest.clone()).map_err(|e| {
        folder.error(
            "study",
            format!("not a manifest of this study's shards: {e}"),
        )
    })?;
    let path = folder.dir.join(RECORDS_FILE);
    let bytes =
        std::fs::read(&path).map_err(|e| Error::io(&path, "cannot read the shard's records", e))?;
    if sha256_hex(&bytes) != manifest.records_sha256 {
        return Err(folder.error(
            "records_sha256",
            format!(
                "field \"records_sha256\" does not match {}: the records changed after the shard finished",
                path.display()
            ),
        ));
    }
    let records = ciborium::from_reader(bytes.as_slice()).map_err(|e| Error::Output {
        path: path.clone(),
        message: format!("not the records of this study's shards: {e}"),
    })?;
    Ok((manifest, records))
}

/// The `study` of the shard folder `dir` (`None`: a Monte Carlo scenario's
/// shard, whose manifest has no such field).
pub fn study_of(dir: &Path) -> Result<Option<String>> {
    let folder = ShardFolder::read(dir)?;
    Ok(folder
        .field("study")
        .and_then(|v| v.as_str())
        .map(str::to_owned))
}

/// Puts each shard's results (its share, in job order) back in the order of the
/// whole job list, checking that each shard holds exactly its share.
fn interleave<T>(
    total: usize,
    shards: Vec<(&ShardFolder, Vec<(usize, T)>)>,
) -> Result<Vec<(usize, T)>> {
    let mut slots: Vec<Option<(usize, T)>> = (0..total).map(|_| None).collect();
    for (folder, results) in shards {
        let path = folder.dir.join(RECORDS_FILE);
        let mut expected = (0..total).filter(|&j| folder.shard.holds(j as u64));
        for (j, r) in results {
            if expected.next() != Some(j) {
                return Err(Error::config(
                    path.display().to_string(),
                    format!("job {j} is not the next job of shard {}", folder.shard),
                ));
            }
            if let Some(slot) = slots.get_mut(j) {
                *slot = Some((j, r));
            }
        }
        if let Some(j) = expected.next() {
            return Err(Error::config(
                path.display().to_string(),
                format!("ends before job {j}: the shard's jobs are incomplete"),
            ));
        }
    }
    Ok(slots.into_iter().flatten().collect())
}

/// The records of `folder` hold other inputs than those of `first` (which the
/// manifests did not show: a records file from elsewhere).
fn inputs_differ(folder: &ShardFolder, first: &ShardFolder) -> Error {
    Error::config(
        folder.dir.join(RECORDS_FILE).display().to_string(),
        format!(
            "the study's inputs differ from those of {}",
            first.dir.join(RECORDS_FILE).display()
        ),
    )
}

/// Sum of the shards' wall times and shard 1's thread count.
fn totals<I>(manifests: &[Manifest<I>]) -> (f64, usize) {
    (
        manifests.iter().map(|m| m.wall_seconds).sum(),
        manifests.first().map_or(1, |m| m.threads),
    )
}

// ---- harness reproduce -------------------------------------------------------

/// What makes two `harness reproduce` shards parts of one study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReproduceIdentity {
    pub plants: usize,
    pub seed: u64,
    pub step: f64,
    pub ordering: Ordering,
    pub reuse_initialized: bool,
    /// The merge writes the frequency-domain section (not Monte Carlo) unless
    /// the shards ran with `--skip-qft`.
    pub frequency_domain: bool,
    /// The shards also ran the scheduling design with the model-bank detector.
    #[serde(default)]
    pub bank: bool,
    pub config: StudyConfig,
    pub fmus: FmuIdentity,
}

const REPRODUCE_KEYS: [&str; 10] = [
    "study",
    "plants",
    "seed",
    "step",
    "ordering",
    "reuse_initialized",
    "frequency_domain",
    "bank",
    "config",
    "fmus",
];

impl ReproduceIdentity {
    /// The study's options without the run's own (threads, timeout, progress).
    pub fn options(&self) -> StudyOptions {
        StudyOptions {
            config: self.config.clone(),
            plants: self.plants,
            seed: self.seed,
            step: self.step,
            ordering: self.ordering,
            reuse_initialized: self.reuse_initialized,
            bank: self.bank,
            progress: false,
            ..StudyOptions::default()
        }
    }
}

#[derive(Serialize, Deserialize)]
struct ReproduceRecords {
    identity: ReproduceIdentity,
    plants: Vec<BeamParams>,
    /// `(j, key, result)` of job `j` of [`paper::jobs`].
    results: Vec<(
        usize,
        JobKey,
        std::result::Result<crate::study::RunResult, String>,
    )>,
}

/// Writes the shard folder of `run`, the share `shard` of the study.
pub fn write_reproduce_shard(
    dir: &Path,
    identity: &ReproduceIdentity,
    shard: Shard,
    run: &StudyRun,
) -> Result<Vec<PathBuf>> {
    let positions = (0..).step_by(usize::try_from(shard.count).unwrap_or(usize::MAX));
    let records = ReproduceRecords {
        identity: identity.clone(),
        plants: run.plants.clone(),
        results: positions
            .map(|p: usize| p + (shard.index as usize - 1))
            .zip(&run.results)
            .map(|(j, (key, r))| (j, *key, r.clone()))
            .collect(),
    };
    let work = ShardWork {
        shard,
        jobs: run.jobs,
        failed: run.failed,
        threads: run.threads,
        wall_seconds: run.wall_seconds,
    };
    write_shard(dir, REPRODUCE, identity, &work, &records, !run.interrupted)
}

/// Combines `harness reproduce` shard folders into the whole study's run.
pub fn merge_reproduce(dirs: &[PathBuf]) -> Result<(ReproduceIdentity, StudyRun)> {
    let set = read_shard_set(dirs, &REPRODUCE_KEYS)?;
    let mut manifests = Vec::new();
    let mut shares = Vec::new();
    let mut first: Option<(ReproduceIdentity, Vec<BeamParams>)> = None;
    for folder in &set {
        let (m, r): (Manifest<ReproduceIdentity>, ReproduceRecords) = read_shard(folder)?;
        match &first {
            None => first = Some((r.identity.clone(), r.plants.clone())),
            Some((identity, plants)) if *identity != r.identity || *plants != r.plants => {
                return Err(inputs_differ(folder, &set[0]))
            }
            Some(_) => {}
        }
        manifests.push(m);
        shares.push((
            folder,
            r.results
                .into_iter()
                .map(|(j, key, result)| (j, (key, result)))
                .collect(),
        ));
    }
    let Some((identity, plants)) = first else {
        return Err(Error::config("merge", "no shard folder given"));
    };
    let all = paper::jobs(identity.plants, identity.bank);
    let results: JobResults = interleave(all.len(), shares)?
        .into_iter()
        .map(|(j, (key, result))| {
            if all.get(j) == Some(&key) {
                Ok((key, result))
            } else {
                Err(Error::config(
                    RECORDS_FILE,
                    format!("job {j} is {key:?}, not the job of the study's list"),
                ))
            }
        })
        .collect::<Result<_>>()?;
    let (wall_seconds, threads) = totals(&manifests);
    let failed = results.iter().filter(|(_, r)| r.is_err()).count();
    Ok((
        identity,
        StudyRun {
            plants,
            jobs: results.len(),
            failed,
            interrupted: false,
            wall_seconds,
            threads,
            results,
        },
    ))
}

// ---- harness detect-study ----------------------------------------------------

/// What makes two `harness detect-study` shards parts of one study: its
/// options (the thread count aside) and FMUs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct DetectIdentity {
    options: DetectOptions,
    fmus: FmuIdentity,
}

const DETECT_KEYS: [&str; 3] = ["study", "options", "fmus"];

/// The options as they identify the study: the thread count changes no result.
fn without_threads(o: &DetectOptions) -> DetectOptions {
    DetectOptions {
        threads: None,
        ..o.clone()
    }
}

#[derive(Serialize, Deserialize)]
struct DetectRecords {
    /// Threads included: the merged summary shows shard 1's options.
    options: DetectOptions,
    fmus: FmuIdentity,
    results: Vec<(usize, std::result::Result<JobOutcome, String>)>,
}

/// Writes the shard folder of `run`, the share `shard` of the study.
pub fn write_detect_shard(
    dir: &Path,
    options: &DetectOptions,
    fmus: &FmuIdentity,
    shard: Shard,
    run: &ShareRun,
    interrupted: bool,
) -> Result<Vec<PathBuf>> {
    let identity = DetectIdentity {
        options: without_threads(options),
        fmus: fmus.clone(),
    };
    let records = DetectRecords {
        options: options.clone(),
        fmus: fmus.clone(),
        results: run
            .jobs
            .iter()
            .map(|j| j.index)
            .zip(run.results.iter().cloned())
            .collect(),
    };
    let work = ShardWork {
        shard,
        jobs: run.jobs.len(),
        failed: run.results.iter().filter(|r| r.is_err()).count(),
        threads: run.threads,
        wall_seconds: run.wall_seconds,
    };
    write_shard(dir, DETECT_STUDY, identity, &work, &records, !interrupted)
}

/// Combines `harness detect-study` shard folders into the study's summary:
/// wall time the sum of the shards', threads and options as shard 1 ran.
pub fn merge_detect(dirs: &[PathBuf]) -> Result<DetectSummary> {
    let set = read_shard_set(dirs, &DETECT_KEYS)?;
    let mut manifests = Vec::new();
    let mut shares = Vec::new();
    let mut first: Option<DetectRecords> = None;
    for folder in &set {
        let (m, mut r): (Manifest<DetectIdentity>, DetectRecords) = read_shard(folder)?;
        let results = std::mem::take(&mut r.results);
        match &first {
            None => first = Some(r),
            Some(f)
                if f.fmus != r.fmus
                    || without_threads(&f.options) != without_threads(&r.options) =>
            {
                return Err(inputs_differ(folder, &set[0]))
            }
            Some(_) => {}
        }
        manifests.push(m);
        shares.push((folder, results));
    }
    let Some(DetectRecords { options, .. }) = first else {
        return Err(Error::config("merge", "no shard folder given"));
    };
    let jobs: Vec<Job> = detect_study::plan(&options);
    let results = interleave(jobs.len(), shares)?
        .into_iter()
        .map(|(j, r)| match &r {
            Ok(o) if jobs.get(j) != Some(&o.job) => Err(Error::config(
                RECORDS_FILE,
                format!("job {j} differs from the job the options plan"),
            )),
            _ => Ok(r),
        })
        .collect::<Result<Vec<_>>>()?;
    let (wall_seconds, threads) = totals(&manifests);
    Ok(detect_study::summarize_runs(
        &options,
        &jobs,
        results,
        wall_seconds,
        threads,
    ))
}
