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

/// A snapshot of an instance for `fmi2GetFMUstate`/`fmi2SetFMUstate`.
#[derive(Clone)]
pub struct Snapshot<M: Model> {
    model: M,
    values: Values,
    time: f64,
    state: FsmState,
    initialized: bool,
    outputs_stale: bool,
}

/// Serialized form of a [`Snapshot`] (postcard), tagged with the GUID so that a
/// state from another model is refused.
#[derive(serde::Serialize, serde::Deserialize)]
struct SerializedSnapshot {
    guid: String,
    values: Vec<f64>,
    time: f64,
    /// An [`FsmState`] (a u16 since Model Exchange: the same bytes as the u8
    /// it was for every Co-Simulation state).
    state: u16,
    initialized: bool,
    model_state: Vec<f64>,
}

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

    pub fn enter_initialization_mode(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::ENTER_INITIALIZATION_MODE) {
            return s;
        }
        self.state = S::InitializationMode;
        Status::Ok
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
        if let Err(s) = self.check_state(function, allowed::TERMINATE) {
            return s;
        }
        self.state = S::Terminated;
        Status::Ok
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

    /// Looks up a variable by value reference and checks its type. Value
    /// references are the table's indices, so this is one bounds check.
    #[inline]
    fn var(&self, function: &str, vr: u32, expected: TypeClass) -> Result<&'static Var, Status> {
        match M::info().variables.get(vr as usize) {
            Some(var) if expected.accepts(&var.kind) => Ok(var),
            found => Err(self.wrong_var(function, vr, found, expected)),
        }
    }

    #[cold]
    #[inline(never)]
    fn wrong_var(
        &self,
        function: &str,
        vr: u32,
        found: Option<&Var>,
        expected: TypeClass,
    ) -> Status {
        match found {
            Some(var) => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"{}\", a {} variable, not {}",
                    var.name,
                    expected.name_of(&var.kind),
                    expected.name()
                ),
            ),
            None => self.error(
                function,
                format_args!(
                    "unknown value reference {vr} for a {} variable",
                    expected.name()
                ),
            ),
        }
    }

    /// A get or set of an FMI 3.0 type no variable of this model has: an error
    /// naming the first value reference and what it is, `Ok` for none.
    #[cold]
    pub fn no_variable_of_type(
        &self,
        function: &str,
        type_name: &str,
        vrs: &[u32],
        time_vr: u32,
    ) -> Status {
        let Some(&vr) = vrs.first() else {
            return Status::Ok;
        };
        match M::info().variables.get(vr as usize) {
            Some(var) => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"{}\", a {} variable, not {type_name}",
                    var.name,
                    TypeClass::Float64.name_of(&var.kind)
                ),
            ),
            None if vr == time_vr => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"time\", a Float64 variable, not {type_name}"
                ),
            ),
            None => self.error(
                function,
                format_args!(
                    "unknown value reference {vr}: the model has no {type_name} variables"
                ),
            ),
        }
    }

    /// Must a read of `vrs` compute the outputs first (the last step deferred
    /// them, or inputs were set since), or is every one of them current
    /// ([`Model::output_is_current`])?
    #[inline(always)]
    pub fn outputs_due(&self, vrs: &[u32]) -> bool {
        self.initialized
            && self.outputs_stale
            && !vrs.iter().all(|&vr| self.model.output_is_current(vr))
    }

    /// Brings the outputs up to date with the inputs, if they are not.
    #[inline]
    pub fn refresh_outputs(&mut self) {
        if self.outputs_stale {
            self.model.update_outputs(&mut self.values, self.time);
            self.outputs_stale = false;
        }
    }

    /// The slots of the continuous states and their derivatives, brought up to
    /// date: they are computed when read, so that a step never pays for them.
    fn refresh_states(&mut self) {
        let pairs = M::CONTINUOUS_STATES;
        let mut x = vec![0.0; pairs.len()];
        let mut dx = vec![0.0; pairs.len()];
        self.model.continuous_states(&mut x);
        self.model.derivatives(&self.values, self.time, &mut dx);
        for (&(state, derivative), (x, dx)) in pairs.iter().zip(x.iter().zip(&dx)) {
            self.values.set(state, *x);
            self.values.set(derivative, *dx);
        }
    }

    /// Whether [`access_of`] gave value reference `vr` every bit of `bits`.
    #[inline(always)]
    fn may(&self, vr: u32, bits: u8) -> bool {
        self.access
            .get(vr as usize)
            .is_some_and(|&a| a & bits == bits)
    }

    /// The common `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean` in one
    /// pass over `vrs`: each value reference checked (of the type asked for, not
    /// a local variable: the continuous states and derivatives are computed when
    /// read) and its slot read in the same iteration, in a state that allows
    /// reading. [`Read::Due`] when an output to read must be computed first
    /// ([`Instance::outputs_due`]): [`Instance::refresh_outputs`], then read
    /// again. [`Read::Declined`] leaves the call to [`Instance::get`], which
    /// checks and reports; what was written to `out` by then it writes again.
    #[inline(always)]
    pub fn read_into<T>(
        &self,
        class: TypeClass,
        vrs: &[u32],
        out: &mut [T],
        convert: impl Fn(f64) -> T,
    ) -> Read {
        // Slots and flags alike long (as they always are), so that a value
        // reference the flags accept needs no second bounds check.
        if !allowed::GET.contains(self.state) || self.values.0.len() != self.access.len() {
            return Read::Declined;
        }
        let due = self.initialized && self.outputs_stale;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            if !self.may(vr, class.bit()) {
                return Read::Declined;
            }
            if due && !self.model.output_is_current(vr) {
                return Read::Due;
            }
            *o = convert(self.values.real(vr));
        }
        Read::Done
    }

    /// The common `fmi2SetReal` in one pass over `vrs`: each value reference a
    /// Real input, each value finite, a state that allows setting (what
    /// `settable` and `check_value` decide for such a variable), each slot
    /// written once its value is checked. True when every one was; otherwise
    /// false, leaving [`Instance::set`] to check and report: it writes the
    /// values before the one refused again, as it would have alone.
    #[inline(always)]
    pub fn set_real_inputs(&mut self, vrs: &[u32], values: &[f64]) -> bool {
        if !allowed::SET.contains(self.state)
            || vrs.len() != values.len()
            || self.values.0.len() != self.access.len()
        {
            return false;
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            if !(self.may(vr, REAL_INPUT) && finite(v)) {
                return false;
            }
            self.values.set(vr, v);
        }
        self.outputs_stale = true;
        true
    }

    /// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`: reads the slots of `vrs`;
    /// `time_vr`, the independent variable FMI 3.0 declares, reads the time.
    #[inline(always)]
    pub fn get(
        &mut self,
        function: &str,
        class: TypeClass,
        vrs: &[u32],
        time_vr: Option<u32>,
        mut write: impl FnMut(usize, f64),
    ) -> Status {
        if let Err(s) = self.check_state(function, allowed::GET) {
            return s;
        }
        if self.outputs_due(vrs) {
            self.refresh_outputs();
        }
        let reads_state = |vr: u32| {
            M::CONTINUOUS_STATES
                .iter()
                .any(|&(x, dx)| vr == x || vr == dx)
        };
        if self.initialized && vrs.iter().any(|&vr| reads_state(vr)) {
            self.refresh_states();
        }
        for (i, &vr) in vrs.iter().enumerate() {
            if time_vr == Some(vr) {
                write(i, self.time);
                continue;
            }
            if let Err(s) = self.var(function, vr, class) {
                return s;
            }
            write(i, self.values.real(vr));
        }
        Status::Ok
    }

    /// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`: writes the slots of `vrs`
    /// after checking that each may be set now and that its value is valid.
    #[inline(always)]
    pub fn set(
        &mut self,
        function: &str,
        class: TypeClass,
        vrs: &[u32],
        value: impl Fn(usize) -> f64,
    ) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET) {
            return s;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let var = match self.var(function, vr, class) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(why) = settable(var, self.state) {
                return self.error(function, format_args!("cannot set \"{}\": {why}", var.name));
            }
            let v = value(i);
            if let Err(why) = check_value(var, v) {
                return self.error(function, format_args!("\"{}\" = {v}: {why}", var.name));
            }
            self.values.set(vr, v);
        }
        self.outputs_stale = true;
        Status::Ok
    }

    /// `fmi2DoStep`, `fmi3DoStep`. Inline in each, inside its panic guard, so
    /// that a step pays for one call's prologue rather than two.
    #[inline(always)]
    pub fn do_step(&mut self, function: &str, current: f64, step: f64) -> Status {
        if let Err(s) = self.check_state(function, allowed::DO_STEP) {
            return s;
        }
        if !(step > 0.0 && finite(step)) {
            return self.error(
                function,
                format_args!("communicationStepSize {step} is not a positive finite number"),
            );
        }
        // The exact comparisons first: the tolerance only matters when they fail.
        if !finite(current)
            || (current != self.time && (current - self.time).abs() > self.time_tolerance(step))
        {
            return self.error(
                function,
                format_args!(
                    "currentCommunicationPoint {current} does not match the FMU's time {}",
                    self.time
                ),
            );
        }
        let end = current + step;
        if end > self.stop_limit {
            if let Some(refused) = self.beyond_stop_time(function, end, step) {
                return refused;
            }
        }
        match self.model.do_step(&mut self.values, current, step) {
            Ok(()) => {
                self.time = end;
                self.last_successful_time = self.time;
                // `do_step` wrote the outputs at the new time from the held inputs,
                // or left them to `update_outputs`.
                self.outputs_stale = M::DEFERS_STEP_OUTPUTS;
                Status::Ok
            }
            Err(message) => {
                self.state = S::Error;
                self.error(function, &message)
            }
        }
    }

    /// How far a step's times may be from the instance's, for a step of `step`.
    #[inline]
    fn time_tolerance(&self, step: f64) -> f64 {
        TIME_TOLERANCE * self.time.abs().max(step).max(1.0)
    }

    /// A step to `end`, past the stop time: refused unless within the
    /// tolerance of it.
    #[cold]
    #[inline(never)]
    fn beyond_stop_time(&self, function: &str, end: f64, step: f64) -> Option<Status> {
        let stop = self.stop_limit;
        (end > stop + self.time_tolerance(step)).then(|| {
            self.error(
                function,
                format_args!("step to {end} goes beyond stopTime {stop}"),
            )
        })
    }

    /// Whether this instance runs under Model Exchange.
    pub fn is_model_exchange(&self) -> bool {
        self.model_exchange
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, function: &str, time: f64) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET_TIME) {
            return s;
        }
        if !finite(time) {
            return self.error(function, format_args!("time {time} is not finite"));
        }
        self.time = time;
        self.outputs_stale = true;
        Status::Ok
    }

    /// Checks that a state vector has the model's length.
    fn check_state_count(&self, function: &str, n: usize) -> Result<(), Status> {
        let expected = M::CONTINUOUS_STATES.len();
        if n == expected {
            Ok(())
        } else {
            Err(self.error(
                function,
                format_args!("nx = {n}, the model has {expected} continuous states"),
            ))
        }
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, function: &str, x: &[f64]) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET_CONTINUOUS_STATES) {
            return s;
        }
        if let Err(s) = self.check_state_count(function, x.len()) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !finite(*v)) {
            return self.error(function, format_args!("x[{i}] = {} is not finite", x[i]));
        }
        self.model.set_continuous_states(x);
        self.outputs_stale = true;
        Status::Ok
    }

    /// `fmi2GetContinuousStates`.
    pub fn continuous_states(&self, function: &str, x: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_CONTINUOUS_STATES)
            .and_then(|()| self.check_state_count(function, x.len()))
        {
            return s;
        }
        self.model.continuous_states(x);
        Status::Ok
    }

    /// `fmi2GetDerivatives`: at the instance's time, states and inputs.
    pub fn derivatives(&self, function: &str, dx: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_DERIVATIVES)
            .and_then(|()| self.check_state_count(function, dx.len()))
        {
            return s;
        }
        self.model.derivatives(&self.values, self.time, dx);
        Status::Ok
    }

    /// `fmi2GetNominalsOfContinuousStates`: 1, the states being of the order
    /// of the outputs.
    pub fn nominals(&self, function: &str, nominals: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_NOMINALS)
            .and_then(|()| self.check_state_count(function, nominals.len()))
        {
            return s;
        }
        nominals.fill(1.0);
        Status::Ok
    }

    /// `fmi2GetEventIndicators`: the models have none (their events are time
    /// events).
    pub fn event_indicators(&self, function: &str, n: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::GET_EVENT_INDICATORS) {
            return s;
        }
        if n == 0 {
            Status::Ok
        } else {
            self.error(
                function,
                format_args!("ni = {n}, the model has no event indicators"),
            )
        }
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::ENTER_EVENT_MODE) {
            return s;
        }
        self.state = S::EventMode;
        Status::Ok
    }

    /// `fmi2NewDiscreteStates`: nothing to iterate (the model's discrete
    /// changes are functions of time); the next time event, if any.
    pub fn new_discrete_states(&mut self, function: &str) -> Result<Option<f64>, Status> {
        self.check_state(function, allowed::NEW_DISCRETE_STATES)?;
        self.outputs_stale = true;
        Ok(self.model.next_time_event(self.time))
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::ENTER_CONTINUOUS_TIME_MODE) {
            return s;
        }
        self.state = S::ContinuousTimeMode;
        Status::Ok
    }

    /// `fmi2CompletedIntegratorStep`: no step event, no termination.
    pub fn completed_integrator_step(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::COMPLETED_INTEGRATOR_STEP) {
            return s;
        }
        self.last_successful_time = self.time;
        Status::Ok
    }

    pub fn last_successful_time(&self) -> Result<f64, Status> {
        self.check_state("fmi2GetRealStatus", allowed::GET_STATUS)?;
        Ok(self.last_successful_time)
    }

    pub fn do_step_status(&self) -> Result<Status, Status> {
        self.check_state("fmi2GetStatus", allowed::GET_STATUS)?;
        Ok(match self.state {
            S::StepComplete | S::Terminated => Status::Ok,
            _ => Status::Error,
        })
    }

    pub fn terminated_status(&self) -> Result<bool, Status> {
        self.check_state("fmi2GetBooleanStatus", allowed::GET_STATUS)?;
        Ok(self.state == S::Terminated)
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            values: self.values.clone(),
            time: self.time,
            state: self.state,
            initialized: self.initialized,
            outputs_stale: self.outputs_stale,
        }
    }

    /// `fmi2GetFMUstate`: a new state, or `existing` overwritten.
    pub fn get_fmu_state(&mut self, function: &str, existing: usize) -> Result<usize, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        let snap = self.snapshot();
        if existing == 0 {
            Ok(self.register(snap))
        } else if self.live_states.contains(&existing) {
            // SAFETY: `existing` is a live state this instance allocated with
            // `register` and has not freed.
            unsafe { *(existing as *mut Snapshot<M>) = snap };
            Ok(existing)
        } else {
            Err(self.error(
                function,
                "the FMUstate passed in was not created by this instance",
            ))
        }
    }

    fn register(&mut self, snap: Snapshot<M>) -> usize {
        let ptr = Box::into_raw(Box::new(snap)) as usize;
        self.live_states.insert(ptr);
        ptr
    }

    fn live_state(&self, function: &str, ptr: usize) -> Result<&Snapshot<M>, Status> {
        if ptr != 0 && self.live_states.contains(&ptr) {
            // SAFETY: as in `get_fmu_state`.
            Ok(unsafe { &*(ptr as *const Snapshot<M>) })
        } else {
            Err(self.error(
                function,
                "the FMUstate is null, freed, or was not created by this instance",
            ))
        }
    }

    pub fn set_fmu_state(&mut self, function: &str, ptr: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::FMU_STATE) {
            return s;
        }
        let snap = match self.live_state(function, ptr) {
            Ok(s) => s.clone(),
            Err(s) => return s,
        };
        self.model = snap.model;
        self.values = snap.values;
        self.time = snap.time;
        self.state = snap.state;
        self.initialized = snap.initialized;
        self.outputs_stale = snap.outputs_stale;
        Status::Ok
    }

    pub fn free_fmu_state(&mut self, function: &str, ptr: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::FMU_STATE) {
            return s;
        }
        if ptr == 0 {
            return Status::Ok;
        }
        if !self.live_states.remove(&ptr) {
            return self.error(
                function,
                "the FMUstate was freed already or not created by this instance",
            );
        }
        // SAFETY: `ptr` came from `Box::into_raw` in `register` and was live.
        drop(unsafe { Box::from_raw(ptr as *mut Snapshot<M>) });
        Status::Ok
    }

    pub fn serialize_fmu_state(&self, function: &str, ptr: usize) -> Result<Vec<u8>, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        let snap = self.live_state(function, ptr)?;
        let ser = SerializedSnapshot {
            guid: self.guid.to_owned(),
            values: snap.values.0.clone(),
            time: snap.time,
            state: snap.state as u16,
            initialized: snap.initialized,
            model_state: snap.model.save_state(),
        };
        postcard::to_stdvec(&ser).map_err(|e| self.error(function, e))
    }

    pub fn deserialize_fmu_state(
        &mut self,
        function: &str,
        bytes: &[u8],
        existing: usize,
    ) -> Result<usize, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        if existing != 0 && !self.live_states.contains(&existing) {
            return Err(self.error(
                function,
                "the FMUstate passed in was not created by this instance",
            ));
        }
        let ser: SerializedSnapshot = postcard::from_bytes(bytes)
            .map_err(|e| self.error(function, format_args!("not a serialized FMU state: {e}")))?;
        if ser.guid != self.guid {
            return Err(self.error(
                function,
                format_args!("the state belongs to GUID {}, not {}", ser.guid, self.guid),
            ));
        }
        let n = M::info().variables.len();
        if ser.values.len() != n {
            return Err(self.error(
                function,
                format_args!("the state has {} values, the model {n}", ser.values.len()),
            ));
        }
        let interface_states: &[FsmState] = if self.model_exchange {
            &[S::EventMode, S::ContinuousTimeMode]
        } else {
            &[S::StepComplete, S::StepFailed]
        };
        let state = [
            S::Instantiated,
            S::InitializationMode,
            S::Terminated,
            S::Error,
        ]
        .iter()
        .chain(interface_states)
        .copied()
        .find(|s| *s as u16 == ser.state)
        .ok_or_else(|| {
            self.error(
                function,
                format_args!("invalid machine state {} for this interface", ser.state),
            )
        })?;
        if !ser.time.is_finite() {
            return Err(self.error(function, "the state's time is not finite"));
        }
        // The same checks as fmi2SetReal & co.: a model may rely on its inputs
        // being finite whichever way they arrived.
        for (var, &v) in M::info().variables.iter().zip(&ser.values) {
            if let Err(why) = check_value(var, v) {
                return Err(self.error(
                    function,
                    format_args!("\"{}\" = {v} in the state: {why}", var.name),
                ));
            }
        }
        let values = Values(ser.values);
        let mut model = M::new();
        if ser.initialized {
            let log = |category: LogCategory, message: &str| {
                self.log(Status::Ok, category, message);
            };
            let ctx = Context {
                resource_dir: self.resource_dir.clone(),
                start_time: self.start_time,
                stop_time: self.stop_time,
                log: &log,
            };
            let mut scratch = values.clone();
            model
                .initialize(&mut scratch, &ctx)
                .map_err(|e| self.error(function, &e))?;
            model
                .restore_state(&ser.model_state)
                .map_err(|e| self.error(function, &e))?;
        }
        let snap = Snapshot {
            model,
            values,
            time: ser.time,
            state,
            initialized: ser.initialized,
            outputs_stale: false,
        };
        if existing != 0 {
            // SAFETY: checked live above.
            unsafe { *(existing as *mut Snapshot<M>) = snap };
            Ok(existing)
        } else {
            Ok(self.register(snap))
        }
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
