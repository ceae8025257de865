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
mod runner;

use std::path::{Path, PathBuf};
use std::time::Instant;

use qft::beam::{BeamParams, BeamSet};
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::paper::PaperFmus;
use crate::stats::nearest_rank;
use cosim::error::{Error, Result};
pub use runner::{
    job_spec, run_job, run_jobs, FaultSpec, Job, JobOutcome, Loop, Outcomes, Setting, BAND,
};

/// Seed of the study's plant and fault draws; the controller's envelope uses
/// seed 1, so these plants are independent of it.
pub const DEFAULT_SEED: u64 = 8;
/// Seed of the controller FMU's envelope plants (its `seed` parameter default).
pub const ENVELOPE_SEED: u64 = 1;
/// The floor the verdict runs use unless told, and the controller FMU's default:
/// with [`DEFAULT_SETTING`], the lowest floor of the grid with no false alarm in
/// 3040 fault-free 10 s runs at noise 1e-4 (4e-4 gave 1, 3e-4 gave 3, 2e-4 4.4%).
pub const DEFAULT_FLOOR: f64 = 5e-4;
/// The margin and filter the verdict runs use unless told, and the controller
/// FMU's defaults. Unfiltered, with margin 1 (Eq. (3) as written) any sensor noise
/// alarms at the disturbance step, where y and y_max both equal the step, and
/// margin 1.2 needs a floor of 8e-4 at noise 1e-4, which delays detection past
/// 5 ms; the 0.5 ms filter divides the noise by 3 at a lag of about 0.5 ms.
pub const DEFAULT_SETTING: Setting = Setting {
    margin: 1.2,
    filter: 5e-4,
    window: 0.1,
    random_plants: 128,
};
/// A denser, less widened envelope (2128 plants, 20 ms window): tighter during
/// the disturbance transient, where faults hide inside the default envelope.
pub const DENSE_ENVELOPE: Setting = Setting {
    window: 0.02,
    random_plants: 2000,
    ..DEFAULT_SETTING
};
/// Settings of the trade-off curves: margin 1 unfiltered is Eq. (3) as written.
pub const SETTINGS: [Setting; 5] = [
    Setting {
        margin: 1.0,
        filter: 0.0,
        ..DEFAULT_SETTING
    },
    Setting {
        filter: 0.0,
        ..DEFAULT_SETTING
    },
    Setting {
        margin: 1.0,
        ..DEFAULT_SETTING
    },
    DEFAULT_SETTING,
    DENSE_ENVELOPE,
];
/// Floors of the trade-off curve (m).
pub const FLOORS: [f64; 13] = [
    0.0, 5e-5, 1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 1e-3, 1.5e-3, 2e-3,
];
/// Sensor noise levels (standard deviation, m); 1e-4 is 0.1% of the step.
pub const NOISE_LEVELS: [f64; 4] = [0.0, 3e-5, 1e-4, 3e-4];
/// Onset times of the transient study (s): the disturbance hits at 0.5 s.
pub const ONSETS: [f64; 7] = [0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0];
/// Onset of the "after the disturbance has settled" runs (s): the worst fault-free
/// plant is in the 0.005 band 1.12 s after the disturbance (READING.md section 6).
pub const SETTLED_ONSET: f64 = 3.0;

/// Sizes and seeds of the study.
#[derive(Clone, Debug, Serialize)]
pub struct DetectOptions {
    /// Fault-free verdict runs on plants drawn uniformly (independent of the envelope).
    pub fault_free_interior: usize,
    /// Fault-free verdict runs on plants on the faces of the plant set.
    pub fault_free_boundary: usize,
    /// Horizon of the fault-free verdict runs (s).
    pub fault_free_horizon: f64,
    /// Sweep runs per noise level, fault-free, over the full 10 s.
    pub noise_runs: usize,
    /// Paired (scheduling, passive) runs per fault shape (fixed, ramp).
    pub paired_runs: usize,
    /// Sweep runs with ka, ks in [0.3, 0.9].
    pub range_runs: usize,
    /// Sweep runs per single-channel fault (actuator only, sensor only).
    pub channel_runs: usize,
    /// Sweep runs per onset time.
    pub onset_runs: usize,
    /// Sweep runs per noise level with a fault.
    pub noisy_fault_runs: usize,
    /// Extra fault-free 10 s sweep runs at noise 1e-4 and the verdict setting: the
    /// false-alarm target is per mille, which 40 runs cannot resolve.
    pub noise_target_runs: usize,
    /// Floor and setting of the verdict runs and of the single-setting sweeps.
    pub floor: f64,
    pub setting: Setting,
    pub seed: u64,
    pub step: f64,
    pub threads: Option<usize>,
}

impl Default for DetectOptions {
    fn default() -> Self {
        DetectOptions {
            fault_free_interior: 9000,
            fault_free_boundary: 1000,
            fault_free_horizon: 2.0,
            noise_runs: 40,
            paired_runs: 60,
            range_runs: 200,
            channel_runs: 60,
            onset_runs: 40,
            noisy_fault_runs: 40,
            noise_target_runs: 3000,
            floor: DEFAULT_FLOOR,
            setting: DEFAULT_SETTING,
            seed: DEFAULT_SEED,
            step: crate::paper::DEFAULT_STEP,
            threads: None,
        }
    }
}

impl DetectOptions {
    /// Sizes for a quick check (tests, smoke runs).
    pub fn quick() -> Self {
        DetectOptions {
            fault_free_interior: 8,
            fault_free_boundary: 4,
            noise_runs: 2,
            paired_runs: 3,
            range_runs: 8,
            channel_runs: 3,
            onset_runs: 2,
            noisy_fault_runs: 2,
            noise_target_runs: 2,
            ..DetectOptions::default()
        }
    }

    pub fn validate(&self) -> Result<()> {
        if !(self.floor.is_finite() && self.floor >= 0.0) {
            return Err(Error::config(
                "detect-study --floor",
                format!("must be >= 0, got {}", self.floor),
            ));
        }
        let margin = self.setting.margin;
        if !(margin.is_finite() && margin > 0.0) {
            return Err(Error::config(
                "detect-study --margin",
                format!("must be > 0 (0 would switch y_max off), got {margin}"),
            ));
        }
        let filter = self.setting.filter;
        if !(filter.is_finite() && filter >= 0.0) {
            return Err(Error::config(
                "detect-study --filter",
                format!("must be >= 0 s, got {filter}"),
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(Error::config(
                "detect-study --step",
                format!("must be > 0, got {}", self.step),
            ));
        }
        let h = self.fault_free_horizon;
        if !(h.is_finite() && (1.0..=10.0).contains(&h)) {
            return Err(Error::config(
                "detect-study --fault-free-horizon",
                format!("must be in [1, 10] s (the disturbance hits at 0.5 s), got {h}"),
            ));
        }
        if self.seed == ENVELOPE_SEED {
            return Err(Error::config(
                "detect-study --seed",
                format!(
                    "seed {ENVELOPE_SEED} draws the controller's own envelope plants; \
                     the study needs plants independent of them"
                ),
            ));
        }
        Ok(())
    }
}

/// Which part of the study a job belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    FaultFreeInterior,
    FaultFreeBoundary,
    /// The interior and boundary plants again, at [`DENSE_ENVELOPE`].
    FaultFreeDense,
    NoiseSweep,
    PairedFixed,
    PairedRamp,
    Range,
    ActuatorOnly,
    SensorOnly,
    Onset,
    NoisyFault,
}

/// Plants on the faces of the set: a uniform draw with a random non-empty subset
/// of the parameters moved to a random end of their interval.
pub fn boundary_plants(seed: u64, n: usize) -> Vec<BeamParams> {
    let set = BeamSet::paper();
    let iv = set.intervals();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    set.sample(seed.wrapping_add(1), n)
        .into_iter()
        .map(|p| {
            let mut a = p.to_array();
            let mask: u32 = rng.random_range(1..128);
            for (i, (slot, int)) in a.iter_mut().zip(iv.iter()).enumerate() {
                if mask >> i & 1 == 1 {
                    *slot = if rng.random_bool(0.5) { int.hi } else { int.lo };
                }
            }
            BeamParams::from_array(a)
        })
        .collect()
}

fn uniform(rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Every job of the study, in a fixed order.
pub fn plan(o: &DetectOptions) -> Vec<Job> {
    let set = BeamSet::paper();
    let mut jobs = Vec::new();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed ^ 0x5eed_fa17);
    let draw = |g: u64, n: usize| set.sample(o.seed.wrapping_mul(1000).wrapping_add(g), n);
    let verdict = |group, plant, fault, stop| Job {
        group,
        plant,
        fault,
        noise_sigma: 0.0,
        noise_seed: 0,
        stop,
        loop_kind: Loop::Scheduling {
            floor: o.floor,
            setting: o.setting,
        },
        index: 0,
    };
    for p in draw(1, o.fault_free_interior) {
        jobs.push(verdict(
            Group::FaultFreeInterior,
            p,
            None,
            o.fault_free_horizon,
        ));
    }
    for p in boundary_plants(
        o.seed.wrapping_mul(1000).wrapping_add(2),
        o.fault_free_boundary,
    ) {
        jobs.push(verdict(
            Group::FaultFreeBoundary,
            p,
            None,
            o.fault_free_horizon,
        ));
    }
    // The denser envelope is tighter; its false alarms are measured on the same plants.
    let dense: Vec<Job> = jobs
        .iter()
        .map(|j| Job {
            group: Group::FaultFreeDense,
            loop_kind: Loop::Scheduling {
                floor: o.floor,
                setting: DENSE_ENVELOPE,
            },
            ..*j
        })
        .collect();
    jobs.extend(dense);
    let sweep_m = |group, plant, fault, sigma: f64, seed: u64, stop, setting| Job {
        group,
        plant,
        fault,
        noise_sigma: sigma,
        noise_seed: seed,
        stop,
        loop_kind: Loop::Sweep { setting },
        index: 0,
    };
    let sweep = |group, plant, fault, sigma: f64, seed: u64, stop| {
        sweep_m(group, plant, fault, sigma, seed, stop, o.setting)
    };
    for &setting in &SETTINGS {
        for (li, &sigma) in NOISE_LEVELS.iter().enumerate() {
            for (i, p) in draw(3, o.noise_runs).into_iter().enumerate() {
                let seed = (li * 100_000 + i) as u64 + 1;
                jobs.push(sweep_m(
                    Group::NoiseSweep,
                    p,
                    None,
                    sigma,
                    seed,
                    10.0,
                    setting,
                ));
            }
        }
    }
    if SETTINGS.contains(&o.setting) {
        for (i, p) in draw(21, o.noise_target_runs).into_iter().enumerate() {
            let seed = i as u64 + 900_001;
            jobs.push(sweep(Group::NoiseSweep, p, None, 1e-4, seed, 10.0));
        }
    }
    let stop_after = SETTLED_ONSET + 3.0;
    for (group, ramp) in [(Group::PairedFixed, false), (Group::PairedRamp, true)] {
        for p in draw(if ramp { 5 } else { 4 }, o.paired_runs) {
            let (ka, ks) = (uniform(&mut rng, 0.4, 0.6), uniform(&mut rng, 0.4, 0.6));
            let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, ramp));
            let sched = Loop::Scheduling {
                floor: o.floor,
                setting: o.setting,
            };
            for loop_kind in [sched, Loop::Passive] {
                jobs.push(Job {
                    loop_kind,
                    ..verdict(group, p, fault, stop_after)
                });
            }
        }
    }
    for p in draw(6, o.range_runs) {
        let (ka, ks) = (uniform(&mut rng, 0.3, 1.0), uniform(&mut rng, 0.3, 1.0));
        let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, false));
        jobs.push(sweep(Group::Range, p, fault, 0.0, 0, SETTLED_ONSET + 1.0));
    }
    for (group, g) in [(Group::ActuatorOnly, 7), (Group::SensorOnly, 8)] {
        for p in draw(g, o.channel_runs) {
            let x = uniform(&mut rng, 0.3, 1.0);
            let (ka, ks) = if group == Group::ActuatorOnly {
                (x, 1.0)
            } else {
                (1.0, x)
            };
            let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, false));
            jobs.push(sweep(group, p, fault, 0.0, 0, SETTLED_ONSET + 1.0));
        }
    }
    // The same plants and faults for every setting, so that settings compare on
    // paired runs.
    let mut onset_draws = Vec::new();
    for (oi, &onset) in ONSETS.iter().enumerate() {
        for p in draw(9 + oi as u64, o.onset_runs) {
            let (ka, ks) = (uniform(&mut rng, 0.4, 0.6), uniform(&mut rng, 0.4, 0.6));
            onset_draws.push((p, FaultSpec::new(onset, ka, ks, false)));
        }
    }
    let mut noisy_draws = Vec::new();
    for p in draw(20, o.noisy_fault_runs) {
        let (ka, ks) = (uniform(&mut rng, 0.4, 0.6), uniform(&mut rng, 0.4, 0.6));
        noisy_draws.push((p, FaultSpec::new(SETTLED_ONSET, ka, ks, false)));
    }
    for &setting in &SETTINGS {
        for &(p, f) in &onset_draws {
            jobs.push(sweep_m(
                Group::Onset,
                p,
                Some(f),
                0.0,
                0,
                f.onset + 1.0,
                setting,
            ));
        }
        for (li, &sigma) in NOISE_LEVELS.iter().enumerate() {
            for (i, &(p, f)) in noisy_draws.iter().enumerate() {
                let seed = (li * 100_000 + i) as u64 + 50_001;
                jobs.push(sweep_m(
                    Group::NoisyFault,
                    p,
                    Some(f),
                    sigma,
                    seed,
                    SETTLED_ONSET + 1.0,
                    setting,
                ));
            }
        }
    }
    for (i, j) in jobs.iter_mut().enumerate() {
        j.index = i;
    }
    jobs
}

/// A count with its rate.
#[derive(Clone, Debug, Serialize)]
pub struct Rate {
    pub count: usize,
    pub of: usize,
    pub rate: f64,
}

impl Rate {
    fn new(count: usize, of: usize) -> Rate {
        Rate {
            count,
            of,
            rate: if of > 0 {
                count as f64 / of as f64
            } else {
                f64::NAN
            },
        }
    }
}

/// Distribution of detection delays (s).
#[derive(Clone, Debug, Serialize)]
pub struct Delays {
    pub n: usize,
    pub min: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Delays {
    /// Nearest-rank quantiles of the finite values (NaN when there is none), so
    /// `median` is one of the delays: for an even count the upper middle one.
    pub fn of(mut d: Vec<f64>) -> Delays {
        d.retain(|x| x.is_finite());
        d.sort_by(f64::total_cmp);
        let q = |p: f64| nearest_rank(&d, p).unwrap_or(f64::NAN);
        Delays {
            n: d.len(),
            min: q(0.0),
            median: q(0.5),
            p95: q(0.95),
            max: q(1.0),
        }
    }
}

/// One point of the trade-off curve: one floor at one noise level.
#[derive(Clone, Debug, Serialize)]
pub struct TradeOff {
    pub setting: Setting,
    pub noise_sigma: f64,
    pub floor: f64,
    /// Fault-free 10 s runs with a detection.
    pub false_alarms: Rate,
    /// When the first false alarm of those runs came (s).
    pub alarm_time: Delays,
    /// Points of those runs where the comparison held, over all their points.
    pub exceeding_points: u64,
    pub points: u64,
    /// 1 - (1 - p)^100001 with p = exceeding_points / points: the alarm rate per
    /// 10 s run if exceedances were independent from point to point (white noise
    /// on a settled loop); with 0 exceeding points, p is taken as 3 / points (the
    /// 95% upper bound), so the figure is an upper bound.
    pub per_run_estimate: f64,
    /// Faulty runs (onset 3 s, ka, ks in [0.4, 0.6]) with a detection before the onset.
    pub early_alarms: Rate,
    /// Faulty runs not detected within 1 s of the onset (early alarms excluded).
    pub missed: Rate,
    pub delay: Delays,
}

/// Detection in one group at the verdict floor.
#[derive(Clone, Debug, Serialize)]
pub struct GroupDetection {
    pub label: String,
    pub runs: usize,
    pub false_alarms: Rate,
    pub missed: Rate,
    pub delay: Delays,
}

/// Detection against ka * ks (sweep runs, verdict floor).
#[derive(Clone, Debug, Serialize)]
pub struct ProductBin {
    pub lo: f64,
    pub hi: f64,
    pub detected: Rate,
    pub delay: Delays,
}

/// A target and whether it is met.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    pub name: String,
    pub measured: String,
    pub met: bool,
}

/// Everything the study measured.
#[derive(Clone, Debug, Serialize)]
pub struct DetectSummary {
    pub options: DetectOptions,
    pub jobs: usize,
    pub failed: Vec<String>,
    pub wall_seconds: f64,
    pub threads: usize,
    pub fault_free: Vec<GroupDetection>,
    /// Largest residual / threshold over the fault-free verdict runs (below 1: no alarm).
    pub fault_free_closest: f64,
    pub fault_free_closest_time: f64,
    /// The same from 10 ms after the disturbance step on.
    pub fault_free_closest_late: f64,
    pub fault_free_closest_late_time: f64,
    /// Largest residual / threshold over the fault-free verdict runs per 0.5 s of time.
    pub fault_free_closest_by_bin: Vec<f64>,
    /// Largest residual / threshold of the fault-free runs at [`DENSE_ENVELOPE`].
    pub dense_envelope_closest: f64,
    /// Noise-free 10 s sweep runs: largest residual / threshold (floor 0) before
    /// and after the fault-free horizon, which justifies the shorter horizon.
    pub ratio_before_horizon: f64,
    pub ratio_after_horizon: f64,
    pub paired: Vec<PairedSummary>,
    pub channels: Vec<GroupDetection>,
    pub product_bins: Vec<ProductBin>,
    pub onsets: Vec<GroupDetection>,
    pub trade_off: Vec<TradeOff>,
    pub targets: Vec<Target>,
}

/// Paired scheduling / passive runs of one fault shape.
#[derive(Clone, Debug, Serialize)]
pub struct PairedSummary {
    pub shape: String,
    pub pairs: usize,
    pub detected: Rate,
    pub false_alarms: Rate,
    pub delay: Delays,
    /// Runs whose |y| is in the 0.005 band within 2 s of the switch and stays there.
    pub tolerance_met: Rate,
    pub worst_settle_after_switch: f64,
    /// Pairs whose scheduling run has a smaller 2-norm of u than the passive one.
    pub effort_below_passive: Rate,
    /// Largest ratio of the 2-norms, scheduling / passive.
    pub worst_effort_ratio: f64,
    pub median_effort_ratio: f64,
}

fn floor_index(floor: f64) -> Option<usize> {
    FLOORS.iter().position(|&f| f == floor)
}

fn group_detection(label: &str, outs: &[&JobOutcome], fi: Option<usize>) -> GroupDetection {
    let first = |o: &JobOutcome| match fi {
        Some(i) => o.first_by_floor.get(i).copied().flatten(),
        None => o.detection_time,
    };
    let mut fa = 0;
    let mut missed = 0;
    let mut delays = Vec::new();
    let mut faulty = 0;
    for o in outs {
        let t = first(o);
        match (o.job.fault, t) {
            (None, Some(_)) => fa += 1,
            (None, None) => {}
            (Some(f), Some(t)) if t < f.onset => fa += 1,
            (Some(f), Some(t)) => {
                faulty += 1;
                delays.push(t - f.onset);
            }
            (Some(_), None) => {
                faulty += 1;
                missed += 1;
            }
        }
    }
    GroupDetection {
        label: label.to_owned(),
        runs: outs.len(),
        false_alarms: Rate::new(fa, outs.len()),
        missed: Rate::new(missed, faulty),
        delay: Delays::of(delays),
    }
}

/// One-sided 95% upper bound of a rate: exact (Clopper-Pearson) for 0 events,
/// 1 - 0.05^(1/n); for more events the normal approximation p + 1.645 sigma.
pub fn upper_bound_95(r: &Rate) -> f64 {
    if r.of == 0 {
        return f64::NAN;
    }
    let n = r.of as f64;
    if r.count == 0 {
        1.0 - 0.05f64.powf(1.0 / n)
    } else {
        (r.rate + 1.645 * (r.rate * (1.0 - r.rate) / n).sqrt()).min(1.0)
    }
}

fn fmt_rate(r: &Rate) -> String {
    format!("{}/{} ({:.3}%)", r.count, r.of, 100.0 * r.rate)
}

/// Aggregates the outcomes (in job order) into the summary.
pub fn summarize(
    o: &DetectOptions,
    outcomes: &[JobOutcome],
    failed: Vec<String>,
    wall_seconds: f64,
    threads: usize,
) -> DetectSummary {
    let of = |g: Group| {
        outcomes
            .iter()
            .filter(|x| x.job.group == g)
            .collect::<Vec<_>>()
    };
    let fi = floor_index(o.floor);
    let interior = of(Group::FaultFreeInterior);
    let boundary = of(Group::FaultFreeBoundary);
    let mut fault_free = vec![
        group_detection("fault-free, interior plants", &interior, None),
        group_detection("fault-free, boundary plants", &boundary, None),
    ];
    let all_ff: Vec<&JobOutcome> = interior.iter().chain(boundary.iter()).copied().collect();
    fault_free.push(group_detection("fault-free, all", &all_ff, None));
    let dense = of(Group::FaultFreeDense);
    fault_free.push(group_detection(
        &format!("fault-free, all, {DENSE_ENVELOPE}"),
        &dense,
        None,
    ));
    let dense_closest = dense.iter().map(|x| x.max_ratio).fold(0.0f64, f64::max);
    let (closest, closest_t) = all_ff
        .iter()
        .map(|x| (x.max_ratio, x.max_ratio_time))
        .fold((0.0f64, f64::NAN), |a, b| if b.0 > a.0 { b } else { a });
    let (closest_late, closest_late_t) = all_ff
        .iter()
        .map(|x| (x.max_ratio_late, x.max_ratio_late_time))
        .fold((0.0f64, f64::NAN), |a, b| if b.0 > a.0 { b } else { a });

    let sweep_clean: Vec<&JobOutcome> = of(Group::NoiseSweep)
        .into_iter()
        .filter(|x| {
            x.job.noise_sigma == 0.0 && x.job.loop_kind == Loop::Sweep { setting: o.setting }
        })
        .collect();
    let ratio_before = sweep_clean
        .iter()
        .map(|x| x.max_ratio_before(o.fault_free_horizon))
        .fold(0.0f64, f64::max);
    let ratio_after = sweep_clean
        .iter()
        .map(|x| x.max_ratio_after(o.fault_free_horizon))
        .fold(0.0f64, f64::max);

    let mut paired = Vec::new();
    for (g, shape) in [(Group::PairedFixed, "fixed"), (Group::PairedRamp, "ramp")] {
        let runs = of(g);
        let sched: Vec<&JobOutcome> = runs
            .iter()
            .filter(|x| matches!(x.job.loop_kind, Loop::Scheduling { .. }))
            .copied()
            .collect();
        let passive: Vec<&JobOutcome> = runs
            .iter()
            .filter(|x| x.job.loop_kind == Loop::Passive)
            .copied()
            .collect();
        let d = group_detection(shape, &sched, None);
        let detected = Rate::new(d.delay.n, sched.len());
        let mut met = 0;
        let mut worst_settle = 0.0f64;
        let mut below = 0;
        let mut ratios = Vec::new();
        for (s, p) in sched.iter().zip(&passive) {
            let settle = match (s.detection_time, s.last_outside_band) {
                (Some(td), Some(last)) => Some((last - td).max(0.0)),
                (Some(_), None) => Some(0.0),
                _ => None,
            };
            match settle {
                Some(x) if s.inside_at_end && x <= 2.0 => {
                    met += 1;
                    worst_settle = worst_settle.max(x);
                }
                Some(x) => worst_settle = worst_settle.max(x),
                None => worst_settle = f64::INFINITY,
            }
            let r = s.u_norm2 / p.u_norm2;
            if r < 1.0 {
                below += 1;
            }
            ratios.push(r);
        }
        let rd = Delays::of(ratios);
        paired.push(PairedSummary {
            shape: shape.to_owned(),
            pairs: sched.len(),
            detected,
            false_alarms: d.false_alarms,
            delay: d.delay,
            tolerance_met: Rate::new(met, sched.len()),
            worst_settle_after_switch: worst_settle,
            effort_below_passive: Rate::new(below, sched.len().min(passive.len())),
            worst_effort_ratio: rd.max,
            median_effort_ratio: rd.median,
        });
    }

    let channels = vec![
        group_detection("ka, ks in [0.3, 1]", &of(Group::Range), fi),
        group_detection(
            "actuator only, ka in [0.3, 1]",
            &of(Group::ActuatorOnly),
            fi,
        ),
        group_detection("sensor only, ks in [0.3, 1]", &of(Group::SensorOnly), fi),
    ];
    let range = of(Group::Range);
    let edges = [0.09, 0.2, 0.3, 0.36, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0];
    let product_bins = edges
        .windows(2)
        .map(|w| {
            let inside: Vec<&JobOutcome> = range
                .iter()
                .filter(|x| {
                    x.job
                        .fault
                        .is_some_and(|f| f.product() > w[0] && f.product() <= w[1])
                })
                .copied()
                .collect();
            let d = group_detection("", &inside, fi);
            ProductBin {
                lo: w[0],
                hi: w[1],
                detected: Rate::new(d.delay.n, inside.len()),
                delay: d.delay,
            }
        })
        .collect();
    let onset_runs = of(Group::Onset);
    let mut onsets = Vec::new();
    for &setting in &SETTINGS {
        for &t in &ONSETS {
            let inside: Vec<&JobOutcome> = onset_runs
                .iter()
                .filter(|x| {
                    x.job.loop_kind == Loop::Sweep { setting }
                        && x.job.fault.is_some_and(|f| f.onset == t)
                })
                .copied()
                .collect();
            onsets.push(group_detection(
                &format!("{setting}, onset {t} s"),
                &inside,
                fi,
            ));
        }
    }

    let noise = of(Group::NoiseSweep);
    let noisy = of(Group::NoisyFault);
    let mut trade_off = Vec::new();
    for (&setting, &sigma) in SETTINGS
        .iter()
        .flat_map(|m| NOISE_LEVELS.iter().map(move |s| (m, s)))
    {
        fn pick<'a>(runs: &[&'a JobOutcome], sigma: f64, setting: Setting) -> Vec<&'a JobOutcome> {
            runs.iter()
                .filter(|x| {
                    x.job.noise_sigma == sigma && x.job.loop_kind == Loop::Sweep { setting }
                })
                .copied()
                .collect()
        }
        let ff = pick(&noise, sigma, setting);
        let fl = pick(&noisy, sigma, setting);
        for (i, &floor) in FLOORS.iter().enumerate() {
            let a = group_detection("", &ff, Some(i));
            let b = group_detection("", &fl, Some(i));
            let times: Vec<f64> = ff.iter().filter_map(|x| x.first_by_floor[i]).collect();
            let exceeding: u64 = ff.iter().map(|x| x.exceed_by_floor[i]).sum();
            let points: u64 = ff.iter().map(|x| x.points_before_onset).sum();
            let p = if points == 0 {
                f64::NAN
            } else {
                (if exceeding == 0 { 3 } else { exceeding }) as f64 / points as f64
            };
            trade_off.push(TradeOff {
                setting,
                exceeding_points: exceeding,
                points,
                per_run_estimate: 1.0 - (1.0 - p.min(1.0)).powf(100_001.0),
                noise_sigma: sigma,
                floor,
                false_alarms: a.false_alarms,
                alarm_time: Delays::of(times),
                early_alarms: b.false_alarms,
                missed: b.missed,
                delay: b.delay,
            });
        }
    }

    let mut targets = Vec::new();
    let ff_all = &fault_free[2];
    targets.push(Target {
        name: format!(
            "noise-free: 0 false alarms in {} fault-free runs on independent plants",
            ff_all.runs
        ),
        measured: fmt_rate(&ff_all.false_alarms),
        met: ff_all.false_alarms.count == 0 && ff_all.runs >= 10_000,
    });
    let small: Vec<&JobOutcome> = range
        .iter()
        .chain(paired_sched(outcomes).iter())
        .filter(|x| x.job.fault.is_some_and(|f| f.product() <= 0.36))
        .copied()
        .collect();
    let small_det = small
        .iter()
        .filter(|x| {
            let t = match (x.job.loop_kind, fi) {
                (Loop::Sweep { .. }, Some(i)) => x.first_by_floor[i],
                _ => x.detection_time,
            };
            x.job.fault.is_some_and(|f| t.is_some_and(|t| t >= f.onset))
        })
        .count();
    targets.push(Target {
        name: "noise-free: 100% detection of faults with ka*ks <= 0.36 after the disturbance has settled (onset 3 s)".into(),
        measured: fmt_rate(&Rate::new(small_det, small.len())),
        met: small_det == small.len() && !small.is_empty(),
    });
    let mut all_delays: Vec<f64> = Vec::new();
    for x in paired_sched(outcomes) {
        if let (Some(f), Some(t)) = (x.job.fault, x.detection_time) {
            all_delays.push(t - f.onset);
        }
    }
    let pd = Delays::of(all_delays);
    targets.push(Target {
        name: "noise-free: median detection delay at most 5 ms (paired scheduling runs)".into(),
        measured: format!(
            "median {:.4} s, max {:.4} s over {} runs",
            pd.median, pd.max, pd.n
        ),
        met: pd.median <= 5e-3,
    });
    let met: usize = paired.iter().map(|p| p.tolerance_met.count).sum();
    let n: usize = paired.iter().map(|p| p.pairs).sum();
    targets.push(Target {
        name: "tolerance (|y| in 0.005 within 2 s) met after switching in every run".into(),
        measured: format!(
            "{met}/{n}; worst settle after the switch {:.3} s",
            paired
                .iter()
                .map(|p| p.worst_settle_after_switch)
                .fold(0.0, f64::max)
        ),
        met: met == n && n > 0,
    });
    let below: usize = paired.iter().map(|p| p.effort_below_passive.count).sum();
    targets.push(Target {
        name: "control effort (2-norm of u) below the passive design in every paired run".into(),
        measured: format!(
            "{below}/{n}; worst ratio {:.4}",
            paired
                .iter()
                .map(|p| p.worst_effort_ratio)
                .fold(0.0, f64::max)
        ),
        met: below == n && n > 0,
    });
    if let Some(t) = trade_off
        .iter()
        .find(|t| t.noise_sigma == 1e-4 && t.floor == o.floor && t.setting == o.setting)
    {
        targets.push(Target {
            name: format!(
                "noise 1e-4: false alarms at most 0.1% per 10 s run at floor {} and {}",
                o.floor, o.setting
            ),
            measured: format!(
                "observed {} (95% upper bound {:.2}%); independent-points estimate {:.2e} per run; \
                 delay median {:.4} s, max {:.4} s",
                fmt_rate(&t.false_alarms),
                100.0 * upper_bound_95(&t.false_alarms),
                t.per_run_estimate,
                t.delay.median,
                t.delay.max
            ),
            met: t.false_alarms.rate <= 1e-3,
        });
    }
    DetectSummary {
        options: o.clone(),
        jobs: outcomes.len() + failed.len(),
        failed,
        wall_seconds,
        threads,
        fault_free,
        fault_free_closest: closest,
        fault_free_closest_time: closest_t,
        fault_free_closest_late: closest_late,
        fault_free_closest_late_time: closest_late_t,
        dense_envelope_closest: dense_closest,
        fault_free_closest_by_bin: (0..20)
            .map(|b| {
                all_ff
                    .iter()
                    .filter_map(|x| x.ratio_bins.get(b).copied())
                    .fold(0.0, f64::max)
            })
            .collect(),
        ratio_before_horizon: ratio_before,
        ratio_after_horizon: ratio_after,
        paired,
        channels,
        product_bins,
        onsets,
        trade_off,
        targets,
    }
}

fn paired_sched(outcomes: &[JobOutcome]) -> Vec<&JobOutcome> {
    outcomes
        .iter()
        .filter(|x| {
            matches!(x.job.group, Group::PairedFixed | Group::PairedRamp)
                && matches!(x.job.loop_kind, Loop::Scheduling { .. })
        })
        .collect()
}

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

/// Markdown report of the summary.
pub fn markdown(s: &DetectSummary) -> String {
    use std::fmt::Write;
    let mut m = String::new();
    let o = &s.options;
    let _ = writeln!(m, "# Fault-detection quality of SchedulingQFT\n");
    let _ = writeln!(
        m,
        "{} co-simulations of PiezoBeam + SchedulingQFT (Jacobi, h = {} s) in {:.1} s on {} threads; \
         seed {}, verdict floor {} m, {}. Failed jobs: {}.\n",
        s.jobs,
        o.step,
        s.wall_seconds,
        s.threads,
        o.seed,
        o.floor,
        o.setting,
        s.failed.len()
    );
    let _ = writeln!(
        m,
        "## Targets\n\n| target | measured | met |\n|---|---|---|"
    );
    for t in &s.targets {
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            t.name,
            t.measured,
            if t.met { "yes" } else { "**no**" }
        );
    }
    let _ = writeln!(
        m,
        "\n## Fault-free runs (scheduling mode, FMU verdict, 0..{} s)\n\n\
         | plants | runs | false alarms |\n|---|---|---|",
        o.fault_free_horizon
    );
    for g in &s.fault_free {
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            g.label,
            g.runs,
            fmt_rate(&g.false_alarms)
        );
    }
    let _ = writeln!(
        m,
        "\nClosest approach: max residual / threshold = {:.4} at t = {:.4} s (1 would alarm); \
         from 10 ms after the disturbance step on (at the step y and the threshold both equal \
         the step by construction): {:.4} at t = {:.4} s.\n\
         Horizon check on the noise-free 10 s sweep runs (floor 0): max residual / threshold \
         {:.4} before {} s and {:.4} after it: {}.\n",
        s.fault_free_closest,
        s.fault_free_closest_time,
        s.fault_free_closest_late,
        s.fault_free_closest_late_time,
        s.ratio_before_horizon,
        o.fault_free_horizon,
        s.ratio_after_horizon,
        if s.ratio_after_horizon < s.ratio_before_horizon {
            "the shorter horizon of the verdict runs covers where the detector comes closest to alarming"
        } else {
            "**the detector comes closer to alarming after the verdict runs' horizon; lengthen it**"
        }
    );
    let _ = writeln!(
        m,
        "With {DENSE_ENVELOPE} (the same plants): max residual / threshold {:.4}.\n",
        s.dense_envelope_closest
    );
    let _ = writeln!(
        m,
        "Largest residual / threshold of the fault-free verdict runs per 0.5 s: {}\n",
        s.fault_free_closest_by_bin
            .iter()
            .take((o.fault_free_horizon / 0.5).ceil() as usize)
            .enumerate()
            .map(|(i, r)| format!("[{}, {}) s: {r:.4}", i as f64 * 0.5, (i + 1) as f64 * 0.5))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let _ = writeln!(
        m,
        "## Paired runs: scheduling against passive Gf (onset {SETTLED_ONSET} s, ka, ks in [0.4, 0.6])\n\n\
         | shape | pairs | detected | false alarms | delay median / max (s) | tolerance met | worst settle after switch (s) | effort below passive | effort ratio median / worst |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    for p in &s.paired {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {:.4} / {:.4} | {} | {:.3} | {} | {:.4} / {:.4} |",
            p.shape,
            p.pairs,
            fmt_rate(&p.detected),
            fmt_rate(&p.false_alarms),
            p.delay.median,
            p.delay.max,
            fmt_rate(&p.tolerance_met),
            p.worst_settle_after_switch,
            fmt_rate(&p.effort_below_passive),
            p.median_effort_ratio,
            p.worst_effort_ratio
        );
    }
    let det_table = |m: &mut String, title: &str, rows: &[GroupDetection]| {
        let _ = writeln!(
            m,
            "\n## {title}\n\n| runs | n | missed | early alarms | delay min / median / p95 / max (s) |\n|---|---|---|---|---|"
        );
        for g in rows {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {} | {:.4} / {:.4} / {:.4} / {:.4} |",
                g.label,
                g.runs,
                fmt_rate(&g.missed),
                fmt_rate(&g.false_alarms),
                g.delay.min,
                g.delay.median,
                g.delay.p95,
                g.delay.max
            );
        }
    };
    det_table(
        &mut m,
        &format!("Fault channels and range (G loop, floor {}, onset {SETTLED_ONSET} s, detection within 1 s)", o.floor),
        &s.channels,
    );
    let _ = writeln!(
        m,
        "\n### Detection against ka * ks (ka, ks in [0.3, 1])\n\n| ka*ks | detected | delay median / max (s) |\n|---|---|---|"
    );
    for b in &s.product_bins {
        let _ = writeln!(
            m,
            "| ({}, {}] | {} | {:.4} / {:.4} |",
            b.lo,
            b.hi,
            fmt_rate(&b.detected),
            b.delay.median,
            b.delay.max
        );
    }
    det_table(
        &mut m,
        &format!(
            "Onset time (ka, ks in [0.4, 0.6], G loop, floor {}, detection within 1 s)",
            o.floor
        ),
        &s.onsets,
    );
    let _ = writeln!(
        m,
        "\n## Trade-off: floor against noise\n\n\
         False alarms: fault-free runs over 0..10 s. Delay and misses: fault at {SETTLED_ONSET} s, \
         ka, ks in [0.4, 0.6], detection within 1 s; early alarms are detections before the onset \
         (3 s of exposure instead of 10 s). Per-run estimate: 1 - (1 - p)^100001 with p the \
         fraction of points of the fault-free runs where the comparison held (3 / points when none \
         did: an upper bound), i.e. as if exceedances were independent from point to point.\n\n\
         | setting | noise sigma | floor | false alarms | first alarm min / median (s) | per-run estimate | early alarms | missed | delay median / max (s) |\n|---|---|---|---|---|---|---|---|---|"
    );
    for t in &s.trade_off {
        let _ = writeln!(
            m,
            "| {} | {:e} | {:e} | {} | {:.4} / {:.4} | {:.2e} | {} | {} | {:.4} / {:.4} |",
            t.setting,
            t.noise_sigma,
            t.floor,
            fmt_rate(&t.false_alarms),
            t.alarm_time.min,
            t.alarm_time.median,
            t.per_run_estimate,
            fmt_rate(&t.early_alarms),
            fmt_rate(&t.missed),
            t.delay.median,
            t.delay.max
        );
    }
    if !s.failed.is_empty() {
        let _ = writeln!(m, "\n## Failed jobs\n");
        for f in &s.failed {
            let _ = writeln!(m, "- {f}");
        }
    }
    m
}

/// Runs the study and writes `detect_study.json`, `detect_study.md` and the figures.
pub fn reproduce(fmus_dir: &Path, out_dir: &Path, o: &DetectOptions) -> Result<DetectSummary> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let s = run_study(&fmus, o)?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(out_dir, "cannot create the output folder", e))?;
    let write = |name: &str, bytes: &[u8]| -> Result<PathBuf> {
        let path = out_dir.join(name);
        std::fs::write(&path, bytes).map_err(|e| Error::io(&path, "cannot write", e))?;
        Ok(path)
    };
    let json = serde_json::to_string_pretty(&s).map_err(|e| Error::Output {
        path: out_dir.join("detect_study.json"),
        message: e.to_string(),
    })?;
    write("detect_study.json", json.as_bytes())?;
    write("detect_study.md", markdown(&s).as_bytes())?;
    for (path, r) in figures::trade_off(&out_dir.join("detect_tradeoff"), &s) {
        r.map_err(|m| Error::Output { path, message: m })?;
    }
    Ok(s)
}
