//! `harness info`: an FMU's description and variables (the columns of fmpy's
//! `dump`: value reference, name, type, causality, variability, start, description).

use std::path::{Path, PathBuf};

use super::{print_json, Outcome};
use cosim::fmi::{Fmu, NotExchanged, VarInfo};

#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// The FMU (.fmu archive or unpacked folder).
    pub fmu: PathBuf,
}

#[derive(serde::Serialize)]
struct InfoReport<'a> {
    fmu: &'a Path,
    fmi_version: &'a str,
    model_name: &'a str,
    model_identifier: &'a str,
    guid: &'a str,
    interfaces: &'a [String],
    can_handle_variable_communication_step_size: bool,
    default_experiment: DefaultExperiment,
    variables: &'a [cosim::fmi::VarInfo],
    not_exchanged: &'a [NotExchanged],
}

/// The model description's `DefaultExperiment`, each field `null` when not given.
#[derive(serde::Serialize)]
struct DefaultExperiment {
    start_time: Option<f64>,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    step_size: Option<f64>,
}

pub(super) fn execute(a: &InfoArgs, json: bool) -> Outcome {
    let fmu = Fmu::open(&a.fmu)?;
    let d = fmu.description();
    if json {
        return print_json(&InfoReport {
            fmu: &a.fmu,
            fmi_version: &d.fmi_version,
            model_name: &d.model_name,
            model_identifier: &d.model_identifier,
            guid: &d.guid,
            interfaces: &d.interfaces,
            can_handle_variable_communication_step_size: d.can_handle_variable_step,
            default_experiment: DefaultExperiment {
                start_time: d.default_start,
                stop_time: d.default_stop,
                tolerance: d.default_tolerance,
                step_size: d.default_step,
            },
            variables: fmu.variables(),
            not_exchanged: &d.not_exchanged,
        });
    }
    // FMI 3.0 calls the GUID's counterpart the instantiation token.
    let token = if d.fmi_version.starts_with("3.") {
        "instantiation token"
    } else {
        "GUID"
    };
    println!(
        "{} (FMI {}, model {}, {token} {})",
        d.model_identifier, d.fmi_version, d.model_name, d.guid
    );
    println!("interfaces: {}", d.interfaces.join(", "));
    println!(
        "variable communication step: {}",
        d.can_handle_variable_step
    );
    println!("default experiment: {}", experiment_text(d));
    let range = |v: &VarInfo| v.range_text().unwrap_or_else(|| "-".to_owned());
    let width = fmu
        .variables()
        .iter()
        .map(|v| range(v).len() + 1)
        .max()
        .unwrap_or(0)
        .max(6);
    println!(
        "  {:>4} {:<24} {:<11} {:<19} {:<10} {:<30}{:<width$}description",
        "vr", "name", "type", "causality", "variability", "start", "range"
    );
    for v in fmu.variables() {
        println!(
            "  {:>4} {:<24} {:<11} {:<19} {:<10} {:<30}{:<width$}{}",
            v.vr,
            v.name,
            v.base.name_in(&d.fmi_version),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            start_text(v),
            range(v),
            v.description.as_deref().unwrap_or("")
        );
    }
    for v in fmu.variables().iter().filter(|v| !v.items.is_empty()) {
        let items: Vec<String> = v.items.iter().map(|(n, i)| format!("{i} {n}")).collect();
        println!("  items of {}: {}", v.name, items.join(", "));
    }
    for n in &d.not_exchanged {
        println!(
            "  {:>4} {:<24} {:<11} not exchanged by the importer",
            "-", n.name, n.type_name
        );
    }
    Ok(())
}

/// `start 0, stop 10, step 0.0001, tolerance -`: what the description gives.
fn experiment_text(d: &cosim::fmi::Description) -> String {
    let shown = |x: Option<f64>| x.map_or("-".to_owned(), |v| v.to_string());
    format!(
        "start {}, stop {}, step {}, tolerance {}",
        shown(d.default_start),
        shown(d.default_stop),
        shown(d.default_step),
        shown(d.default_tolerance)
    )
}

/// The start value with its unit, an enumeration's with its item name:
/// `0.0 [V]`, `3 (scheduling)`, `-`.
fn start_text(v: &VarInfo) -> String {
    let Some(start) = v.start.as_deref() else {
        return "-".to_owned();
    };
    let item = start
        .parse()
        .ok()
        .and_then(|i| v.item_name(i))
        .map(|name| format!(" ({name})"));
    let unit = v.unit.as_deref().map(|u| format!(" [{u}]"));
    format!(
        "{start}{}{}",
        item.unwrap_or_default(),
        unit.unwrap_or_default()
    )
}
