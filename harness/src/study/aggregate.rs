//! Aggregates per (design, fault case): control envelope and its norms (Table 1),
//! worst settling, peaks and detection statistics.

use super::{FaultCase, Mode, RunResult, StudyConfig};
use crate::stats::median;
use serde::{Deserialize, Serialize};

/// 1-norm (sum of samples) and 2-norm (root of the sum of squares) of an envelope.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Norms {
    pub norm1: f64,
    pub norm2: f64,
}

/// Norms of `samples` (non-negative envelope values). Summed in order; with 1001 terms
/// of size about 1 the rounding error is below 1e-12 relative.
pub fn norms(samples: &[f64]) -> Norms {
    let (s1, s2) = samples
        .iter()
        .fold((0.0, 0.0), |(s1, s2), &v| (s1 + v.abs(), s2 + v * v));
    Norms {
        norm1: s1,
        norm2: s2.sqrt(),
    }
}

/// Pointwise maximum of several equally sampled |u| sequences. A NaN sample (never
/// reached) is ignored unless every run has NaN there. Shorter sequences count as NaN
/// beyond their end.
pub fn envelope_max<'a>(runs: impl IntoIterator<Item = &'a [f64]>) -> Vec<f64> {
    let mut env: Vec<f64> = Vec::new();
    for run in runs {
        if env.len() < run.len() {
            env.resize(run.len(), f64::NAN);
        }
        for (e, &v) in env.iter_mut().zip(run) {
            *e = e.max(v.abs());
        }
    }
    env
}

/// Table 1 as written to `table1.json`; a design/case without successful runs is null.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Table1 {
    pub passive: CaseNorms,
    pub scheduling: CaseNorms,
    pub fault_free: CaseNorms,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseNorms {
    pub fixed: Option<Norms>,
    pub varying: Option<Norms>,
}

impl CaseNorms {
    pub fn get(&self, case: FaultCase) -> Option<Norms> {
        match case {
            FaultCase::Fixed => self.fixed,
            FaultCase::Varying => self.varying,
        }
    }

    fn slot(&mut self, case: FaultCase) -> &mut Option<Norms> {
        match case {
            FaultCase::Fixed => &mut self.fixed,
            FaultCase::Varying => &mut self.varying,
        }
    }
}

impl Table1 {
    pub fn get(&self, mode: Mode, case: FaultCase) -> Option<Norms> {
        self.row(mode).get(case)
    }

    pub fn set(&mut self, mode: Mode, case: FaultCase, value: Option<Norms>) {
        *self.row_mut(mode).slot(case) = value;
    }

    fn row(&self, mode: Mode) -> &CaseNorms {
        match mode {
            Mode::FaultFree => &self.fault_free,
            Mode::Passive => &self.passive,
            Mode::Scheduling => &self.scheduling,
        }
    }

    fn row_mut(&mut self, mode: Mode) -> &mut CaseNorms {
        match mode {
            Mode::FaultFree => &mut self.fault_free,
            Mode::Passive => &mut self.passive,
            Mode::Scheduling => &mut self.scheduling,
        }
    }
}

/// The paper's Table 1 (fault-free design not given there).
pub fn paper_table1(mode: Mode, case: FaultCase) -> Option<Norms> {
    let (norm1, norm2) = match (mode, case) {
        (Mode::Passive, FaultCase::Fixed) => (634.5, 21.23),
        (Mode::Passive, FaultCase::Varying) => (707.2, 24.2),
        (Mode::Scheduling, FaultCase::Fixed) => (620.0, 20.98),
        (Mode::Scheduling, FaultCase::Varying) => (693.0, 23.9),
        (Mode::FaultFree, _) => return None,
    };
    Some(Norms { norm1, norm2 })
}

/// Settling and peak after one event, over the runs of a group.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EventSummary {
    /// Longest settling time among the runs that settled, and its plant.
    pub worst_settle: Option<f64>,
    pub worst_settle_plant: Option<usize>,
    pub median_settle: Option<f64>,
    /// Runs still outside the band at the end of the window.
    pub not_settled: usize,
    /// Runs that settled within `settle_within`.
    pub met: usize,
    pub fraction_met: f64,
    pub worst_peak: f64,
    pub worst_peak_plant: Option<usize>,
}

/// Fault detection over the runs of a group; delays are counted from the fault onset.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DetectionSummary {
    pub detected: usize,
    pub missed: usize,
    pub false_detections: usize,
    /// Runs whose flag rose more than once.
    pub chattering: usize,
    pub delay_min: Option<f64>,
    pub delay_median: Option<f64>,
    pub delay_max: Option<f64>,
}

/// Everything aggregated for one (design, fault case).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupSummary {
    pub mode: Mode,
    pub case: FaultCase,
    pub runs: usize,
    pub failed: usize,
    /// Runs with a non-finite y or u, or that did not reach the stop time.
    pub incomplete: usize,
    /// Norms of the control envelope (Table 1).
    pub norms: Option<Norms>,
    /// Norms without the last sample (t = stop_time), for the 0..stop exclusive reading.
    pub norms_without_last: Option<Norms>,
    pub disturbance: EventSummary,
    pub fault: EventSummary,
    pub detection: DetectionSummary,
    pub max_abs_u: f64,
    /// Runs with a pointwise tolerance violation before the fault.
    pub pointwise_violations: usize,
    /// Earliest pointwise violation before the fault.
    pub earliest_pointwise_violation: Option<f64>,
    /// max over plants of |u| at the envelope samples.
    pub envelope: Vec<f64>,
}

fn event_summary(
    runs: &[(usize, &RunResult)],
    within: f64,
    settle: impl Fn(&RunResult) -> Option<f64>,
    peak: impl Fn(&RunResult) -> f64,
) -> EventSummary {
    let mut s = EventSummary::default();
    let mut settled = Vec::new();
    for &(plant, r) in runs {
        match settle(r) {
            Some(ts) => {
                if s.worst_settle.is_none_or(|w| ts > w) {
                    s.worst_settle = Some(ts);
                    s.worst_settle_plant = Some(plant);
                }
                if ts <= within {
                    s.met += 1;
                }
                settled.push(ts);
            }
            None => s.not_settled += 1,
        }
        let p = peak(r);
        if s.worst_peak_plant.is_none() || p > s.worst_peak || p.is_nan() {
            s.worst_peak = p;
            s.worst_peak_plant = Some(plant);
        }
    }
    s.median_settle = median(&settled);
    s.fraction_met = if runs.is_empty() {
        0.0
    } else {
        s.met as f64 / runs.len() as f64
    };
    s
}

fn detection_summary(runs: &[(usize, &RunResult)], fault_time: f64) -> DetectionSummary {
    let mut d = DetectionSummary::default();
    let mut delays = Vec::new();
    for &(_, r) in runs {
        match r.detection_time {
            Some(_) if r.false_detection => d.false_detections += 1,
            Some(t) => {
                d.detected += 1;
                delays.push((t - fault_time).max(0.0));
            }
            None => d.missed += 1,
        }
        if r.detection_count > 1 {
            d.chattering += 1;
        }
    }
    d.delay_min = delays.iter().copied().reduce(f64::min);
    d.delay_max = delays.iter().copied().reduce(f64::max);
    d.delay_median = median(&delays);
    d
}

/// Aggregates the successful runs `runs` (plant index, result) of one group.
pub(crate) fn summarize_group(
    cfg: &StudyConfig,
    mode: Mode,
    case: FaultCase,
    runs: &[(usize, &RunResult)],
    failed: usize,
) -> GroupSummary {
    let envelope = envelope_max(runs.iter().map(|(_, r)| r.u_envelope_samples.as_slice()));
    let (group_norms, norms_without_last) = if runs.is_empty() {
        (None, None)
    } else {
        let head = &envelope[..envelope.len().saturating_sub(1)];
        (Some(norms(&envelope)), Some(norms(head)))
    };
    let violations: Vec<f64> = runs
        .iter()
        .filter_map(|(_, r)| r.pointwise_violation)
        .collect();
    GroupSummary {
        mode,
        case,
        runs: runs.len(),
        failed,
        incomplete: runs
            .iter()
            .filter(|(_, r)| !r.complete || r.first_non_finite.is_some())
            .count(),
        norms: group_norms,
        norms_without_last,
        disturbance: event_summary(
            runs,
            cfg.settle_within,
            |r| r.settle_after_disturbance,
            |r| r.peak_y_after_disturbance,
        ),
        fault: event_summary(
            runs,
            cfg.settle_within,
            |r| r.settle_after_fault,
            |r| r.peak_y_after_fault,
        ),
        detection: detection_summary(runs, cfg.fault_time),
        max_abs_u: runs.iter().map(|(_, r)| r.max_abs_u).fold(0.0, f64::max),
        pointwise_violations: violations.len(),
        earliest_pointwise_violation: violations.into_iter().reduce(f64::min),
        envelope,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_ignores_missing_samples() {
        let a = [1.0, f64::NAN, -3.0];
        let b = [0.5, 2.0];
        let env = envelope_max([a.as_slice(), b.as_slice()]);
        assert_eq!(env, vec![1.0, 2.0, 3.0]);
    }

    /// One run's result: `u[k]` at k * 0.01 s, and a spike of 100 half-way between
    /// the grid points that the sampled envelope must not see.
    fn sampled_run(cfg: &StudyConfig, u: [f64; 5]) -> RunResult {
        let mut acc = crate::study::RunAccumulator::new(cfg);
        for (k, &uk) in u.iter().enumerate() {
            let t = k as f64 * 0.01;
            acc.on_step(t, 0.0, uk, false);
            if k + 1 < u.len() {
                acc.on_step(t + 0.005, 0.0, 100.0, false);
            }
        }
        acc.finish()
    }

    /// Table 1 by hand: the envelopes max over two plants of |u| at the five grid
    /// points are [0, 1, 2, 2, 4] (passive) and [0, 2, 1, 2, 0] (scheduling), so the
    /// norms are 9 / 5 and 5 / 3, and scheduling minus passive is -4 / -2.
    #[test]
    fn table1_is_the_norm_of_the_sampled_envelope() {
        let cfg = StudyConfig {
            disturbance_time: 0.0,
            fault_time: 0.02,
            stop_time: 0.04,
            trace_interval: 0.0,
            ..StudyConfig::default()
        };
        assert_eq!(cfg.envelope_len(), 5);
        let group = |mode, a, b| {
            let (ra, rb) = (sampled_run(&cfg, a), sampled_run(&cfg, b));
            summarize_group(&cfg, mode, FaultCase::Fixed, &[(0, &ra), (1, &rb)], 0)
        };
        let passive = group(
            Mode::Passive,
            [0.0, -1.0, 2.0, -2.0, 1.0],
            [0.0, 1.0, -2.0, 1.0, -4.0],
        );
        let scheduling = group(
            Mode::Scheduling,
            [0.0, 2.0, -1.0, 0.0, 0.0],
            [0.0, -1.0, 0.5, -2.0, 0.0],
        );
        assert_eq!(passive.envelope, [0.0, 1.0, 2.0, 2.0, 4.0]);
        assert_eq!(scheduling.envelope, [0.0, 2.0, 1.0, 2.0, 0.0]);
        assert_eq!(
            passive.max_abs_u, 100.0,
            "the full-rate maximum sees the spike"
        );

        let mut table = Table1::default();
        table.set(Mode::Passive, FaultCase::Fixed, passive.norms);
        table.set(Mode::Scheduling, FaultCase::Fixed, scheduling.norms);
        let norms = |mode| table.get(mode, FaultCase::Fixed).unwrap();
        let (p, s) = (norms(Mode::Passive), norms(Mode::Scheduling));
        assert_eq!((p.norm1, p.norm2), (9.0, 5.0));
        assert_eq!((s.norm1, s.norm2), (5.0, 3.0));
        assert_eq!((s.norm1 - p.norm1, s.norm2 - p.norm2), (-4.0, -2.0));
        // Without the sample at stop_time (passive: [0, 1, 2, 2]).
        let head = passive.norms_without_last.unwrap();
        assert_eq!((head.norm1, head.norm2), (5.0, 3.0));
        assert!(table.get(Mode::Passive, FaultCase::Varying).is_none());
        assert!(paper_table1(Mode::FaultFree, FaultCase::Fixed).is_none());
    }
}
