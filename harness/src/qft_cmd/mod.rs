//! `harness qft design|validate|bounds|switching|shape|all`: the frequency-domain side
//! of the paper (templates, bounds on the Nichols chart, fixed-structure design,
//! dense-grid validation, switching condition) for the paper's problem or a problem
//! file, printed as readable figures, written as JSON and drawn as SVG and PNG
//! (figures 3 to 6 of the paper plus the dense-grid |T| check).

mod json;
mod plots;
mod report;
mod text;

use json::{bounds_json, design_json, to_json, validation_json};
pub use report::write_report_section;
use text::{bounds_text, design_text, shape_text, switching_text, validation_text};

use crate::files::write_atomic;
use lti::db;
use qft::analysis::{analyze_case, analyze_switching, validation_set, CaseAnalysis};
use qft::family::PointKind;
use qft::problem::Problem;
use qft::shaping::{shape, ShapeOptions, Shaped};
use qft::spec::SpecKind;
use qft::switching::Switching;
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

fn run_shape(problem: &Problem) -> Result<Shaped, String> {
    let case = problem
        .switching
        .as_ref()
        .map(|s| s.to)
        .unwrap_or(problem.cases.len().saturating_sub(1));
    shape(problem, case, &ShapeOptions::default())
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
