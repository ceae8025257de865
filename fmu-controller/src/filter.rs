//! The residual's low-pass and the clock of committed communication points.
//!
//! The filter is `yf(t_k) = a yf(t_(k-1)) + (1 - a) ym(t_k)` with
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

/// Times this close (relative) are the same communication point: the FMU's
/// `t + h` and the importer's `k h` differ by rounding only.
const SAME_POINT: f64 = 1e-12;

/// The last committed communication point and the step taken from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    t: f64,
    step: Option<f64>,
}

impl Clock {
    /// Nothing committed yet: the start time.
    pub fn new(start: f64) -> Self {
        Clock {
            t: start,
            step: None,
        }
    }

    /// The communication point `t` names and the time since the committed one. A
    /// time within rounding of `t_c + h` is that point exactly, so every
    /// evaluation at one point sees the same time and step whatever arithmetic
    /// the importer used to reach it, and a restored state evaluates as the
    /// original did.
    pub fn point(&self, t: f64) -> (f64, f64) {
        match self.step {
            Some(h) => {
                let next = self.t + h;
                if (t - next).abs() <= SAME_POINT * t.abs().max(1.0) {
                    (next, h)
                } else {
                    (t, t - self.t)
                }
            }
            None => (t, t - self.t),
        }
    }

    /// Makes `t` (the importer's communication point) the committed point, with
    /// the step `h` about to be taken.
    pub fn commit(&mut self, t: f64, h: f64) {
        *self = Clock { t, step: Some(h) };
    }

    /// The step taken from the committed point (none before the first step).
    pub fn step(&self) -> Option<f64> {
        self.step
    }

    /// As two numbers (the step NaN before the first step).
    pub fn saved(&self) -> [f64; 2] {
        [self.t, self.step.unwrap_or(f64::NAN)]
    }

    /// Restores [`Clock::saved`] output.
    pub fn restore(saved: [f64; 2]) -> Result<Self, String> {
        match saved {
            [t, h] if t.is_finite() && h.is_nan() => Ok(Clock { t, step: None }),
            [t, h] if t.is_finite() && h.is_finite() && h > 0.0 => Ok(Clock { t, step: Some(h) }),
            _ => Err("FMU state: the committed time or step is not valid".to_owned()),
        }
    }
}

/// The filter's committed value, plus a cache of the last factor.
#[derive(Clone, Debug)]
pub struct LowPass {
    tau: f64,
    /// `yf` at the last committed point (0 at the start: the loop the y_max
    /// envelope describes is at rest until the disturbance, and a filter started
    /// from the first, unfiltered `ym` would compare one sample of raw noise with
    /// the floor).
    last: f64,
    /// `(dt, a)` of the last evaluation: steps are usually all the same.
    factor: Cell<(f64, f64)>,
}

impl LowPass {
    /// A filter with time constant `tau` (0: the identity), at rest.
    pub fn new(tau: f64) -> Self {
        LowPass {
            tau,
            last: 0.0,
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

    /// The filtered value `dt` after the committed point, with the input `ym`
    /// there; pure in the committed state.
    pub fn at(&self, dt: f64, ym: f64) -> f64 {
        if self.tau > 0.0 {
            let a = self.factor(dt);
            a * self.last + (1.0 - a) * ym
        } else {
            ym
        }
    }

    /// The factor `a` of a step `dt`, for signals filtered alike (`None`: no
    /// filter).
    pub fn weight(&self, dt: f64) -> Option<f64> {
        (self.tau > 0.0).then(|| self.factor(dt))
    }

    /// Makes `yf` the committed value (at `fmi2DoStep`).
    pub fn commit(&mut self, yf: f64) {
        self.last = yf;
    }

    /// The committed value.
    pub fn saved(&self) -> f64 {
        self.last
    }

    /// Restores [`LowPass::saved`] output.
    pub fn restore(&mut self, saved: f64) -> Result<(), String> {
        if !saved.is_finite() {
            return Err("FMU state: the residual filter's value is not finite".to_owned());
        }
        self.last = saved;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_is_the_first_order_lag_at_the_points() {
        let (tau, h): (f64, f64) = (5e-4, 1e-4);
        let mut f = LowPass::new(tau);
        // at rest at the start: the first sample does not pass through raw
        assert_eq!(f.at(0.0, 1.0), 0.0);
        for k in 1..=50 {
            let y = f.at(h, 1.0);
            f.commit(y);
            // unit step held from just after 0: 1 - exp(-t / tau), exact per step
            let exact = 1.0 - (-(k as f64) * h / tau).exp();
            assert!((y - exact).abs() < 1e-14, "k = {k}: {y} vs {exact}");
        }
    }

    #[test]
    fn zero_tau_is_the_identity_and_noise_shrinks_as_documented() {
        let f = LowPass::new(0.0);
        assert_eq!(f.at(1.0, 0.25), 0.25);
        // variance of the AR(1) output for unit white input: (1 - a) / (1 + a)
        let (tau, h): (f64, f64) = (5e-4, 1e-4);
        let a = (-h / tau).exp();
        let mut f = LowPass::new(tau);
        let mut rng = 0x2545_f491_4f6c_dd1d_u64;
        let (mut sum2, n) = (0.0, 200_000);
        for k in 0..n {
            // sum of 12 xorshift uniforms - 6 is close to N(0, 1)
            let mut g = -6.0;
            for _ in 0..12 {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                g += (rng >> 11) as f64 / (1u64 << 53) as f64;
            }
            let y = f.at(h, g);
            f.commit(y);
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
    fn clock_snaps_rounded_times_to_the_committed_point() {
        let mut c = Clock::new(0.0);
        assert_eq!(c.point(0.25), (0.25, 0.25));
        let h = 1e-4;
        c.commit(6.0 * h, h);
        let next = 6.0 * h + h;
        // 7 h and 6 h + h differ in the last bit; both name the same point
        let k = 7.0 * h;
        assert_ne!(k, next);
        assert_eq!(c.point(k), (next, h));
        assert_eq!(c.point(next), (next, h));
        // a different time is not snapped
        assert_eq!(c.point(0.2), (0.2, 0.2 - 6.0 * h));
        let restored = Clock::restore(c.saved()).unwrap();
        assert_eq!(restored, c);
        assert!(Clock::restore([f64::NAN, h]).is_err());
        assert!(Clock::restore([0.0, -1.0]).is_err());
    }

    #[test]
    fn saved_value_round_trips_and_bad_values_are_refused() {
        let mut f = LowPass::new(1e-3);
        assert_eq!(f.saved(), 0.0);
        f.commit(0.125);
        let mut g = LowPass::new(1e-3);
        g.restore(f.saved()).unwrap();
        assert_eq!(g.at(1e-4, 1.0), f.at(1e-4, 1.0));
        assert!(g.restore(f64::INFINITY).is_err());
    }
}
