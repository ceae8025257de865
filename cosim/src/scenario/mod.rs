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
//! ordering = "jacobi"                        # or "gauss-seidel" (the default)
//! output_interval = 1e-3                     # s, a whole number of steps; omitted: every step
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

mod isolate;
mod monte_carlo;
mod run;
mod study;

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::fmi::{Causality, Fmu, InstanceOptions};
use crate::master::{settable, split_name, InstanceSpec, Ordering, SystemSpec, Value};
pub use isolate::{serve_runs, Launcher};
pub use model_description::xml::line_column;
pub use monte_carlo::{Distribution, Metric, MetricKind, MonteCarlo, MAX_RUNS};
pub use run::{run_scenario, ScenarioReport, ScenarioRun};
pub use study::{
    envelope_stem, merge_shards, run_study, run_study_isolated, Envelope, Manifest, RunRow, Shard,
    StudyResult, MANIFEST_FILE, RUNS_FILE, SUMMARY_FILE,
};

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
    #[serde(default)]
    monte_carlo: Option<Spanned<monte_carlo::FileMonteCarlo>>,
    #[serde(default)]
    metric: Vec<monte_carlo::FileMetric>,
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
    ordering: Option<Ordering>,
    #[serde(default)]
    output_interval: Option<Spanned<f64>>,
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

/// Where an FMU that cannot be opened was looked for, and how to point elsewhere.
fn where_fmu_was_looked_for(given: &Path, resolved: &Path, fmus_dir: Option<&Path>) -> String {
    let absolute = std::path::absolute(resolved).unwrap_or_else(|_| resolved.to_path_buf());
    // `a/b/../c` as `a/c`, so the reader sees the folder that was searched
    let mut lexical = PathBuf::new();
    for part in absolute.components() {
        match part {
            std::path::Component::ParentDir => {
                lexical.pop();
            }
            other => lexical.push(other),
        }
    }
    let absolute = lexical.display();
    match fmus_dir {
        Some(dir) => format!(
            " (looked up by file name in --fmus {}: {absolute})",
            dir.display()
        ),
        None if given.is_absolute() => String::new(),
        None => format!(
            " (fmu = \"{}\" is relative to the scenario file's folder: {absolute}; \
             give an absolute path, or run with --fmus DIR to take each FMU by file name from DIR)",
            given.display()
        ),
    }
}

/// A loaded, checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file it was read from (or a name for one built in code).
    pub path: PathBuf,
    /// What the scenario shows.
    pub description: Option<String>,
    /// The system.
    pub spec: SystemSpec,
    /// The file names the ordering; without, `spec.ordering` is the default
    /// (Gauss-Seidel), which `harness run` says.
    pub ordering_given: bool,
    /// The time grid.
    pub experiment: Experiment,
    /// Recorded variables, the CSV columns after `time`.
    pub record: Vec<String>,
    /// Where the CSV goes when the command line does not say.
    pub output_file: Option<PathBuf>,
    /// `(instance.variable, values)` sorted by name; runs are all combinations,
    /// the first variable varying slowest.
    pub sweep: Vec<(String, Vec<Value>)>,
    /// `[monte_carlo]` and the `[[metric]]`s: every sweep point runs `runs` times
    /// with drawn start values.
    pub monte_carlo: Option<MonteCarlo>,
    /// `(path, name)`: FMU files opened from a place of the harness's own (an SSP
    /// package's FMUs, unpacked into a temporary folder), and the name a message
    /// gives each instead (`resources/PiezoBeam.fmu in loop.ssp`).
    pub unpacked: Vec<(String, String)>,
}

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    /// The instances, each FMU file opened once; FMU paths are relative to the
    /// file, or, with `fmus_dir`, looked up by file name in that folder.
    fn instances(
        &self,
        declared: &[FileInstance],
        fmus_dir: Option<&Path>,
    ) -> Result<Vec<InstanceSpec>> {
        let base = self.path.parent().unwrap_or(Path::new("."));
        let mut fmus: HashMap<PathBuf, Fmu> = HashMap::new();
        let mut instances = Vec::new();
        for inst in declared {
            let name = inst.name.get_ref().clone();
            if name.is_empty() || name.contains('.') {
                return Err(self.err(
                    inst.name.span(),
                    format!("instance name '{name}' must be non-empty and contain no '.'"),
                ));
            }
            if instances.iter().any(|i: &InstanceSpec| i.name == name) {
                return Err(self.err(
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
                    let f = Fmu::open(&fmu_path).map_err(|e| {
                        let hint = match e {
                            Error::Io { .. } => {
                                where_fmu_was_looked_for(&given, &fmu_path, fmus_dir)
                            }
                            _ => String::new(),
                        };
                        self.err(inst.fmu.span(), format!("instance '{name}': {e}{hint}"))
                    })?;
                    fmus.insert(fmu_path.clone(), f.clone());
                    f
                }
            };
            let start_values = self.start_values(&name, &fmu, &inst.start)?;
            instances.push(InstanceSpec {
                name,
                fmu,
                start_values,
            });
        }

        Ok(instances)
    }

    /// An instance's start values, checked against its FMU's variables.
    fn start_values(
        &self,
        name: &str,
        fmu: &Fmu,
        start: &BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    ) -> Result<Vec<(String, Value)>> {
        let mut start_values = Vec::new();
        for (key, value) in start {
            let var = fmu.lookup(key.get_ref(), &format!("start value of instance '{name}'"));
            let var = var.map_err(|e| self.err(key.span(), e.to_string()))?;
            settable(var).map_err(|m| {
                self.err(
                    key.span(),
                    format!("start value of '{name}.{}': {m}", var.name),
                )
            })?;
            let v = toml_value(value.get_ref())
                .and_then(|v| v.coerce(var))
                .map_err(|m| {
                    self.err(
                        value.span(),
                        format!("start value of '{name}.{}': {m}", var.name),
                    )
                })?;
            start_values.push((key.get_ref().clone(), v));
        }
        Ok(start_values)
    }

    /// The connections `"a.out -> b.in"`, each checked as it is added.
    fn add_connections(
        &self,
        spec: &mut SystemSpec,
        connections: &[Spanned<String>],
    ) -> Result<()> {
        for c in connections {
            let Some((from, to)) = c.get_ref().split_once("->") else {
                return Err(self.err(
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
                .map_err(|e| self.err(c.span(), strip_context(&e, &spec.context)))?;
            if spec.connections.iter().any(|(_, t)| *t == to) {
                return Err(self.err(c.span(), format!("input '{to}' is connected twice")));
            }
            spec.connections.push((from, to));
        }
        Ok(())
    }

    /// The recorded variables, each checked and recorded once.
    fn record(&self, spec: &SystemSpec, record_list: &[Spanned<String>]) -> Result<Vec<String>> {
        let mut record = Vec::new();
        for r in record_list {
            let check = SystemSpec {
                connections: Vec::new(),
                probes: vec![r.get_ref().clone()],
                ..spec.clone()
            };
            check
                .validate()
                .map_err(|e| self.err(r.span(), strip_context(&e, &spec.context)))?;
            if record.contains(r.get_ref()) {
                return Err(self.err(r.span(), format!("'{}' is recorded twice", r.get_ref())));
            }
            record.push(r.get_ref().clone());
        }
        Ok(record)
    }

    /// The experiment: the file's values, else the first FMU's default
    /// experiment, else 0..1 s at 1e-4 s; checked against the FMUs.
    fn experiment(
        &self,
        spec: &SystemSpec,
        experiment: Option<&Spanned<FileExperiment>>,
    ) -> Result<Experiment> {
        let no_experiment = FileExperiment::default();
        let (fe, exp_span) = match experiment {
            Some(e) => (e.get_ref(), e.span()),
            None => (&no_experiment, 0..0),
        };
        let first = Experiment::defaults_of(spec.instances[0].fmu.description());
        let experiment = Experiment {
            start: fe.start.unwrap_or(first.start),
            stop: fe.stop.unwrap_or(first.stop),
            step: fe.step.unwrap_or(first.step),
            step_schedule: fe.step_schedule.iter().map(|c| (c.from, c.step)).collect(),
            variable_step: fe.variable_step,
            output_interval: fe.output_interval.as_ref().map(|i| *i.get_ref()),
            tolerance: fe.tolerance.or(first.tolerance),
        };
        if let (Some((interval, step)), Some(given)) = (
            experiment.uneven_output_interval(),
            fe.output_interval.as_ref(),
        ) {
            // Recorded at the points just past its multiples, the grid would be uneven.
            return Err(self.err(
                given.span(),
                format!("[experiment]: output_interval = {interval} is not a whole number of communication steps of {step}; choose an output interval that is"),
            ));
        }
        experiment
            .segments(spec.can_vary_step(), &spec.context)
            .map_err(|e| {
                self.err(
                    exp_span.clone(),
                    format!("[experiment]: {}", strip_context(&e, &spec.context)),
                )
            })?;

        Ok(experiment)
    }

    /// The sweep: `(instance.variable, values)` in key order.
    fn sweep(
        &self,
        spec: &SystemSpec,
        sweep_table: &BTreeMap<Spanned<String>, Spanned<Vec<Spanned<toml::Value>>>>,
    ) -> Result<Vec<(String, Vec<Value>)>> {
        let mut sweep = Vec::new();
        for (key, values) in sweep_table {
            let name = key.get_ref();
            let Some((inst, var)) = split_name(name) else {
                return Err(self.err(
                    key.span(),
                    format!("sweep key '{name}' is not of the form instance.variable"),
                ));
            };
            let Some(instance) = spec.instances.iter().find(|i| i.name == inst) else {
                return Err(self.err(
                    key.span(),
                    format!("sweep '{name}': no instance named '{inst}'"),
                ));
            };
            let info = instance
                .fmu
                .lookup(var, "sweep")
                .map_err(|e| self.err(key.span(), e.to_string()))?;
            settable(info).map_err(|m| self.err(key.span(), format!("sweep '{name}': {m}")))?;
            if values.get_ref().is_empty() {
                return Err(self.err(values.span(), format!("sweep '{name}' has no values")));
            }
            let mut list = Vec::new();
            for v in values.get_ref() {
                let value = toml_value(v.get_ref())
                    .and_then(|x| x.coerce(info))
                    .map_err(|m| self.err(v.span(), format!("sweep '{name}': {m}")))?;
                list.push(value);
            }
            sweep.push((name.clone(), list));
        }

        Ok(sweep)
    }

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
        if file.instance.is_empty() {
            return Err(ctx.err(0..0, "the scenario declares no [[instance]]"));
        }
        let instances = ctx.instances(&file.instance, fmus_dir)?;
        let ordering = file.experiment.as_ref().and_then(|e| e.get_ref().ordering);
        let mut spec = SystemSpec {
            context: path.display().to_string(),
            instances,
            connections: Vec::new(),
            probes: Vec::new(),
            ordering: ordering.unwrap_or_default(),
            options: InstanceOptions::default(),
        };
        ctx.add_connections(&mut spec, &file.connections)?;
        let record = ctx.record(&spec, &file.record)?;
        spec.probes = record.clone();
        let experiment = ctx.experiment(&spec, file.experiment.as_ref())?;
        let sweep = ctx.sweep(&spec, &file.sweep)?;
        let grid_points = sweep.iter().map(|(_, v)| v.len() as u64).product();
        let monte_carlo = ctx.monte_carlo(
            &spec,
            &experiment,
            file.monte_carlo.as_ref(),
            &file.metric,
            grid_points,
        )?;
        if let Some(mc) = &monte_carlo {
            for m in &mc.metrics {
                if !spec.probes.contains(&m.signal) {
                    spec.probes.push(m.signal.clone());
                }
            }
        }

        Ok(Scenario {
            path: path.to_path_buf(),
            description: file.description,
            spec,
            ordering_given: ordering.is_some(),
            experiment,
            record,
            output_file: file.output_file.map(PathBuf::from),
            sweep,
            monte_carlo,
            unpacked: Vec::new(),
        })
    }

    /// `message` with every path of [`Scenario::unpacked`] replaced by its name.
    pub fn in_messages(&self, message: String) -> String {
        self.unpacked
            .iter()
            .fold(message, |m, (path, name)| m.replace(path, name))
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

    /// The swept values of run `index` as `instance.variable = value`, joined by
    /// commas, enumerations by item name: how messages name the run.
    pub fn sweep_label(&self, index: usize) -> String {
        let shown: Vec<String> = self
            .sweep_point(index)
            .iter()
            .map(|(name, value)| {
                let item = match (value, self.spec.resolve(name, "sweep")) {
                    (Value::Integer(i), Ok((_, var))) => var.item_name(*i).map(str::to_owned),
                    _ => None,
                };
                format!(
                    "{name} = {}",
                    item.unwrap_or_else(|| run::value_text(value))
                )
            })
            .collect();
        shown.join(", ")
    }

    /// Inputs neither connected nor given a value by the scenario (start value or
    /// sweep): they keep the FMU's start value through every run, which is more
    /// often an oversight than meant.
    pub fn unconnected_inputs(&self) -> Vec<String> {
        let mut unset = Vec::new();
        for inst in &self.spec.instances {
            for var in inst.fmu.variables() {
                if var.causality != Causality::Input {
                    continue;
                }
                let qualified = format!("{}.{}", inst.name, var.name);
                let connected = self.spec.connections.iter().any(|(_, to)| *to == qualified);
                let started = inst.start_values.iter().any(|(n, _)| *n == var.name);
                let swept = self.sweep.iter().any(|(n, _)| *n == qualified);
                let drawn = self
                    .monte_carlo
                    .as_ref()
                    .is_some_and(|m| m.vary.iter().any(|(n, _)| *n == qualified));
                if !(connected || started || swept || drawn) {
                    unset.push(qualified);
                }
            }
        }
        unset
    }

    /// The system of run `index`: the spec with the sweep's values as start values.
    pub fn spec_for(&self, index: usize) -> SystemSpec {
        let mut spec = self.spec.clone();
        for (name, value) in self.sweep_point(index) {
            set_start_value(&mut spec, &name, value);
        }
        spec
    }
}

/// Gives `instance.variable` of `spec` the start value `value`, replacing the file's.
fn set_start_value(spec: &mut SystemSpec, name: &str, value: Value) {
    if let Some((inst, var)) = split_name(name) {
        if let Some(instance) = spec.instances.iter_mut().find(|i| i.name == inst) {
            instance.start_values.retain(|(n, _)| n != var);
            instance.start_values.push((var.to_owned(), value));
        }
    }
}

fn strip_context(e: &Error, context: &str) -> String {
    let text = e.to_string();
    text.strip_prefix(&format!("{context}: "))
        .map(str::to_owned)
        .unwrap_or(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_points_vary_the_last_variable_fastest() {
        let spec = SystemSpec {
            context: "t".to_owned(),
            instances: Vec::new(),
            connections: Vec::new(),
            probes: Vec::new(),
            ordering: Ordering::default(),
            options: InstanceOptions::default(),
        };
        let scenario = Scenario {
            path: PathBuf::from("t.toml"),
            description: None,
            spec,
            ordering_given: false,
            experiment: Experiment::default(),
            record: Vec::new(),
            output_file: None,
            sweep: vec![
                ("a.x".to_owned(), vec![Value::Integer(1), Value::Integer(2)]),
                (
                    "b.y".to_owned(),
                    vec![Value::Real(0.5), Value::Real(1.5), Value::Real(2.5)],
                ),
            ],
            monte_carlo: None,
            unpacked: Vec::new(),
        };
        assert_eq!(scenario.run_count(), 6);
        let point = scenario.sweep_point(4);
        assert_eq!(point[0], ("a.x".to_owned(), Value::Integer(2)));
        assert_eq!(point[1], ("b.y".to_owned(), Value::Real(1.5)));
    }
}
