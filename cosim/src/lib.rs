//! Import FMI Co-Simulation FMUs and run them coupled: the importer, a
//! co-simulation master, experiments with CSV output, scenario files, SSP
//! packages and a batch runner for many runs.
//!
//! - [`fmi`]: open an FMU (`.fmu` or folder), check its description, load its
//!   binary once and create instances; one instance core for every FMI
//!   version over a small module per version ([`fmi::v2`] for FMI 2.0,
//!   [`fmi::v3`] for FMI 3.0: names, signatures, function table);
//! - [`master`]: a system of instances coupled output -> input, its connection
//!   plan and macro step (Gauss-Seidel or Jacobi), and warm systems that restore
//!   instances from a snapshot between runs;
//! - [`experiment`]: the time grid of a run, stepping a system over it, and CSV
//!   recording;
//! - [`scenario`]: TOML scenario files (instances, start values, connections,
//!   experiment, recorded variables, sweeps) and their runs;
//! - [`ssp`]: SSP 1.0 packages, written from a scenario and read back;
//! - [`batch`]: many independent jobs in parallel, in job order, with timeouts,
//!   progress, cancellation and failure isolation;
//! - [`shards`]: shard folders of a study and the check that a set of them is
//!   one whole study;
//! - [`error`]: the one error type; every message names the file or instance
//!   and the problem.
//!
//! Two FMUs coupled through their variables of the same name (the `couple`
//! example does this from the command line):
//!
//! ```no_run
//! use cosim::experiment::{simulate_to, Experiment};
//! use cosim::fmi::Fmu;
//! use cosim::master::{InstanceSpec, Ordering, SystemSpec};
//!
//! # fn main() -> cosim::Result<()> {
//! let instance = |name: &str, path: &str| -> cosim::Result<InstanceSpec> {
//!     let fmu = Fmu::open(path)?;
//!     Ok(InstanceSpec { name: name.to_owned(), fmu, start_values: Vec::new() })
//! };
//! let spec = SystemSpec {
//!     context: "example".to_owned(),
//!     instances: vec![
//!         instance("plant", "target/fmu/PiezoBeam.fmu")?,
//!         instance("controller", "target/fmu/SchedulingQFT.fmu")?,
//!     ],
//!     connections: vec![
//!         ("plant.ym".to_owned(), "controller.ym".to_owned()),
//!         ("controller.u".to_owned(), "plant.u".to_owned()),
//!     ],
//!     probes: vec!["plant.y".to_owned()],
//!     ordering: Ordering::Jacobi,
//!     options: Default::default(),
//! };
//! let record = ["plant.y".to_owned()];
//! simulate_to(&spec, &Experiment::default(), &record, Some(std::io::stdout()))?;
//! # Ok(())
//! # }
//! ```
#![warn(missing_docs)]

pub mod batch;
pub mod error;
pub mod experiment;
pub mod fmi;
pub mod master;
pub mod scenario;
pub mod shards;
pub mod ssp;

pub use error::{Error, Result};

/// The former name of [`experiment`], for code that still imports it.
#[doc(hidden)]
pub mod run {
    pub use crate::experiment::*;
}
