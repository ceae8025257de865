//! `harness study-worker` (hidden): the worker process of `harness run --isolate`,
//! computing the runs its parent names on stdin (cosim::scenario::serve_runs).

use std::path::PathBuf;

use super::Outcome;

#[derive(clap::Args, Debug)]
pub struct StudyWorkerArgs {
    /// The Monte Carlo scenario file of the parent's run.
    pub scenario: PathBuf,
    /// As `harness run --fmus`.
    #[arg(long)]
    pub fmus: Option<PathBuf>,
}

pub(super) fn execute(a: &StudyWorkerArgs) -> Outcome {
    // Ctrl-C reaches the whole process group: the parent decides what stops, and
    // the run under way here finishes.
    let _ = ctrlc::set_handler(|| {});
    let scn = cosim::ssp::load_any(&a.scenario, a.fmus.as_deref())?;
    cosim::scenario::serve_runs(&scn, std::io::stdin().lock(), std::io::stdout().lock())?;
    Ok(())
}
