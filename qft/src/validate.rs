//! Frequency-domain validation of a designed loop (the QFT toolbox's `chksiso`):
//! every specification evaluated for every plant on the design frequencies and on a
//! dense grid, reporting the worst ratio to the specification, where, and for which plant.

use crate::design::logspace;
use crate::family::{PlantFamily, PlantSet};
use crate::spec::Spec;
use lti::{db, Complex64, Factored};
use serde::{Deserialize, Serialize};

/// How densely to validate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationOptions {
    /// Log-spaced frequencies of the dense grid (at least 2000 for the paper's check).
    pub points: usize,
    /// Lowest dense frequency (rad/s).
    pub w_min: f64,
    /// Highest dense frequency (rad/s).
    pub w_max: f64,
    /// Random plants in addition to vertices and edge points.
    pub random_plants: usize,
    /// Interior points per edge of the parameter box.
    pub edge_points: usize,
    /// Seed of the random plants.
    pub seed: u64,
    /// Samples of the fault loop gain, endpoints and vertex products included.
    pub loop_gain_samples: usize,
}

impl Default for ValidationOptions {
    fn default() -> Self {
        ValidationOptions {
            points: 2000,
            w_min: 1e-2,
            w_max: 1e4,
            random_plants: 2000,
            edge_points: 0,
            seed: 2,
            loop_gain_samples: 5,
        }
    }
}

/// Most frequencies of the dense validation grid.
pub const MAX_VALIDATION_POINTS: usize = 1_000_000;

impl ValidationOptions {
    /// Positive, ordered range, 2 to [`MAX_VALIDATION_POINTS`] points, plant
    /// and loop-gain counts within their limits.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.w_min > 0.0 && self.w_max > self.w_min && self.w_max.is_finite()) {
            return Err(format!(
                "validation range [{}, {}] must satisfy 0 < w_min < w_max < inf",
                self.w_min, self.w_max
            ));
        }
        if !(2..=MAX_VALIDATION_POINTS).contains(&self.points) {
            return Err(format!(
                "validation needs 2 to {MAX_VALIDATION_POINTS} points, got {}",
                self.points
            ));
        }
        let template = crate::family::TemplateOptions {
            edge_points: self.edge_points,
            random_points: self.random_plants,
            seed: self.seed,
            loop_gain_samples: self.loop_gain_samples,
        };
        template.validate()
    }

    /// The dense grid.
    pub fn grid(&self) -> Vec<f64> {
        logspace(self.w_min, self.w_max, self.points)
    }
}

/// The worst case of one specification over a set of frequencies and plants.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Worst {
    /// Largest closed-loop magnitude divided by the weight.
    pub ratio: f64,
    /// The same in dB.
    pub ratio_db: f64,
    /// The closed-loop magnitude there.
    pub value: f64,
    /// The same in dB.
    pub value_db: f64,
    /// Frequency (rad/s).
    pub w: f64,
    /// Index of the plant in the validation set.
    pub plant: usize,
    /// Its parameters.
    pub params: Vec<(String, f64)>,
    /// The fault loop gain.
    pub loop_gain: f64,
}

/// One specification checked on the design frequencies and on the dense grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpecCheck {
    /// Index of the specification.
    pub spec: usize,
    /// Its description.
    pub label: String,
    /// Worst case over the design frequencies in range.
    pub design: Option<Worst>,
    /// Worst case over the dense grid (and the range's finite ends), each of the worst
    /// few plants' peaks refined between grid points by golden-section search.
    pub dense: Option<Worst>,
    /// Ratio at most 1 at the design frequencies.
    pub passes_design: bool,
    /// Ratio at most 1 on the dense grid.
    pub passes_dense: bool,
}

/// The whole validation of one controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Validation {
    /// The controller.
    pub controller: String,
    /// Number of plants checked.
    pub plants: usize,
    /// Loop gains checked.
    pub loop_gains: Vec<f64>,
    /// Per specification.
    pub specs: Vec<SpecCheck>,
    /// Plants (index, loop gain) whose closed loop is unstable.
    pub unstable: Vec<(usize, f64)>,
    /// Whether the closed loop is stable for every plant and loop gain (None if not rational).
    pub all_stable: Option<bool>,
    /// Number of dense-grid frequencies.
    pub dense_points: usize,
}

impl Validation {
    /// Every specification met on the design frequencies and the dense grid, and no
    /// closed loop found unstable: what `harness qft validate` gates on.
    pub fn passes(&self) -> bool {
        self.specs.iter().all(|s| s.passes_design && s.passes_dense)
            && self.all_stable != Some(false)
    }
}

#[derive(Clone, Copy)]
struct Acc {
    ratio: f64,
    value: f64,
    w: f64,
    plant: usize,
    kappa: f64,
}

/// How many of the worst (plant, loop gain) pairs get their peak refined between grid points.
const REFINE_CANDIDATES: usize = 16;

fn eval_at(
    family: &PlantFamily,
    set: &PlantSet,
    spec: &Spec,
    controller: &Factored,
    plant: usize,
    kappa: f64,
    w: f64,
) -> Acc {
    let g = controller.freq_response(w);
    let pk = set
        .plants
        .get(plant)
        .map(|p| family.freq_response(p, w) * kappa)
        .unwrap_or(Complex64::new(f64::NAN, f64::NAN));
    let v = spec.kind.value(pk * g, pk, g);
    Acc {
        ratio: v / spec.weight.at(w),
        value: v,
        w,
        plant,
        kappa,
    }
}

/// Golden-section search for the largest ratio on `[a, b]` (log frequency).
#[allow(clippy::too_many_arguments)]
fn refine(
    family: &PlantFamily,
    set: &PlantSet,
    spec: &Spec,
    controller: &Factored,
    start: Acc,
    a: f64,
    b: f64,
) -> Acc {
    let f = |lw: f64| {
        eval_at(
            family,
            set,
            spec,
            controller,
            start.plant,
            start.kappa,
            10f64.powf(lw),
        )
    };
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (a.log10(), b.log10());
    let mut x1 = hi - r * (hi - lo);
    let mut x2 = lo + r * (hi - lo);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    let mut best = start;
    for _ in 0..40 {
        if f1.ratio > f2.ratio {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = f(x2);
        }
        for c in [f1, f2] {
            if c.ratio > best.ratio {
                best = c;
            }
        }
    }
    best
}

fn worst_over(
    family: &PlantFamily,
    set: &PlantSet,
    spec: &Spec,
    controller: &Factored,
    ws: &[f64],
    kappas: &[f64],
    refine_peaks: bool,
) -> Option<Worst> {
    let mut ws: Vec<f64> = ws.iter().copied().filter(|&w| spec.applies(w)).collect();
    ws.sort_by(f64::total_cmp);
    let nk = kappas.len();
    // best grid point per (plant, loop gain)
    let mut per: Vec<Option<(Acc, usize)>> = vec![None; set.len() * nk];
    for (iw, &w) in ws.iter().enumerate() {
        let g = controller.freq_response(w);
        let wt = spec.weight.at(w);
        for (i, p) in set.plants.iter().enumerate() {
            let pv = family.freq_response(p, w);
            for (j, &k) in kappas.iter().enumerate() {
                let pk = pv * k;
                let v = spec.kind.value(pk * g, pk, g);
                let r = v / wt;
                let slot = &mut per[i * nk + j];
                if slot.as_ref().is_none_or(|(a, _)| r > a.ratio || r.is_nan()) {
                    *slot = Some((
                        Acc {
                            ratio: r,
                            value: v,
                            w,
                            plant: i,
                            kappa: k,
                        },
                        iw,
                    ));
                }
            }
        }
    }
    let mut cands: Vec<(Acc, usize)> = per.into_iter().flatten().collect();
    cands.sort_by(|a, b| b.0.ratio.total_cmp(&a.0.ratio));
    let mut best = cands.first().map(|c| c.0)?;
    if best.ratio.is_nan() {
        return Some(to_worst(best, set));
    }
    if refine_peaks {
        for &(acc, iw) in cands.iter().take(REFINE_CANDIDATES) {
            let a = ws[iw.saturating_sub(1)];
            let b = ws[(iw + 1).min(ws.len() - 1)];
            if b > a {
                let r = refine(family, set, spec, controller, acc, a, b);
                if r.ratio > best.ratio {
                    best = r;
                }
            }
        }
    }
    Some(to_worst(best, set))
}

fn to_worst(a: Acc, set: &PlantSet) -> Worst {
    Worst {
        ratio: a.ratio,
        ratio_db: db(a.ratio),
        value: a.value,
        value_db: db(a.value),
        w: a.w,
        plant: a.plant,
        params: set.describe(a.plant),
        loop_gain: a.kappa,
    }
}

/// Validates `controller` on every plant of `set` (vertices, edges, random points) and
/// every loop gain of `kappas`.
pub fn validate(
    family: &PlantFamily,
    set: &PlantSet,
    specs: &[Spec],
    controller: &Factored,
    design_frequencies: &[f64],
    opts: &ValidationOptions,
    kappas: &[f64],
) -> Validation {
    let dense = opts.grid();
    let checks = specs
        .iter()
        .enumerate()
        .map(|(i, spec)| {
            let mut ws = dense.clone();
            // the range's finite ends, where a weight often binds
            for e in [Some(spec.w_min), spec.w_max].into_iter().flatten() {
                if e > 0.0 && e >= opts.w_min && e <= opts.w_max {
                    ws.push(e);
                }
            }
            let design = worst_over(
                family,
                set,
                spec,
                controller,
                design_frequencies,
                kappas,
                false,
            );
            let dense = worst_over(family, set, spec, controller, &ws, kappas, true);
            SpecCheck {
                spec: i,
                label: spec.label(),
                passes_design: design.as_ref().is_none_or(|d| d.ratio <= 1.0),
                passes_dense: dense.as_ref().is_none_or(|d| d.ratio <= 1.0),
                design,
                dense,
            }
        })
        .collect();
    let ctrl = controller.rational();
    let mut unstable = Vec::new();
    let mut rational = true;
    for (i, p) in set.plants.iter().enumerate() {
        match family.rational(p) {
            Ok(r) => {
                for &k in kappas {
                    if !r.closed_loop_stable(&ctrl, k) {
                        unstable.push((i, k));
                    }
                }
            }
            Err(_) => {
                rational = false;
                break;
            }
        }
    }
    Validation {
        controller: controller.to_string(),
        plants: set.len(),
        loop_gains: kappas.to_vec(),
        specs: checks,
        all_stable: rational.then_some(unstable.is_empty()),
        unstable,
        dense_points: dense.len(),
    }
}

/// Closed-loop magnitude of `spec` for every plant (rows) at every frequency of `ws`
/// (columns), at loop gain `kappa`: the curves of a validation figure.
pub fn curves(
    family: &PlantFamily,
    set: &PlantSet,
    spec: &Spec,
    controller: &Factored,
    ws: &[f64],
    kappa: f64,
) -> Vec<Vec<f64>> {
    let gs: Vec<Complex64> = ws.iter().map(|&w| controller.freq_response(w)).collect();
    set.plants
        .iter()
        .map(|p| {
            ws.iter()
                .zip(&gs)
                .map(|(&w, &g)| {
                    let pk = family.freq_response(p, w) * kappa;
                    spec.kind.value(pk * g, pk, g)
                })
                .collect()
        })
        .collect()
}
