//! Couples two FMUs, each output feeding the other's input of the same name, runs
//! them over the first one's default experiment and prints every output as CSV
//! (instances `a` and `b`).
//!
//! ```text
//! cargo xtask fmu
//! cargo run -p cosim --example couple -- target/fmu/PiezoBeam.fmu target/fmu/SchedulingQFT.fmu > loop.csv
//! ```

use std::path::Path;

use cosim::experiment::{simulate_to, Experiment, RunSummary};
use cosim::fmi::{Causality, Fmu};
use cosim::master::{InstanceSpec, Ordering, SystemSpec};

/// Couples the FMUs at `paths` as instances `a` and `b`; writes the run to `csv`.
pub fn couple(paths: [&Path; 2], csv: impl std::io::Write) -> cosim::Result<RunSummary> {
    const NAMES: [&str; 2] = ["a", "b"];
    let fmus = [Fmu::open(paths[0])?, Fmu::open(paths[1])?];
    let (mut connections, mut record) = (Vec::new(), Vec::new());
    for (from, to) in [(0, 1), (1, 0)] {
        for out in fmus[from]
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            let output = format!("{}.{}", NAMES[from], out.name);
            if fmus[to]
                .variable(&out.name)
                .is_some_and(|v| v.causality == Causality::Input)
            {
                connections.push((output.clone(), format!("{}.{}", NAMES[to], out.name)));
            }
            record.push(output);
        }
    }
    let instances = NAMES.iter().zip(&fmus).map(|(name, fmu)| InstanceSpec {
        name: (*name).to_owned(),
        fmu: fmu.clone(),
        start_values: Vec::new(),
    });
    let spec = SystemSpec {
        context: "couple".to_owned(),
        instances: instances.collect(),
        connections,
        probes: record.clone(),
        ordering: Ordering::Jacobi,
        options: Default::default(),
    };
    let experiment = Experiment::defaults_of(fmus[0].description());
    simulate_to(&spec, &experiment, &record, Some(csv))
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        eprintln!("usage: couple A.fmu B.fmu > run.csv");
        return std::process::ExitCode::from(2);
    };
    match couple([Path::new(a), Path::new(b)], std::io::stdout().lock()) {
        Ok(summary) => {
            eprintln!("{} steps to t = {} s", summary.steps, summary.end_time);
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("couple: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
