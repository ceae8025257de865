//! Reading and checking the parameters: every bad value is refused here, with a
//! message naming the parameter and the value.

use beam::{BeamSet, Interval};
use fmu_export::{Kind, Values};
use lti::{Factored, Quadratic};

use crate::vars::{Vr, VARIABLES};

/// Which controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// G always.
    FaultFree,
    /// Gf always.
    Passive,
    /// G until the detector fires, then Gf.
    Scheduling,
}

/// What the detector does after it fired.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatchMode {
    /// Stays detected.
    Latch,
    /// Detected exactly while the residual exceeds the threshold (Eq. (3) as written).
    Memoryless,
    /// Released once the residual stayed at or below the threshold for the dwell time.
    Hysteresis,
}

/// Where the y_max term of the threshold comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdSource {
    /// Computed at initialization over the plant set.
    Computed,
    /// Read from `resources/threshold.csv`.
    Tabulated,
}

/// Which detector decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetectorKind {
    /// Eq. (3) against the y_max envelope.
    Envelope,
    /// The model bank ([`crate::bank`]).
    Bank,
}

/// Largest number of random plants accepted (bounds the initialization cost).
pub const MAX_RANDOM_PLANTS: usize = 100_000;

/// All parameters, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub mode: Mode,
    pub gain_nominal: f64,
    pub gain_faulty: f64,
    pub zeros: [Quadratic; 2],
    pub poles: [Quadratic; 2],
    pub integrator: bool,
    /// `None`: no actuator limit.
    pub u_max: Option<f64>,
    pub latch_mode: LatchMode,
    pub dwell_time: f64,
    pub threshold_source: ThresholdSource,
    pub detector: DetectorKind,
    pub bank_floor: f64,
    pub bank_margin: f64,
    pub bank_margin_growth: f64,
    pub bank_horizon: f64,
    pub estimate_window: f64,
    pub estimate_memory: f64,
    pub estimate_tolerance: f64,
    pub bd_pole: f64,
    pub disturbance_amplitude: f64,
    pub disturbance_time: f64,
    pub margin: f64,
    pub floor: f64,
    /// Time constant of the residual's low-pass (s); 0: none.
    pub residual_filter: f64,
    pub envelope_step: f64,
    /// 0: the continuous loop.
    pub envelope_sampling: f64,
    pub envelope_window: f64,
    pub envelope_horizon: f64,
    pub n_random: usize,
    pub seed: u64,
    pub plant_set: BeamSet,
}

fn name(vr: Vr) -> &'static str {
    VARIABLES.get(vr as usize).map(|v| v.name).unwrap_or("?")
}

/// A Real parameter, checked against the range the variable table declares.
fn real(values: &Values, vr: Vr) -> Result<f64, String> {
    match VARIABLES.get(vr as usize) {
        Some(var) => var.check_real(values.real(vr as u32)),
        None => Err(format!(
            "parameter {} is not in the variable table",
            name(vr)
        )),
    }
}

fn integer(values: &Values, vr: Vr) -> Result<i64, String> {
    let v = values.real(vr as u32);
    if v.is_finite() && v.fract() == 0.0 {
        Ok(v as i64)
    } else {
        Err(format!("parameter {} = {v}: must be an integer", name(vr)))
    }
}

/// The 1-based item of an enumeration parameter, as a 0-based index.
fn item(values: &Values, vr: Vr) -> Result<usize, String> {
    let v = integer(values, vr)?;
    let items = match VARIABLES.get(vr as usize).map(|v| v.kind) {
        Some(Kind::Enumeration { items, .. }) => items,
        _ => return Err(format!("parameter {} is not an enumeration", name(vr))),
    };
    if v >= 1 && v as usize <= items.len() {
        Ok(v as usize - 1)
    } else {
        let list: Vec<String> = items
            .iter()
            .enumerate()
            .map(|(i, (n, _))| format!("{} = {n}", i + 1))
            .collect();
        Err(format!(
            "parameter {} = {v}: not an item of the enumeration ({})",
            name(vr),
            list.join(", ")
        ))
    }
}

fn quadratic(values: &Values, w: Vr, zeta: Vr) -> Result<Quadratic, String> {
    Ok(Quadratic {
        w: real(values, w)?,
        zeta: real(values, zeta)?,
    })
}

/// A closed interval `[lo, hi]`, each end in its declared range.
fn interval(values: &Values, lo: Vr, hi: Vr) -> Result<Interval, String> {
    let a = real(values, lo)?;
    let b = real(values, hi)?;
    if a > b {
        return Err(format!(
            "parameters {} = {a} > {} = {b}: the interval is empty",
            name(lo),
            name(hi)
        ));
    }
    Ok(Interval { lo: a, hi: b })
}

impl Params {
    /// Reads and checks every parameter.
    pub fn read(values: &Values) -> Result<Self, String> {
        let mode = [Mode::FaultFree, Mode::Passive, Mode::Scheduling][item(values, Vr::Mode)?];
        let latch_mode = [
            LatchMode::Latch,
            LatchMode::Memoryless,
            LatchMode::Hysteresis,
        ][item(values, Vr::LatchMode)?];
        let threshold_source = [ThresholdSource::Computed, ThresholdSource::Tabulated]
            [item(values, Vr::ThresholdSource)?];
        let detector = [DetectorKind::Envelope, DetectorKind::Bank][item(values, Vr::Detector)?];
        let u_max = {
            let v = values.real(Vr::UMax as u32);
            if v.is_nan() || v < 0.0 {
                return Err(format!(
                    "parameter u_max = {v}: must be 0 (no limit) or a positive voltage"
                ));
            }
            (v > 0.0 && v.is_finite()).then_some(v)
        };
        let n_random = integer(values, Vr::NRandom)?;
        if !(0..=MAX_RANDOM_PLANTS as i64).contains(&n_random) {
            return Err(format!(
                "parameter n_random = {n_random}: must be in 0..={MAX_RANDOM_PLANTS}"
            ));
        }
        let seed = integer(values, Vr::Seed)?;
        if seed < 0 {
            return Err(format!("parameter seed = {seed}: must not be negative"));
        }
        let plant_set = BeamSet {
            k: interval(values, Vr::PlantKMin, Vr::PlantKMax)?,
            w1: interval(values, Vr::PlantW1Min, Vr::PlantW1Max)?,
            w2: interval(values, Vr::PlantW2Min, Vr::PlantW2Max)?,
            w3: interval(values, Vr::PlantW3Min, Vr::PlantW3Max)?,
            z1: interval(values, Vr::PlantZeta1Min, Vr::PlantZeta1Max)?,
            z2: interval(values, Vr::PlantZeta2Min, Vr::PlantZeta2Max)?,
            z3: interval(values, Vr::PlantZeta3Min, Vr::PlantZeta3Max)?,
        };
        Ok(Params {
            mode,
            gain_nominal: real(values, Vr::GainNominal)?,
            gain_faulty: real(values, Vr::GainFaulty)?,
            zeros: [
                quadratic(values, Vr::Zero1W, Vr::Zero1Zeta)?,
                quadratic(values, Vr::Zero2W, Vr::Zero2Zeta)?,
            ],
            poles: [
                quadratic(values, Vr::Pole1W, Vr::Pole1Zeta)?,
                quadratic(values, Vr::Pole2W, Vr::Pole2Zeta)?,
            ],
            integrator: values.boolean(Vr::Integrator as u32),
            u_max,
            latch_mode,
            dwell_time: real(values, Vr::DwellTime)?,
            threshold_source,
            detector,
            bank_floor: real(values, Vr::BankFloor)?,
            bank_margin: real(values, Vr::BankMargin)?,
            bank_margin_growth: real(values, Vr::BankMarginGrowth)?,
            bank_horizon: real(values, Vr::BankHorizon)?,
            estimate_window: real(values, Vr::EstimateWindow)?,
            estimate_memory: real(values, Vr::EstimateMemory)?,
            estimate_tolerance: real(values, Vr::EstimateTolerance)?,
            bd_pole: real(values, Vr::BdPole)?,
            disturbance_amplitude: real(values, Vr::DisturbanceAmplitude)?,
            disturbance_time: real(values, Vr::DisturbanceTime)?,
            margin: real(values, Vr::Margin)?,
            floor: real(values, Vr::ThresholdFloor)?,
            residual_filter: real(values, Vr::ResidualFilter)?,
            envelope_step: real(values, Vr::EnvelopeStep)?,
            envelope_sampling: real(values, Vr::EnvelopeSampling)?,
            envelope_window: real(values, Vr::EnvelopeWindow)?,
            envelope_horizon: real(values, Vr::EnvelopeHorizon)?,
            n_random: n_random as usize,
            seed: seed as u64,
            plant_set,
        })
    }

    /// The controller's dynamics with gain 1: `(1/s) * zeros / poles`. The scheduled
    /// gain multiplies its input.
    pub fn unit_controller(&self) -> Factored {
        let base = Factored::new(1.0).with_s_power(if self.integrator { -1 } else { 0 });
        let with_zeros = self.zeros.iter().fold(base, |f, &q| f.with_complex_zero(q));
        self.poles
            .iter()
            .fold(with_zeros, |f, &q| f.with_complex_pole(q))
    }
}
