//! FMI 2.0 Co-Simulation importer, co-simulation master, scenarios and the paper's
//! studies.
//!
//! - [`fmi`]: open an FMU (`.fmu` or folder), check it, load its binary once and
//!   create instances;
//! - [`master`]: couple instances output -> input and step them (Gauss-Seidel or
//!   Jacobi);
//! - [`run`]: experiments (time grid, output interval) and CSV recording;
//! - [`scenario`]: TOML scenario files;
//! - [`paper`]: the paper's Monte Carlo study through the real FMUs;
//! - [`study`]: metrics, Table 1, figures and the report of that study;
//! - [`bench`]: co-simulation speed figures;
//! - [`cli`]: the `harness` command line.

pub mod bench;
pub mod cli;
pub mod detect_study;
pub mod error;
pub mod fmi;
pub mod master;
pub mod paper;
pub mod qft_cmd;
pub mod run;
pub mod scenario;
pub mod ssp;
pub mod study;

pub use error::{Error, Result};
