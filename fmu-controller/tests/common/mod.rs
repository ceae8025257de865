//! Shared test fixtures: initializing the model, and an in-test beam simulation
//! (beam's Eq. (5) realized by lti, exact zero-order hold) to close the loop.
#![allow(dead_code)]

use beam::{paper, BeamParams};
use fmu_controller::{SchedulingQft, Vr, VARIABLES};
use fmu_export::{Context, LogCategory, Model, Values};
use lti::SisoStepper;

/// The paper's communication step (docs/reading.md#step).
pub const H: f64 = paper::COMMUNICATION_STEP;
/// The paper's simulated time.
pub const T_END: f64 = paper::STOP_TIME;
/// Settling band: 5% of the disturbance step (docs/reading.md#tolerance).
pub const BAND: f64 = paper::SETTLE_BAND;

fn quiet(_: LogCategory, _: &str) {}

/// Start values with some slots changed.
pub fn values_with(overrides: &[(Vr, f64)]) -> Values {
    let mut v = Values::start(VARIABLES);
    for &(vr, x) in overrides {
        v.set(vr as u32, x);
    }
    v
}

/// An initialized model, or the initialization error.
pub fn init_with(
    overrides: &[(Vr, f64)],
    stop_time: Option<f64>,
    resource_dir: Option<std::path::PathBuf>,
) -> Result<(SchedulingQft, Values), String> {
    let mut values = values_with(overrides);
    let mut model = SchedulingQft::new();
    let ctx = Context {
        resource_dir,
        start_time: 0.0,
        stop_time,
        log: &quiet,
    };
    model.initialize(&mut values, &ctx)?;
    Ok((model, values))
}

/// Fault on actuator and sensor, `ka = ks`, as in section 5.3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    None,
    /// 0.5 from t = 5 s on.
    Fixed,
    /// 0.6 at t = 5 s falling linearly to 0.5 at t = 6 s, 0.5 after.
    Ramp,
}

impl Fault {
    pub fn gain(self, t: f64) -> f64 {
        match self {
            _ if t < 5.0 => 1.0,
            Fault::None => 1.0,
            Fault::Fixed => 0.5,
            Fault::Ramp if t < 6.0 => 0.6 - 0.1 * (t - 5.0),
            Fault::Ramp => 0.5,
        }
    }
}

/// The beam of Eq. (5), exact ZOH at step `h`.
pub struct Beam {
    stepper: SisoStepper,
    x: Vec<f64>,
}

impl Beam {
    pub fn new(p: &BeamParams, h: f64) -> Self {
        let ss = p.transfer_function().realize().unwrap();
        let stepper = SisoStepper::new(&ss.discretize(h).unwrap()).unwrap();
        let n = stepper.order();
        Beam {
            stepper,
            x: vec![0.0; n],
        }
    }
    pub fn output(&self) -> f64 {
        self.stepper.output(&self.x, 0.0)
    }
    pub fn step(&mut self, u: f64) {
        self.stepper.step(&mut self.x, u);
    }
}

/// One co-simulation run, sampled at every communication point.
#[derive(Clone, Debug, Default)]
pub struct Run {
    pub t: Vec<f64>,
    /// True tip displacement (disturbance included).
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub active: Vec<i32>,
    pub detected: Vec<bool>,
    pub threshold: Vec<f64>,
    pub residual: Vec<f64>,
    pub detection_time: f64,
}

/// The paper's output disturbance at the point `t`: 0.1 from 0.5 s on.
pub fn disturbance(t: f64) -> f64 {
    if t >= paper::DISTURBANCE_TIME - 1e-9 {
        paper::DISTURBANCE_AMPLITUDE
    } else {
        0.0
    }
}

/// Closes the loop between `model` and the beam `plant` for the paper's scenario:
/// output disturbance 0.1 from t = 0.5 s, `fault` on actuator and sensor. At each
/// communication point the controller's input is set to `ym = ks y`, its outputs
/// refreshed (as the FMI layer does before a read), then both advance by `h`.
pub fn simulate(
    model: &mut SchedulingQft,
    values: &mut Values,
    plant: &BeamParams,
    fault: Fault,
    h: f64,
    t_end: f64,
) -> Run {
    let mut beam = Beam::new(plant, h);
    let steps = (t_end / h).round() as usize;
    let mut run = Run::default();
    for k in 0..steps {
        let t = k as f64 * h;
        let y = beam.output() + disturbance(t);
        let f = fault.gain(t);
        values.set(Vr::Ym as u32, f * y);
        model.update_outputs(values, t);
        let u = values.real(Vr::U as u32);
        run.t.push(t);
        run.y.push(y);
        run.u.push(u);
        run.active.push(values.integer(Vr::ActiveController as u32));
        run.detected.push(values.boolean(Vr::FaultDetected as u32));
        run.threshold.push(values.real(Vr::Threshold as u32));
        run.residual.push(values.real(Vr::Residual as u32));
        beam.step(f * u);
        model.do_step(values, t, h).unwrap();
    }
    run.detection_time = values.real(Vr::DetectionTime as u32);
    run
}

/// Time after `from` at which |y| enters the band for good (until `until`), or
/// `None` if it is still outside just before `until`.
pub fn settling_time(run: &Run, from: f64, until: f64) -> Option<f64> {
    let mut last_outside = None;
    for (&t, &y) in run.t.iter().zip(&run.y) {
        if t >= from && t < until && y.abs() > BAND {
            last_outside = Some(t);
        }
    }
    let end = run
        .t
        .iter()
        .rev()
        .find(|&&t| t < until)
        .copied()
        .unwrap_or(from);
    match last_outside {
        None => Some(0.0),
        Some(t) if t >= end => None,
        Some(t) => Some(t - from),
    }
}

/// Peak |y| over [from, until).
pub fn peak(run: &Run, from: f64, until: f64) -> f64 {
    run.t
        .iter()
        .zip(&run.y)
        .filter(|(&t, _)| t >= from && t < until)
        .fold(0.0f64, |a, (_, y)| a.max(y.abs()))
}

/// First communication point at which the Gf is active, if any.
pub fn first_switch(run: &Run) -> Option<f64> {
    run.t
        .iter()
        .zip(&run.active)
        .find(|(_, &a)| a == 1)
        .map(|(&t, _)| t)
}
