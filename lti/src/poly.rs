//! Real polynomials with ascending coefficients.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};

/// A real polynomial, `self.0[i]` is the coefficient of `s^i`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Poly(pub Vec<f64>);

impl Poly {
    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Poly(vec![c])
    }

    /// Degree, ignoring trailing exact zeros; the zero polynomial has degree 0.
    pub fn degree(&self) -> usize {
        self.0.iter().rposition(|&c| c != 0.0).unwrap_or(0)
    }

    /// Horner evaluation at a complex point.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        self.0
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c)
    }

    /// Product of two polynomials.
    pub fn mul(&self, other: &Poly) -> Poly {
        if self.0.is_empty() || other.0.is_empty() {
            return Poly(Vec::new());
        }
        let mut out = vec![0.0; self.0.len() + other.0.len() - 1];
        for (i, &a) in self.0.iter().enumerate() {
            for (o, &b) in out[i..].iter_mut().zip(other.0.iter()) {
                *o += a * b;
            }
        }
        Poly(out)
    }

    /// Sum of two polynomials.
    pub fn add(&self, other: &Poly) -> Poly {
        let n = self.0.len().max(other.0.len());
        let out = (0..n)
            .map(|i| self.0.get(i).copied().unwrap_or(0.0) + other.0.get(i).copied().unwrap_or(0.0))
            .collect();
        Poly(out)
    }

    /// Every coefficient multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Poly {
        Poly(self.0.iter().map(|c| c * k).collect())
    }
}

impl Mul for &Poly {
    type Output = Poly;
    fn mul(self, rhs: &Poly) -> Poly {
        Poly::mul(self, rhs)
    }
}

impl Add for &Poly {
    type Output = Poly;
    fn add(self, rhs: &Poly) -> Poly {
        Poly::add(self, rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_add_eval_match_expanded_forms() {
        // (1 + 2s)(3 - s) = 3 + 5s - 2s^2
        let p = Poly(vec![1.0, 2.0]).mul(&Poly(vec![3.0, -1.0]));
        assert_eq!(p, Poly(vec![3.0, 5.0, -2.0]));
        let q = &p + &Poly(vec![1.0]);
        assert_eq!(q, Poly(vec![4.0, 5.0, -2.0]));
        let s = Complex64::new(0.5, 2.0);
        let direct = 4.0 + 5.0 * s - 2.0 * s * s;
        assert!((q.eval(s) - direct).norm() < 1e-14);
        assert_eq!(q.degree(), 2);
        assert_eq!(Poly(vec![1.0, 0.0, 0.0]).degree(), 0);
    }
}
