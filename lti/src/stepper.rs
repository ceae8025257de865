//! Allocation-free SISO time stepping of zero-order-hold models.

use crate::{Discrete, LtiError, StateSpace};

/// Largest order the stepper handles; its update uses a stack buffer of this size.
pub const MAX_ORDER: usize = 32;

/// Hot-path SISO stepper: flat row-major arrays, no allocation per step.
///
/// The state slice passed to [`SisoStepper::step`] and [`SisoStepper::output`] must
/// have exactly [`SisoStepper::order`] entries; extra entries are ignored and missing
/// ones are treated as absent.
#[derive(Clone, Debug, PartialEq)]
pub struct SisoStepper {
    n: usize,
    h: f64,
    /// `Ad` by columns: the update adds `x_j` times column `j` to all rows at
    /// once, which vectorizes without shuffles.
    ad_columns: Vec<f64>,
    bd: Vec<f64>,
    c: Vec<f64>,
    d: f64,
}

impl SisoStepper {
    /// Requires one input, one output and order at most [`MAX_ORDER`].
    pub fn new(d: &Discrete) -> Result<Self, LtiError> {
        let n = d.ad.nrows();
        if d.bd.ncols() != 1 || d.c.nrows() != 1 {
            return Err(LtiError::NotSiso {
                what: "stepper system",
                inputs: d.bd.ncols(),
                outputs: d.c.nrows(),
            });
        }
        if n > MAX_ORDER {
            return Err(LtiError::OrderTooLarge {
                order: n,
                max: MAX_ORDER,
            });
        }
        if d.ad.ncols() != n || d.bd.nrows() != n || d.c.ncols() != n || d.d.shape() != (1, 1) {
            return Err(LtiError::Dimension {
                what: "stepper system",
                detail: format!(
                    "Ad {:?}, Bd {:?}, C {:?}, D {:?}",
                    d.ad.shape(),
                    d.bd.shape(),
                    d.c.shape(),
                    d.d.shape()
                ),
            });
        }
        let mut ad_columns = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                ad_columns.push(d.ad[(i, j)]);
            }
        }
        Ok(SisoStepper {
            n,
            h: d.h,
            ad_columns,
            bd: d.bd.iter().copied().collect(),
            c: d.c.iter().copied().collect(),
            d: d.d[(0, 0)],
        })
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The step size the model was discretized with.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// `Ad` by columns, `Bd` and `C`.
    pub fn coefficients(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.ad_columns, &self.bd, &self.c)
    }

    /// `C x + D u`.
    #[inline]
    pub fn output(&self, x: &[f64], u: f64) -> f64 {
        affine(&self.c, x, self.d * u)
    }

    /// `x <- Ad x + Bd u`, with `u` held over the step.
    #[inline]
    pub fn step(&self, x: &mut [f64], u: f64) {
        // Fixed sizes unroll completely; the paper's plant is order 4, the controller 5.
        match self.n {
            0 => {}
            1 => step_fixed::<1>(&self.ad_columns, &self.bd, x, u),
            2 => step_fixed::<2>(&self.ad_columns, &self.bd, x, u),
            3 => step_fixed::<3>(&self.ad_columns, &self.bd, x, u),
            4 => step_fixed::<4>(&self.ad_columns, &self.bd, x, u),
            5 => step_fixed::<5>(&self.ad_columns, &self.bd, x, u),
            6 => step_fixed::<6>(&self.ad_columns, &self.bd, x, u),
            7 => step_fixed::<7>(&self.ad_columns, &self.bd, x, u),
            8 => step_fixed::<8>(&self.ad_columns, &self.bd, x, u),
            n => step_dyn(n, &self.ad_columns, &self.bd, x, u),
        }
    }

    /// `x <- Ad x + Bd u`, then `C x` at the new state (no `D` term: the input
    /// there is not known yet), from the new state before it is stored: for a
    /// strictly proper system whose output is due right after the step.
    #[inline]
    pub fn step_then_state_output(&self, x: &mut [f64], u: f64) -> f64 {
        match self.n {
            1 => step_output_fixed::<1>(self, x, u),
            2 => step_output_fixed::<2>(self, x, u),
            3 => step_output_fixed::<3>(self, x, u),
            4 => step_output_fixed::<4>(self, x, u),
            5 => step_output_fixed::<5>(self, x, u),
            6 => step_output_fixed::<6>(self, x, u),
            7 => step_output_fixed::<7>(self, x, u),
            8 => step_output_fixed::<8>(self, x, u),
            _ => {
                self.step(x, u);
                affine(&self.c, x, 0.0)
            }
        }
    }

    /// The output at the start of the step, then the state update: one call per
    /// communication step for a system whose input is held over the step.
    #[inline]
    pub fn output_then_step(&self, x: &mut [f64], u: f64) -> f64 {
        let y = self.output(x, u);
        self.step(x, u);
        y
    }
}

/// `start + c · x`, summed in index order: the output of a SISO model, unrolled
/// for the orders [`SisoStepper::step`] unrolls.
#[inline]
pub fn affine(c: &[f64], x: &[f64], start: f64) -> f64 {
    match c.len() {
        1 => affine_fixed::<1>(c, x, start),
        2 => affine_fixed::<2>(c, x, start),
        3 => affine_fixed::<3>(c, x, start),
        4 => affine_fixed::<4>(c, x, start),
        5 => affine_fixed::<5>(c, x, start),
        6 => affine_fixed::<6>(c, x, start),
        7 => affine_fixed::<7>(c, x, start),
        8 => affine_fixed::<8>(c, x, start),
        _ => affine_dyn(c, x, start),
    }
}

#[inline]
fn affine_fixed<const N: usize>(c: &[f64], x: &[f64], start: f64) -> f64 {
    match (c.first_chunk::<N>(), x.first_chunk::<N>()) {
        (Some(c), Some(x)) => c.iter().zip(x).fold(start, |acc, (c, x)| acc + c * x),
        _ => affine_dyn(c, x, start),
    }
}

fn affine_dyn(c: &[f64], x: &[f64], start: f64) -> f64 {
    c.iter().zip(x).fold(start, |acc, (c, x)| acc + c * x)
}

#[inline]
fn step_fixed<const N: usize>(ad_columns: &[f64], bd: &[f64], x: &mut [f64], u: f64) {
    match (x.first_chunk_mut::<N>(), bd.first_chunk::<N>()) {
        (Some(x), Some(bd)) if ad_columns.len() >= N * N => *x = next_state(ad_columns, bd, x, u),
        _ => step_dyn(N, ad_columns, bd, x, u),
    }
}

/// [`SisoStepper::step_then_state_output`] for order `N`.
#[inline]
fn step_output_fixed<const N: usize>(s: &SisoStepper, x: &mut [f64], u: f64) -> f64 {
    match (
        x.first_chunk_mut::<N>(),
        s.bd.first_chunk::<N>(),
        s.c.first_chunk::<N>(),
    ) {
        (Some(x), Some(bd), Some(c)) if s.ad_columns.len() >= N * N => {
            let next = next_state(&s.ad_columns, bd, x, u);
            *x = next;
            c.iter().zip(&next).fold(0.0, |acc, (c, x)| acc + c * x)
        }
        _ => {
            step_dyn(N, &s.ad_columns, &s.bd, x, u);
            affine(&s.c, x, 0.0)
        }
    }
}

/// `Ad x + Bd u` for order `N`, `ad_columns` holding at least `N * N` values.
/// With N fixed every index below is known in range: the unrolled update keeps
/// no length checks. Row i sums `bd_i u + ad_i0 x_0 + ad_i1 x_1 + ...` in that
/// order, column by column.
#[inline(always)]
fn next_state<const N: usize>(ad_columns: &[f64], bd: &[f64; N], x: &[f64; N], u: f64) -> [f64; N] {
    let mut next = [0.0f64; N];
    for (nx, b) in next.iter_mut().zip(bd) {
        *nx = b * u;
    }
    for (j, xj) in x.iter().enumerate() {
        for (i, nx) in next.iter_mut().enumerate() {
            *nx += ad_columns[j * N + i] * xj;
        }
    }
    next
}

#[inline]
fn step_dyn(n: usize, ad_columns: &[f64], bd: &[f64], x: &mut [f64], u: f64) {
    let mut next = [0.0f64; MAX_ORDER];
    for (nx, b) in next.iter_mut().zip(bd) {
        *nx = b * u;
    }
    for (column, xj) in ad_columns.chunks_exact(n).zip(x.iter()) {
        for (nx, a) in next.iter_mut().zip(column) {
            *nx += a * xj;
        }
    }
    for (xi, nx) in x.iter_mut().zip(&next[..n]) {
        *xi = *nx;
    }
}

/// A SISO system discretized lazily and cached per step size (recomputed only when h changes).
#[derive(Clone, Debug)]
pub struct ZohCache {
    ss: StateSpace,
    stepper: Option<SisoStepper>,
    discretizations: usize,
}

impl ZohCache {
    /// Requires a SISO system of order at most [`MAX_ORDER`].
    pub fn new(ss: StateSpace) -> Result<Self, LtiError> {
        ss.check_siso("cached system")?;
        if ss.order() > MAX_ORDER {
            return Err(LtiError::OrderTooLarge {
                order: ss.order(),
                max: MAX_ORDER,
            });
        }
        Ok(ZohCache {
            ss,
            stepper: None,
            discretizations: 0,
        })
    }

    /// The stepper for step size `h`, discretizing only if `h` differs from the cached one.
    #[inline]
    pub fn stepper(&mut self, h: f64) -> Result<&SisoStepper, LtiError> {
        if !matches!(&self.stepper, Some(s) if s.h == h) {
            return self.rediscretize(h);
        }
        self.stepper.as_ref().ok_or(LtiError::NonFinite {
            what: "cached discretization",
        })
    }

    /// The slow path of [`ZohCache::stepper`], kept out of line so the per-step
    /// call stays small.
    #[cold]
    #[inline(never)]
    fn rediscretize(&mut self, h: f64) -> Result<&SisoStepper, LtiError> {
        let st = SisoStepper::new(&self.ss.discretize(h)?)?;
        self.discretizations += 1;
        Ok(self.stepper.insert(st))
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.ss.order()
    }

    /// The continuous system.
    pub fn continuous(&self) -> &StateSpace {
        &self.ss
    }

    /// How many times a discretization has been computed (for diagnostics).
    pub fn discretizations(&self) -> usize {
        self.discretizations
    }
}
