//! Scenario files (TOML): FMUs and their instances, start values, connections,
//! the experiment, recorded variables and parameter sweeps.
//!
//! ```toml
//! description = "what this scenario shows"
//! connections = ["plant.ym -> controller.ym", "controller.u -> plant.u"]
//! record = ["plant.y", "controller.u"]      # CSV columns after `time`
//! output_file = "out.csv"                    # optional, relative to the working folder
//!
//! [experiment]
//! start = 0.0                                # s
//! stop = 10.0                                # s
//! step = 1e-4                                # communication step, s
//! ordering = "gauss-seidel"                  # or "jacobi"
//! output_interval = 1e-3                     # s; omitted: every step
//! variable_step = false                      # allow a shorter last step
//! step_schedule = [{ from = 5.0, step = 1e-5 }]
//! tolerance = 1e-6                           # passed to fmi2SetupExperiment
//!
//! [[instance]]                               # Gauss-Seidel steps instances in this order
//! name = "plant"
//! fmu = "../target/fmu/PiezoBeam.fmu"        # relative to this file, or found in --fmus DIR
//! start = { fault_mode = 2, ka_end = 0.5 }   # enumerations also take item names
//!
//! [sweep]                                    # every combination is one run;
//!                                            # keys in sorted order, the first slowest
//! "plant.k" = [0.9, 1.0, 1.1]
//! ```
//!
//! Unknown keys and values of the wrong type are errors with line and column.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Result};
use crate::experiment::{run_system, CsvRecorder, Experiment, RunSummary};
use crate::fmi::{Fmu, InstanceOptions};
use crate::master::{split_name, InstanceSpec, Ordering, SystemSpec, Value};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    connections: Vec<Spanned<String>>,
    #[serde(default)]
    record: Vec<Spanned<String>>,
    #[serde(default)]
    output_file: Option<String>,
    #[serde(default)]
    experiment: Option<Spanned<FileExperiment>>,
    #[serde(default)]
    instance: Vec<FileInstance>,
    #[serde(default)]
    sweep: BTreeMap<Spanned<String>, Spanned<Vec<Spanned<toml::Value>>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileExperiment {
    #[serde(default)]
    start: Option<f64>,
    #[serde(default)]
    stop: Option<f64>,
    #[serde(default)]
    step: Option<f64>,
    #[serde(default)]
    ordering: Ordering,
    #[serde(default)]
    output_interval: Option<f64>,
    #[serde(default)]
    variable_step: bool,
    #[serde(default)]
    step_schedule: Vec<FileStepChange>,
    #[serde(default)]
    tolerance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileStepChange {
    from: f64,
    step: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileInstance {
    name: Spanned<String>,
    fmu: Spanned<String>,
    #[serde(default)]
    start: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
}

/// A loaded, checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub path: PathBuf,
    pub description: Option<String>,
    pub spec: SystemSpec,
    pub experiment: Experiment,
    pub record: Vec<String>,
    pub output_file: Option<PathBuf>,
    /// `(instance.variable, values)` sorted by name; runs are all combinations,
    /// the first variable varying slowest.
    pub sweep: Vec<(String, Vec<Value>)>,
}

/// Line and column (1-based, columns in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        let (line, column) = line_column(self.text, span.start);
        Error::Scenario {
            path: self.path.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }
}

fn toml_value(v: &toml::Value) -> std::result::Result<Value, String> {
    match v {
        toml::Value::Float(x) => Ok(Value::Real(*x)),
        toml::Value::Integer(i) => i32::try_from(*i)
            .map(Value::Integer)
            .map_err(|_| format!("{i} does not fit a 32-bit FMI Integer")),
        toml::Value::Boolean(b) => Ok(Value::Boolean(*b)),
        toml::Value::String(s) => Ok(Value::String(s.clone())),
        other => Err(format!(
            "a start value must be a number, a Boolean or a string, not {}",
            other.type_str()
        )),
    }
}

impl Scenario {
    /// Reads and checks a scenario; FMU paths are relative to the file, or, with
    /// `fmus_dir`, looked up by file name in that folder.
    pub fn load(path: &Path, fmus_dir: Option<&Path>) -> Result<Scenario> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(path, "cannot read the scenario", e))?;
        Scenario::parse(path, &text, fmus_dir)
    }

    /// Like [`Scenario::load`] with the text given.
    pub fn parse(path: &Path, text: &str, fmus_dir: Option<&Path>) -> Result<Scenario> {
        let ctx = Ctx { path, text };
        let file: FileScenario = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            ctx.err(span, e.message().trim_end().to_owned())
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let context = path.display().to_string();

        if file.instance.is_empty() {
            return Err(ctx.err(0..0, "the scenario declares no [[instance]]"));
        }
        let mut fmus: HashMap<PathBuf, Fmu> = HashMap::new();
        let mut instances = Vec::new();
        for inst in &file.instance {
            let name = inst.name.get_ref().clone();
            if name.is_empty() || name.contains('.') {
                return Err(ctx.err(
                    inst.name.span(),
                    format!("instance name '{name}' must be non-empty and contain no '.'"),
                ));
            }
            if instances.iter().any(|i: &InstanceSpec| i.name == name) {
                return Err(ctx.err(
                    inst.name.span(),
                    format!("instance name '{name}' is used twice"),
                ));
            }
            let given = PathBuf::from(inst.fmu.get_ref());
            let fmu_path = match fmus_dir {
                Some(dir) => dir.join(given.file_name().unwrap_or(given.as_os_str())),
                None if given.is_absolute() => given.clone(),
                None => base.join(&given),
            };
            let fmu = match fmus.get(&fmu_path) {
                Some(f) => f.clone(),
                None => {
                    let f = Fmu::open(&fmu_path)
                        .map_err(|e| ctx.err(inst.fmu.span(), format!("instance '{name}': {e}")))?;
                    fmus.insert(fmu_path.clone(), f.clone());
                    f
                }
            };
            let mut start_values = Vec::new();
            for (key, value) in &inst.start {
                let var = fmu.lookup(key.get_ref(), &format!("start value of instance '{name}'"));
                let var = var.map_err(|e| ctx.err(key.span(), e.to_string()))?;
                if var.variability == crate::fmi::Variability::Constant {
                    return Err(ctx.err(
                        key.span(),
                        format!("'{name}.{}' is a constant and cannot be set", var.name),
                    ));
                }
                let v = toml_value(value.get_ref())
                    .and_then(|v| v.coerce(var))
                    .map_err(|m| {
                        ctx.err(
                            value.span(),
                            format!("start value of '{name}.{}': {m}", var.name),
                        )
                    })?;
                start_values.push((key.get_ref().clone(), v));
            }
            instances.push(InstanceSpec {
                name,
                fmu,
                start_values,
            });
        }

        let mut spec = SystemSpec {
            context: context.clone(),
            instances,
            connections: Vec::new(),
            probes: Vec::new(),
            ordering: file
                .experiment
                .as_ref()
                .map_or(Ordering::default(), |e| e.get_ref().ordering),
            options: InstanceOptions::default(),
        };
        for c in &file.connections {
            let Some((from, to)) = c.get_ref().split_once("->") else {
                return Err(ctx.err(
                    c.span(),
                    format!(
                        "connection '{}' is not of the form \"a.out -> b.in\"",
                        c.get_ref()
                    ),
                ));
            };
            let (from, to) = (from.trim().to_owned(), to.trim().to_owned());
            let check = SystemSpec {
                connections: vec![(from.clone(), to.clone())],
                probes: Vec::new(),
                ..spec.clone()
            };
            check
                .validate()
                .map_err(|e| ctx.err(c.span(), strip_context(&e, &context)))?;
            if spec.connections.iter().any(|(_, t)| *t == to) {
                return Err(ctx.err(c.span(), format!("input '{to}' is connected twice")));
            }
            spec.connections.push((from, to));
        }
        let mut record = Vec::new();
        for r in &file.record {
            let check = SystemSpec {
                connections: Vec::new(),
                probes: vec![r.get_ref().clone()],
                ..spec.clone()
            };
            check
                .validate()
                .map_err(|e| ctx.err(r.span(), strip_context(&e, &context)))?;
            if record.contains(r.get_ref()) {
                return Err(ctx.err(r.span(), format!("'{}' is recorded twice", r.get_ref())));
            }
            record.push(r.get_ref().clone());
        }
        spec.probes = record.clone();

        let no_experiment = FileExperiment::default();
        let (fe, exp_span) = match &file.experiment {
            Some(e) => (e.get_ref(), e.span()),
            None => (&no_experiment, 0..0),
        };
        let first = &spec.instances[0].fmu;
        let d = first.description();
        let experiment = Experiment {
            start: fe.start.or(d.default_start).unwrap_or(0.0),
            stop: fe.stop.or(d.default_stop).unwrap_or(1.0),
            step: fe.step.or(d.default_step).unwrap_or(1e-4),
            step_schedule: fe.step_schedule.iter().map(|c| (c.from, c.step)).collect(),
            variable_step: fe.variable_step,
            output_interval: fe.output_interval,
            tolerance: fe.tolerance.or(d.default_tolerance),
        };
        let can_vary = spec
            .instances
            .iter()
            .all(|i| i.fmu.description().can_handle_variable_step);
        experiment.segments(can_vary, &context).map_err(|e| {
            ctx.err(
                exp_span.clone(),
                format!("[experiment]: {}", strip_context(&e, &context)),
            )
        })?;

        let mut sweep = Vec::new();
        for (key, values) in &file.sweep {
            let name = key.get_ref();
            let Some((inst, var)) = split_name(name) else {
                return Err(ctx.err(
                    key.span(),
                    format!("sweep key '{name}' is not of the form instance.variable"),
                ));
            };
            let Some(instance) = spec.instances.iter().find(|i| i.name == inst) else {
                return Err(ctx.err(
                    key.span(),
                    format!("sweep '{name}': no instance named '{inst}'"),
                ));
            };
            let info = instance
                .fmu
                .lookup(var, "sweep")
                .map_err(|e| ctx.err(key.span(), e.to_string()))?;
            if values.get_ref().is_empty() {
                return Err(ctx.err(values.span(), format!("sweep '{name}' has no values")));
            }
            let mut list = Vec::new();
            for v in values.get_ref() {
                let value = toml_value(v.get_ref())
                    .and_then(|x| x.coerce(info))
                    .map_err(|m| ctx.err(v.span(), format!("sweep '{name}': {m}")))?;
                list.push(value);
            }
            sweep.push((name.clone(), list));
        }

        Ok(Scenario {
            path: path.to_path_buf(),
            description: file.description,
            spec,
            experiment,
            record,
            output_file: file.output_file.map(PathBuf::from),
            sweep,
        })
    }

    /// The number of runs (1 without a sweep).
    pub fn run_count(&self) -> usize {
        self.sweep.iter().map(|(_, v)| v.len()).product()
    }

    /// The swept values of run `index`.
    pub fn sweep_point(&self, index: usize) -> Vec<(String, Value)> {
        let mut rest = index;
        let mut point = vec![(String::new(), Value::Real(0.0)); self.sweep.len()];
        for (slot, (name, values)) in point.iter_mut().zip(&self.sweep).rev() {
            let n = values.len().max(1);
            *slot = (name.clone(), values[rest % n].clone());
            rest /= n;
        }
        point
    }

    /// The system of run `index`: the spec with the sweep's values as start values.
    pub fn spec_for(&self, index: usize) -> SystemSpec {
        let mut spec = self.spec.clone();
        for (name, value) in self.sweep_point(index) {
            if let Some((inst, var)) = split_name(&name) {
                if let Some(instance) = spec.instances.iter_mut().find(|i| i.name == inst) {
                    instance.start_values.retain(|(n, _)| n != var);
                    instance.start_values.push((var.to_owned(), value));
                }
            }
        }
        spec
    }
}

fn strip_context(e: &Error, context: &str) -> String {
    let text = e.to_string();
    text.strip_prefix(&format!("{context}: "))
        .map(str::to_owned)
        .unwrap_or(text)
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Real(x) => format!("{x}"),
        Value::Integer(i) => format!("{i}"),
        Value::Boolean(b) => format!("{}", u8::from(*b)),
        Value::String(s) => s.clone(),
    }
}

/// What [`run_scenario`] did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScenarioReport {
    pub scenario: PathBuf,
    pub output_file: Option<PathBuf>,
    pub runs: Vec<ScenarioRun>,
    pub wall_seconds: f64,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct ScenarioRun {
    pub index: usize,
    pub sweep: Vec<(String, String)>,
    pub summary: Option<RunSummary>,
    pub error: Option<String>,
}

/// Runs every sweep point (in parallel, results in run order) and writes one CSV:
/// with a sweep, its leading columns are `run` and the swept variables. Rows of
/// the runs that completed are written even when another run fails.
pub fn run_scenario(scenario: &Scenario, output: Option<&Path>) -> Result<ScenarioReport> {
    let clock = std::time::Instant::now();
    let n = scenario.run_count();
    let sweeping = !scenario.sweep.is_empty();
    let prefix_columns: Vec<String> = if sweeping {
        std::iter::once("run".to_owned())
            .chain(scenario.sweep.iter().map(|(n, _)| n.clone()))
            .collect()
    } else {
        Vec::new()
    };
    let runs: Vec<(ScenarioRun, Vec<u8>)> = (0..n)
        .into_par_iter()
        .map(|index| {
            let point = scenario.sweep_point(index);
            let sweep: Vec<(String, String)> = point
                .iter()
                .map(|(n, v)| (n.clone(), value_text(v)))
                .collect();
            let prefix: Vec<String> = if sweeping {
                std::iter::once(index.to_string())
                    .chain(sweep.iter().map(|(_, v)| v.clone()))
                    .collect()
            } else {
                Vec::new()
            };
            let mut buffer = Vec::new();
            let outcome = run_one(
                scenario,
                index,
                &prefix_columns,
                prefix,
                index == 0,
                &mut buffer,
            );
            let (summary, error) = match outcome {
                Ok(s) => (Some(s), None),
                Err(e) => (None, Some(e.to_string())),
            };
            (
                ScenarioRun {
                    index,
                    sweep,
                    summary,
                    error,
                },
                buffer,
            )
        })
        .collect();

    let output_file = output
        .map(Path::to_path_buf)
        .or_else(|| scenario.output_file.clone());
    if let Some(path) = &output_file {
        let mut out = crate::experiment::create_output(path)?;
        for (_, bytes) in &runs {
            out.write_all(bytes)
                .map_err(|e| Error::io(path, "cannot write the output file", e))?;
        }
        out.flush()
            .map_err(|e| Error::io(path, "cannot write the output file", e))?;
    }
    Ok(ScenarioReport {
        scenario: scenario.path.clone(),
        output_file,
        runs: runs.into_iter().map(|(r, _)| r).collect(),
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

fn run_one(
    scenario: &Scenario,
    index: usize,
    prefix_columns: &[String],
    prefix: Vec<String>,
    header: bool,
    buffer: &mut Vec<u8>,
) -> Result<RunSummary> {
    let spec = scenario.spec_for(index);
    let exp = &scenario.experiment;
    let mut system =
        crate::master::System::instantiate(&spec, exp.start, Some(exp.stop), exp.tolerance)?;
    system.initialize()?;
    let header = header.then(|| crate::experiment::header(prefix_columns, &scenario.record));
    let mut recorder = Some(CsvRecorder::new(
        &mut *buffer,
        &system,
        &scenario.record,
        header,
        prefix,
    )?);
    let summary = run_system(&mut system, exp, &mut recorder);
    drop(recorder);
    let summary = summary?;
    system.terminate()?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        let offset = text.find('2').unwrap();
        assert_eq!(line_column(text, offset), (2, 6));
    }
}
