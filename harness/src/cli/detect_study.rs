//! `harness detect-study`: the detection study's sizes and detector settings, its
//! outputs and its targets.

use std::path::{Path, PathBuf};

use super::{print_json, Outcome};
use crate::detect_study::{self, DetectOptions, DetectSummary};
use crate::paper::{FmuIdentity, PaperFmus};
use crate::shards;
use cosim::scenario::Shard;

/// The detector of `harness detect-study --detector`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetectorArg {
    /// Eq. (3) against the y_max envelope (the controller's default).
    Envelope,
    /// The model bank (`detector = bank`).
    Bank,
}

/// Options of `harness detect-study`; sizes default to the full study.
#[derive(clap::Args, Debug)]
pub struct DetectStudyArgs {
    /// Output folder (default `target/detect-study`, with `--shard K/N`
    /// `target/detect-study_shard_K_of_N`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Folder holding PiezoBeam.fmu and SchedulingQFT.fmu.
    #[arg(long, default_value = "target/fmu")]
    pub fmus: PathBuf,
    /// Small sizes for a quick check (overridden by the size options given).
    #[arg(long)]
    pub quick: bool,
    /// Fault-free runs on plants drawn uniformly from the plant set.
    #[arg(long)]
    pub fault_free: Option<usize>,
    /// Fault-free runs on plants on the faces of the plant set.
    #[arg(long)]
    pub boundary: Option<usize>,
    /// Horizon of those fault-free runs (s).
    #[arg(long)]
    pub fault_free_horizon: Option<f64>,
    /// Fault-free 10 s runs per noise level (trade-off curve).
    #[arg(long)]
    pub noise_runs: Option<usize>,
    /// Paired scheduling / passive runs per fault shape.
    #[arg(long)]
    pub pairs: Option<usize>,
    /// Runs with ka, ks in [0.3, 0.9].
    #[arg(long)]
    pub range_runs: Option<usize>,
    /// Runs per single-channel fault (actuator only, sensor only).
    #[arg(long)]
    pub channel_runs: Option<usize>,
    /// Runs per onset time.
    #[arg(long)]
    pub onset_runs: Option<usize>,
    /// Faulty runs per noise level.
    #[arg(long)]
    pub noisy_fault_runs: Option<usize>,
    /// Extra fault-free 10 s runs at noise 1e-4 and the verdict margin.
    #[arg(long)]
    pub noise_target_runs: Option<usize>,
    /// With `--detector bank`: 10 s ramp runs per ramp, plant group and noise level.
    #[arg(long)]
    pub ramp_runs: Option<usize>,
    /// Detector floor of the verdict runs (m); must be one of the trade-off floors
    /// for the sweep tables to show it.
    #[arg(long)]
    pub floor: Option<f64>,
    /// Margin on y_max of the verdict runs and of the single-setting sweeps.
    #[arg(long)]
    pub margin: Option<f64>,
    /// Time constant of the residual filter (s) of the verdict runs and of the
    /// single-setting sweeps; 0: unfiltered.
    #[arg(long)]
    pub filter: Option<f64>,
    /// Which detector the verdict runs use, also swept beside the envelope
    /// settings: `bank` is the model-bank detector with `--floor` as its floor.
    #[arg(long, value_enum, default_value_t = DetectorArg::Envelope)]
    pub detector: DetectorArg,
    /// With `--detector bank`: alternated runs of each detector timing the
    /// coupled macro step (0: not measured; a sharded run does not measure it).
    #[arg(long, default_value_t = detect_study::COST_REPEATS)]
    pub cost_repeats: usize,
    /// Seed of the plant, fault and noise draws (not 1: the envelope's seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Compute only the jobs j with j mod N = K - 1 and write a shard folder for
    /// `harness merge`.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
}

impl DetectStudyArgs {
    /// The study's options: the full or quick sizes, with the values given.
    pub fn options(&self) -> DetectOptions {
        let mut o = if self.quick {
            DetectOptions::quick()
        } else {
            DetectOptions::default()
        };
        let set = |slot: &mut usize, v: Option<usize>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut o.fault_free_interior, self.fault_free);
        set(&mut o.fault_free_boundary, self.boundary);
        set(&mut o.noise_runs, self.noise_runs);
        set(&mut o.paired_runs, self.pairs);
        set(&mut o.range_runs, self.range_runs);
        set(&mut o.channel_runs, self.channel_runs);
        set(&mut o.onset_runs, self.onset_runs);
        set(&mut o.noisy_fault_runs, self.noisy_fault_runs);
        set(&mut o.noise_target_runs, self.noise_target_runs);
        set(&mut o.ramp_runs, self.ramp_runs);
        if let Some(h) = self.fault_free_horizon {
            o.fault_free_horizon = h;
        }
        if let Some(f) = self.floor {
            o.floor = f;
        }
        if let Some(m) = self.margin {
            o.setting.margin = m;
        }
        if let Some(f) = self.filter {
            o.setting.filter = f;
        }
        if self.detector == DetectorArg::Bank {
            o.setting.bank_floor = Some(o.floor);
        }
        if let Some(s) = self.seed {
            o.seed = s;
        }
        o.threads = self.threads;
        o
    }
}

/// Runs the study, writes its outputs and prints the targets.
pub(super) fn execute(a: &DetectStudyArgs, json: bool) -> Outcome {
    let o = a.options();
    if let Some(shard) = a.shard {
        return run_shard(a, &o, shard, json);
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let s: DetectSummary = detect_study::reproduce(&a.fmus, &out, &o, a.cost_repeats)?;
    report(&out, &s, json)
}

const DEFAULT_OUT: &str = "target/detect-study";

/// `--shard K/N`: runs the share and writes its shard folder.
fn run_shard(a: &DetectStudyArgs, o: &DetectOptions, shard: Shard, json: bool) -> Outcome {
    crate::interrupt::install_handler();
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{DEFAULT_OUT}_shard_{}_of_{}",
            shard.index, shard.count
        ))
    });
    let fmus = PaperFmus::open(&a.fmus)?;
    let run = detect_study::run_share(&fmus, o, shard)?;
    let interrupted = crate::interrupt::requested();
    let identity = FmuIdentity::of(&fmus, &a.fmus);
    let files = shards::write_detect_shard(&out, o, &identity, shard, &run, interrupted)?;
    let failures: Vec<String> = run
        .jobs
        .iter()
        .zip(&run.results)
        .filter_map(|(j, r)| r.as_ref().err().map(|e| detect_study::failure_text(j, e)))
        .collect();
    super::merge::report_shard(
        &files,
        shard,
        run.jobs.len(),
        &failures,
        run.wall_seconds,
        json,
    )?;
    if interrupted {
        return Err(super::merge::interrupted_shard(&out));
    }
    Ok(())
}

/// `harness merge` of `harness detect-study` shards.
pub(super) fn merge(out: &Path, dirs: &[PathBuf], json: bool) -> Outcome {
    let s = shards::merge_detect(dirs)?;
    detect_study::write_outputs(out, &s)?;
    report(out, &s, json)
}

fn report(out: &Path, s: &DetectSummary, json: bool) -> Outcome {
    if json {
        return print_json(&s.targets);
    }
    println!(
        "detect-study: {} runs in {:.1} s on {} threads ({} failed); outputs in {}",
        s.jobs,
        s.wall_seconds,
        s.threads,
        s.failed.len(),
        out.display()
    );
    for t in &s.targets {
        println!("  [{}] {}: {}", t.verdict(), t.name, t.measured);
    }
    Ok(())
}
