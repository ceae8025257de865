//! Automatic loop shaping: searches the controller's pole/zero parameters (not only its
//! gain) so that the loop meets every bound on a dense grid, while keeping the
//! controller's high-frequency gain as small as possible.
//!
//! For a candidate structure `C1` (unit gain) the allowed gains on every grid frequency
//! come exactly from the bounds at the loop's phase (as in [`crate::design`]); the
//! candidate's gain is the smallest one allowed everywhere with a nominally stable
//! loop. The search (Nelder–Mead over log frequencies and log dampings, several
//! starts) minimizes the controller's largest magnitude over the high-frequency band
//! (from the highest design frequency to the top of the validation grid), penalizing
//! structures for which no gain is feasible by how far apart the lower (performance)
//! and upper (stability) gain limits are. Frequencies stay inside the validation
//! range and dampings in [0.05, 2], so no pole or zero escapes the band it is judged on.

use crate::analysis::validation_set;
use crate::bounds::{specs_at, Prepared};
use crate::design::{logspace, nominal_stability, GainSet};
use crate::family::{PlantFamily, PlantSet, PointKind};
use crate::problem::Problem;
use crate::spec::{Spec, SpecKind, Weight};
use crate::template::Template;
use crate::validate::{validate, Validation};
use lti::{from_db, Factored, Quadratic};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Settings of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeOptions {
    /// Frequencies of the search grid (log-spaced over the validation range).
    pub grid_points: usize,
    /// Margin (dB) by which every weight is tightened during the search, so the final
    /// check on the full validation grid and plant set passes.
    pub margin_db: f64,
    /// Nelder–Mead starts (the first from the problem's controller).
    pub starts: usize,
    /// Iterations per start.
    pub iterations: usize,
    /// Seed of the perturbed starts.
    pub seed: u64,
}

impl Default for ShapeOptions {
    fn default() -> Self {
        ShapeOptions {
            grid_points: 800,
            margin_db: 0.05,
            starts: 2,
            iterations: 300,
            seed: 3,
        }
    }
}

/// The controller found, next to the reference one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Shaped {
    /// Case shaped for.
    pub case: String,
    /// The reference controller (the case's own).
    pub reference: String,
    /// Reference's worst |T| on the dense grid (dB).
    pub reference_max_t_db: f64,
    /// Reference's worst |S|/W on the dense grid.
    pub reference_max_s_ratio: f64,
    /// Reference's largest |C(j w)| over the high-frequency band.
    pub reference_hf_gain: f64,
    /// The band (rad/s): highest design frequency to the top of the validation grid.
    pub hf_band: (f64, f64),
    /// The controller found, as text.
    pub controller: String,
    /// The controller found.
    pub factored: Factored,
    /// Its worst |T| on the dense grid (dB).
    pub max_t_db: f64,
    /// Its worst |S|/W on the dense grid.
    pub max_s_ratio: f64,
    /// Its largest |C(j w)| over the band.
    pub hf_gain: f64,
    /// `hf_gain / reference_hf_gain`.
    pub hf_gain_ratio: f64,
    /// Every specification met on the dense grid and every closed loop stable.
    pub meets_all: bool,
    /// Full validation of the controller found.
    pub validation: Validation,
    /// Search margins tried (dB), the last one giving the result.
    pub margins_db: Vec<f64>,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Time spent (ms).
    pub elapsed_ms: f64,
}

/// High-frequency gain: the coefficient of `s^-r` as `s -> inf`, `r` the relative degree.
pub fn hf_gain(c: &Factored) -> f64 {
    let zw: f64 = c.real_zeros.iter().product::<f64>()
        * c.complex_zeros.iter().map(|q| q.w * q.w).product::<f64>();
    let pw: f64 = c.real_poles.iter().product::<f64>()
        * c.complex_poles.iter().map(|q| q.w * q.w).product::<f64>();
    c.gain.abs() * pw / zw
}

const Z_MIN: f64 = 0.05;
const Z_MAX: f64 = 2.0;

/// Largest `|C(j w)|` over `band` (sampled log-uniformly, 200 points).
pub fn band_gain(c: &Factored, band: (f64, f64)) -> f64 {
    logspace(band.0, band.1, 200)
        .into_iter()
        .map(|w| c.freq_response(w).norm())
        .fold(0.0, f64::max)
}

/// Candidate parameters: per quadratic `(ln w, ln zeta)`, then per real term `ln w`.
fn encode(c: &Factored) -> Vec<f64> {
    let mut x = Vec::new();
    for q in c.complex_zeros.iter().chain(&c.complex_poles) {
        x.push(q.w.ln());
        x.push(q.zeta.max(Z_MIN).ln());
    }
    for &w in c.real_zeros.iter().chain(&c.real_poles) {
        x.push(w.ln());
    }
    x
}

fn decode(template: &Factored, x: &[f64], wr: (f64, f64)) -> Factored {
    let mut it = x.iter().copied();
    let mut quad = || Quadratic {
        w: it.next().unwrap_or(0.0).exp().clamp(wr.0, wr.1),
        zeta: it.next().unwrap_or(0.0).exp().clamp(Z_MIN, Z_MAX),
    };
    let cz: Vec<Quadratic> = template.complex_zeros.iter().map(|_| quad()).collect();
    let cp: Vec<Quadratic> = template.complex_poles.iter().map(|_| quad()).collect();
    let skip = 2 * (cz.len() + cp.len());
    let mut rest = x.iter().skip(skip).map(|v| v.exp().clamp(wr.0, wr.1));
    let rz: Vec<f64> = template
        .real_zeros
        .iter()
        .filter_map(|_| rest.next())
        .collect();
    let rp: Vec<f64> = template
        .real_poles
        .iter()
        .filter_map(|_| rest.next())
        .collect();
    Factored {
        gain: 1.0,
        s_power: template.s_power,
        real_zeros: rz,
        real_poles: rp,
        complex_zeros: cz,
        complex_poles: cp,
    }
}

/// One search frequency: its template, prepared bounds data and active specifications.
type GridPoint = (Template, Prepared, Vec<(usize, SpecKind, f64)>);

/// Precomputed search data: the prepared templates on the search grid.
struct Search<'a> {
    family: &'a PlantFamily,
    set: PlantSet,
    band: (f64, f64),
    preps: Vec<GridPoint>,
}

/// Outcome of one candidate.
struct Eval {
    cost: f64,
    gain: Option<f64>,
}

impl Search<'_> {
    fn evaluate(&self, c1: &Factored) -> Eval {
        let mut buf = Vec::new();
        let mut lower = GainSet::all(); // performance (everything but robust stability)
        let mut upper = GainSet::all(); // robust stability
        for (t, prep, active) in &self.preps {
            let l1 = t.nominal * c1.freq_response(t.w);
            let (scale, phi) = l1.to_polar();
            if !scale.is_finite() || scale == 0.0 {
                return Eval {
                    cost: 1e6,
                    gain: None,
                };
            }
            for &(_, kind, wt) in active {
                let f = prep.forbidden(kind, wt, phi, &mut buf);
                let g = GainSet::from_forbidden(&f, scale);
                if kind == SpecKind::RobustStability {
                    upper = upper.intersect(&g);
                } else {
                    lower = lower.intersect(&g);
                }
            }
        }
        let allowed = lower.intersect(&upper);
        for &(lo, hi) in &allowed.0 {
            let g = if lo > 0.0 { lo } else { hi.min(1.0) };
            if nominal_stability(self.family, &self.set, c1, g) != Some(false) {
                let hf = band_gain(&c1.scaled(g), self.band);
                return Eval {
                    cost: hf.ln(),
                    gain: Some(g),
                };
            }
        }
        // Infeasible: how far the smallest performance gain lies above the largest
        // robust-stability gain below it.
        let g_lo = lower.0.first().map(|&(lo, _)| lo).unwrap_or(f64::INFINITY);
        let below = upper
            .0
            .iter()
            .rev()
            .find(|&&(l, _)| l <= g_lo)
            .map(|&(_, h)| h)
            .unwrap_or(0.0);
        let gap = if below > 0.0 && g_lo.is_finite() {
            (g_lo / below).ln().abs()
        } else {
            10.0
        };
        let hf = if g_lo.is_finite() {
            band_gain(&c1.scaled(g_lo), self.band).ln()
        } else {
            50.0
        };
        Eval {
            cost: 100.0 + 20.0 * gap + 0.01 * hf,
            gain: None,
        }
    }
}

/// Nelder–Mead minimization from `x0` with initial step `step`.
fn nelder_mead(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    iterations: usize,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), f(x0)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        let v = f(&x);
        simplex.push((x, v));
    }
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let best = simplex[0].1;
        let worst = simplex[n].1;
        if (worst - best).abs() < 1e-9 {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            centroid
                .iter()
                .zip(&simplex[n].0)
                .map(|(c, w)| c + t * (c - w))
                .collect()
        };
        let xr = along(1.0);
        let fr = f(&xr);
        if fr < simplex[0].1 {
            let xe = along(2.0);
            let fe = f(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let xc = if fr < simplex[n].1 {
                along(0.5)
            } else {
                along(-0.5)
            };
            let fc = f(&xc);
            if fc < fr.min(simplex[n].1) {
                simplex[n] = (xc, fc);
            } else {
                let x0 = simplex[0].0.clone();
                for p in simplex.iter_mut().skip(1) {
                    for (a, b) in p.0.iter_mut().zip(&x0) {
                        *a = b + 0.5 * (*a - b);
                    }
                    p.1 = f(&p.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, v)
}

fn tightened(specs: &[Spec], margin_db: f64) -> Vec<Spec> {
    let k = from_db(-margin_db);
    specs
        .iter()
        .map(|s| {
            let weight = match &s.weight {
                Weight::Constant(v) => Weight::Constant(v * k),
                Weight::Tf(e) => {
                    // |k W| as an expression: scale the source
                    match crate::expr::Expr::parse(&format!("{k}*({})", e.source()), &[]) {
                        Ok(e2) => Weight::Tf(e2),
                        Err(_) => Weight::Tf(e.clone()),
                    }
                }
            };
            Spec {
                weight,
                ..s.clone()
            }
        })
        .collect()
}

fn worst(v: &Validation, kind: SpecKind, specs: &[Spec]) -> f64 {
    v.specs
        .iter()
        .filter(|c| specs.get(c.spec).is_some_and(|s| s.kind == kind))
        .filter_map(|c| c.dense.as_ref())
        .map(|w| match kind {
            SpecKind::RobustStability => w.value_db,
            _ => w.ratio,
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Shapes the controller of case `case` (starting from its structure and values).
pub fn shape(problem: &Problem, case: usize, opts: &ShapeOptions) -> Result<Shaped, String> {
    let t0 = Instant::now();
    let family = problem
        .case_family(case)
        .ok_or_else(|| format!("no case {case}"))?;
    let reference = problem
        .case_controller(case)
        .ok_or_else(|| format!("no case {case}"))?;
    let name = problem
        .cases
        .get(case)
        .map(|c| c.name.clone())
        .unwrap_or_default();
    // Search plants: nominal and vertices (the worst cases of the paper's problem).
    let full = family.plant_set(&crate::family::TemplateOptions {
        edge_points: 0,
        random_points: 0,
        ..problem.template
    })?;
    let keep: Vec<usize> = (0..full.len())
        .filter(|&i| matches!(full.kinds[i], PointKind::Vertex | PointKind::Nominal))
        .collect();
    let set = PlantSet {
        plants: keep.iter().map(|&i| full.plants[i].clone()).collect(),
        kinds: keep.iter().map(|&i| full.kinds[i]).collect(),
        ..full
    };
    let kappas = set.loop_gain_samples(problem.template.loop_gain_samples, &family);
    let wr = (problem.validation.w_min, problem.validation.w_max);
    let top = problem
        .design_frequencies
        .iter()
        .copied()
        .fold(wr.0, f64::max);
    let band = (top.min(wr.1), wr.1);
    let template = Factored {
        gain: 1.0,
        ..reference.clone()
    };
    let vset = validation_set(problem, &family)?;
    let vk = vset.loop_gain_samples(problem.validation.loop_gain_samples, &family);
    let check = |c: &Factored| {
        validate(
            &family,
            &vset,
            &problem.specs,
            c,
            &problem.design_frequencies,
            &problem.validation,
            &vk,
        )
    };
    let mut ws = logspace(wr.0, wr.1, opts.grid_points);
    ws.extend(problem.design_frequencies.iter().copied());
    for s in &problem.specs {
        if let Some(h) = s.w_max {
            ws.push(h);
        }
    }
    let mut evaluations = 0usize;
    let mut margin = opts.margin_db;
    let mut attempts = Vec::new();
    let mut x_start = encode(&template);
    let mut outcome = None;
    // The search sees vertices on a finite grid; if the full check finds a violation
    // between its points, tighten the margin and search again from the last result.
    for _attempt in 0..4 {
        let specs = tightened(&problem.specs, margin);
        let preps = ws
            .iter()
            .map(|&w| {
                let t = Template::at(&family, &set, w);
                let p = Prepared::new(&t, &kappas);
                (t, p, specs_at(&specs, w))
            })
            .collect();
        let search = Search {
            family: &family,
            set: set.clone(),
            band,
            preps,
        };
        let mut objective = |x: &[f64]| -> f64 {
            evaluations += 1;
            search.evaluate(&decode(&template, x, wr)).cost
        };
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mut best: (Vec<f64>, f64) = (x_start.clone(), f64::INFINITY);
        for start in 0..opts.starts.max(1) {
            let from: Vec<f64> = if start == 0 {
                x_start.clone()
            } else {
                best.0
                    .iter()
                    .map(|v| v + rng.random_range(-0.7..0.7))
                    .collect()
            };
            let (x, v) = nelder_mead(&mut objective, &from, 0.3, opts.iterations);
            let polished = nelder_mead(&mut objective, &x, 0.05, opts.iterations / 2);
            let (x, v) = polished.min_by_cost((x, v));
            if v < best.1 {
                best = (x, v);
            }
        }
        let c1 = decode(&template, &best.0, wr);
        let Some(g) = search.evaluate(&c1).gain else {
            return Err(format!(
                "no controller of the structure {template} meets every specification on the search grid (best cost {:.3})",
                best.1
            ));
        };
        let found = c1.scaled(g);
        let vf = check(&found);
        let ok = vf.specs.iter().all(|s| s.passes_dense && s.passes_design)
            && vf.all_stable != Some(false);
        x_start = best.0;
        attempts.push(margin);
        outcome = Some((found, vf, ok));
        if ok {
            break;
        }
        margin *= 2.0;
    }
    let Some((found, vf, meets_all)) = outcome else {
        return Err("loop shaping made no attempt".into());
    };
    let vr = check(&reference);
    let hf_ref = band_gain(&reference, band);
    let hf = band_gain(&found, band);
    Ok(Shaped {
        case: name,
        reference: reference.to_string(),
        reference_max_t_db: worst(&vr, SpecKind::RobustStability, &problem.specs),
        reference_max_s_ratio: worst(&vr, SpecKind::OutputDisturbance, &problem.specs),
        reference_hf_gain: hf_ref,
        hf_band: band,
        controller: found.to_string(),
        max_t_db: worst(&vf, SpecKind::RobustStability, &problem.specs),
        max_s_ratio: worst(&vf, SpecKind::OutputDisturbance, &problem.specs),
        hf_gain: hf,
        hf_gain_ratio: hf / hf_ref,
        factored: found,
        meets_all,
        margins_db: attempts,
        validation: vf,
        evaluations,
        elapsed_ms: t0.elapsed().as_secs_f64() * 1e3,
    })
}

trait MinByCost {
    fn min_by_cost(self, other: (Vec<f64>, f64)) -> (Vec<f64>, f64);
}

impl MinByCost for (Vec<f64>, f64) {
    fn min_by_cost(self, other: (Vec<f64>, f64)) -> (Vec<f64>, f64) {
        if self.1 <= other.1 {
            self
        } else {
            other
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use beam::paper;

    #[test]
    fn hf_gain_of_paper_controller() {
        let g = paper::controller(83.0);
        let expect =
            83.0 * (188.0f64 * 188.0 * 3490.0 * 3490.0) / (27.89f64 * 27.89 * 233.5 * 233.5);
        assert!((hf_gain(&g) - expect).abs() < 1e-9 * expect);
        // lim s C(s) as s -> inf
        let w = 1e9;
        let v = g.freq_response(w).norm() * w;
        assert!((v - expect).abs() < 1e-4 * expect);
    }

    #[test]
    fn encode_decode_round_trip() {
        let g = paper::controller(1.0)
            .with_real_zero(5.0)
            .with_real_pole(50.0);
        let back = decode(&g, &encode(&g), (0.01, 1e4));
        for (a, b) in back.complex_zeros.iter().zip(&g.complex_zeros) {
            assert!((a.w - b.w).abs() < 1e-9 && (a.zeta - b.zeta).abs() < 1e-12);
        }
        assert!((back.real_poles[0] - 50.0).abs() < 1e-9);
        assert_eq!(back.s_power, -1);
    }

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let mut f = |x: &[f64]| (x[0] - 1.0).powi(2) + 3.0 * (x[1] + 2.0).powi(2);
        let (x, v) = nelder_mead(&mut f, &[0.0, 0.0], 0.5, 500);
        assert!(v < 1e-8 && (x[0] - 1.0).abs() < 1e-4 && (x[1] + 2.0).abs() < 1e-4);
    }
}
