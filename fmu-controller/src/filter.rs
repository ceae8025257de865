//! The residual's low-pass: `yf(t_k) = a yf(t_(k-1)) + (1 - a) ym(t_k)` with
//! `a = exp(-(t_k - t_(k-1)) / tau)`, the first-order lag `tau yf' = ym - yf`
//! over each communication step. Sensor noise that is independent from point to
//! point shrinks by `sqrt((1 - a) / (1 + a))` (0.32 for tau = 5 h), so a lower
//! floor holds the same false-alarm rate, at a lag of about tau.
//!
//! The weights are positive and sum to at most 1, so `|yf(t)|` never exceeds the
//! largest `|ym|` since the filter started; weights older than `window` add at
//! most `exp(-window / tau)` of it. A y_max envelope widened by `window` therefore
//! still bounds the filtered fault-free residual.

use std::cell::Cell;

/// The filter's committed value and its time, plus a cache of the last factor.
#[derive(Clone, Debug)]
pub struct LowPass {
    tau: f64,
    /// `(t, yf(t))` at the last committed communication point.
    last: Option<(f64, f64)>,
    /// `(dt, a)` of the last evaluation: steps are usually all the same.
    factor: Cell<(f64, f64)>,
}

impl LowPass {
    /// A filter with time constant `tau` (0: the identity), at rest (0) at
    /// `start`: the loop the y_max envelope describes is at rest until the
    /// disturbance, and a filter started from the first, unfiltered `ym` would
    /// compare one sample of raw noise with the floor.
    pub fn new(tau: f64, start: f64) -> Self {
        LowPass {
            tau,
            last: Some((start, 0.0)),
            factor: Cell::new((f64::NAN, 0.0)),
        }
    }

    fn factor(&self, dt: f64) -> f64 {
        let (cached_dt, a) = self.factor.get();
        if cached_dt == dt {
            return a;
        }
        let a = (-dt.max(0.0) / self.tau).exp();
        self.factor.set((dt, a));
        a
    }

    /// The filtered value at `t` with the input `ym` there; pure in the committed state.
    pub fn at(&self, t: f64, ym: f64) -> f64 {
        match self.last {
            Some((tp, yp)) if self.tau > 0.0 => {
                let a = self.factor(t - tp);
                a * yp + (1.0 - a) * ym
            }
            _ => ym,
        }
    }

    /// Makes `(t, yf)` the committed value (at `fmi2DoStep`).
    pub fn commit(&mut self, t: f64, yf: f64) {
        self.last = Some((t, yf));
    }

    /// The committed state as two numbers.
    pub fn saved(&self) -> [f64; 2] {
        self.last.map_or([f64::NAN; 2], |(t, y)| [t, y])
    }

    /// Restores [`LowPass::saved`] output.
    pub fn restore(&mut self, saved: [f64; 2]) -> Result<(), String> {
        self.last = match saved {
            [t, y] if t.is_nan() && y.is_nan() => None,
            [t, y] if t.is_finite() && y.is_finite() => Some((t, y)),
            _ => return Err("FMU state: the residual filter's value is not finite".to_owned()),
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_is_the_first_order_lag_at_the_points() {
        let (tau, h): (f64, f64) = (5e-4, 1e-4);
        let mut f = LowPass::new(tau, 0.0);
        let mut t = 0.0;
        // at rest at the start: the first sample does not pass through raw
        assert_eq!(f.at(t, 1.0), 0.0);
        for k in 1..=50 {
            t = k as f64 * h;
            let y = f.at(t, 1.0);
            f.commit(t, y);
            // unit step held from just after 0: 1 - exp(-t / tau), exact per step
            let exact = 1.0 - (-t / tau).exp();
            assert!((y - exact).abs() < 1e-14, "k = {k}: {y} vs {exact}");
        }
    }

    #[test]
    fn zero_tau_is_the_identity_and_noise_shrinks_as_documented() {
        let f = LowPass::new(0.0, 0.0);
        assert_eq!(f.at(1.0, 0.25), 0.25);
        // variance of the AR(1) output for unit white input: (1 - a) / (1 + a)
        let (tau, h): (f64, f64) = (5e-4, 1e-4);
        let a = (-h / tau).exp();
        let mut f = LowPass::new(tau, 0.0);
        let mut rng = 0x2545_f491_4f6c_dd1d_u64;
        let (mut sum2, n) = (0.0, 200_000);
        for k in 0..n {
            // xorshift + Box-Muller-free: sum of 12 uniforms - 6 is ~N(0, 1)
            let mut g = -6.0;
            for _ in 0..12 {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                g += (rng >> 11) as f64 / (1u64 << 53) as f64;
            }
            let t = k as f64 * h;
            let y = f.at(t, g);
            f.commit(t, y);
            if k > 100 {
                sum2 += y * y;
            }
        }
        let var = sum2 / (n - 101) as f64;
        let expected = (1.0 - a) / (1.0 + a);
        // 200k correlated samples (correlation time 5 steps): a few percent.
        assert!((var / expected - 1.0).abs() < 0.05, "{var} vs {expected}");
    }

    #[test]
    fn saved_state_round_trips_and_bad_values_are_refused() {
        let mut f = LowPass::new(1e-3, 0.0);
        assert_eq!(f.saved(), [0.0, 0.0]);
        f.commit(0.5, 0.125);
        let s = f.saved();
        let mut g = LowPass::new(1e-3, 0.0);
        g.restore(s).unwrap();
        assert_eq!(g.at(0.6, 1.0), f.at(0.6, 1.0));
        assert!(g.restore([f64::NAN, 1.0]).is_err());
        assert!(g.restore([0.0, f64::INFINITY]).is_err());
    }
}
