//! FMI 2.0 and FMI 3.0 C ABI over a model trait: Co-Simulation, and Model
//! Exchange for a model that declares continuous states.
//!
//! A model crate declares its variables with [`variables!`], implements [`Model`]
//! and invokes [`export_fmu!`] once; this crate is the only place with `extern "C"`.
//! The instance state machine, argument checks, logging and FMU-state handling live
//! here once for every model. The `testing` feature adds `testing`, an in-process
//! driver of the C ABI for a model's tests (enable it in `[dev-dependencies]`).

pub mod abi;
pub mod abi3;
pub mod description;
mod export;
mod export3;
pub mod instance;
pub mod model;
mod table;
#[cfg(feature = "testing")]
pub mod testing;

pub use description::{fmi3_model_description_xml, guid, instantiation_token, model_description};
pub use fmi_sys::fmi2 as sys;
pub use fmi_sys::fmi3 as sys3;
pub use instance::{FsmState, Instance, Status};
pub use model::{
    Causality, Context, DefaultExperiment, Kind, LogCategory, Model, ModelInfo, Values, Var,
    Variability,
};
