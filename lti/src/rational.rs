//! Transfer functions as a ratio of polynomials, the form stability checks need.

use crate::Poly;

/// `num(s) / den(s)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Rational {
    /// Numerator, ascending powers of s.
    pub num: Poly,
    /// Denominator, ascending powers of s.
    pub den: Poly,
}

impl Rational {
    /// Whether the closed loop `1 + kappa * self * controller = 0` has all roots in the
    /// open left half plane, from the characteristic polynomial `Dp Dc + kappa Np Nc`.
    /// Roots that cannot be computed count as unstable.
    pub fn closed_loop_stable(&self, controller: &Rational, kappa: f64) -> bool {
        let char_poly = self
            .den
            .mul(&controller.den)
            .add(&self.num.mul(&controller.num).scaled(kappa));
        let Ok(roots) = char_poly.roots() else {
            return false;
        };
        let scale = roots.iter().map(|r| r.norm()).fold(1.0f64, f64::max);
        roots.iter().all(|r| r.re < -1e-10 * scale)
    }
}
