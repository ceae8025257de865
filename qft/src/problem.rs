//! A QFT problem: plant family, design cases (fault sets, controller gains),
//! specifications, design frequencies, controller structure and validation settings,
//! built in for the paper or read from a TOML file with line/column errors.

use crate::bounds::PhaseGrid;
use crate::expr::{Expr, ExprError};
use crate::family::{Param, PlantFamily, PlantModel, TemplateOptions};
use crate::spec::{Spec, SpecKind, Weight};
use crate::validate::ValidationOptions;
use beam::paper;
use beam::{BeamParams, BeamSet, Interval};
use lti::{Factored, Quadratic};
use model_description::xml::line_column;
use serde::{Deserialize, Serialize};

/// Most design frequencies a problem may list (bounds are computed at each).
pub const MAX_DESIGN_FREQUENCIES: usize = 10_000;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// One design case: a fault set and the controller gain to validate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Case {
    /// Name used in reports and file names.
    pub name: String,
    /// Fault gains multiplying the plant in the loop (empty: fault-free).
    pub faults: Vec<Param>,
    /// Controller gain to check (the structure's gain when absent).
    pub gain: Option<f64>,
}

/// Which cases' loops the switching condition (Eq. 4) compares.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SwitchingCases {
    /// Index of the case of loop 1 (before the switch).
    pub from: usize,
    /// Index of the case of loop 2 (after the switch).
    pub to: usize,
}

/// Everything that defines a QFT design problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Title.
    pub name: String,
    /// The uncertain plant, fault-free.
    pub family: PlantFamily,
    /// Design cases.
    pub cases: Vec<Case>,
    /// Specifications.
    pub specs: Vec<Spec>,
    /// Design frequencies (rad/s).
    pub design_frequencies: Vec<f64>,
    /// Phase grid of the bounds.
    pub phase_grid: PhaseGrid,
    /// Template plant selection.
    pub template: TemplateOptions,
    /// Controller structure (its gain is the default gain of every case).
    pub controller: Factored,
    /// Dense-grid validation settings.
    pub validation: ValidationOptions,
    /// Switching condition between two cases, if asked for.
    pub switching: Option<SwitchingCases>,
}

/// A problem-file error with its location.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProblemError {
    /// File name, as given to the reader.
    pub file: String,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ProblemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            // The form of every other file the tools read (scenarios, SSDs).
            write!(
                f,
                "{}: line {}, column {}: {}",
                self.file, self.line, self.column, self.message
            )
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl std::error::Error for ProblemError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    name: Option<String>,
    design_frequencies: Spanned<Vec<f64>>,
    phase_step_deg: Option<Spanned<f64>>,
    plant: Spanned<RawPlant>,
    template: Option<Spanned<RawTemplate>>,
    #[serde(rename = "spec")]
    specs: Spanned<Vec<Spanned<RawSpec>>>,
    controller: Spanned<RawController>,
    #[serde(rename = "case")]
    cases: Option<Vec<Spanned<RawCase>>>,
    switching: Option<Spanned<RawSwitching>>,
    validation: Option<Spanned<RawValidation>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    name: String,
    range: [f64; 2],
    nominal: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    parameters: Vec<Spanned<RawParam>>,
    transfer_function: Option<Spanned<String>>,
    model: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTemplate {
    edge_points: Option<usize>,
    random_points: Option<usize>,
    seed: Option<u64>,
    loop_gain_samples: Option<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    kind: Spanned<String>,
    weight: Option<Spanned<f64>>,
    weight_db: Option<Spanned<f64>>,
    weight_tf: Option<Spanned<String>>,
    w_min: Option<f64>,
    w_max: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQuad {
    w: f64,
    zeta: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    gain: Option<f64>,
    s_power: Option<i32>,
    real_zeros: Option<Vec<f64>>,
    real_poles: Option<Vec<f64>>,
    complex_zeros: Option<Vec<RawQuad>>,
    complex_poles: Option<Vec<RawQuad>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    name: String,
    gain: Option<f64>,
    faults: Option<Vec<Spanned<RawParam>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSwitching {
    from: String,
    to: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawValidation {
    points: Option<usize>,
    w_min: Option<f64>,
    w_max: Option<f64>,
    random_plants: Option<usize>,
    edge_points: Option<usize>,
    seed: Option<u64>,
    loop_gain_samples: Option<usize>,
}

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn err<T>(&self, span: Range<usize>, message: impl Into<String>) -> Result<T, ProblemError> {
        let (line, column) = line_column(self.src, span.start);
        Err(ProblemError {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        })
    }

    /// An expression error inside a TOML string starting at `span.start`.
    fn expr_err<T>(&self, span: Range<usize>, what: &str, e: ExprError) -> Result<T, ProblemError> {
        // skip the opening quote, then count characters into the string
        let text = self.src.get(span.clone()).unwrap_or("");
        let quote = if text.starts_with("\"\"\"") || text.starts_with("'''") {
            3
        } else {
            1
        };
        let inner = self.src.get(span.start + quote..).unwrap_or("");
        let byte = inner
            .char_indices()
            .nth(e.offset)
            .map(|(b, _)| b)
            .unwrap_or(inner.len());
        self.err(
            span.start + quote + byte..span.end,
            format!("{what}: {}", e.message),
        )
    }
}

fn param(ctx: &Ctx, raw: &Spanned<RawParam>) -> Result<Param, ProblemError> {
    let p = raw.get_ref();
    let range = Interval::new(p.range[0], p.range[1]);
    if let Err(e) = range.validate(&p.name) {
        return ctx.err(raw.span(), e);
    }
    let nominal = p.nominal.unwrap_or(range.mid());
    if !range.contains(nominal) {
        return ctx.err(
            raw.span(),
            format!(
                "parameter {}: nominal {} outside its range [{}, {}]",
                p.name, nominal, range.lo, range.hi
            ),
        );
    }
    let valid_name = p
        .name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && p.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid_name || ["s", "j", "pi", "exp"].contains(&p.name.as_str()) {
        return ctx.err(
            raw.span(),
            format!(
                "parameter name '{}' must be an identifier other than s, j, pi, exp",
                p.name
            ),
        );
    }
    Ok(Param {
        name: p.name.clone(),
        range,
        nominal,
    })
}

/// One reader per section of a problem file; each error points at the offending item.
impl Ctx<'_> {
    /// The TOML document, with the parser's own message and position on failure.
    fn parse(&self) -> Result<RawProblem, ProblemError> {
        toml::from_str(self.src).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let (line, column) = if e.span().is_some() {
                line_column(self.src, span.start)
            } else {
                (0, 0)
            };
            ProblemError {
                file: self.file.to_string(),
                line,
                column,
                message: e.message().trim().to_string(),
            }
        })
    }

    /// `[plant]`: the uncertain parameters and the model, checked as a family.
    fn plant_family(&self, raw: &Spanned<RawPlant>) -> Result<PlantFamily, ProblemError> {
        let plant = raw.get_ref();
        let mut params = Vec::new();
        for p in &plant.parameters {
            params.push(param(self, p)?);
        }
        let names: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        let model = self.plant_model(raw, &names)?;
        let family = PlantFamily {
            params,
            model,
            faults: Vec::new(),
        };
        if let Err(e) = family.validate() {
            return self.err(raw.span(), e);
        }
        Ok(family)
    }

    /// `model = "beam"` (with the parameters of Eq. (5) in order) or `transfer_function`.
    fn plant_model(
        &self,
        raw: &Spanned<RawPlant>,
        names: &[String],
    ) -> Result<PlantModel, ProblemError> {
        let plant = raw.get_ref();
        match (&plant.model, &plant.transfer_function) {
            (Some(m), None) => {
                if m.get_ref() != "beam" {
                    return self.err(
                        m.span(),
                        format!("unknown model '{}': the built-in model is \"beam\" (Eq. 5); otherwise give transfer_function", m.get_ref()),
                    );
                }
                let expected: Vec<String> =
                    BeamParams::NAMES.iter().map(|s| s.to_string()).collect();
                if names != expected {
                    return self.err(
                        raw.span(),
                        format!(
                            "model \"beam\" needs the parameters {:?} in this order, got {:?}",
                            BeamParams::NAMES,
                            names
                        ),
                    );
                }
                Ok(PlantModel::Beam)
            }
            (None, Some(tf)) => match Expr::parse(tf.get_ref(), names) {
                Ok(e) => {
                    if !e.depends_on_s() {
                        return self.err(tf.span(), "transfer_function does not depend on s");
                    }
                    Ok(PlantModel::Expr(e))
                }
                Err(e) => self.expr_err(tf.span(), "transfer_function", e),
            },
            (Some(m), Some(_)) => {
                self.err(m.span(), "give either model or transfer_function, not both")
            }
            (None, None) => self.err(
                raw.span(),
                "the plant needs a transfer_function (or model = \"beam\")",
            ),
        }
    }

    /// `design_frequencies`: not empty, each positive and finite.
    fn design_frequencies(&self, raw: &Spanned<Vec<f64>>) -> Result<Vec<f64>, ProblemError> {
        let freqs = raw.get_ref().clone();
        if freqs.is_empty() {
            return self.err(raw.span(), "design_frequencies is empty");
        }
        if freqs.len() > MAX_DESIGN_FREQUENCIES {
            return self.err(
                raw.span(),
                format!(
                    "design_frequencies has {} entries, more than {MAX_DESIGN_FREQUENCIES}",
                    freqs.len()
                ),
            );
        }
        for (i, &w) in freqs.iter().enumerate() {
            if !(w.is_finite() && w > 0.0) {
                return self.err(
                    raw.span(),
                    format!(
                        "design frequency {} = {w} must be positive and finite",
                        i + 1
                    ),
                );
            }
        }
        Ok(freqs)
    }

    /// `phase_step_deg`, or the default grid.
    fn phase_grid(&self, raw: Option<&Spanned<f64>>) -> Result<PhaseGrid, ProblemError> {
        match raw {
            Some(s) => {
                let g = PhaseGrid::with_step(*s.get_ref());
                if let Err(e) = g.validate() {
                    return self.err(s.span(), e);
                }
                Ok(g)
            }
            None => Ok(PhaseGrid::default()),
        }
    }

    /// `[[spec]]`: at least one.
    fn specs(&self, raw: &Spanned<Vec<Spanned<RawSpec>>>) -> Result<Vec<Spec>, ProblemError> {
        if raw.get_ref().is_empty() {
            return self.err(raw.span(), "at least one [[spec]] is needed");
        }
        raw.get_ref().iter().map(|rs| self.spec(rs)).collect()
    }

    /// One `[[spec]]`: a known kind and exactly one weight.
    fn spec(&self, rs: &Spanned<RawSpec>) -> Result<Spec, ProblemError> {
        let r = rs.get_ref();
        let kind = match SpecKind::ALL.iter().find(|k| k.name() == r.kind.get_ref()) {
            Some(k) => *k,
            None => {
                return self.err(
                    r.kind.span(),
                    format!(
                        "unknown spec kind '{}' (one of robust_stability, output_disturbance, input_disturbance, control_effort)",
                        r.kind.get_ref()
                    ),
                )
            }
        };
        let weight = match (&r.weight, &r.weight_db, &r.weight_tf) {
            (Some(v), None, None) => Weight::Constant(*v.get_ref()),
            (None, Some(db), None) => Weight::db(*db.get_ref()),
            (None, None, Some(tf)) => match Expr::parse(tf.get_ref(), &[]) {
                Ok(e) => Weight::Tf(e),
                Err(e) => return self.expr_err(tf.span(), "weight_tf", e),
            },
            _ => {
                return self.err(
                    rs.span(),
                    "give exactly one of weight, weight_db, weight_tf",
                )
            }
        };
        let spec = Spec {
            kind,
            weight,
            w_min: r.w_min.unwrap_or(0.0),
            w_max: r.w_max,
        };
        if let Err(e) = spec.validate() {
            return self.err(rs.span(), e);
        }
        self.m_circle(&spec, r)?;
        Ok(spec)
    }

    /// A constant robust-stability weight below 0 dB: `|L/(1+L)|` tends to 1 wherever
    /// `|L|` is large, so `M < 1` leaves only loops below about `M/(1-M)` everywhere the
    /// spec applies; the M-circle of a stability margin has `M >= 1`.
    fn m_circle(&self, spec: &Spec, r: &RawSpec) -> Result<(), ProblemError> {
        let Weight::Constant(m) = spec.weight else {
            return Ok(());
        };
        if spec.kind != SpecKind::RobustStability || m >= 1.0 {
            return Ok(());
        }
        let (key, span, given) = match (&r.weight_db, &r.weight) {
            (Some(d), _) => ("weight_db", d.span(), *d.get_ref()),
            (None, Some(v)) => ("weight", v.span(), *v.get_ref()),
            (None, None) => ("weight", 0..0, m),
        };
        self.err(
            span,
            format!(
                "robust_stability: {key} = {given} is below 0 dB (M = {m:.4} < 1): \
                 |L/(1+L)| tends to 1 where |L| is large, so no loop with gain meets it; \
                 the M-circle of a stability margin needs M >= 1 (weight_db >= 0). \
                 For a roll-off of |L/(1+L)| at high frequencies give weight_tf"
            ),
        )
    }

    /// `[controller]`: a valid, proper structure.
    fn controller(&self, raw: &Spanned<RawController>) -> Result<Factored, ProblemError> {
        let rc = raw.get_ref();
        let quad = |v: &Option<Vec<RawQuad>>| -> Vec<Quadratic> {
            v.iter()
                .flatten()
                .map(|q| Quadratic {
                    w: q.w,
                    zeta: q.zeta,
                })
                .collect()
        };
        let controller = Factored {
            gain: rc.gain.unwrap_or(1.0),
            s_power: rc.s_power.unwrap_or(0),
            real_zeros: rc.real_zeros.clone().unwrap_or_default(),
            real_poles: rc.real_poles.clone().unwrap_or_default(),
            complex_zeros: quad(&rc.complex_zeros),
            complex_poles: quad(&rc.complex_poles),
        };
        if let Err(e) = controller.validate() {
            return self.err(raw.span(), format!("controller: {e}"));
        }
        if controller.relative_degree() < 0 {
            return self.err(
                raw.span(),
                format!(
                    "controller is improper: {} zeros, {} poles",
                    controller.zero_count(),
                    controller.pole_count()
                ),
            );
        }
        Ok(controller)
    }

    /// `[[case]]`, or the one fault-free case "nominal" when there is none; an empty
    /// list is reported at the plant (`plant_span`).
    fn cases(
        &self,
        raw: Option<&[Spanned<RawCase>]>,
        family: &PlantFamily,
        plant_span: Range<usize>,
    ) -> Result<Vec<Case>, ProblemError> {
        let Some(list) = raw else {
            return Ok(vec![Case {
                name: "nominal".into(),
                faults: Vec::new(),
                gain: None,
            }]);
        };
        let mut cases = Vec::new();
        for rc in list {
            let case = self.case(rc, family)?;
            if cases.iter().any(|k: &Case| k.name == case.name) {
                return self.err(
                    rc.span(),
                    format!("case name '{}' is used twice", case.name),
                );
            }
            cases.push(case);
        }
        if cases.is_empty() {
            return self.err(plant_span, "no [[case]] given");
        }
        Ok(cases)
    }

    /// One `[[case]]`: positive fault gains not named like plant parameters, and a
    /// positive gain.
    fn case(&self, rc: &Spanned<RawCase>, family: &PlantFamily) -> Result<Case, ProblemError> {
        let c = rc.get_ref();
        let mut faults = Vec::new();
        for f in c.faults.iter().flatten() {
            let p = param(self, f)?;
            if p.range.lo <= 0.0 {
                return self.err(
                    f.span(),
                    format!("fault gain {}: range must be positive", p.name),
                );
            }
            if family.params.iter().any(|q| q.name == p.name) {
                return self.err(
                    f.span(),
                    format!("fault gain {} has the name of a plant parameter", p.name),
                );
            }
            faults.push(p);
        }
        if let Some(g) = c.gain {
            if !(g.is_finite() && g > 0.0) {
                return self.err(
                    rc.span(),
                    format!("case {}: gain {g} must be positive", c.name),
                );
            }
        }
        Ok(Case {
            name: c.name.clone(),
            faults,
            gain: c.gain,
        })
    }

    /// `[switching]`: both ends name cases.
    fn switching(
        &self,
        raw: Option<&Spanned<RawSwitching>>,
        cases: &[Case],
    ) -> Result<Option<SwitchingCases>, ProblemError> {
        let Some(s) = raw else {
            return Ok(None);
        };
        let find = |n: &str| cases.iter().position(|c| c.name == n);
        let r = s.get_ref();
        match (find(&r.from), find(&r.to)) {
            (Some(from), Some(to)) => Ok(Some(SwitchingCases { from, to })),
            (None, _) => self.err(
                s.span(),
                format!("switching.from: no case named '{}'", r.from),
            ),
            (_, None) => self.err(s.span(), format!("switching.to: no case named '{}'", r.to)),
        }
    }

    /// `[template]` over the defaults.
    fn template_options(
        &self,
        raw: Option<&Spanned<RawTemplate>>,
    ) -> Result<TemplateOptions, ProblemError> {
        let d = TemplateOptions::default();
        let Some(spanned) = raw else {
            return Ok(d);
        };
        let t = spanned.get_ref();
        let opts = TemplateOptions {
            edge_points: t.edge_points.unwrap_or(d.edge_points),
            random_points: t.random_points.unwrap_or(d.random_points),
            seed: t.seed.unwrap_or(d.seed),
            loop_gain_samples: t.loop_gain_samples.unwrap_or(d.loop_gain_samples),
        };
        if let Err(e) = opts.validate() {
            return self.err(spanned.span(), e);
        }
        Ok(opts)
    }

    /// `[validation]` over the defaults.
    fn validation_options(
        &self,
        raw: Option<&Spanned<RawValidation>>,
    ) -> Result<ValidationOptions, ProblemError> {
        let d = ValidationOptions::default();
        let Some(v) = raw else {
            return Ok(d);
        };
        let r = v.get_ref();
        let opts = ValidationOptions {
            points: r.points.unwrap_or(d.points),
            w_min: r.w_min.unwrap_or(d.w_min),
            w_max: r.w_max.unwrap_or(d.w_max),
            random_plants: r.random_plants.unwrap_or(d.random_plants),
            edge_points: r.edge_points.unwrap_or(d.edge_points),
            seed: r.seed.unwrap_or(d.seed),
            loop_gain_samples: r.loop_gain_samples.unwrap_or(d.loop_gain_samples),
        };
        if let Err(e) = opts.validate() {
            return self.err(v.span(), e);
        }
        Ok(opts)
    }
}

impl Problem {
    /// The paper's problem (docs/reading.md): the beam of Eq. (5), specifications (6) and (7),
    /// the 17 design frequencies, the structure of Eq. (8)/(9) with 1/s, the fault-free
    /// case with G = 13.5 and the faulty case (ka, ks in [0.4, 0.6]) with Gf = 83.
    pub fn paper() -> Self {
        let faults = vec![
            Param::new("ka", paper::FAULT_RANGE),
            Param::new("ks", paper::FAULT_RANGE),
        ];
        let bd = match Spec::paper_disturbance() {
            Ok(spec) => spec,
            // its formula always parses; a constant keeps this total
            Err(_) => Spec {
                kind: SpecKind::OutputDisturbance,
                weight: Weight::Constant(1.0),
                w_min: 0.0,
                w_max: Some(paper::BD_MAX_FREQUENCY),
            },
        };
        Problem {
            name: "Piezo-actuated flexible beam (Jeyasenthil, Lee, Choi 2019)".into(),
            family: PlantFamily::beam(&BeamSet::paper()),
            cases: vec![
                Case {
                    name: "fault-free".into(),
                    faults: Vec::new(),
                    gain: Some(paper::NOMINAL_GAIN),
                },
                Case {
                    name: "faulty".into(),
                    faults,
                    gain: Some(paper::FAULTY_GAIN),
                },
            ],
            specs: vec![Spec::paper_stability(), bd],
            design_frequencies: paper::DESIGN_FREQUENCIES.to_vec(),
            phase_grid: PhaseGrid::default(),
            template: TemplateOptions::default(),
            controller: paper::controller(1.0),
            validation: ValidationOptions::default(),
            switching: Some(SwitchingCases { from: 0, to: 1 }),
        }
    }

    /// The paper's problem as a TOML file (kept in the crate as `problems/paper.toml`).
    pub const PAPER_TOML: &'static str = include_str!("../problems/paper.toml");

    /// Reads a problem file; `file` names it in error messages. Sections are read in
    /// this order and the first error is reported: plant, design frequencies, phase
    /// grid, template, specifications, controller, cases, switching, validation.
    pub fn from_toml(src: &str, file: &str) -> Result<Self, ProblemError> {
        let ctx = Ctx { file, src };
        let raw = ctx.parse()?;
        let family = ctx.plant_family(&raw.plant)?;
        let design_frequencies = ctx.design_frequencies(&raw.design_frequencies)?;
        let phase_grid = ctx.phase_grid(raw.phase_step_deg.as_ref())?;
        let template = ctx.template_options(raw.template.as_ref())?;
        let specs = ctx.specs(&raw.specs)?;
        let controller = ctx.controller(&raw.controller)?;
        let cases = ctx.cases(raw.cases.as_deref(), &family, raw.plant.span())?;
        let switching = ctx.switching(raw.switching.as_ref(), &cases)?;
        let validation = ctx.validation_options(raw.validation.as_ref())?;
        Ok(Problem {
            name: raw.name.unwrap_or_else(|| file.to_string()),
            family,
            cases,
            specs,
            design_frequencies,
            phase_grid,
            template,
            controller,
            validation,
            switching,
        })
    }

    /// Reads a problem file from disk.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ProblemError> {
        let name = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(src) => Problem::from_toml(&src, &name),
            Err(e) => Err(ProblemError {
                file: name,
                line: 0,
                column: 0,
                message: format!("cannot read: {e}"),
            }),
        }
    }

    /// The plant family of case `i` (fault gains attached).
    pub fn case_family(&self, i: usize) -> Option<PlantFamily> {
        self.cases
            .get(i)
            .map(|c| self.family.clone().with_faults(c.faults.clone()))
    }

    /// The controller of case `i`: the structure with the case's gain.
    pub fn case_controller(&self, i: usize) -> Option<Factored> {
        self.cases.get(i).map(|c| Factored {
            gain: c.gain.unwrap_or(self.controller.gain),
            ..self.controller.clone()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_file_is_the_built_in_problem() {
        let p = Problem::from_toml(Problem::PAPER_TOML, "paper.toml").unwrap();
        assert_eq!(p, Problem::paper());
    }
}
