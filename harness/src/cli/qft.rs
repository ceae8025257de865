//! `harness qft design|validate|bounds|switching|shape|all`: the QFT front end.

use std::path::PathBuf;

use super::{print_json, Failure, Outcome};

/// Exit status of `qft validate` when a check fails.
pub const VALIDATION_FAILED: u8 = 2;
use crate::qft_cmd::{self, QftOptions, Task};

/// The `qft` subcommands.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum QftCommand {
    /// Fixed-structure gain design: smallest gains, feasible gain ranges per frequency.
    Design(QftArgs),
    /// Closed-loop validation on the design frequencies and a dense grid (chksiso).
    ///
    /// Exit status: 0 when every check passes, 2 when a check prints [FAIL] or a closed
    /// loop is unstable (the results are written all the same), 1 on an error.
    Validate(QftArgs),
    /// Templates and bounds with the nominal loop on the Nichols chart (Figs. 3, 4).
    Bounds(QftArgs),
    /// The switching stability condition, Eq. (4) (Fig. 6).
    Switching(QftArgs),
    /// Automatic loop shaping of the faulty-case controller on the dense grid.
    Shape(QftArgs),
    /// Everything above, with every figure.
    All(QftArgs),
}

/// Options shared by the `qft` subcommands.
#[derive(clap::Args, Debug, Clone)]
pub struct QftArgs {
    /// Problem file (TOML); default: the paper's problem.
    #[arg(long, value_name = "FILE")]
    pub problem: Option<PathBuf>,
    /// Directory for the JSON results and the figures.
    #[arg(long, value_name = "DIR", default_value = "out/qft")]
    pub out: PathBuf,
    /// Skip drawing figures (JSON and text only).
    #[arg(long)]
    pub no_figures: bool,
}

impl QftCommand {
    /// What the subcommand computes and where.
    pub fn task(&self) -> (Task, QftOptions) {
        let (task, a) = match self {
            QftCommand::Design(a) => (Task::Design, a),
            QftCommand::Validate(a) => (Task::Validate, a),
            QftCommand::Bounds(a) => (Task::Bounds, a),
            QftCommand::Switching(a) => (Task::Switching, a),
            QftCommand::Shape(a) => (Task::Shape, a),
            QftCommand::All(a) => (Task::All, a),
        };
        let options = QftOptions {
            problem: a.problem.clone(),
            out: a.out.clone(),
            figures: !a.no_figures,
        };
        (task, options)
    }
}

/// Runs a subcommand and prints its text (or, with `json`, its JSON) on stdout.
pub(super) fn execute(cmd: &QftCommand, json: bool) -> Outcome {
    let (task, options) = cmd.task();
    let out = qft_cmd::run(task, &options).map_err(Failure::new)?;
    if json {
        print_json(&out.json)?;
    } else {
        print!("{}", out.text);
        for f in &out.files {
            println!("wrote {}", f.display());
        }
    }
    // `all` validates too: a failed check is the same exit code as `validate`'s.
    if matches!(task, Task::Validate | Task::All) && !out.failed_cases.is_empty() {
        return Err(Failure {
            message: format!("validation failed for case {}", out.failed_cases.join(", ")),
            code: VALIDATION_FAILED,
        });
    }
    Ok(())
}
