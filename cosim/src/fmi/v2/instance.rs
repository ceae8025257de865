//! One FMU instance: the FMI 2.0 Co-Simulation calls with status checking.
//!
//! The data calls (`set_real`, `do_step`, `get_real`, ...) are thin: one function
//! pointer call and one comparison on the status; everything else happens on the
//! cold error path, which gathers the FMU's own log messages into the error.
//! With [`InstanceOptions::log_calls`] the data calls go through the logging
//! wrappers of [`super::calls`] instead, chosen here at creation.

use std::ffi::{c_char, c_int, CStr, CString};
use std::fmt::Arguments;
use std::sync::Arc;
use std::time::Duration;

use fmi_sys::fmi2 as sys;

use super::calls::{boolean, CallLog, DataFunctions};
use super::functions::{Functions, F};
use super::log::{callbacks, status_name, LogSink};
use crate::error::{Error, FmuLog, Result};
use crate::fmi::instance::{c_strings, Caller};
use crate::fmi::{Fmu, InstanceOptions, State, StepOutcome};

/// How long an asynchronous `fmi2DoStep` may stay pending before the importer
/// cancels it: a host must not wait without end on an FMU that never finishes.
pub const PENDING_LIMIT: Duration = Duration::from_secs(60);

/// A snapshot of an instance (`fmi2GetFMUstate`), valid for the instance that
/// took it; free it with [`Instance::free_fmu_state`] (or it is freed with the
/// instance).
#[derive(Debug)]
pub struct FmuState {
    pointer: sys::fmi2FMUstate,
    time: f64,
    state: State,
}

// SAFETY: the snapshot is an opaque handle used only through its instance.
unsafe impl Send for FmuState {}

/// One instance of an FMU, with the calls of the FMI 2.0 Co-Simulation interface
/// checked against its status.
pub struct Instance {
    component: sys::fmi2Component,
    /// What the data calls are given: `component`, or the call log wrapping it.
    data_component: sys::fmi2Component,
    set_real_fn: F<sys::fmi2SetRealTYPE>,
    get_real_fn: F<sys::fmi2GetRealTYPE>,
    set_integer_fn: F<sys::fmi2SetIntegerTYPE>,
    get_integer_fn: F<sys::fmi2GetIntegerTYPE>,
    set_boolean_fn: F<sys::fmi2SetBooleanTYPE>,
    get_boolean_fn: F<sys::fmi2GetBooleanTYPE>,
    do_step_fn: F<sys::fmi2DoStepTYPE>,
    state: State,
    time: f64,
    name: String,
    sink: Box<LogSink>,
    /// With [`InstanceOptions::log_calls`]: where the data calls' wrappers find
    /// the FMU's functions; also logs the other calls.
    call_log: Option<Box<CallLog>>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    api: Arc<Functions>,
    /// Last: keeps the binary loaded and the unpacked folder in place.
    fmu: Fmu,
}

// SAFETY: an FMI 2.0 component may be used from any thread as long as calls on it
// are not concurrent; `Instance` is not `Sync` and all calls take `&mut self`.
unsafe impl Send for Instance {}

impl Instance {
    pub(crate) fn new(
        fmu: &Fmu,
        api: &Arc<Functions>,
        name: &str,
        options: InstanceOptions,
    ) -> Result<Instance> {
        let c_name = CString::new(name).map_err(|_| {
            Error::config(
                format!("instance name {name:?}"),
                "contains a NUL character",
            )
        })?;
        let sink = LogSink::new(options.echo_log);
        let callbacks = callbacks(&sink);
        let guid = fmu.guid_c();
        let resources = fmu.resources_uri_c();
        // SAFETY: all strings are NUL-terminated and outlive the call; the
        // callbacks struct lives as long as the instance (the FMU may keep the
        // pointer).
        let component = unsafe {
            (api.instantiate)(
                c_name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                c_int::from(options.debug_logging),
            )
        };
        if options.log_calls {
            eprintln!(
                "[{name}] fmi2Instantiate(instanceName=\"{name}\", fmuType=fmi2CoSimulation, fmuGUID=\"{}\", fmuResourceLocation=\"{}\", functions={:p}, visible=fmi2False, loggingOn={}) -> {component:p}",
                guid.to_string_lossy(),
                resources.to_string_lossy(),
                &*callbacks,
                boolean(c_int::from(options.debug_logging)),
            );
        }
        if component.is_null() {
            return Err(Error::Instantiate {
                fmu: fmu.label(),
                instance: name.to_owned(),
                log: sink.take(),
            });
        }
        let call_log = options.log_calls.then(|| {
            Box::new(CallLog {
                component,
                name: name.to_owned(),
                fmu: DataFunctions::of(api),
            })
        });
        let (data, data_component) = match &call_log {
            Some(log) => (CallLog::wrappers(), log.as_component()),
            None => (DataFunctions::of(api), component),
        };
        Ok(Instance {
            component,
            data_component,
            set_real_fn: data.set_real,
            get_real_fn: data.get_real,
            set_integer_fn: data.set_integer,
            get_integer_fn: data.get_integer,
            set_boolean_fn: data.set_boolean,
            get_boolean_fn: data.get_boolean,
            do_step_fn: data.do_step,
            state: State::Instantiated,
            time: 0.0,
            name: name.to_owned(),
            sink,
            call_log,
            _callbacks: callbacks,
            api: Arc::clone(api),
            fmu: fmu.clone(),
        })
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU it is an instance of.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// Where it is in the state machine.
    pub fn state(&self) -> State {
        self.state
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Takes the log messages collected so far.
    pub fn take_log(&self) -> FmuLog {
        self.sink.take()
    }

    /// Logs a call other than the data calls (those are logged by their wrappers).
    fn log_call(&self, call: Arguments<'_>, status: sys::fmi2Status) {
        if let Some(log) = &self.call_log {
            log.line(call, status);
        }
    }

    #[inline(always)]
    fn check(&mut self, status: sys::fmi2Status, function: &'static str) -> Result<()> {
        if status == sys::fmi2Status_fmi2OK {
            Ok(())
        } else {
            self.status_error(status, function)
        }
    }

    #[cold]
    #[inline(never)]
    fn status_error(&mut self, status: sys::fmi2Status, function: &'static str) -> Result<()> {
        let (state, result) = self.caller().status_error(
            status,
            status_name(status),
            function,
            self.state,
            self.time,
        );
        self.state = state;
        result
    }

    fn caller(&self) -> Caller<'_> {
        Caller {
            fmu: &self.fmu,
            instance: &self.name,
            sink: &self.sink,
        }
    }

    /// `fmi2SetDebugLogging` for the given categories (all when empty).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        let owned = c_strings(categories);
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let f = self.api.set_debug_logging;
        // SAFETY: the pointer array and strings outlive the call.
        let status = unsafe {
            f(
                self.component,
                c_int::from(on),
                pointers.len(),
                pointers.as_ptr(),
            )
        };
        self.log_call(
            format_args!(
                "fmi2SetDebugLogging(loggingOn={}, nCategories={}, categories={categories:?})",
                boolean(c_int::from(on)),
                categories.len()
            ),
            status,
        );
        self.check(status, "fmi2SetDebugLogging")
    }

    /// `fmi2SetupExperiment`; the instance's time becomes `start_time`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        let f = self.api.setup_experiment;
        // SAFETY: plain values.
        let status = unsafe {
            f(
                self.component,
                c_int::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                c_int::from(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.time = start_time;
        self.log_call(
            format_args!(
                "fmi2SetupExperiment(toleranceDefined={}, tolerance={}, startTime={start_time}, stopTimeDefined={}, stopTime={})",
                boolean(c_int::from(tolerance.is_some())),
                tolerance.unwrap_or(0.0),
                boolean(c_int::from(stop_time.is_some())),
                stop_time.unwrap_or(0.0),
            ),
            status,
        );
        self.check(status, "fmi2SetupExperiment")
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        let f = self.api.enter_initialization_mode;
        // SAFETY: valid component.
        let status = unsafe { f(self.component) };
        self.log_call(format_args!("fmi2EnterInitializationMode()"), status);
        self.check(status, "fmi2EnterInitializationMode")?;
        self.state = State::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: the instance is ready to step.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        let f = self.api.exit_initialization_mode;
        // SAFETY: valid component.
        let status = unsafe { f(self.component) };
        self.log_call(format_args!("fmi2ExitInitializationMode()"), status);
        self.check(status, "fmi2ExitInitializationMode")?;
        self.state = State::Stepping;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        let f = self.api.terminate;
        // SAFETY: valid component.
        let status = unsafe { f(self.component) };
        self.log_call(format_args!("fmi2Terminate()"), status);
        self.check(status, "fmi2Terminate")?;
        self.state = State::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation.
    pub fn reset(&mut self) -> Result<()> {
        let f = self.api.reset;
        // SAFETY: valid component.
        let status = unsafe { f(self.component) };
        self.log_call(format_args!("fmi2Reset()"), status);
        self.check(status, "fmi2Reset")?;
        self.state = State::Instantiated;
        Ok(())
    }

    /// `fmi2SetReal`.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2SetReal", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.set_real_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check(status, "fmi2SetReal")
    }

    /// `fmi2GetReal`.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2GetReal", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.get_real_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check(status, "fmi2GetReal")
    }

    /// `fmi2SetInteger`.
    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2SetInteger", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.set_integer_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check(status, "fmi2SetInteger")
    }

    /// `fmi2GetInteger`.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2GetInteger", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.get_integer_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check(status, "fmi2GetInteger")
    }

    /// Booleans travel as `fmi2Boolean` (C int, 0 or 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2SetBoolean", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.set_boolean_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check(status, "fmi2SetBoolean")
    }

    /// `fmi2GetBoolean` (0 or 1).
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2GetBoolean", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.get_boolean_fn)(
                self.data_component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check(status, "fmi2GetBoolean")
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi2SetString", vrs.len(), values.len()));
        }
        let mut owned = Vec::with_capacity(values.len());
        for v in values {
            owned.push(CString::new(*v).map_err(|_| {
                Error::config(
                    format!("instance '{}': fmi2SetString", self.name),
                    format!("string {v:?} contains a NUL character"),
                )
            })?);
        }
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let f = self.api.set_string;
        // SAFETY: both arrays hold `vrs.len()` elements; the strings outlive the call.
        let status = unsafe { f(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) };
        self.log_call(
            format_args!(
                "fmi2SetString(vr={vrs:?}, nvr={}, value={values:?})",
                vrs.len()
            ),
            status,
        );
        self.check(status, "fmi2SetString")
    }

    /// `fmi2GetString`: copies of the FMU's strings.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut pointers: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        let f = self.api.get_string;
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            f(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_mut_ptr(),
            )
        };
        let values: Vec<String> = pointers
            .iter()
            .map(|&p| {
                if p.is_null() || status != sys::fmi2Status_fmi2OK {
                    String::new()
                } else {
                    // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        self.log_call(
            format_args!(
                "fmi2GetString(vr={vrs:?}, nvr={}, value={values:?})",
                vrs.len()
            ),
            status,
        );
        self.check(status, "fmi2GetString")?;
        Ok(values)
    }

    /// Can this instance save and restore its state (canGetAndSetFMUstate and the
    /// three functions present)?
    pub fn can_get_and_set_state(&self) -> bool {
        let api = &self.api;
        self.fmu.description().can_get_and_set_state
            && api.get_fmu_state.is_some()
            && api.set_fmu_state.is_some()
            && api.free_fmu_state.is_some()
    }

    fn state_fn_missing(&self, function: &'static str) -> Error {
        Error::Status {
            fmu: self.fmu.label(),
            instance: self.name.clone(),
            function,
            status: "no result: the FMU does not support FMU states",
            time: None,
            log: FmuLog::default(),
        }
    }

    /// `fmi2GetFMUstate`: a snapshot to return to with [`Instance::set_fmu_state`].
    pub fn get_fmu_state(&mut self) -> Result<FmuState> {
        if !self.can_get_and_set_state() {
            return Err(self.state_fn_missing("fmi2GetFMUstate"));
        }
        let Some(f) = self.api.get_fmu_state else {
            return Err(self.state_fn_missing("fmi2GetFMUstate"));
        };
        let mut pointer: sys::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: valid component and out-pointer (NULL asks for a new snapshot).
        let status = unsafe { f(self.component, &mut pointer) };
        self.log_call(
            format_args!("fmi2GetFMUstate(FMUstate={pointer:p})"),
            status,
        );
        self.check(status, "fmi2GetFMUstate")?;
        Ok(FmuState {
            pointer,
            time: self.time,
            state: self.state,
        })
    }

    /// `fmi2SetFMUstate`: returns to a snapshot this instance took.
    pub fn set_fmu_state(&mut self, snapshot: &FmuState) -> Result<()> {
        let Some(f) = self.api.set_fmu_state else {
            return Err(self.state_fn_missing("fmi2SetFMUstate"));
        };
        // SAFETY: valid component; the snapshot came from this instance.
        let status = unsafe { f(self.component, snapshot.pointer) };
        self.log_call(
            format_args!("fmi2SetFMUstate(FMUstate={:p})", snapshot.pointer),
            status,
        );
        self.check(status, "fmi2SetFMUstate")?;
        self.time = snapshot.time;
        self.state = snapshot.state;
        Ok(())
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_fmu_state(&mut self, snapshot: FmuState) -> Result<()> {
        let Some(f) = self.api.free_fmu_state else {
            return Err(self.state_fn_missing("fmi2FreeFMUstate"));
        };
        let mut pointer = snapshot.pointer;
        // SAFETY: valid component; the snapshot came from this instance.
        let status = unsafe { f(self.component, &mut pointer) };
        self.log_call(
            format_args!("fmi2FreeFMUstate(FMUstate={:p})", snapshot.pointer),
            status,
        );
        self.check(status, "fmi2FreeFMUstate")
    }

    /// Asks an asynchronously stepping FMU to stop the current step.
    pub fn cancel_step(&mut self) -> Result<()> {
        let f = self.api.cancel_step;
        // SAFETY: valid component.
        let status = unsafe { f(self.component) };
        self.log_call(format_args!("fmi2CancelStep()"), status);
        self.check(status, "fmi2CancelStep")
    }

    /// Advances from the current communication point by `step`.
    ///
    /// `fmi2Pending` (asynchronous FMUs) is waited for by polling
    /// `fmi2GetStatus(fmi2DoStepStatus)`; `fmi2Discard` is reported with
    /// `fmi2LastSuccessfulTime`, or as [`StepOutcome::Terminated`] when the FMU
    /// says through `fmi2Terminated` that it wants the simulation to end.
    #[inline]
    pub fn do_step(&mut self, step: f64) -> Result<StepOutcome> {
        // SAFETY: valid component; plain values.
        let status = unsafe { (self.do_step_fn)(self.data_component, self.time, step, 1) };
        if status == sys::fmi2Status_fmi2OK {
            self.time += step;
            return Ok(StepOutcome::Completed);
        }
        self.do_step_slow(status, step)
    }

    /// Like [`Instance::do_step`] but with the communication point given, so a
    /// master can keep time as `start + k * step` without accumulating rounding.
    #[inline]
    pub fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.time = time;
        self.do_step(step)
    }

    /// A step still pending after [`PENDING_LIMIT`]: `fmi2CancelStep`, then an
    /// error that says so (the instance is unusable after a cancel).
    #[cold]
    fn cancel_pending_step(&mut self) -> Result<StepOutcome> {
        // The cancel's own status changes nothing: the step is given up either way.
        let _ = self.cancel_step();
        self.state = State::Error;
        Err(Error::config(
            format!("instance '{}' ({})", self.name, self.fmu.label()),
            format!(
                "fmi2DoStep at t = {} still pending after {} s; the step was cancelled",
                self.time,
                PENDING_LIMIT.as_secs()
            ),
        ))
    }

    #[cold]
    #[inline(never)]
    fn do_step_slow(&mut self, mut status: sys::fmi2Status, step: f64) -> Result<StepOutcome> {
        if status == sys::fmi2Status_fmi2Pending {
            let get_status = self.api.get_status;
            let started = std::time::Instant::now();
            loop {
                if started.elapsed() > PENDING_LIMIT {
                    return self.cancel_pending_step();
                }
                std::thread::sleep(Duration::from_micros(100));
                let mut step_status: sys::fmi2Status = sys::fmi2Status_fmi2Pending;
                // SAFETY: valid component and out-pointer.
                let s = unsafe {
                    get_status(
                        self.component,
                        sys::fmi2StatusKind_fmi2DoStepStatus,
                        &mut step_status,
                    )
                };
                self.log_call(
                    format_args!(
                        "fmi2GetStatus(s=fmi2DoStepStatus, value={})",
                        status_name(step_status)
                    ),
                    s,
                );
                if s != sys::fmi2Status_fmi2OK {
                    self.check(s, "fmi2GetStatus(fmi2DoStepStatus)")?;
                }
                if step_status != sys::fmi2Status_fmi2Pending {
                    status = step_status;
                    break;
                }
            }
            if status == sys::fmi2Status_fmi2OK {
                self.time += step;
                return Ok(StepOutcome::Completed);
            }
        }
        if status == sys::fmi2Status_fmi2Discard {
            let api = &self.api;
            let mut terminated: sys::fmi2Boolean = 0;
            let mut last = f64::NAN;
            // SAFETY: valid component and out-pointers.
            let s1 = unsafe {
                (api.get_boolean_status)(
                    self.component,
                    sys::fmi2StatusKind_fmi2Terminated,
                    &mut terminated,
                )
            };
            // SAFETY: as above.
            let s2 = unsafe {
                (api.get_real_status)(
                    self.component,
                    sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                    &mut last,
                )
            };
            self.log_call(
                format_args!(
                    "fmi2GetBooleanStatus(s=fmi2Terminated, value={})",
                    boolean(terminated)
                ),
                s1,
            );
            self.log_call(
                format_args!("fmi2GetRealStatus(s=fmi2LastSuccessfulTime, value={last})"),
                s2,
            );
            if s2 != sys::fmi2Status_fmi2OK {
                last = self.time;
            }
            if s1 == sys::fmi2Status_fmi2OK && terminated != 0 {
                self.time = last;
                return Ok(StepOutcome::Terminated { at: last });
            }
            return Err(Error::Discard {
                fmu: self.fmu.label(),
                instance: self.name.clone(),
                function: "fmi2DoStep",
                time: self.time,
                last_successful_time: last,
                terminated: false,
                log: self.sink.take(),
            });
        }
        if status == sys::fmi2Status_fmi2Warning {
            self.time += step;
            return Ok(StepOutcome::Completed);
        }
        self.check(status, "fmi2DoStep")?;
        self.time += step;
        Ok(StepOutcome::Completed)
    }
}

impl Instance {
    /// `fmi2FreeInstance` returns nothing: logged without a status.
    fn log_free(&self) {
        if let Some(log) = &self.call_log {
            eprintln!("[{}] fmi2FreeInstance()", log.name);
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let api = &self.api;
        match self.state {
            State::Fatal => {}
            State::Initialization | State::Stepping => {
                // SAFETY: valid component; terminate before free as the state machine asks.
                let status = unsafe { (api.terminate)(self.component) };
                self.log_call(format_args!("fmi2Terminate()"), status);
                // SAFETY: as above, freed once.
                unsafe { (api.free_instance)(self.component) };
                self.log_free();
            }
            State::Instantiated | State::Terminated | State::Error => {
                // SAFETY: valid component, freed once.
                unsafe { (api.free_instance)(self.component) };
                self.log_free();
            }
        }
    }
}
