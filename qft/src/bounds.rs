//! QFT bounds on the nominal loop `L0 = kappa0 P0 G` (Chait–Yaniv quadratic
//! inequalities), their union over the template and their intersection over
//! specifications, plus the brute-force grid evaluation used as the test oracle.
//!
//! For a template point `kappa P_i = rho e^{j delta} * kappa0 P0` and a loop
//! `L0 = m e^{j phi}`, every specification is a quadratic inequality
//! `a m² + b m + c >= 0` in the unknown magnitude `m = |L0|` with `cos(phi + delta)`
//! in `b`; the magnitudes where it fails are the forbidden set for that point.

use crate::spec::{Spec, SpecKind};
use crate::template::Template;
use lti::{db, Complex64};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Serialize, Serializer};

/// A union of disjoint open intervals of `|L0|` (linear magnitude), sorted.
/// `lo = 0` means unbounded below, `hi = inf` unbounded above.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MagSet(pub Vec<(f64, f64)>);

impl MagSet {
    /// The empty set.
    pub fn empty() -> Self {
        MagSet(Vec::new())
    }

    /// Whether nothing is forbidden.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Sorts and merges arbitrary intervals (consumes the buffer's contents).
    pub fn from_unsorted(buf: &mut Vec<(f64, f64)>) -> Self {
        if buf.is_empty() {
            return MagSet::empty();
        }
        buf.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut out: Vec<(f64, f64)> = Vec::with_capacity(2);
        for &(lo, hi) in buf.iter() {
            match out.last_mut() {
                Some(last) if lo <= last.1 => {
                    if hi > last.1 {
                        last.1 = hi;
                    }
                }
                _ => out.push((lo, hi)),
            }
        }
        buf.clear();
        MagSet(out)
    }

    /// Union with another set.
    pub fn union(&self, other: &MagSet) -> MagSet {
        let mut buf: Vec<(f64, f64)> = self.0.iter().chain(other.0.iter()).copied().collect();
        MagSet::from_unsorted(&mut buf)
    }

    /// Whether `m` is forbidden (strictly inside an interval).
    pub fn contains(&self, m: f64) -> bool {
        self.0.iter().any(|&(lo, hi)| lo < m && m < hi)
    }

    /// Signed distance in dB from `m` to the set's boundary: positive outside (how far
    /// `m` may move before entering), negative inside (how deep it is).
    /// `inf` when the set is empty.
    pub fn margin_db(&self, m: f64) -> f64 {
        let x = db(m);
        let mut best = f64::INFINITY;
        for &(lo, hi) in &self.0 {
            let (l, h) = (db(lo), db(hi));
            if l < x && x < h {
                return -(x - l).min(h - x);
            }
            best = best.min((l - x).abs()).min((x - h).abs());
        }
        best
    }

    /// The allowed set: the complement in (0, inf), as closed intervals.
    pub fn complement(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut start = 0.0;
        for &(lo, hi) in &self.0 {
            if lo > start {
                out.push((start, lo));
            }
            start = hi;
        }
        if start < f64::INFINITY {
            out.push((start, f64::INFINITY));
        }
        out
    }

    /// Every endpoint multiplied by `k > 0`.
    pub fn scaled(&self, k: f64) -> MagSet {
        MagSet(self.0.iter().map(|&(a, b)| (a * k, b * k)).collect())
    }

    /// Whether an interval reaches 0 (the bound asks L0 to be above it: open bound).
    pub fn has_lower_open(&self) -> bool {
        self.0.first().is_some_and(|&(lo, _)| lo <= 0.0)
    }

    /// Whether an interval reaches infinity (the bound asks L0 to be below it).
    pub fn has_upper_open(&self) -> bool {
        self.0.last().is_some_and(|&(_, hi)| hi == f64::INFINITY)
    }

    /// Whether some interval is bounded on both sides (a closed bound).
    pub fn has_closed(&self) -> bool {
        self.0
            .iter()
            .any(|&(lo, hi)| lo > 0.0 && hi < f64::INFINITY)
    }
}

/// Serialized in dB as `[[lo_db, hi_db], ...]`, `null` for an unbounded end.
impl Serialize for MagSet {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let mut seq = ser.serialize_seq(Some(self.0.len()))?;
        for &(lo, hi) in &self.0 {
            let l = (lo > 0.0).then(|| db(lo));
            let h = (hi < f64::INFINITY).then(|| db(hi));
            seq.serialize_element(&[l, h])?;
        }
        seq.end()
    }
}

/// The phases of the nominal loop on which bounds are computed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseGrid {
    /// First phase (degrees).
    pub start_deg: f64,
    /// Step (degrees).
    pub step_deg: f64,
    /// Number of phases.
    pub count: usize,
}

impl Default for PhaseGrid {
    /// -360..0 degrees in 1 degree steps (361 phases).
    fn default() -> Self {
        PhaseGrid::with_step(1.0)
    }
}

impl PhaseGrid {
    /// -360..0 degrees with the given step (the end included when it divides 360).
    pub fn with_step(step_deg: f64) -> Self {
        let count = if step_deg > 0.0 && step_deg.is_finite() {
            ((360.0 / step_deg + 1e-9).floor() as usize).saturating_add(1)
        } else {
            0
        };
        PhaseGrid {
            start_deg: -360.0,
            step_deg,
            count,
        }
    }

    /// Phases in degrees.
    pub fn phases_deg(&self) -> Vec<f64> {
        (0..self.count)
            .map(|i| self.start_deg + self.step_deg * i as f64)
            .collect()
    }

    /// Positive finite step and a sane count.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.step_deg.is_finite() && self.step_deg > 0.0 && self.step_deg <= 90.0) {
            return Err(format!(
                "phase step {} degrees must be in (0, 90]",
                self.step_deg
            ));
        }
        if self.count == 0 || self.count > 3_600_001 {
            return Err(format!("phase grid has {} points", self.count));
        }
        if !self.start_deg.is_finite() {
            return Err(format!("phase grid start {} is not finite", self.start_deg));
        }
        Ok(())
    }
}

/// Forbidden set of `a m² + b m + c < 0` for `m > 0`: up to two open intervals.
#[inline]
pub fn quadratic_forbidden(a: f64, b: f64, c: f64) -> [Option<(f64, f64)>; 2] {
    const INF: f64 = f64::INFINITY;
    if a == 0.0 {
        if b > 0.0 {
            let r = -c / b;
            return [(r > 0.0).then_some((0.0, r)), None];
        }
        if b < 0.0 {
            let r = -c / b;
            return [Some((r.max(0.0), INF)), None];
        }
        return [(c < 0.0).then_some((0.0, INF)), None];
    }
    if a > 0.0 && c > 0.0 && b >= 0.0 {
        // both roots negative (or complex): nothing forbidden for m > 0
        return [None, None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc <= 0.0 {
        return if a > 0.0 {
            [None, None]
        } else {
            [Some((0.0, INF)), None]
        };
    }
    let sq = disc.sqrt();
    let q = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
    let (r1, r2) = {
        let x = q / a;
        let y = if q != 0.0 { c / q } else { -x };
        if x < y {
            (x, y)
        } else {
            (y, x)
        }
    };
    if a > 0.0 {
        if r2 <= 0.0 {
            [None, None]
        } else {
            [Some((r1.max(0.0), r2)), None]
        }
    } else if r2 <= 0.0 {
        [Some((0.0, INF)), None]
    } else if r1 <= 0.0 {
        [Some((r2, INF)), None]
    } else {
        [Some((0.0, r1)), Some((r2, INF))]
    }
}

/// A template prepared for bound computation at one frequency.
///
/// Speed: for every specification only the linear coefficient of the quadratic depends
/// on the phase, so the product of its roots, and with it the geometric centre of each
/// point's forbidden interval, is fixed per frequency. For robust stability and output
/// disturbance the centres are ordered by `|P_i / P0|` alone; sorted once here, each
/// phase's union is then a single stack sweep instead of a sort.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// Frequency (rad/s).
    pub w: f64,
    cos_d: Vec<f64>,
    sin_d: Vec<f64>,
    rho: Vec<f64>,
    pabs: Vec<f64>,
    /// `(cos delta, sin delta, 1/rho)` by decreasing `rho` (increasing interval centre).
    sorted: Vec<(f64, f64, f64)>,
    k_lo: f64,
    k_hi: f64,
    k_samples: Vec<f64>,
    p0: f64,
    kappa0: f64,
}

/// Collects forbidden intervals: those reaching 0 or infinity as a running bound,
/// bounded ones either merged on a stack (when arriving by increasing centre) or
/// buffered for a sort.
struct Collector<'a> {
    below: f64,
    above: f64,
    stack: Vec<(f64, f64)>,
    buf: &'a mut Vec<(f64, f64)>,
    sorted: bool,
}

impl<'a> Collector<'a> {
    fn new(buf: &'a mut Vec<(f64, f64)>, sorted: bool) -> Self {
        buf.clear();
        Collector {
            below: 0.0,
            above: f64::INFINITY,
            stack: Vec::new(),
            buf,
            sorted,
        }
    }

    #[inline]
    fn push(&mut self, lo: f64, hi: f64) {
        if lo <= 0.0 {
            if hi > self.below {
                self.below = hi;
            }
        } else if hi == f64::INFINITY {
            if lo < self.above {
                self.above = lo;
            }
        } else if self.sorted {
            // Centres arrive in increasing order, so every stacked segment starts below
            // this interval's end: the overlapping ones are a suffix of the stack.
            let (mut lo, mut hi) = (lo, hi);
            while let Some(&(tl, th)) = self.stack.last() {
                if th < lo {
                    break;
                }
                lo = lo.min(tl);
                hi = hi.max(th);
                self.stack.pop();
            }
            self.stack.push((lo, hi));
        } else {
            self.buf.push((lo, hi));
        }
    }

    fn finish(self) -> MagSet {
        let Collector {
            below,
            above,
            mut stack,
            buf,
            sorted,
        } = self;
        if !sorted {
            stack = MagSet::from_unsorted(buf).0;
        }
        if below > 0.0 {
            stack.push((0.0, below));
        }
        if above < f64::INFINITY {
            stack.push((above, f64::INFINITY));
        }
        if below > 0.0 || above < f64::INFINITY {
            MagSet::from_unsorted(&mut stack)
        } else {
            MagSet(stack)
        }
    }
}

impl Prepared {
    /// `loop_gain_samples` are absolute loop gains used for the specifications that
    /// are not exact over the loop-gain interval.
    pub fn new(t: &Template, loop_gain_samples: &[f64]) -> Self {
        let n = t.points.len();
        let mut cos_d = Vec::with_capacity(n);
        let mut sin_d = Vec::with_capacity(n);
        let mut rho = Vec::with_capacity(n);
        let mut pabs = Vec::with_capacity(n);
        // P_i / P0 with the nominal's fault gain taken out: loop gains enter separately.
        let inv0 = t.nominal_loop_gain / t.nominal;
        for &p in &t.points {
            let r = p * inv0;
            let m = r.norm();
            cos_d.push(r.re / m);
            sin_d.push(r.im / m);
            rho.push(m);
            pabs.push(p.norm());
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_unstable_by(|&a, &b| rho[b].total_cmp(&rho[a]));
        let sorted = order
            .iter()
            .map(|&i| (cos_d[i], sin_d[i], 1.0 / rho[i]))
            .collect();
        Prepared {
            w: t.w,
            cos_d,
            sin_d,
            rho,
            pabs,
            sorted,
            k_lo: t.loop_gain.lo,
            k_hi: t.loop_gain.hi,
            k_samples: if loop_gain_samples.is_empty() {
                vec![t.loop_gain.lo, t.loop_gain.hi]
            } else {
                loop_gain_samples.to_vec()
            },
            p0: t.nominal.norm(),
            kappa0: t.nominal_loop_gain,
        }
    }

    /// Number of template points.
    pub fn len(&self) -> usize {
        self.rho.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.rho.is_empty()
    }

    /// Forbidden `|L0|` at loop phase `phi` (radians) for one specification with
    /// weight value `wt`. `buf` is scratch space.
    pub fn forbidden(
        &self,
        kind: SpecKind,
        wt: f64,
        phi: f64,
        buf: &mut Vec<(f64, f64)>,
    ) -> MagSet {
        let (sp, cp) = phi.sin_cos();
        let w2 = wt * wt;
        // Loop gains relative to the nominal one.
        let klo = self.k_lo / self.kappa0;
        let khi = self.k_hi / self.kappa0;
        match kind {
            SpecKind::RobustStability | SpecKind::OutputDisturbance => {
                let mut col = Collector::new(buf, true);
                // Quadratic in y = rho * kappa * m, identical for every point up to cos(psi).
                let (a, c) = if kind == SpecKind::RobustStability {
                    (w2 - 1.0, w2)
                } else {
                    (w2, w2 - 1.0)
                };
                let (ihi, ilo) = (1.0 / khi, 1.0 / klo);
                for &(cd, sd, irho) in &self.sorted {
                    let cpsi = cp * cd - sp * sd;
                    let [f1, f2] = quadratic_forbidden(a, 2.0 * w2 * cpsi, c);
                    // union over kappa in [klo, khi] of F / (rho kappa)
                    if let Some((lo, hi)) = f1 {
                        col.push(lo * irho * ihi, hi * irho * ilo);
                    }
                    if let Some((lo, hi)) = f2 {
                        col.push(lo * irho * ihi, hi * irho * ilo);
                    }
                }
                col.finish()
            }
            SpecKind::InputDisturbance => {
                let mut col = Collector::new(buf, false);
                for i in 0..self.rho.len() {
                    let cpsi = cp * self.cos_d[i] - sp * self.sin_d[i];
                    let (rho, pa) = (self.rho[i], self.pabs[i]);
                    for &k in &self.k_samples {
                        let kr = k / self.kappa0;
                        let pk = k * pa;
                        let [f1, f2] = quadratic_forbidden(w2, 2.0 * w2 * cpsi, w2 - pk * pk);
                        for (lo, hi) in [f1, f2].into_iter().flatten() {
                            col.push(lo / (rho * kr), hi / (rho * kr));
                        }
                    }
                }
                col.finish()
            }
            SpecKind::ControlEffort => {
                let mut col = Collector::new(buf, false);
                let ip2 = 1.0 / (self.p0 * self.p0);
                for i in 0..self.rho.len() {
                    let cpsi = cp * self.cos_d[i] - sp * self.sin_d[i];
                    for &k in &self.k_samples {
                        let y = self.rho[i] * k / self.kappa0;
                        let [f1, f2] =
                            quadratic_forbidden(w2 * y * y - ip2, 2.0 * w2 * y * cpsi, w2);
                        for (lo, hi) in [f1, f2].into_iter().flatten() {
                            col.push(lo, hi);
                        }
                    }
                }
                col.finish()
            }
        }
    }

    /// Forbidden `|L0|` at phase `phi` for several specifications at once (their union).
    pub fn forbidden_all(
        &self,
        specs: &[(SpecKind, f64)],
        phi: f64,
        buf: &mut Vec<(f64, f64)>,
    ) -> MagSet {
        specs.iter().fold(MagSet::empty(), |acc, &(kind, wt)| {
            let f = self.forbidden(kind, wt, phi, buf);
            if acc.is_empty() {
                f
            } else {
                acc.union(&f)
            }
        })
    }
}

/// Brute-force oracle: for each magnitude `mags[k]` (linear) at loop phase `phi`
/// (radians), whether some template point and some loop gain of `loop_gains` violate
/// the specification, evaluated directly as a closed-loop magnitude.
pub fn brute_force(
    t: &Template,
    kind: SpecKind,
    wt: f64,
    phi: f64,
    mags: &[f64],
    loop_gains: &[f64],
) -> Vec<bool> {
    let p0 = t.nominal;
    mags.iter()
        .map(|&m| {
            let l0 = Complex64::from_polar(m, phi);
            let g = l0 / p0;
            t.points.iter().any(|&p| {
                loop_gains.iter().any(|&k| {
                    let pk = p * k;
                    kind.value(pk * g, pk, g) > wt
                })
            })
        })
        .collect()
}

/// Bounds of one specification at one frequency, per phase of the grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpecBound {
    /// Index of the specification in the problem.
    pub spec: usize,
    /// Weight value at this frequency.
    pub weight: f64,
    /// Forbidden `|L0|` per phase.
    pub forbidden: Vec<MagSet>,
}

/// What kind of bound a frequency has, in QFT terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundShape {
    /// Nothing forbidden.
    None,
    /// L0 must stay outside a closed region.
    Closed,
    /// L0 must lie above (or below) a curve.
    Open,
    /// Both.
    Mixed,
}

/// Bounds at one design frequency.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyBound {
    /// Frequency (rad/s).
    pub w: f64,
    /// Each applicable specification on its own.
    pub specs: Vec<SpecBound>,
    /// Their union: the forbidden `|L0|` per phase.
    pub combined: Vec<MagSet>,
    /// Open, closed or both.
    pub shape: BoundShape,
}

/// Bounds at every design frequency on a phase grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bounds {
    /// The grid of nominal-loop phases (degrees).
    pub phases_deg: Vec<f64>,
    /// Per design frequency.
    pub frequencies: Vec<FrequencyBound>,
}

/// The specifications applying at `w`, as (kind, weight value) pairs with their indices.
pub fn specs_at(specs: &[Spec], w: f64) -> Vec<(usize, SpecKind, f64)> {
    specs
        .iter()
        .enumerate()
        .filter(|(_, s)| s.applies(w))
        .map(|(i, s)| (i, s.kind, s.weight.at(w)))
        .collect()
}

fn shape_of(sets: &[MagSet]) -> BoundShape {
    let open = sets
        .iter()
        .any(|s| s.has_lower_open() || s.has_upper_open());
    let closed = sets.iter().any(|s| s.has_closed());
    match (open, closed) {
        (false, false) => BoundShape::None,
        (false, true) => BoundShape::Closed,
        (true, false) => BoundShape::Open,
        (true, true) => BoundShape::Mixed,
    }
}

impl Bounds {
    /// Bounds for every template (one per design frequency) and specification.
    pub fn compute(
        templates: &[Template],
        specs: &[Spec],
        grid: &PhaseGrid,
        loop_gain_samples: &[f64],
    ) -> Self {
        let phases = grid.phases_deg();
        let mut buf = Vec::new();
        let frequencies = templates
            .iter()
            .map(|t| {
                let prep = Prepared::new(t, loop_gain_samples);
                let active = specs_at(specs, t.w);
                let per: Vec<SpecBound> = active
                    .iter()
                    .map(|&(i, kind, wt)| SpecBound {
                        spec: i,
                        weight: wt,
                        forbidden: phases
                            .iter()
                            .map(|p| prep.forbidden(kind, wt, p.to_radians(), &mut buf))
                            .collect(),
                    })
                    .collect();
                let combined: Vec<MagSet> = (0..phases.len())
                    .map(|k| {
                        per.iter()
                            .fold(MagSet::empty(), |acc, b| acc.union(&b.forbidden[k]))
                    })
                    .collect();
                FrequencyBound {
                    w: t.w,
                    shape: shape_of(&combined),
                    specs: per,
                    combined,
                }
            })
            .collect();
        Bounds {
            phases_deg: phases,
            frequencies,
        }
    }
}

/// One design frequency of a loop check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopPoint {
    /// Frequency (rad/s).
    pub w: f64,
    /// `|L0|` (dB).
    pub l0_db: f64,
    /// Phase of L0 (degrees, in (-360, 0]).
    pub l0_phase_deg: f64,
    /// Distance to the nearest bound (dB): positive outside every bound.
    pub margin_db: f64,
    /// The specification whose bound is nearest.
    pub binding_spec: Option<usize>,
}

/// Whether a nominal loop lies outside every bound, and by how much.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopCheck {
    /// Per design frequency.
    pub points: Vec<LoopPoint>,
    /// Smallest margin (dB); negative when a bound is violated.
    pub worst_margin_db: f64,
    /// Where.
    pub worst_w: f64,
    /// Every margin non-negative.
    pub passes: bool,
}

/// Checks the nominal loop `l0(w)` against the bounds of every template, computed at
/// L0's exact phase (no phase-grid rounding).
pub fn check_loop(
    templates: &[Template],
    specs: &[Spec],
    loop_gain_samples: &[f64],
    l0: impl Fn(f64) -> Complex64,
) -> LoopCheck {
    let mut buf = Vec::new();
    let points: Vec<LoopPoint> = templates
        .iter()
        .map(|t| {
            let prep = Prepared::new(t, loop_gain_samples);
            let l = l0(t.w);
            let (m, phi) = l.to_polar();
            let mut best = f64::INFINITY;
            let mut binding = None;
            for (i, kind, wt) in specs_at(specs, t.w) {
                let f = prep.forbidden(kind, wt, phi, &mut buf);
                let mg = f.margin_db(m);
                if mg < best {
                    best = mg;
                    binding = Some(i);
                }
            }
            LoopPoint {
                w: t.w,
                l0_db: db(m),
                l0_phase_deg: crate::template::phase_deg(l),
                margin_db: best,
                binding_spec: binding,
            }
        })
        .collect();
    let (worst_margin_db, worst_w) =
        points
            .iter()
            .map(|p| (p.margin_db, p.w))
            .fold(
                (f64::INFINITY, f64::NAN),
                |a, b| if b.0 < a.0 { b } else { a },
            );
    LoopCheck {
        passes: worst_margin_db >= 0.0,
        points,
        worst_margin_db,
        worst_w,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use beam::Interval;
    use lti::from_db;

    fn single_point(w: f64) -> Template {
        Template {
            w,
            nominal: Complex64::new(1.0, 0.0),
            points: vec![Complex64::new(1.0, 0.0)],
            loop_gain: Interval::point(1.0),
            nominal_loop_gain: 1.0,
        }
    }

    #[test]
    fn m_circle_closed_form_at_minus_180() {
        // A single-point template with M = 1.6 dB forbids |L0| from -5.26 dB to +15.48 dB
        // at -180 degrees: M/(M+1) and M/(M-1).
        let m = from_db(1.6);
        let prep = Prepared::new(&single_point(1.0), &[]);
        let mut buf = Vec::new();
        let f = prep.forbidden(SpecKind::RobustStability, m, std::f64::consts::PI, &mut buf);
        assert_eq!(f.0.len(), 1);
        let (lo, hi) = f.0[0];
        assert!((lo - m / (m + 1.0)).abs() < 1e-14);
        assert!((hi - m / (m - 1.0)).abs() < 1e-12);
        assert!((db(lo) - (-5.26)).abs() < 0.005);
        assert!((db(hi) - 15.48).abs() < 0.005);
        // The bound spans |phase + 180| < acos(sqrt(1 - 1/M²)) = 56.28 degrees.
        let half = (1.0 - 1.0 / (m * m)).sqrt().acos().to_degrees();
        assert!((half - 56.28).abs() < 0.005, "{half}");
        for d in [-56.2, 0.0, 56.2] {
            let phi = (-180.0f64 + d).to_radians();
            assert!(!prep
                .forbidden(SpecKind::RobustStability, m, phi, &mut buf)
                .is_empty());
        }
        for d in [-56.35, 56.35, 90.0, 180.0] {
            let phi = (-180.0f64 + d).to_radians();
            assert!(prep
                .forbidden(SpecKind::RobustStability, m, phi, &mut buf)
                .is_empty());
        }
    }

    #[test]
    fn quadratic_forbidden_covers_all_sign_cases() {
        // m² - 3m + 2 < 0 on (1, 2)
        assert_eq!(
            quadratic_forbidden(1.0, -3.0, 2.0),
            [Some((1.0, 2.0)), None]
        );
        // -(m-1)(m-2) < 0 outside [1, 2]
        assert_eq!(
            quadratic_forbidden(-1.0, 3.0, -2.0),
            [Some((0.0, 1.0)), Some((2.0, f64::INFINITY))]
        );
        // m² + m + 1: never negative
        assert_eq!(quadratic_forbidden(1.0, 1.0, 1.0), [None, None]);
        // m² - 1 < 0 on (0, 1) for m > 0
        assert_eq!(
            quadratic_forbidden(1.0, 0.0, -1.0),
            [Some((0.0, 1.0)), None]
        );
        // linear: 2m - 4 < 0 on (0, 2); -2m + 4 < 0 on (2, inf)
        assert_eq!(
            quadratic_forbidden(0.0, 2.0, -4.0),
            [Some((0.0, 2.0)), None]
        );
        assert_eq!(
            quadratic_forbidden(0.0, -2.0, 4.0),
            [Some((2.0, f64::INFINITY)), None]
        );
        assert_eq!(
            quadratic_forbidden(-1.0, 0.0, -1.0),
            [Some((0.0, f64::INFINITY)), None]
        );
    }

    #[test]
    fn magset_merges_and_measures() {
        let mut buf = vec![(3.0, 4.0), (1.0, 2.0), (1.5, 2.5), (10.0, f64::INFINITY)];
        let s = MagSet::from_unsorted(&mut buf);
        assert_eq!(s.0, vec![(1.0, 2.5), (3.0, 4.0), (10.0, f64::INFINITY)]);
        assert!(s.contains(2.0) && !s.contains(2.7) && s.contains(1e9));
        assert_eq!(s.complement(), vec![(0.0, 1.0), (2.5, 3.0), (4.0, 10.0)]);
        // 2 is inside (1, 2.5): depth min(20log2, 20log1.25) = 1.938 dB
        assert!((s.margin_db(2.0) + db(1.25f64)).abs() < 1e-12);
        assert!((s.margin_db(0.5) - db(2f64)).abs() < 1e-12);
        let j = serde_json::to_string(&MagSet(vec![(0.0, 1.0), (10.0, f64::INFINITY)])).unwrap();
        assert_eq!(j, "[[null,0.0],[20.0,null]]");
    }

    #[test]
    fn phase_grid_default_is_361_degrees() {
        let g = PhaseGrid::default();
        assert_eq!(g.count, 361);
        let p = g.phases_deg();
        assert_eq!((p[0], p[360]), (-360.0, 0.0));
        assert_eq!(PhaseGrid::with_step(5.0).count, 73);
        assert!(PhaseGrid::with_step(0.0).validate().is_err());
    }
}
