//! The `PiezoBeam` FMU: the piezo-actuated flexible cantilever beam of Eq. (5),
//! with multiplicative actuator and sensor faults and an output disturbance
//! (section 5.3 of the paper).
//!
//! Between communication points the inputs are held, and the beam is advanced
//! with its exact zero-order-hold discretization, so a result depends on the
//! step size only through the hold. Under Model Exchange the importer's solver
//! integrates the same realization; the disturbance step and the fault onset and
//! end are time events, and the ramp enters continuously.

use beam::{paper, BeamParams, BeamSet};
use fmu_export::{Context, DefaultExperiment, Kind, Model, ModelInfo, Values};
use lti::ZohCache;
use rand_chacha::rand_core::{Rng, SeedableRng};

const MM: Option<&str> = Some("mm");
const MM_PER_V: Option<&str> = Some("mm/V");
const RAD_S: Option<&str> = Some("rad/s");
const S: Option<&str> = Some("s");
const V: Option<&str> = Some("V");
const ZERO: Option<f64> = Some(0.0);

/// Items of the `FaultMode` enumeration (values 1, 2, 3).
pub const FAULT_MODES: &[(&str, &str)] = &[
    ("none", "No fault: ka = ks = 1"),
    (
        "fixed",
        "ka = ka_start, ks = ks_start from fault_start on (paper case i)",
    ),
    (
        "ramp",
        "Linear from (ka_start, ks_start) at fault_start to (ka_end, ks_end) at fault_end, then held (paper case ii)",
    ),
];

/// `fault_mode` values.
pub mod fault_mode {
    pub const NONE: i32 = 1;
    pub const FIXED: i32 = 2;
    pub const RAMP: i32 = 3;
}

/// The centre of the paper's plant set: the beam's start values.
const NOMINAL: BeamParams = BeamSet::paper().nominal();

// The variable table: the one place a variable of this FMU is declared.
fmu_export::variables! {
    K => "k", Parameter, Fixed, Kind::real_in(NOMINAL.k, MM_PER_V, beam::GAIN_RANGE.0, beam::GAIN_RANGE.1),
        "Static gain of Eq. (5) (paper: [0.2, 0.8])";
    W1 => "w1", Parameter, Fixed, Kind::real_in(NOMINAL.w1, RAD_S, beam::FREQUENCY_RANGE.0, beam::FREQUENCY_RANGE.1),
        "First mode frequency (paper: [30, 36])";
    W2 => "w2", Parameter, Fixed, Kind::real_in(NOMINAL.w2, RAD_S, beam::FREQUENCY_RANGE.0, beam::FREQUENCY_RANGE.1),
        "Second mode frequency (paper: [121.6, 122.7])";
    W3 => "w3", Parameter, Fixed, Kind::real_in(NOMINAL.w3, RAD_S, beam::FREQUENCY_RANGE.0, beam::FREQUENCY_RANGE.1),
        "Zero pair frequency (paper: [71.5, 80])";
    Z1 => "z1", Parameter, Fixed, Kind::real_in(NOMINAL.z1, None, beam::DAMPING_RANGE.0, beam::DAMPING_RANGE.1),
        "First mode damping ratio (paper: [0.03, 0.044])";
    Z2 => "z2", Parameter, Fixed, Kind::real_in(NOMINAL.z2, None, beam::DAMPING_RANGE.0, beam::DAMPING_RANGE.1),
        "Second mode damping ratio (paper: [0.09, 0.11])";
    Z3 => "z3", Parameter, Fixed, Kind::real_in(NOMINAL.z3, None, beam::DAMPING_RANGE.0, beam::DAMPING_RANGE.1),
        "Zero pair damping ratio (paper: [0.05, 0.059])";
    DisturbanceAmplitude => "disturbance_amplitude", Parameter, Fixed, Kind::real(paper::DISTURBANCE_AMPLITUDE, MM, None),
        "Built-in output disturbance step added to y";
    DisturbanceTime => "disturbance_time", Parameter, Fixed, Kind::real(paper::DISTURBANCE_TIME, S, None),
        "Time of the built-in disturbance step";
    FaultMode => "fault_mode", Parameter, Fixed,
        Kind::Enumeration { type_name: "FaultMode", items: FAULT_MODES, start: fault_mode::FIXED },
        "Built-in fault schedule";
    FaultStart => "fault_start", Parameter, Fixed, Kind::real(paper::FAULT_TIME, S, None),
        "Fault onset; jointly limited: before fault_end in ramp mode";
    FaultEnd => "fault_end", Parameter, Fixed, Kind::real(paper::FAULT_TIME + paper::FAULT_RAMP_DURATION, S, None),
        "End of the ramp (ramp mode); jointly limited: after fault_start in ramp mode";
    KaStart => "ka_start", Parameter, Fixed, Kind::real(paper::FAULT_GAIN, None, ZERO),
        "Actuator fault magnitude at onset";
    KaEnd => "ka_end", Parameter, Fixed, Kind::real(paper::FAULT_GAIN, None, ZERO),
        "Actuator fault magnitude at the end of the ramp";
    KsStart => "ks_start", Parameter, Fixed, Kind::real(paper::FAULT_GAIN, None, ZERO),
        "Sensor fault magnitude at onset";
    KsEnd => "ks_end", Parameter, Fixed, Kind::real(paper::FAULT_GAIN, None, ZERO),
        "Sensor fault magnitude at the end of the ramp";
    NoiseSigma => "noise_sigma", Parameter, Fixed, Kind::real(0.0, MM, ZERO),
        "Standard deviation of Gaussian sensor noise on ym (Co-Simulation only: Model Exchange refuses noise_sigma > 0 at initialization)";
    NoiseSeed => "noise_seed", Parameter, Fixed, Kind::Integer { start: 0, min: None, max: None },
        "Seed of the sensor noise; the noise at time t depends only on (seed, t)";
    U => "u", Input, Continuous, Kind::real(0.0, V, None),
        "Control voltage demanded of the actuator";
    D => "d", Input, Continuous, Kind::real(0.0, MM, None),
        "Additional output disturbance added to y";
    KaExt => "ka_ext", Input, Continuous, Kind::real(1.0, None, None),
        "Additional multiplicative actuator fault";
    KsExt => "ks_ext", Input, Continuous, Kind::real(1.0, None, None),
        "Additional multiplicative sensor fault";
    Y => "y", Output, Continuous, Kind::real(0.0, MM, None),
        "True tip displacement (beam + disturbances)";
    Ym => "ym", Output, Continuous, Kind::real(0.0, MM, None),
        "Measured tip displacement: ks * y + noise";
    Ka => "ka", Output, Continuous, Kind::real(1.0, None, None),
        "Effective actuator fault magnitude";
    Ks => "ks", Output, Continuous, Kind::real(1.0, None, None),
        "Effective sensor fault magnitude";
    UApplied => "u_applied", Output, Continuous, Kind::real(0.0, V, None),
        "Voltage the actuator delivers: ka * u";
    X1 => "x1", Local, Continuous, Kind::real(0.0, None, None),
        "Beam state 1 (of the realization y = c x of Eq. 5)";
    X2 => "x2", Local, Continuous, Kind::real(0.0, None, None),
        "Beam state 2";
    X3 => "x3", Local, Continuous, Kind::real(0.0, None, None),
        "Beam state 3";
    X4 => "x4", Local, Continuous, Kind::real(0.0, None, None),
        "Beam state 4";
    DerX1 => "der(x1)", Local, Continuous, Kind::real(0.0, None, None),
        "Derivative of x1";
    DerX2 => "der(x2)", Local, Continuous, Kind::real(0.0, None, None),
        "Derivative of x2";
    DerX3 => "der(x3)", Local, Continuous, Kind::real(0.0, None, None),
        "Derivative of x3";
    DerX4 => "der(x4)", Local, Continuous, Kind::real(0.0, None, None),
        "Derivative of x4";
}

/// Identity and variables of `PiezoBeam`.
pub static INFO: ModelInfo = ModelInfo {
    model_name: "PiezoBeam",
    model_identifier: "PiezoBeam",
    description: "Piezo-actuated flexible cantilever beam (Eq. 5) with actuator/sensor faults and output disturbance",
    author: "fault-tolerant vibration control project",
    version: env!("CARGO_PKG_VERSION"),
    variables: VARIABLES,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: paper::STOP_TIME,
        tolerance: 1e-6,
        step_size: paper::COMMUNICATION_STEP,
    },
    can_handle_variable_communication_step_size: true,
};

/// Events (disturbance step, fault onset) take effect at a communication point
/// within this relative tolerance of their time, so t = 0.5 reached as a sum of
/// steps still sees the step.
const EVENT_TOLERANCE: f64 = 1e-9;

/// The earliest communication point at which an event at `event` has been
/// reached; a parameter-only value, computed once at initialization.
fn reached_from(event: f64) -> f64 {
    event - EVENT_TOLERANCE * event.abs().max(1.0)
}

/// The validated scenario parameters, with what depends on them alone
/// precomputed so that evaluating the schedule is a few comparisons.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Schedule {
    disturbance_amplitude: f64,
    disturbance_time: f64,
    /// [`reached_from`] of the disturbance time.
    disturbance_from: f64,
    fault_mode: i32,
    fault_start: f64,
    /// `fault_end - fault_start`.
    fault_span: f64,
    /// [`reached_from`] of the fault start and end.
    fault_start_from: f64,
    fault_end_from: f64,
    ka: (f64, f64),
    ks: (f64, f64),
    noise_sigma: f64,
    noise_seed: u64,
}

impl Schedule {
    fn disturbance(&self, t: f64) -> f64 {
        if t >= self.disturbance_from {
            self.disturbance_amplitude
        } else {
            0.0
        }
    }

    /// Actuator and sensor fault magnitudes `(ka, ks)` at `t`: one pass over
    /// the schedule for both.
    #[inline]
    fn faults(&self, t: f64) -> (f64, f64) {
        let (ka, ks) = (self.ka, self.ks);
        match self.fault_mode {
            fault_mode::FIXED if t >= self.fault_start_from => (ka.0, ks.0),
            fault_mode::RAMP if t >= self.fault_end_from => (ka.1, ks.1),
            fault_mode::RAMP if t >= self.fault_start_from => {
                let s = ((t - self.fault_start) / self.fault_span).clamp(0.0, 1.0);
                (ka.0 + (ka.1 - ka.0) * s, ks.0 + (ks.1 - ks.0) * s)
            }
            _ => (1.0, 1.0),
        }
    }

    /// The first event (disturbance step, fault onset, end of the ramp) not
    /// yet reached at `t`.
    fn next_event(&self, t: f64) -> Option<f64> {
        let fault_start = matches!(self.fault_mode, fault_mode::FIXED | fault_mode::RAMP)
            .then_some((self.fault_start_from, self.fault_start));
        let fault_end = (self.fault_mode == fault_mode::RAMP)
            .then_some((self.fault_end_from, self.fault_start + self.fault_span));
        [
            Some((self.disturbance_from, self.disturbance_time)),
            fault_start,
            fault_end,
        ]
        .into_iter()
        .flatten()
        .filter(|&(from, _)| from > t)
        .map(|(_, event)| event)
        .min_by(f64::total_cmp)
    }

    /// Gaussian noise at `t`, a pure function of (seed, t rounded to the
    /// nanosecond): reproducible under any call order, FMU-state restore or
    /// thread schedule, and the same whether an importer reaches t as a sum of
    /// steps or as k h.
    #[inline]
    fn noise(&self, t: f64) -> f64 {
        if self.noise_sigma == 0.0 {
            0.0
        } else {
            self.gaussian(t)
        }
    }

    /// [`Schedule::noise`] when it is on; out of line, so that without noise a
    /// step pays one comparison.
    #[inline(never)]
    fn gaussian(&self, t: f64) -> f64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.noise_seed);
        rng.set_stream((t * 1e9).round() as i64 as u64);
        let unit = |x: u64| ((x >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
        let (u1, u2) = (unit(rng.next_u64()), unit(rng.next_u64()));
        self.noise_sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A Real parameter, checked against the range the variable table declares.
fn real(values: &Values, vr: Vr) -> Result<f64, String> {
    VARIABLES[vr as usize].check_real(values.real(vr as u32))
}

/// The beam with its fault and disturbance schedule.
#[derive(Clone, Debug)]
pub struct PiezoBeam {
    /// `None` until initialized.
    running: Option<Running>,
}

/// Order of the beam of Eq. (5): two modes. Fixed-size state and output row
/// let the output be computed unrolled, straight from the stepped state.
const ORDER: usize = 4;

/// The continuous states and their derivatives, in state order.
const STATES: [(u32, u32); ORDER] = [
    (Vr::X1 as u32, Vr::DerX1 as u32),
    (Vr::X2 as u32, Vr::DerX2 as u32),
    (Vr::X3 as u32, Vr::DerX3 as u32),
    (Vr::X4 as u32, Vr::DerX4 as u32),
];

/// What an initialized beam steps with.
#[derive(Clone, Debug)]
struct Running {
    beam: ZohCache,
    /// Output row of the realization (y = c x; Eq. 5 is strictly proper).
    c: [f64; ORDER],
    /// The continuous realization dx/dt = a x + b u_applied, for Model Exchange.
    a: [[f64; ORDER]; ORDER],
    b: [f64; ORDER],
    schedule: Schedule,
    x: [f64; ORDER],
}

impl Running {
    /// y, ym, ka, ks and u_applied at `time` from the state and the inputs.
    #[inline]
    fn write_outputs(&self, values: &mut Values, time: f64) {
        // One length check up front lets the compiler drop the one per access.
        if values.0.len() != VARIABLES.len() {
            return;
        }
        let s = &self.schedule;
        let beam_y: f64 = self.c.iter().zip(&self.x).map(|(c, x)| c * x).sum();
        let y = beam_y + s.disturbance(time) + values.real(Vr::D as u32);
        let (fault_ka, fault_ks) = s.faults(time);
        let ka = fault_ka * values.real(Vr::KaExt as u32);
        let ks = fault_ks * values.real(Vr::KsExt as u32);
        values.set(Vr::Y as u32, y);
        values.set(Vr::Ym as u32, ks * y + s.noise(time));
        values.set(Vr::Ka as u32, ka);
        values.set(Vr::Ks as u32, ks);
        values.set(Vr::UApplied as u32, ka * values.real(Vr::U as u32));
    }
}

impl PiezoBeam {
    /// The beam parameters from `values`, checked for physical validity.
    pub fn beam_params(values: &Values) -> Result<BeamParams, String> {
        let p = BeamParams {
            k: real(values, Vr::K)?,
            w1: real(values, Vr::W1)?,
            w2: real(values, Vr::W2)?,
            w3: real(values, Vr::W3)?,
            z1: real(values, Vr::Z1)?,
            z2: real(values, Vr::Z2)?,
            z3: real(values, Vr::Z3)?,
        };
        Ok(p)
    }

    fn schedule(values: &Values) -> Result<Schedule, String> {
        let fault_mode = values.integer(Vr::FaultMode as u32);
        let fault_start = real(values, Vr::FaultStart)?;
        let fault_end = real(values, Vr::FaultEnd)?;
        let s = Schedule {
            disturbance_amplitude: real(values, Vr::DisturbanceAmplitude)?,
            disturbance_time: real(values, Vr::DisturbanceTime)?,
            disturbance_from: reached_from(real(values, Vr::DisturbanceTime)?),
            fault_mode,
            fault_start,
            fault_span: fault_end - fault_start,
            fault_start_from: reached_from(fault_start),
            fault_end_from: reached_from(fault_end),
            ka: (real(values, Vr::KaStart)?, real(values, Vr::KaEnd)?),
            ks: (real(values, Vr::KsStart)?, real(values, Vr::KsEnd)?),
            noise_sigma: real(values, Vr::NoiseSigma)?,
            noise_seed: values.integer(Vr::NoiseSeed as u32) as u32 as u64,
        };
        if !(fault_mode::NONE..=fault_mode::RAMP).contains(&fault_mode) {
            return Err(format!(
                "parameter fault_mode = {fault_mode} is not 1 (none), 2 (fixed) or 3 (ramp)"
            ));
        }
        if fault_mode == fault_mode::RAMP && fault_end <= fault_start {
            return Err(format!(
                "parameter fault_end = {fault_end} must be after fault_start = {fault_start} for a ramp"
            ));
        }
        Ok(s)
    }
}

impl Model for PiezoBeam {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn new() -> Self {
        PiezoBeam { running: None }
    }

    fn initialize(&mut self, values: &mut Values, ctx: &Context) -> Result<(), String> {
        let params = Self::beam_params(values)?;
        let schedule = Self::schedule(values)?;
        let ss = params
            .transfer_function()
            .realize()
            .map_err(|e| format!("beam realization: {e}"))?;
        if ss.d.iter().any(|d| *d != 0.0) {
            return Err("beam realization: Eq. (5) must be strictly proper".to_owned());
        }
        let c = ss.c.as_slice().try_into().map_err(|_| {
            format!(
                "beam realization: order {}, Eq. (5) has order {ORDER}",
                ss.order()
            )
        })?;
        let order_error = || format!("beam realization: Eq. (5) has order {ORDER}");
        let b: [f64; ORDER] = ss.b.as_slice().try_into().map_err(|_| order_error())?;
        let mut a = [[0.0; ORDER]; ORDER];
        if ss.a.shape() != (ORDER, ORDER) {
            return Err(order_error());
        }
        for (i, row) in a.iter_mut().enumerate() {
            for (j, a_ij) in row.iter_mut().enumerate() {
                *a_ij = ss.a[(i, j)];
            }
        }
        let beam = ZohCache::new(ss).map_err(|e| format!("beam realization: {e}"))?;
        let running = Running {
            beam,
            c,
            a,
            b,
            schedule,
            x: [0.0; ORDER],
        };
        running.write_outputs(values, ctx.start_time);
        self.running = Some(running);
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, values: &mut Values, time: f64, step: f64) -> Result<(), String> {
        let Some(r) = self.running.as_mut() else {
            return Err("the model is not initialized".to_owned());
        };
        let applied =
            r.schedule.faults(time).0 * values.real(Vr::KaExt as u32) * values.real(Vr::U as u32);
        let stepper = r
            .beam
            .stepper(step)
            .map_err(|e| format!("discretization for step {step}: {e}"))?;
        stepper.step(&mut r.x, applied);
        r.write_outputs(values, time + step);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values, time: f64) {
        if let Some(r) = &self.running {
            r.write_outputs(values, time);
        }
    }

    const CONTINUOUS_STATES: &'static [(u32, u32)] = &STATES;
    const DERIVATIVE_INPUTS: &'static [u32] = &[Vr::U as u32, Vr::KaExt as u32];

    fn check_model_exchange(&self, values: &Values) -> Result<(), String> {
        let sigma = values.real(Vr::NoiseSigma as u32);
        if sigma == 0.0 {
            Ok(())
        } else {
            Err(format!(
                "parameter noise_sigma = {sigma}: sensor noise is sampled at communication points, which Model Exchange has not; it is offered in Co-Simulation only"
            ))
        }
    }

    fn continuous_states(&self, x: &mut [f64]) {
        if let Some(r) = &self.running {
            for (out, x) in x.iter_mut().zip(&r.x) {
                *out = *x;
            }
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        if let Some(r) = self.running.as_mut() {
            for (state, x) in r.x.iter_mut().zip(x) {
                *state = *x;
            }
        }
    }

    /// dx/dt = a x + b ka(t) ka_ext u: the ramp enters as the continuous
    /// function of time it is (Co-Simulation holds it over a step).
    fn derivatives(&self, values: &Values, time: f64, dx: &mut [f64]) {
        let Some(r) = &self.running else {
            dx.fill(0.0);
            return;
        };
        let applied =
            r.schedule.faults(time).0 * values.real(Vr::KaExt as u32) * values.real(Vr::U as u32);
        for ((dx, row), b) in dx.iter_mut().zip(&r.a).zip(&r.b) {
            *dx = row.iter().zip(&r.x).map(|(a, x)| a * x).sum::<f64>() + b * applied;
        }
    }

    fn next_time_event(&self, time: f64) -> Option<f64> {
        self.running
            .as_ref()
            .and_then(|r| r.schedule.next_event(time))
    }

    fn save_state(&self) -> Vec<f64> {
        self.running
            .as_ref()
            .map(|r| r.x.to_vec())
            .unwrap_or_default()
    }

    fn restore_state(&mut self, state: &[f64]) -> Result<(), String> {
        let x = self.running.as_mut().map_or(&mut [][..], |r| &mut r.x[..]);
        if state.len() != x.len() {
            return Err(format!(
                "the saved beam state has {} entries, the beam {}",
                state.len(),
                x.len()
            ));
        }
        x.copy_from_slice(state);
        Ok(())
    }
}

fmu_export::export_fmu!(PiezoBeam);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        fmu_export::description::check_table(VARIABLES).unwrap();
        let description = fmu_export::model_description::<PiezoBeam>();
        description.validate_strict().unwrap();
        let xml = description.to_xml().unwrap();
        assert_eq!(
            model_description::ModelDescription::from_xml(&xml).unwrap(),
            description
        );
    }

    #[test]
    fn ramp_schedule() {
        let mut v = Values::start(VARIABLES);
        v.set_integer(Vr::FaultMode as u32, fault_mode::RAMP);
        v.set(Vr::KaStart as u32, 0.6);
        v.set(Vr::KaEnd as u32, 0.5);
        let s = PiezoBeam::schedule(&v).unwrap();
        let ka = |t| s.faults(t).0;
        assert_eq!(ka(4.9), 1.0);
        assert_eq!(ka(5.0), 0.6);
        assert!((ka(5.5) - 0.55).abs() < 1e-15);
        assert_eq!(ka(6.0), 0.5);
        assert_eq!(ka(9.0), 0.5);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut v = Values::start(VARIABLES);
        v.set(Vr::K as u32, -1.0);
        assert!(PiezoBeam::beam_params(&v).unwrap_err().contains("k = -1"));
        let mut v = Values::start(VARIABLES);
        v.set(Vr::Z2 as u32, f64::NAN);
        assert!(PiezoBeam::beam_params(&v).unwrap_err().contains("z2"));
        let mut v = Values::start(VARIABLES);
        v.set_integer(Vr::FaultMode as u32, fault_mode::RAMP);
        v.set(Vr::FaultEnd as u32, 4.0);
        assert!(PiezoBeam::schedule(&v)
            .unwrap_err()
            .contains("fault_end = 4"));
    }

    #[test]
    fn noise_is_reproducible_and_has_the_right_spread() {
        let mut v = Values::start(VARIABLES);
        v.set(Vr::NoiseSigma as u32, 1e-4);
        v.set_integer(Vr::NoiseSeed as u32, 7);
        let s = PiezoBeam::schedule(&v).unwrap();
        let samples: Vec<f64> = (0..20000).map(|k| s.noise(k as f64 * 1e-4)).collect();
        assert_eq!(samples[123], s.noise(123.0 * 1e-4));
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / samples.len() as f64;
        // Standard errors for n = 20000: mean 7e-7, sigma 5e-7.
        assert!(mean.abs() < 5e-6, "mean {mean}");
        assert!((var.sqrt() - 1e-4).abs() < 3e-6, "sigma {}", var.sqrt());
    }
}
