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

use crate::paper::PaperFmus;
use cosim::error::Result;
pub use plan::{
    boundary_plants, plan, sweep_settings, DetectOptions, Group, BANK, DEFAULT_FLOOR, DEFAULT_SEED,
    DEFAULT_SETTING, DENSE_ENVELOPE, ENVELOPE_SEED, FLOORS, NOISE_LEVELS, ONSETS, SETTINGS,
    SETTLED_ONSET,
};
pub use report::{markdown, write_outputs};
pub use runner::{
    job_spec, run_job, run_jobs, FaultSpec, Job, JobOutcome, Loop, Outcomes, Setting, BAND,
};
pub use summary::{
    summarize, upper_bound_95, Delays, DetectSummary, GroupDetection, PairedSummary, ProductBin,
    Rate, Target, TradeOff,
};

/// Plans, runs and summarizes the study.
pub fn run_study(fmus: &PaperFmus, o: &DetectOptions) -> Result<DetectSummary> {
    o.validate()?;
    let jobs = plan(o);
    let clock = Instant::now();
    let threads = o
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .max(1);
    let results = run_jobs(fmus, &jobs, o.step, threads)?;
    let mut outcomes = Vec::with_capacity(results.len());
    let mut failed = Vec::new();
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(x) => outcomes.push(x),
            Err(e) => failed.push(format!("job {} ({:?}): {e}", job.index, job.group)),
        }
    }
    Ok(summarize(
        o,
        &outcomes,
        failed,
        clock.elapsed().as_secs_f64(),
        threads,
    ))
}

/// Runs the study and writes `detect_study.json`, `detect_study.md` and the figures.
pub fn reproduce(fmus_dir: &Path, out_dir: &Path, o: &DetectOptions) -> Result<DetectSummary> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let s = run_study(&fmus, o)?;
    write_outputs(out_dir, &s)?;
    Ok(s)
}
