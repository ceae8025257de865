//! The paper's studies, the QFT front end and the `harness` command line, over the
//! co-simulation library [`cosim`].
//!
//! - [`paper`]: the paper's Monte Carlo study through the real FMUs;
//! - [`paper_ssp`]: the paper's closed loop as an SSP package;
//! - [`study`]: metrics, Table 1, figures and the report of that study;
//! - [`detect_study`]: the detection study;
//! - [`shards`]: shard folders of both studies and their merge;
//! - [`qft_cmd`]: the QFT design front end;
//! - [`bench`]: co-simulation speed figures;
//! - [`cli`]: the `harness` command line, one module per command.

pub mod bench;
pub mod cli;
pub mod detect_study;
mod files;
pub mod interrupt;
pub mod paper;
pub mod paper_ssp;
mod plot;
pub mod progress;
pub mod qft_cmd;
pub mod shards;
mod stats;
pub mod study;
