//! Co-simulation master: instances of FMUs coupled output -> input, stepped with a
//! fixed (or scheduled) communication step in Gauss-Seidel or Jacobi order.
//!
//! # The loop, exactly
//!
//! Initialization: every instance is instantiated, `fmi2SetupExperiment(start,
//! stop)` is called, start values are set, then `fmi2EnterInitializationMode` and
//! `fmi2ExitInitializationMode` are called on each in declaration order (inputs
//! keep their start values during initialization). Then the outputs at `start` of
//! all instances are read (one `fmi2GetReal`/`GetInteger`/`GetBoolean` call per
//! instance and type).
//!
//! One macro step from `t` to `t + h`:
//! - **Gauss-Seidel** (default): for each instance in declaration order: set its
//!   connected inputs from the latest values read, `fmi2DoStep(t, h)`, read its
//!   outputs. So an instance declared after another sees that one's outputs at
//!   `t + h`; one declared before sees outputs at `t`. With the plant declared
//!   first: the plant steps with `u(t)`, the controller then steps with `ym(t+h)`.
//! - **Jacobi**: every instance gets its inputs from the outputs at `t`, all step,
//!   then all outputs are read. Each coupling carries one step of delay.
//!
//! The loop resolves every name to value references and buffer slots up front; a
//! step makes no allocation and no name lookup.

mod plan;
mod spec;
mod system;
mod value;
mod warm;

pub use plan::Probe;
pub(crate) use spec::settable;
pub use spec::{split_name, InstanceSpec, Ordering, SystemSpec};
pub use system::System;
pub use value::{apply_values, Value};
pub use warm::WarmSystem;
