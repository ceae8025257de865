//! The switching stability condition, Eq. (4):
//! `|arg(1 + L2) - arg(1 + L1) + arg((D + dD)/D)| < pi/2` for all w and plants.
//!
//! With `L_i = N_i / D_i` the left side is `arg(p2) - arg(p1)` for `p_i = N_i + D_i`,
//! so it is computed as the principal argument of `p2 conj(p1)` (the condition is
//! `Re{p2 conj(p1)} > 0`): no phase unwrapping. The plant denominator is common to
//! both loops and cancels; the controllers' denominators enter through `D_i`.

use crate::family::{PlantFamily, PlantSet};
use lti::{Complex64, Factored};
use serde::Serialize;

/// The condition's value at one frequency (worst over the plant set).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SwitchingPoint {
    /// Frequency (rad/s).
    pub w: f64,
    /// Largest |angle| over plants and loop gains (degrees).
    pub max_deg: f64,
}

/// The condition over a frequency grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Switching {
    /// Largest |angle| (degrees).
    pub max_deg: f64,
    /// Where (rad/s).
    pub w: f64,
    /// For which plant (index into the set).
    pub plant: usize,
    /// Its parameters.
    pub params: Vec<(String, f64)>,
    /// Fault loop gain of loop 1 there.
    pub loop_gain_1: f64,
    /// Fault loop gain of loop 2 there.
    pub loop_gain_2: f64,
    /// Largest |arg((D + dD)/D)| (degrees): 0 when the controllers share their poles.
    pub denominator_term_max_deg: f64,
    /// `max_deg < 90`.
    pub holds: bool,
    /// Per frequency.
    pub curve: Vec<SwitchingPoint>,
}

/// Denominator of a factored controller at `s` (the factored normalization, so its
/// constant term is positive).
fn den(c: &Factored, s: Complex64) -> Complex64 {
    let mut d = s.powi((-c.s_power).max(0));
    for &w in &c.real_poles {
        d *= s / w + 1.0;
    }
    for q in &c.complex_poles {
        d *= q.eval(s);
    }
    d
}

/// Eq. (4) for loops `L1 = k1 P C1` and `L2 = k2 P C2`, every plant of `set`, every
/// pair of loop gains `(k1, k2)` in `gain_pairs`, every frequency of `ws`.
pub fn switching(
    family: &PlantFamily,
    set: &PlantSet,
    c1: &Factored,
    c2: &Factored,
    gain_pairs: &[(f64, f64)],
    ws: &[f64],
) -> Switching {
    let mut best = (f64::NEG_INFINITY, f64::NAN, 0usize, 1.0, 1.0);
    let mut den_max = 0.0f64;
    let mut curve = Vec::with_capacity(ws.len());
    for &w in ws {
        let s = Complex64::new(0.0, w);
        let (g1, g2) = (c1.eval(s), c2.eval(s));
        let (d1, d2) = (den(c1, s), den(c2, s));
        let dd = d2 * d1.conj();
        den_max = den_max.max(dd.arg().abs().to_degrees());
        let mut here = f64::NEG_INFINITY;
        for (i, p) in set.plants.iter().enumerate() {
            let pv = family.eval(p, s);
            for &(k1, k2) in gain_pairs {
                let one1 = 1.0 + pv * g1 * k1;
                let one2 = 1.0 + pv * g2 * k2;
                // arg(p2 conj p1) with p_i = D_i (1 + L_i), the plant denominator cancelling
                let z = one2 * one1.conj() * dd;
                let a = z.arg().abs().to_degrees();
                if a > here {
                    here = a;
                }
                if a > best.0 {
                    best = (a, w, i, k1, k2);
                }
            }
        }
        curve.push(SwitchingPoint { w, max_deg: here });
    }
    Switching {
        max_deg: best.0,
        w: best.1,
        plant: best.2,
        params: set.describe(best.2),
        loop_gain_1: best.3,
        loop_gain_2: best.4,
        denominator_term_max_deg: den_max,
        holds: best.0 < 90.0,
        curve,
    }
}
