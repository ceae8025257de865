//! The model-bank detector (`detector = bank`): a set-membership test of the
//! measured `ym` against the fault-free plants, driven by the applied `u`.
//!
//! Every plant of the set is `k · S(s)` with the shape `S` (modes, zero,
//! dampings) in the box of the other six intervals. The bank holds the shapes at
//! the 64 vertices of that box (and the nominal shape), each run with `k = 1` on
//! the same held `u` the plant receives, so sampling adds no error between the
//! samples. With the known output disturbance `d(t)` (the `disturbance_*`
//! parameters, the same knowledge the envelope of Eq. (3) is computed from) a
//! fault-free plant gives, after the residual's low-pass `F`,
//! `z = F(ym - d) = k · F(S u) + F(noise)`.
//!
//! The shapes' outputs span `[lo, hi]`; widened about their centre by
//! `bank_margin + bank_margin_growth tau^2` (`tau` the time since the
//! disturbance: the shapes' light modes drift in phase) to `[L, H]`, that band
//! contains `F(S u)` for every plant of the set over `bank_horizon` (checked on
//! the design set, see docs/reading.md#bank). Each point then
//! bounds the gain: `k L - floor <= z <= k H + floor`, a linear condition on
//! `k`, and the detector keeps the interval of gains consistent with every
//! point so far. The residual is the distance of `z` from the values that
//! interval allows; it exceeds `bank_floor` exactly when no gain is left. The
//! true `k` satisfies every condition as long as `|F(noise)| <= bank_floor`, so
//! a fault-free plant of the set never empties the interval. A fault changes
//! the gain (`ka ks k`) or adds `(ks - 1) d`, which the narrowed interval does
//! not allow, whatever the disturbance transient does.
//!
//! The loop-gain estimate: before detection `k` is fitted by least squares of
//! `z` on the nominal shape's `F(S0 u)`; after it, `F(ym)` on `F(S0 u)` and
//! `F(d)` gives `ks ka k` and `ks`; their ratio estimates `ka ks`, and the
//! shape error common to both fits cancels to first order.

use beam::{BeamSet, Interval};
use lti::ZohCache;

/// Relative tolerance of the disturbance time, as the plant applies it: an
/// event at `t_e` is reached at the point `t >= t_e - 1e-9 max(|t_e|, 1)`.
const EVENT_TOLERANCE: f64 = 1e-9;

/// Relative widening of the gain interval the bank starts from: a shape just
/// outside the band moves the consistent gains a little, which a plant inside
/// the gain interval absorbs and one at its end could not.
const GAIN_SLACK: f64 = 0.1;

/// Conditioning below which the two-parameter fit after detection is not
/// trusted: `det / (s11 s22)`.
const MIN_CONDITIONING: f64 = 1e-6;

/// The known output disturbance step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    pub amplitude: f64,
    pub time: f64,
}

impl Disturbance {
    /// `d(t)`: the amplitude from the point that reaches the step time on.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if t >= self.time - EVENT_TOLERANCE * self.time.abs().max(1.0) {
            self.amplitude
        } else {
            0.0
        }
    }
}

/// The least-squares sums of the loop-gain estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fit {
    /// Before detection: `sum z c` and `sum c c`, `c = F(S0 u)`.
    pub zc: f64,
    pub cc: f64,
    /// After detection: `sum c c`, `sum c e`, `sum e e`, `sum y c`, `sum y e`
    /// with `y = F(ym)` and `e = F(d)`.
    pub post_cc: f64,
    pub post_ce: f64,
    pub post_ee: f64,
    pub post_yc: f64,
    pub post_ye: f64,
}

/// Number of values of [`Fit`].
const FIT_VALUES: usize = 7;

impl Fit {
    fn to_array(self) -> [f64; FIT_VALUES] {
        [
            self.zc,
            self.cc,
            self.post_cc,
            self.post_ce,
            self.post_ee,
            self.post_yc,
            self.post_ye,
        ]
    }

    fn from_array(a: [f64; FIT_VALUES]) -> Self {
        let [zc, cc, post_cc, post_ce, post_ee, post_yc, post_ye] = a;
        Fit {
            zc,
            cc,
            post_cc,
            post_ce,
            post_ee,
            post_yc,
            post_ye,
        }
    }

    /// `ka ks`, when both fits are determined.
    pub fn loop_gain(&self) -> Option<f64> {
        if self.cc <= 0.0 || self.cc.is_nan() {
            return None;
        }
        let k = self.zc / self.cc;
        let det = self.post_cc * self.post_ee - self.post_ce * self.post_ce;
        if !(k > 0.0 && det > MIN_CONDITIONING * self.post_cc * self.post_ee) {
            return None;
        }
        let gain = (self.post_yc * self.post_ee - self.post_ye * self.post_ce) / det;
        let ratio = gain / k;
        ratio.is_finite().then_some(ratio)
    }
}

/// The bank's committed state.
#[derive(Clone, Debug, PartialEq)]
pub struct BankState {
    /// The shapes' states, `order` values each.
    pub x: Vec<f64>,
    /// The shapes' outputs `S u` at the committed point's successor (known
    /// from the state alone: the plant is strictly proper).
    pub y: Vec<f64>,
    /// The shapes' filtered outputs at the committed point.
    pub yf: Vec<f64>,
    /// `F(ym - d)`, `F(d)` and `F(ym)` at the committed point.
    pub zf: f64,
    pub df: f64,
    pub ymf: f64,
    /// Gains consistent with every point so far.
    pub k: Interval,
    pub fit: Fit,
}

/// One evaluation at a communication point; pure in the committed state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankEval {
    /// Distance of `F(ym - d)` from the values the consistent gains allow.
    pub residual: f64,
    /// `F(ym - d)`, `F(d)`, `F(ym)` there.
    pub zf: f64,
    pub df: f64,
    pub ymf: f64,
    /// The consistent gains after this point when it is consistent.
    pub k: Interval,
    /// The residual filter's factor over the step to this point.
    pub a: Option<f64>,
    /// Whether the bank decides at this point (within its horizon).
    pub deciding: bool,
}

/// The model bank: shapes, the disturbance, and the committed state.
#[derive(Clone, Debug)]
pub struct Bank {
    shapes: Vec<ZohCache>,
    order: usize,
    disturbance: Disturbance,
    /// `(m0, c)`: the band's factor is `m0 + c tau^2`, `tau` the time since
    /// the disturbance.
    margin: (f64, f64),
    pub floor: f64,
    /// The last point the bank decides at.
    until: f64,
    pub state: BankState,
}

/// `a x + (1 - a) y` with `a` the filter's factor; `y` itself without a filter.
#[inline]
fn blend(a: Option<f64>, last: f64, y: f64) -> f64 {
    match a {
        Some(a) => a * last + (1.0 - a) * y,
        None => y,
    }
}

impl Bank {
    /// The nominal shape first, then the 64 vertex shapes of `set` (gain 1).
    pub fn new(
        set: &BeamSet,
        disturbance: Disturbance,
        margin: (f64, f64),
        floor: f64,
        until: f64,
    ) -> Result<Self, String> {
        let unit = BeamSet {
            k: Interval::point(1.0),
            ..*set
        };
        let mut params = vec![unit.nominal()];
        // Bit 0 of a vertex index selects the gain's end: both are 1 here.
        params.extend(unit.vertices().into_iter().step_by(2));
        let mut shapes = Vec::with_capacity(params.len());
        for p in &params {
            let ss = p
                .transfer_function()
                .realize()
                .map_err(|e| format!("model bank: plant shape {p:?}: {e}"))?;
            shapes.push(ZohCache::new(ss).map_err(|e| format!("model bank: {e}"))?);
        }
        let order = shapes.first().map_or(0, ZohCache::order);
        if shapes.iter().any(|s| s.order() != order) {
            return Err("model bank: the plant shapes differ in order".to_owned());
        }
        let n = shapes.len();
        Ok(Bank {
            shapes,
            order,
            disturbance,
            margin,
            floor,
            until,
            state: BankState {
                x: vec![0.0; n * order],
                y: vec![0.0; n],
                yf: vec![0.0; n],
                zf: 0.0,
                df: 0.0,
                ymf: 0.0,
                k: Interval {
                    lo: set.k.lo * (1.0 - GAIN_SLACK),
                    hi: set.k.hi * (1.0 + GAIN_SLACK),
                },
                fit: Fit::default(),
            },
        })
    }

    /// Number of shapes.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether the bank is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The evaluation at the point `t` with the measurement `ym`; `a` is the
    /// residual filter's factor for the step there (`None`: unfiltered).
    #[inline]
    pub fn evaluate(&self, ym: f64, t: f64, a: Option<f64>) -> BankEval {
        let s = &self.state;
        let d = self.disturbance.at(t);
        let zf = blend(a, s.zf, ym - d);
        let (df, ymf) = (blend(a, s.df, d), blend(a, s.ymf, ym));
        if t > self.until {
            return BankEval {
                residual: 0.0,
                zf,
                df,
                ymf,
                k: s.k,
                a,
                deciding: false,
            };
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (&last, &y) in s.yf.iter().zip(&s.y) {
            let v = blend(a, last, y);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let tau = (t - self.disturbance.time).max(0.0);
        let margin = self.margin.0 + self.margin.1 * tau * tau;
        let (c, half) = (0.5 * (lo + hi), 0.5 * (hi - lo) * margin);
        let (l, h) = (c - half, c + half);
        let k = s.k;
        let allowed_lo = (k.lo * l).min(k.hi * l);
        let allowed_hi = (k.lo * h).max(k.hi * h);
        let residual = (allowed_lo - zf).max(zf - allowed_hi).max(0.0);
        BankEval {
            residual,
            zf,
            df,
            ymf,
            k: if residual <= self.floor {
                narrowed(k, l, h, zf, self.floor)
            } else {
                k
            },
            a,
            deciding: true,
        }
    }

    /// Commits `ev`; `detected` (the committed decision) splits the fit's data
    /// into before and after the fault. Then advances the shapes over the step
    /// `h` with the applied `u` held.
    pub fn commit(&mut self, ev: &BankEval, detected: bool, h: f64, u: f64) -> Result<(), String> {
        let (order, a) = (self.order, ev.a);
        let s = &mut self.state;
        let nominal = blend(
            a,
            s.yf.first().copied().unwrap_or(0.0),
            s.y.first().copied().unwrap_or(0.0),
        );
        if detected {
            let f = &mut s.fit;
            f.post_cc += nominal * nominal;
            f.post_ce += nominal * ev.df;
            f.post_ee += ev.df * ev.df;
            f.post_yc += ev.ymf * nominal;
            f.post_ye += ev.ymf * ev.df;
        } else {
            s.fit.zc += ev.zf * nominal;
            s.fit.cc += nominal * nominal;
        }
        // The bank's own test narrows the gains, whatever decided the flag.
        s.k = ev.k;
        s.zf = ev.zf;
        s.df = ev.df;
        s.ymf = ev.ymf;
        // Past the horizon only the nominal shape, which the estimate uses, runs.
        let running = if ev.deciding { self.shapes.len() } else { 1 };
        for (((cache, x), y), yf) in self
            .shapes
            .iter_mut()
            .zip(s.x.chunks_exact_mut(order))
            .zip(s.y.iter_mut())
            .zip(s.yf.iter_mut())
            .take(running)
        {
            *yf = blend(a, *yf, *y);
            let stepper = cache
                .stepper(h)
                .map_err(|e| format!("model bank, communication step {h}: {e}"))?;
            *y = stepper.step_then_state_output(x, u);
        }
        Ok(())
    }

    /// Number of values [`Bank::save`] writes.
    pub fn saved_len(&self) -> usize {
        self.state.x.len() + 2 * self.len() + 5 + FIT_VALUES
    }

    /// Appends the committed state to `out`.
    pub fn save(&self, out: &mut Vec<f64>) {
        let s = &self.state;
        out.extend_from_slice(&s.x);
        out.extend_from_slice(&s.y);
        out.extend_from_slice(&s.yf);
        out.extend_from_slice(&[s.zf, s.df, s.ymf, s.k.lo, s.k.hi]);
        out.extend_from_slice(&s.fit.to_array());
    }

    /// Restores [`Bank::save`] output (exactly [`Bank::saved_len`] values).
    pub fn restore(&mut self, saved: &[f64]) -> Result<(), String> {
        if saved.len() != self.saved_len() || saved.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "FMU state: the model bank needs {} finite values",
                self.saved_len()
            ));
        }
        let s = &mut self.state;
        let (x, rest) = saved.split_at(s.x.len());
        let (y, rest) = rest.split_at(s.y.len());
        let (yf, rest) = rest.split_at(s.yf.len());
        let (scalars, fit) = rest.split_at(5);
        s.x.copy_from_slice(x);
        s.y.copy_from_slice(y);
        s.yf.copy_from_slice(yf);
        if let [zf, df, ymf, lo, hi] = *scalars {
            (s.zf, s.df, s.ymf, s.k) = (zf, df, ymf, Interval { lo, hi });
        }
        let mut a = [0.0; FIT_VALUES];
        a.copy_from_slice(fit);
        s.fit = Fit::from_array(a);
        Ok(())
    }
}

/// The gains of `k` with `g L - floor <= z <= g H + floor`. Called only when
/// some gain of `k` satisfies both; a rounding-empty result keeps the nearest
/// end.
fn narrowed(k: Interval, l: f64, h: f64, z: f64, floor: f64) -> Interval {
    let (mut lo, mut hi) = (k.lo, k.hi);
    // g L <= z + floor
    if l > 0.0 {
        hi = hi.min((z + floor) / l);
    } else if l < 0.0 {
        lo = lo.max((z + floor) / l);
    }
    // g H >= z - floor
    if h > 0.0 {
        lo = lo.max((z - floor) / h);
    } else if h < 0.0 {
        hi = hi.min((z - floor) / h);
    }
    if lo <= hi {
        Interval { lo, hi }
    } else {
        let g = 0.5 * (lo + hi);
        Interval { lo: g, hi: g }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_narrowed_gains_keep_every_consistent_gain() {
        let k = Interval::new(0.2, 0.8);
        // band [0.9, 1.1] per unit gain, z = 0.5: gains in [0.4545, 0.5556]
        let n = narrowed(k, 0.9, 1.1, 0.5, 0.0);
        assert!((n.lo - 0.5 / 1.1).abs() < 1e-15 && (n.hi - 0.5 / 0.9).abs() < 1e-15);
        // negative band: z = -0.5 gives the same gains
        let m = narrowed(k, -1.1, -0.9, -0.5, 0.0);
        assert!((m.lo - n.lo).abs() < 1e-15 && (m.hi - n.hi).abs() < 1e-15);
        // a band through 0 bounds nothing from that side
        let w = narrowed(k, -0.1, 1.1, 0.5, 0.0);
        assert_eq!(w.hi, 0.8);
    }

    #[test]
    fn the_disturbance_is_reached_as_the_plant_reaches_it() {
        let d = Disturbance {
            amplitude: 0.1,
            time: 0.5,
        };
        assert_eq!(d.at(0.4999), 0.0);
        assert_eq!(d.at(5000.0 * 1e-4), 0.1);
        assert_eq!(d.at(0.5 - 5e-10), 0.1);
    }

    #[test]
    fn the_fit_recovers_a_loop_gain() {
        let mut f = Fit::default();
        let (k, kaks, ks) = (0.5, 0.3, 0.6);
        for i in 0..100 {
            let c = (i as f64 * 0.1).sin();
            f.zc += k * c * c;
            f.cc += c * c;
            let e = 0.1;
            let y = kaks * k * c + ks * e;
            f.post_cc += c * c;
            f.post_ce += c * e;
            f.post_ee += e * e;
            f.post_yc += y * c;
            f.post_ye += y * e;
        }
        let g = f.loop_gain().unwrap();
        assert!((g - kaks).abs() < 1e-9, "{g}");
        assert_eq!(Fit::default().loop_gain(), None);
    }
}
