//! The variable table: the one place where the FMU's variables are declared.
//!
//! Each entry's value reference is its position, taken from the discriminant of
//! [`Vr`] ([`fmu_export::variables!`]), so the table and the names used in the code
//! cannot drift apart.

use beam::{paper, BeamSet};
use fmu_export::{DefaultExperiment, Kind, ModelInfo};

const V: Option<&str> = Some("V");
const M: Option<&str> = Some("mm");
const S: Option<&str> = Some("s");
const RAD_S: Option<&str> = Some("rad/s");
const ZERO: Option<f64> = Some(0.0);
/// Declared ranges, the ones [`crate::params`] enforces.
const GAIN: (f64, f64) = beam::GAIN_RANGE;
const FREQUENCY: (f64, f64) = beam::FREQUENCY_RANGE;
const DAMPING: (f64, f64) = beam::DAMPING_RANGE;
/// The smallest positive Real: "positive" as a declarable min.
const POSITIVE: f64 = f64::MIN_POSITIVE;
/// The plant set of Eq. (5), the default of the `plant_*` parameters.
const BOX: BeamSet = BeamSet::paper();

/// Items of the `mode` enumeration (value = position + 1).
pub const MODE_ITEMS: &[(&str, &str)] = &[
    ("fault_free", "G always: the fault-free QFT design"),
    ("passive", "Gf always: passive fault-tolerant control"),
    (
        "scheduling",
        "G until a fault is detected, then Gf: integrated fault detection and control",
    ),
];

/// Items of the `latch_mode` enumeration.
pub const LATCH_ITEMS: &[(&str, &str)] = &[
    ("latch", "stay on Gf after the first detection"),
    (
        "memoryless",
        "Eq. (3) as written: Gf exactly while the residual exceeds the threshold",
    ),
    (
        "hysteresis",
        "back to G after the residual stayed at or below the threshold for dwell_time",
    ),
];

/// Items of the `threshold_source` enumeration.
pub const SOURCE_ITEMS: &[(&str, &str)] = &[
    (
        "computed",
        "worst-case fault-free output over the plant set, computed at initialization",
    ),
    (
        "tabulated",
        "time,threshold pairs from resources/threshold.csv in place of the computed envelope",
    ),
];

/// Items of the `detector` enumeration.
pub const DETECTOR_ITEMS: &[(&str, &str)] = &[
    (
        "envelope",
        "Eq. (3): |ym| against max(tolerance, margin * y_max, threshold_floor)",
    ),
    (
        "bank",
        "Eq. (3) and, for bank_horizon after the disturbance, ym against a bank of fault-free plant shapes driven by u: also detected when no gain of the plant set is consistent with every point",
    ),
];

fmu_export::variables! {
    U => "u", Output, Continuous, Kind::real(0.0, V, None),
        "Control voltage to the piezo actuator (limited to u_max when u_max > 0)";
    FaultDetected => "fault_detected", Output, Discrete, Kind::Boolean { start: false },
        "Whether a fault is declared, as decided at the start of the last communication step (on the measurement of that step, not one set since)";
    ActiveController => "active_controller", Output, Discrete,
        Kind::Integer { start: 0, min: Some(0), max: Some(1) },
        "Controller the last communication step ran: 0 = G (fault-free design), 1 = Gf (fault-tolerant design)";
    Threshold => "threshold", Output, Continuous, Kind::real(0.0, M, None),
        "Detection threshold max(tolerance, margin * y_max, floor) of the last decision (at the start of the last communication step)";
    Residual => "residual", Output, Continuous, Kind::real(0.0, M, None),
        "|ym|, low-pass filtered when residual_filter > 0, that the last decision compared with the threshold";
    DetectionTime => "detection_time", Output, Discrete, Kind::real(-1.0, S, None),
        "Communication point of the first detection (the start of the step that first ran on it); -1 until then";
    Ym => "ym", Input, Continuous, Kind::real(0.0, M, None),
        "Measured tip displacement (connect to the plant's ym)";
    R => "r", Input, Continuous, Kind::real(0.0, M, None),
        "Reference tip displacement; the error is e = r - ym";
    Mode => "mode", Parameter, Fixed,
        Kind::Enumeration { type_name: "Mode", items: MODE_ITEMS, start: 3 },
        "Which controller runs: fault_free (G), passive (Gf) or scheduling (G, then Gf on detection)";
    GainNominal => "gain_nominal", Parameter, Fixed, Kind::real_in(paper::NOMINAL_GAIN, None, GAIN.0, GAIN.1),
        "Gain of G, Eq. (8); jointly limited: the fault-free closed loop must be stable";
    GainFaulty => "gain_faulty", Parameter, Fixed, Kind::real_in(paper::FAULTY_GAIN, None, GAIN.0, GAIN.1),
        "Gain of Gf, Eq. (9)";
    Zero1W => "zero1_w", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_ZEROS[0].w, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Natural frequency of the first complex zero pair; jointly limited: the fault-free closed loop must be stable";
    Zero1Zeta => "zero1_zeta", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_ZEROS[0].zeta, None, DAMPING.0, DAMPING.1),
        "Damping of the first complex zero pair; jointly limited: the fault-free closed loop must be stable";
    Zero2W => "zero2_w", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_ZEROS[1].w, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Natural frequency of the second complex zero pair; jointly limited: the fault-free closed loop must be stable";
    Zero2Zeta => "zero2_zeta", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_ZEROS[1].zeta, None, DAMPING.0, DAMPING.1),
        "Damping of the second complex zero pair; jointly limited: the fault-free closed loop must be stable";
    Pole1W => "pole1_w", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_POLES[0].w, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Natural frequency of the first complex pole pair; jointly limited: the fault-free closed loop must be stable";
    Pole1Zeta => "pole1_zeta", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_POLES[0].zeta, None, DAMPING.0, DAMPING.1),
        "Damping of the first complex pole pair; jointly limited: the fault-free closed loop must be stable";
    Pole2W => "pole2_w", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_POLES[1].w, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Natural frequency of the second complex pole pair; jointly limited: the fault-free closed loop must be stable";
    Pole2Zeta => "pole2_zeta", Parameter, Fixed, Kind::real_in(paper::CONTROLLER_POLES[1].zeta, None, DAMPING.0, DAMPING.1),
        "Damping of the second complex pole pair; jointly limited: the fault-free closed loop must be stable";
    Integrator => "integrator", Parameter, Fixed, Kind::Boolean { start: true },
        "Include the factor 1/s in G and Gf (the reading of Eq. (8)/(9) that meets spec (7)); without it the co-simulated loop is unstable at every useful gain, which the envelope's check refuses; jointly limited: the fault-free closed loop must be stable and the work budget";
    UMax => "u_max", Parameter, Fixed, Kind::real(0.0, V, ZERO),
        "Actuator voltage limit with anti-windup; 0 = no limit (the paper)";
    LatchMode => "latch_mode", Parameter, Fixed,
        Kind::Enumeration { type_name: "LatchMode", items: LATCH_ITEMS, start: 1 },
        "What the detector does after a detection";
    DwellTime => "dwell_time", Parameter, Fixed, Kind::real(0.5, S, ZERO),
        "Hysteresis: time the residual must stay at or below the threshold before release";
    ThresholdSource => "threshold_source", Parameter, Fixed,
        Kind::Enumeration { type_name: "ThresholdSource", items: SOURCE_ITEMS, start: 1 },
        "Where y_max(t) comes from; jointly limited: tabulated needs the importer's resources folder";
    BdPole => "bd_pole", Parameter, Fixed, Kind::real_in(paper::BD_POLE, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Pole a of the disturbance tolerance Bd(s) = s/(s + a), Eq. (7)";
    DisturbanceAmplitude => "disturbance_amplitude", Parameter, Fixed, Kind::real(paper::DISTURBANCE_AMPLITUDE, M, None),
        "Expected output-disturbance step amplitude";
    DisturbanceTime => "disturbance_time", Parameter, Fixed, Kind::real(paper::DISTURBANCE_TIME, S, None),
        "Expected output-disturbance step time; jointly limited, with a stop time: the initialization work budget (the envelope covers stop time - disturbance_time)";
    Margin => "margin", Parameter, Fixed, Kind::real(1.2, None, ZERO),
        "Safety factor on the worst-case fault-free output y_max";
    ThresholdFloor => "threshold_floor", Parameter, Fixed, Kind::real(5e-4, M, ZERO),
        "Lowest threshold: guards against noise, round-off and plants between the samples";
    ResidualFilter => "residual_filter", Parameter, Fixed, Kind::real(5e-4, S, ZERO),
        "Time constant of the first-order low-pass applied to ym before |.| is compared (0 = none, Eq. (3) as written)";
    EnvelopeStep => "envelope_step", Parameter, Fixed, Kind::real_in(1e-3, S, POSITIVE, 100.0),
        "Time grid of the computed y_max envelope (rounded to a multiple of envelope_sampling); jointly limited: the initialization work budget (plants x grid points x steps)";
    EnvelopeSampling => "envelope_sampling", Parameter, Fixed, Kind::real_in(paper::COMMUNICATION_STEP, S, 0.0, 1.0),
        "Communication step the envelope's loop is sampled with (0 = continuous loop); a decision after a longer step is refused (the envelope does not bound that loop); jointly limited: the sampled loop must be stable and within the initialization work budget";
    EnvelopeWindow => "envelope_window", Parameter, Fixed, Kind::real_in(0.1, S, 0.0, 100.0),
        "y_max(t) is the worst case over [t - window, t + window]: covers plants between the samples; jointly limited: at most 1e7 envelope_step (widened by that many grid steps each side)";
    EnvelopeHorizon => "envelope_horizon", Parameter, Fixed, Kind::real(10.0, S, ZERO),
        "Envelope length after the disturbance when the experiment has no stop time; jointly limited: the initialization work budget (plants x grid points x steps)";
    NRandom => "n_random", Parameter, Fixed, Kind::Integer { start: 128, min: Some(0), max: Some(crate::params::MAX_RANDOM_PLANTS as i32) },
        "Seeded random plants added to the 128 vertex plants of the envelope; jointly limited: the initialization work budget (plants x grid points x steps)";
    Seed => "seed", Parameter, Fixed, Kind::Integer { start: 1, min: Some(0), max: None },
        "Seed of the random plants";
    PlantKMin => "plant_k_min", Parameter, Fixed, Kind::real_in(BOX.k.lo, None, GAIN.0, GAIN.1),
        "Plant set, Eq. (5): lower bound of the gain k; jointly limited: at most plant_k_max, and the closed loop must be stable";
    PlantKMax => "plant_k_max", Parameter, Fixed, Kind::real_in(BOX.k.hi, None, GAIN.0, GAIN.1),
        "Plant set: upper bound of k; jointly limited: at least plant_k_min, and the closed loop must be stable";
    PlantW1Min => "plant_w1_min", Parameter, Fixed, Kind::real_in(BOX.w1.lo, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: lower bound of the first mode's frequency w1; jointly limited: at most plant_w1_max, and the closed loop must be stable";
    PlantW1Max => "plant_w1_max", Parameter, Fixed, Kind::real_in(BOX.w1.hi, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: upper bound of w1; jointly limited: at least plant_w1_min, and the closed loop must be stable";
    PlantW2Min => "plant_w2_min", Parameter, Fixed, Kind::real_in(BOX.w2.lo, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: lower bound of the second mode's frequency w2; jointly limited: at most plant_w2_max, and the closed loop must be stable";
    PlantW2Max => "plant_w2_max", Parameter, Fixed, Kind::real_in(BOX.w2.hi, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: upper bound of w2; jointly limited: at least plant_w2_min, and the closed loop must be stable";
    PlantW3Min => "plant_w3_min", Parameter, Fixed, Kind::real_in(BOX.w3.lo, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: lower bound of the zero frequency w3; jointly limited: at most plant_w3_max, and the closed loop must be stable";
    PlantW3Max => "plant_w3_max", Parameter, Fixed, Kind::real_in(BOX.w3.hi, RAD_S, FREQUENCY.0, FREQUENCY.1),
        "Plant set: upper bound of w3; jointly limited: at least plant_w3_min, and the closed loop must be stable";
    PlantZeta1Min => "plant_zeta1_min", Parameter, Fixed, Kind::real_in(BOX.z1.lo, None, DAMPING.0, DAMPING.1),
        "Plant set: lower bound of the first mode's damping; jointly limited: at most plant_zeta1_max, and the closed loop must be stable";
    PlantZeta1Max => "plant_zeta1_max", Parameter, Fixed, Kind::real_in(BOX.z1.hi, None, DAMPING.0, DAMPING.1),
        "Plant set: upper bound of the first mode's damping; jointly limited: at least plant_zeta1_min, and the closed loop must be stable";
    PlantZeta2Min => "plant_zeta2_min", Parameter, Fixed, Kind::real_in(BOX.z2.lo, None, DAMPING.0, DAMPING.1),
        "Plant set: lower bound of the second mode's damping; jointly limited: at most plant_zeta2_max, and the closed loop must be stable";
    PlantZeta2Max => "plant_zeta2_max", Parameter, Fixed, Kind::real_in(BOX.z2.hi, None, DAMPING.0, DAMPING.1),
        "Plant set: upper bound of the second mode's damping; jointly limited: at least plant_zeta2_min, and the closed loop must be stable";
    PlantZeta3Min => "plant_zeta3_min", Parameter, Fixed, Kind::real_in(BOX.z3.lo, None, DAMPING.0, DAMPING.1),
        "Plant set: lower bound of the zero damping; jointly limited: at most plant_zeta3_max, and the closed loop must be stable";
    PlantZeta3Max => "plant_zeta3_max", Parameter, Fixed, Kind::real_in(BOX.z3.hi, None, DAMPING.0, DAMPING.1),
        "Plant set: upper bound of the zero damping; jointly limited: at least plant_zeta3_min, and the closed loop must be stable";
    Detector => "detector", Parameter, Fixed,
        Kind::Enumeration { type_name: "Detector", items: DETECTOR_ITEMS, start: 1 },
        "Which fault detector decides: envelope (Eq. (3), the default) or bank (Eq. (3), and a set-membership test against the plant set during the disturbance transient, where Eq. (3) is blind)";
    BankFloor => "bank_floor", Parameter, Fixed, Kind::real(5e-4, M, ZERO),
        "detector = bank: bound on the filtered sensor noise; a point further than this from what the consistent gains allow is a detection";
    BankMargin => "bank_margin", Parameter, Fixed, Kind::real(1.2, None, ZERO),
        "detector = bank: factor on the half-width of the bank's output band about its centre at the disturbance: covers plants between the vertex shapes";
    BankMarginGrowth => "bank_margin_growth", Parameter, Fixed, Kind::real(6.0, None, ZERO),
        "detector = bank: the factor grows as bank_margin + bank_margin_growth * tau^2, tau the time since disturbance_time in s: the vertex shapes' lightly damped modes drift in phase from a plant between them";
    BankHorizon => "bank_horizon", Parameter, Fixed, Kind::real(0.6, S, ZERO),
        "detector = bank: how long after disturbance_time the bank decides; the open-loop shapes drift apart from the plant's lightly damped modes, so later only Eq. (3) decides";
    EstimateWindow => "estimate_window", Parameter, Fixed, Kind::real(0.4, S, ZERO),
        "detector = bank: earliest time after the first detection at which loop_gain_valid may be set: a change of the fault shows in ym only after the plant's memory, so that a fit of the first points agrees with data that no longer hold (validity itself comes from the data, see estimate_tolerance)";
    LoopGainEstimate => "loop_gain_estimate", Output, Discrete, Kind::real(1.0, None, None),
        "detector = bank: least-squares estimate of ka * ks after the first detection, following a changing fault (see estimate_memory), as of the last communication step; 1 until one is determined; to be used only with loop_gain_valid";
    LoopGainValid => "loop_gain_valid", Output, Discrete, Kind::Boolean { start: false },
        "Whether the data bound the error of loop_gain_estimate within estimate_tolerance (the fit's residual, the estimate's drift, the plant gain's spread in the bank's interval), or stay consistent with the last estimate they bounded; not set while the fault changes faster than the fit follows";
    SensorGainEstimate => "sensor_gain_estimate", Output, Discrete, Kind::real(1.0, None, None),
        "detector = bank: estimate of ks after the first detection, from the same fit, valid with loop_gain_valid; ka is loop_gain_estimate / sensor_gain_estimate; 1 until determined";
    EstimateMemory => "estimate_memory", Parameter, Fixed, Kind::real_in(0.5, S, 1e-3, 100.0),
        "detector = bank: the fault-size fit also runs on two windows after the detection, started this far apart and each restarted after twice this time, so that a fault that changed since the detection is followed once the data determine it (the window's estimate is valid when it agrees with the younger window's within the tolerance)";
    EstimateTolerance => "estimate_tolerance", Parameter, Fixed, Kind::real_in(0.08, None, 0.0, 1.0),
        "detector = bank: loop_gain_valid is set when the bounds the data put on the relative error of loop_gain_estimate add up to at most this: the fit's residual, the estimate's drift, the plant gain's spread within the bank's consistent gains at the detection, and how far the fit misses the recent data";
}

/// Identity and variables of the SchedulingQFT FMU.
pub static INFO: ModelInfo = ModelInfo {
    model_name: "SchedulingQFT",
    model_identifier: "SchedulingQFT",
    description: "Scheduling QFT controller with integrated fault detection \
                  (Jeyasenthil, Lee, Choi 2019): G, Gf and bumpless switching on Eq. (3)",
    author: "fmu-controller",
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
