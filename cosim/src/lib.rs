//! FMI 2.0 Co-Simulation importer and co-simulation master.
//!
//! - [`fmi`]: open an FMU (`.fmu` or folder), check it, load its binary once and
//!   create instances;
//! - [`master`]: couple instances output -> input and step them (Gauss-Seidel or
//!   Jacobi);
//! - [`run`]: experiments (time grid, output interval) and CSV recording;
//! - [`scenario`]: TOML scenario files;
//! - [`ssp`]: SSP 1.0 packages, written and read.

pub mod batch;
pub mod error;
pub mod experiment;
pub mod fmi;
pub mod master;
pub mod scenario;
pub mod ssp;
mod xml_compat;

pub use error::{Error, Result};

/// The former name of [`experiment`], for code that still imports it.
#[doc(hidden)]
pub mod run {
    pub use crate::experiment::*;
}
