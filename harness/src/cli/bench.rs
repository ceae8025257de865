//! `harness bench`: co-simulation speed figures.

use std::path::PathBuf;

use super::{parse_assignments, print_json, Outcome};
use crate::bench::{run_bench, BenchFigures, BenchRequest, Setting};
use crate::paper::PaperFmus;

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
    /// Time the whole default study without its model-bank runs (as `harness
    /// reproduce --skip-bank`).
    #[arg(long)]
    pub skip_bank: bool,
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
    /// A plant parameter set on top of the study's, `name=value`; repeatable.
    #[arg(long = "plant-param", value_name = "NAME=VALUE")]
    pub plant_params: Vec<String>,
    /// A controller parameter set on top of the study's (`detector=bank`);
    /// repeatable.
    #[arg(long = "controller-param", value_name = "NAME=VALUE")]
    pub controller_params: Vec<String>,
    /// Also time the coupled macro step with this controller parameter set on
    /// top of --controller-param (and through --compare's FMUs if given),
    /// alternated run by run, and print the ratio; repeatable.
    #[arg(long = "compare-controller-param", value_name = "NAME=VALUE")]
    pub compare_controller_params: Vec<String>,
    /// End the timed runs here (s) instead of at the study's stop time.
    #[arg(long, allow_hyphen_values = true)]
    pub stop_time: Option<f64>,
}

pub(super) fn execute(a: &BenchArgs, json: bool) -> Outcome {
    let setting = |fmus: PaperFmus, compared: &[String]| -> cosim::error::Result<Setting> {
        let plant = parse_assignments(&fmus.plant, &a.plant_params, "--plant-param")?;
        let mut controller =
            parse_assignments(&fmus.controller, &a.controller_params, "--controller-param")?;
        for (name, value) in
            parse_assignments(&fmus.controller, compared, "--compare-controller-param")?
        {
            controller.retain(|(n, _)| *n != name);
            controller.push((name, value));
        }
        Ok(Setting {
            fmus,
            plant,
            controller,
            stop_time: a.stop_time,
        })
    };
    let own = setting(PaperFmus::open(&a.fmus)?, &[])?;
    let compare = match (&a.compare, a.compare_controller_params.is_empty()) {
        (None, true) => None,
        (dir, _) => {
            let dir = dir.as_deref().unwrap_or(&a.fmus);
            Some((
                setting(PaperFmus::open(dir)?, &a.compare_controller_params)?,
                dir,
            ))
        }
    };
    let figures = run_bench(&BenchRequest {
        fmus_dir: &a.fmus,
        setting: own,
        repeats: a.repeats,
        study: !a.no_study,
        study_bank: !a.skip_bank,
        threads: a.threads,
        fmpy_python: a.fmpy.as_deref(),
        compare,
    })?;
    if json {
        return print_json(&figures);
    }
    print_figures(&figures);
    Ok(())
}

fn print_figures(figures: &BenchFigures) {
    println!(
        "coupled macro step (plant + controller, set/doStep/get of the connections, Gauss-Seidel, one core): median {:.1} ns, min {:.1} ns over {} runs of {} steps (0..{} s){}",
        figures.macro_step_ns_median,
        figures.macro_step_ns_min,
        figures.repeats,
        figures.steps_per_repeat,
        figures.stop_time,
        params_text(&figures.plant_params, &figures.controller_params)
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
            "coupled macro step through {}{}, alternated with the above: median {:.1} ns against {:.1} ns, ratio {:.3}",
            c.fmus.display(),
            params_text(&figures.plant_params, &c.controller_params),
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

/// ", plant a = 1, controller detector = 2": the parameters a setting set, as
/// the instances read them back.
fn params_text(plant: &[(String, f64)], controller: &[(String, f64)]) -> String {
    let mut text = String::new();
    for (who, params) in [("plant", plant), ("controller", controller)] {
        if !params.is_empty() {
            let list: Vec<String> = params.iter().map(|(n, v)| format!("{n} = {v}")).collect();
            text.push_str(&format!(", {who} {}", list.join(", ")));
        }
    }
    text
}
