//! Eigenvalues and polynomial roots with a bounded iteration.
//!
//! nalgebra's `complex_eigenvalues()` runs the Schur iteration without limit, and it
//! never ends on some input (non-finite entries, some badly scaled matrices). Every
//! eigenvalue in the workspace is computed here instead, so no caller can hang.

use crate::{LtiError, Poly};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Iteration limit of the Schur decomposition; a 9-state loop converges in a few dozen.
pub const SCHUR_ITERATIONS: usize = 10_000;

/// Eigenvalues of a square real matrix from its real Schur form, refusing non-finite
/// entries and giving up after [`SCHUR_ITERATIONS`]. When the iteration converges
/// the values are bit for bit those of nalgebra's unbounded `complex_eigenvalues()`
/// (the same decomposition with the same tolerance, `f64::EPSILON`).
pub fn complex_eigenvalues_bounded(m: &DMatrix<f64>) -> Result<Vec<Complex64>, LtiError> {
    if !m.is_square() {
        return Err(LtiError::Dimension {
            what: "eigenvalues",
            detail: format!("the matrix is {}x{}, must be square", m.nrows(), m.ncols()),
        });
    }
    // nalgebra's eigenvalue extraction underflows `dim - 1` on an empty matrix.
    if m.is_empty() {
        return Ok(Vec::new());
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(LtiError::NonFinite {
            what: "eigenvalues: the matrix",
        });
    }
    match nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, SCHUR_ITERATIONS) {
        Some(schur) => Ok(schur.complex_eigenvalues().iter().copied().collect()),
        None => Err(LtiError::NoConvergence {
            what: "Schur decomposition",
            iterations: SCHUR_ITERATIONS,
        }),
    }
}

impl Poly {
    /// Roots from the eigenvalues of the companion matrix, after scaling `s` by the
    /// geometric mean root magnitude so the coefficients are of comparable size.
    /// Exact zero low-order coefficients give roots at the origin.
    pub fn roots(&self) -> Result<Vec<Complex64>, LtiError> {
        let c: Vec<f64> = self.0.clone();
        let deg = self.degree();
        // leading zeros (roots at the origin)
        let low = c.iter().position(|&x| x != 0.0).unwrap_or(0);
        let mut roots = vec![Complex64::new(0.0, 0.0); low.min(deg)];
        if deg <= low {
            return Ok(roots);
        }
        let c = &c[low..=deg];
        let m = c.len() - 1;
        let scale = (c[0] / c[m]).abs().powf(1.0 / m as f64);
        let scale = if scale.is_finite() && scale > 0.0 {
            scale
        } else {
            1.0
        };
        // coefficients of p(scale * z), made monic
        let mut sc: Vec<f64> = c
            .iter()
            .enumerate()
            .map(|(i, x)| x * scale.powi(i as i32))
            .collect();
        let lead = sc[m];
        for x in sc.iter_mut() {
            *x /= lead;
        }
        let mut comp = DMatrix::<f64>::zeros(m, m);
        for i in 1..m {
            comp[(i, i - 1)] = 1.0;
        }
        for i in 0..m {
            comp[(i, m - 1)] = -sc[i];
        }
        roots.extend(
            complex_eigenvalues_bounded(&comp)?
                .iter()
                .map(|z| z * scale),
        );
        Ok(roots)
    }
}
