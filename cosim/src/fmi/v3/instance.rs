//! FMI 3.0 Co-Simulation for the instance core: the version's names and
//! signatures, instantiation, the experiment, `fmi3DoStep`, and the types the
//! master exchanges differently from FMI 3.0.
//!
//! The importer instantiates without event mode and without early return, so an
//! instance is in Step Mode from the end of initialization on and the FMU handles
//! its events inside `fmi3DoStep` (`eventHandlingNeeded` then carries nothing the
//! importer must act on, as in fmusim without event mode).
//! Enumerations travel as Int64 in FMI 3.0 and as 32-bit integers in the master;
//! Booleans as `bool` in FMI 3.0 and as 0 or 1 in the master.

use std::ffi::c_char;
use std::sync::Arc;

use fmi_sys::fmi3 as sys;

use super::functions::{Functions, F};
use crate::error::{Error, LogRecord, Result};
use crate::fmi::core::{Core, Handle, Lifecycle, Names, Prepared, StateFunctions, Status, Version};
use crate::fmi::instance::DataCalls;
use crate::fmi::log::Environment;
use crate::fmi::table::c_text;
use crate::fmi::{Fmu, InstanceOptions, State, StepOutcome};

/// FMI 3.0.
pub(crate) enum V3 {}

/// The name of an `fmi3Status`, for messages.
fn status_name(status: Status) -> &'static str {
    match status {
        sys::fmi3Status_fmi3OK => "fmi3OK",
        sys::fmi3Status_fmi3Warning => "fmi3Warning",
        sys::fmi3Status_fmi3Discard => "fmi3Discard",
        sys::fmi3Status_fmi3Error => "fmi3Error",
        sys::fmi3Status_fmi3Fatal => "fmi3Fatal",
        _ => "an invalid status",
    }
}

/// The FMU's log callback.
///
/// # Safety
/// `environment` is NULL or the `Environment` of a live instance; the strings
/// are NULL or NUL-terminated.
unsafe extern "C" fn log_message(
    environment: sys::fmi3InstanceEnvironment,
    status: sys::fmi3Status,
    category: sys::fmi3String,
    message: sys::fmi3String,
) {
    let mut record = LogRecord {
        instance: String::new(),
        status: status_name(status).to_owned(),
        category: c_text(category).unwrap_or_default(),
        message: c_text(message).unwrap_or_default(),
    };
    if environment.is_null() {
        eprintln!("{record}");
        return;
    }
    // SAFETY: the environment is the instance's boxed Environment, which outlives
    // every call into the FMU.
    let env = unsafe { &*(environment as *const Environment) };
    record.instance.clone_from(&env.name);
    env.sink.push(record);
}

/// The data functions, copied out of the table.
#[derive(Clone, Copy)]
pub(crate) struct Data {
    set_float64: F<sys::fmi3SetFloat64TYPE>,
    get_float64: F<sys::fmi3GetFloat64TYPE>,
    set_int32: F<sys::fmi3SetInt32TYPE>,
    get_int32: F<sys::fmi3GetInt32TYPE>,
    set_boolean: F<sys::fmi3SetBooleanTYPE>,
    get_boolean: F<sys::fmi3GetBooleanTYPE>,
    do_step: F<sys::fmi3DoStepTYPE>,
}

/// What an FMI 3.0 instance keeps beside the core.
#[derive(Default)]
pub(crate) struct Extra {
    /// Tolerance, start and stop, given to `fmi3EnterInitializationMode`.
    experiment: (Option<f64>, f64, Option<f64>),
    /// Value references of the Enumeration variables, sorted.
    enumerations: Vec<u32>,
    /// The C array of the gets and sets of many Booleans.
    booleans: Vec<bool>,
}

/// Booleans a get or set converts in an array on the stack; more go through
/// the instance's buffer.
const STACK_BOOLEANS: usize = 8;

impl Version for V3 {
    type Functions = Functions;
    type Data = Data;
    type Extra = Extra;
    type Byte = sys::fmi3Byte;
    type Get<T: 'static> = unsafe extern "C" fn(Handle, *const u32, usize, *mut T, usize) -> Status;
    type Set<T: 'static> =
        unsafe extern "C" fn(Handle, *const u32, usize, *const T, usize) -> Status;

    const NAMES: Names = Names {
        exit_initialization_mode: "fmi3ExitInitializationMode",
        terminate: "fmi3Terminate",
        reset: "fmi3Reset",
        free_instance: "fmi3FreeInstance",
        set_debug_logging: "fmi3SetDebugLogging",
        get_real: "fmi3GetFloat64",
        set_real: "fmi3SetFloat64",
        get_integer: "fmi3GetInt32",
        set_integer: "fmi3SetInt32",
        get_boolean: "fmi3GetBoolean",
        set_boolean: "fmi3SetBoolean",
        get_string: "fmi3GetString",
        set_string: "fmi3SetString",
        get_fmu_state: "fmi3GetFMUState",
        set_fmu_state: "fmi3SetFMUState",
        free_fmu_state: "fmi3FreeFMUState",
        serialized_fmu_state_size: "fmi3SerializedFMUStateSize",
        serialize_fmu_state: "fmi3SerializeFMUState",
        deserialize_fmu_state: "fmi3DeserializeFMUState",
        fmu_state: "FMUState",
        value_references: "valueReferences",
        n_value_references: "nValueReferences",
        values: "values",
        n_values: Some("nValues"),
    };

    fn status_name(status: Status) -> &'static str {
        status_name(status)
    }

    fn boolean(b: bool) -> &'static str {
        if b {
            "true"
        } else {
            "false"
        }
    }

    fn data(api: &Functions) -> Data {
        Data {
            set_float64: api.set_float64,
            get_float64: api.get_float64,
            set_int32: api.set_int32,
            get_int32: api.get_int32,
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

    fn state_functions(api: &Functions) -> StateFunctions<sys::fmi3Byte> {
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
        unsafe {
            f(
                h,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        }
    }

    unsafe fn set<T: 'static>(f: Self::Set<T>, h: Handle, vrs: &[u32], values: &[T]) -> Status {
        // SAFETY: the caller's promise.
        unsafe { f(h, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    unsafe fn set_debug_logging(
        api: &Functions,
        h: Handle,
        on: bool,
        categories: &[*const c_char],
    ) -> Status {
        // SAFETY: the caller's promise.
        unsafe { (api.set_debug_logging)(h, on, categories.len(), categories.as_ptr()) }
    }
}

impl Core<V3> {
    /// `fmi3InstantiateCoSimulation`, without event mode and early return.
    pub(crate) fn new(
        fmu: &Fmu,
        api: &Arc<Functions>,
        name: &str,
        options: InstanceOptions,
    ) -> Result<Core<V3>> {
        let prepared = Prepared::new(name, options)?;
        let token = fmu.guid_c();
        let resources = fmu.resources_uri_c();
        // SAFETY: all strings are NUL-terminated and outlive the call; the
        // environment lives as long as the instance.
        let instance = unsafe {
            (api.instantiate_co_simulation)(
                prepared.c_name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                options.debug_logging,
                false,
                false,
                std::ptr::null(),
                0,
                prepared.env.as_pointer(),
                Some(log_message),
                None,
            )
        };
        if options.log_calls {
            eprintln!(
                "[{name}] fmi3InstantiateCoSimulation(instanceName=\"{name}\", instantiationToken=\"{}\", resourcePath=\"{}\", visible=false, loggingOn={}, eventModeUsed=false, earlyReturnAllowed=false, requiredIntermediateVariables=NULL, nRequiredIntermediateVariables=0) -> {instance:p}",
                token.to_string_lossy(),
                resources.to_string_lossy(),
                options.debug_logging,
            );
        }
        let mut enumerations: Vec<u32> = fmu
            .variables()
            .iter()
            .filter(|v| v.base == crate::fmi::BaseType::Enumeration)
            .map(|v| v.vr)
            .collect();
        enumerations.sort_unstable();
        let extra = Extra {
            enumerations,
            ..Extra::default()
        };
        prepared.finish(instance, fmu, api, options, extra)
    }

    /// Keeps the experiment for `fmi3EnterInitializationMode` (FMI 3.0 has no
    /// separate call); the instance's time becomes `start_time`.
    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        self.extra.experiment = (tolerance, start_time, stop_time);
        self.time = start_time;
        Ok(())
    }

    /// `fmi3EnterInitializationMode` with the experiment.
    pub(crate) fn enter_initialization_mode(&mut self) -> Result<()> {
        let (tolerance, start, stop) = self.extra.experiment;
        // SAFETY: a live instance; plain values.
        let status = unsafe {
            (self.api.enter_initialization_mode)(
                self.handle,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        };
        self.log_call(
            format_args!(
                "fmi3EnterInitializationMode(toleranceDefined={}, tolerance={}, startTime={start}, stopTimeDefined={}, stopTime={})",
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                stop.is_some(),
                stop.unwrap_or(0.0)
            ),
            status,
        );
        self.check(status, "fmi3EnterInitializationMode")?;
        self.state = State::Initialization;
        Ok(())
    }

    fn is_enumeration(&self, vr: u32) -> bool {
        self.extra.enumerations.binary_search(&vr).is_ok()
    }

    /// Any Enumeration among `vrs`?
    #[inline(always)]
    fn has_enumerations(&self, vrs: &[u32]) -> bool {
        !self.extra.enumerations.is_empty() && vrs.iter().any(|&vr| self.is_enumeration(vr))
    }

    /// [`DataCalls::set_integer`] one by one, the Enumerations as Int64.
    #[inline(never)]
    fn set_with_enumerations(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(V3::NAMES.set_integer, vrs.len(), values.len()));
        }
        for (vr, &value) in vrs.iter().zip(values) {
            let vr = std::slice::from_ref(vr);
            if self.is_enumeration(vr[0]) {
                let set = self.api.set_int64;
                self.set(set, "fmi3SetInt64", vr, &[i64::from(value)])?;
            } else {
                self.set(self.data.set_int32, V3::NAMES.set_integer, vr, &[value])?;
            }
        }
        Ok(())
    }

    /// [`DataCalls::get_integer`] one by one, the Enumerations as Int64.
    #[inline(never)]
    fn get_with_enumerations(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(V3::NAMES.get_integer, vrs.len(), values.len()));
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            let vr = std::slice::from_ref(vr);
            if self.is_enumeration(vr[0]) {
                let mut wide = [0i64];
                let get = self.api.get_int64;
                self.get(get, "fmi3GetInt64", vr, &mut wide)?;
                *value = i32::try_from(wide[0]).map_err(|_| {
                    self.call_error(
                        "fmi3GetInt64",
                        format!(
                            "enumeration value {} of value reference {} does not fit 32 bits",
                            wide[0], vr[0]
                        ),
                    )
                })?;
            } else {
                self.get(
                    self.data.get_int32,
                    V3::NAMES.get_integer,
                    vr,
                    std::slice::from_mut(value),
                )?;
            }
        }
        Ok(())
    }

    /// `fmi3SetBoolean` with `booleans` (as long as `values`) as the C array.
    #[inline(always)]
    fn set_boolean_through(
        &mut self,
        vrs: &[u32],
        values: &[i32],
        booleans: &mut [bool],
    ) -> Result<()> {
        for (dst, &v) in booleans.iter_mut().zip(values) {
            *dst = v != 0;
        }
        self.set(self.data.set_boolean, V3::NAMES.set_boolean, vrs, booleans)
    }

    /// `fmi3GetBoolean` with `booleans` (as long as `values`) as the C array.
    #[inline(always)]
    fn get_boolean_through(
        &mut self,
        vrs: &[u32],
        values: &mut [i32],
        booleans: &mut [bool],
    ) -> Result<()> {
        let result = self.get(self.data.get_boolean, V3::NAMES.get_boolean, vrs, booleans);
        for (dst, &b) in values.iter_mut().zip(booleans.iter()) {
            *dst = i32::from(b);
        }
        result
    }

    /// Runs `call` with `n` Booleans of the instance's buffer as its C array.
    #[inline(never)]
    fn through_buffer(
        &mut self,
        n: usize,
        call: impl FnOnce(&mut Self, &mut [bool]) -> Result<()>,
    ) -> Result<()> {
        let mut booleans = std::mem::take(&mut self.extra.booleans);
        booleans.clear();
        booleans.resize(n, false);
        let result = call(self, &mut booleans);
        self.extra.booleans = booleans;
        result
    }

    /// Advances from the current communication point by `step`. `terminateSimulation`
    /// is reported as [`StepOutcome::Terminated`] at `lastSuccessfulTime`;
    /// `fmi3Discard` otherwise is an error that says it.
    #[inline]
    pub(crate) fn do_step(&mut self, step: f64) -> Result<StepOutcome> {
        let mut event = false;
        let mut terminate = false;
        let mut early = false;
        let mut last = f64::NAN;
        // SAFETY: a live instance and out-pointers.
        let status = unsafe {
            (self.data.do_step)(
                self.handle,
                self.time,
                step,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if status == self.quiet_ok() && !(terminate | early) {
            self.time += step;
            return Ok(StepOutcome::Completed);
        }
        self.do_step_slow(status, step, [event, terminate, early], last)
    }

    #[cold]
    #[inline(never)]
    fn do_step_slow(
        &mut self,
        status: Status,
        step: f64,
        [event, terminate, early]: [bool; 3],
        last: f64,
    ) -> Result<StepOutcome> {
        self.log_call(
            format_args!(
                "fmi3DoStep(currentCommunicationPoint={}, communicationStepSize={step}, noSetFMUStatePriorToCurrentPoint=true, eventHandlingNeeded={event}, terminateSimulation={terminate}, earlyReturn={early}, lastSuccessfulTime={last})",
                self.time
            ),
            status,
        );
        let last = if last.is_finite() {
            last
        } else {
            self.time + step
        };
        let ok = matches!(status, sys::fmi3Status_fmi3OK | sys::fmi3Status_fmi3Warning);
        if terminate && (ok || status == sys::fmi3Status_fmi3Discard) {
            self.time = last;
            return Ok(StepOutcome::Terminated { at: last });
        }
        if status == sys::fmi3Status_fmi3Discard || (ok && early) {
            return Err(Error::Discard {
                fmu: self.fmu().label(),
                instance: self.name().to_owned(),
                function: "fmi3DoStep",
                time: self.time,
                last_successful_time: last,
                terminated: false,
                log: self.take_log(),
            });
        }
        self.check(status, "fmi3DoStep")?;
        self.time += step;
        Ok(StepOutcome::Completed)
    }
}

impl DataCalls for Core<V3> {
    #[inline(always)]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        self.set(self.data.set_float64, V3::NAMES.set_real, vrs, values)
    }
    #[inline(always)]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        self.get(self.data.get_float64, V3::NAMES.get_real, vrs, values)
    }
    /// `fmi3SetInt32`; Enumerations with `fmi3SetInt64`.
    #[inline(always)]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if self.has_enumerations(vrs) {
            return self.set_with_enumerations(vrs, values);
        }
        self.set(self.data.set_int32, V3::NAMES.set_integer, vrs, values)
    }
    /// `fmi3GetInt32`; Enumerations with `fmi3GetInt64`.
    #[inline(always)]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if self.has_enumerations(vrs) {
            return self.get_with_enumerations(vrs, values);
        }
        self.get(self.data.get_int32, V3::NAMES.get_integer, vrs, values)
    }
    /// `fmi3SetBoolean` (non-zero is true).
    #[inline(always)]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(V3::NAMES.set_boolean, vrs.len(), values.len()));
        }
        if vrs.len() > STACK_BOOLEANS {
            return self.through_buffer(vrs.len(), |i, booleans| {
                i.set_boolean_through(vrs, values, booleans)
            });
        }
        let mut booleans = [false; STACK_BOOLEANS];
        self.set_boolean_through(vrs, values, &mut booleans[..vrs.len()])
    }
    /// `fmi3GetBoolean` (0 or 1).
    #[inline(always)]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(V3::NAMES.get_boolean, vrs.len(), values.len()));
        }
        if vrs.len() > STACK_BOOLEANS {
            return self.through_buffer(vrs.len(), |i, booleans| {
                i.get_boolean_through(vrs, values, booleans)
            });
        }
        let mut booleans = [false; STACK_BOOLEANS];
        self.get_boolean_through(vrs, values, &mut booleans[..vrs.len()])
    }
    #[inline(always)]
    fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.time = time;
        self.do_step(step)
    }
}
