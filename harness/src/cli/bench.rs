//! `harness bench`: co-simulation speed figures.

use std::path::PathBuf;

use super::{print_json, Outcome};
use crate::bench::{run_bench, BenchFigures};

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Folder holding PiezoBeam.fmu and SchedulingQFT.fmu.
    #[arg(long, default_value = "target/fmu")]
    pub fmus: PathBuf,
    /// Repeats of the 1e5-step run timed per step.
    #[arg(long, default_value_t = 7)]
    pub repeats: usize,
    /// Skip timing the whole default study.
    #[arg(long)]
    pub no_study: bool,
    /// Worker threads for the study (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also time fmpy driving the same FMUs with this Python (which must have
    /// fmpy installed), and compare its results.
    #[arg(long, value_name = "PYTHON")]
    pub fmpy: Option<PathBuf>,
    /// Also time the coupled macro step through the FMUs of this folder (for
    /// example target/fmi3), alternated run by run with --fmus, and print the ratio.
    #[arg(long, value_name = "FMUS")]
    pub compare: Option<PathBuf>,
}

pub(super) fn execute(a: &BenchArgs, json: bool) -> Outcome {
    let figures = run_bench(
        &a.fmus,
        a.repeats,
        !a.no_study,
        a.threads,
        a.fmpy.as_deref(),
        a.compare.as_deref(),
    )?;
    if json {
        return print_json(&figures);
    }
    print_figures(&figures);
    Ok(())
}

fn print_figures(figures: &BenchFigures) {
    println!(
        "coupled macro step (plant + controller, set/doStep/get of the connections, Gauss-Seidel, one core): median {:.1} ns, min {:.1} ns over {} runs of {} steps",
        figures.macro_step_ns_median, figures.macro_step_ns_min, figures.repeats, figures.steps_per_repeat
    );
    println!(
        "  reading the study's probes too (y, fault_detected; the fmpy loop): median {:.1} ns",
        figures.probed_step_ns_median
    );
    println!(
        "  feeding them to the study's per-step accumulator: median {:.1} ns",
        figures.study_step_ns_median
    );
    println!(
        "instantiating and initializing plant + controller (once per job): median {:.1} ms",
        figures.init_ms_median
    );
    if let (Some(w), Some(j), Some(s), Some(t)) = (
        figures.study_wall_seconds,
        figures.study_jobs,
        figures.study_coupled_steps,
        figures.study_threads,
    ) {
        println!("whole default study: {j} jobs, {s} coupled steps, outputs included: {w:.2} s wall on {t} thread(s)");
    }
    if let Some(m) = figures.peak_rss_mib {
        println!("peak resident memory: {m:.1} MiB");
    }
    if let Some(c) = &figures.compared {
        println!(
            "coupled macro step through {}, alternated with --fmus: median {:.1} ns against {:.1} ns, ratio {:.3}",
            c.fmus.display(),
            c.macro_step_ns_median,
            c.reference_ns_median,
            c.ratio
        );
    }
    if let Some(f) = &figures.fmpy {
        println!(
            "fmpy, same FMUs and probed loop in Python: {:.0} ns per step over {} steps, {:.0}x the harness on that loop; results differ by at most {:e}",
            f.ns_per_step, f.steps, f.ratio, f.max_abs_difference
        );
    }
}
