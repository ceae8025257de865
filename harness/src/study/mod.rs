//! The paper's time-domain study (section 5.3): per-run metrics accumulated while
//! stepping, aggregates per design and fault case, Table 1 (norms of the control
//! envelope), the figures 7 to 11, time series CSVs and a markdown report.
//!
//! Readings followed here (docs/reading.md#table1 and #tolerance):
//! - settling: |y| stays within `settle_band * |disturbance_amplitude|` (0.005) after
//!   the event; the requirement is met when that happens within `settle_within` (2 s);
//! - Table 1: 1-norm and 2-norm of the control envelope, the maximum over plants of
//!   |u| sampled every `envelope_interval` (0.01 s) at k * interval, k = 0..=1000,
//!   both ends included. Before the disturbance u is exactly 0, so the k = 0 sample
//!   adds nothing and the norms equal those of the 1000 samples at 0.01..=10 s.

mod accumulator;
mod aggregate;
mod figures;
mod output;
mod report;

pub use accumulator::{RunAccumulator, RunMetrics, RunResult};
pub use aggregate::{
    envelope_max, norms, paper_table1, CaseNorms, DetectionSummary, EventSummary, GroupSummary,
    Norms, Table1,
};
pub use output::{write_bank_outputs, write_outputs, FailedJob, OutputFile, RunRecord, Summary};

use beam::paper;
use serde::{Deserialize, Serialize};

/// Largest number of samples a sampling grid may hold (guards against a tiny interval).
pub const MAX_GRID_SAMPLES: usize = 10_000_000;

/// Scenario timing and the criteria the runs are judged by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
/// Missing fields take the paper's values.
#[serde(default, deny_unknown_fields)]
pub struct StudyConfig {
    /// Time of the output disturbance step (s).
    pub disturbance_time: f64,
    /// Height of the output disturbance step (tip displacement units).
    pub disturbance_amplitude: f64,
    /// Onset of the actuator and sensor faults (s).
    pub fault_time: f64,
    /// End of every run (s).
    pub stop_time: f64,
    /// Settle band as a fraction of the disturbance step (0.05 gives 0.005).
    pub settle_band: f64,
    /// Settling requirement after each event (s).
    pub settle_within: f64,
    /// Sampling interval of the control envelope behind Table 1 (s).
    pub envelope_interval: f64,
    /// Sampling interval of the recorded y and u traces for figures and CSVs (s);
    /// 0 records no traces.
    pub trace_interval: f64,
    /// Pole a of the tolerance Bd(s) = s / (s + a): pointwise curve
    /// amplitude * exp(-a (t - disturbance_time)).
    pub tolerance_pole: f64,
    /// Seed of the plant draw, shown in the report.
    pub seed: Option<u64>,
}

impl Default for StudyConfig {
    /// The paper's scenario (section 5.3).
    fn default() -> Self {
        Self {
            disturbance_time: paper::DISTURBANCE_TIME,
            disturbance_amplitude: paper::DISTURBANCE_AMPLITUDE,
            fault_time: paper::FAULT_TIME,
            stop_time: paper::STOP_TIME,
            settle_band: paper::SETTLE_BAND_FRACTION,
            settle_within: paper::SETTLE_WITHIN,
            envelope_interval: 0.01,
            trace_interval: 2e-3,
            tolerance_pole: paper::BD_POLE,
            seed: None,
        }
    }
}

impl StudyConfig {
    /// Checks every field; the message names the field and its value.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            ("disturbance_time", self.disturbance_time),
            ("disturbance_amplitude", self.disturbance_amplitude),
            ("fault_time", self.fault_time),
            ("stop_time", self.stop_time),
            ("settle_band", self.settle_band),
            ("settle_within", self.settle_within),
            ("envelope_interval", self.envelope_interval),
            ("trace_interval", self.trace_interval),
            ("tolerance_pole", self.tolerance_pole),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(format!("StudyConfig.{name} must be finite, got {v}"));
            }
        }
        let positive = [
            ("stop_time", self.stop_time),
            ("settle_band", self.settle_band),
            ("settle_within", self.settle_within),
            ("envelope_interval", self.envelope_interval),
            ("tolerance_pole", self.tolerance_pole),
        ];
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(format!("StudyConfig.{name} must be > 0, got {v}"));
            }
        }
        if self.disturbance_amplitude == 0.0 {
            return Err("StudyConfig.disturbance_amplitude must not be 0 (the settle band is a fraction of it)".into());
        }
        if self.trace_interval < 0.0 {
            return Err(format!(
                "StudyConfig.trace_interval must be >= 0 (0 records no traces), got {}",
                self.trace_interval
            ));
        }
        if !(0.0 <= self.disturbance_time
            && self.disturbance_time <= self.fault_time
            && self.fault_time <= self.stop_time)
        {
            return Err(format!(
                "StudyConfig times must satisfy 0 <= disturbance_time <= fault_time <= stop_time, got {} / {} / {}",
                self.disturbance_time, self.fault_time, self.stop_time
            ));
        }
        if grid_len(self.stop_time, self.envelope_interval).is_none() {
            return Err(format!(
                "StudyConfig.envelope_interval {} gives more than {MAX_GRID_SAMPLES} samples over stop_time {}",
                self.envelope_interval, self.stop_time
            ));
        }
        if self.trace_interval > 0.0 && grid_len(self.stop_time, self.trace_interval).is_none() {
            return Err(format!(
                "StudyConfig.trace_interval {} gives more than {MAX_GRID_SAMPLES} samples over stop_time {}",
                self.trace_interval, self.stop_time
            ));
        }
        Ok(())
    }

    /// Settle band in displacement units (0.005 by default).
    pub fn band(&self) -> f64 {
        self.settle_band * self.disturbance_amplitude.abs()
    }

    /// Pointwise tolerance amplitude * exp(-a (t - t_d)) for t >= t_d, 0 before.
    pub fn tolerance(&self, t: f64) -> f64 {
        if t < self.disturbance_time {
            0.0
        } else {
            self.disturbance_amplitude.abs()
                * (-self.tolerance_pole * (t - self.disturbance_time)).exp()
        }
    }

    /// Number of envelope samples (1001 by default: k * 0.01 s, k = 0..=1000).
    pub fn envelope_len(&self) -> usize {
        grid_len(self.stop_time, self.envelope_interval).unwrap_or(0)
    }

    /// Number of trace samples (0 when traces are off).
    pub fn trace_len(&self) -> usize {
        if self.trace_interval > 0.0 {
            grid_len(self.stop_time, self.trace_interval).unwrap_or(0)
        } else {
            0
        }
    }
}

/// Samples k * interval for k = 0..=n with n * interval <= stop (an n within 1e-9 of an
/// integer counts as that integer, so 10 / 0.01 gives 1001 samples despite rounding).
fn grid_len(stop: f64, interval: f64) -> Option<usize> {
    if !(interval > 0.0 && stop >= 0.0 && stop.is_finite()) {
        return None;
    }
    let r = stop / interval;
    let n = if (r - r.round()).abs() <= 1e-9 * r.max(1.0) {
        r.round()
    } else {
        r.floor()
    };
    if n + 1.0 > MAX_GRID_SAMPLES as f64 {
        return None;
    }
    Some(n as usize + 1)
}

/// Controller design under test; `parameter_value` is the controller FMU's `mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// G alone (designed for the healthy plant).
    FaultFree,
    /// Gf alone (passive fault-tolerant design).
    Passive,
    /// G until the fault is detected, then Gf (the paper's proposal).
    Scheduling,
}

impl Mode {
    pub const ALL: [Mode; 3] = [Mode::FaultFree, Mode::Passive, Mode::Scheduling];

    /// Value of the controller FMU's `mode` parameter.
    pub fn parameter_value(self) -> i32 {
        match self {
            Mode::FaultFree => 1,
            Mode::Passive => 2,
            Mode::Scheduling => 3,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::FaultFree => "fault_free",
            Mode::Passive => "passive",
            Mode::Scheduling => "scheduling",
        }
    }

    /// Human-readable label for figures and the report.
    pub fn label(self) -> &'static str {
        match self {
            Mode::FaultFree => "fault-free design G",
            Mode::Passive => "passive FTC Gf",
            Mode::Scheduling => "proposed scheduling G -> Gf",
        }
    }

    pub fn from_name(name: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Fault scenario of section 5.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultCase {
    /// Case (i): ka = ks = 0.5 from the fault time on.
    Fixed,
    /// Case (ii): ka = ks ramp 0.6 -> 0.5 over [5, 6] s.
    Varying,
}

impl FaultCase {
    pub const ALL: [FaultCase; 2] = [FaultCase::Fixed, FaultCase::Varying];

    pub fn name(self) -> &'static str {
        match self {
            FaultCase::Fixed => "fixed",
            FaultCase::Varying => "varying",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            FaultCase::Fixed => "case (i), fixed fault ka = ks = 0.5",
            FaultCase::Varying => "case (ii), varying fault ka = ks 0.6 -> 0.5",
        }
    }

    pub fn from_name(name: &str) -> Option<FaultCase> {
        FaultCase::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The controller's fault detector (its `detector` parameter).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Detector {
    /// Eq. (3), the paper's: the study's Table 1.
    #[default]
    Envelope,
    /// Eq. (3) and the model bank (docs/reading.md#bank).
    Bank,
}

impl Detector {
    /// Value of the controller FMU's `detector` parameter.
    pub fn parameter_value(self) -> i32 {
        match self {
            Detector::Envelope => 1,
            Detector::Bank => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Detector::Envelope => "envelope",
            Detector::Bank => "bank",
        }
    }

    /// The default, which the study's records leave out.
    pub fn is_envelope(&self) -> bool {
        *self == Detector::Envelope
    }
}

/// One co-simulation of the study: a design, a fault case, an index into the
/// plants and the controller's detector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct JobKey {
    pub mode: Mode,
    pub case: FaultCase,
    pub plant: usize,
    /// Left out of the records when it is the envelope detector, so that they
    /// read as they did before the bank runs.
    #[serde(default, skip_serializing_if = "Detector::is_envelope")]
    pub detector: Detector,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_grid_lengths() {
        let cfg = StudyConfig::default();
        assert_eq!(cfg.envelope_len(), 1001);
        assert_eq!(cfg.trace_len(), 5001);
        assert!((cfg.band() - 0.005).abs() < 1e-15);
        assert_eq!(grid_len(1.0, 0.3), Some(4));
        assert_eq!(grid_len(1.0, 0.0), None);
    }

    #[test]
    fn validation_names_the_field() {
        let cfg = StudyConfig {
            envelope_interval: -1.0,
            ..StudyConfig::default()
        };
        let err = cfg.validate().unwrap_err();
        assert!(err.contains("envelope_interval"), "{err}");
        let cfg = StudyConfig {
            fault_time: 20.0,
            ..StudyConfig::default()
        };
        assert!(cfg.validate().unwrap_err().contains("fault_time"));
        let cfg = StudyConfig {
            trace_interval: f64::NAN,
            ..StudyConfig::default()
        };
        assert!(cfg.validate().unwrap_err().contains("trace_interval"));
        assert!(StudyConfig::default().validate().is_ok());
    }

    #[test]
    fn names_round_trip() {
        for m in Mode::ALL {
            assert_eq!(Mode::from_name(m.name()), Some(m));
        }
        for c in FaultCase::ALL {
            assert_eq!(FaultCase::from_name(c.name()), Some(c));
        }
        assert_eq!(
            Mode::ALL.map(Mode::parameter_value),
            [1, 2, 3],
            "controller FMU mode values"
        );
    }
}
