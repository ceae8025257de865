//! The `harness` command line: the clap interface, one module per subcommand, and
//! the dispatch from a parsed command to its module.

mod bench;
mod detect_study;
mod export_ssp;
mod info;
mod merge;
mod monte_carlo;
mod qft;
mod reproduce;
mod run;
mod simulate;
mod study_worker;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cosim::error::Error;

pub use bench::BenchArgs;
pub use detect_study::DetectStudyArgs;
pub use export_ssp::ExportSspArgs;
pub use info::InfoArgs;
pub use merge::MergeArgs;
pub use qft::{QftArgs, QftCommand};
pub use reproduce::ReproduceArgs;
pub use run::RunArgs;
pub use simulate::SimulateArgs;
pub use study_worker::StudyWorkerArgs;

#[derive(Parser, Debug)]
#[command(
    name = "harness",
    version,
    about = "FMI 2.0 and 3.0 Co-Simulation harness: simulate FMUs, run scenarios, reproduce the paper's study"
)]
pub struct Cli {
    /// Print figures as JSON on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one FMI 2.0 or 3.0 Co-Simulation FMU alone (options as fmusim's).
    Simulate(SimulateArgs),
    /// Run a scenario file (TOML) or an SSP package (.ssp); a Monte Carlo
    /// scenario, or a shard of it.
    Run(RunArgs),
    /// Combine the shard folders of a Monte Carlo scenario, `harness reproduce` or
    /// `harness detect-study` into the outputs of one unsharded run.
    Merge(MergeArgs),
    /// Run the paper's Monte Carlo study and write the report.
    Reproduce(ReproduceArgs),
    /// Co-simulation speed figures through the real FMU binaries.
    Bench(BenchArgs),
    /// Show an FMU's description and variables.
    Info(InfoArgs),
    /// Write the closed loop (or a scenario) as an SSP 1.0 package.
    ExportSsp(ExportSspArgs),
    /// Fault-detection quality of the scheduling controller (Monte Carlo).
    DetectStudy(DetectStudyArgs),
    /// QFT design, bounds, validation and switching condition (Figures 3-6).
    Qft {
        #[command(subcommand)]
        cmd: QftCommand,
    },
    /// The worker process of `harness run --isolate`.
    #[command(hide = true)]
    StudyWorker(StudyWorkerArgs),
}

/// Failure of a command: what to print and the exit code.
struct Failure {
    message: String,
    code: u8,
}

impl Failure {
    /// A failure with exit code 1.
    fn new(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 1,
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        let code = if matches!(e, Error::Interrupted) {
            130
        } else {
            1
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

/// What every command returns.
type Outcome = std::result::Result<(), Failure>;

/// `NAME=VALUE` items of option `flag`, each checked against `fmu`'s variables
/// and parsed for the variable's type.
fn parse_assignments(
    fmu: &cosim::fmi::Fmu,
    given: &[String],
    flag: &str,
) -> cosim::error::Result<Vec<(String, cosim::master::Value)>> {
    let mut values = Vec::new();
    for item in given {
        let Some((name, text)) = item.split_once('=') else {
            return Err(Error::config(
                flag,
                format!("'{item}' is not of the form name=value"),
            ));
        };
        let var = fmu.lookup(name.trim(), flag)?;
        let value = cosim::master::Value::parse(var, text).map_err(|m| Error::Variable {
            context: format!("{flag} {item}"),
            message: m,
        })?;
        values.push((var.name.clone(), value));
    }
    Ok(values)
}

fn print_json(value: &impl serde::Serialize) -> Outcome {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Failure::new(format!("cannot write JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    // Die quietly on a closed pipe (`harness info X.fmu | head`) like other
    // command-line tools, rather than failing a print.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("harness: error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn dispatch(cli: &Cli) -> Outcome {
    match &cli.command {
        Command::Simulate(a) => simulate::execute(a, cli.json),
        Command::Run(a) => run::execute(a, cli.json),
        Command::Merge(a) => merge::execute(a, cli.json),
        Command::Reproduce(a) => reproduce::execute(a, cli.json),
        Command::Bench(a) => bench::execute(a, cli.json),
        Command::Info(a) => info::execute(a, cli.json),
        Command::ExportSsp(a) => export_ssp::execute(a, cli.json),
        Command::DetectStudy(a) => detect_study::execute(a, cli.json),
        Command::Qft { cmd } => qft::execute(cmd, cli.json),
        Command::StudyWorker(a) => study_worker::execute(a),
    }
}
