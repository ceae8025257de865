//! `harness info`: an FMU's description and variables.

use std::path::{Path, PathBuf};

use super::{print_json, Outcome};
use cosim::fmi::Fmu;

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
    can_handle_variable_communication_step_size: bool,
    default_experiment: [Option<f64>; 4],
    variables: &'a [cosim::fmi::VarInfo],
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
            can_handle_variable_communication_step_size: d.can_handle_variable_step,
            default_experiment: [
                d.default_start,
                d.default_stop,
                d.default_tolerance,
                d.default_step,
            ],
            variables: fmu.variables(),
        });
    }
    println!(
        "{} (FMI {}, model {}, GUID {})",
        d.model_identifier, d.fmi_version, d.model_name, d.guid
    );
    println!(
        "variable communication step: {}",
        d.can_handle_variable_step
    );
    for v in fmu.variables() {
        println!(
            "  {:>4} {:<24} {:<11} {:<19} {:<10} start {}{}",
            v.vr,
            v.name,
            v.base.name(),
            format!("{:?}", v.causality),
            format!("{:?}", v.variability),
            v.start.as_deref().unwrap_or("-"),
            v.unit
                .as_deref()
                .map(|u| format!(" [{u}]"))
                .unwrap_or_default()
        );
    }
    Ok(())
}
