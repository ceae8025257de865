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
//! The loop-gain estimate ([`Fit`]) works on running sums (integrals) of the
//! signals, where the unit DC gain of every shape makes the nominal shape
//! stand for the plant: before detection `sum (ym - d) = k sum S0 u` (plus
//! a multiple of `S0 u` for the shapes' spread of delay) gives `k`; after it `sum ym = ks ka k sum S0 u_after + ks sum (k S0 u_before +
//! d)`, the input split at the detection, gives `ks ka k` and `ks`. A sensor
//! fault during the transient also steps `ym` by `(ks - 1) y` at its onset
//! (the plant is strictly proper, `y` continuous): when that step stands out,
//! it gives `ks` and the fit after detection has one unknown left.

use beam::{BeamSet, Interval};
use lti::{StepperLanes, ZohCache};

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

/// The least-squares sums of the loop-gain estimate, on running sums over the
/// points (integrals up to the factor `h`): every shape has unit DC gain, so the
/// integral of `S u` is nearly that of `u` whatever the shape, and the nominal
/// shape's integral stands for the plant's where its output itself drifts by
/// tens of percent.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fit {
    /// Before detection: `Z = sum (ym - d)`, `U = sum S0 u`, and the fit
    /// `Z = k U`: `sum Z U`, `sum U U`.
    pub z: f64,
    pub u: f64,
    pub zu: f64,
    pub uu: f64,
    /// With `s = S0 u` itself as a second regressor (it absorbs the shapes'
    /// spread of delay, `sum S u - sum S0 u` about `(m0 - m) S0 u / h`):
    /// `sum Z s`, `sum U s`, `sum s s`.
    pub zs: f64,
    pub us: f64,
    pub ss: f64,
    /// After detection (`ym = ks (k S0 u_before + ka k S0 u_after + d)`, the
    /// input split at the detection): `A = sum ym`, `Q = sum S0 u_after`,
    /// `R = sum (k S0 u_before + d)`, and the fit `A = ks ka k Q + ks R`:
    /// `sum QQ`, `sum QR`, `sum RR`, `sum AQ`, `sum AR`, `sum AA`.
    pub a: f64,
    pub q: f64,
    pub r: f64,
    pub qq: f64,
    pub qr: f64,
    pub rr: f64,
    pub aq: f64,
    pub ar: f64,
    pub aa: f64,
    /// Points since the detection (0: not detected yet).
    pub after: f64,
}

/// Number of values of [`Fit`].
const FIT_VALUES: usize = 17;

impl Fit {
    fn to_array(self) -> [f64; FIT_VALUES] {
        [
            self.z, self.u, self.zu, self.uu, self.zs, self.us, self.ss, self.a, self.q, self.r,
            self.qq, self.qr, self.rr, self.aq, self.ar, self.aa, self.after,
        ]
    }

    fn from_array(v: [f64; FIT_VALUES]) -> Self {
        let [z, u, zu, uu, zs, us, ss, a, q, r, qq, qr, rr, aq, ar, aa, after] = v;
        Fit {
            z,
            u,
            zu,
            uu,
            zs,
            us,
            ss,
            a,
            q,
            r,
            qq,
            qr,
            rr,
            aq,
            ar,
            aa,
            after,
        }
    }

    /// The plant gain `k` fitted before the detection.
    pub fn gain(&self) -> Option<f64> {
        let det = self.uu * self.ss - self.us * self.us;
        let k = if det > MIN_CONDITIONING * self.uu * self.ss {
            (self.zu * self.ss - self.zs * self.us) / det
        } else {
            self.zu / self.uu
        };
        (k.is_finite() && k > 0.0).then_some(k)
    }

    /// Adds the point with `ym`, `d`, the nominal shape's `S0 u` and, after
    /// the detection, `before = S0 u_before`; when it went to the fit after
    /// the detection, its terms of `A`, `Q`, `R`.
    #[inline]
    fn add(&mut self, ym: f64, d: f64, s0: f64, before: Option<f64>) -> Option<[f64; 3]> {
        match (before, self.gain()) {
            (Some(b), Some(k)) => {
                let terms = [ym, s0 - b, k * b + d];
                self.a += ym;
                self.q += terms[1];
                self.r += terms[2];
                let (a, q, r) = (self.a, self.q, self.r);
                self.qq += q * q;
                self.qr += q * r;
                self.rr += r * r;
                self.aq += a * q;
                self.ar += a * r;
                self.aa += a * a;
                self.after += 1.0;
                Some(terms)
            }
            _ => {
                self.z += ym - d;
                self.u += s0;
                self.zu += self.z * self.u;
                self.uu += self.u * self.u;
                self.zs += self.z * s0;
                self.us += self.u * s0;
                self.ss += s0 * s0;
                None
            }
        }
    }

    /// `ka ks`, when the fits are determined ([`Fit::fault_gains`]).
    pub fn loop_gain(&self) -> Option<f64> {
        self.fault_gains().map(|g| g.loop_gain)
    }

    /// `ka ks` and `ks` from `A = ks ka k Q + ks R`, when the fits are
    /// determined, with the bound the fit's residual puts on them.
    pub fn fault_gains(&self) -> Option<FaultGains> {
        let k = self.gain()?;
        let g = solve_two([self.qq, self.qr, self.rr], [self.aq, self.ar], self.aa)?;
        Some(FaultGains {
            loop_gain: g.0 / k,
            sensor_gain: g.1,
            bound: g.2,
        })
    }
}

/// `x = (x1, x2)` of the least-squares fit with the sums of products of the
/// regressors `m = (11, 12, 22)`, of them with the data `b` and of the data
/// `bb`, and the bound its residual `J` puts on `x1` relative to it,
/// `sqrt(J (M^-1)_11) / |x1|`: the most a model error as large as the
/// residual, in the direction that moves `x1` most, could move it. `None`
/// when the regressors are collinear (or a sum is not finite).
fn solve_two(m: [f64; 3], b: [f64; 2], bb: f64) -> Option<(f64, f64, f64)> {
    let [m11, m12, m22] = m;
    let det = m11 * m22 - m12 * m12;
    // NaN sums fail the test as well.
    if det.partial_cmp(&(MIN_CONDITIONING * m11 * m22)) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let x1 = (b[0] * m22 - b[1] * m12) / det;
    let x2 = (m11 * b[1] - m12 * b[0]) / det;
    let residual = (bb - x1 * b[0] - x2 * b[1]).max(0.0);
    let bound = (residual * m22 / det).sqrt() / x1.abs();
    (x1.is_finite() && x2.is_finite() && !bound.is_nan()).then_some((x1, x2, bound))
}

/// The fault's size as a fit after the detection gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultGains {
    /// `ka ks`.
    pub loop_gain: f64,
    /// `ks` (`ka` is their ratio).
    pub sensor_gain: f64,
    /// The bound the fit's residual puts on the relative error of `ka ks k`
    /// ([`solve_two`]).
    pub bound: f64,
}

/// A fit over a window that starts after the detection, for a fault that
/// has changed since: `ym = ks (ka k S0 u + d)` (`ka` constant over the
/// window and the shapes' memory before it, so that the input needs no
/// split), on the running sums from the window's start: `A = sum ym`,
/// `P = sum S0 u`, `E = sum d`, and `A = ks ka k P + ks E`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Window {
    /// Time the window covers (s).
    pub span: f64,
    pub a: f64,
    pub p: f64,
    pub e: f64,
    pub pp: f64,
    pub pe: f64,
    pub ee: f64,
    pub ap: f64,
    pub ae: f64,
    pub aa: f64,
}

/// Number of values of [`Window`].
const WINDOW_VALUES: usize = 10;

impl Window {
    fn to_array(self) -> [f64; WINDOW_VALUES] {
        [
            self.span, self.a, self.p, self.e, self.pp, self.pe, self.ee, self.ap, self.ae, self.aa,
        ]
    }

    fn from_array(v: [f64; WINDOW_VALUES]) -> Self {
        let [span, a, p, e, pp, pe, ee, ap, ae, aa] = v;
        Window {
            span,
            a,
            p,
            e,
            pp,
            pe,
            ee,
            ap,
            ae,
            aa,
        }
    }

    #[inline]
    fn add(&mut self, ym: f64, s0: f64, d: f64, h: f64) {
        self.a += ym;
        self.p += s0;
        self.e += d;
        let (a, p, e) = (self.a, self.p, self.e);
        self.pp += p * p;
        self.pe += p * e;
        self.ee += e * e;
        self.ap += a * p;
        self.ae += a * e;
        self.aa += a * a;
        self.span += h;
    }

    /// The window's fault size with the plant gain `k`.
    fn gains(&self, k: f64) -> Option<FaultGains> {
        let g = solve_two([self.pp, self.pe, self.ee], [self.ap, self.ae], self.aa)?;
        Some(FaultGains {
            loop_gain: g.0 / k,
            sensor_gain: g.1,
            bound: g.2,
        })
    }
}

/// Where the fault-size estimate stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// `ka ks` (1 until a fit is determined).
    pub loop_gain: f64,
    /// `ks` (1 until a fit is determined).
    pub sensor_gain: f64,
    /// Whether the data bound the estimate's relative error within the
    /// tolerance ([`Tracker`]).
    pub valid: bool,
}

/// How the estimate is judged ([`Tracker::judge`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateRule {
    /// Shortest span of the windows (s); each spans one to two of it.
    pub memory: f64,
    /// Bound on the estimate's relative error for it to be declared valid.
    pub tolerance: f64,
    /// Time after the detection before which no estimate is valid (s): the
    /// fits' residual and drift mean little on the first points.
    pub window: f64,
}

/// Largest `ka ks` and `ks` an estimate may take to be valid: a fault lowers
/// the gains; 1 with a margin for the fit's error.
const PLAUSIBLE_GAIN: f64 = 1.2;

/// Factor on the fit's distance to its low-pass in the drift bound: the
/// low-pass, its time constant half the time `T` since the detection, is as
/// far from a fit converging as `1 / T` as that fit is from its limit, and a
/// third as far from one averaging a linear ramp since the detection as the
/// ramp's current value is (`r T / 6` against `r T / 2`).
const DRIFT_FACTOR: f64 = 3.0;

/// The weight of the last value in a first-order low-pass with time
/// constant `tau` over a step `h` (backward Euler: no exponential per step).
#[inline]
fn low_pass(h: f64, tau: f64) -> f64 {
    tau / (tau + h)
}

/// Validity of the fault-size estimates from the data, and the windows that
/// follow a fault that changes after the detection.
///
/// An estimate is valid, no earlier than [`EstimateRule::window`] after the
/// detection, when the bounds on its relative error add up to at most
/// [`EstimateRule::tolerance`]:
/// - the fit's, from its residual ([`solve_two`]);
/// - the drift: for the fit since the detection [`DRIFT_FACTOR`] times its
///   distance to its own low-pass, for a window its distance to the other,
///   younger window's (a fault changing at a rate `r` puts them `r` times
///   half their spans' difference apart, as far as the older lags);
/// - the plant gain's: how far `k` may be from the fitted one within the
///   bank's consistent gains at the detection;
/// - for the fit since the detection, how far it misses the recent data
///   ([`MISFIT_TIME`], [`MISFIT_MEAN`]).
///
/// The fit since the detection is used while valid, and given up for good
/// once it has moved too far to stand for a constant fault
/// ([`RETIRE_DRIFT`]); otherwise the older window, when valid. While the
/// fault changes faster than they follow, no estimate is valid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tracker {
    /// Time since the detection (s).
    pub elapsed: f64,
    /// Low-pass of the loop-gain estimate since the detection (0: none yet).
    pub slow: f64,
    /// The bank's consistent gains at the detection.
    pub k_lo: f64,
    pub k_hi: f64,
    /// Low-passes over [`MISFIT_TIME`] of the terms of `A`, `Q` and `R`.
    pub terms: [f64; 3],
    /// Mean squares over [`MISFIT_MEAN`] of the fit's error on them and of
    /// its fault term.
    pub misfit: [f64; 2],
    /// 1 once the fit since the detection has moved too far to stand for a
    /// constant fault ([`RETIRE_DRIFT`]): from then on only the windows.
    pub retired: f64,
    /// Two windows, started a memory apart, each restarted after two.
    pub windows: [Window; 2],
}

/// Number of values of [`Tracker`].
const TRACKER_VALUES: usize = 10 + 2 * WINDOW_VALUES;

/// Time constant of the recent data the fit since the detection must
/// explain (s): its terms `ym = ks ka k S0 u_after + ks (k S0 u_before + d)`,
/// low-passed, within the tolerance of the fault's term; long enough to
/// smooth the shapes' ringing, short against a ramp's second.
const MISFIT_TIME: f64 = 0.05;
/// Time constant of the mean squares of that error and of the fault's term
/// (s): an error that oscillates with the input counts by its size.
const MISFIT_MEAN: f64 = 0.2;

/// Drift bound of the fit since the detection past which its data hold a
/// fault that changed, [`RETIRE_AFTER`] or more after the detection: a ramp
/// keeps the fit moving by its own size, while the fit of a fixed fault
/// settles within it; the fit's sums carry the change for good (the
/// estimate converges, to a value the change biases), so it is not used
/// again.
const RETIRE_DRIFT: f64 = 1.0;
const RETIRE_AFTER: f64 = 0.5;

impl Tracker {
    fn to_array(self) -> [f64; TRACKER_VALUES] {
        let mut v = [0.0; TRACKER_VALUES];
        let [ta, tq, tr] = self.terms;
        let [me, mf] = self.misfit;
        let head = [
            self.elapsed,
            self.slow,
            self.k_lo,
            self.k_hi,
            self.retired,
            ta,
            tq,
            tr,
            me,
            mf,
        ];
        let windows = self.windows.iter().flat_map(|w| w.to_array());
        for (slot, x) in v.iter_mut().zip(head.into_iter().chain(windows)) {
            *slot = x;
        }
        v
    }

    fn from_array(v: [f64; TRACKER_VALUES]) -> Self {
        let mut windows = [Window::default(); 2];
        for (w, chunk) in windows.iter_mut().zip(v[10..].chunks_exact(WINDOW_VALUES)) {
            let mut a = [0.0; WINDOW_VALUES];
            a.copy_from_slice(chunk);
            *w = Window::from_array(a);
        }
        let [elapsed, slow, k_lo, k_hi, retired, ta, tq, tr, me, mf, ..] = v;
        Tracker {
            elapsed,
            slow,
            k_lo,
            k_hi,
            retired,
            terms: [ta, tq, tr],
            misfit: [me, mf],
            windows,
        }
    }

    /// Relative error bound of `k`: how far it may be within the bank's
    /// consistent gains at the detection.
    fn k_error(&self, k: f64) -> f64 {
        ((k - self.k_lo).max(self.k_hi - k) / k).max(0.0)
    }

    /// The estimate after the point `(ym, S0 u, d)` `h` after the last,
    /// with the plant gain `k` fitted before the detection and the fit
    /// since the detection `main`.
    fn judge(
        &mut self,
        rule: &EstimateRule,
        (k, h): (f64, f64),
        main: Option<FaultGains>,
        (terms, s0, d): ([f64; 3], f64, f64),
    ) -> Estimate {
        let ym = terms[0];
        let lambda = low_pass(h, MISFIT_TIME);
        let first = self.elapsed == 0.0;
        for (f, x) in self.terms.iter_mut().zip(terms) {
            *f = if first {
                x
            } else {
                lambda * *f + (1.0 - lambda) * x
            };
        }
        // The second window starts a memory after the first.
        let started = [true, self.elapsed >= rule.memory];
        for (w, started) in self.windows.iter_mut().zip(started) {
            if w.span >= 2.0 * rule.memory {
                *w = Window::default();
            }
            if started {
                w.add(ym, s0, d, h);
            }
        }
        self.elapsed += h;
        let k_error = self.k_error(k);
        let early = self.elapsed < rule.window;
        let plausible = |g: &FaultGains| {
            g.loop_gain > 0.0
                && g.loop_gain <= PLAUSIBLE_GAIN
                && g.sensor_gain > 0.0
                && g.sensor_gain <= PLAUSIBLE_GAIN
        };
        if let Some(g) = main {
            let lambda = low_pass(h, 0.5 * self.elapsed);
            self.slow = if self.slow > 0.0 {
                lambda * self.slow + (1.0 - lambda) * g.loop_gain
            } else {
                g.loop_gain
            };
            let drift = DRIFT_FACTOR * ((g.loop_gain - self.slow) / g.loop_gain).abs();
            // A NaN drift retires it too.
            let settled = drift
                .partial_cmp(&RETIRE_DRIFT)
                .is_some_and(|o| o != std::cmp::Ordering::Greater);
            if self.elapsed >= RETIRE_AFTER && !settled {
                self.retired = 1.0;
            }
            // The fit's model on the recent data.
            let (alpha, beta) = (g.loop_gain * k, g.sensor_gain);
            let [ta, tq, tr] = self.terms;
            let (error, fault) = (ta - alpha * tq - beta * tr, alpha * tq);
            let mu = low_pass(h, MISFIT_MEAN);
            for (m, x) in self.misfit.iter_mut().zip([error * error, fault * fault]) {
                *m = mu * *m + (1.0 - mu) * x;
            }
            let misfit = (self.misfit[0] / self.misfit[1]).sqrt();
            let bound = g.bound + drift + k_error + misfit;
            if !early && self.retired == 0.0 && plausible(&g) && bound <= rule.tolerance {
                return Estimate {
                    loop_gain: g.loop_gain,
                    sensor_gain: g.sensor_gain,
                    valid: true,
                };
            }
        } else {
            self.slow = 0.0;
        }
        let [w0, w1] = self.windows;
        let (older, younger) = if w0.span >= w1.span {
            (w0, w1)
        } else {
            (w1, w0)
        };
        let gains = (older.gains(k), younger.gains(k));
        if let (false, true, (Some(o), Some(y))) = (early, older.span >= rule.memory, gains) {
            let drift = ((o.loop_gain - y.loop_gain) / o.loop_gain).abs();
            if plausible(&o) && o.bound + drift + k_error <= rule.tolerance {
                return Estimate {
                    loop_gain: o.loop_gain,
                    sensor_gain: o.sensor_gain,
                    valid: true,
                };
            }
        }
        let g = main.or_else(|| older.gains(k));
        Estimate {
            loop_gain: g.map_or(1.0, |g| g.loop_gain),
            sensor_gain: g.map_or(1.0, |g| g.sensor_gain),
            valid: false,
        }
    }
}

/// The bank's committed state.
#[derive(Clone, Debug, PartialEq)]
pub struct BankState {
    /// The shapes' states by lane: state `i` of shape `s` at
    /// [`StepperLanes::state_index`], the lanes past the shapes zero.
    pub x: Vec<f64>,
    /// The shapes' outputs `S u` at the committed point's successor (known
    /// from the state alone: the plant is strictly proper), one per lane.
    pub y: Vec<f64>,
    /// The shapes' filtered outputs at the committed point, one per lane.
    pub yf: Vec<f64>,
    /// `F(ym - d)`, `F(d)` and `F(ym)` at the committed point.
    pub zf: f64,
    pub df: f64,
    pub ymf: f64,
    /// Gains consistent with every point so far.
    pub k: Interval,
    /// After the detection: the nominal shape's state and output at the next
    /// point driven by the input before the detection alone (held at 0 since).
    pub before_x: Vec<f64>,
    pub before_y: f64,
    pub fit: Fit,
    pub tracker: Tracker,
}

/// One evaluation at a communication point; pure in the committed state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankEval {
    /// `ym` and `d` at the point.
    pub ym: f64,
    pub d: f64,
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
    /// The shapes discretized at the last step size, side by side.
    lanes: Option<StepperLanes>,
    order: usize,
    disturbance: Disturbance,
    /// `(m0, c)`: the band's factor is `m0 + c tau^2`, `tau` the time since
    /// the disturbance.
    margin: (f64, f64),
    pub floor: f64,
    /// The last point the bank decides at.
    until: f64,
    rule: EstimateRule,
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
        rule: EstimateRule,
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
        let lanes = StepperLanes::lanes_for(n);
        Ok(Bank {
            shapes,
            lanes: None,
            order,
            disturbance,
            margin,
            floor,
            until,
            rule,
            state: BankState {
                x: vec![0.0; lanes * order],
                y: vec![0.0; lanes],
                yf: vec![0.0; lanes],
                zf: 0.0,
                df: 0.0,
                ymf: 0.0,
                k: Interval {
                    lo: set.k.lo * (1.0 - GAIN_SLACK),
                    hi: set.k.hi * (1.0 + GAIN_SLACK),
                },
                before_x: vec![0.0; order],
                before_y: 0.0,
                fit: Fit::default(),
                tracker: Tracker::default(),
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
                ym,
                d,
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
        for (&last, &y) in s.yf.iter().zip(&s.y).take(self.shapes.len()) {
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
            ym,
            d,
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
    /// `h` with the applied `u` held. Returns the fault-size estimate once
    /// the fit after the detection has started.
    pub fn commit(
        &mut self,
        ev: &BankEval,
        detected: bool,
        h: f64,
        u: f64,
    ) -> Result<Option<Estimate>, String> {
        let (order, a) = (self.order, ev.a);
        let lanes = self.state.y.len();
        let lane0 = |i: usize| StepperLanes::state_index(lanes, 0, i);
        let started = self.state.fit.after > 0.0;
        let s0 = self.state.y.first().copied().unwrap_or(0.0);
        if detected && !started {
            // The nominal shape's state now is what the input before carries on.
            let s = &mut self.state;
            for (i, b) in s.before_x.iter_mut().enumerate() {
                *b = s.x.get(lane0(i)).copied().unwrap_or(0.0);
            }
            s.before_y = s0;
            (s.tracker.k_lo, s.tracker.k_hi) = (s.k.lo, s.k.hi);
        }
        let before = (detected || started).then_some(self.state.before_y);
        let s = &mut self.state;
        let mut estimate = None;
        if let Some(terms) = s.fit.add(ev.ym, ev.d, s0, before) {
            if let Some(k) = s.fit.gain() {
                let main = s.fit.fault_gains();
                let point = (terms, s0, ev.d);
                estimate = Some(s.tracker.judge(&self.rule, (k, h), main, point));
            }
        }
        // The bank's own test narrows the gains, whatever decided the flag.
        s.k = ev.k;
        s.zf = ev.zf;
        s.df = ev.df;
        s.ymf = ev.ymf;
        if ev.deciding {
            for (yf, &y) in s.yf.iter_mut().zip(&s.y) {
                *yf = blend(a, *yf, y);
            }
            let lanes = match &mut self.lanes {
                Some(l) if l.step_size() == h => l,
                slot => slot.insert(discretized(&mut self.shapes, h)?),
            };
            lanes.step_then_state_output(&mut s.x, &mut s.y, u);
        } else if let (Some(cache), Some(yf), Some(y)) =
            (self.shapes.first_mut(), s.yf.first_mut(), s.y.first_mut())
        {
            // Past the horizon only the nominal shape, which the estimate uses, runs.
            *yf = blend(a, *yf, *y);
            let stepper = cache
                .stepper(h)
                .map_err(|e| format!("model bank, communication step {h}: {e}"))?;
            let mut x0 = [0.0; lti::MAX_ORDER];
            for (i, xi) in x0.iter_mut().enumerate().take(order) {
                *xi = s.x.get(lane0(i)).copied().unwrap_or(0.0);
            }
            *y = stepper.step_then_state_output(&mut x0[..order], u);
            for (i, &xi) in x0.iter().enumerate().take(order) {
                if let Some(slot) = s.x.get_mut(lane0(i)) {
                    *slot = xi;
                }
            }
        }
        if before.is_some() {
            if let Some(cache) = self.shapes.first_mut() {
                let stepper = cache
                    .stepper(h)
                    .map_err(|e| format!("model bank, communication step {h}: {e}"))?;
                s.before_y = stepper.step_then_state_output(&mut s.before_x, 0.0);
            }
        }
        Ok(estimate)
    }

    /// Number of values [`Bank::save`] writes.
    pub fn saved_len(&self) -> usize {
        (self.order + 2) * self.len() + 6 + self.order + FIT_VALUES + TRACKER_VALUES
    }

    /// Appends the committed state to `out`: the shapes' states shape by
    /// shape, their outputs, the filtered outputs, the scalars, the split
    /// input's state and the fit.
    pub fn save(&self, out: &mut Vec<f64>) {
        let s = &self.state;
        let (n, lanes) = (self.len(), s.y.len());
        for shape in 0..n {
            out.extend((0..self.order).map(|i| {
                let at = StepperLanes::state_index(lanes, shape, i);
                s.x.get(at).copied().unwrap_or(0.0)
            }));
        }
        out.extend_from_slice(s.y.get(..n).unwrap_or(&[]));
        out.extend_from_slice(s.yf.get(..n).unwrap_or(&[]));
        out.extend_from_slice(&[s.zf, s.df, s.ymf, s.k.lo, s.k.hi]);
        out.extend_from_slice(&s.before_x);
        out.push(s.before_y);
        out.extend_from_slice(&s.fit.to_array());
        out.extend_from_slice(&s.tracker.to_array());
    }

    /// Restores [`Bank::save`] output (exactly [`Bank::saved_len`] values).
    pub fn restore(&mut self, saved: &[f64]) -> Result<(), String> {
        if saved.len() != self.saved_len() || saved.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "FMU state: the model bank needs {} finite values",
                self.saved_len()
            ));
        }
        let (n, order) = (self.len(), self.order);
        let s = &mut self.state;
        let lanes = s.y.len();
        let (x, rest) = saved.split_at(n * order);
        let (y, rest) = rest.split_at(n);
        let (yf, rest) = rest.split_at(n);
        let (scalars, rest) = rest.split_at(5);
        let (before_x, rest) = rest.split_at(s.before_x.len());
        let (before_y, rest) = rest.split_at(1);
        let (fit, tracker) = rest.split_at(FIT_VALUES);
        for (shape, xs) in x.chunks_exact(order.max(1)).enumerate() {
            for (i, &v) in xs.iter().enumerate() {
                if let Some(slot) = s.x.get_mut(StepperLanes::state_index(lanes, shape, i)) {
                    *slot = v;
                }
            }
        }
        for (dst, src) in [(&mut s.y, y), (&mut s.yf, yf)] {
            if let Some(d) = dst.get_mut(..n) {
                d.copy_from_slice(src);
            }
        }
        if let [zf, df, ymf, lo, hi] = *scalars {
            (s.zf, s.df, s.ymf, s.k) = (zf, df, ymf, Interval { lo, hi });
        }
        s.before_x.copy_from_slice(before_x);
        s.before_y = before_y.first().copied().unwrap_or(0.0);
        let mut a = [0.0; FIT_VALUES];
        a.copy_from_slice(fit);
        s.fit = Fit::from_array(a);
        let mut t = [0.0; TRACKER_VALUES];
        t.copy_from_slice(tracker);
        s.tracker = Tracker::from_array(t);
        Ok(())
    }
}

/// The shapes discretized at `h`, side by side.
#[cold]
fn discretized(shapes: &mut [ZohCache], h: f64) -> Result<StepperLanes, String> {
    let steppers = shapes
        .iter_mut()
        .map(|c| c.stepper(h).cloned())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("model bank, communication step {h}: {e}"))?;
    let refs: Vec<&lti::SisoStepper> = steppers.iter().collect();
    StepperLanes::new(&refs).map_err(|e| format!("model bank: {e}"))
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
    use lti::SisoStepper;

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
        let (k, ka, ks, d) = (0.5, 0.5, 0.6, 0.1);
        for i in 0..100 {
            let s0 = (i as f64 * 0.1).sin();
            f.add(k * s0 + d, d, s0, None);
        }
        assert_eq!(f.loop_gain(), None);
        for i in 0..100 {
            let (before, after) = ((-0.05 * i as f64).exp(), (i as f64 * 0.07).cos());
            let ym = ks * (k * before + ka * k * after + d);
            f.add(ym, d, before + after, Some(before));
        }
        let g = f.fault_gains().unwrap();
        assert!((g.loop_gain - ka * ks).abs() < 1e-9, "{g:?}");
        assert!((g.sensor_gain - ks).abs() < 1e-9, "{g:?}");
        assert_eq!(Fit::default().loop_gain(), None);
    }

    /// The loop-gain estimate on the bank's own model: the plant is the
    /// nominal shape with gain `k`, driven open loop by a persistently
    /// exciting `u`, the fault `(ka, ks)(t)` from 1 s on (the detection
    /// forced there). Returns, per point after the detection, the true
    /// `ka ks` and the estimate.
    fn on_the_model(gains: impl Fn(f64) -> (f64, f64), until: f64) -> Vec<(f64, Estimate)> {
        let set = BeamSet::paper();
        let d = Disturbance {
            amplitude: 0.1,
            time: 0.5,
        };
        let rule = EstimateRule {
            memory: 0.5,
            tolerance: 0.08,
            window: 0.4,
        };
        let mut bank = Bank::new(&set, d, (1.2, 6.0), 5e-4, 1.1, rule).unwrap();
        let plant = set.nominal();
        let ss = plant.transfer_function().realize().unwrap();
        let stepper = SisoStepper::new(&ss.discretize(H).unwrap()).unwrap();
        let mut x = vec![0.0; stepper.order()];
        let mut out = Vec::new();
        for i in 0..(until / H).round() as usize {
            let t = i as f64 * H;
            let (ka, ks) = gains(t);
            let u = -0.2 + 0.1 * (6.0 * t).sin() + 0.05 * (17.0 * t).cos();
            let ym = ks * (stepper.output(&x, 0.0) + d.at(t));
            let ev = bank.evaluate(ym, t, None);
            let detected = t >= ONSET;
            if let Some(e) = bank.commit(&ev, detected, H, u).unwrap() {
                out.push((ka * ks, e));
            }
            stepper.step(&mut x, ka * u);
        }
        out
    }

    const H: f64 = 1e-4;
    const ONSET: f64 = 1.0;

    #[test]
    fn a_fixed_fault_becomes_valid_and_right() {
        let points = on_the_model(|t| if t >= ONSET { (0.5, 0.6) } else { (1.0, 1.0) }, 3.0);
        let valid: Vec<f64> = points
            .iter()
            .filter(|(_, e)| e.valid)
            .map(|(p, e)| (e.loop_gain - p).abs() / p)
            .collect();
        assert!(
            valid.len() > points.len() / 2,
            "{} of {}",
            valid.len(),
            points.len()
        );
        let worst = valid.iter().copied().fold(0.0, f64::max);
        assert!(worst < 0.02, "{worst}");
        let (p, last) = points.last().copied().unwrap();
        assert!(
            last.valid && (last.loop_gain - p).abs() < 0.01 * p,
            "{last:?}"
        );
        assert!((last.sensor_gain - 0.6).abs() < 0.01, "{last:?}");
    }

    #[test]
    fn a_ramp_is_estimated_within_10_percent_or_not_valid() {
        // ka and ks from 0.8 at the onset to 0.4 a second later, then fixed.
        let ramp = |t: f64| {
            let x = ((t - ONSET) / 1.0).clamp(0.0, 1.0);
            let g = if t >= ONSET { 0.8 - 0.4 * x } else { 1.0 };
            (g, g)
        };
        let points = on_the_model(ramp, 4.0);
        let mut valid_after = 0;
        for &(p, e) in &points {
            if e.valid {
                let error = (e.loop_gain - p).abs() / p;
                assert!(error <= 0.1, "estimate {e:?} against {p}");
                valid_after += usize::from(p <= 0.16 + 1e-12);
            }
        }
        // The fit since the detection holds the ramp; the windows follow
        // the fault once it is fixed again.
        let (p, last) = points.last().copied().unwrap();
        assert!(valid_after > 0 && last.valid, "{valid_after}, {last:?}");
        assert!((last.loop_gain - p).abs() < 0.02 * p, "{last:?}");
        eprintln!(
            "valid points after the ramp: {valid_after} of {}",
            points.len()
        );
    }
}
