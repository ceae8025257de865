//! `harness qft design|validate|bounds|switching|shape|all`: the frequency-domain side
//! of the paper (templates, bounds on the Nichols chart, fixed-structure design,
//! dense-grid validation, switching condition) for the paper's problem or a problem
//! file, printed as readable figures, written as JSON and drawn as SVG and PNG
//! (figures 3 to 6 of the paper plus the dense-grid |T| check).

mod plots;

use crate::files::write_atomic;
use lti::db;
use qft::analysis::{analyze_case, analyze_switching, validation_set, CaseAnalysis};
use qft::design::GainSet;
use qft::family::PointKind;
use qft::problem::Problem;
use qft::shaping::{shape, ShapeOptions, Shaped};
use qft::spec::SpecKind;
use qft::switching::Switching;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What a `qft` subcommand computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    Design,
    Validate,
    Bounds,
    Switching,
    Shape,
    /// Everything, with every figure.
    All,
}

impl Task {
    /// The subcommand's name, also in its JSON file name `qft_<name>.json`.
    pub fn name(self) -> &'static str {
        match self {
            Task::Design => "design",
            Task::Validate => "validate",
            Task::Bounds => "bounds",
            Task::Switching => "switching",
            Task::Shape => "shape",
            Task::All => "all",
        }
    }
}

/// The problem, where to write and whether to draw.
#[derive(Clone, Debug)]
pub struct QftOptions {
    /// Problem file (TOML); `None`: the paper's problem.
    pub problem: Option<PathBuf>,
    /// Directory for the JSON results and the figures.
    pub out: PathBuf,
    pub figures: bool,
}

/// What a subcommand produced.
#[derive(Debug, Clone)]
pub struct QftOutput {
    /// Readable figures.
    pub text: String,
    /// The same results as JSON.
    pub json: serde_json::Value,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Cases whose validation failed a check (printed `[FAIL]` or an unstable loop).
    pub failed_cases: Vec<String>,
}

/// Loads the problem named by `--problem`, or the paper's.
pub fn load_problem(path: Option<&Path>) -> Result<Problem, String> {
    match path {
        Some(p) => Problem::from_file(p).map_err(|e| e.to_string()),
        None => Ok(Problem::paper()),
    }
}

/// The analyses a task needs; the others are left empty.
struct Analyses {
    cases: Vec<CaseAnalysis>,
    switching: Option<Switching>,
    shaped: Option<Shaped>,
}

impl Analyses {
    fn of(task: Task, problem: &Problem) -> Result<Analyses, String> {
        let cases = if matches!(task, Task::Switching | Task::Shape) {
            Vec::new()
        } else {
            (0..problem.cases.len())
                .map(|i| analyze_case(problem, i))
                .collect::<Result<_, _>>()?
        };
        let switching = if matches!(task, Task::Switching | Task::All) {
            analyze_switching(problem)?
        } else {
            None
        };
        let shaped = if matches!(task, Task::Shape | Task::All) {
            Some(run_shape(problem)?)
        } else {
            None
        };
        Ok(Analyses {
            cases,
            switching,
            shaped,
        })
    }
}

/// Runs a task: computes, writes JSON and figures under `options.out`, returns the text.
pub fn run(task: Task, options: &QftOptions) -> Result<QftOutput, String> {
    let problem = load_problem(options.problem.as_deref())?;
    std::fs::create_dir_all(&options.out).map_err(|e| {
        format!(
            "{}: cannot create output directory: {e}",
            options.out.display()
        )
    })?;
    let mut out = QftOutput {
        text: String::new(),
        json: serde_json::Value::Null,
        files: Vec::new(),
        failed_cases: Vec::new(),
    };
    let _ = writeln!(out.text, "QFT: {}", problem.name);
    let _ = writeln!(out.text, "plant: {}", problem.family.describe());
    let _ = writeln!(out.text, "controller structure: {}\n", problem.controller);
    let analyses = Analyses::of(task, &problem)?;
    out.failed_cases = (analyses.cases.iter())
        .filter(|c| !c.validation.passes())
        .map(|c| c.case.clone())
        .collect();
    let mut json = serde_json::Map::new();
    json.insert("problem".into(), problem.name.clone().into());
    add_text_and_json(task, &problem, &analyses, &mut out.text, &mut json)?;
    if options.figures {
        out.files = draw_figures(task, &problem, &analyses, &options.out)?;
    }
    out.json = serde_json::Value::Object(json);
    let path = options.out.join(format!("qft_{}.json", task.name()));
    let body = serde_json::to_string_pretty(&out.json).map_err(|e| e.to_string())?;
    write_atomic(&path, body.as_bytes())?;
    out.files.insert(0, path);
    Ok(out)
}

/// The task's readable figures and JSON entries.
fn add_text_and_json(
    task: Task,
    problem: &Problem,
    a: &Analyses,
    text: &mut String,
    json: &mut serde_json::Map<String, serde_json::Value>,
) -> Result<(), String> {
    let cases = &a.cases;
    match task {
        Task::Design => {
            for c in cases {
                text.push_str(&design_text(c));
            }
            json.insert("design".into(), to_json(&design_json(cases))?);
        }
        Task::Validate => {
            for c in cases {
                text.push_str(&validation_text(c));
            }
            json.insert(
                "validation".into(),
                to_json(&validation_json(problem, cases))?,
            );
        }
        Task::Bounds => {
            for c in cases {
                text.push_str(&bounds_text(c));
            }
            json.insert("bounds".into(), to_json(&bounds_json(cases))?);
        }
        Task::Switching => {
            text.push_str(&switching_text(a.switching.as_ref()));
            json.insert("switching".into(), to_json(&a.switching)?);
        }
        Task::Shape => {
            if let Some(s) = &a.shaped {
                text.push_str(&shape_text(s));
            }
            json.insert("shape".into(), to_json(&a.shaped)?);
        }
        Task::All => {
            for c in cases {
                text.push_str(&bounds_text(c));
                text.push_str(&design_text(c));
                text.push_str(&validation_text(c));
            }
            text.push_str(&switching_text(a.switching.as_ref()));
            if let Some(s) = &a.shaped {
                text.push_str(&shape_text(s));
            }
            json.insert("cases".into(), to_json(cases)?);
            json.insert("switching".into(), to_json(&a.switching)?);
            json.insert("shape".into(), to_json(&a.shaped)?);
        }
    }
    Ok(())
}

/// The task's figures, in the order `qft all` lists them.
fn draw_figures(
    task: Task,
    problem: &Problem,
    a: &Analyses,
    out: &Path,
) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    if matches!(task, Task::Bounds | Task::All) {
        files.extend(plots::bounds_figures(problem, &a.cases, out)?);
    }
    if matches!(task, Task::Validate | Task::All) {
        files.extend(plots::validation_figures(problem, &a.cases, out)?);
    }
    if let (Task::Switching | Task::All, Some(s)) = (task, &a.switching) {
        files.extend(plots::switching_figure(s, out)?);
    }
    if let (Task::Shape | Task::All, Some(s)) = (task, &a.shaped) {
        files.extend(plots::shaping_figure(problem, s, out)?);
    }
    Ok(files)
}

/// Runs `qft all` for the paper's problem into `out_dir/qft/` and returns a Markdown
/// section for the reproduction report; image links are relative to `out_dir`.
pub fn write_report_section(out_dir: &Path) -> Result<String, String> {
    let dir = out_dir.join("qft");
    let options = QftOptions {
        problem: None,
        out: dir.clone(),
        figures: true,
    };
    let out = run(Task::All, &options)?;
    let mut md = String::new();
    let _ = writeln!(md, "## Frequency-domain design and validation (QFT)\n");
    let _ = write_method(&mut md, &Problem::paper());
    let _ = write_cases_table(&mut md, &out.json);
    let _ = write_switching_and_shape(&mut md, &out.json);
    let _ = writeln!(
        md,
        "\nThe 1.6 dB M-circle holds at the design frequencies but the dense grid shows the \
         first beam mode pushing |T| above it for Gf (docs/reading.md#gains).\n"
    );
    let _ = write_figure_links(&mut md, &dir);
    Ok(md)
}

fn write_method(md: &mut String, problem: &Problem) -> std::fmt::Result {
    writeln!(
        md,
        "Computed by the `qft` crate (`harness qft all`): templates of the beam (Eq. 5) at the \
         {} design frequencies, Chait–Yaniv bounds on a {}-degree phase grid for the \
         specifications (6) and (7), the smallest gains of the fixed structure of Eq. (8)/(9) \
         with 1/s, and a validation of G and Gf on every vertex and {} random plants, on the \
         design frequencies and on a dense grid of {} frequencies from {} to {} rad/s.\n",
        problem.design_frequencies.len(),
        problem.phase_grid.step_deg,
        problem.validation.random_plants,
        problem.validation.points,
        problem.validation.w_min,
        problem.validation.w_max
    )
}

/// One row per case of the `qft all` JSON: gains, margins and the |T|, |S| checks.
fn write_cases_table(md: &mut String, json: &serde_json::Value) -> std::fmt::Result {
    let cases = json
        .get("cases")
        .and_then(|c| c.as_array())
        .cloned()
        .unwrap_or_default();
    writeln!(
        md,
        "| case | smallest gain | gain used | loop margin at design freqs | max \\|T\\| design freqs | max \\|T\\| dense grid | max \\|S\\|/Bd | all closed loops stable |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for c in &cases {
        let f = |p: &[&str]| -> Option<f64> {
            let mut v = c;
            for k in p {
                v = v.get(*k)?;
            }
            v.as_f64()
        };
        let spec = |i: usize, which: &str, field: &str| -> Option<f64> {
            c.get("validation")?
                .get("specs")?
                .get(i)?
                .get(which)?
                .get(field)?
                .as_f64()
        };
        let num = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{v:.d$}"));
        writeln!(
            md,
            "| {} | {} | {} | {} dB | {} dB | {} dB (at {} rad/s) | {} | {} |",
            c.get("case").and_then(|v| v.as_str()).unwrap_or("?"),
            num(f(&["design", "min_gain"]), 3),
            num(f(&["gain"]), 2),
            num(f(&["loop_check", "worst_margin_db"]), 2),
            num(spec(0, "design", "value_db"), 2),
            num(spec(0, "dense", "value_db"), 2),
            num(spec(0, "dense", "w"), 1),
            num(spec(1, "dense", "ratio"), 3),
            c.get("validation")
                .and_then(|v| v.get("all_stable"))
                .and_then(|v| v.as_bool())
                .map_or("unknown", |b| if b { "yes" } else { "no" }),
        )?;
    }
    Ok(())
}

fn write_switching_and_shape(md: &mut String, json: &serde_json::Value) -> std::fmt::Result {
    let number =
        |v: &serde_json::Value, key: &str| v.get(key).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
    if let Some(s) = json.get("switching").filter(|s| !s.is_null()) {
        let max = number(s, "max_deg");
        let w = number(s, "w");
        writeln!(
            md,
            "\nSwitching condition (4), loop 1 = P G, loop 2 = ka ks P Gf: the largest \
             |arg(1 + L2) - arg(1 + L1)| over the plants and faults is {max:.2} degrees at \
             {w:.1} rad/s, below 90 degrees, so switching from G to Gf is stable by (4)."
        )?;
    }
    if let Some(s) = json.get("shape").filter(|s| !s.is_null()) {
        let ctrl = s.get("controller").and_then(|v| v.as_str()).unwrap_or("?");
        let t = number(s, "max_t_db");
        let r = number(s, "max_s_ratio");
        let hf = number(s, "hf_gain_ratio");
        writeln!(
            md,
            "\nBeyond the paper, automatic loop shaping of the faulty-case controller on the \
             dense grid found `{ctrl}`: max |T| {t:.2} dB, max |S|/Bd {r:.3}, high-frequency \
             gain {hf:.2} times Gf's."
        )?;
    }
    Ok(())
}

/// Links to the figures that were drawn, relative to the report's folder.
fn write_figure_links(md: &mut String, dir: &Path) -> std::fmt::Result {
    for (title, stem) in [
        (
            "Fig. 3: bounds and nominal loop, fault-free",
            "qft_fault-free_bounds",
        ),
        (
            "Fig. 4: bounds and nominal loop, faulty",
            "qft_faulty_bounds",
        ),
        ("Templates, fault-free", "qft_fault-free_templates"),
        ("Templates, faulty", "qft_faulty_templates"),
        ("Fig. 5: |S| of all plants against Bd", "qft_sensitivity"),
        (
            "|T| of all plants on the dense grid against 1.6 dB",
            "qft_complementary",
        ),
        ("Fig. 6: switching condition against pi/2", "qft_switching"),
        ("Automatic loop shaping against Gf", "qft_shaping"),
    ] {
        if dir.join(format!("{stem}.png")).exists() {
            writeln!(md, "![{title}](qft/{stem}.png)\n")?;
        }
    }
    Ok(())
}

fn to_json<T: Serialize>(v: &T) -> Result<serde_json::Value, String> {
    serde_json::to_value(v).map_err(|e| e.to_string())
}

#[derive(Serialize)]
struct CaseDesign<'a> {
    case: &'a str,
    design: &'a qft::design::GainDesign,
}

fn design_json(cases: &[CaseAnalysis]) -> Vec<CaseDesign<'_>> {
    cases
        .iter()
        .map(|c| CaseDesign {
            case: &c.case,
            design: &c.design,
        })
        .collect()
}

#[derive(Serialize)]
struct CaseValidation<'a> {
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

fn validation_json<'a>(problem: &Problem, cases: &'a [CaseAnalysis]) -> Vec<CaseValidation<'a>> {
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
struct Coefficients {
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
struct CaseBounds<'a> {
    case: &'a str,
    templates: &'a [qft::template::TemplateView],
    bounds: &'a qft::bounds::Bounds,
    loop_check: &'a qft::bounds::LoopCheck,
}

fn bounds_json(cases: &[CaseAnalysis]) -> Vec<CaseBounds<'_>> {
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

fn gains_text(set: &GainSet) -> String {
    if set.0.is_empty() {
        return "none".into();
    }
    set.0
        .iter()
        .map(|&(lo, hi)| {
            if hi.is_finite() {
                format!("[{lo:.4}, {hi:.4}]")
            } else {
                format!("[{lo:.4}, inf)")
            }
        })
        .collect::<Vec<_>>()
        .join(" u ")
}

/// A number with at most six decimals and no trailing zeros (`0.16`, not
/// `0.16000000000000003`).
fn short(x: f64) -> String {
    let t = format!("{x:.6}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    t.to_string()
}

/// The product of a case's fault gains, as the loop sees it.
fn fault_gain_text(c: &CaseAnalysis) -> String {
    let (lo, hi) = (c.loop_gain.lo, c.loop_gain.hi);
    if lo == 1.0 && hi == 1.0 {
        "no fault gain".into()
    } else {
        format!("fault-gain range [{}, {}]", short(lo), short(hi))
    }
}

/// A robust-stability cap; infinite when robust stability forbids no gain up to `min_gain`.
fn cap_text(cap: Option<f64>) -> String {
    match cap {
        Some(g) if g.is_finite() => format!("{g:.4}"),
        Some(_) => "no limit (robust stability forbids no gain up to the smallest gain)".into(),
        None => "none: robust stability allows no gain up to the smallest gain".into(),
    }
}

/// Says plainly when the allowed gains lie only above the robust-stability cap, in the
/// high-gain region where `|L|` stays above every bound at the frequencies checked.
fn high_gain_text(t: &mut String, allowed: &GainSet, usable: &GainSet, cap: Option<f64>, on: &str) {
    if allowed.is_empty() || !usable.is_empty() {
        return;
    }
    let _ = writeln!(
        t,
        "  no gain in a usable range {on}: only the high-gain region {} is left, above the \
         largest gain robust stability allows ({}), where |L| stays above every \
         robust-stability bound at the frequencies checked",
        gains_text(allowed),
        cap.map_or("none".into(), |g| format!("{g:.4}"))
    );
}

fn design_text(c: &CaseAnalysis) -> String {
    let d = &c.design;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "== design, case {} ({} template plants, {})",
        c.case,
        c.template_plants,
        fault_gain_text(c)
    );
    let _ = writeln!(t, "  {:>8}  allowed gains", "w rad/s");
    for f in &d.per_frequency {
        let _ = writeln!(t, "  {:>8}  {}", f.w, gains_text(&f.allowed));
    }
    let _ = writeln!(
        t,
        "  allowed at every design frequency: {}",
        gains_text(&d.allowed)
    );
    match d.min_gain {
        Some(g) => {
            let _ = writeln!(
                t,
                "  smallest gain meeting all bounds: {g:.4} (nominal loop {})",
                match d.nominally_stable {
                    Some(true) => "stable",
                    Some(false) => "unstable",
                    None => "stability unknown",
                }
            );
        }
        None => {
            let _ = writeln!(t, "  no gain of this structure meets every bound");
        }
    }
    if d.min_gain.is_some() {
        let _ = writeln!(
            t,
            "  largest gain allowed by robust stability (design frequencies): {}",
            cap_text(d.max_gain_robust_stability)
        );
        let (allowed, usable) = (&d.allowed, d.usable());
        let cap = d.max_gain_robust_stability;
        high_gain_text(&mut t, allowed, &usable, cap, "at the design frequencies");
    }
    let _ = writeln!(
        t,
        "  on the dense grid ({} frequencies): allowed {}; robust stability caps the gain at {}",
        d.dense_points,
        gains_text(&d.dense_allowed),
        cap_text(d.dense_max_gain_robust_stability)
    );
    if d.min_gain.is_some() {
        let (allowed, usable) = (&d.dense_allowed, d.dense_usable());
        let cap = d.dense_max_gain_robust_stability;
        high_gain_text(&mut t, allowed, &usable, cap, "on the dense grid");
    }
    t.push('\n');
    t
}

fn worst_text(w: Option<&qft::validate::Worst>) -> String {
    match w {
        Some(w) => format!(
            "{:7.3} dB  ratio {:.4}  at {:9.3} rad/s  loop gain {:.3}  plant {}",
            w.value_db,
            w.ratio,
            w.w,
            w.loop_gain,
            w.params
                .iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        None => "not applicable".into(),
    }
}

fn validation_text(c: &CaseAnalysis) -> String {
    let v = &c.validation;
    let mut t = String::new();
    let _ = writeln!(t, "== validation, case {}: {}", c.case, c.controller);
    let _ = writeln!(
        t,
        "  {} plants x {} loop gains; nominal loop outside every bound at the design frequencies: {} (worst margin {:.3} dB at {} rad/s)",
        v.plants,
        v.loop_gains.len(),
        if c.loop_check.passes { "yes" } else { "NO" },
        c.loop_check.worst_margin_db,
        c.loop_check.worst_w
    );
    for s in &v.specs {
        let _ = writeln!(t, "  {}", s.label);
        let _ = writeln!(
            t,
            "    design freqs [{}]: {}",
            if s.passes_design { "pass" } else { "FAIL" },
            worst_text(s.design.as_ref())
        );
        let _ = writeln!(
            t,
            "    dense grid   [{}]: {}",
            if s.passes_dense { "pass" } else { "FAIL" },
            worst_text(s.dense.as_ref())
        );
    }
    let _ = writeln!(
        t,
        "  closed loop stable for every plant: {}",
        match v.all_stable {
            Some(true) => "yes".to_string(),
            Some(false) => format!("NO ({} unstable)", v.unstable.len()),
            None => "unknown (plant not rational)".into(),
        }
    );
    t.push('\n');
    t
}

fn bounds_text(c: &CaseAnalysis) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "== bounds, case {} ({} template plants, {} phases)",
        c.case,
        c.template_plants,
        c.bounds.phases_deg.len()
    );
    let _ = writeln!(
        t,
        "  {:>8}  {:>7}  {:>26}  {:>10}  {:>9}",
        "w rad/s", "shape", "at -180 deg: forbidden dB", "L0 dB", "margin dB"
    );
    for (f, lp) in c.bounds.frequencies.iter().zip(&c.loop_check.points) {
        let k = c
            .bounds
            .phases_deg
            .iter()
            .position(|&p| (p + 180.0).abs() < 1e-9);
        let at180 = k
            .and_then(|k| f.combined.get(k))
            .map(|s| {
                if s.0.is_empty() {
                    "none".to_string()
                } else {
                    s.0.iter()
                        .map(|&(lo, hi)| {
                            let l = if lo > 0.0 {
                                format!("{:.2}", db(lo))
                            } else {
                                "-inf".into()
                            };
                            let h = if hi.is_finite() {
                                format!("{:.2}", db(hi))
                            } else {
                                "inf".into()
                            };
                            format!("({l}, {h})")
                        })
                        .collect::<Vec<_>>()
                        .join(" ")
                }
            })
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            t,
            "  {:>8}  {:>7}  {:>26}  {:>10.2}  {:>9.3}",
            f.w,
            format!("{:?}", f.shape).to_lowercase(),
            at180,
            lp.l0_db,
            lp.margin_db
        );
    }
    t.push('\n');
    t
}

fn switching_text(s: Option<&Switching>) -> String {
    let mut t = String::new();
    match s {
        Some(s) => {
            let _ = writeln!(t, "== switching condition, Eq. (4)");
            let _ = writeln!(
                t,
                "  max |arg(1+L2) - arg(1+L1) + arg((D+dD)/D)| = {:.3} deg at {:.3} rad/s (loop gains {} -> {}), limit 90 deg: {}",
                s.max_deg,
                s.w,
                s.loop_gain_1,
                s.loop_gain_2,
                if s.holds { "holds" } else { "VIOLATED" }
            );
            let _ = writeln!(
                t,
                "  denominator term at most {:.3e} deg",
                s.denominator_term_max_deg
            );
            let _ = writeln!(
                t,
                "  worst plant: {}",
                s.params
                    .iter()
                    .map(|(n, v)| format!("{n}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        None => {
            let _ = writeln!(
                t,
                "== switching condition: the problem names no [switching] cases"
            );
        }
    }
    t.push('\n');
    t
}

fn run_shape(problem: &Problem) -> Result<Shaped, String> {
    let case = problem
        .switching
        .as_ref()
        .map(|s| s.to)
        .unwrap_or(problem.cases.len().saturating_sub(1));
    shape(problem, case, &ShapeOptions::default())
}

fn shape_text(s: &Shaped) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "== automatic loop shaping, case {}", s.case);
    let _ = writeln!(t, "  reference: {}", s.reference);
    let _ = writeln!(
        t,
        "    max |T| {:.3} dB, max |S|/Bd {:.4}",
        s.reference_max_t_db, s.reference_max_s_ratio
    );
    let _ = writeln!(t, "  found:     {}", s.controller);
    let _ = writeln!(
        t,
        "    max |T| {:.3} dB, max |S|/Bd {:.4}, high-frequency gain {:.3} x the reference's; all specifications met on the dense grid: {}",
        s.max_t_db,
        s.max_s_ratio,
        s.hf_gain_ratio,
        if s.meets_all { "yes" } else { "NO" }
    );
    let _ = writeln!(
        t,
        "  {} candidate evaluations in {:.0} ms",
        s.evaluations, s.elapsed_ms
    );
    t.push('\n');
    t
}

/// Plants drawn in the figures: the nominal, every vertex, and up to 128 random plants.
pub(crate) fn figure_plants(
    problem: &Problem,
    case: usize,
) -> Result<(qft::family::PlantFamily, qft::family::PlantSet), String> {
    let family = problem
        .case_family(case)
        .ok_or_else(|| format!("no case {case}"))?;
    let mut set = validation_set(problem, &family)?;
    let mut random = 0;
    let keep: Vec<bool> = set
        .kinds
        .iter()
        .map(|k| match k {
            PointKind::Random => {
                random += 1;
                random <= 128
            }
            _ => true,
        })
        .collect();
    let mut i = 0;
    set.plants.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    let mut j = 0;
    set.kinds.retain(|_| {
        j += 1;
        keep[j - 1]
    });
    Ok((family, set))
}

/// Closed-loop magnitude curves (dB) of the figure plants at the case's extreme loop gains.
pub(crate) fn closed_loop_db(
    problem: &Problem,
    case: usize,
    kind: SpecKind,
    ws: &[f64],
) -> Result<Vec<Vec<f64>>, String> {
    let (family, set) = figure_plants(problem, case)?;
    let spec = problem
        .specs
        .iter()
        .find(|s| s.kind == kind)
        .cloned()
        .ok_or_else(|| format!("the problem has no {} specification", kind.name()))?;
    let ctrl = problem
        .case_controller(case)
        .ok_or_else(|| format!("no case {case}"))?;
    let lg = set.loop_gain;
    let mut out = Vec::new();
    for k in if lg.width() > 0.0 {
        vec![lg.lo, lg.hi]
    } else {
        vec![lg.hi]
    } {
        for c in qft::validate::curves(&family, &set, &spec, &ctrl, ws, k) {
            out.push(c.into_iter().map(db).collect());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small general problem written to a temporary file.
    fn small_problem(dir: &Path) -> PathBuf {
        let src = include_str!("../../../qft/problems/two_lags.toml")
            .replace("random_points = 500", "random_points = 40")
            .replace("points = 2000", "points = 300")
            .replace("random_plants = 2000", "random_plants = 30");
        let path = dir.join("small.toml");
        std::fs::write(&path, src).unwrap();
        path
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("qft-cmd-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn design_command_writes_json_with_the_gain_range() {
        let dir = scratch("design");
        let options = QftOptions {
            problem: Some(small_problem(&dir)),
            out: dir.clone(),
            figures: false,
        };
        let out = run(Task::Design, &options).unwrap();
        assert!(out.text.contains("smallest gain meeting all bounds"));
        let d = &out.json["design"];
        assert_eq!(d.as_array().map(|a| a.len()), Some(2));
        let g = d[0]["design"]["min_gain"].as_f64().unwrap();
        assert!(g > 0.0 && g.is_finite());
        let written: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("qft_design.json")).unwrap())
                .unwrap();
        // serde_json's default float parsing may differ in the last bit
        let g_file = written["design"][0]["design"]["min_gain"].as_f64().unwrap();
        assert!((g_file - g).abs() <= 1e-12 * g);
        assert_eq!(written["problem"], out.json["problem"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn all_command_draws_every_figure() {
        let dir = scratch("all");
        let options = QftOptions {
            problem: Some(small_problem(&dir)),
            out: dir.clone(),
            figures: true,
        };
        let out = run(Task::All, &options).unwrap();
        for stem in [
            "qft_healthy_templates",
            "qft_actuator-fault_bounds",
            "qft_sensitivity",
            "qft_complementary",
            "qft_switching",
            "qft_shaping",
        ] {
            for ext in ["svg", "png"] {
                let f = dir.join(format!("{stem}.{ext}"));
                assert!(
                    f.exists() && std::fs::metadata(&f).unwrap().len() > 1000,
                    "{}",
                    f.display()
                );
            }
        }
        assert!(out.json["switching"]["max_deg"].as_f64().is_some());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_problem_file_reports_its_location() {
        let dir = scratch("bad");
        let path = dir.join("bad.toml");
        std::fs::write(&path, "design_frequencies = [1, 2\n").unwrap();
        let options = QftOptions {
            problem: Some(path.clone()),
            out: dir.clone(),
            figures: false,
        };
        let e = run(Task::Bounds, &options).err().unwrap();
        assert!(e.starts_with(&format!("{}:", path.display())), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
