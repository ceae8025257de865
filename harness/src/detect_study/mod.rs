//! `harness detect-study`: how reliable the SchedulingQFT detector is, measured
//! through the real FMUs.
//!
//! Every run couples `PiezoBeam` and `SchedulingQFT` as the paper's study does
//! (Jacobi ordering, h = 1e-4 s, see [`crate::paper`]). The controller is set up
//! without a stop time, so its y_max envelope is the same 10 s envelope in every
//! run (and computed once per process).
//!
//! Two kinds of runs:
//! - **verdict runs** use the controller in scheduling mode at the floor under
//!   test; the FMU's own `fault_detected` decides, and the loop switches to Gf;
//! - **sweep runs** use the controller in fault-free mode (G always) with floor 0
//!   and read its `residual` and `threshold` outputs. Before the first detection
//!   the scheduling loop *is* the G loop, so the first detection time for any
//!   floor f is the first point where the detector's comparison
//!   `residual > max(threshold, f)` holds, evaluated here exactly as the FMU does
//!   (tested against verdict runs at several floors). One run thus answers every
//!   floor of the trade-off curve.

mod figures;
mod plan;
mod report;
mod runner;
mod summary;

use std::path::Path;
use std::time::Instant;

use crate::bench;
use crate::paper::PaperFmus;
use cosim::error::Result;
use cosim::master::Value;
use cosim::scenario::Shard;
pub use plan::{
    boundary_plants, plan, sweep_settings, DetectOptions, Group, BANK, BANK_ONSETS, CHANNEL_ONSETS,
    DEFAULT_FLOOR, DEFAULT_SEED, DEFAULT_SETTING, DENSE_ENVELOPE, ENVELOPE_SEED, FLOORS,
    NOISE_LEVELS, ONSETS, ONSET_NOISE, PAPER_RAMP, RAMP_ONSETS, RAMP_STOP, SETTINGS, SETTLED_ONSET,
};
pub use report::{markdown, write_outputs};
pub use runner::{
    job_spec, run_job, run_jobs, FaultSpec, Job, JobOutcome, Loop, Outcomes, Setting, BAND, WITHIN,
};
pub use summary::{
    summarize, upper_bound_95, ChannelSeparation, CostRatio, Delays, DetectSummary, DetectorCost,
    EstimateAt, EstimateOverTime, GroupDetection, PairedSummary, ProductBin, Rate, Target,
    TradeOff,
};

/// Alternated runs of each detector in the model bank's cost figure.
pub const COST_REPEATS: usize = 5;

/// Plans, runs and summarizes the study; with the model bank also measures
/// its cost over `cost_repeats` alternated runs (0: not measured).
pub fn run_study(
    fmus: &PaperFmus,
    o: &DetectOptions,
    cost_repeats: usize,
) -> Result<DetectSummary> {
    let share = run_share(fmus, o, Shard::WHOLE)?;
    let mut s = summarize_runs(
        o,
        &share.jobs,
        share.results,
        share.wall_seconds,
        share.threads,
    );
    if o.setting.bank_floor.is_some() && cost_repeats > 0 {
        let cost = measure_cost(fmus, cost_repeats)?;
        s.targets.push(summary::cost_target(&cost));
        s.cost = Some(cost);
    }
    Ok(s)
}

/// The coupled macro step with `detector = bank` against the envelope
/// detector's (the bench's loop: centre plant, scheduling, fixed fault), one
/// run of each in turn, over the paper's 10 s and over the time up to the end
/// of the bank's horizon (`disturbance_time + bank_horizon`, the FMU's defaults).
pub fn measure_cost(fmus: &PaperFmus, repeats: usize) -> Result<DetectorCost> {
    let horizon = fmus
        .controller
        .lookup("bank_horizon", "detect-study cost")?
        .start
        .as_deref()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .ok_or_else(|| {
            cosim::error::Error::config(
                "detect-study cost",
                "the controller declares no numeric start for bank_horizon",
            )
        })?;
    let until = beam::paper::DISTURBANCE_TIME + horizon;
    let ratio = |stop_time: Option<f64>| -> Result<CostRatio> {
        let envelope = bench::Setting {
            stop_time,
            ..bench::Setting::study(fmus.clone())
        };
        let bank = bench::Setting {
            controller: vec![("detector".to_owned(), Value::Integer(2))],
            ..envelope.clone()
        };
        let c = bench::compare_macro_steps(&envelope, &bank, Path::new(""), repeats)?;
        Ok(CostRatio {
            bank_ns: c.macro_step_ns_median,
            envelope_ns: c.reference_ns_median,
            ratio: c.ratio,
        })
    };
    Ok(DetectorCost {
        repeats,
        full_run: ratio(None)?,
        while_deciding: ratio(Some(until))?,
        bank_until: until,
    })
}

/// The jobs of one share of the study and their results, in job order.
pub struct ShareRun {
    pub jobs: Vec<Job>,
    pub results: Outcomes,
    pub wall_seconds: f64,
    pub threads: usize,
}

/// Plans the study and runs the jobs of `shard`: those whose index `j` has
/// `j mod N = K - 1`.
pub fn run_share(fmus: &PaperFmus, o: &DetectOptions, shard: Shard) -> Result<ShareRun> {
    o.validate()?;
    let jobs: Vec<Job> = plan(o)
        .into_iter()
        .filter(|j| shard.holds(j.index as u64))
        .collect();
    let clock = Instant::now();
    let threads = o
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .max(1);
    let results = run_jobs(fmus, &jobs, o.step, threads)?;
    Ok(ShareRun {
        jobs,
        results,
        wall_seconds: clock.elapsed().as_secs_f64(),
        threads,
    })
}

/// The summary of the results of `jobs` (the whole plan, in job order).
pub fn summarize_runs(
    o: &DetectOptions,
    jobs: &[Job],
    results: Outcomes,
    wall_seconds: f64,
    threads: usize,
) -> DetectSummary {
    let mut outcomes = Vec::with_capacity(results.len());
    let mut failed = Vec::new();
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(x) => outcomes.push(x),
            Err(e) => failed.push(failure_text(job, &e)),
        }
    }
    summarize(o, &outcomes, failed, wall_seconds, threads)
}

/// How the summary names a failed job.
pub fn failure_text(job: &Job, error: &str) -> String {
    format!("job {} ({:?}): {error}", job.index, job.group)
}

/// Runs the study and writes `detect_study.json`, `detect_study.md` and the figures.
pub fn reproduce(
    fmus_dir: &Path,
    out_dir: &Path,
    o: &DetectOptions,
    cost_repeats: usize,
) -> Result<DetectSummary> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let s = run_study(&fmus, o, cost_repeats)?;
    write_outputs(out_dir, &s)?;
    Ok(s)
}
