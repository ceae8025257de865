//! `harness export-ssp`: the paper's closed loop, or a scenario, as an SSP package.

use std::path::PathBuf;

use super::{print_json, Outcome};

#[derive(clap::Args, Debug)]
pub struct ExportSspArgs {
    /// Scenario file to export (default: the paper's loop on the centre plant, in the
    /// study's Jacobi ordering).
    pub scenario: Option<PathBuf>,
    /// The .ssp file to write.
    #[arg(long, default_value = "loop.ssp")]
    pub output_file: PathBuf,
    /// Folder holding the FMUs (default for the paper's loop: target/fmu).
    #[arg(long)]
    pub fmus: Option<PathBuf>,
    /// Design of the paper's loop: fault_free, passive or scheduling.
    #[arg(long, default_value = "scheduling")]
    pub mode: String,
    /// Fault case of the paper's loop: fixed or varying.
    #[arg(long, default_value = "fixed")]
    pub case: String,
}

pub(super) fn execute(a: &ExportSspArgs, json: bool) -> Outcome {
    let summary = crate::paper_ssp::export_command(
        a.scenario.as_deref(),
        a.fmus.as_deref(),
        &a.mode,
        &a.case,
        &a.output_file,
    )?;
    if json {
        return print_json(&summary);
    }
    println!(
        "wrote {}: {} components ({}), {} connections, {} parameter values",
        summary.path.display(),
        summary.components.len(),
        summary
            .components
            .iter()
            .map(|(n, f)| format!("{n}: {f}"))
            .collect::<Vec<_>>()
            .join(", "),
        summary.connections,
        summary.parameters
    );
    Ok(())
}
