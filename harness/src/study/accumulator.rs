//! Per-run metrics, accumulated while the co-simulation steps so that no full-rate
//! trace is kept (1e5 steps per run).
//!
//! Sample times: a grid sample s_k = k * interval is taken from the communication point
//! nearest to it. When the step h from t_prev to t makes s_k due (s_k <= t + h/2), the
//! value is the previous point's if s_k < t - h/2, else the current one's. This
//! tolerates the drift of a time accumulated as t += h, needs no division and no step
//! size up front, and still holds when a step spans several samples. (The last point
//! serves samples up to half its own step beyond it.) Event windows use the same
//! half-step guard: a point belongs to [start, end) when start <= t + h/2 < end.

use super::StudyConfig;
use serde::{Deserialize, Serialize};

/// Allowance for rounding when comparing |y| with the pointwise tolerance curve, as a
/// fraction of the disturbance step (y right after the step equals the curve's 0.1).
const POINTWISE_ALLOWANCE: f64 = 1e-6;

/// Metrics of one run; `u_envelope_samples`, `y_trace` and `u_trace` are the sampled
/// signals, everything else summarises the full-rate signal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// max |y| over [disturbance_time, fault_time).
    pub peak_y_after_disturbance: f64,
    /// Time after the disturbance from which |y| stays within the band until the fault;
    /// None when it is outside the band at the last point before the fault.
    pub settle_after_disturbance: Option<f64>,
    /// max |y| from fault_time to the end.
    pub peak_y_after_fault: f64,
    /// Time after the fault onset from which |y| stays within the band until the end.
    pub settle_after_fault: Option<f64>,
    /// The point whose decision first raised `fault_detected` (the point before
    /// the flag first shows it: the controller decides at the start of a step).
    pub detection_time: Option<f64>,
    /// The first detection came before the fault onset.
    pub false_detection: bool,
    /// Number of false -> true transitions of `fault_detected` (more than 1: chattering).
    pub detection_count: u32,
    /// `fault_detected` at the last point.
    pub detected_at_end: bool,
    /// max |u| over the whole run, at full rate.
    pub max_abs_u: f64,
    /// First time y or u was not finite.
    pub first_non_finite: Option<f64>,
    /// First trace sample in [disturbance_time, fault_time) where |y| exceeds the pointwise
    /// curve amplitude * exp(-a (t - disturbance_time)) (evaluated at trace samples).
    pub pointwise_violation: Option<f64>,
    /// Number of `on_step` calls.
    pub steps: u64,
    /// Time of the last `on_step` call.
    pub last_time: f64,
    /// Smallest and largest communication step seen (NaN with fewer than two calls).
    pub min_step: f64,
    pub max_step: f64,
    /// Every envelope and trace sample up to `stop_time` was recorded.
    pub complete: bool,
    /// |u| at k * envelope_interval, k = 0..=stop/interval (NaN where never reached).
    pub u_envelope_samples: Vec<f64>,
    /// y and u at k * trace_interval (NaN where never reached).
    pub y_trace: Vec<f32>,
    pub u_trace: Vec<f32>,
    /// Smallest and largest u at full rate between trace samples (bin k ends with the
    /// step that records sample k): the control envelope figures use these, so a spike
    /// between samples is not lost.
    pub u_trace_min: Vec<f32>,
    pub u_trace_max: Vec<f32>,
}

/// The scalar part of a [`RunResult`], for per-run tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    pub peak_y_after_disturbance: f64,
    pub settle_after_disturbance: Option<f64>,
    pub peak_y_after_fault: f64,
    pub settle_after_fault: Option<f64>,
    pub detection_time: Option<f64>,
    pub false_detection: bool,
    pub detection_count: u32,
    pub detected_at_end: bool,
    pub max_abs_u: f64,
    pub first_non_finite: Option<f64>,
    pub pointwise_violation: Option<f64>,
    pub steps: u64,
    pub last_time: f64,
    pub min_step: f64,
    pub max_step: f64,
    pub complete: bool,
}

impl RunResult {
    pub fn metrics(&self) -> RunMetrics {
        RunMetrics {
            peak_y_after_disturbance: self.peak_y_after_disturbance,
            settle_after_disturbance: self.settle_after_disturbance,
            peak_y_after_fault: self.peak_y_after_fault,
            settle_after_fault: self.settle_after_fault,
            detection_time: self.detection_time,
            false_detection: self.false_detection,
            detection_count: self.detection_count,
            detected_at_end: self.detected_at_end,
            max_abs_u: self.max_abs_u,
            first_non_finite: self.first_non_finite,
            pointwise_violation: self.pointwise_violation,
            steps: self.steps,
            last_time: self.last_time,
            min_step: self.min_step,
            max_step: self.max_step,
            complete: self.complete,
        }
    }
}

/// Peak and last exit from the settle band within one event window [start, end).
#[derive(Clone, Copy, Debug)]
struct Window {
    start: f64,
    end: f64,
    band: f64,
    peak: f64,
    seen: bool,
    /// The latest point in the window was outside the band.
    outside: bool,
    ever_outside: bool,
    /// Last point outside the band.
    out_t: f64,
    out_abs: f64,
    /// First point back inside the band after `out_t`.
    in_t: f64,
    in_abs: f64,
}

impl Window {
    fn new(start: f64, end: f64, band: f64) -> Self {
        Self {
            start,
            end,
            band,
            peak: 0.0,
            seen: false,
            outside: false,
            ever_outside: false,
            out_t: f64::NAN,
            out_abs: f64::NAN,
            in_t: f64::NAN,
            in_abs: f64::NAN,
        }
    }

    #[inline(always)]
    fn observe(&mut self, guarded_t: f64, t: f64, a: f64) {
        if guarded_t >= self.start && guarded_t < self.end {
            self.seen = true;
            if a > self.peak {
                self.peak = a;
            }
            // NaN counts as outside.
            if a > self.band || a.is_nan() {
                self.out_t = t;
                self.out_abs = a;
                self.outside = true;
                self.ever_outside = true;
            } else if self.outside {
                self.in_t = t;
                self.in_abs = a;
                self.outside = false;
            }
        }
    }

    /// Settling time relative to `start`; the band crossing is interpolated linearly
    /// between the last point outside and the next one inside (error O(h^2)).
    fn settle_time(&self) -> Option<f64> {
        if !self.seen || self.outside {
            return None;
        }
        if !self.ever_outside {
            return Some(0.0);
        }
        let frac = (self.out_abs - self.band) / (self.out_abs - self.in_abs);
        let frac = if frac.is_finite() {
            frac.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let crossing = self.out_t + frac * (self.in_t - self.out_t);
        Some((crossing - self.start).max(0.0))
    }
}

/// Accumulates one run's metrics; call [`RunAccumulator::on_step`] at t = 0 after
/// initialization and after every communication step, then [`RunAccumulator::finish`].
#[derive(Clone, Debug)]
pub struct RunAccumulator {
    prev_t: f64,
    prev_y: f64,
    prev_u: f64,
    steps: u64,
    min_step: f64,
    max_step: f64,
    max_abs_u: f64,
    first_non_finite: Option<f64>,
    last_flag: bool,
    detection_count: u32,
    detection_time: Option<f64>,
    detection_guarded_t: f64,
    disturbance: Window,
    fault: Window,
    env: Vec<f64>,
    env_k: usize,
    /// Next envelope sample time; NaN once the grid is full (never compares true).
    env_next: f64,
    env_interval: f64,
    y_trace: Vec<f32>,
    u_trace: Vec<f32>,
    u_bin_min: Vec<f32>,
    u_bin_max: Vec<f32>,
    /// Running extremes of u since the last trace sample.
    u_run_min: f64,
    u_run_max: f64,
    trace_k: usize,
    trace_next: f64,
    trace_interval: f64,
    // Copies for `finish`.
    disturbance_time: f64,
    fault_time: f64,
    amplitude: f64,
    tolerance_pole: f64,
}

impl RunAccumulator {
    /// Preallocates the sample grids of `cfg`; an invalid config gives empty grids and
    /// an incomplete result (use [`RunAccumulator::try_new`] to get the reason).
    pub fn new(cfg: &StudyConfig) -> Self {
        let band = cfg.band();
        let env_len = cfg.envelope_len();
        let trace_len = cfg.trace_len();
        Self {
            prev_t: 0.0,
            prev_y: 0.0,
            prev_u: 0.0,
            steps: 0,
            min_step: f64::INFINITY,
            max_step: f64::NEG_INFINITY,
            max_abs_u: 0.0,
            first_non_finite: None,
            last_flag: false,
            detection_count: 0,
            detection_time: None,
            detection_guarded_t: f64::NAN,
            disturbance: Window::new(cfg.disturbance_time, cfg.fault_time, band),
            fault: Window::new(cfg.fault_time, f64::INFINITY, band),
            env: vec![f64::NAN; env_len],
            env_k: 0,
            env_next: if env_len > 0 { 0.0 } else { f64::NAN },
            env_interval: cfg.envelope_interval,
            y_trace: vec![f32::NAN; trace_len],
            u_trace: vec![f32::NAN; trace_len],
            u_bin_min: vec![f32::NAN; trace_len],
            u_bin_max: vec![f32::NAN; trace_len],
            u_run_min: f64::INFINITY,
            u_run_max: f64::NEG_INFINITY,
            trace_k: 0,
            trace_next: if trace_len > 0 { 0.0 } else { f64::NAN },
            trace_interval: cfg.trace_interval,
            disturbance_time: cfg.disturbance_time,
            fault_time: cfg.fault_time,
            amplitude: cfg.disturbance_amplitude.abs(),
            tolerance_pole: cfg.tolerance_pole,
        }
    }

    /// Like [`RunAccumulator::new`] but rejects an invalid config with the reason.
    pub fn try_new(cfg: &StudyConfig) -> Result<Self, String> {
        cfg.validate()?;
        Ok(Self::new(cfg))
    }

    /// Records the point (t, y, u, fault_detected): t after the step, y the plant's true
    /// tip displacement, u the controller output, and the controller's flag, which
    /// reports the decision taken at the previous point (the start of the step
    /// that ended at t, from the ym of that point): the detection time is that point.
    #[inline]
    pub fn on_step(&mut self, t: f64, y: f64, u: f64, fault_detected: bool) {
        let dt = t - self.prev_t;
        let half = 0.5 * dt;
        let guarded_t = t + half;
        let mid_t = t - half;
        let decided_at = self.prev_t;
        self.prev_t = t;
        if self.steps > 0 {
            self.min_step = self.min_step.min(dt);
            self.max_step = self.max_step.max(dt);
        }
        self.steps += 1;

        let a = y.abs();
        let au = u.abs();
        if au > self.max_abs_u {
            self.max_abs_u = au;
        }
        if !(y.is_finite() && u.is_finite()) && self.first_non_finite.is_none() {
            self.first_non_finite = Some(t);
        }
        // The windows are adjacent: [disturbance, fault) and [fault, end).
        if guarded_t >= self.fault.start {
            self.fault.observe(guarded_t, t, a);
        } else {
            self.disturbance.observe(guarded_t, t, a);
        }

        if fault_detected != self.last_flag {
            self.last_flag = fault_detected;
            if fault_detected {
                self.detection_count += 1;
                if self.detection_time.is_none() {
                    self.detection_time = Some(decided_at);
                    self.detection_guarded_t = decided_at + half;
                }
            }
        }

        if guarded_t >= self.env_next {
            self.record_envelope(guarded_t, mid_t, au);
        }
        if u < self.u_run_min {
            self.u_run_min = u;
        }
        if u > self.u_run_max {
            self.u_run_max = u;
        }
        if guarded_t >= self.trace_next {
            self.record_trace(guarded_t, mid_t, y, u);
        }
        self.prev_y = y;
        self.prev_u = u;
    }

    /// Takes every envelope sample due by `guarded_t` (several when a step spans them).
    #[inline(never)]
    fn record_envelope(&mut self, guarded_t: f64, mid_t: f64, au: f64) {
        while guarded_t >= self.env_next {
            let v = if self.env_next < mid_t {
                self.prev_u.abs()
            } else {
                au
            };
            if let Some(slot) = self.env.get_mut(self.env_k) {
                *slot = v;
            }
            self.env_k += 1;
            self.env_next = if self.env_k < self.env.len() {
                self.env_k as f64 * self.env_interval
            } else {
                f64::NAN
            };
        }
    }

    /// Takes every trace sample due by `guarded_t`.
    #[inline(never)]
    fn record_trace(&mut self, guarded_t: f64, mid_t: f64, y: f64, u: f64) {
        while guarded_t >= self.trace_next {
            let (yv, uv) = if self.trace_next < mid_t {
                (self.prev_y, self.prev_u)
            } else {
                (y, u)
            };
            let k = self.trace_k;
            if let (Some(ys), Some(us), Some(lo), Some(hi)) = (
                self.y_trace.get_mut(k),
                self.u_trace.get_mut(k),
                self.u_bin_min.get_mut(k),
                self.u_bin_max.get_mut(k),
            ) {
                *ys = yv as f32;
                *us = uv as f32;
                // Several samples in one step share that step's extremes.
                *lo = self.u_run_min.min(uv) as f32;
                *hi = self.u_run_max.max(uv) as f32;
            }
            self.trace_k += 1;
            self.trace_next = if self.trace_k < self.y_trace.len() {
                self.trace_k as f64 * self.trace_interval
            } else {
                f64::NAN
            };
        }
        self.u_run_min = f64::INFINITY;
        self.u_run_max = f64::NEG_INFINITY;
    }

    pub fn finish(self) -> RunResult {
        let complete = !self.env.is_empty()
            && self.env_k >= self.env.len()
            && self.trace_k >= self.y_trace.len();
        let false_detection = self.detection_guarded_t < self.fault_time;
        let pointwise_violation = self.pointwise_violation();
        let (min_step, max_step) = if self.steps >= 2 {
            (self.min_step, self.max_step)
        } else {
            (f64::NAN, f64::NAN)
        };
        RunResult {
            peak_y_after_disturbance: self.disturbance.peak,
            settle_after_disturbance: self.disturbance.settle_time(),
            peak_y_after_fault: self.fault.peak,
            settle_after_fault: self.fault.settle_time(),
            detection_time: self.detection_time,
            false_detection,
            detection_count: self.detection_count,
            detected_at_end: self.last_flag,
            max_abs_u: self.max_abs_u,
            first_non_finite: self.first_non_finite,
            pointwise_violation,
            steps: self.steps,
            last_time: self.prev_t,
            min_step,
            max_step,
            complete,
            u_envelope_samples: self.env,
            y_trace: self.y_trace,
            u_trace: self.u_trace,
            u_trace_min: self.u_bin_min,
            u_trace_max: self.u_bin_max,
        }
    }

    fn pointwise_violation(&self) -> Option<f64> {
        let allowance = POINTWISE_ALLOWANCE * self.amplitude;
        self.y_trace
            .iter()
            .take(self.trace_k)
            .enumerate()
            .map(|(k, &y)| (k as f64 * self.trace_interval, f64::from(y)))
            .filter(|&(t, _)| t >= self.disturbance_time && t < self.fault_time)
            .find(|&(t, y)| {
                let tol =
                    self.amplitude * (-self.tolerance_pole * (t - self.disturbance_time)).exp();
                y.abs() > tol + allowance || y.is_nan()
            })
            .map(|(t, _)| t)
    }
}
