//! An instance of any FMI version: one type for the master, which calls the
//! version's own instance through a `match` the branch predictor resolves once.

use std::ffi::CString;

use super::log::LogSink;
use super::{v2, v3, Fmu, StepOutcome};
use crate::error::{Error, FmuLog, Result};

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
pub enum Instance {
    /// An FMI 2.0 instance.
    V2(v2::Instance),
    /// An FMI 3.0 instance.
    V3(v3::Instance),
}

/// A snapshot of an instance; valid for the instance that took it.
#[derive(Debug)]
pub enum FmuState {
    /// `fmi2GetFMUstate`.
    V2(v2::FmuState),
    /// `fmi3GetFMUState`.
    V3(v3::FmuState),
}

/// Calls the same method on whichever version the instance is.
macro_rules! each {
    ($self:ident, $i:ident => $e:expr) => {
        match $self {
            Instance::V2($i) => $e,
            Instance::V3($i) => $e,
        }
    };
}

impl Instance {
    /// The instance name given at instantiation.
    pub fn name(&self) -> &str {
        each!(self, i => i.name())
    }

    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &Fmu {
        each!(self, i => i.fmu())
    }

    /// Where it is in the state machine.
    pub fn state(&self) -> State {
        each!(self, i => i.state())
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        each!(self, i => i.time())
    }

    /// Takes the log messages collected so far.
    pub fn take_log(&self) -> FmuLog {
        each!(self, i => i.take_log())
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
        each!(self, i => i.set_real(vrs, values))
    }

    /// Reads Real (FMI 3.0: Float64) values.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        each!(self, i => i.get_real(vrs, values))
    }

    /// Sets Integer and Enumeration values (FMI 3.0: Int32, Enumeration as Int64).
    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        each!(self, i => i.set_integer(vrs, values))
    }

    /// Reads Integer and Enumeration values.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        each!(self, i => i.get_integer(vrs, values))
    }

    /// Sets Boolean values (0 or 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        each!(self, i => i.set_boolean(vrs, values))
    }

    /// Reads Boolean values (0 or 1).
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        each!(self, i => i.get_boolean(vrs, values))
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
        each!(self, i => i.can_get_and_set_state())
    }

    /// A snapshot to return to with [`Instance::set_fmu_state`].
    pub fn get_fmu_state(&mut self) -> Result<FmuState> {
        match self {
            Instance::V2(i) => i.get_fmu_state().map(FmuState::V2),
            Instance::V3(i) => i.get_fmu_state().map(FmuState::V3),
        }
    }

    /// Returns to a snapshot this instance took.
    pub fn set_fmu_state(&mut self, snapshot: &FmuState) -> Result<()> {
        match (self, snapshot) {
            (Instance::V2(i), FmuState::V2(s)) => i.set_fmu_state(s),
            (Instance::V3(i), FmuState::V3(s)) => i.set_fmu_state(s),
            (i, _) => Err(foreign_snapshot(i.name())),
        }
    }

    /// Frees a snapshot this instance took.
    pub fn free_fmu_state(&mut self, snapshot: FmuState) -> Result<()> {
        match (self, snapshot) {
            (Instance::V2(i), FmuState::V2(s)) => i.free_fmu_state(s),
            (Instance::V3(i), FmuState::V3(s)) => i.free_fmu_state(s),
            (i, _) => Err(foreign_snapshot(i.name())),
        }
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
        each!(self, i => i.do_step_at(time, step))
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

/// Implements [`DataCalls`] with the version's own methods.
macro_rules! data_calls {
    ($version:ident) => {
        impl DataCalls for $version::Instance {
            #[inline(always)]
            fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
                self.set_real(vrs, values)
            }
            #[inline(always)]
            fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
                self.get_real(vrs, values)
            }
            #[inline(always)]
            fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
                self.set_integer(vrs, values)
            }
            #[inline(always)]
            fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
                self.get_integer(vrs, values)
            }
            #[inline(always)]
            fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
                self.set_boolean(vrs, values)
            }
            #[inline(always)]
            fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
                self.get_boolean(vrs, values)
            }
            #[inline(always)]
            fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
                self.do_step_at(time, step)
            }
        }
    };
}

data_calls!(v2);
data_calls!(v3);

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
        match self {
            Instance::V2(i) => exchange.run(i),
            Instance::V3(i) => exchange.run(i),
        }
    }
}

/// An instance's identity for the errors of its calls, the same in every FMI
/// version (which number their statuses alike: OK 0, Warning 1, Discard 2,
/// Error 3, Fatal 4).
pub(crate) struct Caller<'a> {
    pub(crate) fmu: &'a Fmu,
    pub(crate) instance: &'a str,
    pub(crate) sink: &'a LogSink,
}

impl Caller<'_> {
    /// What `status` (not OK) of `function` means for an instance in `state` at
    /// `time`: its next state, and the call's result (a warning passes; anything
    /// else is an error with the FMU's messages).
    #[cold]
    #[inline(never)]
    pub(crate) fn status_error(
        &self,
        status: u32,
        status_name: &'static str,
        function: &'static str,
        state: State,
        time: f64,
    ) -> (State, Result<()>) {
        let state = match status {
            1 => return (state, Ok(())),
            3 => State::Error,
            4 => State::Fatal,
            _ => state,
        };
        let time = matches!(state, State::Stepping | State::Error | State::Fatal).then_some(time);
        let error = Error::Status {
            fmu: self.fmu.label(),
            instance: self.instance.to_owned(),
            function,
            status: status_name,
            time,
            log: self.sink.take(),
        };
        (state, Err(error))
    }

    /// Value references and values of different lengths.
    #[cold]
    pub(crate) fn length_mismatch(
        &self,
        function: &'static str,
        vrs: usize,
        values: usize,
    ) -> Error {
        Error::config(
            format!("instance '{}': {function}", self.instance),
            format!("{vrs} value references but {values} values"),
        )
    }
}

/// Log categories as C strings (a category with a NUL character becomes empty).
pub(crate) fn c_strings(texts: &[&str]) -> Vec<CString> {
    texts
        .iter()
        .map(|c| CString::new(*c).unwrap_or_default())
        .collect()
}

#[cold]
fn foreign_snapshot(instance: &str) -> crate::Error {
    crate::Error::config(
        format!("instance '{instance}'"),
        "the FMU state was taken by an instance of another FMI version",
    )
}
