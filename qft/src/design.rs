//! Fixed-structure design: with the controller's poles and zeros given, the gains
//! that put the nominal loop outside every bound.
//!
//! For `G = g C1` the phase of `L0 = g kappa0 P0 C1` does not depend on `g > 0`, so at
//! each frequency the forbidden set of `|L0|` at that one phase, divided by
//! `|kappa0 P0 C1|`, is exactly the set of forbidden gains.

use crate::bounds::{specs_at, MagSet, Prepared};
use crate::family::{PlantFamily, PlantSet};
use crate::spec::{Spec, SpecKind};
use crate::template::Template;
use lti::Factored;
use serde::ser::SerializeSeq;
use serde::{Serialize, Serializer};

/// A union of disjoint closed gain intervals, sorted; `hi` may be infinite.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct GainSet(pub Vec<(f64, f64)>);

/// Serialized as `[[lo, hi], ...]`, `null` for an infinite end.
impl Serialize for GainSet {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        let mut seq = ser.serialize_seq(Some(self.0.len()))?;
        for &(lo, hi) in &self.0 {
            let h = hi.is_finite().then_some(hi);
            seq.serialize_element(&(lo, h))?;
        }
        seq.end()
    }
}

impl GainSet {
    /// All gains `(0, inf)`.
    pub fn all() -> Self {
        GainSet(vec![(0.0, f64::INFINITY)])
    }

    /// The allowed gains when `forbidden` is the forbidden `|L0|` and `scale = |L0| / g`.
    pub fn from_forbidden(forbidden: &MagSet, scale: f64) -> Self {
        GainSet(
            forbidden
                .complement()
                .into_iter()
                .map(|(a, b)| (a / scale, b / scale))
                .collect(),
        )
    }

    /// Intersection of two sorted interval lists.
    pub fn intersect(&self, other: &GainSet) -> GainSet {
        let mut out = Vec::new();
        let (mut i, mut j) = (0, 0);
        while i < self.0.len() && j < other.0.len() {
            let (a0, a1) = self.0[i];
            let (b0, b1) = other.0[j];
            let lo = a0.max(b0);
            let hi = a1.min(b1);
            if lo <= hi {
                out.push((lo, hi));
            }
            if a1 < b1 {
                i += 1;
            } else {
                j += 1;
            }
        }
        GainSet(out)
    }

    /// Whether `g` is allowed.
    pub fn contains(&self, g: f64) -> bool {
        self.0.iter().any(|&(lo, hi)| lo <= g && g <= hi)
    }

    /// The interval containing `g`.
    pub fn component(&self, g: f64) -> Option<(f64, f64)> {
        self.0.iter().copied().find(|&(lo, hi)| lo <= g && g <= hi)
    }

    /// Whether nothing is allowed.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The gains of this set up to `cap`.
    pub fn below(&self, cap: f64) -> GainSet {
        self.intersect(&GainSet(vec![(0.0, cap)]))
    }

    /// The largest gain of the bounded range at or below `g`: the range containing `g`
    /// when it is bounded, otherwise the highest bounded range below `g`. An unbounded
    /// top range `[b, inf)` above a forbidden band only holds because `|L|` stays above
    /// every bound at the frequencies checked, so it caps nothing; infinite only when no
    /// bounded range lies at or below `g` (the specification forbids no gain there).
    pub fn cap_at(&self, g: f64) -> Option<f64> {
        let below = || {
            self.0
                .iter()
                .rev()
                .find(|&&(_, hi)| hi < g)
                .map(|&(_, hi)| hi)
        };
        match self.component(g) {
            Some((_, hi)) if hi.is_finite() => Some(hi),
            Some((_, hi)) => below().or(Some(hi)),
            None => below(),
        }
    }
}

impl GainDesign {
    /// The gains allowed at every design frequency that robust stability does not cap
    /// away; empty when only the high-gain region above the cap is left.
    pub fn usable(&self) -> GainSet {
        usable(&self.allowed, self.max_gain_robust_stability)
    }

    /// The same on the dense grid.
    pub fn dense_usable(&self) -> GainSet {
        usable(&self.dense_allowed, self.dense_max_gain_robust_stability)
    }
}

fn usable(allowed: &GainSet, cap: Option<f64>) -> GainSet {
    match cap {
        Some(c) => allowed.below(c),
        None => GainSet::default(),
    }
}

/// Allowed gains at one frequency.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyGains {
    /// Frequency (rad/s).
    pub w: f64,
    /// Gains meeting every applicable specification's bound.
    pub allowed: GainSet,
    /// The gain at which the bound is met with equality from below (the smallest
    /// allowed gain above the lowest forbidden range), if any.
    pub min_gain: Option<f64>,
}

/// Result of the fixed-structure gain design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GainDesign {
    /// The structure (gain 1).
    pub structure: String,
    /// Allowed gains per design frequency.
    pub per_frequency: Vec<FrequencyGains>,
    /// Gains allowed at every design frequency.
    pub allowed: GainSet,
    /// Smallest gain meeting all bounds with a nominally stable loop.
    pub min_gain: Option<f64>,
    /// Largest gain allowed by robust stability alone at the design frequencies: the
    /// top of its bounded range at or below `min_gain` ([`GainSet::cap_at`]).
    pub max_gain_robust_stability: Option<f64>,
    /// Gains meeting every specification on the dense grid too (not only at the design
    /// frequencies).
    pub dense_allowed: GainSet,
    /// The same cap on the whole dense grid ([`GainSet::cap_at`] of `min_gain`).
    pub dense_max_gain_robust_stability: Option<f64>,
    /// Whether the nominal loop is stable at `min_gain` (None when the plant is not rational).
    pub nominally_stable: Option<bool>,
    /// Number of frequencies of the dense grid.
    pub dense_points: usize,
}

fn gains_at(
    t: &Template,
    prep: &Prepared,
    specs: &[Spec],
    structure: &Factored,
    only: Option<SpecKind>,
    buf: &mut Vec<(f64, f64)>,
) -> GainSet {
    let l1 = t.nominal * structure.freq_response(t.w);
    let (scale, phi) = l1.to_polar();
    let active: Vec<(SpecKind, f64)> = specs_at(specs, t.w)
        .into_iter()
        .filter(|(_, k, _)| only.is_none_or(|o| o == *k))
        .map(|(_, k, wt)| (k, wt))
        .collect();
    if active.is_empty() || !scale.is_finite() || scale == 0.0 {
        return GainSet::all();
    }
    GainSet::from_forbidden(&prep.forbidden_all(&active, phi, buf), scale)
}

/// Nominal closed-loop stability of `kappa0 P0 g C1`, when the plant is rational.
pub fn nominal_stability(
    family: &PlantFamily,
    set: &PlantSet,
    structure: &Factored,
    g: f64,
) -> Option<bool> {
    let plant = family.rational(&set.nominal).ok()?;
    let ctrl = structure.scaled(g).rational();
    Some(plant.closed_loop_stable(&ctrl, set.nominal_loop_gain))
}

/// Smallest stable gain in `[lo, hi]`, scanning then bisecting the stability boundary.
fn first_stable(stable: &dyn Fn(f64) -> Option<bool>, lo: f64, hi: f64) -> Option<f64> {
    let start = if lo > 0.0 { lo } else { hi.min(1.0) * 1e-6 };
    if stable(start) != Some(false) {
        return Some(start);
    }
    let top = if hi.is_finite() { hi } else { start * 1e6 };
    let n = 400;
    let mut prev = start;
    for i in 1..=n {
        let g = start * (top / start).powf(i as f64 / n as f64);
        if stable(g) == Some(true) {
            let (mut a, mut b) = (prev, g);
            for _ in 0..60 {
                let m = (a * b).sqrt();
                if stable(m) == Some(true) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(b);
        }
        prev = g;
    }
    None
}

/// Log-spaced frequencies.
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![lo];
    }
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// The gain design for `structure` (its own gain is ignored: the structure has gain 1).
///
/// `templates` are at the design frequencies; `dense` is the validation grid, on which
/// the same computation shows whether the gain range survives between design frequencies.
pub fn design_gain(
    family: &PlantFamily,
    set: &PlantSet,
    templates: &[Template],
    specs: &[Spec],
    loop_gain_samples: &[f64],
    structure: &Factored,
    dense: &[f64],
) -> GainDesign {
    let unit = Factored {
        gain: 1.0,
        ..structure.clone()
    };
    let mut buf = Vec::new();
    let rs_only = Some(SpecKind::RobustStability);
    let mut rs = GainSet::all();
    let per_frequency: Vec<FrequencyGains> = templates
        .iter()
        .map(|t| {
            let prep = Prepared::new(t, loop_gain_samples);
            let allowed = gains_at(t, &prep, specs, &unit, None, &mut buf);
            rs = rs.intersect(&gains_at(t, &prep, specs, &unit, rs_only, &mut buf));
            let min_gain = allowed.0.first().map(|&(lo, _)| lo).filter(|&g| g > 0.0);
            FrequencyGains {
                w: t.w,
                allowed,
                min_gain,
            }
        })
        .collect();
    let allowed = per_frequency
        .iter()
        .fold(GainSet::all(), |acc, f| acc.intersect(&f.allowed));
    let stable = |g: f64| nominal_stability(family, set, &unit, g);
    let mut min_gain = None;
    for &(lo, hi) in &allowed.0 {
        if let Some(g) = first_stable(&stable, lo, hi) {
            min_gain = Some(g);
            break;
        }
    }
    let max_gain_robust_stability = min_gain.and_then(|g| rs.cap_at(g));
    let mut dense_allowed = allowed.clone();
    let mut dense_rs = rs.clone();
    for &w in dense {
        let t = Template::at(family, set, w);
        let prep = Prepared::new(&t, loop_gain_samples);
        dense_allowed = dense_allowed.intersect(&gains_at(&t, &prep, specs, &unit, None, &mut buf));
        dense_rs = dense_rs.intersect(&gains_at(&t, &prep, specs, &unit, rs_only, &mut buf));
    }
    let dense_max_gain_robust_stability = min_gain.and_then(|g| dense_rs.cap_at(g));
    GainDesign {
        structure: unit.to_string(),
        per_frequency,
        nominally_stable: min_gain.and_then(stable),
        allowed,
        min_gain,
        max_gain_robust_stability,
        dense_allowed,
        dense_max_gain_robust_stability,
        dense_points: dense.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_sets_intersect() {
        let a = GainSet(vec![(1.0, 3.0), (5.0, f64::INFINITY)]);
        let b = GainSet(vec![(2.0, 6.0)]);
        assert_eq!(a.intersect(&b).0, vec![(2.0, 3.0), (5.0, 6.0)]);
        assert!(a.contains(1.0) && !a.contains(4.0));
        assert_eq!(a.component(7.0), Some((5.0, f64::INFINITY)));
        assert_eq!(a.below(2.0).0, vec![(1.0, 2.0)]);
        let f = MagSet(vec![(0.0, 2.0), (4.0, 8.0)]);
        assert_eq!(
            GainSet::from_forbidden(&f, 2.0).0,
            vec![(1.0, 2.0), (4.0, f64::INFINITY)]
        );
    }

    /// A gain in the top range `[b, inf)` of a union is capped by the bounded range
    /// below it, not by infinity; with no forbidden band at all nothing caps it.
    #[test]
    fn cap_is_the_bounded_range_at_or_below_the_gain() {
        let rs = GainSet(vec![(0.0, 5.6277), (138.3, f64::INFINITY)]);
        assert_eq!(rs.cap_at(1.0), Some(5.6277));
        assert_eq!(rs.cap_at(1047.8), Some(5.6277));
        assert_eq!(rs.cap_at(50.0), Some(5.6277));
        assert_eq!(GainSet::all().cap_at(12.5), Some(f64::INFINITY));
        assert_eq!(GainSet(vec![(10.0, 20.0)]).cap_at(5.0), None);
        assert_eq!(GainSet(vec![(0.0, 20.0)]).cap_at(5.0), Some(20.0));
    }
}
