//! `harness merge`: the shard folders of a Monte Carlo scenario into its outputs
//! (written as a whole run writes them, [`super::monte_carlo`]); shards of
//! `harness reproduce` and `harness detect-study` (their manifest's `study`
//! field) merge through those commands. Also what a study's shard reports.

use std::path::{Path, PathBuf};

use super::monte_carlo::{report, write_whole, Merged};
use super::{print_json, Failure, Outcome};
use crate::shards;
use cosim::scenario::{merge_shards, Shard};

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Folder for the merged outputs.
    #[arg(long)]
    pub out: PathBuf,
    /// Every shard folder of one study (`harness run SCENARIO`, `harness
    /// reproduce` or `harness detect-study` with `--shard K/N`).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}

pub(super) fn execute(a: &MergeArgs, json: bool) -> Outcome {
    refuse_shard_as_out(&a.out, &a.shards)?;
    if let Some(first) = a.shards.first() {
        let study = shards::study_of(first)?;
        if let (Some(name), false) = (study.as_deref(), json) {
            // The study's report that follows gives the shards' jobs and time.
            println!(
                "merging {} shard folder(s) of harness {name} into {}; the shards computed:",
                a.shards.len(),
                a.out.display()
            );
        }
        match study.as_deref() {
            None => {}
            Some(shards::REPRODUCE) => return super::reproduce::merge(&a.out, &a.shards, json),
            Some(shards::DETECT_STUDY) => {
                return super::detect_study::merge(&a.out, &a.shards, json)
            }
            Some(other) => {
                return Err(Failure::new(format!(
                    "{}: field \"study\" is {other}: not a study harness merge knows",
                    first.join(cosim::shards::MANIFEST_FILE).display()
                )))
            }
        }
    }
    let clock = std::time::Instant::now();
    let merged = merge_shards(&a.shards)?;
    let files = write_whole(&merged, &a.out)?;
    let merge = Some(Merged {
        folders: a.shards.len(),
        out: &a.out,
    });
    report(&merged, files, clock.elapsed().as_secs_f64(), merge, json)
}

/// The merge writes beside the shards, never into one.
fn refuse_shard_as_out(out: &Path, dirs: &[PathBuf]) -> Outcome {
    let same = |d: &PathBuf| match (out.canonicalize(), d.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => out == d.as_path(),
    };
    if out.join(cosim::shards::MANIFEST_FILE).exists() || dirs.iter().any(same) {
        return Err(Failure::new(format!(
            "--out {}: a shard folder; the merge writes into another folder and leaves the shards as they are",
            out.display()
        )));
    }
    Ok(())
}

#[derive(serde::Serialize)]
struct ShardWritten<'a> {
    shard: Shard,
    jobs: usize,
    failed: usize,
    wall_seconds: f64,
    files: &'a [PathBuf],
}

/// What the shard of a study (`reproduce` or `detect-study --shard K/N`) did.
pub(super) fn report_shard(
    files: &[PathBuf],
    shard: Shard,
    jobs: usize,
    failures: &[String],
    wall_seconds: f64,
    json: bool,
) -> Outcome {
    if json {
        return print_json(&ShardWritten {
            shard,
            jobs,
            failed: failures.len(),
            wall_seconds,
            files,
        });
    }
    println!(
        "shard {shard}: {jobs} job(s), {} failed, in {wall_seconds:.2} s",
        failures.len()
    );
    for f in files {
        println!("  wrote {}", f.display());
    }
    Ok(())
}

/// A shard stopped by Ctrl-C: its records stay, without a manifest.
pub(super) fn interrupted_shard(out: &Path) -> Failure {
    Failure {
        message: format!(
            "interrupted: the finished jobs are in {} (no manifest: run the shard again to complete it)",
            out.display()
        ),
        code: 130,
    }
}
