//! What the `qft` commands write as JSON beside their text.

use qft::analysis::CaseAnalysis;
use qft::problem::Problem;
use serde::Serialize;

pub(super) fn to_json<T: Serialize>(v: &T) -> Result<serde_json::Value, String> {
    serde_json::to_value(v).map_err(|e| e.to_string())
}

#[derive(Serialize)]
pub(super) struct CaseDesign<'a> {
    case: &'a str,
    design: &'a qft::design::GainDesign,
}

pub(super) fn design_json(cases: &[CaseAnalysis]) -> Vec<CaseDesign<'_>> {
    cases
        .iter()
        .map(|c| CaseDesign {
            case: &c.case,
            design: &c.design,
        })
        .collect()
}

#[derive(Serialize)]
pub(super) struct CaseValidation<'a> {
    case: &'a str,
    controller: &'a str,
    /// The same controller as data, so a reader need not parse its text.
    controller_factors: Option<lti::Factored>,
    /// And as numerator and denominator coefficients in descending powers of s,
    /// the form python-control's `tf(num, den)` and MATLAB's `tf` take.
    controller_coefficients: Option<Coefficients>,
    loop_check: &'a qft::bounds::LoopCheck,
    validation: &'a qft::validate::Validation,
}

pub(super) fn validation_json<'a>(
    problem: &Problem,
    cases: &'a [CaseAnalysis],
) -> Vec<CaseValidation<'a>> {
    cases
        .iter()
        .enumerate()
        .map(|(i, c)| CaseValidation {
            case: &c.case,
            controller: &c.controller,
            controller_factors: problem.case_controller(i),
            controller_coefficients: problem.case_controller(i).as_ref().map(Coefficients::of),
            loop_check: &c.loop_check,
            validation: &c.validation,
        })
        .collect()
}

/// A transfer function's coefficients, highest power of s first.
#[derive(Serialize)]
pub(super) struct Coefficients {
    numerator: Vec<f64>,
    denominator: Vec<f64>,
}

impl Coefficients {
    fn of(f: &lti::Factored) -> Coefficients {
        let descending = |p: lti::Poly| p.0.into_iter().rev().collect();
        Coefficients {
            numerator: descending(f.numerator()),
            denominator: descending(f.denominator()),
        }
    }
}

#[derive(Serialize)]
pub(super) struct CaseBounds<'a> {
    case: &'a str,
    templates: &'a [qft::template::TemplateView],
    bounds: &'a qft::bounds::Bounds,
    loop_check: &'a qft::bounds::LoopCheck,
}

pub(super) fn bounds_json(cases: &[CaseAnalysis]) -> Vec<CaseBounds<'_>> {
    cases
        .iter()
        .map(|c| CaseBounds {
            case: &c.case,
            templates: &c.templates,
            bounds: &c.bounds,
            loop_check: &c.loop_check,
        })
        .collect()
}
