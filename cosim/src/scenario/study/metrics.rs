//! A Monte Carlo metric's running value over one run, evaluated only where it can change.

use super::*;
use crate::error::Result;

pub(super) fn kind_name(kind: &MetricKind) -> &'static str {
    match kind {
        MetricKind::Final => "final",
        MetricKind::Max => "max",
        MetricKind::Min => "min",
        MetricKind::FirstTrue => "first_true",
        MetricKind::SettlingTime { .. } => "settling_time",
        MetricKind::Norm1 { .. } => "norm1",
        MetricKind::Norm2 { .. } => "norm2",
        MetricKind::Envelope { .. } => "envelope",
    }
}

/// A metric's running state over one run.
pub(super) enum Accumulator {
    Extreme(Option<f64>),
    Latest(Option<f64>),
    FirstTrue(Option<f64>),
    Settling(Option<f64>),
    Sampled { next: usize, samples: Vec<f64> },
}

pub(super) struct Tracker<'a> {
    pub(super) metric: &'a Metric,
    probe: Probe,
    times: Vec<f64>,
    acc: Accumulator,
    /// The first time (less the step tolerance) at which the metric can change:
    /// before it, a communication point costs one comparison. Every kind but
    /// `final` waits for its window or its next sample time, and for good once
    /// it can no longer change.
    due: f64,
}

impl Tracker<'_> {
    /// The metric at communication point `t`, where it is due.
    #[inline]
    pub(super) fn observe(&mut self, t: f64, system: &System, eps: f64) {
        if t + eps < self.due {
            return;
        }
        let m = self.metric;
        let x = system.real(self.probe);
        // Past the window, the windowed kinds are done (time only increases).
        let past = t > m.to + eps;
        match (&mut self.acc, &m.kind) {
            (Accumulator::Latest(v), _) => *v = Some(x),
            (Accumulator::Extreme(_) | Accumulator::FirstTrue(_) | Accumulator::Settling(_), _)
                if past =>
            {
                self.due = f64::INFINITY;
            }
            (Accumulator::Extreme(v), MetricKind::Max) => {
                *v = Some(v.map_or(x, |y| y.max(x)));
            }
            (Accumulator::Extreme(v), MetricKind::Min) => {
                *v = Some(v.map_or(x, |y| y.min(x)));
            }
            (Accumulator::FirstTrue(v), _) if x != 0.0 => {
                *v = Some(t);
                self.due = f64::INFINITY;
            }
            (Accumulator::Settling(v), &MetricKind::SettlingTime { band, target, .. }) => {
                if (x - target).abs() <= band {
                    v.get_or_insert(t);
                } else {
                    *v = None;
                }
            }
            (Accumulator::Sampled { next, samples }, _) => {
                while *next < self.times.len() && t + eps >= self.times[*next] {
                    samples.push(x);
                    *next += 1;
                }
                self.due = self.times.get(*next).copied().unwrap_or(f64::INFINITY);
            }
            _ => {}
        }
    }

    /// The scalar value, or the envelope's samples.
    pub(super) fn finish(self) -> (Option<f64>, Vec<f64>) {
        let dt = |k: &MetricKind| match *k {
            MetricKind::Norm1 { interval } | MetricKind::Norm2 { interval } => interval,
            _ => 0.0,
        };
        match (self.acc, &self.metric.kind) {
            (Accumulator::Extreme(v) | Accumulator::Latest(v) | Accumulator::FirstTrue(v), _) => {
                (v, Vec::new())
            }
            (Accumulator::Settling(v), &MetricKind::SettlingTime { after, .. }) => {
                (v.map(|t| (t - after).max(0.0)), Vec::new())
            }
            (Accumulator::Settling(_), _) => (None, Vec::new()),
            (Accumulator::Sampled { samples, .. }, MetricKind::Envelope { .. }) => {
                (None, samples.iter().map(|x| x.abs()).collect())
            }
            (Accumulator::Sampled { samples, .. }, k @ MetricKind::Norm1 { .. }) => {
                let v = (!samples.is_empty())
                    .then(|| samples.iter().map(|x| x.abs()).sum::<f64>() * dt(k));
                (v, Vec::new())
            }
            (Accumulator::Sampled { samples, .. }, k) => {
                let v = (!samples.is_empty())
                    .then(|| (samples.iter().map(|x| x * x).sum::<f64>() * dt(k)).sqrt());
                (v, Vec::new())
            }
        }
    }
}

pub(super) fn tracker<'a>(metric: &'a Metric, system: &System) -> Result<Tracker<'a>> {
    let acc = match metric.kind {
        MetricKind::Final => Accumulator::Latest(None),
        MetricKind::Max | MetricKind::Min => Accumulator::Extreme(None),
        MetricKind::FirstTrue => Accumulator::FirstTrue(None),
        MetricKind::SettlingTime { .. } => Accumulator::Settling(None),
        _ => Accumulator::Sampled {
            next: 0,
            samples: Vec::new(),
        },
    };
    let times = metric.sample_times();
    let due = match (&acc, &metric.kind) {
        (Accumulator::Latest(_), _) => f64::NEG_INFINITY,
        (Accumulator::Settling(_), &MetricKind::SettlingTime { after, .. }) => after,
        (Accumulator::Sampled { .. }, _) => times.first().copied().unwrap_or(f64::INFINITY),
        _ => metric.from,
    };
    Ok(Tracker {
        metric,
        probe: system.probe(&metric.signal)?,
        times,
        acc,
        due,
    })
}

/// A completed run's scalar metrics and envelope samples.
pub(crate) type Measured = (Vec<Option<f64>>, Vec<Vec<f64>>);
