//! What the detection study measured: the summary's types and one function per
//! section of it, each computed from the outcomes of the jobs (in job order).

use serde::Serialize;

use super::plan::sweep_settings;
use super::plan::{BANK_ONSETS, CHANNEL_ONSETS, ONSET_NOISE, PAPER_RAMP, RAMP_ONSETS};
use super::runner::{ESTIMATE_AFTER, ESTIMATE_TIMES};
use super::{
    DetectOptions, Group, JobOutcome, Loop, Setting, DENSE_ENVELOPE, FLOORS, NOISE_LEVELS, ONSETS,
};
use crate::stats::nearest_rank;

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
    /// Decisions of those runs where the comparison held, over all their decisions.
    pub exceeding_points: u64,
    pub points: u64,
    /// 1 - (1 - p)^100000 with p = exceeding_points / points: the alarm rate per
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
    /// Whether the runs can decide it at all (too few to resolve it: not
    /// decided, whatever `met` says).
    pub decided: bool,
}

impl Target {
    /// `met`, `NOT MET` or `not decided`.
    pub fn verdict(&self) -> &'static str {
        match (self.decided, self.met) {
            (false, _) => "not decided",
            (true, true) => "met",
            (true, false) => "NOT MET",
        }
    }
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
    /// Model bank: the loop-gain estimate's error over time after the detection.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub estimate_over_time: Vec<EstimateOverTime>,
    /// Model bank: the valid estimates against the current ka ks, per group.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub estimate_validity: Vec<EstimateValidity>,
    /// Model bank: whether the estimates tell an actuator fault from a sensor fault.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub channel_separation: Vec<ChannelSeparation>,
    pub trade_off: Vec<TradeOff>,
    pub targets: Vec<Target>,
    /// Model bank: the coupled macro step against the envelope detector's,
    /// alternated in one run (measured by the command, not from the jobs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost: Option<DetectorCost>,
}

/// The valid loop-gain estimates of a group of runs against the plant's
/// current `ka ks`, point by point after the detection.
#[derive(Clone, Debug, Serialize)]
pub struct EstimateValidity {
    pub label: String,
    /// Runs detected (at or after the onset).
    pub runs: usize,
    /// Runs with a valid estimate at some point.
    pub valid_runs: usize,
    /// Points after the detection in the detected runs.
    pub points: u64,
    /// Valid points within 10%, of the valid points.
    pub within: Rate,
    /// Largest relative error of a valid estimate.
    pub worst_error: f64,
    /// Runs valid at some point with an estimate more than 25% off.
    pub wrong_runs: usize,
}

/// The loop-gain estimate of a group of runs at the times after the detection.
#[derive(Clone, Debug, Serialize)]
pub struct EstimateOverTime {
    pub label: String,
    /// One per [`ESTIMATE_TIMES`].
    pub at: Vec<EstimateAt>,
}

/// The estimate `after` the detection: runs within 10% of the true ka ks among
/// those long enough to judge (a run without a valid estimate counts as outside).
#[derive(Clone, Debug, Serialize)]
pub struct EstimateAt {
    pub after: f64,
    pub within_10_percent: Rate,
    /// Relative error of the valid estimates.
    pub error: Delays,
}

/// Single-channel faults of one channel and onset: detection, and whether the
/// estimates name the right channel (the one of ks and ka = loop / ks that
/// moved further from 1), [`ESTIMATE_AFTER`] after the detection.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelSeparation {
    pub channel: String,
    pub onset: f64,
    pub detection: GroupDetection,
    /// Runs named right, among those detected with a valid estimate.
    pub named_right: Rate,
    /// Medians of the estimates and of their errors.
    pub sensor_gain_median: f64,
    pub actuator_gain_median: f64,
    pub sensor_gain_error_median: f64,
    pub actuator_gain_error_median: f64,
}

/// The coupled macro step with the model bank against the envelope detector.
#[derive(Clone, Debug, Serialize)]
pub struct DetectorCost {
    /// Alternated runs of each.
    pub repeats: usize,
    /// Over the paper's 10 s run.
    pub full_run: CostRatio,
    /// Over the first `bank_until` seconds, which hold the bank's horizon.
    pub while_deciding: CostRatio,
    pub bank_until: f64,
}

/// Median ns per coupled macro step of both detectors and their ratio.
#[derive(Clone, Debug, Serialize)]
pub struct CostRatio {
    pub bank_ns: f64,
    pub envelope_ns: f64,
    pub ratio: f64,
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

/// `count/of (percent%)`.
pub(super) fn fmt_rate(r: &Rate) -> String {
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
    let fi = floor_index(o.floor);
    let ff = FaultFreeSection::of(outcomes);
    let (ratio_before, ratio_after) = horizon_check(o, outcomes);
    let paired = paired(outcomes);
    let trade_off = trade_off(o, outcomes);
    let onsets = onsets(o, outcomes, fi);
    let mut targets = targets(o, outcomes, fi, &ff.groups[2], &paired, &trade_off);
    let bank = o.setting.bank_floor.is_some();
    let validity = if bank {
        estimate_validity(outcomes)
    } else {
        Vec::new()
    };
    if bank {
        targets.extend(transient_targets(o, &onsets));
        targets.extend(validity_targets(outcomes));
        targets.push(estimate_target(outcomes));
    }
    DetectSummary {
        options: o.clone(),
        jobs: outcomes.len() + failed.len(),
        failed,
        wall_seconds,
        threads,
        fault_free: ff.groups,
        fault_free_closest: ff.closest,
        fault_free_closest_time: ff.closest_time,
        fault_free_closest_late: ff.closest_late,
        fault_free_closest_late_time: ff.closest_late_time,
        dense_envelope_closest: ff.dense_closest,
        fault_free_closest_by_bin: ff.closest_by_bin,
        ratio_before_horizon: ratio_before,
        ratio_after_horizon: ratio_after,
        paired,
        channels: channels(outcomes, fi),
        product_bins: product_bins(outcomes, fi),
        onsets,
        estimate_over_time: if bank {
            estimate_over_time(outcomes)
        } else {
            Vec::new()
        },
        estimate_validity: validity,
        channel_separation: if bank {
            channel_separation(outcomes, fi)
        } else {
            Vec::new()
        },
        trade_off,
        targets,
        cost: None,
    }
}

/// The outcomes of one group, in job order.
fn of(outcomes: &[JobOutcome], g: Group) -> Vec<&JobOutcome> {
    outcomes.iter().filter(|x| x.job.group == g).collect()
}

/// The fault-free verdict runs: false alarms per plant group and how close the
/// detector came to alarming.
struct FaultFreeSection {
    /// Interior, boundary, all, all at the dense envelope.
    groups: Vec<GroupDetection>,
    closest: f64,
    closest_time: f64,
    closest_late: f64,
    closest_late_time: f64,
    dense_closest: f64,
    closest_by_bin: Vec<f64>,
}

impl FaultFreeSection {
    fn of(outcomes: &[JobOutcome]) -> FaultFreeSection {
        let interior = of(outcomes, Group::FaultFreeInterior);
        let boundary = of(outcomes, Group::FaultFreeBoundary);
        let mut groups = vec![
            group_detection("fault-free, interior plants", &interior, None),
            group_detection("fault-free, boundary plants", &boundary, None),
        ];
        let all_ff: Vec<&JobOutcome> = interior.iter().chain(boundary.iter()).copied().collect();
        groups.push(group_detection("fault-free, all", &all_ff, None));
        let dense = of(outcomes, Group::FaultFreeDense);
        groups.push(group_detection(
            &format!("fault-free, all, {DENSE_ENVELOPE}"),
            &dense,
            None,
        ));
        let dense_closest = dense.iter().map(|x| x.max_ratio).fold(0.0f64, f64::max);
        let (closest, closest_time) = all_ff
            .iter()
            .map(|x| (x.max_ratio, x.max_ratio_time))
            .fold((0.0f64, f64::NAN), |a, b| if b.0 > a.0 { b } else { a });
        let (closest_late, closest_late_time) = all_ff
            .iter()
            .map(|x| (x.max_ratio_late, x.max_ratio_late_time))
            .fold((0.0f64, f64::NAN), |a, b| if b.0 > a.0 { b } else { a });
        let closest_by_bin = (0..20)
            .map(|b| {
                all_ff
                    .iter()
                    .filter_map(|x| x.ratio_bins.get(b).copied())
                    .fold(0.0, f64::max)
            })
            .collect();
        FaultFreeSection {
            groups,
            closest,
            closest_time,
            closest_late,
            closest_late_time,
            dense_closest,
            closest_by_bin,
        }
    }
}

/// Largest residual / threshold of the noise-free 10 s sweep runs before and
/// after the fault-free horizon.
fn horizon_check(o: &DetectOptions, outcomes: &[JobOutcome]) -> (f64, f64) {
    let sweep_clean: Vec<&JobOutcome> = of(outcomes, Group::NoiseSweep)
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
    (ratio_before, ratio_after)
}

/// Scheduling against passive on the same plants and faults, per fault shape.
fn paired(outcomes: &[JobOutcome]) -> Vec<PairedSummary> {
    [(Group::PairedFixed, "fixed"), (Group::PairedRamp, "ramp")]
        .into_iter()
        .map(|(g, shape)| paired_shape(&of(outcomes, g), shape))
        .collect()
}

fn paired_shape(runs: &[&JobOutcome], shape: &str) -> PairedSummary {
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
    PairedSummary {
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
    }
}

/// Detection over the fault range and per faulty channel, at the verdict floor.
fn channels(outcomes: &[JobOutcome], fi: Option<usize>) -> Vec<GroupDetection> {
    vec![
        group_detection("ka, ks in [0.3, 1]", &of(outcomes, Group::Range), fi),
        group_detection(
            "actuator only, ka in [0.3, 1]",
            &of(outcomes, Group::ActuatorOnly),
            fi,
        ),
        group_detection(
            "sensor only, ks in [0.3, 1]",
            &of(outcomes, Group::SensorOnly),
            fi,
        ),
    ]
}

/// Detection of the range runs against ka * ks.
fn product_bins(outcomes: &[JobOutcome], fi: Option<usize>) -> Vec<ProductBin> {
    let range = of(outcomes, Group::Range);
    let edges = [0.09, 0.2, 0.3, 0.36, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0];
    edges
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
        .collect()
}

/// Detection per setting and onset time; for the model bank also at
/// [`BANK_ONSETS`], on the faces of the set and at sensor noise [`ONSET_NOISE`].
fn onsets(o: &DetectOptions, outcomes: &[JobOutcome], fi: Option<usize>) -> Vec<GroupDetection> {
    let runs_of = |g: Group, setting: Setting, t: f64| -> Vec<&JobOutcome> {
        outcomes
            .iter()
            .filter(|x| {
                x.job.group == g
                    && x.job.loop_kind.setting() == setting
                    && x.job.fault.is_some_and(|f| f.onset == t)
            })
            .collect()
    };
    let mut onsets = Vec::new();
    for setting in sweep_settings(o) {
        let bank = setting.bank_floor.is_some() && setting == o.setting;
        let times: &[f64] = if bank { &BANK_ONSETS } else { &ONSETS };
        for &t in times {
            let label = format!("{setting}, onset {t} s");
            onsets.push(group_detection(
                &label,
                &runs_of(Group::Onset, setting, t),
                fi,
            ));
        }
        if bank {
            for (g, what) in onset_groups().into_iter().skip(1) {
                // The noisy runs are verdict runs: the FMU's own flag decides.
                let floor = if g == Group::OnsetNoisy { None } else { fi };
                for &t in times {
                    let label = format!("{setting}, onset {t} s, {what}");
                    onsets.push(group_detection(&label, &runs_of(g, setting, t), floor));
                }
            }
        }
    }
    onsets
}

/// The model bank's onset runs: plants drawn from the set (the rows of every
/// setting), on the faces, and at sensor noise [`ONSET_NOISE`], with how the
/// report names them.
fn onset_groups() -> [(Group, String); 3] {
    [
        (Group::Onset, "plants drawn from the set".to_owned()),
        (Group::OnsetFaces, "plants on the faces".to_owned()),
        (
            Group::OnsetNoisy,
            format!("noise {ONSET_NOISE}, scheduling"),
        ),
    ]
}

/// Whether `x` judges the estimate: a model-bank run with a fixed fault,
/// ka ks in [0.16, 0.64], detected at or after the onset and running at
/// least `after` past the detection.
fn judges_estimate(x: &JobOutcome, after: f64) -> Option<f64> {
    let (f, d) = (x.job.fault?, x.detection_time?);
    let p = f.product();
    (x.job.loop_kind.setting().bank_floor.is_some()
        && !f.ramp
        && (0.16..=0.64).contains(&p)
        && d >= f.onset
        && d + after <= x.job.stop)
        .then_some(p)
}

/// The estimate at [`ESTIMATE_TIMES`] per onset runs' group and onset, and
/// over every run that judges it.
fn estimate_over_time(outcomes: &[JobOutcome]) -> Vec<EstimateOverTime> {
    let row = |label: String, runs: Vec<&JobOutcome>| EstimateOverTime {
        label,
        at: ESTIMATE_TIMES
            .iter()
            .enumerate()
            .map(|(i, &after)| {
                let mut errors = Vec::new();
                let mut judged = 0;
                for x in &runs {
                    let Some(p) = judges_estimate(x, after) else {
                        continue;
                    };
                    judged += 1;
                    if let Some(Some(e)) = x.loop_gain_over_time.get(i) {
                        errors.push((e - p).abs() / p);
                    }
                }
                let within = errors.iter().filter(|&&e| e <= 0.1).count();
                EstimateAt {
                    after,
                    within_10_percent: Rate::new(within, judged),
                    error: Delays::of(errors),
                }
            })
            .collect(),
    };
    let mut rows = Vec::new();
    for (g, what) in onset_groups() {
        for &t in &BANK_ONSETS {
            let runs = outcomes
                .iter()
                .filter(|x| x.job.group == g && x.job.fault.is_some_and(|f| f.onset == t))
                .collect();
            rows.push(row(format!("onset {t} s, {what}"), runs));
        }
    }
    rows.push(row(
        "every run that judges it".to_owned(),
        outcomes.iter().collect(),
    ));
    rows
}

/// Relative error beyond which a valid estimate makes its run wrong.
const WRONG: f64 = 0.25;
/// Runs with a valid estimate, and ramp runs, below which the validity
/// targets are not decided: a handful of runs says little of "every run".
const MIN_VALID_RUNS: usize = 10;
const MIN_RAMP_RUNS: usize = 100;

/// Whether `x` counts for the validity of the estimate: a model-bank run
/// with a fault, detected at or after the onset.
fn counts_validity(x: &JobOutcome) -> bool {
    x.job.loop_kind.setting().bank_floor.is_some()
        && x.job
            .fault
            .is_some_and(|f| x.detection_time.is_some_and(|d| d >= f.onset))
}

fn validity_row(label: String, runs: &[&JobOutcome]) -> EstimateValidity {
    let valid: u64 = runs.iter().map(|x| x.valid_points).sum();
    let within: u64 = runs.iter().map(|x| x.valid_within).sum();
    let points = runs.iter().map(|x| x.points_after_detection).sum();
    EstimateValidity {
        label,
        runs: runs.len(),
        valid_runs: runs.iter().filter(|x| x.valid_points > 0).count(),
        points,
        within: Rate::new(within as usize, valid as usize),
        worst_error: runs.iter().map(|x| x.worst_valid_error).fold(0.0, f64::max),
        wrong_runs: runs.iter().filter(|x| x.worst_valid_error > WRONG).count(),
    }
}

/// The validity rows: the ramp runs per ramp, plant group and noise level,
/// the other runs with a fault, and all.
fn estimate_validity(outcomes: &[JobOutcome]) -> Vec<EstimateValidity> {
    let counted: Vec<&JobOutcome> = outcomes.iter().filter(|x| counts_validity(x)).collect();
    let mut rows = Vec::new();
    for (g, plants) in [
        (Group::Ramp, "plants drawn from the set"),
        (Group::RampFaces, "plants on the faces"),
    ] {
        for sigma in [0.0, ONSET_NOISE] {
            let noise = if sigma > 0.0 {
                format!("noise {sigma}")
            } else {
                "noise-free".to_owned()
            };
            let of_ramp = |paper: bool| -> Vec<&JobOutcome> {
                counted
                    .iter()
                    .filter(|x| {
                        x.job.group == g
                            && x.job.noise_sigma == sigma
                            && (x.job.fault == Some(PAPER_RAMP)) == paper
                    })
                    .copied()
                    .collect()
            };
            rows.push(validity_row(
                format!("the paper's ramp, {plants}, {noise}"),
                &of_ramp(true),
            ));
            rows.push(validity_row(
                format!("ramps at onsets {RAMP_ONSETS:?} s, {plants}, {noise}"),
                &of_ramp(false),
            ));
        }
    }
    let others: Vec<&JobOutcome> = counted
        .iter()
        .filter(|x| !matches!(x.job.group, Group::Ramp | Group::RampFaces))
        .copied()
        .collect();
    rows.push(validity_row(
        "fixed faults (the onset, channel and other runs with a fault)".to_owned(),
        &others,
    ));
    rows.push(validity_row("every run with a fault".to_owned(), &counted));
    rows
}

/// Whenever valid, the estimate within 10% of the current ka ks in at least
/// 99% of the valid points, ramps included; no run valid and more than 25%
/// off at any point.
fn validity_targets(outcomes: &[JobOutcome]) -> [Target; 2] {
    let counted: Vec<&JobOutcome> = outcomes.iter().filter(|x| counts_validity(x)).collect();
    let all = validity_row(String::new(), &counted);
    let ramps = counted
        .iter()
        .filter(|x| matches!(x.job.group, Group::Ramp | Group::RampFaces))
        .count();
    [
        Target {
            name: "whenever valid, the loop-gain estimate within 10% of the current ka*ks in at least 99% of the valid points, ramps included".into(),
            measured: format!(
                "{} valid points within 10% over {} runs with a fault ({} ramp runs), {} of them ever valid; worst error {:.3}",
                fmt_rate(&all.within),
                all.runs,
                ramps,
                all.valid_runs,
                all.worst_error
            ),
            met: all.within.rate >= 0.99,
            // 1 point in 100 is the 1% the target allows; the points of a run
            // are not independent, so valid runs are needed too.
            decided: all.within.of >= 100 && all.valid_runs >= MIN_VALID_RUNS && ramps >= MIN_RAMP_RUNS,
        },
        Target {
            name: "no run valid and more than 25% off the current ka*ks at any point, ramps included".into(),
            measured: format!(
                "{} of {} runs with a fault ({} ramp runs; {} ever valid)",
                all.wrong_runs, all.runs, ramps, all.valid_runs
            ),
            met: all.wrong_runs == 0,
            decided: all.wrong_runs > 0
                || (all.valid_runs >= MIN_VALID_RUNS && ramps >= MIN_RAMP_RUNS),
        },
    ]
}

/// The single-channel runs per channel and onset: detection, and the channel
/// the estimates name.
fn channel_separation(outcomes: &[JobOutcome], fi: Option<usize>) -> Vec<ChannelSeparation> {
    let mut rows = Vec::new();
    for (channel, actuator) in [("actuator only", true), ("sensor only", false)] {
        for &t in &CHANNEL_ONSETS {
            let runs: Vec<&JobOutcome> = outcomes
                .iter()
                .filter(|x| {
                    x.job.group == Group::Channel
                        && x.job
                            .fault
                            .is_some_and(|f| f.onset == t && (f.ks == 1.0) == actuator)
                })
                .collect();
            let mut right = 0;
            let mut named = 0;
            let (mut ks_est, mut ka_est, mut ks_err, mut ka_err) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for x in &runs {
                let (Some(f), Some(loop_gain), Some(ks)) =
                    (x.job.fault, x.loop_gain_estimate(), x.sensor_gain_estimate)
                else {
                    continue;
                };
                if x.detection_time.is_none_or(|d| d < f.onset) {
                    continue;
                }
                let ka = loop_gain / ks;
                named += 1;
                let says_sensor = (ks - 1.0).abs() > (ka - 1.0).abs();
                if says_sensor != actuator {
                    right += 1;
                }
                ks_est.push(ks);
                ka_est.push(ka);
                ks_err.push((ks - f.ks).abs() / f.ks);
                ka_err.push((ka - f.ka).abs() / f.ka);
            }
            let med = |v: Vec<f64>| Delays::of(v).median;
            rows.push(ChannelSeparation {
                channel: channel.to_owned(),
                onset: t,
                detection: group_detection(&format!("{channel}, onset {t} s"), &runs, fi),
                named_right: Rate::new(right, named),
                sensor_gain_median: med(ks_est),
                actuator_gain_median: med(ka_est),
                sensor_gain_error_median: med(ks_err),
                actuator_gain_error_median: med(ka_err),
            });
        }
    }
    rows
}

/// False alarms and detection per setting, noise level and floor.
fn trade_off(o: &DetectOptions, outcomes: &[JobOutcome]) -> Vec<TradeOff> {
    let noise = of(outcomes, Group::NoiseSweep);
    let noisy = of(outcomes, Group::NoisyFault);
    let mut trade_off = Vec::new();
    let settings = sweep_settings(o);
    for (&setting, &sigma) in settings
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
                per_run_estimate: 1.0 - (1.0 - p.min(1.0)).powf(100_000.0),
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
    trade_off
}

/// The study's targets, each with what was measured; `all_ff` is the group of
/// every fault-free verdict run.
fn targets(
    o: &DetectOptions,
    outcomes: &[JobOutcome],
    fi: Option<usize>,
    all_ff: &GroupDetection,
    paired: &[PairedSummary],
    trade_off: &[TradeOff],
) -> Vec<Target> {
    let mut targets = vec![
        Target {
            name: format!(
                "noise-free: 0 false alarms in {} fault-free runs on independent plants",
                all_ff.runs
            ),
            measured: fmt_rate(&all_ff.false_alarms),
            met: all_ff.false_alarms.count == 0 && all_ff.runs >= 10_000,
            decided: all_ff.runs >= 10_000 || all_ff.false_alarms.count > 0,
        },
        small_fault_target(outcomes, fi),
        delay_target(outcomes),
    ];
    targets.extend(paired_targets(paired));
    targets.extend(noise_target(o, trade_off));
    targets
}

/// Every fault with ka * ks <= 0.36 detected (range and paired scheduling runs).
fn small_fault_target(outcomes: &[JobOutcome], fi: Option<usize>) -> Target {
    let range = of(outcomes, Group::Range);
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
    Target {
        name: "noise-free: 100% detection of faults with ka*ks <= 0.36 after the disturbance has settled (onset 3 s)".into(),
        measured: fmt_rate(&Rate::new(small_det, small.len())),
        met: small_det == small.len() && !small.is_empty(),
        decided: true,
    }
}

/// Median detection delay of the paired scheduling runs.
fn delay_target(outcomes: &[JobOutcome]) -> Target {
    let mut all_delays: Vec<f64> = Vec::new();
    for x in paired_sched(outcomes) {
        if let (Some(f), Some(t)) = (x.job.fault, x.detection_time) {
            all_delays.push(t - f.onset);
        }
    }
    let pd = Delays::of(all_delays);
    Target {
        name: "noise-free: median detection delay at most 5 ms (paired scheduling runs)".into(),
        measured: format!(
            "median {:.4} s, max {:.4} s over {} runs",
            pd.median, pd.max, pd.n
        ),
        met: pd.median <= 5e-3,
        decided: pd.n >= 20,
    }
}

/// Tolerance after the switch and control effort against the passive design.
fn paired_targets(paired: &[PairedSummary]) -> [Target; 2] {
    let met: usize = paired.iter().map(|p| p.tolerance_met.count).sum();
    let n: usize = paired.iter().map(|p| p.pairs).sum();
    let below: usize = paired.iter().map(|p| p.effort_below_passive.count).sum();
    [
        Target {
            name: "tolerance (|y| in 0.005 within 2 s) met after switching in every run".into(),
            measured: format!(
                "{met}/{n}; worst settle after the switch {:.3} s",
                paired
                    .iter()
                    .map(|p| p.worst_settle_after_switch)
                    .fold(0.0, f64::max)
            ),
            met: met == n && n > 0,
            decided: true,
        },
        Target {
            name: "control effort (2-norm of u) below the passive design in every paired run"
                .into(),
            measured: format!(
                "{below}/{n}; worst ratio {:.4}",
                paired
                    .iter()
                    .map(|p| p.worst_effort_ratio)
                    .fold(0.0, f64::max)
            ),
            met: below == n && n > 0,
            decided: true,
        },
    ]
}

/// False alarms at noise 1e-4 at the verdict floor and setting, when the
/// trade-off curve holds that point.
fn noise_target(o: &DetectOptions, trade_off: &[TradeOff]) -> Option<Target> {
    let t = trade_off
        .iter()
        .find(|t| t.noise_sigma == 1e-4 && t.floor == o.floor && t.setting == o.setting)?;
    Some(Target {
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
        // 0 alarms in fewer than 2995 runs does not bound the rate by 0.1%.
        decided: t.false_alarms.rate > 1e-3 || upper_bound_95(&t.false_alarms) <= 1e-3,
    })
}

/// The transient targets of a setting that is not one of [`SETTINGS`] (the
/// model bank): onset 0.6 s at most 5% missed within 1 s and median delay at
/// most 50 ms; onset 1 s median delay at most 10 ms.
fn transient_targets(o: &DetectOptions, onsets: &[GroupDetection]) -> Vec<Target> {
    let find = |t: f64| {
        let label = format!("{}, onset {t} s", o.setting);
        onsets.iter().find(|g| g.label == label)
    };
    let mut out = Vec::new();
    if let Some(g) = find(0.6) {
        out.push(Target {
            name: format!(
                "{}, onset 0.6 s: at most 5% missed within 1 s, median delay at most 50 ms",
                o.setting
            ),
            measured: format!(
                "{} runs: missed {}, delay median {:.4} s, max {:.4} s, false alarms {}",
                g.runs,
                fmt_rate(&g.missed),
                g.delay.median,
                g.delay.max,
                fmt_rate(&g.false_alarms)
            ),
            met: g.missed.rate <= 0.05 && g.delay.median <= 0.05,
            // 1 run in 20 is the 5% the target allows.
            decided: g.runs >= 20,
        });
    }
    if let Some(g) = find(1.0) {
        out.push(Target {
            name: format!("{}, onset 1 s: median delay at most 10 ms", o.setting),
            measured: format!(
                "{} runs: missed {}, delay median {:.4} s, max {:.4} s",
                g.runs,
                fmt_rate(&g.missed),
                g.delay.median,
                g.delay.max
            ),
            met: g.delay.median <= 0.01,
            decided: g.delay.n >= 20,
        });
    }
    out
}

/// The loop-gain estimate [`ESTIMATE_AFTER`] after the detection
/// within 10% of the true ka*ks in [0.16, 0.64], fixed faults, in at least 95%
/// of the runs long enough to judge it.
fn estimate_target(outcomes: &[JobOutcome]) -> Target {
    let mut errors = Vec::new();
    let mut judged = 0;
    for x in outcomes {
        let Some(p) = judges_estimate(x, ESTIMATE_AFTER) else {
            continue;
        };
        judged += 1;
        if let Some(e) = x.loop_gain_estimate() {
            errors.push((e - p).abs() / p);
        }
    }
    let within = errors.iter().filter(|&&e| e <= 0.1).count();
    let rate = Rate::new(within, judged);
    let e = Delays::of(errors);
    Target {
        name: "fixed faults, ka*ks in [0.16, 0.64]: loop-gain estimate valid and within 10% 0.5 s after the detection in at least 95% of the runs".into(),
        measured: format!(
            "{} (relative error median {:.3}, p95 {:.3}, max {:.3}; {} runs had no valid estimate)",
            fmt_rate(&rate),
            e.median,
            e.p95,
            e.max,
            judged - e.n
        ),
        met: rate.rate >= 0.95,
        // 1 run in 20 is the 5% the target allows.
        decided: judged >= 20,
    }
}

/// The model bank's cost: at most 4x the envelope detector's coupled macro
/// step over the paper's 10 s run (the ratio while the bank decides is given beside).
pub fn cost_target(c: &DetectorCost) -> Target {
    Target {
        name: "model bank: coupled macro step at most 4x the envelope detector's (10 s run)".into(),
        measured: format!(
            "{:.1} / {:.1} ns = {:.2}x over 10 s; {:.1} / {:.1} ns = {:.2}x up to {} s, while the bank decides ({} alternated runs)",
            c.full_run.bank_ns,
            c.full_run.envelope_ns,
            c.full_run.ratio,
            c.while_deciding.bank_ns,
            c.while_deciding.envelope_ns,
            c.while_deciding.ratio,
            c.bank_until,
            c.repeats
        ),
        met: c.full_run.ratio <= 4.0,
        decided: true,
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
