//! The paper's Monte Carlo study (section 5.3) through the real FMU binaries:
//! N plants drawn from the plant set of Eq. (5), times the fault cases (fixed,
//! varying), times the designs (fault-free G, passive Gf, scheduling).
//!
//! The two binaries are loaded once and each job creates and initializes its own
//! plant and controller instances. With `StudyOptions::reuse_initialized`
//! (`--reuse-initialized`) an instance whose parameters did not change since the
//! worker's previous job (the controller, for jobs of one design) is instead
//! returned to its snapshot right after initialization with `fmi2SetFMUstate`
//! ([`WarmSystem`]); that pays off when an FMU's initialization is costly, and a
//! restored run is bitwise the same as a fresh one (tested). Jobs run in parallel
//! and are collected in job order, and a job's result depends only on its inputs,
//! so the outputs are bitwise the same whatever the number of threads. A job
//! keeps no full-rate trace: its metrics are
//! accumulated while stepping (see [`crate::study::RunAccumulator`]).
//!
//! The co-simulation of one job, exactly (the cross-checks replicate it):
//! - instances `plant` (PiezoBeam) then `controller` (SchedulingQFT), connections
//!   `plant.ym -> controller.ym` and `controller.u -> plant.u`;
//! - `fmi2SetupExperiment(start 0, stop = stop_time)`, parameters set, then
//!   initialization; the accumulator sees t = 0 with the initial outputs;
//! - fixed step h (1e-4 s), `t_k = k h`, **Jacobi** ordering by default: both
//!   instances get the other's output at `t_k` (plant: `u(t_k)`, controller:
//!   `ym(t_k)`), both step to `t_k+1`, then `ym`, `y`, `u` and `fault_detected` at
//!   `t_k+1` are read and the accumulator sees `(t_k+1, y, u, fault_detected)`.
//!   This is the sampled-data loop with a zero-order hold on both sides, in which
//!   `u(t)` depends only on `ym` before `t`, as in the continuous loop.
//!
//! Why not Gauss-Seidel here: with the plant first, the controller integrates
//! `ym(t_k+1)` over `[t_k, t_k+1]`, one step ahead. At the disturbance step
//! (t = 0.5 s, a sample of the Table 1 grid) `u(0.5)` is then already the
//! controller's jump (several volts for Gf) instead of the continuous loop's 0.
//! Measured over the default draw, that single sample adds about 0.9 to the passive
//! design's 2-norm, so scheduling minus passive comes out at -1.1 instead of the
//! paper's -0.25 (1-norm -20 instead of -14.5). With Jacobi: -0.23 and -14.7.
//! `--ordering gauss-seidel` runs it that way.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering as AtomicOrdering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::interrupt::INTERRUPTED;

use beam::{BeamParams, BeamSet};
use cosim::batch::{self, BatchOptions};

use crate::study::{
    self, Detector, FaultCase, JobKey, Mode, RunAccumulator, RunResult, StudyConfig,
};
use cosim::error::{Error, Result};
use cosim::fmi::{Fmu, InstanceOptions, StepOutcome};
use cosim::master::{InstanceSpec, Ordering, Probe, System, SystemSpec, Value, WarmSystem};
use cosim::scenario::Shard;

/// Seed of the default plant draw. Any seed gives a valid study; this one is
/// fixed so that the default report is reproducible (it is the paper's year).
pub const DEFAULT_SEED: u64 = 2019;
/// The paper draws 128 plants.
pub const DEFAULT_PLANTS: usize = 128;
/// The communication step docs/reading.md#step settles on.
pub const DEFAULT_STEP: f64 = beam::paper::COMMUNICATION_STEP;
/// File names the xtask writes into `target/fmu`.
pub const PLANT_FMU: &str = "PiezoBeam.fmu";
pub const CONTROLLER_FMU: &str = "SchedulingQFT.fmu";

/// Chunks of jobs per worker thread: enough to balance the load, few enough that
/// with `reuse_initialized` each chunk reuses its initialized controller for many
/// plants.
const CHUNKS_PER_THREAD: usize = 4;

/// How often (in steps) a job looks at the interruption flag.
const CHECK_EVERY: u64 = 4096;

/// The plant and controller FMUs of the paper.
#[derive(Clone, Debug)]
pub struct PaperFmus {
    pub plant: Fmu,
    pub controller: Fmu,
}

impl PaperFmus {
    /// Opens `PiezoBeam.fmu` and `SchedulingQFT.fmu` from `dir`.
    pub fn open(dir: &Path) -> Result<PaperFmus> {
        let open = |name: &str| {
            let path = dir.join(name);
            if !path.exists() {
                return Err(Error::config(
                    path.display().to_string(),
                    "FMU not found; run `cargo xtask fmu` first (or pass --fmus DIR)",
                ));
            }
            Fmu::open(&path)
        };
        Ok(PaperFmus {
            plant: open(PLANT_FMU)?,
            controller: open(CONTROLLER_FMU)?,
        })
    }
}

/// Everything a study run needs.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    pub config: StudyConfig,
    pub plants: usize,
    pub seed: u64,
    pub step: f64,
    pub ordering: Ordering,
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// Per-job wall-clock limit; a job past it is reported as failed and the
    /// study goes on without waiting for it.
    pub job_timeout: Option<Duration>,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    /// Restore instances whose parameters did not change from their snapshot
    /// after initialization instead of initializing them again.
    pub reuse_initialized: bool,
    /// Also run the scheduling design with the model-bank detector, reported
    /// beside Table 1.
    pub bank: bool,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            config: StudyConfig {
                seed: Some(DEFAULT_SEED),
                ..StudyConfig::default()
            },
            plants: DEFAULT_PLANTS,
            seed: DEFAULT_SEED,
            step: DEFAULT_STEP,
            ordering: Ordering::Jacobi,
            threads: None,
            job_timeout: None,
            progress: true,
            reuse_initialized: false,
            bank: true,
        }
    }
}

/// The beam's parameters as start values of the plant FMU, under the names of
/// [`BeamParams::NAMES`] (the plant FMU declares the same).
pub fn beam_start_values(params: &BeamParams) -> Vec<(String, Value)> {
    BeamParams::NAMES
        .iter()
        .zip(params.to_array())
        .map(|(name, x)| ((*name).to_owned(), Value::Real(x)))
        .collect()
}

/// The plant's parameters for one job.
pub fn plant_values(
    params: &BeamParams,
    case: FaultCase,
    cfg: &StudyConfig,
) -> Vec<(String, Value)> {
    let (mode, ka0, ka1) = match case {
        FaultCase::Fixed => (2, beam::paper::FAULT_GAIN, beam::paper::FAULT_GAIN),
        FaultCase::Varying => (
            3,
            beam::paper::FAULT_RAMP_START_GAIN,
            beam::paper::FAULT_GAIN,
        ),
    };
    let real = |name: &str, x: f64| (name.to_owned(), Value::Real(x));
    let mut values = beam_start_values(params);
    values.extend([
        real("disturbance_amplitude", cfg.disturbance_amplitude),
        real("disturbance_time", cfg.disturbance_time),
        ("fault_mode".to_owned(), Value::Integer(mode)),
        real("fault_start", cfg.fault_time),
        // Case (ii): the ramp lasts 1 s (docs/reading.md#scenario).
        real(
            "fault_end",
            cfg.fault_time + beam::paper::FAULT_RAMP_DURATION,
        ),
        real("ka_start", ka0),
        real("ka_end", ka1),
        real("ks_start", ka0),
        real("ks_end", ka1),
    ]);
    values
}

/// The two-instance system of one job.
pub fn job_spec(
    fmus: &PaperFmus,
    params: &BeamParams,
    mode: Mode,
    case: FaultCase,
    cfg: &StudyConfig,
    ordering: Ordering,
) -> SystemSpec {
    SystemSpec {
        context: format!("study job ({}, {})", mode.name(), case.name()),
        instances: vec![
            InstanceSpec {
                name: "plant".to_owned(),
                fmu: fmus.plant.clone(),
                start_values: plant_values(params, case, cfg),
            },
            InstanceSpec {
                name: "controller".to_owned(),
                fmu: fmus.controller.clone(),
                start_values: vec![("mode".to_owned(), Value::Integer(mode.parameter_value()))],
            },
        ],
        connections: vec![
            ("plant.ym".to_owned(), "controller.ym".to_owned()),
            ("controller.u".to_owned(), "plant.u".to_owned()),
        ],
        probes: vec!["plant.y".to_owned(), "controller.fault_detected".to_owned()],
        ordering,
        options: InstanceOptions::default(),
    }
}

/// The system of study job `key` with plant `params`: [`job_spec`], and the
/// controller's detector when it is not the default.
pub fn key_spec(
    fmus: &PaperFmus,
    params: &BeamParams,
    key: &JobKey,
    cfg: &StudyConfig,
    ordering: Ordering,
) -> SystemSpec {
    let mut spec = job_spec(fmus, params, key.mode, key.case, cfg, ordering);
    if !key.detector.is_envelope() {
        if let Some(controller) = spec.instances.get_mut(1) {
            controller.start_values.push((
                "detector".to_owned(),
                Value::Integer(key.detector.parameter_value()),
            ));
        }
    }
    spec
}

/// Qualified names of the three signals the accumulator needs.
#[derive(Clone, Debug)]
pub struct ProbeNames {
    pub y: String,
    pub u: String,
    pub fault_detected: String,
}

impl Default for ProbeNames {
    /// The paper's system: `plant.y`, `controller.u`, `controller.fault_detected`.
    fn default() -> Self {
        ProbeNames {
            y: "plant.y".to_owned(),
            u: "controller.u".to_owned(),
            fault_detected: "controller.fault_detected".to_owned(),
        }
    }
}

/// Probes of the three signals the accumulator needs.
#[derive(Clone, Copy, Debug)]
pub struct JobProbes {
    pub y: Probe,
    pub u: Probe,
    pub fault_detected: Probe,
}

impl JobProbes {
    pub fn of(system: &System) -> Result<JobProbes> {
        JobProbes::named(system, &ProbeNames::default())
    }

    pub fn named(system: &System, names: &ProbeNames) -> Result<JobProbes> {
        Ok(JobProbes {
            y: system.probe(&names.y)?,
            u: system.probe(&names.u)?,
            fault_detected: system.probe(&names.fault_detected)?,
        })
    }
}

/// Number of steps of `h` in `[0, stop]`, which must be a whole number.
pub fn step_count(stop: f64, h: f64) -> Result<u64> {
    if !(h.is_finite() && h > 0.0 && stop.is_finite() && stop > 0.0) {
        return Err(Error::config(
            "study",
            format!("step {h} and stop time {stop} must be positive"),
        ));
    }
    cosim::run::whole_steps(stop, h).ok_or_else(|| {
        Error::config(
            "study",
            format!("stop time {stop} is not a whole number of steps of {h}"),
        )
    })
}

/// Runs one system from 0 to the stop time with a fixed step, feeding the
/// accumulator at t = 0 and after every step; the probes named in `names` must
/// be among the spec's connected outputs or probes.
pub fn run_spec(
    spec: &SystemSpec,
    names: &ProbeNames,
    cfg: &StudyConfig,
    h: f64,
) -> Result<RunResult> {
    run_spec_warm(&mut WarmSystem::new(), spec, names, cfg, h)
}

/// Like [`run_spec`], reusing what `warm` kept from the previous run (see
/// [`WarmSystem`]): in the paper's study the controller, whose initialization
/// computes the worst-case envelope, is initialized once per design and worker
/// and restored from its snapshot for the next plants.
pub fn run_spec_warm(
    warm: &mut WarmSystem,
    spec: &SystemSpec,
    names: &ProbeNames,
    cfg: &StudyConfig,
    h: f64,
) -> Result<RunResult> {
    warm.run_or_discard(|warm| step_spec(warm, spec, names, cfg, h))
}

fn step_spec(
    warm: &mut WarmSystem,
    spec: &SystemSpec,
    names: &ProbeNames,
    cfg: &StudyConfig,
    h: f64,
) -> Result<RunResult> {
    let n = step_count(cfg.stop_time, h)?;
    if INTERRUPTED.load(AtomicOrdering::Relaxed) {
        return Err(Error::Interrupted);
    }
    let system = warm.prepare(spec, 0.0, Some(cfg.stop_time), None)?;
    let p = JobProbes::named(system, names)?;
    let mut acc = RunAccumulator::new(cfg);
    acc.on_step(
        0.0,
        system.real(p.y),
        system.real(p.u),
        system.boolean(p.fault_detected),
    );
    for k in 0..n {
        if k % CHECK_EVERY == 0 && INTERRUPTED.load(AtomicOrdering::Relaxed) {
            return Err(Error::Interrupted);
        }
        let t = k as f64 * h;
        if let StepOutcome::Terminated { at } = system.step(t, h)? {
            return Err(Error::config(
                spec.context.clone(),
                format!("an FMU ended the simulation early, at t = {at}"),
            ));
        }
        let t1 = (k + 1) as f64 * h;
        acc.on_step(
            t1,
            system.real(p.y),
            system.real(p.u),
            system.boolean(p.fault_detected),
        );
    }
    Ok(acc.finish())
}

/// Runs one job of the paper's study.
pub fn run_job(
    fmus: &PaperFmus,
    key: JobKey,
    params: &BeamParams,
    options: &StudyOptions,
) -> Result<RunResult> {
    let spec = key_spec(fmus, params, &key, &options.config, options.ordering);
    run_spec(&spec, &ProbeNames::default(), &options.config, options.step)
}

/// All jobs in their fixed order: case, then design, then plant; with `bank`,
/// then the scheduling design with the model-bank detector, case then plant
/// (after the others, so that their positions do not depend on `bank`).
pub fn jobs(plants: usize, bank: bool) -> Vec<JobKey> {
    let mut keys = Vec::with_capacity(plants * 8);
    for case in FaultCase::ALL {
        for mode in Mode::ALL {
            for plant in 0..plants {
                keys.push(JobKey {
                    mode,
                    case,
                    plant,
                    detector: Detector::Envelope,
                });
            }
        }
    }
    if bank {
        for case in FaultCase::ALL {
            for plant in 0..plants {
                keys.push(JobKey {
                    mode: Mode::Scheduling,
                    case,
                    plant,
                    detector: Detector::Bank,
                });
            }
        }
    }
    keys
}

/// Results of all jobs, in job order.
pub type JobResults = Vec<(JobKey, std::result::Result<RunResult, String>)>;

/// Builds the system of a job.
pub type SpecOf = Arc<dyn Fn(&JobKey) -> SystemSpec + Send + Sync>;

/// What [`run_study`] did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StudyRun {
    pub plants: Vec<BeamParams>,
    #[serde(skip)]
    pub results: JobResults,
    pub jobs: usize,
    pub failed: usize,
    pub interrupted: bool,
    pub wall_seconds: f64,
    pub threads: usize,
}

/// Runs `keys` in parallel (each job with its own instances) and returns the
/// results in the order of `keys`. With `options.job_timeout`, a job past the
/// limit is reported as failed and the others go on; after Ctrl-C
/// ([`INTERRUPTED`]) the jobs not yet finished are reported as interrupted.
pub fn run_jobs(
    keys: &[JobKey],
    options: &StudyOptions,
    names: &ProbeNames,
    spec_of: SpecOf,
) -> Result<JobResults> {
    options
        .config
        .validate()
        .map_err(|m| Error::config("study configuration", m))?;
    step_count(options.config.stop_time, options.step)?;
    let batch = BatchOptions {
        threads: options.threads,
        timeout: options.job_timeout,
        progress: crate::progress::progress(options.progress),
        // Contiguous chunks, each with its own warm system: jobs of one design
        // follow each other, so a chunk initializes the controller about once
        // per design.
        chunks_per_thread: CHUNKS_PER_THREAD,
        max_chunk: usize::MAX,
        cancel: Some(&INTERRUPTED),
    };
    let (names, cfg, step, reuse) = (
        names.clone(),
        options.config.clone(),
        options.step,
        options.reuse_initialized,
    );
    let results = batch::run(keys.into(), &batch, WarmSystem::new, move |warm, key| {
        if !reuse {
            warm.discard();
        }
        run_spec_warm(warm, &spec_of(key), &names, &cfg, step)
    })?;
    Ok(keys.iter().copied().zip(results).collect())
}

/// Draws the plants and runs every job of the paper's study.
pub fn run_study(fmus: &PaperFmus, options: &StudyOptions) -> Result<StudyRun> {
    run_study_share(fmus, options, Shard::WHOLE)
}

/// Draws the plants and runs the jobs of `shard`: the jobs `j` of [`jobs`] with
/// `j mod N = K - 1`.
pub fn run_study_share(fmus: &PaperFmus, options: &StudyOptions, shard: Shard) -> Result<StudyRun> {
    if options.plants == 0 {
        return Err(Error::config(
            "--plants",
            "the study needs at least one plant",
        ));
    }
    let plants = BeamSet::paper().sample(options.seed, options.plants);
    let keys: Vec<JobKey> = jobs(plants.len(), options.bank)
        .into_iter()
        .enumerate()
        .filter(|(j, _)| shard.holds(*j as u64))
        .map(|(_, k)| k)
        .collect();
    let clock = Instant::now();
    let spec_of: SpecOf = {
        let (fmus, plants, cfg, ordering) = (
            fmus.clone(),
            plants.clone(),
            options.config.clone(),
            options.ordering,
        );
        Arc::new(move |key: &JobKey| key_spec(&fmus, &plants[key.plant], key, &cfg, ordering))
    };
    let results = run_jobs(&keys, options, &ProbeNames::default(), spec_of)?;
    let failed = results.iter().filter(|(_, r)| r.is_err()).count();
    Ok(StudyRun {
        jobs: results.len(),
        failed,
        interrupted: INTERRUPTED.load(AtomicOrdering::Relaxed),
        wall_seconds: clock.elapsed().as_secs_f64(),
        threads: batch::thread_count(options.threads),
        plants,
        results,
    })
}

/// What the report says of one FMU, and what tells two builds apart.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FmuFile {
    pub file: String,
    pub model_identifier: String,
    pub guid: String,
    /// The FMI version of its description ("2.0", "3.0").
    pub fmi_version: String,
    /// SHA-256 of the `.fmu` file (empty for an unpacked folder).
    pub sha256: String,
}

/// The plant and controller FMUs a study ran.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FmuIdentity {
    pub plant: FmuFile,
    pub controller: FmuFile,
}

impl FmuIdentity {
    /// The FMUs of `dir` as [`PaperFmus::open`] opened them.
    pub fn of(fmus: &PaperFmus, dir: &Path) -> FmuIdentity {
        let file = |fmu: &Fmu, name: &str| FmuFile {
            file: name.to_owned(),
            model_identifier: fmu.model_identifier().to_owned(),
            guid: fmu.guid().to_owned(),
            fmi_version: fmu.description().fmi_version.clone(),
            sha256: std::fs::read(dir.join(name))
                .map(|bytes| cosim::shards::sha256_hex(&bytes))
                .unwrap_or_default(),
        };
        FmuIdentity {
            plant: file(&fmus.plant, PLANT_FMU),
            controller: file(&fmus.controller, CONTROLLER_FMU),
        }
    }

    /// "FMI 2.0", or "FMI 2.0 and FMI 3.0" when the plant's and the
    /// controller's versions differ.
    fn fmi_versions(&self) -> String {
        let (plant, controller) = (&self.plant.fmi_version, &self.controller.fmi_version);
        if plant == controller {
            format!("FMI {plant}")
        } else {
            format!("FMI {plant} and FMI {controller}")
        }
    }
}

/// The report section on how the runs were co-simulated.
pub fn method_section(fmus: &FmuIdentity, options: &StudyOptions) -> String {
    format!(
        "## Co-simulation\n\n\
         Every run couples two {versions} Co-Simulation FMUs through their binaries:\n\
         `{plant}` (model `{pid}`, GUID `{pguid}`) and `{ctrl}` (model `{cid}`, GUID `{cguid}`),\n\
         with `plant.ym -> controller.ym` and `controller.u -> plant.u`.\n\
         Communication step {h} s over 0..{stop} s, {ordering}.\n\
         Plants: {n} drawn uniformly from the set of Eq. (5) with seed {seed}.\n\
         {reuse}\n",
        versions = fmus.fmi_versions(),
        plant = fmus.plant.file,
        pid = fmus.plant.model_identifier,
        pguid = fmus.plant.guid,
        ctrl = fmus.controller.file,
        cid = fmus.controller.model_identifier,
        cguid = fmus.controller.guid,
        h = options.step,
        stop = options.config.stop_time,
        ordering = match options.ordering {
            Ordering::GaussSeidel => {
                "Gauss-Seidel ordering with the plant first (the controller sees the plant's output at the end of each step)"
            }
            Ordering::Jacobi => {
                "Jacobi ordering (both FMUs get the other's output at the start of each step: a zero-order hold on both sides)"
            }
        },
        n = options.plants,
        seed = options.seed,
        reuse = if options.reuse_initialized {
            "Each job has its own plant instance; the controller is initialized once per design and \
             worker thread and returned to its post-initialization snapshot (fmi2SetFMUstate) for the \
             next plants, which gives bitwise the same runs as fresh instances."
        } else {
            "Every job creates and initializes both instances anew."
        },
    )
}

/// Runs the study and writes its outputs into `out_dir`.
/// With `frequency_domain`, the report also gets the QFT design and checks
/// (Figures 3-6); if that part fails, the report says why and the time-domain
/// results are written all the same.
pub fn reproduce(
    fmus_dir: &Path,
    out_dir: &Path,
    options: &StudyOptions,
    frequency_domain: bool,
) -> Result<(StudyRun, study::Summary)> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let run = run_study(&fmus, options)?;
    let identity = FmuIdentity::of(&fmus, fmus_dir);
    let summary = write_reproduction(out_dir, &identity, options, &run, frequency_domain)?;
    Ok((run, summary))
}

/// Writes the outputs of `run` (the whole study, or the merge of its shards) into
/// `out_dir`, with the frequency-domain section when asked.
pub fn write_reproduction(
    out_dir: &Path,
    fmus: &FmuIdentity,
    options: &StudyOptions,
    run: &StudyRun,
    frequency_domain: bool,
) -> Result<study::Summary> {
    let output_error = |m| Error::Output {
        path: out_dir.to_path_buf(),
        message: m,
    };
    // Table 1 and every file beside it come from the envelope detector's runs
    // alone; the bank's, last in job order, have files of their own.
    let results = &run.results;
    let split = results
        .iter()
        .position(|(key, _)| key.detector == Detector::Bank)
        .unwrap_or(results.len());
    let (envelope, bank) = results.split_at(split);
    if bank.iter().any(|(key, _)| key.detector != Detector::Bank) {
        return Err(output_error(
            "the bank detector's runs must come last, as in the study's job list".to_owned(),
        ));
    }
    let mut extra = vec![method_section(fmus, options)];
    if !bank.is_empty() {
        extra.push(
            study::write_bank_outputs(out_dir, &options.config, &run.plants, bank, envelope)
                .map_err(output_error)?,
        );
    }
    if frequency_domain {
        extra.push(
            crate::qft_cmd::write_report_section(out_dir).unwrap_or_else(|e| {
                format!("## Frequency-domain design and checks\n\nNot produced: {e}\n")
            }),
        );
    }
    study::write_outputs(out_dir, &options.config, &run.plants, envelope, &extra)
        .map_err(output_error)
}

/// Default folders, relative to the working folder (the workspace root when run
/// through `cargo xtask reproduce`).
pub fn default_fmus_dir() -> PathBuf {
    PathBuf::from("target/fmu")
}

pub fn default_out_dir() -> PathBuf {
    PathBuf::from("target/reproduce")
}
