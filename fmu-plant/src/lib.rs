//! The `PiezoBeam` FMU: the piezo-actuated flexible cantilever beam of Eq. (5),
//! with multiplicative actuator and sensor faults and an output disturbance
//! (section 5.3 of the paper).
//!
//! Between communication points the inputs are held, and the beam is advanced
//! with its exact zero-order-hold discretization, so a result depends on the
//! step size only through the hold.

use beam::{paper, BeamParams, BeamSet};
use fmu_export::{
    Causality, Context, DefaultExperiment, Kind, Model, ModelInfo, Values, Var, Variability,
};
use lti::ZohCache;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Value references, one per row of [`VARIABLES`].
pub mod vr {
    pub const K: u32 = 0;
    pub const W1: u32 = 1;
    pub const W2: u32 = 2;
    pub const W3: u32 = 3;
    pub const Z1: u32 = 4;
    pub const Z2: u32 = 5;
    pub const Z3: u32 = 6;
    pub const DISTURBANCE_AMPLITUDE: u32 = 7;
    pub const DISTURBANCE_TIME: u32 = 8;
    pub const FAULT_MODE: u32 = 9;
    pub const FAULT_START: u32 = 10;
    pub const FAULT_END: u32 = 11;
    pub const KA_START: u32 = 12;
    pub const KA_END: u32 = 13;
    pub const KS_START: u32 = 14;
    pub const KS_END: u32 = 15;
    pub const NOISE_SIGMA: u32 = 16;
    pub const NOISE_SEED: u32 = 17;
    pub const U: u32 = 18;
    pub const D: u32 = 19;
    pub const KA_EXT: u32 = 20;
    pub const KS_EXT: u32 = 21;
    pub const Y: u32 = 22;
    pub const YM: u32 = 23;
    pub const KA: u32 = 24;
    pub const KS: u32 = 25;
    pub const U_APPLIED: u32 = 26;
}

const fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    start: f64,
    unit: Option<&'static str>,
    min: Option<f64>,
    description: &'static str,
) -> Var {
    let variability = match causality {
        Causality::Parameter => Variability::Fixed,
        _ => Variability::Continuous,
    };
    Var {
        name,
        vr,
        causality,
        variability,
        kind: Kind::Real {
            start,
            unit,
            min,
            max: None,
            nominal: None,
        },
        description,
    }
}

use Causality::{Input, Output, Parameter};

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

/// The variable table: the one place a variable of this FMU is declared.
pub static VARIABLES: [Var; 27] = [
    real(
        "k",
        vr::K,
        Parameter,
        NOMINAL.k,
        Some("mm/V"),
        Some(0.0),
        "Static gain of Eq. (5) (paper: [0.2, 0.8])",
    ),
    real(
        "w1",
        vr::W1,
        Parameter,
        NOMINAL.w1,
        Some("rad/s"),
        Some(0.0),
        "First mode frequency (paper: [30, 36])",
    ),
    real(
        "w2",
        vr::W2,
        Parameter,
        NOMINAL.w2,
        Some("rad/s"),
        Some(0.0),
        "Second mode frequency (paper: [121.6, 122.7])",
    ),
    real(
        "w3",
        vr::W3,
        Parameter,
        NOMINAL.w3,
        Some("rad/s"),
        Some(0.0),
        "Zero pair frequency (paper: [71.5, 80])",
    ),
    real(
        "z1",
        vr::Z1,
        Parameter,
        NOMINAL.z1,
        None,
        Some(0.0),
        "First mode damping ratio (paper: [0.03, 0.044])",
    ),
    real(
        "z2",
        vr::Z2,
        Parameter,
        NOMINAL.z2,
        None,
        Some(0.0),
        "Second mode damping ratio (paper: [0.09, 0.11])",
    ),
    real(
        "z3",
        vr::Z3,
        Parameter,
        NOMINAL.z3,
        None,
        Some(0.0),
        "Zero pair damping ratio (paper: [0.05, 0.059])",
    ),
    real(
        "disturbance_amplitude",
        vr::DISTURBANCE_AMPLITUDE,
        Parameter,
        paper::DISTURBANCE_AMPLITUDE,
        Some("mm"),
        None,
        "Built-in output disturbance step added to y",
    ),
    real(
        "disturbance_time",
        vr::DISTURBANCE_TIME,
        Parameter,
        paper::DISTURBANCE_TIME,
        Some("s"),
        None,
        "Time of the built-in disturbance step",
    ),
    Var {
        name: "fault_mode",
        vr: vr::FAULT_MODE,
        causality: Parameter,
        variability: Variability::Fixed,
        kind: Kind::Enumeration {
            type_name: "FaultMode",
            items: FAULT_MODES,
            start: fault_mode::FIXED,
        },
        description: "Built-in fault schedule",
    },
    real(
        "fault_start",
        vr::FAULT_START,
        Parameter,
        paper::FAULT_TIME,
        Some("s"),
        None,
        "Fault onset",
    ),
    real(
        "fault_end",
        vr::FAULT_END,
        Parameter,
        paper::FAULT_TIME + paper::FAULT_RAMP_DURATION,
        Some("s"),
        None,
        "End of the ramp (ramp mode)",
    ),
    real(
        "ka_start",
        vr::KA_START,
        Parameter,
        paper::FAULT_GAIN,
        None,
        Some(0.0),
        "Actuator fault magnitude at onset",
    ),
    real(
        "ka_end",
        vr::KA_END,
        Parameter,
        paper::FAULT_GAIN,
        None,
        Some(0.0),
        "Actuator fault magnitude at the end of the ramp",
    ),
    real(
        "ks_start",
        vr::KS_START,
        Parameter,
        paper::FAULT_GAIN,
        None,
        Some(0.0),
        "Sensor fault magnitude at onset",
    ),
    real(
        "ks_end",
        vr::KS_END,
        Parameter,
        paper::FAULT_GAIN,
        None,
        Some(0.0),
        "Sensor fault magnitude at the end of the ramp",
    ),
    real(
        "noise_sigma",
        vr::NOISE_SIGMA,
        Parameter,
        0.0,
        Some("mm"),
        Some(0.0),
        "Standard deviation of Gaussian sensor noise on ym",
    ),
    Var {
        name: "noise_seed",
        vr: vr::NOISE_SEED,
        causality: Parameter,
        variability: Variability::Fixed,
        kind: Kind::Integer {
            start: 0,
            min: None,
            max: None,
        },
        description: "Seed of the sensor noise; the noise at time t depends only on (seed, t)",
    },
    real(
        "u",
        vr::U,
        Input,
        0.0,
        Some("V"),
        None,
        "Control voltage demanded of the actuator",
    ),
    real(
        "d",
        vr::D,
        Input,
        0.0,
        Some("mm"),
        None,
        "Additional output disturbance added to y",
    ),
    real(
        "ka_ext",
        vr::KA_EXT,
        Input,
        1.0,
        None,
        None,
        "Additional multiplicative actuator fault",
    ),
    real(
        "ks_ext",
        vr::KS_EXT,
        Input,
        1.0,
        None,
        None,
        "Additional multiplicative sensor fault",
    ),
    real(
        "y",
        vr::Y,
        Output,
        0.0,
        Some("mm"),
        None,
        "True tip displacement (beam + disturbances)",
    ),
    real(
        "ym",
        vr::YM,
        Output,
        0.0,
        Some("mm"),
        None,
        "Measured tip displacement: ks * y + noise",
    ),
    real(
        "ka",
        vr::KA,
        Output,
        1.0,
        None,
        None,
        "Effective actuator fault magnitude",
    ),
    real(
        "ks",
        vr::KS,
        Output,
        1.0,
        None,
        None,
        "Effective sensor fault magnitude",
    ),
    real(
        "u_applied",
        vr::U_APPLIED,
        Output,
        0.0,
        Some("V"),
        None,
        "Voltage the actuator delivers: ka * u",
    ),
];

/// Identity and variables of `PiezoBeam`.
pub static INFO: ModelInfo = ModelInfo {
    model_name: "PiezoBeam",
    model_identifier: "PiezoBeam",
    description: "Piezo-actuated flexible cantilever beam (Eq. 5) with actuator/sensor faults and output disturbance",
    author: "fault-tolerant vibration control project",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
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

fn finite(values: &Values, vr: u32) -> Result<f64, String> {
    let v = values.real(vr);
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!(
            "parameter {} = {v} is not finite",
            VARIABLES[vr as usize].name
        ))
    }
}

fn non_negative(values: &Values, vr: u32) -> Result<f64, String> {
    let v = finite(values, vr)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "parameter {} = {v} must be >= 0",
            VARIABLES[vr as usize].name
        ))
    }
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

/// What an initialized beam steps with.
#[derive(Clone, Debug)]
struct Running {
    beam: ZohCache,
    /// Output row of the realization (y = c x; Eq. 5 is strictly proper).
    c: [f64; ORDER],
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
        let y = beam_y + s.disturbance(time) + values.real(vr::D);
        let (fault_ka, fault_ks) = s.faults(time);
        let ka = fault_ka * values.real(vr::KA_EXT);
        let ks = fault_ks * values.real(vr::KS_EXT);
        values.set(vr::Y, y);
        values.set(vr::YM, ks * y + s.noise(time));
        values.set(vr::KA, ka);
        values.set(vr::KS, ks);
        values.set(vr::U_APPLIED, ka * values.real(vr::U));
    }
}

impl PiezoBeam {
    /// The beam parameters from `values`, checked for physical validity.
    pub fn beam_params(values: &Values) -> Result<BeamParams, String> {
        let p = BeamParams {
            k: finite(values, vr::K)?,
            w1: finite(values, vr::W1)?,
            w2: finite(values, vr::W2)?,
            w3: finite(values, vr::W3)?,
            z1: finite(values, vr::Z1)?,
            z2: finite(values, vr::Z2)?,
            z3: finite(values, vr::Z3)?,
        };
        for (vr, v) in [(vr::K, p.k), (vr::W1, p.w1), (vr::W2, p.w2), (vr::W3, p.w3)] {
            if v <= 0.0 {
                return Err(format!(
                    "parameter {} = {v} must be > 0",
                    VARIABLES[vr as usize].name
                ));
            }
        }
        for vr in [vr::Z1, vr::Z2, vr::Z3] {
            non_negative(values, vr)?;
        }
        Ok(p)
    }

    fn schedule(values: &Values) -> Result<Schedule, String> {
        let fault_mode = values.integer(vr::FAULT_MODE);
        let fault_start = finite(values, vr::FAULT_START)?;
        let fault_end = finite(values, vr::FAULT_END)?;
        let s = Schedule {
            disturbance_amplitude: finite(values, vr::DISTURBANCE_AMPLITUDE)?,
            disturbance_from: reached_from(finite(values, vr::DISTURBANCE_TIME)?),
            fault_mode,
            fault_start,
            fault_span: fault_end - fault_start,
            fault_start_from: reached_from(fault_start),
            fault_end_from: reached_from(fault_end),
            ka: (
                non_negative(values, vr::KA_START)?,
                non_negative(values, vr::KA_END)?,
            ),
            ks: (
                non_negative(values, vr::KS_START)?,
                non_negative(values, vr::KS_END)?,
            ),
            noise_sigma: non_negative(values, vr::NOISE_SIGMA)?,
            noise_seed: values.integer(vr::NOISE_SEED) as u32 as u64,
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
        let beam = ZohCache::new(ss).map_err(|e| format!("beam realization: {e}"))?;
        let running = Running {
            beam,
            c,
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
        let applied = r.schedule.faults(time).0 * values.real(vr::KA_EXT) * values.real(vr::U);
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
        fmu_export::description::check_table(&VARIABLES).unwrap();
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
        let mut v = Values::start(&VARIABLES);
        v.set_integer(vr::FAULT_MODE, fault_mode::RAMP);
        v.set(vr::KA_START, 0.6);
        v.set(vr::KA_END, 0.5);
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
        let mut v = Values::start(&VARIABLES);
        v.set(vr::K, -1.0);
        assert!(PiezoBeam::beam_params(&v).unwrap_err().contains("k = -1"));
        let mut v = Values::start(&VARIABLES);
        v.set(vr::Z2, f64::NAN);
        assert!(PiezoBeam::beam_params(&v).unwrap_err().contains("z2"));
        let mut v = Values::start(&VARIABLES);
        v.set_integer(vr::FAULT_MODE, fault_mode::RAMP);
        v.set(vr::FAULT_END, 4.0);
        assert!(PiezoBeam::schedule(&v)
            .unwrap_err()
            .contains("fault_end = 4"));
    }

    #[test]
    fn noise_is_reproducible_and_has_the_right_spread() {
        let mut v = Values::start(&VARIABLES);
        v.set(vr::NOISE_SIGMA, 1e-4);
        v.set_integer(vr::NOISE_SEED, 7);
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
