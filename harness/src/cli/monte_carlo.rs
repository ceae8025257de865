//! A Monte Carlo `harness run` (whole or one shard, in threads or worker
//! processes) and the outputs it and `harness merge` write the same way:
//! `runs.csv`, `summary.json`, each envelope's CSV and figure.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::run::{stem, RunArgs};
use super::{print_json, Failure, Outcome};
use crate::plot::{self, err, Plot, FONT};
use cosim::batch::BatchOptions;
use cosim::scenario::{
    envelope_stem, run_study, run_study_isolated, Envelope, Launcher, Scenario, Shard, StudyResult,
};

#[derive(serde::Serialize)]
struct Written {
    runs: usize,
    failures: usize,
    wall_seconds: f64,
    files: Vec<PathBuf>,
}

/// What a merge read and where it wrote: its report says so rather than speak
/// as if it had computed the runs.
pub(super) struct Merged<'a> {
    pub(super) folders: usize,
    pub(super) out: &'a Path,
}

/// `harness run` of a scenario with `[monte_carlo]`.
pub(super) fn run(a: &RunArgs, scn: &Scenario, json: bool) -> Outcome {
    let clock = std::time::Instant::now();
    crate::interrupt::install_handler();
    let timeout = match a.job_timeout {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            return Err(Failure::new(format!(
                "--job-timeout: must be a positive number of seconds, got {t}"
            )))
        }
        t => t.map(std::time::Duration::from_secs_f64),
    };
    let options = BatchOptions {
        threads: a.threads,
        timeout,
        progress: crate::progress::progress(!json),
        cancel: Some(&crate::interrupt::INTERRUPTED),
        ..BatchOptions::default()
    };
    let shard = a.shard.unwrap_or(Shard::WHOLE);
    let mut result = if a.isolate {
        run_study_isolated(scn, shard, &options, worker_launcher(a)?)?
    } else {
        run_study(scn, shard, &options)?
    };
    let shard_dir = |s: Shard| {
        a.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!(
                "{}_shard_{}_of_{}",
                stem(&a.scenario),
                s.index,
                s.count
            ))
        })
    };
    if crate::interrupt::requested() {
        // The finished runs are kept as a shard folder whose manifest lists the
        // runs that did not run; merge refuses it, naming them.
        let out = match a.shard {
            Some(s) => shard_dir(s),
            None => a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{}_interrupted", stem(&a.scenario)))),
        };
        result.keep_finished();
        let files = result.write_shard(&out)?;
        report(&result, files, clock.elapsed().as_secs_f64(), None, json)?;
        return Err(Failure {
            message: format!(
                "interrupted: the {} finished run(s) are in {}, and its manifest.json lists the {} missing (run again to complete the study)",
                result.rows.len(),
                out.display(),
                result.manifest.missing_runs.len()
            ),
            code: 130,
        });
    }
    let files = match a.shard {
        Some(s) => result.write_shard(&shard_dir(s))?,
        None => {
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{}_runs", stem(&a.scenario))));
            write_whole(&result, &out)?
        }
    };
    report(&result, files, clock.elapsed().as_secs_f64(), None, json)
}

/// `harness study-worker SCENARIO`: this binary as the worker process of `--isolate`.
fn worker_launcher(a: &RunArgs) -> Result<Launcher, Failure> {
    let exe = std::env::current_exe()
        .map_err(|e| Failure::new(format!("--isolate: cannot find the harness binary: {e}")))?;
    let (scenario, fmus) = (a.scenario.clone(), a.fmus.clone());
    Ok(std::sync::Arc::new(move || {
        let mut command = std::process::Command::new(&exe);
        command.arg("study-worker").arg(&scenario);
        if let Some(dir) = &fmus {
            command.arg("--fmus").arg(dir);
        }
        command
    }))
}

/// The whole study's files and the figure of each envelope.
pub(super) fn write_whole(result: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, Failure> {
    let mut files = result.write_outputs(out)?;
    for e in &result.envelopes {
        for (path, outcome) in
            plot::render(&out.join(envelope_stem(&e.name)), SIZE, &EnvelopePlot(e))
        {
            outcome.map_err(|m| Failure::new(format!("{}: {m}", path.display())))?;
            files.push(path);
        }
    }
    Ok(files)
}

/// What a run or a merge wrote: its runs, failures and files.
pub(super) fn report(
    result: &StudyResult,
    files: Vec<PathBuf>,
    wall_seconds: f64,
    merge: Option<Merged<'_>>,
    json: bool,
) -> Outcome {
    let failures = result.rows.iter().filter(|r| r.error.is_some()).count();
    let written = Written {
        runs: result.rows.len(),
        failures,
        wall_seconds,
        files,
    };
    if json {
        return print_json(&written);
    }
    if let Some(m) = merge {
        println!(
            "merged {} shard folder(s) into {}: {} run(s) of {}, {} failed, in {:.3} s",
            m.folders,
            m.out.display(),
            written.runs,
            result.manifest.runs,
            failures,
            wall_seconds,
        );
    } else {
        println!(
            "{} run(s) of {} (shard {}), {} failed, in {:.3} s ({:.1} runs/s)",
            written.runs,
            result.manifest.runs,
            result.manifest.shard,
            failures,
            wall_seconds,
            written.runs as f64 / wall_seconds.max(1e-9)
        );
    }
    for f in &written.files {
        println!("  wrote {}", f.display());
    }
    for r in result.rows.iter().filter(|r| r.error.is_some()).take(10) {
        println!(
            "  run {} failed: {}",
            r.index,
            r.error.as_deref().unwrap_or("")
        );
    }
    Ok(())
}

const SIZE: (u32, u32) = (1200, 600);

/// The largest `|signal|` over the runs against time.
struct EnvelopePlot<'a>(&'a Envelope);

impl Plot for EnvelopePlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = self.0;
        root.fill(&WHITE).map_err(err)?;
        let points: Vec<(f64, f64)> = e
            .times
            .iter()
            .copied()
            .zip(e.max_abs.iter().copied())
            .filter(|(_, y)| y.is_finite())
            .collect();
        let (t0, t1) = plot::finite_extent(e.times.iter().copied()).unwrap_or((0.0, 1.0));
        let (_, y1) = plot::finite_extent(points.iter().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let top = if y1 > 0.0 { y1 * 1.05 } else { 1.0 };
        let right = if t1 > t0 { t1 } else { t0 + 1.0 };
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("envelope '{}': max |{}| over runs", e.name, e.signal),
                (FONT, 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..right, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(format!("max |{}|", e.signal))
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                points,
                RGBColor(0, 110, 200).stroke_width(2),
            ))
            .map_err(err)?;
        Ok(())
    }
}
