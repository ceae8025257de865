//! One FMU instance: the FMI 2.0 Co-Simulation and Model Exchange state
//! machine around a [`Model`].
//!
//! Everything here is safe Rust; `abi.rs` turns C arguments into calls on
//! [`Instance`] and statuses back into C.

use std::collections::HashSet;
use std::ffi::{CStr, CString};
use std::fmt;
use std::path::PathBuf;

use crate::model::{Causality, Context, Kind, LogCategory, Model, Values, Var, Variability};

mod model_exchange;
mod states;
mod step;
mod values;

pub use states::Snapshot;

/// FMI 2.0 status codes, in the order of `fmi2Status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// What [`Instance::read_into`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Read {
    /// Every value read.
    Done,
    /// An output asked for must be computed first.
    Due,
    /// A check failed: the call is left to [`Instance::get`].
    Declined,
}

/// The states of the FMI 2.0 Co-Simulation and Model Exchange state machines
/// that a synchronous FMU can be in (`stepInProgress`/`stepCanceled` never
/// arise: `fmi2DoStep` returns only once the step is done). A Co-Simulation
/// instance steps in `StepComplete`, a Model Exchange one in `EventMode` and
/// `ContinuousTimeMode`, so the one table below also keeps each interface's
/// functions to its own instances.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FsmState {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    Terminated = 16,
    Error = 32,
    Fatal = 64,
    EventMode = 128,
    ContinuousTimeMode = 256,
}

/// A set of [`FsmState`]s, as a bit mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub const fn of(states: &[FsmState]) -> Self {
        let mut bits = 0u16;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u16;
            i += 1;
        }
        States(bits)
    }
    pub const fn contains(self, s: FsmState) -> bool {
        self.0 & (s as u16) != 0
    }
}

use FsmState as S;

/// Where each FMI 2.0 function may be called (FMI 2.0 standard, state machines
/// of a Co-Simulation slave, section 4.2.4, and of Model Exchange, section
/// 3.2.3). One table, checked on every call.
pub mod allowed {
    use super::{States, S};
    const AFTER_INIT_START: States = States::of(&[
        S::InitializationMode,
        S::StepComplete,
        S::StepFailed,
        S::EventMode,
        S::ContinuousTimeMode,
        S::Terminated,
        S::Error,
    ]);
    const ALL_BUT_FATAL: States = States::of(&[
        S::Instantiated,
        S::InitializationMode,
        S::StepComplete,
        S::StepFailed,
        S::EventMode,
        S::ContinuousTimeMode,
        S::Terminated,
        S::Error,
    ]);
    /// Model Exchange after initialization, where the model can be evaluated.
    const INITIALIZED_ME: States =
        States::of(&[S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error]);
    pub const SET_DEBUG_LOGGING: States = ALL_BUT_FATAL;
    pub const SETUP_EXPERIMENT: States = States::of(&[S::Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: States = States::of(&[S::Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: States = States::of(&[S::InitializationMode]);
    pub const TERMINATE: States = States::of(&[
        S::StepComplete,
        S::StepFailed,
        S::EventMode,
        S::ContinuousTimeMode,
    ]);
    pub const RESET: States = ALL_BUT_FATAL;
    pub const GET: States = AFTER_INIT_START;
    pub const SET: States = States::of(&[
        S::Instantiated,
        S::InitializationMode,
        S::StepComplete,
        S::EventMode,
        S::ContinuousTimeMode,
    ]);
    pub const FMU_STATE: States = ALL_BUT_FATAL;
    pub const DIRECTIONAL_DERIVATIVE: States = AFTER_INIT_START;
    pub const SET_INPUT_DERIVATIVES: States =
        States::of(&[S::Instantiated, S::InitializationMode, S::StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: States =
        States::of(&[S::StepComplete, S::StepFailed, S::Terminated, S::Error]);
    pub const DO_STEP: States = States::of(&[S::StepComplete]);
    pub const CANCEL_STEP: States = States::of(&[]);
    pub const GET_STATUS: States = States::of(&[S::StepComplete, S::StepFailed, S::Terminated]);
    pub const SET_TIME: States = States::of(&[S::EventMode, S::ContinuousTimeMode]);
    pub const SET_CONTINUOUS_STATES: States = States::of(&[S::ContinuousTimeMode]);
    pub const GET_CONTINUOUS_STATES: States = INITIALIZED_ME;
    pub const GET_DERIVATIVES: States = INITIALIZED_ME;
    pub const GET_EVENT_INDICATORS: States = INITIALIZED_ME;
    pub const GET_NOMINALS: States = States::of(&[
        S::Instantiated,
        S::InitializationMode,
        S::EventMode,
        S::ContinuousTimeMode,
        S::Terminated,
        S::Error,
    ]);
    pub const ENTER_EVENT_MODE: States = States::of(&[S::EventMode, S::ContinuousTimeMode]);
    pub const NEW_DISCRETE_STATES: States = States::of(&[S::EventMode]);
    pub const ENTER_CONTINUOUS_TIME_MODE: States = States::of(&[S::EventMode]);
    pub const COMPLETED_INTEGRATOR_STEP: States = States::of(&[S::ContinuousTimeMode]);
}

/// The importer's logger and environment pointer, opaque to the model.
pub type LogSink = Box<dyn Fn(Status, &str, &str) + Send>;

/// Whether a log category is enabled, per FMI log category name.
#[derive(Clone, Copy, Debug)]
struct Categories {
    events: bool,
    warning: bool,
    error: bool,
    all: bool,
}

/// The log categories this crate declares in every modelDescription.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logEvents",
        "Events: initialization, detections, state changes",
    ),
    (
        "logStatusWarning",
        "Messages of calls returning fmi2Warning",
    ),
    (
        "logStatusError",
        "Messages of calls returning fmi2Error or fmi2Fatal",
    ),
    ("logAll", "Every call"),
];

/// An instance of model `M` behind the C ABI.
pub struct Instance<M: Model> {
    name: String,
    guid: &'static str,
    log_sink: Option<LogSink>,
    categories: Categories,
    state: FsmState,
    model: M,
    values: Values,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// The stop time, or infinity without one: a step checks it with one
    /// comparison.
    stop_limit: f64,
    resource_dir: Option<PathBuf>,
    last_successful_time: f64,
    initialized: bool,
    outputs_stale: bool,
    /// Instantiated for Model Exchange, not Co-Simulation.
    model_exchange: bool,
    /// Addresses of the FMU states this instance handed out and not yet freed.
    live_states: HashSet<usize>,
    /// Per value reference, what the fast getters and setters may do with it
    /// ([`access_of`]): the table checked once here, so that a call checks a
    /// value reference with one load and one bit test.
    access: Box<[u8]>,
}

/// Relative tolerance on `currentCommunicationPoint` against the instance's time.
const TIME_TOLERANCE: f64 = 1e-9;

impl<M: Model> Instance<M> {
    /// `guid` is the GUID (FMI 2.0) or instantiation token (FMI 3.0) that tags
    /// serialized states; `resource_dir` the unpacked `resources/` folder.
    pub fn new(
        name: &str,
        guid: &'static str,
        resource_dir: Option<PathBuf>,
        log_sink: Option<LogSink>,
        logging_on: bool,
    ) -> Self {
        Self::new_for(name, guid, resource_dir, log_sink, logging_on, false)
    }

    /// [`Instance::new`] for Co-Simulation or, with `model_exchange`, Model Exchange.
    pub fn new_for(
        name: &str,
        guid: &'static str,
        resource_dir: Option<PathBuf>,
        log_sink: Option<LogSink>,
        logging_on: bool,
        model_exchange: bool,
    ) -> Self {
        let info = M::info();
        Instance {
            name: name.to_owned(),
            guid,
            log_sink,
            categories: Categories {
                events: logging_on,
                warning: true,
                error: true,
                all: logging_on,
            },
            state: S::Instantiated,
            model: M::new(),
            values: Values::start(info.variables),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            stop_limit: f64::INFINITY,
            resource_dir,
            last_successful_time: 0.0,
            initialized: false,
            outputs_stale: false,
            model_exchange,
            live_states: HashSet::new(),
            access: info.variables.iter().map(access_of).collect(),
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn state(&self) -> FsmState {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn values(&self) -> &Values {
        &self.values
    }

    /// Whether a message of `category` would reach the importer.
    fn logs(&self, category: LogCategory) -> bool {
        let enabled = match category {
            LogCategory::Events => self.categories.events,
            LogCategory::StatusWarning => self.categories.warning,
            LogCategory::StatusError => self.categories.error,
            LogCategory::All => self.categories.all,
        };
        enabled && self.log_sink.is_some()
    }

    /// Sends a message to the importer if its category is enabled.
    pub fn log(&self, status: Status, category: LogCategory, message: &str) {
        if self.logs(category) {
            if let Some(sink) = &self.log_sink {
                sink(status, category_name(category), message);
            }
        }
    }

    /// Logs `function: message` under `logStatusError` and returns
    /// `Status::Error`. Messages are formatted here and only if they are logged:
    /// callers on the hot path pass `format_args!`, so a check that passes costs
    /// no formatting and no allocation, and this code stays out of their way.
    #[cold]
    #[inline(never)]
    pub fn error(&self, function: &str, message: impl fmt::Display) -> Status {
        if self.logs(LogCategory::StatusError) {
            self.log(
                Status::Error,
                LogCategory::StatusError,
                &format!("{function}: {message}"),
            );
        }
        Status::Error
    }

    /// Checks that `function` may be called in the current state.
    #[inline]
    pub fn check_state(&self, function: &str, allowed: States) -> Result<(), Status> {
        if allowed.contains(self.state) {
            Ok(())
        } else {
            Err(self.error(
                function,
                format_args!("not allowed in state {:?}", self.state),
            ))
        }
    }

    /// Puts the instance in the fatal state after a panic; it refuses all calls
    /// but `fmi2FreeInstance` from then on.
    pub fn mark_fatal(&mut self, function: &str, message: &str) {
        self.state = S::Fatal;
        self.log(
            Status::Fatal,
            LogCategory::StatusError,
            &format!("{function}: internal error: {message}; the instance can only be freed"),
        );
    }

    pub fn set_debug_logging(&mut self, function: &str, on: bool, categories: &[&str]) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET_DEBUG_LOGGING) {
            return s;
        }
        if categories.is_empty() {
            self.categories = Categories {
                events: on,
                warning: on,
                error: on,
                all: on,
            };
            return Status::Ok;
        }
        for c in categories {
            match *c {
                "logEvents" => self.categories.events = on,
                "logStatusWarning" => self.categories.warning = on,
                "logStatusError" => self.categories.error = on,
                "logAll" => self.categories.all = on,
                other => {
                    return self.error(function, format_args!("unknown log category \"{other}\""))
                }
            }
        }
        Status::Ok
    }

    /// `fmi2SetupExperiment`, and the experiment part of `fmi3EnterInitializationMode`.
    pub fn setup_experiment(
        &mut self,
        function: &str,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        if let Err(s) = self.check_state(function, allowed::SETUP_EXPERIMENT) {
            return s;
        }
        if !start_time.is_finite() {
            return self.error(
                function,
                format_args!("startTime {start_time} is not finite"),
            );
        }
        if let Some(stop) = stop_time {
            if !stop.is_finite() || stop < start_time {
                return self.error(
                    function,
                    format_args!(
                        "stopTime {stop} is not a finite time after startTime {start_time}"
                    ),
                );
            }
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.stop_limit = stop_time.unwrap_or(f64::INFINITY);
        self.time = start_time;
        self.last_successful_time = start_time;
        Status::Ok
    }

    /// A call that only moves the state machine: `function` allowed in the
    /// current state, then the instance is in `next`.
    pub(super) fn transition(&mut self, function: &str, allowed: States, next: FsmState) -> Status {
        if let Err(s) = self.check_state(function, allowed) {
            return s;
        }
        self.state = next;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self, function: &str) -> Status {
        self.transition(
            function,
            allowed::ENTER_INITIALIZATION_MODE,
            S::InitializationMode,
        )
    }

    pub fn exit_initialization_mode(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::EXIT_INITIALIZATION_MODE) {
            return s;
        }
        match self.run_initialize() {
            Ok(()) => {
                self.state = if self.model_exchange {
                    S::EventMode
                } else {
                    S::StepComplete
                };
                self.initialized = true;
                self.outputs_stale = false;
                self.log(
                    Status::Ok,
                    LogCategory::Events,
                    &format!("initialized at t = {}", self.time),
                );
                Status::Ok
            }
            Err(message) => self.error(function, &message),
        }
    }

    fn run_initialize(&mut self) -> Result<(), String> {
        let log = |category: LogCategory, message: &str| {
            self.log(Status::Ok, category, message);
        };
        let ctx = Context {
            resource_dir: self.resource_dir.clone(),
            start_time: self.start_time,
            stop_time: self.stop_time,
            log: &log,
        };
        let mut model = M::new();
        let mut values = self.values.clone();
        model.initialize(&mut values, &ctx)?;
        if self.model_exchange {
            model.check_model_exchange(&values)?;
        }
        self.model = model;
        self.values = values;
        Ok(())
    }

    pub fn terminate(&mut self, function: &str) -> Status {
        self.transition(function, allowed::TERMINATE, S::Terminated)
    }

    pub fn reset(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::RESET) {
            return s;
        }
        let info = M::info();
        self.model = M::new();
        self.values = Values::start(info.variables);
        self.state = S::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.stop_limit = f64::INFINITY;
        self.last_successful_time = 0.0;
        self.initialized = false;
        self.outputs_stale = false;
        Status::Ok
    }
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        for ptr in self.live_states.drain() {
            // SAFETY: every address in `live_states` is a live `Box<Snapshot<M>>`.
            drop(unsafe { Box::from_raw(ptr as *mut Snapshot<M>) });
        }
    }
}

/// The FMI types a value reference can be read or written as: FMI 2.0's three
/// and FMI 3.0's four, each naming variables in its own version's words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TypeClass {
    Real,
    /// Integer and Enumeration variables (both use `fmi2GetInteger`).
    Integer,
    Boolean,
    /// FMI 3.0 `Float64`: Real variables.
    Float64,
    /// FMI 3.0 `Int32`: Integer variables.
    Int32,
    /// FMI 3.0 `Int64`: Enumeration variables, as FMI 3.0 exchanges them.
    Int64,
    /// FMI 3.0 `Boolean`.
    Boolean3,
}

impl TypeClass {
    const ALL: [TypeClass; 7] = [
        TypeClass::Real,
        TypeClass::Integer,
        TypeClass::Boolean,
        TypeClass::Float64,
        TypeClass::Int32,
        TypeClass::Int64,
        TypeClass::Boolean3,
    ];

    /// This type's bit in [`access_of`]'s flags: a variable read as it.
    #[inline(always)]
    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// Whether a variable of `kind` is read and written as this type.
    #[inline(always)]
    fn accepts(self, kind: &Kind) -> bool {
        match kind {
            Kind::Real { .. } => matches!(self, TypeClass::Real | TypeClass::Float64),
            Kind::Integer { .. } => matches!(self, TypeClass::Integer | TypeClass::Int32),
            Kind::Enumeration { .. } => matches!(self, TypeClass::Integer | TypeClass::Int64),
            Kind::Boolean { .. } => matches!(self, TypeClass::Boolean | TypeClass::Boolean3),
        }
    }

    fn is_fmi3(self) -> bool {
        matches!(
            self,
            TypeClass::Float64 | TypeClass::Int32 | TypeClass::Int64 | TypeClass::Boolean3
        )
    }

    /// The type of a variable of `kind` in the words of this type's FMI version.
    fn name_of(self, kind: &Kind) -> &'static str {
        match (kind, self.is_fmi3()) {
            (Kind::Real { .. }, false) => "Real",
            (Kind::Integer { .. } | Kind::Enumeration { .. }, false) => "Integer",
            (Kind::Boolean { .. }, _) => "Boolean",
            (Kind::Real { .. }, true) => "Float64",
            (Kind::Integer { .. }, true) => "Int32",
            (Kind::Enumeration { .. }, true) => "Int64 (Enumeration)",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            TypeClass::Real => "Real",
            TypeClass::Integer => "Integer",
            TypeClass::Boolean | TypeClass::Boolean3 => "Boolean",
            TypeClass::Float64 => "Float64",
            TypeClass::Int32 => "Int32",
            TypeClass::Int64 => "Int64",
        }
    }
}

/// [`access_of`]'s flag of a Real input: set by the fast setters in every
/// state that allows setting (what `settable` decides for it).
const REAL_INPUT: u8 = 1 << 7;

/// What the fast getters and setters may do with `var`: a [`TypeClass::bit`]
/// for each type it is read as (none for a local variable: the continuous
/// states and derivatives are computed when read), and [`REAL_INPUT`].
fn access_of(var: &Var) -> u8 {
    let mut bits = 0;
    if var.causality != Causality::Local {
        for class in TypeClass::ALL {
            if class.accepts(&var.kind) {
                bits |= class.bit();
            }
        }
    }
    if var.causality == Causality::Input && TypeClass::Real.accepts(&var.kind) {
        bits |= REAL_INPUT;
    }
    bits
}

/// Whether a variable may be set in a machine state (FMI 2.0 CS, 4.2.4).
fn settable(var: &Var, state: FsmState) -> Result<(), &'static str> {
    match (var.causality, var.variability) {
        (Causality::Input, _) => Ok(()),
        (Causality::Parameter, Variability::Tunable) => Ok(()),
        (Causality::Parameter, _) if matches!(state, S::Instantiated | S::InitializationMode) => {
            Ok(())
        }
        (Causality::Parameter, _) => Err("a fixed parameter cannot change after initialization"),
        (Causality::Output, _) => Err("it is an output"),
        (Causality::Local, _) => Err("it is a local variable"),
        (Causality::CalculatedParameter, _) => Err("it is a calculated parameter"),
        (Causality::Independent, _) => Err("it is the independent variable"),
    }
}

/// `x.is_finite()` as one float comparison. Next to other float tests LLVM
/// rewrites `is_finite` into a longer sequence of integer bit tests; these run
/// on every `fmi2DoStep` and `fmi2SetReal`.
#[inline]
fn finite(x: f64) -> bool {
    x.abs() <= f64::MAX
}

/// Range and finiteness checks a value must pass to be stored. Parameters are
/// checked in full by the model at initialization; inputs must be finite here
/// because they enter the next step directly.
#[inline]
fn check_value(var: &Var, v: f64) -> Result<(), ValueFault> {
    match var.kind {
        Kind::Real { .. } if var.causality == Causality::Input && !finite(v) => {
            Err(ValueFault::InputNotFinite)
        }
        Kind::Enumeration { items, .. } if v < 1.0 || v > items.len() as f64 => {
            Err(ValueFault::NotAnItem(items))
        }
        _ => Ok(()),
    }
}

/// Why [`check_value`] refused a value; the message is only built when logged.
#[derive(Clone, Copy, Debug)]
enum ValueFault {
    InputNotFinite,
    NotAnItem(&'static [(&'static str, &'static str)]),
}

impl fmt::Display for ValueFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueFault::InputNotFinite => f.write_str("an input must be finite"),
            ValueFault::NotAnItem(items) => {
                f.write_str("not an item of the enumeration (")?;
                for (i, (name, _)) in items.iter().enumerate() {
                    let sep = if i == 0 { "" } else { ", " };
                    write!(f, "{sep}{} = {name}", i + 1)?;
                }
                f.write_str(")")
            }
        }
    }
}

fn category_name(c: LogCategory) -> &'static str {
    match c {
        LogCategory::Events => LOG_CATEGORIES[0].0,
        LogCategory::StatusWarning => LOG_CATEGORIES[1].0,
        LogCategory::StatusError => LOG_CATEGORIES[2].0,
        LogCategory::All => LOG_CATEGORIES[3].0,
    }
}

/// The local folder of a `file:` resource URI (`file:///a/b`, `file:/a/b`), with
/// percent-escapes decoded.
pub fn resource_dir_from_uri(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))?;
    let mut bytes = Vec::with_capacity(rest.len());
    let raw = rest.as_bytes();
    let mut i = 0;
    while i < raw.len() {
        if raw[i] == b'%' && i + 2 < raw.len() {
            let hex = std::str::from_utf8(&raw[i + 1..i + 3]).ok()?;
            bytes.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            bytes.push(raw[i]);
            i += 1;
        }
    }
    let path = String::from_utf8(bytes).ok()?;
    if path.is_empty() {
        None
    } else {
        Some(PathBuf::from(path))
    }
}

/// A C string from an optional pointer, or `None` for null / invalid UTF-8.
///
/// # Safety
/// `ptr` must be null or point to a NUL-terminated string.
pub unsafe fn c_str<'a>(ptr: *const std::os::raw::c_char) -> Option<&'a str> {
    if ptr.is_null() {
        None
    } else {
        // SAFETY: the caller guarantees a NUL-terminated string.
        unsafe { CStr::from_ptr(ptr) }.to_str().ok()
    }
}

/// A message as a C string, with interior NULs replaced.
pub fn c_message(message: &str) -> CString {
    CString::new(message.replace('\0', " ")).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        assert_eq!(
            resource_dir_from_uri("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(
            resource_dir_from_uri("file:/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_dir_from_uri("http://x"), None);
    }

    #[test]
    fn state_table() {
        assert!(allowed::DO_STEP.contains(S::StepComplete));
        assert!(!allowed::DO_STEP.contains(S::InitializationMode));
        assert!(!allowed::GET.contains(S::Instantiated));
        assert!(!allowed::RESET.contains(S::Fatal));
    }
}
