//! Co-simulation speed through the real FMU binaries: time per coupled macro step
//! (plant + controller, set/doStep/get on each, Gauss-Seidel) on one core, the
//! whole default study's wall time, and the process's peak resident memory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use qft::beam::BeamSet;

use crate::error::{Error, Result};
use crate::master::{Ordering, System};
use crate::paper::{self, JobProbes, PaperFmus, StudyOptions};
use crate::study::{FaultCase, Mode, RunAccumulator};

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchFigures {
    /// Median over repeats of the time of one coupled macro step, without the
    /// study's accumulator (ns).
    pub macro_step_ns_median: f64,
    pub macro_step_ns_min: f64,
    /// The same with the study's per-step accumulator, as a study job runs (ns).
    pub study_step_ns_median: f64,
    pub repeats: usize,
    pub steps_per_repeat: u64,
    /// Wall time of the whole default study, outputs included (s).
    pub study_wall_seconds: Option<f64>,
    pub study_jobs: Option<usize>,
    pub study_coupled_steps: Option<u64>,
    pub study_threads: Option<usize>,
    /// VmHWM of this process (MiB).
    pub peak_rss_mib: Option<f64>,
}

/// Peak resident set size (VmHWM from /proc/self/status), in MiB.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib / 1024.0)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Times `repeats` full runs (0..stop at the study's step) of the nominal plant
/// with the scheduling controller and the fixed fault; the instances are created
/// and initialized outside the timed loop.
pub fn time_macro_steps(fmus: &PaperFmus, repeats: usize, with_accumulator: bool) -> Result<(Vec<f64>, u64)> {
    let options = StudyOptions::default();
    let cfg = &options.config;
    let h = options.step;
    let n = paper::step_count(cfg.stop_time, h)?;
    let params = BeamSet::paper().nominal();
    let spec = paper::job_spec(fmus, &params, Mode::Scheduling, FaultCase::Fixed, cfg, Ordering::GaussSeidel);
    let mut per_step = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let mut system = System::instantiate(&spec, 0.0, Some(cfg.stop_time), None)?;
        system.initialize()?;
        let p = JobProbes::of(&system)?;
        let mut acc = RunAccumulator::new(cfg);
        let clock = Instant::now();
        if with_accumulator {
            for k in 0..n {
                system.step(k as f64 * h, h)?;
                acc.on_step(
                    (k + 1) as f64 * h,
                    system.real(p.y),
                    system.real(p.u),
                    system.boolean(p.fault_detected),
                );
            }
        } else {
            let mut sink = 0.0;
            for k in 0..n {
                system.step(k as f64 * h, h)?;
                sink += system.real(p.y);
            }
            std::hint::black_box(sink);
        }
        let elapsed = clock.elapsed().as_secs_f64();
        std::hint::black_box(acc.finish());
        per_step.push(elapsed * 1e9 / n as f64);
    }
    Ok((per_step, n))
}

/// All bench figures; `study` runs the whole default study into a temporary
/// folder.
pub fn run_bench(fmus_dir: &Path, repeats: usize, study: bool, threads: Option<usize>) -> Result<BenchFigures> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let (mut plain, n) = time_macro_steps(&fmus, repeats, false)?;
    let (mut with_acc, _) = time_macro_steps(&fmus, repeats, true)?;
    let min = plain.iter().copied().fold(f64::INFINITY, f64::min);
    let mut figures = BenchFigures {
        macro_step_ns_median: median(&mut plain),
        macro_step_ns_min: min,
        study_step_ns_median: median(&mut with_acc),
        repeats: plain.len(),
        steps_per_repeat: n,
        study_wall_seconds: None,
        study_jobs: None,
        study_coupled_steps: None,
        study_threads: None,
        peak_rss_mib: None,
    };
    if study {
        let out = tempfile::Builder::new()
            .prefix("harness-bench-")
            .tempdir()
            .map_err(|e| Error::io(PathBuf::from("temporary folder"), "cannot create", e))?;
        let options = StudyOptions {
            threads,
            progress: false,
            ..StudyOptions::default()
        };
        let clock = Instant::now();
        let (run, _) = paper::reproduce(fmus_dir, out.path(), &options)?;
        figures.study_wall_seconds = Some(clock.elapsed().as_secs_f64());
        figures.study_jobs = Some(run.jobs);
        figures.study_coupled_steps = Some(run.jobs as u64 * n);
        figures.study_threads = Some(run.threads);
    }
    figures.peak_rss_mib = peak_rss_mib();
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn peak_rss_is_read_on_linux() {
        if cfg!(target_os = "linux") {
            let mb = peak_rss_mib().unwrap();
            assert!(mb > 0.1 && mb < 1e6, "{mb}");
        }
    }
}
