//! FMI 2.0 Co-Simulation for the instance core: the version's names and
//! signatures, instantiation, the experiment and `fmi2DoStep` with its
//! asynchronous and discarded outcomes.

use std::ffi::{c_char, c_int};
use std::sync::Arc;
use std::time::Duration;

use fmi_sys::fmi2 as sys;

use super::functions::{Functions, F};
use super::log::{callbacks, status_name};
use crate::error::{Error, Result};
use crate::fmi::core::{
    Core, Handle, Lifecycle, Names, Prepared, StateFunctions, Status, Version, OK,
};
use crate::fmi::instance::DataCalls;
use crate::fmi::{Fmu, InstanceOptions, State, StepOutcome};

/// How long an asynchronous `fmi2DoStep` may stay pending before the importer
/// cancels it: a host must not wait without end on an FMU that never finishes.
pub const PENDING_LIMIT: Duration = Duration::from_secs(60);

/// FMI 2.0.
pub(crate) enum V2 {}

/// The data functions, copied out of the table.
#[derive(Clone, Copy)]
pub(crate) struct Data {
    set_real: F<sys::fmi2SetRealTYPE>,
    get_real: F<sys::fmi2GetRealTYPE>,
    set_integer: F<sys::fmi2SetIntegerTYPE>,
    get_integer: F<sys::fmi2GetIntegerTYPE>,
    set_boolean: F<sys::fmi2SetBooleanTYPE>,
    get_boolean: F<sys::fmi2GetBooleanTYPE>,
    do_step: F<sys::fmi2DoStepTYPE>,
}

/// `fmi2True` or `fmi2False`.
fn boolean(b: bool) -> &'static str {
    if b {
        "fmi2True"
    } else {
        "fmi2False"
    }
}

impl Version for V2 {
    type Functions = Functions;
    type Data = Data;
    /// The callbacks, which the FMU may keep a pointer to.
    type Extra = Box<sys::fmi2CallbackFunctions>;
    type Byte = sys::fmi2Byte;
    type Get<T: 'static> = unsafe extern "C" fn(Handle, *const u32, usize, *mut T) -> Status;
    type Set<T: 'static> = unsafe extern "C" fn(Handle, *const u32, usize, *const T) -> Status;

    const NAMES: Names = Names {
        exit_initialization_mode: "fmi2ExitInitializationMode",
        terminate: "fmi2Terminate",
        reset: "fmi2Reset",
        free_instance: "fmi2FreeInstance",
        set_debug_logging: "fmi2SetDebugLogging",
        get_real: "fmi2GetReal",
        set_real: "fmi2SetReal",
        get_integer: "fmi2GetInteger",
        set_integer: "fmi2SetInteger",
        get_boolean: "fmi2GetBoolean",
        set_boolean: "fmi2SetBoolean",
        get_string: "fmi2GetString",
        set_string: "fmi2SetString",
        get_fmu_state: "fmi2GetFMUstate",
        set_fmu_state: "fmi2SetFMUstate",
        free_fmu_state: "fmi2FreeFMUstate",
        serialized_fmu_state_size: "fmi2SerializedFMUstateSize",
        serialize_fmu_state: "fmi2SerializeFMUstate",
        deserialize_fmu_state: "fmi2DeSerializeFMUstate",
        fmu_state: "FMUstate",
        value_references: "vr",
        n_value_references: "nvr",
        values: "value",
        n_values: None,
    };

    fn status_name(status: Status) -> &'static str {
        status_name(status)
    }

    fn boolean(b: bool) -> &'static str {
        boolean(b)
    }

    fn data(api: &Functions) -> Data {
        Data {
            set_real: api.set_real,
            get_real: api.get_real,
            set_integer: api.set_integer,
            get_integer: api.get_integer,
            set_boolean: api.set_boolean,
            get_boolean: api.get_boolean,
            do_step: api.do_step,
        }
    }

    fn lifecycle(api: &Functions) -> Lifecycle {
        Lifecycle {
            exit_initialization_mode: api.exit_initialization_mode,
            terminate: api.terminate,
            reset: api.reset,
            free_instance: api.free_instance,
        }
    }

    fn state_functions(api: &Functions) -> StateFunctions<sys::fmi2Byte> {
        StateFunctions {
            get: api.get_fmu_state,
            set: api.set_fmu_state,
            free: api.free_fmu_state,
            size: api.serialized_fmu_state_size,
            serialize: api.serialize_fmu_state,
            deserialize: api.deserialize_fmu_state,
        }
    }

    fn strings(api: &Functions) -> (Self::Get<*const c_char>, Self::Set<*const c_char>) {
        (api.get_string, api.set_string)
    }

    unsafe fn get<T: 'static>(f: Self::Get<T>, h: Handle, vrs: &[u32], values: &mut [T]) -> Status {
        // SAFETY: the caller's promise.
        unsafe { f(h, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    unsafe fn set<T: 'static>(f: Self::Set<T>, h: Handle, vrs: &[u32], values: &[T]) -> Status {
        // SAFETY: the caller's promise.
        unsafe { f(h, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    unsafe fn set_debug_logging(
        api: &Functions,
        h: Handle,
        on: bool,
        categories: &[*const c_char],
    ) -> Status {
        // SAFETY: the caller's promise.
        unsafe {
            (api.set_debug_logging)(h, c_int::from(on), categories.len(), categories.as_ptr())
        }
    }
}

impl Core<V2> {
    /// `fmi2Instantiate` for Co-Simulation.
    pub(crate) fn new(
        fmu: &Fmu,
        api: &Arc<Functions>,
        name: &str,
        options: InstanceOptions,
    ) -> Result<Core<V2>> {
        let prepared = Prepared::new(name, options)?;
        let callbacks = callbacks(&prepared.env);
        let guid = fmu.guid_c();
        let resources = fmu.resources_uri_c();
        // SAFETY: all strings are NUL-terminated and outlive the call; the
        // callbacks struct lives as long as the instance (the FMU may keep the
        // pointer).
        let component = unsafe {
            (api.instantiate)(
                prepared.c_name.as_ptr(),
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
                boolean(options.debug_logging),
            );
        }
        prepared.finish(component, fmu, api, options, callbacks)
    }

    /// `fmi2SetupExperiment`; the instance's time becomes `start_time`.
    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        let f = self.api.setup_experiment;
        // SAFETY: plain values.
        let status = unsafe {
            f(
                self.handle,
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
                boolean(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                boolean(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            ),
            status,
        );
        self.check(status, "fmi2SetupExperiment")
    }

    /// `fmi2EnterInitializationMode`.
    pub(crate) fn enter_initialization_mode(&mut self) -> Result<()> {
        let f = self.api.enter_initialization_mode;
        // SAFETY: a live instance.
        let status = unsafe { f(self.handle) };
        self.log_call(format_args!("fmi2EnterInitializationMode()"), status);
        self.check(status, "fmi2EnterInitializationMode")?;
        self.state = State::Initialization;
        Ok(())
    }

    /// Asks an asynchronously stepping FMU to stop the current step.
    fn cancel_step(&mut self) -> Result<()> {
        let f = self.api.cancel_step;
        // SAFETY: a live instance.
        let status = unsafe { f(self.handle) };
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
    pub(crate) fn do_step(&mut self, step: f64) -> Result<StepOutcome> {
        // SAFETY: a live instance; plain values.
        let status = unsafe { (self.data.do_step)(self.handle, self.time, step, 1) };
        if status == self.quiet_ok() {
            self.time += step;
            return Ok(StepOutcome::Completed);
        }
        self.do_step_slow(status, step)
    }

    /// A step still pending after [`PENDING_LIMIT`]: `fmi2CancelStep`, then an
    /// error that says so (the instance is unusable after a cancel).
    #[cold]
    fn cancel_pending_step(&mut self) -> Result<StepOutcome> {
        // The cancel's own status changes nothing: the step is given up either way.
        let _ = self.cancel_step();
        self.state = State::Error;
        Err(Error::config(
            format!("instance '{}' ({})", self.name(), self.fmu().label()),
            format!(
                "fmi2DoStep at t = {} still pending after {} s; the step was cancelled",
                self.time,
                PENDING_LIMIT.as_secs()
            ),
        ))
    }

    #[cold]
    #[inline(never)]
    fn do_step_slow(&mut self, mut status: Status, step: f64) -> Result<StepOutcome> {
        self.log_call(
            format_args!(
                "fmi2DoStep(currentCommunicationPoint={}, communicationStepSize={step}, noSetFMUStatePriorToCurrentPoint=fmi2True)",
                self.time
            ),
            status,
        );
        if status == sys::fmi2Status_fmi2Pending {
            let get_status = self.api.get_status;
            let started = std::time::Instant::now();
            loop {
                if started.elapsed() > PENDING_LIMIT {
                    return self.cancel_pending_step();
                }
                std::thread::sleep(Duration::from_micros(100));
                let mut step_status: sys::fmi2Status = sys::fmi2Status_fmi2Pending;
                // SAFETY: a live instance and out-pointer.
                let s = unsafe {
                    get_status(
                        self.handle,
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
                if s != OK {
                    self.check(s, "fmi2GetStatus(fmi2DoStepStatus)")?;
                }
                if step_status != sys::fmi2Status_fmi2Pending {
                    status = step_status;
                    break;
                }
            }
        }
        if status == sys::fmi2Status_fmi2Discard {
            return self.discarded();
        }
        self.check(status, "fmi2DoStep")?;
        self.time += step;
        Ok(StepOutcome::Completed)
    }

    /// `fmi2DoStep` returned `fmi2Discard`: the end the FMU asks for
    /// (`fmi2Terminated`), or an error at `fmi2LastSuccessfulTime`.
    #[cold]
    fn discarded(&mut self) -> Result<StepOutcome> {
        let api = &self.api;
        let mut terminated: sys::fmi2Boolean = 0;
        let mut last = f64::NAN;
        // SAFETY: a live instance and out-pointers.
        let s1 = unsafe {
            (api.get_boolean_status)(
                self.handle,
                sys::fmi2StatusKind_fmi2Terminated,
                &mut terminated,
            )
        };
        // SAFETY: as above.
        let s2 = unsafe {
            (api.get_real_status)(
                self.handle,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut last,
            )
        };
        self.log_call(
            format_args!(
                "fmi2GetBooleanStatus(s=fmi2Terminated, value={})",
                boolean(terminated != 0)
            ),
            s1,
        );
        self.log_call(
            format_args!("fmi2GetRealStatus(s=fmi2LastSuccessfulTime, value={last})"),
            s2,
        );
        if s2 != OK {
            last = self.time;
        }
        if s1 == OK && terminated != 0 {
            self.time = last;
            return Ok(StepOutcome::Terminated { at: last });
        }
        Err(Error::Discard {
            fmu: self.fmu().label(),
            instance: self.name().to_owned(),
            function: "fmi2DoStep",
            time: self.time,
            last_successful_time: last,
            terminated: false,
            log: self.take_log(),
        })
    }
}

impl DataCalls for Core<V2> {
    #[inline(always)]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        self.set(self.data.set_real, V2::NAMES.set_real, vrs, values)
    }
    #[inline(always)]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        self.get(self.data.get_real, V2::NAMES.get_real, vrs, values)
    }
    #[inline(always)]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        self.set(self.data.set_integer, V2::NAMES.set_integer, vrs, values)
    }
    #[inline(always)]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        self.get(self.data.get_integer, V2::NAMES.get_integer, vrs, values)
    }
    /// Booleans travel as `fmi2Boolean` (C int, 0 or 1).
    #[inline(always)]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        self.set(self.data.set_boolean, V2::NAMES.set_boolean, vrs, values)
    }
    #[inline(always)]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        self.get(self.data.get_boolean, V2::NAMES.get_boolean, vrs, values)
    }
    #[inline(always)]
    fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.time = time;
        self.do_step(step)
    }
}
