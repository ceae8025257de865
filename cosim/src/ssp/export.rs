//! A scenario (one run) as an SSP package: the SSD and each FMU once.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::model::{
    unit_text, ComponentDef, ConnectionDef, ConnectorDef, ConnectorType, HarnessExperiment, Kind,
    ParamValue, ParameterDef, SsdDef, UnitDef,
};
use super::{write_ssd, SSD_FILE};
use crate::error::{Error, Result};
use crate::fmi::archive::pack_folder;
use crate::fmi::{BaseType, Causality, Fmu, VarInfo};
use crate::master::{SystemSpec, Value};
use crate::scenario::Scenario;

/// What [`export_ssp`] wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SspSummary {
    /// The package written.
    pub path: PathBuf,
    /// `(instance, file in the package)`.
    pub components: Vec<(String, String)>,
    /// Number of connections.
    pub connections: usize,
    /// Number of start values written as parameters.
    pub parameters: usize,
}

fn param_value(var: &VarInfo, value: &Value, what: &str) -> Result<ParamValue> {
    let value = value
        .clone()
        .coerce(var)
        .map_err(|m| Error::config(what, m))?;
    Ok(match (var.base, value) {
        (BaseType::Enumeration, Value::Integer(i)) => {
            let item = var.items.iter().find(|(_, v)| *v == i).ok_or_else(|| {
                Error::config(
                    what,
                    format!(
                        "{i} is not a value of enumeration '{}' (items: {})",
                        var.name,
                        items_text(var)
                    ),
                )
            })?;
            ParamValue::Enumeration(item.0.clone())
        }
        (_, Value::Real(x)) => ParamValue::Real(x),
        (_, Value::Integer(i)) => ParamValue::Integer(i),
        (_, Value::Boolean(b)) => ParamValue::Boolean(b),
        (_, Value::String(s)) => ParamValue::String(s),
    })
}

fn items_text(var: &VarInfo) -> String {
    var.items
        .iter()
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn connector_type(var: &VarInfo, with_unit: &dyn Fn(&str) -> bool) -> Option<ConnectorType> {
    match var.base {
        BaseType::Real => Some(ConnectorType::Real {
            unit: var.unit.clone().filter(|u| with_unit(u)),
        }),
        BaseType::Integer => Some(ConnectorType::Integer),
        BaseType::Boolean => Some(ConnectorType::Boolean),
        BaseType::String => Some(ConnectorType::String),
        BaseType::Enumeration => None,
    }
}

/// The unit definitions with base units an FMU declares.
fn fmu_units(fmu: &Fmu) -> Vec<UnitDef> {
    fmu.description()
        .units
        .iter()
        .filter_map(|u| {
            let b = u.base_unit.as_ref()?;
            Some(UnitDef {
                name: u.name.clone(),
                exponents: [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad],
                factor: b.factor,
                offset: b.offset,
            })
        })
        .collect()
}

/// The archive bytes of an FMU: the file it was opened from, else its unpacked
/// folder zipped.
fn fmu_bytes(fmu: &Fmu) -> Result<Vec<u8>> {
    if fmu.source().is_file() {
        return std::fs::read(fmu.source())
            .map_err(|e| Error::io(fmu.source(), "cannot read the FMU", e));
    }
    Ok(pack_folder(fmu.root())?)
}

/// The SSD of `scenario` and the FMUs to pack, `(file in the package, FMU)`.
pub fn describe(scenario: &Scenario) -> Result<(SsdDef, Vec<(String, Fmu)>)> {
    let context = scenario.path.display().to_string();
    if !scenario.sweep.is_empty() {
        return Err(Error::config(
            &context,
            format!(
                "the scenario sweeps {} ({} runs); an SSP describes one system: remove the [sweep] or set the values as start values",
                scenario.sweep.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", "),
                scenario.run_count()
            ),
        ));
    }
    let spec = &scenario.spec;
    spec.validate()?;
    let (files, file_of) = package_files(spec);
    let units = shared_units(&files, &context)?;
    let connections = connection_defs(spec, &context)?;
    let defined = |u: &str| units.iter().any(|x| x.name == u);
    let components = component_defs(scenario, &file_of, &defined, &context)?;

    let exp = &scenario.experiment;
    let name = scenario
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "system".to_owned());
    let ssd = SsdDef {
        name: name.clone(),
        system_name: name,
        description: scenario.description.clone(),
        components,
        connections,
        system_parameters: Vec::new(),
        units,
        start_time: Some(exp.start),
        stop_time: Some(exp.stop),
        harness: Some(HarnessExperiment {
            step: Some(exp.step),
            ordering: Some(spec.ordering),
            output_interval: exp.output_interval,
            tolerance: exp.tolerance,
            variable_step: exp.variable_step,
            step_schedule: exp.step_schedule.clone(),
            record: scenario.record.clone(),
        }),
    };
    Ok((ssd, files))
}

/// One package file per FMU, named after the model: the files with their FMUs,
/// and each instance's file.
fn package_files(spec: &SystemSpec) -> (Vec<(String, Fmu)>, Vec<String>) {
    let mut files: Vec<(String, Fmu)> = Vec::new();
    let mut file_of: Vec<String> = Vec::new();
    for inst in &spec.instances {
        let existing = files
            .iter()
            .find(|(_, f)| f.source() == inst.fmu.source())
            .map(|(n, _)| n.clone());
        let name = match existing {
            Some(n) => n,
            None => {
                let stem = inst.fmu.model_identifier();
                let mut name = format!("resources/{stem}.fmu");
                let mut k = 2;
                while files.iter().any(|(n, _)| *n == name) {
                    name = format!("resources/{stem}-{k}.fmu");
                    k += 1;
                }
                files.push((name.clone(), inst.fmu.clone()));
                name
            }
        };
        file_of.push(name);
    }
    (files, file_of)
}

/// The units with base units the FMUs define; one name must mean one unit
/// across the FMUs.
fn shared_units(files: &[(String, Fmu)], context: &str) -> Result<Vec<UnitDef>> {
    let mut units: Vec<UnitDef> = Vec::new();
    for (_, fmu) in files {
        for u in fmu_units(fmu) {
            match units.iter().find(|x| x.name == u.name) {
                Some(x) if *x != u => {
                    return Err(Error::config(
                        context,
                        format!(
                            "unit '{}' is defined differently by two FMUs (one is {})",
                            u.name,
                            fmu.label()
                        ),
                    ))
                }
                Some(_) => {}
                None => units.push(u),
            }
        }
    }
    Ok(units)
}

/// The connections; both ends must declare the same unit.
fn connection_defs(spec: &SystemSpec, context: &str) -> Result<Vec<ConnectionDef>> {
    let mut connections = Vec::new();
    for (from, to) in &spec.connections {
        let (fi, fv) = spec.resolve(from, "connection")?;
        let (ti, tv) = spec.resolve(to, "connection")?;
        if fv.unit != tv.unit {
            return Err(Error::config(
                context,
                format!(
                    "connection {from} -> {to}: the output is in {} but the input in {}; the harness passes values unconverted, so a tool that converts units would run another loop: declare the same unit on both",
                    unit_text(&fv.unit),
                    unit_text(&tv.unit)
                ),
            ));
        }
        connections.push(ConnectionDef {
            start: (spec.instances[fi].name.clone(), fv.name.clone()),
            end: (spec.instances[ti].name.clone(), tv.name.clone()),
            pos: 0,
        });
    }
    Ok(connections)
}

/// A component per instance, with the connectors the system uses and the start
/// values as parameters; `defined` tells which units the SSD defines.
fn component_defs(
    scenario: &Scenario,
    file_of: &[String],
    defined: &dyn Fn(&str) -> bool,
    context: &str,
) -> Result<Vec<ComponentDef>> {
    let spec = &scenario.spec;
    let mut components = Vec::new();
    for (inst, source) in spec.instances.iter().zip(file_of) {
        // Connectors: the variables the system uses (connected or recorded), in
        // the FMU's order. A tool that sets every input connector each step (fmpy
        // does) then leaves the other inputs at their start values.
        let used = |v: &VarInfo| {
            let q = format!("{}.{}", inst.name, v.name);
            spec.connections.iter().any(|(a, b)| *a == q || *b == q) || scenario.record.contains(&q)
        };
        let connectors = inst
            .fmu
            .variables()
            .iter()
            .filter(|v| used(v))
            .filter_map(|v| {
                let kind = match v.causality {
                    Causality::Input => Kind::Input,
                    Causality::Output => Kind::Output,
                    _ => return None,
                };
                Some(ConnectorDef {
                    name: v.name.clone(),
                    kind,
                    ty: connector_type(v, defined),
                    pos: 0,
                })
            })
            .collect();
        let mut parameters = Vec::new();
        for (name, value) in &inst.start_values {
            let what = format!("{context}: start value {}.{name}", inst.name);
            let var = inst.fmu.lookup(name, &what)?;
            parameters.push(ParameterDef {
                name: var.name.clone(),
                value: param_value(var, value, &what)?,
                pos: 0,
            });
        }
        components.push(ComponentDef {
            name: inst.name.clone(),
            source: source.clone(),
            connectors,
            parameters,
            pos: 0,
        });
    }
    Ok(components)
}

/// Writes `scenario` (one run) to `output` as an SSP 1.0 package.
pub fn export_ssp(scenario: &Scenario, output: &Path) -> Result<SspSummary> {
    let (ssd, files) = describe(scenario)?;
    let xml = write_ssd(&ssd);
    if let Some(parent) = output.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::io(parent, "cannot create the output folder", e))?;
        }
    }
    let partial = output.with_extension("ssp.partial");
    let file = std::fs::File::create(&partial)
        .map_err(|e| Error::io(&partial, "cannot create the SSP", e))?;
    let zip_err = |e: zip::result::ZipError| Error::Output {
        path: output.to_path_buf(),
        message: format!("writing the SSP: {e}"),
    };
    let io_err = |e: std::io::Error| Error::io(output, "cannot write the SSP", e);
    let mut zip = zip::ZipWriter::new(file);
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file(SSD_FILE, deflated).map_err(zip_err)?;
    zip.write_all(xml.as_bytes()).map_err(io_err)?;
    for (name, fmu) in &files {
        let data = fmu_bytes(fmu)?;
        // an .fmu is already compressed
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file(name.as_str(), stored).map_err(zip_err)?;
        zip.write_all(&data).map_err(io_err)?;
    }
    zip.finish().map_err(zip_err)?;
    std::fs::rename(&partial, output)
        .map_err(|e| Error::io(output, "cannot move the SSP into place", e))?;
    Ok(SspSummary {
        path: output.to_path_buf(),
        components: ssd
            .components
            .iter()
            .map(|c| (c.name.clone(), c.source.clone()))
            .collect(),
        connections: ssd.connections.len(),
        parameters: ssd.components.iter().map(|c| c.parameters.len()).sum(),
    })
}
