//! An SSP package as a runnable scenario.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use super::model::{
    unit_text, ComponentDef, ConnectorType, HarnessExperiment, Kind, ParameterDef, SsdDef,
};
use super::read::Source;
use super::{parse_ssd, SSD_FILE};
use crate::error::{Error, Result};
use crate::experiment::Experiment;
use crate::fmi::archive::open_zip;
use crate::fmi::{Causality, Fmu, InstanceOptions, WireType};
use crate::master::{settable, split_name, InstanceSpec, SystemSpec, Value};
use crate::scenario::Scenario;

fn read_entry(
    archive: &mut zip::ZipArchive<std::fs::File>,
    path: &Path,
    name: &str,
) -> Result<Vec<u8>> {
    let clean = name.trim_start_matches("./");
    if clean.contains("://") || clean.starts_with('/') || clean.split('/').any(|p| p == "..") {
        return Err(Error::config(
            path.display().to_string(),
            format!("'{name}' is not a relative path inside the package"),
        ));
    }
    let mut entry = archive.by_name(clean).map_err(|_| {
        Error::config(
            path.display().to_string(),
            format!("the package has no file '{clean}'"),
        )
    })?;
    // The declared sizes were checked when the archive was opened; the take
    // holds an entry to its declared size whatever its compressed data says.
    let declared = entry.size();
    let mut data = Vec::new();
    entry
        .by_ref()
        .take(declared.saturating_add(1))
        .read_to_end(&mut data)
        .map_err(|e| Error::io(path, "cannot read a file of the SSP", e))?;
    if data.len() as u64 > declared {
        return Err(not_a_package(
            path,
            format!("'{clean}' holds more than its declared {declared} bytes"),
        ));
    }
    Ok(data)
}

/// A package that cannot be read as a zip archive (a truncated download, another
/// file type): said of the SSP, not of an FMU as the archive reader words it.
fn not_a_package(path: &Path, message: String) -> Error {
    Error::config(
        path.display().to_string(),
        format!(
            "not a valid SSP package (a zip archive): truncated or of another type ({message})"
        ),
    )
}

fn utf8(path: &Path, name: &str, data: Vec<u8>) -> Result<String> {
    String::from_utf8(data)
        .map_err(|_| Error::config(path.display().to_string(), format!("{name} is not UTF-8")))
}

/// Reads an SSP package into a runnable scenario.
pub fn load_ssp(path: &Path) -> Result<Scenario> {
    let context = path.display().to_string();
    let mut archive = open_zip(path, "cannot open the SSP").map_err(|e| match e {
        Error::NotZip { message, .. } => not_a_package(path, message),
        other => other,
    })?;
    let ssd_bytes = read_entry(&mut archive, path, SSD_FILE).map_err(|_| {
        Error::config(
            &context,
            format!("not an SSP: no {SSD_FILE} at the root of the archive"),
        )
    })?;
    let text = utf8(path, SSD_FILE, ssd_bytes)?;
    let label = format!("{context} ({SSD_FILE})");
    let ssd = {
        let mut read = |name: &str| -> Result<String> {
            let data = read_entry(&mut archive, path, name)?;
            utf8(path, name, data)
        };
        parse_ssd(&label, &text, &mut read)?
    };
    let src = Source {
        label: label.clone(),
        text: &text,
    };

    // FMUs: each package file opened once.
    let temp = tempfile::Builder::new()
        .prefix("harness-ssp-")
        .tempdir()
        .map_err(|e| Error::io(path, "cannot create a folder to unpack the SSP into", e))?;
    let mut package = Package {
        archive: &mut archive,
        path,
        folder: temp.path(),
        opened: HashMap::new(),
        unpacked: Vec::new(),
    };
    let mut instances: Vec<InstanceSpec> = Vec::new();
    for c in &ssd.components {
        let instance = component_instance(&ssd, c, &instances, &mut package, &src)?;
        instances.push(instance);
    }
    check_system_parameters(&ssd, &instances, &src)?;

    let harness = ssd.harness.clone().unwrap_or_default();
    let mut spec = SystemSpec {
        context: context.clone(),
        instances,
        connections: Vec::new(),
        probes: Vec::new(),
        ordering: harness.ordering.unwrap_or_default(),
        options: InstanceOptions::default(),
    };
    add_connections(&mut spec, &ssd, &src)?;
    let record = recorded(&spec, &ssd, &harness);
    spec.probes = record.clone();
    spec.validate()?;

    let experiment = experiment(&ssd, &harness, &spec)?;
    let unpacked = package.unpacked;
    drop(temp);
    Ok(Scenario {
        path: path.to_path_buf(),
        description: ssd.description.clone().or(Some(ssd.name.clone())),
        spec,
        ordering_given: harness.ordering.is_some(),
        experiment,
        record,
        output_file: None,
        sweep: Vec::new(),
        monte_carlo: None,
        unpacked,
    })
}

/// The package's FMUs, each file unpacked and opened once.
struct Package<'a> {
    archive: &'a mut zip::ZipArchive<std::fs::File>,
    path: &'a Path,
    /// Where the `.fmu` files are written to be opened.
    folder: &'a Path,
    opened: HashMap<String, Fmu>,
    /// The files written to `folder` and the names messages give them.
    unpacked: Vec<(String, String)>,
}

impl Package<'_> {
    /// The FMU of component `c`.
    fn fmu(&mut self, c: &ComponentDef, src: &Source<'_>) -> Result<Fmu> {
        if let Some(f) = self.opened.get(&c.source) {
            return Ok(f.clone());
        }
        let data = read_entry(self.archive, self.path, &c.source)
            .map_err(|e| src.err(c.pos, format!("component '{}': {e}", c.name)))?;
        let file = self.folder.join(format!("{}.fmu", self.opened.len()));
        std::fs::write(&file, data)
            .map_err(|e| Error::io(&file, "cannot unpack an FMU of the SSP", e))?;
        // The FMU is opened from a file unpacked into a temporary folder; the
        // message names its entry in the package instead.
        let entry = c.source.trim_start_matches("./");
        let fmu = Fmu::open(&file).map_err(|e| {
            let message = e.to_string().replace(&file.display().to_string(), entry);
            src.err(c.pos, format!("component '{}': {message}", c.name))
        })?;
        self.unpacked.push((
            file.display().to_string(),
            format!("{entry} in {}", self.path.display()),
        ));
        self.opened.insert(c.source.clone(), fmu.clone());
        Ok(fmu)
    }
}

/// The instance of component `c`: its FMU, its connectors checked against the
/// FMU's variables, and its start values (the system's bindings last).
fn component_instance(
    ssd: &SsdDef,
    c: &ComponentDef,
    earlier: &[InstanceSpec],
    package: &mut Package<'_>,
    src: &Source<'_>,
) -> Result<InstanceSpec> {
    if earlier.iter().any(|i| i.name == c.name) {
        return Err(src.err(c.pos, format!("component name '{}' is used twice", c.name)));
    }
    if c.name.contains('.') {
        return Err(src.err(c.pos, format!("component name '{}' contains a '.'", c.name)));
    }
    let fmu = package.fmu(c, src)?;
    check_connectors(c, &fmu, src)?;
    let start_values = start_values(ssd, c, &fmu, src)?;
    Ok(InstanceSpec {
        name: c.name.clone(),
        fmu,
        start_values,
    })
}

/// Each connector must name a variable of the FMU of its kind, in its unit.
fn check_connectors(c: &ComponentDef, fmu: &Fmu, src: &Source<'_>) -> Result<()> {
    for k in &c.connectors {
        let var = fmu
            .lookup(&k.name, &format!("component '{}' connector", c.name))
            .map_err(|e| src.err(k.pos, e.to_string()))?;
        let expected = match var.causality {
            Causality::Input => Some(Kind::Input),
            Causality::Output => Some(Kind::Output),
            Causality::Parameter => Some(Kind::Parameter),
            _ => None,
        };
        if expected != Some(k.kind) {
            return Err(src.err(
                k.pos,
                format!(
                    "connector {}.{} is declared {} but the FMU's variable has causality {:?}",
                    c.name,
                    k.name,
                    k.kind.name(),
                    var.causality
                ),
            ));
        }
        if let Some(ConnectorType::Real { unit: Some(u) }) = &k.ty {
            if var.unit.as_deref() != Some(u.as_str()) {
                return Err(src.err(
                    k.pos,
                    format!(
                        "connector {}.{} is in '{u}' but the FMU's variable in {}",
                        c.name,
                        k.name,
                        unit_text(&var.unit)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The component's start values: its own parameters, then those bound at the
/// system level to `component.variable`, a later binding replacing an earlier.
fn start_values(
    ssd: &SsdDef,
    c: &ComponentDef,
    fmu: &Fmu,
    src: &Source<'_>,
) -> Result<Vec<(String, Value)>> {
    let mut start_values: Vec<(String, Value)> = Vec::new();
    let system_level = ssd.system_parameters.iter().filter_map(|p| {
        let (inst, var) = split_name(&p.name)?;
        (inst == c.name).then(|| ParameterDef {
            name: var.to_owned(),
            ..p.clone()
        })
    });
    for p in c.parameters.iter().cloned().chain(system_level) {
        let what = format!("parameter {}.{}", c.name, p.name);
        let var = fmu
            .lookup(&p.name, &what)
            .map_err(|e| src.err(p.pos, e.to_string()))?;
        settable(var).map_err(|m| src.err(p.pos, format!("{what}: {m}")))?;
        let value = p
            .value
            .clone()
            .into_value()
            .coerce(var)
            .map_err(|m| src.err(p.pos, format!("{what}: {m}")))?;
        start_values.retain(|(n, _)| *n != var.name);
        start_values.push((var.name.clone(), value));
    }
    Ok(start_values)
}

/// The SSD's connections, output -> input (the causalities tell which end is which).
fn add_connections(spec: &mut SystemSpec, ssd: &SsdDef, src: &Source<'_>) -> Result<()> {
    for c in &ssd.connections {
        let a = format!("{}.{}", c.start.0, c.start.1);
        let b = format!("{}.{}", c.end.0, c.end.1);
        // start and end do not say which way data flows; the causalities do
        let (_, va) = spec
            .resolve(&a, "connection")
            .map_err(|e| src.err(c.pos, e.to_string()))?;
        let (from, to) = if va.causality == Causality::Output {
            (a, b)
        } else {
            (b, a)
        };
        let check = SystemSpec {
            connections: vec![(from.clone(), to.clone())],
            ..spec.clone()
        };
        check
            .validate()
            .map_err(|e| src.err(c.pos, e.to_string()))?;
        if spec.connections.iter().any(|(_, t)| *t == to) {
            return Err(src.err(c.pos, format!("input '{to}' is connected twice")));
        }
        spec.connections.push((from, to));
    }
    Ok(())
}

/// The annotation's recorded variables, else every output connector that is not
/// a String.
fn recorded(spec: &SystemSpec, ssd: &SsdDef, harness: &HarnessExperiment) -> Vec<String> {
    if harness.record.is_empty() {
        let mut all = Vec::new();
        for (inst, c) in spec.instances.iter().zip(&ssd.components) {
            for k in c.connectors.iter().filter(|k| k.kind == Kind::Output) {
                let wire = inst.fmu.variable(&k.name).map(|v| v.base.wire());
                if wire != Some(WireType::String) {
                    all.push(format!("{}.{}", c.name, k.name));
                }
            }
        }
        all
    } else {
        harness.record.clone()
    }
}

/// A system-level parameter must name a variable of a component.
fn check_system_parameters(
    ssd: &SsdDef,
    instances: &[InstanceSpec],
    src: &Source<'_>,
) -> Result<()> {
    for p in &ssd.system_parameters {
        let known = split_name(&p.name).is_some_and(|(i, _)| instances.iter().any(|x| x.name == i));
        if !known {
            return Err(src.err(p.pos, format!("system parameter '{}' does not name a component's variable (component.variable)", p.name)));
        }
    }
    Ok(())
}

/// The default experiment and the annotation's, else the first FMU's default
/// experiment; checked against the FMUs.
fn experiment(ssd: &SsdDef, harness: &HarnessExperiment, spec: &SystemSpec) -> Result<Experiment> {
    let first = Experiment::defaults_of(spec.instances[0].fmu.description());
    let experiment = Experiment {
        start: ssd.start_time.unwrap_or(first.start),
        stop: ssd.stop_time.unwrap_or(first.stop),
        step: harness.step.unwrap_or(first.step),
        step_schedule: harness.step_schedule.clone(),
        variable_step: harness.variable_step,
        output_interval: harness.output_interval,
        tolerance: harness.tolerance.or(first.tolerance),
    };
    experiment.segments(spec.can_vary_step(), &spec.context)?;
    Ok(experiment)
}
