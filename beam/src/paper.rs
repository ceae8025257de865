//! The paper's problem, one place for every number (docs/reading.md gives the reading):
//! the controllers of Eq. (8)/(9), the specifications (6)/(7), the fault set of
//! section 3.4 and the time-domain scenario and criteria of section 5.3.

use crate::Interval;
use lti::{Factored, Quadratic};

/// Gain of the fault-free controller G, Eq. (8).
pub const NOMINAL_GAIN: f64 = 13.5;
/// Gain of the fault-tolerant controller Gf, Eq. (9).
pub const FAULTY_GAIN: f64 = 83.0;
/// Numerator quadratics shared by G and Gf.
pub const CONTROLLER_ZEROS: [Quadratic; 2] = [
    Quadratic {
        w: 27.89,
        zeta: 0.1992,
    },
    Quadratic {
        w: 233.5,
        zeta: 0.189,
    },
];
/// Denominator quadratics shared by G and Gf.
pub const CONTROLLER_POLES: [Quadratic; 2] = [
    Quadratic {
        w: 188.0,
        zeta: 0.3126,
    },
    Quadratic {
        w: 3490.0,
        zeta: 0.6715,
    },
];
/// The design frequencies of section 3.2 (rad/s).
pub const DESIGN_FREQUENCIES: [f64; 17] = [
    0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 50.0, 71.5, 100.0, 122.0, 500.0,
    1000.0,
];
/// Pole of the disturbance weight `Bd = |jw / (jw + 2.5)|`, Eq. (7).
pub const BD_POLE: f64 = 2.5;
/// Upper end of the disturbance-rejection band, Eq. (7) (rad/s).
pub const BD_MAX_FREQUENCY: f64 = 2.0;
/// M-circle of the robust stability specification, Eq. (6).
pub const M_DB: f64 = 1.6;
/// Range of each of the fault gains ka and ks (section 3.4).
pub const FAULT_RANGE: Interval = Interval { lo: 0.4, hi: 0.6 };
/// Output disturbance step (section 5.3).
pub const DISTURBANCE_AMPLITUDE: f64 = 0.1;
/// Time of the disturbance step (s).
pub const DISTURBANCE_TIME: f64 = 0.5;
/// Onset of the actuator and sensor faults (s).
pub const FAULT_TIME: f64 = 5.0;
/// ka = ks in case (i), and where the ramp of case (ii) ends.
pub const FAULT_GAIN: f64 = 0.5;
/// ka = ks where the ramp of case (ii) starts.
pub const FAULT_RAMP_START_GAIN: f64 = 0.6;
/// Length of the ramp of case (ii) (s; docs/reading.md#scenario).
pub const FAULT_RAMP_DURATION: f64 = 1.0;
/// End of every run (s).
pub const STOP_TIME: f64 = 10.0;
/// The communication step docs/reading.md#step settles on (s).
pub const COMMUNICATION_STEP: f64 = 1e-4;
/// Settle band as a fraction of the disturbance step.
pub const SETTLE_BAND_FRACTION: f64 = 0.05;
/// The settle band in displacement units: 5% of the 0.1 step, written as 0.005 (the
/// product `SETTLE_BAND_FRACTION * DISTURBANCE_AMPLITUDE` rounds one ulp above it).
pub const SETTLE_BAND: f64 = 0.005;
/// Settling requirement after each event (s).
pub const SETTLE_WITHIN: f64 = 2.0;

/// The shared controller structure of Eq. (8)/(9) with gain `gain` and the integrator
/// 1/s (docs/reading.md#integrator).
pub fn controller(gain: f64) -> Factored {
    let mut g = Factored::new(gain).with_s_power(-1);
    for q in CONTROLLER_ZEROS {
        g = g.with_complex_zero(q);
    }
    for q in CONTROLLER_POLES {
        g = g.with_complex_pole(q);
    }
    g
}

/// The disturbance weight `Bd(w) = w / sqrt(w² + 2.5²)`.
pub fn bd(w: f64) -> f64 {
    w / w.hypot(BD_POLE)
}

/// The M-circle bound as a linear magnitude.
pub fn m_linear() -> f64 {
    lti::from_db(M_DB)
}

/// Step response of `Bd(s) = s/(s + pole)` to a disturbance step `amplitude` at
/// `onset`, for `t >= onset`: the pointwise tolerance `amplitude exp(-pole (t - onset))`.
#[inline]
pub fn tolerance_curve(amplitude: f64, pole: f64, onset: f64, t: f64) -> f64 {
    amplitude * (-pole * (t - onset)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_has_integrator_and_paper_terms() {
        let g = controller(NOMINAL_GAIN);
        assert_eq!(g.s_power, -1);
        assert_eq!(g.gain, 13.5);
        assert_eq!(g.complex_zeros.len(), 2);
        assert_eq!(g.relative_degree(), 1);
        // integrator: |G(j w)| w -> 13.5 as w -> 0
        let w = 1e-4;
        assert!((g.freq_response(w).norm() * w - 13.5).abs() < 1e-6);
        assert!((bd(2.5) - 1.0 / 2f64.sqrt()).abs() < 1e-15);
        assert!((m_linear() - 1.2023).abs() < 1e-4);
        assert_eq!(
            tolerance_curve(DISTURBANCE_AMPLITUDE, BD_POLE, DISTURBANCE_TIME, 0.5),
            0.1
        );
        assert_eq!(
            (SETTLE_BAND_FRACTION * DISTURBANCE_AMPLITUDE).to_bits(),
            SETTLE_BAND.to_bits() + 1
        );
    }
}
