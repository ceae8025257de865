//! One co-simulation of the detection study and what is kept of it.

use beam::{paper, BeamParams};
use cosim::batch::{self, BatchOptions};
use serde::{Deserialize, Serialize};

use super::{Group, FLOORS};
use crate::interrupt::INTERRUPTED;
use crate::paper::{step_count, PaperFmus};
use cosim::error::{Error, Result};
use cosim::fmi::{InstanceOptions, StepOutcome};
use cosim::master::{InstanceSpec, Ordering, SystemSpec, Value, WarmSystem};

/// Largest number of jobs a worker runs on one set of instances.
const CHUNK_JOBS: usize = 16;
/// Settle band (m): 5% of the 0.1 disturbance step (docs/reading.md#tolerance).
pub const BAND: f64 = paper::SETTLE_BAND;
/// Width of the bins of the residual / threshold record (s).
const RATIO_BIN: f64 = 0.5;
/// Bins covering 0..10 s.
const RATIO_BINS: usize = 20;
/// 10 ms after the disturbance step (s).
const LATE: f64 = 0.51;
/// Time after the detection at which the loop-gain estimate is judged (s).
pub const ESTIMATE_AFTER: f64 = 0.5;
/// Times after the detection at which the estimate is recorded (s), the last
/// [`ESTIMATE_AFTER`].
pub const ESTIMATE_TIMES: [f64; 4] = [0.1, 0.2, 0.3, ESTIMATE_AFTER];

/// The detector's parameters besides the floor: what the trade-off curves vary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Setting {
    /// Factor on y_max (`margin`).
    pub margin: f64,
    /// Time constant of the residual's low-pass (`residual_filter`, s); 0: none.
    pub filter: f64,
    /// Widening of the y_max envelope (`envelope_window`, s).
    pub window: f64,
    /// Random plants of the envelope beside the 128 vertices (`n_random`).
    pub random_plants: i32,
    /// `Some(floor)`: the model-bank detector (`detector = bank`) with
    /// `bank_floor = floor` decides instead of the envelope.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bank_floor: Option<f64>,
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.filter > 0.0 {
            write!(f, "margin {}, filter {} ms", self.margin, self.filter * 1e3)?;
        } else {
            write!(f, "margin {}, unfiltered", self.margin)?;
        }
        if let Some(floor) = self.bank_floor {
            write!(f, ", model bank, floor {floor}")?;
        }
        let d = super::DEFAULT_SETTING;
        if self.window != d.window || self.random_plants != d.random_plants {
            write!(
                f,
                ", window {} ms, {} random plants",
                self.window * 1e3,
                self.random_plants
            )?;
        }
        Ok(())
    }
}

/// Which controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loop {
    /// Scheduling mode at this floor and setting: the FMU decides and switches.
    Scheduling { floor: f64, setting: Setting },
    /// Gf always, for the paired effort comparison.
    Passive,
    /// G always with floor 0 and this setting; detection for every floor of
    /// [`FLOORS`] evaluated from the detector's residual and threshold outputs.
    Sweep { setting: Setting },
}

impl Loop {
    /// The detector setting the loop's controller runs with (the passive
    /// design's is the default one: its decisions switch nothing).
    pub fn setting(&self) -> Setting {
        match *self {
            Loop::Scheduling { setting, .. } | Loop::Sweep { setting } => setting,
            Loop::Passive => super::DEFAULT_SETTING,
        }
    }
}

/// An actuator and sensor fault: fixed from `onset`, or a ramp from
/// `min(1, x + 0.1)` (or `from`) to `x` over `[onset, onset + 1]` (or
/// `duration`), as the paper's 0.6 -> 0.5.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultSpec {
    pub onset: f64,
    pub ka: f64,
    pub ks: f64,
    pub ramp: bool,
    /// A ramp's `(ka, ks)` at the onset, when not `min(1, x + 0.1)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<(f64, f64)>,
    /// A ramp's duration (s), when not 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

impl FaultSpec {
    pub fn new(onset: f64, ka: f64, ks: f64, ramp: bool) -> Self {
        FaultSpec {
            onset,
            ka,
            ks,
            ramp,
            from: None,
            duration: None,
        }
    }

    /// A ramp from `(ka, ks) = from` at `onset` to `to` after `duration`.
    pub fn ramp_between(onset: f64, from: (f64, f64), to: (f64, f64), duration: f64) -> Self {
        FaultSpec {
            from: Some(from),
            duration: Some(duration),
            ..FaultSpec::new(onset, to.0, to.1, true)
        }
    }

    /// A ramp's `(ka, ks)` at the onset.
    pub fn start(&self) -> (f64, f64) {
        self.from
            .unwrap_or(((self.ka + 0.1).min(1.0), (self.ks + 0.1).min(1.0)))
    }

    /// When a ramp ends (s).
    pub fn end(&self) -> f64 {
        self.onset + self.duration.unwrap_or(1.0)
    }

    /// ka * ks at the end of the fault.
    pub fn product(&self) -> f64 {
        self.ka * self.ks
    }
}

/// One co-simulation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    pub index: usize,
    pub group: Group,
    pub plant: BeamParams,
    pub fault: Option<FaultSpec>,
    pub noise_sigma: f64,
    pub noise_seed: u64,
    pub stop: f64,
    pub loop_kind: Loop,
}

/// What a run keeps.
/// Serialized whole (job included) only into a shard's records.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct JobOutcome {
    pub job: Job,
    /// The point whose decision first raised the FMU's `fault_detected`.
    /// Decision times below are the points the decisions were taken at: the
    /// detector outputs read at a point report the decision taken at the start
    /// of the step that ended there.
    pub detection_time: Option<f64>,
    /// Sweep runs: first detection for each floor of [`FLOORS`].
    pub first_by_floor: Vec<Option<f64>>,
    /// Sweep runs: decisions before the onset where the comparison held, per floor.
    pub exceed_by_floor: Vec<u64>,
    /// Decisions before the onset.
    pub points_before_onset: u64,
    /// Largest residual / threshold before the onset (whole run without a fault).
    pub max_ratio: f64,
    pub max_ratio_time: f64,
    /// The same from 10 ms after the disturbance step on: at the step every plant's
    /// y equals the step and so does the threshold (tolerance and y_max), a tie by
    /// construction that says nothing about the plant.
    pub max_ratio_late: f64,
    pub max_ratio_late_time: f64,
    /// The same maximum per 0.5 s bin of time.
    pub ratio_bins: Vec<f64>,
    /// sqrt(sum u^2 h): the 2-norm of u over the run.
    pub u_norm2: f64,
    /// Last point at or after the onset with |y| > 0.005.
    pub last_outside_band: Option<f64>,
    pub inside_at_end: bool,
    /// Model bank: `loop_gain_estimate` at each of [`ESTIMATE_TIMES`] after the
    /// detection, read at the first point at or after it (None: not valid
    /// there, or the run ended before).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loop_gain_over_time: Vec<Option<f64>>,
    /// Model bank: `sensor_gain_estimate` [`ESTIMATE_AFTER`] after the
    /// detection, when `loop_gain_valid` held there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_gain_estimate: Option<f64>,
    /// Model bank: points after the detection, those where `loop_gain_valid` held,
    /// those where `loop_gain_estimate` was within 10% of the plant's
    /// current `ka ks`, and the largest relative error at such a point.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub points_after_detection: u64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub valid_points: u64,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub valid_within: u64,
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub worst_valid_error: f64,
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

/// Relative error within which a valid estimate counts as right.
pub const WITHIN: f64 = 0.1;

impl JobOutcome {
    /// Model bank: the `loop_gain_estimate` reported [`ESTIMATE_AFTER`] (the
    /// last of [`ESTIMATE_TIMES`]) after the detection, when `loop_gain_valid`
    /// held there.
    pub fn loop_gain_estimate(&self) -> Option<f64> {
        self.loop_gain_over_time.last().copied().flatten()
    }

    /// Largest ratio in the bins ending at or before `t`.
    pub fn max_ratio_before(&self, t: f64) -> f64 {
        self.ratio_bins
            .iter()
            .enumerate()
            .filter(|(i, _)| (*i as f64 + 1.0) * RATIO_BIN <= t + 1e-9)
            .map(|(_, &r)| r)
            .fold(0.0, f64::max)
    }

    /// Largest ratio in the bins starting at or after `t`.
    pub fn max_ratio_after(&self, t: f64) -> f64 {
        self.ratio_bins
            .iter()
            .enumerate()
            .filter(|(i, _)| *i as f64 * RATIO_BIN >= t - 1e-9)
            .map(|(_, &r)| r)
            .fold(0.0, f64::max)
    }
}

/// Accumulates a run's outcome point by point.
struct Acc {
    h: f64,
    onset: f64,
    sweep: bool,
    out: JobOutcome,
    /// The previous point: where the decision the outputs report was taken
    /// (none at the first point, which reports no decision).
    prev_t: Option<f64>,
    /// The plant's `ka ks` at the previous point.
    prev_loop_gain: f64,
    /// The first of [`ESTIMATE_TIMES`] not read yet.
    next_time: usize,
}

impl Acc {
    fn new(job: &Job, h: f64) -> Acc {
        let sweep = matches!(job.loop_kind, Loop::Sweep { .. });
        Acc {
            h,
            onset: job.fault.map_or(f64::INFINITY, |f| f.onset),
            sweep,
            out: JobOutcome {
                job: *job,
                detection_time: None,
                first_by_floor: if sweep {
                    vec![None; FLOORS.len()]
                } else {
                    Vec::new()
                },
                exceed_by_floor: if sweep {
                    vec![0; FLOORS.len()]
                } else {
                    Vec::new()
                },
                points_before_onset: 0,
                max_ratio: 0.0,
                max_ratio_time: f64::NAN,
                max_ratio_late: 0.0,
                max_ratio_late_time: f64::NAN,
                ratio_bins: vec![0.0; RATIO_BINS],
                u_norm2: 0.0,
                last_outside_band: None,
                inside_at_end: false,
                loop_gain_over_time: Vec::new(),
                sensor_gain_estimate: None,
                points_after_detection: 0,
                valid_points: 0,
                valid_within: 0,
                worst_valid_error: 0.0,
            },
            prev_t: None,
            prev_loop_gain: 1.0,
            next_time: 0,
        }
    }

    /// A point `t` with the plant's y, the control u, the detector's flag,
    /// residual and threshold outputs (the decision of the previous point).
    fn point(&mut self, t: f64, y: f64, u: f64, detected: bool, residual: f64, threshold: f64) {
        if let Some(d) = self.prev_t.replace(t) {
            self.decision(d, detected, residual, threshold);
        }
        let o = &mut self.out;
        if t + 0.5 * self.h >= self.onset && y.abs() > BAND {
            o.last_outside_band = Some(t);
        }
        o.inside_at_end = y.abs() <= BAND;
        o.u_norm2 += u * u * self.h;
    }

    /// The decision taken at `t`: the flag, and the residual and threshold it
    /// compared (so the comparison at another floor is exact).
    fn decision(&mut self, t: f64, detected: bool, residual: f64, threshold: f64) {
        let o = &mut self.out;
        if detected && o.detection_time.is_none() {
            o.detection_time = Some(t);
        }
        let before = t + 0.5 * self.h < self.onset;
        if self.sweep {
            for ((slot, count), &f) in o
                .first_by_floor
                .iter_mut()
                .zip(o.exceed_by_floor.iter_mut())
                .zip(FLOORS.iter())
            {
                if residual > threshold.max(f) {
                    if slot.is_none() {
                        *slot = Some(t);
                    }
                    if before {
                        *count += 1;
                    }
                }
            }
        }
        if before {
            o.points_before_onset += 1;
            let ratio = if threshold > 0.0 {
                residual / threshold
            } else if residual > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if ratio > o.max_ratio {
                o.max_ratio = ratio;
                o.max_ratio_time = t;
            }
            if t >= LATE && ratio > o.max_ratio_late {
                o.max_ratio_late = ratio;
                o.max_ratio_late_time = t;
            }
            let bin = ((t / RATIO_BIN) as usize).min(RATIO_BINS - 1);
            o.ratio_bins[bin] = o.ratio_bins[bin].max(ratio);
        }
    }

    /// The estimate outputs at the point `t` (they report the decision of
    /// the previous point, as the flag does): ka ks, ks and their validity,
    /// with the plant's `ka ks` at `t`.
    fn estimate(&mut self, t: f64, loop_gain: f64, sensor_gain: f64, valid: bool, truth: f64) {
        let h = self.h;
        let truth_then = std::mem::replace(&mut self.prev_loop_gain, truth);
        let o = &mut self.out;
        let Some(d) = o.detection_time else {
            return;
        };
        o.points_after_detection += 1;
        if valid {
            let error = (loop_gain - truth_then).abs() / truth_then;
            o.valid_points += 1;
            if error <= WITHIN {
                o.valid_within += 1;
            }
            // NaN counts as the worst.
            o.worst_valid_error = if error.is_nan() {
                f64::INFINITY
            } else {
                o.worst_valid_error.max(error)
            };
        }
        if o.loop_gain_over_time.is_empty() {
            o.loop_gain_over_time = vec![None; ESTIMATE_TIMES.len()];
        }
        // Each time is read once, at the first point at or after it.
        let slots = o.loop_gain_over_time.iter_mut().zip(&ESTIMATE_TIMES);
        for (i, (slot, &after)) in slots.enumerate() {
            if i == self.next_time && t >= d + after - 0.5 * h {
                *slot = valid.then_some(loop_gain);
                if after == ESTIMATE_AFTER && valid {
                    o.sensor_gain_estimate = Some(sensor_gain);
                }
                self.next_time += 1;
            }
        }
    }

    fn finish(mut self) -> JobOutcome {
        self.out.u_norm2 = self.out.u_norm2.sqrt();
        self.out
    }
}

fn plant_values(job: &Job) -> Vec<(String, Value)> {
    let real = |name: &str, x: f64| (name.to_owned(), Value::Real(x));
    let mut v = crate::paper::beam_start_values(&job.plant);
    v.extend([
        real("disturbance_amplitude", paper::DISTURBANCE_AMPLITUDE),
        real("disturbance_time", paper::DISTURBANCE_TIME),
        real("noise_sigma", job.noise_sigma),
        (
            "noise_seed".to_owned(),
            Value::Integer(job.noise_seed as u32 as i32),
        ),
    ]);
    match job.fault {
        None => v.push(("fault_mode".to_owned(), Value::Integer(1))),
        Some(f) => {
            let (mode, (ka0, ks0)) = if f.ramp {
                (3, f.start())
            } else {
                (2, (f.ka, f.ks))
            };
            v.extend([
                ("fault_mode".to_owned(), Value::Integer(mode)),
                real("fault_start", f.onset),
                real("fault_end", f.end()),
                real("ka_start", ka0),
                real("ka_end", f.ka),
                real("ks_start", ks0),
                real("ks_end", f.ks),
            ]);
        }
    }
    v
}

/// The two-instance system of a job.
pub fn job_spec(fmus: &PaperFmus, job: &Job) -> SystemSpec {
    let (mode, floor, setting) = loop_parameters(job);
    let mut controller = vec![
        ("mode".to_owned(), Value::Integer(mode)),
        ("threshold_floor".to_owned(), Value::Real(floor)),
        ("margin".to_owned(), Value::Real(setting.margin)),
        ("residual_filter".to_owned(), Value::Real(setting.filter)),
        ("envelope_window".to_owned(), Value::Real(setting.window)),
        ("n_random".to_owned(), Value::Integer(setting.random_plants)),
    ];
    let mut probes = vec![
        "plant.y".to_owned(),
        "controller.fault_detected".to_owned(),
        "controller.residual".to_owned(),
        "controller.threshold".to_owned(),
    ];
    if let Some(bank_floor) = setting.bank_floor {
        // The estimate's validity is the FMU's own (its defaults).
        controller.extend([
            ("detector".to_owned(), Value::Integer(2)),
            ("bank_floor".to_owned(), Value::Real(bank_floor)),
        ]);
        probes.extend([
            "controller.loop_gain_estimate".to_owned(),
            "controller.loop_gain_valid".to_owned(),
            "controller.sensor_gain_estimate".to_owned(),
            "plant.ka".to_owned(),
            "plant.ks".to_owned(),
        ]);
    }
    SystemSpec {
        context: format!("detect-study job {} ({:?})", job.index, job.group),
        instances: vec![
            InstanceSpec {
                name: "plant".to_owned(),
                fmu: fmus.plant.clone(),
                start_values: plant_values(job),
            },
            InstanceSpec {
                name: "controller".to_owned(),
                fmu: fmus.controller.clone(),
                start_values: controller,
            },
        ],
        connections: vec![
            ("plant.ym".to_owned(), "controller.ym".to_owned()),
            ("controller.u".to_owned(), "plant.u".to_owned()),
        ],
        probes,
        ordering: Ordering::Jacobi,
        options: InstanceOptions::default(),
    }
}

/// The controller's mode, floor and setting for a job's loop.
fn loop_parameters(job: &Job) -> (i32, f64, Setting) {
    let setting = job.loop_kind.setting();
    match job.loop_kind {
        Loop::Scheduling { floor, .. } => (3, floor, setting),
        Loop::Passive => (2, super::DEFAULT_FLOOR, setting),
        Loop::Sweep { .. } => (1, 0.0, setting),
    }
}

/// Runs one job, reusing what `warm` kept from the previous one.
pub fn run_job(fmus: &PaperFmus, warm: &mut WarmSystem, job: &Job, h: f64) -> Result<JobOutcome> {
    let n = step_count(job.stop, h)?;
    let spec = job_spec(fmus, job);
    // No stop time: the controller's envelope is then its 10 s horizon in every
    // run, whatever the run's length, and is computed once per process.
    let system = warm.prepare(&spec, 0.0, None, None)?;
    let y = system.probe("plant.y")?;
    let u = system.probe("controller.u")?;
    let fd = system.probe("controller.fault_detected")?;
    let res = system.probe("controller.residual")?;
    let thr = system.probe("controller.threshold")?;
    let estimate = match job.loop_kind.setting().bank_floor {
        Some(_) => Some((
            system.probe("controller.loop_gain_estimate")?,
            system.probe("controller.sensor_gain_estimate")?,
            system.probe("controller.loop_gain_valid")?,
            (system.probe("plant.ka")?, system.probe("plant.ks")?),
        )),
        None => None,
    };
    let mut acc = Acc::new(job, h);
    let read = |acc: &mut Acc, t: f64, s: &cosim::master::System| {
        acc.point(
            t,
            s.real(y),
            s.real(u),
            s.boolean(fd),
            s.real(res),
            s.real(thr),
        );
        if let Some((e, ks, v, (fa, fs))) = estimate {
            let truth = s.real(fa) * s.real(fs);
            acc.estimate(t, s.real(e), s.real(ks), s.boolean(v), truth);
        }
    };
    read(&mut acc, 0.0, system);
    for k in 0..n {
        let t = k as f64 * h;
        if let StepOutcome::Terminated { at } = system.step(t, h)? {
            return Err(Error::config(
                spec.context.clone(),
                format!("an FMU ended the simulation early, at t = {at}"),
            ));
        }
        read(&mut acc, (k + 1) as f64 * h, system);
    }
    Ok(acc.finish())
}

/// Results of all jobs, in job order.
pub type Outcomes = Vec<std::result::Result<JobOutcome, String>>;

/// Runs `jobs` on `threads` workers; results in job order. A progress bar is
/// drawn when stderr is a terminal; once [`INTERRUPTED`] is set (by a Ctrl-C
/// handler), the jobs not yet started are reported as interrupted.
pub fn run_jobs(fmus: &PaperFmus, jobs: &[Job], h: f64, threads: usize) -> Result<Outcomes> {
    let batch = BatchOptions {
        threads: Some(threads),
        timeout: None,
        progress: crate::progress::progress(true),
        // Small chunks: jobs range from 0.6 s to 10 s of simulated time and the long
        // ones are planned together, so large chunks leave one thread working alone at
        // the end. A chunk reuses its instances (WarmSystem), which costs one
        // instantiation per chunk.
        chunks_per_thread: 8,
        max_chunk: CHUNK_JOBS,
        cancel: Some(&INTERRUPTED),
    };
    let fmus = fmus.clone();
    batch::run(jobs.into(), &batch, WarmSystem::new, move |warm, job| {
        warm.run_or_discard(|warm| run_job(&fmus, warm, job, h))
    })
}
