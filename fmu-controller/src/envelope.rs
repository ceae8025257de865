//! y_max(t): the worst-case fault-free closed-loop output over the plant set, for a
//! unit output-disturbance step at time 0.
//!
//! Each plant's loop with the nominal controller is discretized exactly (matrix
//! exponentials; the disturbance is constant after it occurs) and stepped on a
//! uniform grid of step `h`. The loop is either the continuous one or, by default,
//! the sampled-data loop a co-simulation with communication step `T` runs (plant
//! and controller each exact with their input held over `T`, `h` a multiple of
//! `T`): the detector sees `ym` only at communication points, and at `T = 1e-4 s`
//! that loop's response differs from the continuous one by up to 4% in the tail. Between grid points the output is
//! bounded by the larger end value plus the linear-interpolation error
//! `h²/8 · max|y''|`, with `y''` evaluated at both ends. The bound of each
//! interval is then widened to the intervals within `window` (at least one) on
//! both sides. The default window, 0.1 s, is about half a period of the beam's
//! first mode: the oscillating tail of a plant between the sampled ones peaks up to
//! half a period earlier or later than theirs, and over 300 plants drawn apart
//! from the envelope's own it took a factor of up to 1.43 over the unwidened
//! envelope but none above the widened one. It also keeps a disturbance that
//! arrives a little early or late covered.

use std::sync::{Arc, Mutex};

use beam::BeamParams;
use lti::{complex_eigenvalues_bounded, LtiError, StateSpace, MAX_ORDER};
use nalgebra::DMatrix;

/// The computed envelope for a unit disturbance step.
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    step: f64,
    /// `max_p |y_p(k h)|`, k = 0..=m (right limits at k = 0).
    samples: Vec<f64>,
    /// `max_p |y_p''(k h)|`, k = 0..=m.
    curvature: Vec<f64>,
    /// Upper bound for tau in `[k h, (k + 1) h)`, widened to the intervals
    /// `k - reach ..= k + reach`, stored at index `k + reach` for
    /// `k = -reach .. m + reach`.
    bound: Vec<f64>,
    reach: usize,
    plants: usize,
}

/// Fraction of a grid step within which a time counts as on the grid point.
const GRID_SNAP: f64 = 1e-6;

/// Envelopes kept by [`Envelope::compute_shared`].
pub const CACHE_ENTRIES: usize = 8;

type CacheEntry = (Vec<u64>, Arc<Envelope>);
static CACHE: Mutex<Vec<CacheEntry>> = Mutex::new(Vec::new());

/// Largest number of communication steps one grid step of a sampled envelope
/// may span (each is a matrix product at initialization).
pub const MAX_SUBSTEPS: usize = 100_000;

/// Largest number of grid points accepted.
pub const MAX_POINTS: usize = 10_000_000;
/// Largest plants × grid points accepted (a few seconds of computation).
pub const MAX_WORK: u64 = 2_000_000_000;

/// Weights of [`estimated_work`], in stepping operations (one multiply-add of the
/// vectorized grid loop): the fixed part per plant (realization, stability check,
/// matrix exponentials) and one substep of a sampled grid step, both per `n³`
/// (measured by `cargo bench -p fmu-controller`).
const FIXED_WEIGHT: f64 = 220.0;
const SUBSTEP_WEIGHT: f64 = 2.0;

/// Largest [`estimated_work`] an FMU initialization accepts: 0.8-1 s on an idle
/// machine of the kind the weights were measured on (0.35-0.55 ns per
/// operation), and just above the detection study's dense envelope (2128 plants
/// at the default grid and horizon, 2.48e9), which must stay possible.
pub const WORK_BUDGET: f64 = 2.6e9;

/// The work of [`Envelope::compute`] for `plants` loops of closed-loop order
/// `order`, `substeps` communication steps per grid step (0 for the continuous
/// loop) and `points` grid points, estimated before computing: the cost is
/// plants × (fixed + substeps + points), each term a power of the order.
pub fn estimated_work(plants: usize, order: usize, substeps: f64, points: f64) -> f64 {
    let n = order as f64;
    let per_plant = FIXED_WEIGHT * n * n * n
        + SUBSTEP_WEIGHT * substeps * (n * n * n + n * n)
        + points * (n * n + 2.0 * n);
    plants as f64 * per_plant
}

fn describe(p: &BeamParams) -> String {
    format!(
        "k = {}, w1 = {}, w2 = {}, w3 = {}, zeta1 = {}, zeta2 = {}, zeta3 = {}",
        p.k, p.w1, p.w2, p.w3, p.z1, p.z2, p.z3
    )
}

/// How the loop the envelope describes is closed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sampling {
    /// The continuous-time loop of the paper.
    Continuous,
    /// The loop as a co-simulation runs it: plant output sampled every `period`,
    /// controller discretized exactly with its input held, control held over the
    /// period (both sides read their inputs at the start of each step).
    Sampled { period: f64 },
}

/// One plant's disturbance-to-output loop on the grid, flattened for stepping:
/// `x <- ad x + bd`, `y = c x + d`, `y'' = c2 x + off2`.
struct Loop {
    n: usize,
    ad: Vec<f64>,
    bd: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    c2: Vec<f64>,
    off2: f64,
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
    out
}

/// Spectral radius of a square matrix (NaN if an eigenvalue is); an error when the
/// eigenvalues cannot be computed (non-finite entries, no convergence).
fn spectral_radius(m: &DMatrix<f64>) -> Result<f64, LtiError> {
    if m.is_empty() {
        return Ok(0.0);
    }
    let eigenvalues = complex_eigenvalues_bounded(m)?;
    Ok(eigenvalues.iter().fold(0.0f64, |a, z| {
        if z.norm().is_nan() {
            f64::NAN
        } else {
            a.max(z.norm())
        }
    }))
}

impl Loop {
    fn new(
        plant: &BeamParams,
        controller: &StateSpace,
        sampling: Sampling,
        grid: f64,
    ) -> Result<Self, String> {
        let who = || describe(plant);
        let ps = plant
            .transfer_function()
            .realize()
            .map_err(|e| format!("plant ({}): {e}", who()))?;
        let cl = StateSpace::closed_loop(&ps, controller)
            .map_err(|e| format!("closed loop with plant ({}): {e}", who()))?;
        if !cl.is_stable() {
            return Err(format!(
                "the fault-free closed loop with plant ({}) is unstable, so y_max does not \
                 exist: check gain_nominal, the controller parameters and the plant set",
                who()
            ));
        }
        let n = cl.order();
        if n > MAX_ORDER {
            return Err(format!("closed-loop order {n} exceeds {MAX_ORDER}"));
        }
        let (phi, gamma, c, d, c2, off2) = match sampling {
            Sampling::Continuous => {
                // Input 1 is the output disturbance d, output 0 is y.
                let b = cl.b.columns(1, 1).into_owned();
                let c = cl.c.rows(0, 1).into_owned();
                let d = cl.d[(0, 1)];
                let c2 = &c * &cl.a * &cl.a;
                let off2 = (&c * &cl.a * &b)[(0, 0)];
                let dy =
                    StateSpace::new(cl.a.clone(), b, c.clone(), DMatrix::from_element(1, 1, d))
                        .map_err(|e| format!("closed loop with plant ({}): {e}", who()))?;
                let disc = dy
                    .discretize(grid)
                    .map_err(|e| format!("parameter envelope_step = {grid}: {e}"))?;
                (disc.ad, disc.bd, c, d, c2, off2)
            }
            Sampling::Sampled { period } => sampled_loop(&ps, controller, period, grid)
                .map_err(|e| format!("sampled loop with plant ({}): {e}", who()))?,
        };
        // The sampled loop of a biproper controller carries one more state.
        let n = phi.nrows();
        let every = match sampling {
            Sampling::Sampled { period } => period,
            Sampling::Continuous => grid,
        };
        let rho = spectral_radius(&phi).map_err(|e| {
            format!(
                "the fault-free loop with plant ({}) sampled every {every} s: its spectral \
                 radius cannot be computed ({e}), so its stability is unknown: choose a \
                 smaller envelope_sampling or check gain_nominal",
                who()
            )
        })?;
        if rho.is_nan() || rho >= 1.0 {
            return Err(format!(
                "the fault-free loop with plant ({}) sampled every {every} s is unstable (spectral \
                 radius {rho}): choose a smaller envelope_sampling or check gain_nominal",
                who()
            ));
        }
        Ok(Loop {
            n,
            ad: flat(&phi),
            bd: gamma.iter().copied().collect(),
            c: c.iter().copied().collect(),
            d,
            c2: c2.iter().copied().collect(),
            off2,
        })
    }
}

type LoopMatrices = (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    f64,
    DMatrix<f64>,
    f64,
);

/// The sampled-data loop over one grid step of `grid = q · period`. With the states
/// `z = [xp; xc]` at a communication point and the disturbance on:
/// `y = Cp xp + 1`, `e = -y`, `u = Cc xc + Dc e`, `xp <- Fp xp + Gp u`,
/// `xc <- Fc xc + Gc e`. Between points the plant runs continuously with u held, so
/// `y'' = Cp Ap (Ap xp + Bp u)`.
///
/// With `Dc != 0` (no integrator) the `u` a master passes to the plant at a point
/// was computed before it set that point's `ym` (Jacobi: every output is read, then
/// every input set), so it carries the previous point's error: `u = Cc xc - Dc w`
/// with the state `w`, the previous `y` (0 before the disturbance), `w <- y`.
fn sampled_loop(
    ps: &StateSpace,
    cs: &StateSpace,
    period: f64,
    grid: f64,
) -> Result<LoopMatrices, String> {
    if ps.d.iter().any(|&x| x != 0.0) {
        return Err("the plant has direct feedthrough; a sampled loop needs none".into());
    }
    let ratio = (grid / period).round().max(1.0);
    if ratio.is_nan() || ratio > MAX_SUBSTEPS as f64 {
        return Err(format!(
            "parameters envelope_step and envelope_sampling = {period}: the grid step {grid} \
             spans {ratio} communication steps, more than {MAX_SUBSTEPS}"
        ));
    }
    let q = ratio as usize;
    let pd = ps
        .discretize(period)
        .map_err(|e| format!("parameter envelope_sampling = {period}: {e}"))?;
    let cd = cs
        .discretize(period)
        .map_err(|e| format!("parameter envelope_sampling = {period}: {e}"))?;
    let (np, nc) = (ps.order(), cs.order());
    let dc = cs.d[(0, 0)];
    if dc != 0.0 {
        return delayed_feedthrough_loop(ps, cs, &pd, &cd, q);
    }
    let n = np + nc;
    let mut m = DMatrix::zeros(n, n);
    m.view_mut((0, 0), (np, np))
        .copy_from(&(&pd.ad - &pd.bd * dc * &ps.c));
    m.view_mut((0, np), (np, nc)).copy_from(&(&pd.bd * &cs.c));
    m.view_mut((np, 0), (nc, np))
        .copy_from(&(-(&cd.bd * &ps.c)));
    m.view_mut((np, np), (nc, nc)).copy_from(&cd.ad);
    let mut g = DMatrix::zeros(n, 1);
    g.view_mut((0, 0), (np, 1)).copy_from(&(-(&pd.bd * dc)));
    g.view_mut((np, 0), (nc, 1)).copy_from(&(-&cd.bd));
    let (phi, gamma, c) = over_grid_step(&m, &g, q, ps);
    // y'' = Cp Ap² xp + Cp Ap Bp u, u = Cc xc - Dc (Cp xp + 1).
    let cab = (&ps.c * &ps.a * &ps.b)[(0, 0)];
    let mut c2 = DMatrix::zeros(1, n);
    c2.view_mut((0, 0), (1, np))
        .copy_from(&(&ps.c * &ps.a * &ps.a - &ps.c * (cab * dc)));
    c2.view_mut((0, np), (1, nc)).copy_from(&(&cs.c * cab));
    let off2 = -cab * dc;
    Ok((phi, gamma, c, 1.0, c2, off2))
}

/// One communication step `z <- M z + g` taken `q` times: `phi = M^q`,
/// `gamma = (I + M + ... + M^(q-1)) g`, and `y = c z + 1` with the plant's states
/// first.
fn over_grid_step(
    m: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: usize,
    ps: &StateSpace,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = m.nrows();
    let mut phi = DMatrix::identity(n, n);
    let mut gamma = DMatrix::zeros(n, 1);
    for _ in 0..q {
        gamma = m * &gamma + g;
        phi = m * &phi;
    }
    let mut c = DMatrix::zeros(1, n);
    c.view_mut((0, 0), (1, ps.order())).copy_from(&ps.c);
    (phi, gamma, c)
}

/// [`sampled_loop`] for `Dc != 0`: the states `z = [xp; xc; w]`.
fn delayed_feedthrough_loop(
    ps: &StateSpace,
    cs: &StateSpace,
    pd: &lti::Discrete,
    cd: &lti::Discrete,
    q: usize,
) -> Result<LoopMatrices, String> {
    let (np, nc) = (ps.order(), cs.order());
    let n = np + nc + 1;
    let dc = cs.d[(0, 0)];
    let mut m = DMatrix::zeros(n, n);
    m.view_mut((0, 0), (np, np)).copy_from(&pd.ad);
    m.view_mut((0, np), (np, nc)).copy_from(&(&pd.bd * &cs.c));
    m.view_mut((0, np + nc), (np, 1))
        .copy_from(&(-(&pd.bd * dc)));
    m.view_mut((np, 0), (nc, np))
        .copy_from(&(-(&cd.bd * &ps.c)));
    m.view_mut((np, np), (nc, nc)).copy_from(&cd.ad);
    m.view_mut((np + nc, 0), (1, np)).copy_from(&ps.c);
    let mut g = DMatrix::zeros(n, 1);
    g.view_mut((np, 0), (nc, 1)).copy_from(&(-&cd.bd));
    g[(np + nc, 0)] = 1.0;
    let (phi, gamma, c) = over_grid_step(&m, &g, q, ps);
    // y'' = Cp Ap² xp + Cp Ap Bp u, u = Cc xc - Dc w.
    let cab = (&ps.c * &ps.a * &ps.b)[(0, 0)];
    let mut c2 = DMatrix::zeros(1, n);
    c2.view_mut((0, 0), (1, np))
        .copy_from(&(&ps.c * &ps.a * &ps.a));
    c2.view_mut((0, np), (1, nc)).copy_from(&(&cs.c * cab));
    c2[(0, np + nc)] = -cab * dc;
    Ok((phi, gamma, c, 1.0, c2, 0.0))
}

/// Plants stepped together, one per lane, so the arithmetic vectorizes.
const LANES: usize = 4;

/// Up to [`LANES`] loops of the same order, interleaved lane by lane.
struct Batch {
    n: usize,
    ad: Vec<[f64; LANES]>,
    bd: Vec<[f64; LANES]>,
    c: Vec<[f64; LANES]>,
    c2: Vec<[f64; LANES]>,
    d: [f64; LANES],
    off2: [f64; LANES],
}

impl Batch {
    /// Interleaves `loops` (1..=LANES of them, all of order `n`); empty lanes repeat
    /// the last loop, which leaves the maxima unchanged.
    fn new(loops: &[Loop]) -> Option<Self> {
        let first = loops.first()?;
        let n = first.n;
        let lane = |l: usize| &loops[l.min(loops.len() - 1)];
        let pack = |f: &dyn Fn(&Loop) -> &[f64], len: usize| -> Vec<[f64; LANES]> {
            (0..len)
                .map(|i| std::array::from_fn(|l| f(lane(l)).get(i).copied().unwrap_or(0.0)))
                .collect()
        };
        Some(Batch {
            n,
            ad: pack(&|lp| &lp.ad, n * n),
            bd: pack(&|lp| &lp.bd, n),
            c: pack(&|lp| &lp.c, n),
            c2: pack(&|lp| &lp.c2, n),
            d: std::array::from_fn(|l| lane(l).d),
            off2: std::array::from_fn(|l| lane(l).off2),
        })
    }

    /// Steps the unit step responses over `samples.len()` grid points, folding
    /// `|y|` and `|y''|` into the running maxima.
    fn fold_into(&self, samples: &mut [f64], curvature: &mut [f64]) {
        let n = self.n;
        let mut x = vec![[0.0f64; LANES]; n];
        let mut next = vec![[0.0f64; LANES]; n];
        let last = samples.len().saturating_sub(1);
        let max_abs = |v: &[f64; LANES]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for (k, (e, pp)) in samples.iter_mut().zip(curvature.iter_mut()).enumerate() {
            let mut y = self.d;
            let mut ypp = self.off2;
            for ((c, c2), xi) in self.c.iter().zip(&self.c2).zip(&x) {
                for l in 0..LANES {
                    y[l] += c[l] * xi[l];
                    ypp[l] += c2[l] * xi[l];
                }
            }
            *e = e.max(max_abs(&y));
            *pp = pp.max(max_abs(&ypp));
            if k == last {
                break;
            }
            for ((nx, row), b) in next.iter_mut().zip(self.ad.chunks_exact(n)).zip(&self.bd) {
                let mut acc = *b;
                for (a, xj) in row.iter().zip(&x) {
                    for l in 0..LANES {
                        acc[l] += a[l] * xj[l];
                    }
                }
                *nx = acc;
            }
            std::mem::swap(&mut x, &mut next);
        }
    }
}

impl Envelope {
    /// Computes the envelope over `plants` with `controller` (nominal gain
    /// included) on `m` grid intervals of `step`.
    /// [`Envelope::compute`], memoized per process on the exact bits of its
    /// inputs: an importer creating many instances with the same parameters (a
    /// Monte Carlo study creates hundreds) computes the envelope once. The
    /// cache keeps the [`CACHE_ENTRIES`] most recent envelopes.
    pub fn compute_shared(
        plants: &[BeamParams],
        controller: &StateSpace,
        sampling: Sampling,
        step: f64,
        m: usize,
        window: f64,
    ) -> Result<Arc<Self>, String> {
        let mut key: Vec<u64> = Vec::with_capacity(plants.len() * 7 + controller.a.len() + 16);
        for p in plants {
            key.extend(p.to_array().iter().map(|v| v.to_bits()));
        }
        key.push(u64::MAX);
        for m in [&controller.a, &controller.b, &controller.c, &controller.d] {
            key.push(m.nrows() as u64);
            key.extend(m.iter().map(|v| v.to_bits()));
        }
        match sampling {
            Sampling::Continuous => key.push(0),
            Sampling::Sampled { period } => key.extend([1, period.to_bits()]),
        }
        key.extend([step.to_bits(), m as u64, window.to_bits()]);
        // A poisoned lock only means another thread panicked mid-insert; the
        // entries themselves are immutable, so the cache stays usable.
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, env)) = cache.iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(env));
        }
        // Computing under the lock lets concurrent instances with the same
        // parameters wait for one computation instead of repeating it.
        let env = Arc::new(Self::compute(
            plants, controller, sampling, step, m, window,
        )?);
        if cache.len() >= CACHE_ENTRIES {
            cache.remove(0);
        }
        cache.push((key, Arc::clone(&env)));
        Ok(env)
    }

    pub fn compute(
        plants: &[BeamParams],
        controller: &StateSpace,
        sampling: Sampling,
        step: f64,
        m: usize,
        window: f64,
    ) -> Result<Self, String> {
        if !(window.is_finite() && window >= 0.0) {
            return Err(format!(
                "parameter envelope_window = {window}: must not be negative"
            ));
        }
        if !(step.is_finite() && step > 0.0) {
            return Err(format!(
                "parameter envelope_step = {step}: must be positive"
            ));
        }
        let step = match sampling {
            Sampling::Continuous => step,
            Sampling::Sampled { period } => {
                if !(period.is_finite() && period > 0.0) {
                    return Err(format!(
                        "parameter envelope_sampling = {period}: must be positive"
                    ));
                }
                Self::grid_step(step, period)
            }
        };
        let m = m.max(1);
        let reach = (window / step).ceil().max(1.0);
        if reach > MAX_POINTS as f64 {
            return Err(format!(
                "parameters envelope_window = {window} and envelope_step = {step}: the bound \
                 would be widened by {reach} grid intervals each side, more than {MAX_POINTS}"
            ));
        }
        if m + 1 > MAX_POINTS || (m as u64 + 1) * (plants.len() as u64) > MAX_WORK {
            return Err(format!(
                "parameter envelope_step = {step}: {} grid points for {} plants is more than \
                 the initialization budget ({MAX_POINTS} points, {MAX_WORK} plant-points); \
                 use a larger envelope_step, a shorter horizon or fewer random plants",
                m + 1,
                plants.len()
            ));
        }
        let mut samples = vec![0.0; m + 1];
        let mut curvature = vec![0.0; m + 1];
        let loops = plants
            .iter()
            .map(|p| Loop::new(p, controller, sampling, step))
            .collect::<Result<Vec<_>, _>>()?;
        let mut rest = loops.as_slice();
        while !rest.is_empty() {
            let n = rest[0].n;
            let take = rest.iter().take(LANES).take_while(|lp| lp.n == n).count();
            let (batch, tail) = rest.split_at(take);
            if let Some(b) = Batch::new(batch) {
                b.fold_into(&mut samples, &mut curvature);
            }
            rest = tail;
        }
        let h2_8 = step * step / 8.0;
        // Interval k = 0..m-1.
        let intervals: Vec<f64> = (0..m)
            .map(|k| samples[k].max(samples[k + 1]) + h2_8 * curvature[k].max(curvature[k + 1]))
            .collect();
        // Widened by q intervals each side: index j = k + q for k = -q..m+q.
        let q = ((window / step).ceil() as usize).max(1);
        let bound = sliding_max(&intervals, q);
        Ok(Envelope {
            step,
            samples,
            curvature,
            bound,
            reach: q,
            plants: plants.len(),
        })
    }

    /// The grid step used for a requested `step` and sampling `period`: the nearest
    /// whole number (at least 1) of periods.
    pub fn grid_step(step: f64, period: f64) -> f64 {
        (step / period).round().max(1.0) * period
    }

    /// The grid step.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// `max_p |y_p(k h)|` for the unit step, k = 0..=m.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// `max_p |y_p''(k h)|` for the unit step, k = 0..=m.
    pub fn curvature(&self) -> &[f64] {
        &self.curvature
    }

    /// Number of plants the envelope covers.
    pub fn plants(&self) -> usize {
        self.plants
    }

    /// How many grid intervals each side the bound is widened by.
    pub fn reach(&self) -> usize {
        self.reach
    }

    /// Time covered after the disturbance (beyond it the bound is 0).
    pub fn horizon(&self) -> f64 {
        (self.samples.len() - 1) as f64 * self.step
    }

    /// Upper bound of `max_p |y_p(tau')|` over `|tau' - tau| <= window` (at least one
    /// grid step) for the unit step at `tau = 0`; 0 outside the widened horizon.
    pub fn bound_at(&self, tau: f64) -> f64 {
        self.bound_with_range(tau).0
    }

    /// [`Envelope::bound_at`] and a range `[lo, hi]` of tau around `tau` over which
    /// it certainly has the same value, so that a caller stepping through time
    /// can skip the lookup: the interior of `tau`'s grid interval (or the regions
    /// before and after the table), kept `2 GRID_SNAP` grid steps off the
    /// interval's ends. That margin is over 100 times the rounding of
    /// `tau / step` for every table size accepted (below `MAX_POINTS`). At a
    /// grid point the range runs from `tau` on through the interval it starts.
    pub fn bound_with_range(&self, tau: f64) -> (f64, f64, f64) {
        // A time a rounding error below a grid point belongs to the interval the
        // grid point starts: importers reach t = k h as a sum of steps or as a
        // product, and both must see the same bound.
        // Shifted by the reach, every index in the table is >= 0, so truncation
        // is the floor (and much cheaper than libm's round/floor on a baseline
        // x86-64 target, which the FMU binary must run on). Conversions go
        // through i64 (one instruction; usize takes a dozen on x86-64): every
        // argument is in (-0.5, len), so the values are the same.
        let reach = self.reach as i64 as f64;
        let x = tau / self.step + reach;
        let len = self.bound.len() as f64;
        let tau_of = |x: f64| (x - reach) * self.step;
        let margin = 2.0 * GRID_SNAP;
        // Also false for NaN.
        if !(x > -GRID_SNAP && x < len) {
            return if x >= len + margin {
                (0.0, tau_of(len + margin), f64::INFINITY)
            } else if x <= -margin {
                (0.0, f64::NEG_INFINITY, tau_of(-margin))
            } else {
                (0.0, tau, tau)
            };
        }
        let nearest = (x + 0.5) as i64 as f64;
        if (x - nearest).abs() < GRID_SNAP {
            // The interval the grid point starts has the same bound: the range
            // runs on to that interval's interior end.
            return match self.bound.get(nearest as i64 as usize) {
                Some(&v) => (v, tau, tau_of(nearest + 1.0 - margin).max(tau)),
                None => (0.0, tau, tau),
            };
        }
        if x < 0.0 {
            return (0.0, tau, tau);
        }
        let j = x as i64;
        let v = self.bound.get(j as usize).copied().unwrap_or(0.0);
        let j = j as f64;
        (v, tau_of(j + margin), tau_of(j + 1.0 - margin))
    }
}

/// `out[k + q] = max(v[k - q ..= k + q])` (clipped to `v`) for `k = -q .. len + q`,
/// in O(len) with a monotone queue.
fn sliding_max(v: &[f64], q: usize) -> Vec<f64> {
    let len = v.len();
    let mut out = Vec::with_capacity(len + 2 * q);
    let mut queue: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut next = 0usize;
    // Output index o covers v[o - 2q ..= o] (o = k + q).
    for o in 0..len + 2 * q {
        while next <= o && next < len {
            while queue.back().is_some_and(|&b| v[b] <= v[next]) {
                queue.pop_back();
            }
            queue.push_back(next);
            next += 1;
        }
        while queue.front().is_some_and(|&f| f + 2 * q < o) {
            queue.pop_front();
        }
        out.push(queue.front().map(|&f| v[f]).unwrap_or(0.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::sliding_max;

    #[test]
    fn sliding_max_matches_brute_force() {
        let v = [0.3, 1.0, 0.2, 0.0, 0.7, 0.1, 0.5, 0.4];
        for q in 1..5 {
            let fast = sliding_max(&v, q);
            assert_eq!(fast.len(), v.len() + 2 * q);
            for (o, &x) in fast.iter().enumerate() {
                let k = o as i64 - q as i64;
                let lo = (k - q as i64).max(0) as usize;
                let hi = ((k + q as i64).min(v.len() as i64 - 1)) as usize;
                let brute = v[lo..=hi].iter().fold(0.0f64, |a, &b| a.max(b));
                assert_eq!(x, brute, "q = {q}, k = {k}");
            }
        }
    }
}
