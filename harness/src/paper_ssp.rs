//! The paper's closed loop as an SSP package (`harness export-ssp`).

use std::path::{Path, PathBuf};

use cosim::error::{Error, Result};
use cosim::experiment::Experiment;
use cosim::scenario::Scenario;
use cosim::ssp::{export_ssp, SspSummary};

use crate::paper::{self, PaperFmus, StudyOptions};
use crate::study::{FaultCase, Mode, StudyConfig};

/// Variables recorded by the paper's loop when exported.
pub const PAPER_RECORD: [&str; 6] = [
    "plant.y",
    "plant.ym",
    "controller.u",
    "controller.fault_detected",
    "controller.active_controller",
    "controller.detection_time",
];

/// The paper's closed loop (section 5.3) on the centre plant of the set: plant and
/// controller from `fmus_dir`, the given design and fault case, 0..10 s at 1e-4 s in
/// the study's ordering (so the package detects when the study does), recording
/// [`PAPER_RECORD`] every 1e-3 s.
pub fn paper_scenario(fmus_dir: &Path, mode: Mode, case: FaultCase) -> Result<Scenario> {
    let fmus = PaperFmus::open(fmus_dir)?;
    let cfg = StudyConfig::default();
    let params = beam::BeamSet::paper().nominal();
    let ordering = StudyOptions::default().ordering;
    let mut spec = paper::job_spec(&fmus, &params, mode, case, &cfg, ordering);
    spec.context = format!("paper loop ({}, {})", mode.name(), case.name());
    let record: Vec<String> = PAPER_RECORD.iter().map(|s| (*s).to_owned()).collect();
    spec.probes = record.clone();
    Ok(Scenario {
        path: PathBuf::from(format!("paper-loop-{}-{}", mode.name(), case.name())),
        description: Some(format!(
            "Section 5.3 of Jeyasenthil, Lee, Choi (2019): {}, {}, centre plant of Eq. (5), disturbance {} at {} s, fault at {} s",
            mode.label(),
            case.label(),
            cfg.disturbance_amplitude,
            cfg.disturbance_time,
            cfg.fault_time
        )),
        spec,
        ordering_given: true,
        experiment: Experiment {
            start: 0.0,
            stop: cfg.stop_time,
            step: paper::DEFAULT_STEP,
            step_schedule: Vec::new(),
            variable_step: false,
            output_interval: Some(1e-3),
            tolerance: None,
        },
        record,
        output_file: None,
        sweep: Vec::new(),
        monte_carlo: None,
        unpacked: Vec::new(),
    })
}

/// `harness export-ssp`: the scenario file `scenario` (its FMUs looked up in `fmus`
/// if given), else the paper's loop with design `mode` (fault_free, passive,
/// scheduling) and fault case `case` (fixed, varying), FMUs from `fmus` (default
/// `target/fmu`); written to `output`.
pub fn export_command(
    scenario: Option<&Path>,
    fmus: Option<&Path>,
    mode: &str,
    case: &str,
    output: &Path,
) -> Result<SspSummary> {
    let scenario = match scenario {
        Some(path) => {
            let scenario = Scenario::load(path, fmus)?;
            if let Some(mc) = &scenario.monte_carlo {
                eprintln!(
                    "harness: warning: {}: [monte_carlo] ({} run(s), {} drawn start value(s)) and {} [[metric]](s) are not carried into the SSP, which has no place for them: the package runs the system once, with the file's start values",
                    path.display(),
                    mc.runs,
                    mc.vary.len(),
                    mc.metrics.len()
                );
            }
            scenario
        }
        None => {
            let m = Mode::from_name(mode).ok_or_else(|| {
                Error::config(
                    "--mode",
                    format!("unknown design '{mode}' (expected fault_free, passive or scheduling)"),
                )
            })?;
            let c = FaultCase::from_name(case).ok_or_else(|| {
                Error::config(
                    "--case",
                    format!("unknown fault case '{case}' (expected fixed or varying)"),
                )
            })?;
            let dir = fmus.map_or_else(paper::default_fmus_dir, Path::to_path_buf);
            paper_scenario(&dir, m, c)?
        }
    };
    export_ssp(&scenario, output)
}
