//! The whole QFT study of a problem: for each case its templates, bounds, gain design,
//! loop check and validation; then the switching condition between two cases.

use crate::bounds::{check_loop, Bounds, LoopCheck};
use crate::design::{design_gain, logspace, GainDesign};
use crate::family::{PlantFamily, PlantSet, TemplateOptions};
use crate::problem::Problem;
use crate::switching::{switching, Switching};
use crate::template::{NicholsPoint, Template, TemplateView};
use crate::validate::{validate, Validation};
use beam::Interval;
use lti::Factored;
use serde::Serialize;
use std::time::Instant;

/// Study of one design case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaseAnalysis {
    /// Case name.
    pub case: String,
    /// Plant family, as text.
    pub plant: String,
    /// Number of template plants.
    pub template_plants: usize,
    /// Fault loop-gain range.
    pub loop_gain: Interval,
    /// Nominal loop gain (fault product of the nominal plant).
    pub nominal_loop_gain: f64,
    /// Templates at the design frequencies (Nichols form).
    pub templates: Vec<TemplateView>,
    /// Bounds on the nominal loop.
    pub bounds: Bounds,
    /// Fixed-structure gain design.
    pub design: GainDesign,
    /// The controller checked (the case's gain on the structure).
    pub controller: String,
    /// Its gain.
    pub gain: f64,
    /// Nominal loop against the bounds.
    pub loop_check: LoopCheck,
    /// Nominal loop on the Nichols chart, 1e-2..1e4 rad/s (for the figures).
    pub nominal_loop: Vec<(f64, NicholsPoint)>,
    /// Closed-loop validation on the design frequencies and the dense grid.
    pub validation: Validation,
    /// Milliseconds spent per step.
    pub timings_ms: Vec<(String, f64)>,
}

/// Study of a whole problem.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// Problem title.
    pub problem: String,
    /// Per case.
    pub cases: Vec<CaseAnalysis>,
    /// Eq. (4) between the problem's switching cases.
    pub switching: Option<Switching>,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The validation plant set of a problem's case: vertices, edge points and random plants.
pub fn validation_set(problem: &Problem, family: &PlantFamily) -> Result<PlantSet, String> {
    let v = &problem.validation;
    family.plant_set(&TemplateOptions {
        edge_points: v.edge_points,
        random_points: v.random_plants,
        seed: v.seed,
        loop_gain_samples: v.loop_gain_samples,
    })
}

/// Templates, bounds, design, loop check and validation for case `i`.
pub fn analyze_case(problem: &Problem, i: usize) -> Result<CaseAnalysis, String> {
    analyze_case_with(problem, i, None)
}

/// Like [`analyze_case`], validating `controller` instead of the case's own.
pub fn analyze_case_with(
    problem: &Problem,
    i: usize,
    controller: Option<&Factored>,
) -> Result<CaseAnalysis, String> {
    let case = problem
        .cases
        .get(i)
        .ok_or_else(|| format!("no case {i} (the problem has {})", problem.cases.len()))?;
    let family = problem
        .case_family(i)
        .ok_or_else(|| format!("no case {i}"))?;
    family.validate()?;
    let ctrl = match controller {
        Some(c) => c.clone(),
        None => problem
            .case_controller(i)
            .ok_or_else(|| format!("no case {i}"))?,
    };
    ctrl.validate().map_err(|e| format!("controller: {e}"))?;
    let mut timings = Vec::new();
    let t0 = Instant::now();
    let set = family.plant_set(&problem.template)?;
    let kappas = set.loop_gain_samples(problem.template.loop_gain_samples, &family);
    let templates = Template::all(&family, &set, &problem.design_frequencies);
    for t in &templates {
        t.check()?;
    }
    timings.push(("templates".to_string(), ms(t0)));
    let t0 = Instant::now();
    let bounds = Bounds::compute(&templates, &problem.specs, &problem.phase_grid, &kappas);
    timings.push(("bounds".to_string(), ms(t0)));
    let t0 = Instant::now();
    let dense = problem.validation.grid();
    let design = design_gain(
        &family,
        &set,
        &templates,
        &problem.specs,
        &kappas,
        &problem.controller,
        &dense,
    );
    timings.push(("design (with dense-grid gain check)".to_string(), ms(t0)));
    let nominal = |w: f64| {
        family.freq_response(&set.nominal, w) * set.nominal_loop_gain * ctrl.freq_response(w)
    };
    let loop_check = check_loop(&templates, &problem.specs, &kappas, nominal);
    let nominal_loop = logspace(1e-2, 1e4, 600)
        .into_iter()
        .map(|w| (w, NicholsPoint::of(nominal(w))))
        .collect();
    let t0 = Instant::now();
    let vset = validation_set(problem, &family)?;
    let vk = vset.loop_gain_samples(problem.validation.loop_gain_samples, &family);
    let validation = validate(
        &family,
        &vset,
        &problem.specs,
        &ctrl,
        &problem.design_frequencies,
        &problem.validation,
        &vk,
    );
    timings.push(("validation".to_string(), ms(t0)));
    Ok(CaseAnalysis {
        case: case.name.clone(),
        plant: family.describe(),
        template_plants: set.len(),
        loop_gain: set.loop_gain,
        nominal_loop_gain: set.nominal_loop_gain,
        templates: templates.iter().map(Template::view).collect(),
        bounds,
        design,
        controller: ctrl.to_string(),
        gain: ctrl.gain,
        loop_check,
        nominal_loop,
        validation,
        timings_ms: timings,
    })
}

/// Eq. (4) between the problem's switching cases, on the validation plants and grid.
pub fn analyze_switching(problem: &Problem) -> Result<Option<Switching>, String> {
    let Some(sw) = &problem.switching else {
        return Ok(None);
    };
    let (fa, fb) = match (problem.case_family(sw.from), problem.case_family(sw.to)) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err("switching refers to a missing case".into()),
    };
    let (ca, cb) = match (
        problem.case_controller(sw.from),
        problem.case_controller(sw.to),
    ) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err("switching refers to a missing case".into()),
    };
    let set = validation_set(problem, &problem.family)?;
    let n = problem.validation.loop_gain_samples;
    let ka = validation_set(problem, &fa)?.loop_gain_samples(n, &fa);
    let kb = validation_set(problem, &fb)?.loop_gain_samples(n, &fb);
    let pairs: Vec<(f64, f64)> = ka
        .iter()
        .flat_map(|&a| kb.iter().map(move |&b| (a, b)))
        .collect();
    Ok(Some(switching(
        &problem.family,
        &set,
        &ca,
        &cb,
        &pairs,
        &problem.validation.grid(),
    )))
}

/// Every case, then the switching condition.
pub fn analyze(problem: &Problem) -> Result<Analysis, String> {
    let cases = (0..problem.cases.len())
        .map(|i| analyze_case(problem, i))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Analysis {
        problem: problem.name.clone(),
        cases,
        switching: analyze_switching(problem)?,
    })
}
