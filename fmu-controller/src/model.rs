//! The SchedulingQFT model: G and Gf sharing one realization with the scheduled
//! gain on its input, the detector of Eq. (3), and the FMU hooks.

use std::sync::Arc;
use std::time::Instant;

use fmu_export::{Context, LogCategory, Model, ModelInfo, Values};
use lti::{Complex64, StateSpace, ZohCache};
use nalgebra::DMatrix;

use crate::bank::{Bank, BankEval, Disturbance, EstimateRule};
use crate::detector::Detector;
use crate::envelope::{estimated_work, Envelope, Sampling, WORK_BUDGET};
use crate::filter::{Clock, LowPass};
use crate::params::{DetectorKind, Mode, Params, ThresholdSource};
use crate::threshold::{Table, Threshold, YMax, TABLE_FILE};
use crate::vars::{Vr, INFO};

/// The controller dynamics with unit gain: `x' = A x + B w`, `u = C x + D w`, where
/// `w = g e` carries the scheduled gain `g`. A switch changes only `g`; with the
/// integrator `D = 0`, so `u` stays continuous (bumpless).
#[derive(Clone, Debug)]
struct Dynamics {
    cache: ZohCache,
    c: Vec<f64>,
    d: f64,
    x: Vec<f64>,
    /// Index of the integrator's state (it comes first in the cascade).
    integrator: Option<usize>,
}

/// The unit-gain controller `[1/s] · zeros / poles` as a cascade whose first state,
/// when there is an integrator, is the integral of the input: the anti-windup acts
/// on it. Its DC contribution to `u` is exactly that state, since every quadratic
/// term is 1 at `s = 0`.
fn unit_realization(params: &Params) -> Result<(StateSpace, Option<usize>), String> {
    let shape = params.unit_controller().with_s_power(0);
    let rest = shape
        .realize()
        .map_err(|e| format!("controller parameters: {e}"))?;
    if !params.integrator {
        return Ok((rest, None));
    }
    let one = |x: f64| DMatrix::from_element(1, 1, x);
    let integrator = StateSpace::new(one(0.0), one(1.0), one(1.0), one(0.0))
        .map_err(|e| format!("controller integrator: {e}"))?;
    let ss = integrator
        .try_series(&rest)
        .map_err(|e| format!("controller realization: {e}"))?;
    Ok((ss, Some(0)))
}

impl Dynamics {
    fn new(params: &Params) -> Result<Self, String> {
        let (ss, integrator) = unit_realization(params)?;
        let c = ss.c.iter().copied().collect();
        let d = ss.d[(0, 0)];
        let n = ss.order();
        let cache = ZohCache::new(ss).map_err(|e| format!("controller realization: {e}"))?;
        Ok(Dynamics {
            cache,
            c,
            d,
            x: vec![0.0; n],
            integrator,
        })
    }

    /// `C x + D w`; with `D = 0` exactly `C x`, whatever `w` (no `-0.0` from
    /// `0 · w`), so the value written at the step and the one `update_outputs`
    /// writes agree to the bit.
    #[inline]
    fn output(&self, w: f64) -> f64 {
        let feedthrough = if self.state_only_output() {
            0.0
        } else {
            self.d * w
        };
        lti::affine(&self.c, &self.x, feedthrough)
    }

    /// Whether `u` depends on the state alone (`D = 0`, as with the integrator):
    /// then it is known at the end of a step, before the next `ym` is set.
    fn state_only_output(&self) -> bool {
        self.d == 0.0
    }

    /// One step with `w` held. With a limit, conditional integration: the
    /// integrator does not integrate over a step that starts with its state (its DC
    /// contribution to `u`) at or beyond the limit and `w` pushing further out, so
    /// it never winds up past what the actuator can deliver. Below the limit the
    /// step is the unlimited one, to the bit. Returns `C x` at the new state:
    /// `u` there when [`Dynamics::state_only_output`], as [`Dynamics::output`]
    /// gives it (the same sum).
    fn step(&mut self, h: f64, w: f64, u_max: Option<f64>) -> Result<f64, String> {
        let stepper = self
            .cache
            .stepper(h)
            .map_err(|e| format!("communication step {h}: {e}"))?;
        let frozen = match (u_max, self.integrator.and_then(|i| self.x.get(i).copied())) {
            (Some(m), Some(xi)) => xi.abs() >= m && w * xi > 0.0,
            _ => false,
        };
        // w enters the cascade only through the integrator, so holding it at 0
        // freezes exactly the integrator.
        Ok(stepper.step_then_state_output(&mut self.x, if frozen { 0.0 } else { w }))
    }
}

/// A decision of the detector: what its outputs report.
#[derive(Clone, Copy, Debug)]
struct Decision {
    residual: f64,
    threshold: f64,
    detector: Detector,
    /// Whether Gf runs.
    faulty: bool,
}

/// One evaluation of the detector and the scheduled gain at a communication point.
#[derive(Clone, Copy, Debug)]
struct Evaluation {
    /// `ym` through the residual filter, committed at `fmi2DoStep`.
    filtered: f64,
    decision: Decision,
    /// Controller input `g e`.
    w: f64,
    /// The model bank's evaluation, with `detector = bank`.
    bank: Option<BankEval>,
}

#[derive(Clone, Debug)]
struct Ready {
    params: Params,
    dynamics: Dynamics,
    threshold: Threshold,
    detector: Detector,
    filter: LowPass,
    clock: Clock,
    /// With `detector = bank`: the detector that decides.
    bank: Option<Bank>,
    /// The longest communication step the threshold holds for: the period of
    /// the sampled loop a computed y_max envelope describes.
    longest_step: Option<f64>,
}

/// Relative slack on [`Ready::longest_step`]: rounding of the importer's step.
const STEP_SLACK: f64 = 1e-9;

impl Ready {
    /// Refuses a decision at `time` after a step longer than the envelope's
    /// sampling period: the loop sampled that coarsely is not the one y_max
    /// bounds (at 1e-3 s against an envelope of 1e-4 s: a false detection and a
    /// sustained oscillation). Shorter steps come closer to the continuous loop,
    /// which the sampled envelope bounds; a last long step decides nothing.
    #[inline]
    fn check_step(&self, time: f64) -> Result<(), String> {
        match (self.longest_step, self.clock.step()) {
            (Some(period), Some(h)) if h > period * (1.0 + STEP_SLACK) => Err(format!(
                "communication step {h} s (the step to {time} s) is longer than \
                 envelope_sampling = {period} s: the y_max envelope bounds the fault-free \
                 loop sampled every {period} s, and a loop sampled more coarsely can exceed \
                 it without a fault; step the loop at most every envelope_sampling, or set \
                 envelope_sampling to the communication step"
            )),
            _ => Ok(()),
        }
    }

    /// [`Ready::evaluate`] at the point `t` names (see [`Clock::point`]).
    fn evaluate_at(&self, values: &Values, t: f64) -> Evaluation {
        let ym = values.real(Vr::Ym as u32);
        let r = values.real(Vr::R as u32);
        let (t, dt) = self.clock.point(t);
        self.evaluate(ym, r, t, dt)
    }

    /// The evaluation at the point `t`, `dt` after the committed one. `ym` and
    /// `r` are finite: fmu-export refuses a non-finite input, whether set or in
    /// a deserialized state.
    fn evaluate(&self, ym: f64, r: f64, t: f64, dt: f64) -> Evaluation {
        let filtered = self.filter.at(dt, ym);
        let (mut residual, mut threshold) = (filtered.abs(), self.threshold.at(t));
        let bank = self
            .bank
            .as_ref()
            .map(|b| (b.evaluate(ym, t, self.filter.weight(dt)), b.floor));
        // The bank's comparison is reported when it detects (Eq. (3)'s otherwise).
        if let Some((e, floor)) = bank {
            if e.residual > floor {
                (residual, threshold) = (e.residual, floor);
            }
        }
        let bank = bank.map(|(e, _)| e);
        let p = &self.params;
        let detector = self
            .detector
            .next(p.latch_mode, p.dwell_time, t, residual > threshold);
        let faulty = self.faulty(&detector);
        let g = if faulty {
            p.gain_faulty
        } else {
            p.gain_nominal
        };
        Evaluation {
            filtered,
            decision: Decision {
                residual,
                threshold,
                detector,
                faulty,
            },
            w: g * (r - ym),
            bank,
        }
    }

    /// Whether Gf runs with the detector in state `detector`.
    fn faulty(&self, detector: &Detector) -> bool {
        match self.params.mode {
            Mode::FaultFree => false,
            Mode::Passive => true,
            Mode::Scheduling => detector.detected,
        }
    }

    /// What the outputs report before the first step: no decision yet, the
    /// filter at rest and the threshold at the start time.
    fn at_rest(&self, start: f64) -> Decision {
        Decision {
            residual: self.filter.saved().abs(),
            threshold: self.threshold.at(start),
            detector: self.detector,
            faulty: self.faulty(&self.detector),
        }
    }

    fn limit(&self, u: f64) -> f64 {
        match self.params.u_max {
            Some(m) => u.clamp(-m, m),
            None => u,
        }
    }

    /// Writes `u`, limited, from the state and `w` (`w` unused when
    /// [`Dynamics::state_only_output`]).
    #[inline]
    fn write_control(&self, values: &mut Values, w: f64) {
        values.set(Vr::U as u32, self.limit(self.dynamics.output(w)));
    }

    /// Writes the detector's outputs: the decision `d` the controller committed
    /// and acts on ([`DECISION_OUTPUTS`]).
    #[inline]
    fn write_decision(values: &mut Values, d: &Decision) {
        // One length check up front lets the compiler drop the one per access.
        if values.0.len() != crate::vars::VARIABLES.len() {
            return;
        }
        values.set_boolean(Vr::FaultDetected as u32, d.detector.detected);
        values.set_integer(Vr::ActiveController as u32, i32::from(d.faulty));
        values.set(Vr::Threshold as u32, d.threshold);
        values.set(Vr::Residual as u32, d.residual);
        values.set(
            Vr::DetectionTime as u32,
            d.detector.first_detection.unwrap_or(-1.0),
        );
    }
}

/// The detector's outputs. Each reports the decision of the last `fmi2DoStep`
/// (the one the controller acted on over that step), never an evaluation of
/// the inputs set since: between a step and the next `ym` an importer would
/// otherwise read the previous `ym` judged at the new time, a detection the
/// controller never makes. So none depends on an input.
pub const DECISION_OUTPUTS: [u32; 8] = [
    Vr::FaultDetected as u32,
    Vr::ActiveController as u32,
    Vr::Threshold as u32,
    Vr::Residual as u32,
    Vr::DetectionTime as u32,
    Vr::LoopGainEstimate as u32,
    Vr::LoopGainValid as u32,
    Vr::SensorGainEstimate as u32,
];

/// The SchedulingQFT FMU model.
#[derive(Clone, Debug, Default)]
pub struct SchedulingQft {
    ready: Option<Ready>,
}

/// Number of grid intervals covering `horizon` after the disturbance.
fn grid_intervals(horizon: f64, step: f64) -> Result<usize, String> {
    let m = (horizon.max(0.0) / step).ceil() + 1.0;
    if m.is_finite() && m < crate::envelope::MAX_POINTS as f64 {
        Ok(m as usize)
    } else {
        Err(format!(
            "parameter envelope_step = {step}: {m} grid points over {horizon} s exceed \
             {} points",
            crate::envelope::MAX_POINTS
        ))
    }
}

/// Refuses an envelope whose [`estimated_work`] exceeds [`WORK_BUDGET`], naming
/// the parameters that set its size.
fn check_budget(
    params: &Params,
    ctx: &Context,
    controller: &StateSpace,
    sampling: Sampling,
    points: f64,
) -> Result<(), String> {
    let plants = params.plant_set.vertices().len() + params.n_random;
    let plant_order = params
        .plant_set
        .nominal()
        .transfer_function()
        .realize()
        .map_or(0, |p| p.order());
    let order = plant_order + controller.order();
    let substeps = match sampling {
        Sampling::Sampled { period } => (params.envelope_step / period).round().max(1.0),
        Sampling::Continuous => 0.0,
    };
    let work = estimated_work(plants, order, substeps, points);
    if work <= WORK_BUDGET {
        return Ok(());
    }
    let horizon = match ctx.stop_time {
        Some(stop) => format!(
            "the stop time {stop} - disturbance_time = {}",
            params.disturbance_time
        ),
        None => format!("envelope_horizon = {}", params.envelope_horizon),
    };
    Err(format!(
        "parameters n_random = {}, envelope_step = {}, envelope_sampling = {} and {horizon}: \
         the y_max envelope over {} plants ({} vertices + n_random) of closed-loop order \
         {order}, {points} grid points and {substeps} communication steps per grid step \
         would cost an estimated {work:.3e} operations, over the initialization budget of \
         {WORK_BUDGET:.3e} (about 1 s): use fewer random plants, a larger envelope_step \
         (fewer points), a shorter horizon, or an envelope_step closer to envelope_sampling \
         (fewer steps per grid step)",
        params.n_random,
        params.envelope_step,
        params.envelope_sampling,
        plants,
        plants - params.n_random,
    ))
}

fn build_threshold(params: &Params, ctx: &Context) -> Result<Threshold, String> {
    let y_max = match params.threshold_source {
        ThresholdSource::Tabulated => {
            let dir = ctx.resource_dir.as_ref().ok_or_else(|| {
                format!(
                    "parameter threshold_source = tabulated: the importer gave no resources \
                     folder, so resources/{TABLE_FILE} cannot be read"
                )
            })?;
            let table = Table::load(&dir.join(TABLE_FILE))
                .map_err(|e| format!("parameter threshold_source = tabulated: {e}"))?;
            YMax::Tabulated(Arc::new(table))
        }
        ThresholdSource::Computed if params.margin == 0.0 => YMax::None,
        ThresholdSource::Computed => {
            let started = Instant::now();
            let horizon = match ctx.stop_time {
                Some(stop) => stop - params.disturbance_time,
                None => params.envelope_horizon,
            };
            let sampling = if params.envelope_sampling > 0.0 {
                Sampling::Sampled {
                    period: params.envelope_sampling,
                }
            } else {
                Sampling::Continuous
            };
            let grid = match sampling {
                Sampling::Sampled { period } => Envelope::grid_step(params.envelope_step, period),
                Sampling::Continuous => params.envelope_step,
            };
            let controller = nominal_controller(params)?;
            let points = (horizon.max(0.0) / grid).ceil() + 2.0;
            check_budget(params, ctx, &controller, sampling, points)?;
            let m = grid_intervals(horizon, grid)?;
            let mut plants = params.plant_set.vertices();
            plants.extend(params.plant_set.sample(params.seed, params.n_random));
            let env = Envelope::compute_shared(
                &plants,
                &controller,
                sampling,
                params.envelope_step,
                m,
                params.envelope_window,
            )?;
            (ctx.log)(
                LogCategory::Events,
                &format!(
                    "y_max envelope: {} plants ({} vertices + {} random, seed {}), loop {}, {} \
                     points of {} s covering {} s after the disturbance, computed in {:.1} ms",
                    env.plants(),
                    plants.len() - params.n_random,
                    params.n_random,
                    params.seed,
                    match sampling {
                        Sampling::Sampled { period } => format!("sampled every {period} s"),
                        Sampling::Continuous => "continuous".to_owned(),
                    },
                    env.samples().len(),
                    env.step(),
                    env.horizon(),
                    started.elapsed().as_secs_f64() * 1e3
                ),
            );
            YMax::Computed(env)
        }
    };
    Ok(Threshold::new(
        params.disturbance_amplitude.abs(),
        params.disturbance_time,
        params.bd_pole,
        params.margin,
        params.floor,
        y_max,
    ))
}

/// G as one system (gain included), realized the same way as the running controller.
fn nominal_controller(params: &Params) -> Result<StateSpace, String> {
    Ok(unit_realization(params)?
        .0
        .scaled_input(params.gain_nominal))
}

/// Values of the FMU state beyond the controller's states: the detector's
/// three, the committed time and step, and the residual filter's value.
pub const STATE_EXTRA: usize = 6;

const NOT_INITIALIZED: &str = "the model is not initialized (fmi2ExitInitializationMode failed \
                               or was not called)";

impl SchedulingQft {
    /// The checked parameters, once initialized.
    pub fn params(&self) -> Option<&Params> {
        self.ready.as_ref().map(|r| &r.params)
    }

    /// The threshold of Eq. (3) at time `t`, once initialized.
    pub fn threshold_at(&self, t: f64) -> Option<f64> {
        self.ready.as_ref().map(|r| r.threshold.at(t))
    }

    /// The y_max term at time `t` (margin not applied), once initialized.
    pub fn y_max_at(&self, t: f64) -> Option<f64> {
        self.ready.as_ref().map(|r| r.threshold.y_max(t))
    }

    /// The computed envelope, when `threshold_source = computed` and `margin > 0`.
    pub fn envelope(&self) -> Option<&Envelope> {
        match self.ready.as_ref().map(|r| &r.threshold.y_max) {
            Some(YMax::Computed(env)) => Some(env),
            _ => None,
        }
    }

    /// Frequency response at `w` rad/s of the running realization with the gain of
    /// G (`faulty = false`) or Gf (`faulty = true`), once initialized.
    pub fn controller_response(&self, w: f64, faulty: bool) -> Option<Complex64> {
        self.ready.as_ref().map(|r| {
            let g = if faulty {
                r.params.gain_faulty
            } else {
                r.params.gain_nominal
            };
            r.dynamics.cache.continuous().freq_response_siso(w) * g
        })
    }

    /// The controller state, once initialized.
    pub fn controller_state(&self) -> Option<&[f64]> {
        self.ready.as_ref().map(|r| r.dynamics.x.as_slice())
    }
}

impl Model for SchedulingQft {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    const DEFERS_STEP_OUTPUTS: bool = true;

    fn new() -> Self {
        SchedulingQft { ready: None }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), String> {
        let params = Params::read(values)?;
        let dynamics = Dynamics::new(&params)?;
        let threshold = build_threshold(&params, ctx)?;
        let filter = LowPass::new(params.residual_filter);
        let bank = match params.detector {
            DetectorKind::Envelope => None,
            DetectorKind::Bank => Some(Bank::new(
                &params.plant_set,
                Disturbance {
                    amplitude: params.disturbance_amplitude,
                    time: params.disturbance_time,
                },
                (params.bank_margin, params.bank_margin_growth),
                params.bank_floor,
                params.disturbance_time + params.bank_horizon,
                EstimateRule {
                    memory: params.estimate_memory,
                    tolerance: params.estimate_tolerance,
                    window: params.estimate_window,
                },
            )?),
        };
        let longest_step = match threshold.y_max {
            YMax::Computed(_) if params.envelope_sampling > 0.0 => Some(params.envelope_sampling),
            _ => None,
        };
        let ready = Ready {
            longest_step,
            params,
            dynamics,
            threshold,
            detector: Detector::new(),
            filter,
            clock: Clock::new(ctx.start_time),
            bank,
        };
        let ev = ready.evaluate_at(values, ctx.start_time);
        ready.write_control(values, ev.w);
        Ready::write_decision(values, &ready.at_rest(ctx.start_time));
        self.ready = Some(ready);
        Ok(())
    }

    fn do_step(&mut self, values: &mut Values, time: f64, step: f64) -> Result<(), String> {
        let ready = self.ready.as_mut().ok_or(NOT_INITIALIZED)?;
        ready.check_step(time)?;
        let ev = ready.evaluate_at(values, time);
        ready.detector = ev.decision.detector;
        ready.filter.commit(ev.filtered);
        // The importer's time, not the snapped one: snapped points would drift
        // from the importer's by a rounding error per step.
        ready.clock.commit(time, step);
        Ready::write_decision(values, &ev.decision);
        if let Some(be) = ev.bank.as_ref() {
            // The u the plant holds over this step: the one written at the last.
            let applied = ready.limit(ready.dynamics.output(ev.w));
            let detector = ev.decision.detector;
            let Some(bank) = ready.bank.as_mut() else {
                return Err(NOT_INITIALIZED.to_owned());
            };
            let estimate = bank
                .commit(be, detector.detected, step, applied)?
                .filter(|_| detector.detected);
            let valid = estimate.is_some_and(|e| e.valid);
            let (loop_gain, sensor_gain) =
                estimate.map_or((1.0, 1.0), |g| (g.loop_gain, g.sensor_gain));
            values.set(Vr::LoopGainEstimate as u32, loop_gain);
            values.set(Vr::SensorGainEstimate as u32, sensor_gain);
            values.set_boolean(Vr::LoopGainValid as u32, valid);
        }
        // u is left to `update_outputs` (DEFERS_STEP_OUTPUTS) when it has
        // feedthrough: the importer sets the new ym before reading it. Otherwise
        // it is written here and every output is current (`output_is_current`).
        let state_output = ready.dynamics.step(step, ev.w, ready.params.u_max)?;
        if ready.dynamics.state_only_output() {
            values.set(Vr::U as u32, ready.limit(state_output));
        }
        Ok(())
    }

    /// The decision outputs; u has feedthrough when `integrator = false`, so it
    /// is declared as depending on the inputs.
    const OUTPUTS_WITHOUT_FEEDTHROUGH: &'static [u32] = &DECISION_OUTPUTS;

    /// The decision outputs ([`DECISION_OUTPUTS`]: every output but u), and u
    /// when it depends on the state alone.
    #[inline(always)]
    fn output_is_current(&self, vr: u32) -> bool {
        vr != Vr::U as u32
            || self
                .ready
                .as_ref()
                .is_some_and(|r| r.dynamics.state_only_output())
    }

    /// u, when it has feedthrough (the other outputs are written at the step).
    fn update_outputs(&mut self, values: &mut Values, time: f64) {
        if let Some(ready) = &self.ready {
            if !ready.dynamics.state_only_output() {
                let ev = ready.evaluate_at(values, time);
                ready.write_control(values, ev.w);
            }
        }
    }

    fn save_state(&self) -> Vec<f64> {
        match &self.ready {
            Some(r) => {
                let mut s = r.dynamics.x.clone();
                s.push(f64::from(u8::from(r.detector.detected)));
                s.push(r.detector.first_detection.unwrap_or(f64::NAN));
                s.push(r.detector.below_since.unwrap_or(f64::NAN));
                s.extend(r.clock.saved());
                s.push(r.filter.saved());
                if let Some(b) = &r.bank {
                    b.save(&mut s);
                }
                s
            }
            None => Vec::new(),
        }
    }

    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        let ready = match self.ready.as_mut() {
            Some(r) => r,
            None if state.is_empty() => return Ok(()),
            None => return Err(NOT_INITIALIZED.to_owned()),
        };
        let n = ready.dynamics.x.len();
        let bank_len = ready.bank.as_ref().map_or(0, Bank::saved_len);
        if state.len() != n + STATE_EXTRA + bank_len {
            return Err(format!(
                "FMU state has {} values, expected {} ({n} controller states + 3 detector \
                 values + the committed time and step + the residual filter's value + \
                 {bank_len} of the model bank)",
                state.len(),
                n + STATE_EXTRA + bank_len
            ));
        }
        if state[..n].iter().any(|x| !x.is_finite()) {
            return Err("FMU state: a controller state is not finite".to_owned());
        }
        let opt = |v: f64| (!v.is_nan()).then_some(v);
        let clock = Clock::restore([state[n + 3], state[n + 4]])?;
        ready.filter.restore(state[n + 5])?;
        if let Some(b) = ready.bank.as_mut() {
            b.restore(&state[n + STATE_EXTRA..])?;
        }
        ready.clock = clock;
        ready.dynamics.x.copy_from_slice(&state[..n]);
        ready.detector = Detector {
            detected: state[n] != 0.0,
            first_detection: opt(state[n + 1]),
            below_since: opt(state[n + 2]),
        };
        Ok(())
    }
}
