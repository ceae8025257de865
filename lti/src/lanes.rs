//! Many SISO zero-order-hold models of one order stepped on the same input,
//! stored lane by lane: each coefficient of every model side by side, so that
//! one update runs across the models in vector lanes.
//!
//! Each model's arithmetic is that of [`SisoStepper::step_then_state_output`]
//! (the same products and sums in the same order, no fused multiply-add), so
//! the results are the same bit for bit; only the layout differs.

use crate::{LtiError, SisoStepper, MAX_ORDER};

/// Models per block of the update: 4 doubles fill two SSE2 or one AVX register
/// per state; the lanes are padded to a multiple of it with zero models.
pub const LANE_BLOCK: usize = 4;

/// The models' coefficients by lane. A state vector holds `order * lanes()`
/// values, state `i` of model `s` at [`StepperLanes::state_index`]`(lanes(), s, i)`
/// (`i * lanes() + s`).
#[derive(Clone, Debug, PartialEq)]
pub struct StepperLanes {
    n: usize,
    models: usize,
    lanes: usize,
    h: f64,
    /// `Ad[i][j]` of model `s` at `(j * n + i) * lanes + s`.
    ad: Vec<f64>,
    /// `Bd[i]` and `C[i]` of model `s` at `i * lanes + s`.
    bd: Vec<f64>,
    c: Vec<f64>,
}

impl StepperLanes {
    /// The lanes of `steppers`, all of one order and step size.
    pub fn new(steppers: &[&SisoStepper]) -> Result<Self, LtiError> {
        let Some(first) = steppers.first() else {
            return Err(LtiError::Dimension {
                what: "stepper lanes",
                detail: "no model".to_owned(),
            });
        };
        let (n, h) = (first.order(), first.step_size());
        if let Some(other) = steppers
            .iter()
            .find(|s| s.order() != n || s.step_size() != h)
        {
            return Err(LtiError::Dimension {
                what: "stepper lanes",
                detail: format!(
                    "order {} at step {} beside order {n} at step {h}",
                    other.order(),
                    other.step_size()
                ),
            });
        }
        let models = steppers.len();
        let lanes = Self::lanes_for(models);
        let mut ad = vec![0.0; n * n * lanes];
        let mut bd = vec![0.0; n * lanes];
        let mut c = vec![0.0; n * lanes];
        for (s, st) in steppers.iter().enumerate() {
            let (columns, b, out) = st.coefficients();
            for (k, &a) in columns.iter().enumerate() {
                ad[k * lanes + s] = a;
            }
            for i in 0..n {
                bd[i * lanes + s] = b[i];
                c[i * lanes + s] = out[i];
            }
        }
        Ok(StepperLanes {
            n,
            models,
            lanes,
            h,
            ad,
            bd,
            c,
        })
    }

    /// Number of states of each model.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Number of models (the lanes beyond them hold zero models).
    pub fn models(&self) -> usize {
        self.models
    }

    /// Number of lanes: the models rounded up to a multiple of [`LANE_BLOCK`].
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// Where state `i` of model `s` is in a state vector of `lanes` lanes.
    #[inline]
    pub fn state_index(lanes: usize, s: usize, i: usize) -> usize {
        i * lanes + s
    }

    /// The lanes that hold `models` models.
    pub fn lanes_for(models: usize) -> usize {
        models.div_ceil(LANE_BLOCK) * LANE_BLOCK
    }

    /// The step size the models were discretized with.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Steps every model: `x <- Ad x + Bd u`, then `y = C x` at the new state,
    /// `x` holding `order * lanes` values and `y` `lanes`. Slices of other
    /// lengths leave both as they are.
    #[inline]
    pub fn step_then_state_output(&self, x: &mut [f64], y: &mut [f64], u: f64) {
        if x.len() != self.n * self.lanes || y.len() != self.lanes || self.n > MAX_ORDER {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU supports AVX (checked just above).
                unsafe { self.step_avx(x, y, u) };
                return;
            }
        }
        self.step_any(x, y, u);
    }

    /// [`StepperLanes::step_then_state_output`] compiled for AVX (without FMA:
    /// the products and sums round as the scalar ones do).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn step_avx(&self, x: &mut [f64], y: &mut [f64], u: f64) {
        self.step_any(x, y, u);
    }

    #[inline(always)]
    fn step_any(&self, x: &mut [f64], y: &mut [f64], u: f64) {
        match self.n {
            1 => self.step_fixed::<1>(x, y, u),
            2 => self.step_fixed::<2>(x, y, u),
            3 => self.step_fixed::<3>(x, y, u),
            4 => self.step_fixed::<4>(x, y, u),
            5 => self.step_fixed::<5>(x, y, u),
            6 => self.step_fixed::<6>(x, y, u),
            _ => self.step_dyn(x, y, u),
        }
    }

    /// One block of [`LANE_BLOCK`] models at a time, order `N`; row `i` sums
    /// `bd_i u + ad_i0 x_0 + ad_i1 x_1 + ...` in that order, and the output
    /// `0 + c_0 x_0 + c_1 x_1 + ...`, as [`SisoStepper`] does. (Measured: a
    /// layout contiguous block by block made the compiler shuffle lanes and
    /// ran slower than these strided rows.)
    #[inline(always)]
    fn step_fixed<const N: usize>(&self, x: &mut [f64], y: &mut [f64], u: f64) {
        const W: usize = LANE_BLOCK;
        let l = self.lanes;
        for s in (0..l).step_by(W) {
            let mut old = [[0.0f64; W]; N];
            let mut next = [[0.0f64; W]; N];
            for i in 0..N {
                let (xi, bi) = (
                    &x[i * l + s..i * l + s + W],
                    &self.bd[i * l + s..i * l + s + W],
                );
                for w in 0..W {
                    old[i][w] = xi[w];
                    next[i][w] = bi[w] * u;
                }
            }
            for (j, xj) in old.iter().enumerate() {
                for (i, ni) in next.iter_mut().enumerate() {
                    let a = &self.ad[(j * N + i) * l + s..(j * N + i) * l + s + W];
                    for w in 0..W {
                        ni[w] += a[w] * xj[w];
                    }
                }
            }
            let mut out = [0.0f64; W];
            for (i, ni) in next.iter().enumerate() {
                let ci = &self.c[i * l + s..i * l + s + W];
                for w in 0..W {
                    out[w] += ci[w] * ni[w];
                }
                x[i * l + s..i * l + s + W].copy_from_slice(ni);
            }
            y[s..s + W].copy_from_slice(&out);
        }
    }

    /// Any order, model by model.
    fn step_dyn(&self, x: &mut [f64], y: &mut [f64], u: f64) {
        let (n, l) = (self.n, self.lanes);
        let mut next = [0.0f64; MAX_ORDER];
        for s in 0..l {
            for (i, nx) in next.iter_mut().enumerate().take(n) {
                *nx = self.bd[i * l + s] * u;
            }
            for j in 0..n {
                let xj = x[j * l + s];
                for (i, nx) in next.iter_mut().enumerate().take(n) {
                    *nx += self.ad[(j * n + i) * l + s] * xj;
                }
            }
            let mut out = 0.0;
            for (i, nx) in next.iter().enumerate().take(n) {
                out += self.c[i * l + s] * nx;
                x[i * l + s] = *nx;
            }
            y[s] = out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{StateSpace, ZohCache};
    use nalgebra::{DMatrix, DVector};

    fn model(w: f64, zeta: f64, order4: bool) -> ZohCache {
        let n = if order4 { 4 } else { 2 };
        let mut a = DMatrix::zeros(n, n);
        for k in (0..n).step_by(2) {
            let wk = w * (1.0 + k as f64);
            a[(k, k + 1)] = 1.0;
            a[(k + 1, k)] = -wk * wk;
            a[(k + 1, k + 1)] = -2.0 * zeta * wk;
        }
        let b = DMatrix::from_fn(n, 1, |i, _| if i % 2 == 1 { 1.0 } else { 0.0 });
        let c = DMatrix::from_fn(1, n, |_, j| 1.0 + j as f64 * 0.25);
        let ss = StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).unwrap();
        ZohCache::new(ss).unwrap()
    }

    /// The lanes give each model's scalar results bit for bit, padding included.
    #[test]
    fn lanes_step_as_the_scalar_steppers_do() {
        for (order4, count) in [(true, 13), (false, 8), (true, 1), (true, 65)] {
            let mut caches: Vec<ZohCache> = (0..count)
                .map(|k| model(30.0 + k as f64, 0.03 + 0.001 * k as f64, order4))
                .collect();
            let steppers: Vec<SisoStepper> = caches
                .iter_mut()
                .map(|c| c.stepper(1e-4).unwrap().clone())
                .collect();
            let refs: Vec<&SisoStepper> = steppers.iter().collect();
            let lanes = StepperLanes::new(&refs).unwrap();
            assert_eq!(lanes.lanes() % LANE_BLOCK, 0);
            let n = lanes.order();
            let mut x = vec![0.0; n * lanes.lanes()];
            let mut y = vec![0.0; lanes.lanes()];
            let mut scalar: Vec<DVector<f64>> = vec![DVector::zeros(n); count];
            for k in 0..3000 {
                let u = (k as f64 * 0.01).sin() + if k > 100 { 0.5 } else { 0.0 };
                lanes.step_then_state_output(&mut x, &mut y, u);
                for (s, xs) in scalar.iter_mut().enumerate() {
                    let ys = steppers[s].step_then_state_output(xs.as_mut_slice(), u);
                    assert_eq!(ys.to_bits(), y[s].to_bits(), "model {s} step {k}");
                    for i in 0..n {
                        let at = StepperLanes::state_index(lanes.lanes(), s, i);
                        assert_eq!(xs[i].to_bits(), x[at].to_bits());
                    }
                }
                assert!(y[count..].iter().all(|&v| v == 0.0));
            }
        }
    }

    #[test]
    fn lanes_refuse_mixed_orders() {
        let mut a = model(30.0, 0.03, true);
        let mut b = model(30.0, 0.03, false);
        let (sa, sb) = (
            a.stepper(1e-4).unwrap().clone(),
            b.stepper(1e-4).unwrap().clone(),
        );
        let e = StepperLanes::new(&[&sa, &sb]).unwrap_err().to_string();
        assert!(e.contains("order 2") && e.contains("order 4"), "{e}");
        assert!(StepperLanes::new(&[]).is_err());
    }
}
