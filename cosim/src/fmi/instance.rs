//! An instance of any FMI version: one type for the master, which calls the
//! version's instance core through a `match` the branch predictor resolves once.

pub use super::core::FmuState;
use super::core::{Core, Logged};
use super::v2::V2;
use super::v3::V3;
use super::{Binary, Fmu, InstanceOptions, StepOutcome};
use crate::error::{FmuLog, Result};

/// Where an instance is in the Co-Simulation state machine (the same states in
/// FMI 2.0 and FMI 3.0 for an importer that uses no event mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// After instantiation (or reset).
    Instantiated,
    /// Between entering and exiting initialization mode.
    Initialization,
    /// After initialization: stepping.
    Stepping,
    /// After terminate.
    Terminated,
    /// After an `Error` status: only freeing is allowed.
    Error,
    /// After a `Fatal` status: nothing may be called, not even free.
    Fatal,
}

/// One instance of an FMU, FMI 2.0 or FMI 3.0 Co-Simulation.
pub struct Instance {
    core: Versioned,
    /// Whether the data calls go through [`Logged`]: tested before the version
    /// is, so that an instance that does not log runs exactly the plain calls.
    logged: bool,
}

/// The instance core of the FMU's version.
enum Versioned {
    V2(Core<V2>),
    V3(Core<V3>),
}

/// Calls the same method on whichever version the instance's core is.
macro_rules! each {
    ($self:ident, $i:ident => $e:expr) => {
        match &mut $self.core {
            Versioned::V2($i) => $e,
            Versioned::V3($i) => $e,
        }
    };
    (ref $self:ident, $i:ident => $e:expr) => {
        match &$self.core {
            Versioned::V2($i) => $e,
            Versioned::V3($i) => $e,
        }
    };
}

/// Makes data calls on whichever version the instance's core is, through
/// [`Logged`] when it logs its calls.
macro_rules! each_data {
    ($self:ident, $i:ident => $e:expr) => {
        if $self.logged {
            match &mut $self.core {
                Versioned::V2(core) => {
                    let $i = &mut Logged(core);
                    $e
                }
                Versioned::V3(core) => {
                    let $i = &mut Logged(core);
                    $e
                }
            }
        } else {
            each!($self, $i => $e)
        }
    };
}

impl Instance {
    /// Creates an instance of `fmu`, whose binary's table is `binary`.
    pub(crate) fn new(
        fmu: &Fmu,
        binary: &Binary,
        name: &str,
        options: InstanceOptions,
    ) -> Result<Instance> {
        let core = match binary {
            Binary::V2(api) => Versioned::V2(Core::<V2>::new(fmu, api, name, options)?),
            Binary::V3(api) => Versioned::V3(Core::<V3>::new(fmu, api, name, options)?),
        };
        Ok(Instance {
            core,
            logged: options.log_calls,
        })
    }
}

impl Instance {
    /// The instance name given at instantiation.
    pub fn name(&self) -> &str {
        each!(ref self, i => i.name())
    }

    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &Fmu {
        each!(ref self, i => i.fmu())
    }

    /// Where it is in the state machine.
    pub fn state(&self) -> State {
        each!(ref self, i => i.state())
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        each!(ref self, i => i.time())
    }

    /// Takes the log messages collected so far.
    pub fn take_log(&self) -> FmuLog {
        each!(ref self, i => i.take_log())
    }

    /// Turns the FMU's debug logging on or off for the given categories (all when empty).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        each!(self, i => i.set_debug_logging(on, categories))
    }

    /// The experiment's tolerance, start and stop (FMI 2.0: `fmi2SetupExperiment`;
    /// FMI 3.0: passed on to `fmi3EnterInitializationMode`); the instance's time
    /// becomes `start_time`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        each!(self, i => i.setup_experiment(tolerance, start_time, stop_time))
    }

    /// Enters initialization mode.
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        each!(self, i => i.enter_initialization_mode())
    }

    /// Exits initialization mode: the instance is ready to step.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        each!(self, i => i.exit_initialization_mode())
    }

    /// Terminates the instance.
    pub fn terminate(&mut self) -> Result<()> {
        each!(self, i => i.terminate())
    }

    /// Back to the state after instantiation.
    pub fn reset(&mut self) -> Result<()> {
        each!(self, i => i.reset())
    }

    /// Sets Real (FMI 3.0: Float64) values.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        each_data!(self, i => i.set_real(vrs, values))
    }

    /// Reads Real (FMI 3.0: Float64) values.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        each_data!(self, i => i.get_real(vrs, values))
    }

    /// Sets Integer and Enumeration values (FMI 3.0: Int32, Enumeration as Int64).
    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        each_data!(self, i => i.set_integer(vrs, values))
    }

    /// Reads Integer and Enumeration values.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        each_data!(self, i => i.get_integer(vrs, values))
    }

    /// Sets Boolean values (0 or 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        each_data!(self, i => i.set_boolean(vrs, values))
    }

    /// Reads Boolean values (0 or 1).
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        each_data!(self, i => i.get_boolean(vrs, values))
    }

    /// Sets String values.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        each!(self, i => i.set_string(vrs, values))
    }

    /// Reads String values (copies of the FMU's strings).
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        each!(self, i => i.get_string(vrs))
    }

    /// Can this instance save and restore its state?
    pub fn can_get_and_set_state(&self) -> bool {
        each!(ref self, i => i.can_get_and_set_state())
    }

    /// Can this instance also serialize its states to bytes?
    pub fn can_serialize_state(&self) -> bool {
        each!(ref self, i => i.can_serialize_state())
    }

    /// A snapshot to return to with [`Instance::set_fmu_state`].
    pub fn get_fmu_state(&mut self) -> Result<FmuState> {
        each!(self, i => i.get_fmu_state())
    }

    /// Returns to a snapshot this instance took (or deserialized).
    pub fn set_fmu_state(&mut self, snapshot: &FmuState) -> Result<()> {
        each!(self, i => i.set_fmu_state(snapshot))
    }

    /// Frees a snapshot this instance took (or deserialized).
    pub fn free_fmu_state(&mut self, snapshot: FmuState) -> Result<()> {
        each!(self, i => i.free_fmu_state(snapshot))
    }

    /// The bytes of a snapshot this instance took, which an instance of the same
    /// FMU turns back into a snapshot with [`Instance::deserialize_fmu_state`].
    pub fn serialize_fmu_state(&mut self, snapshot: &FmuState) -> Result<Vec<u8>> {
        each!(self, i => i.serialize_fmu_state(snapshot))
    }

    /// A snapshot of this instance made from the bytes of
    /// [`Instance::serialize_fmu_state`]; it carries the instance's current time
    /// and state, which the bytes do not tell.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState> {
        each!(self, i => i.deserialize_fmu_state(bytes))
    }

    /// Advances from the current communication point by `step`.
    #[inline]
    pub fn do_step(&mut self, step: f64) -> Result<StepOutcome> {
        each!(self, i => i.do_step(step))
    }

    /// Like [`Instance::do_step`] but with the communication point given, so a
    /// master can keep time as `start + k * step` without accumulating rounding.
    #[inline]
    pub fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        each_data!(self, i => i.do_step_at(time, step))
    }
}

/// The data calls of a macro step, which every version's instance makes alike.
pub(crate) trait DataCalls {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()>;
    fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome>;
}

/// A sequence of data calls on one instance, written once for every version.
pub(crate) trait Exchange {
    type Output;
    fn run<I: DataCalls>(self, instance: &mut I) -> Self::Output;
}

impl Instance {
    /// Runs `exchange` on the version's own instance: one version dispatch for
    /// all of its calls, each of which then compiles to the direct call.
    #[inline(always)]
    pub(crate) fn exchange<E: Exchange>(&mut self, exchange: E) -> E::Output {
        each_data!(self, i => exchange.run(i))
    }
}
