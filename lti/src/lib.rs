//! The one LTI vocabulary of the workspace: transfer functions in factored (QFT) and
//! rational form, polynomials and their roots, state space, realization, exact
//! zero-order hold, frequency response and dB.
//!
//! The factored form follows the QFT literature: a gain times first-order terms
//! `(s/w + 1)` and quadratic terms `(s²/w² + 2ζ s/w + 1)`, with an optional power of
//! `s`. From that one object come the frequency response, the polynomials
//! ([`Factored::rational`]), a well-conditioned state-space realization (a cascade of
//! first- and second-order sections) and, through [`StateSpace::discretize`], the
//! exact zero-order-hold model used by the time-domain steppers. Eigenvalues and
//! roots go through [`complex_eigenvalues_bounded`], whose iteration cannot hang.

mod decibel;
mod eigen;
mod factored;
mod lanes;
mod poly;
mod rational;
mod state_space;
mod stepper;

pub use decibel::{db, from_db};
pub use eigen::{complex_eigenvalues_bounded, SCHUR_ITERATIONS};
pub use factored::{Factored, Quadratic};
pub use lanes::{StepperLanes, LANE_BLOCK};
pub use num_complex::Complex64;
pub use poly::Poly;
pub use rational::Rational;
pub use state_space::{Discrete, StateSpace};
pub use stepper::{affine, SisoStepper, ZohCache, MAX_ORDER};

/// Everything that can go wrong building, combining or discretizing a system.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum LtiError {
    /// A parameter is not finite or out of its admissible range.
    #[error("invalid {what}: {value} ({reason})")]
    InvalidParameter {
        /// Which quantity, e.g. "complex pole 2 natural frequency w".
        what: String,
        /// The offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// More zeros than poles: no state-space realization exists.
    #[error("transfer function is improper: {zeros} zeros but only {poles} poles")]
    Improper {
        /// Numerator degree.
        zeros: usize,
        /// Denominator degree.
        poles: usize,
    },
    /// The operation needs a single-input single-output system.
    #[error(
        "{what} must be single-input single-output, has {inputs} inputs and {outputs} outputs"
    )]
    NotSiso {
        /// Which system.
        what: &'static str,
        /// Number of inputs.
        inputs: usize,
        /// Number of outputs.
        outputs: usize,
    },
    /// Matrix dimensions do not fit together.
    #[error("dimension mismatch in {what}: {detail}")]
    Dimension {
        /// Which operation or matrix.
        what: &'static str,
        /// What did not match.
        detail: String,
    },
    /// The feedback loop has no well-defined solution (1 + Dp Dc singular).
    #[error("feedback loop is algebraically ill-posed: det(I + Dc Dp) = {det}")]
    IllPosedLoop {
        /// The determinant found.
        det: f64,
    },
    /// The step size for discretization is not a positive finite number.
    #[error("invalid step size h = {h}: must be positive and finite")]
    InvalidStep {
        /// The step size given.
        h: f64,
    },
    /// The system order exceeds what the allocation-free stepper supports.
    #[error("system order {order} exceeds the stepper's limit of {max}")]
    OrderTooLarge {
        /// The order of the system.
        order: usize,
        /// The supported maximum.
        max: usize,
    },
    /// A computation produced non-finite numbers.
    #[error("{what} produced non-finite values")]
    NonFinite {
        /// Which computation.
        what: &'static str,
    },
    /// An iteration did not converge within its limit.
    #[error("{what} did not converge within {iterations} iterations")]
    NoConvergence {
        /// Which iteration.
        what: &'static str,
        /// The limit.
        iterations: usize,
    },
}
