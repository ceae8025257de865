//! One FMI 3.0 Co-Simulation instance: the calls with status checking.
//!
//! The importer instantiates without event mode and without early return, so an
//! instance is in Step Mode from the end of initialization on and the FMU handles
//! its events inside `fmi3DoStep` (`eventHandlingNeeded` then carries nothing the
//! importer must act on, as in fmusim without event mode).
//! Enumerations travel as Int64 in FMI 3.0 and as 32-bit integers in the master;
//! Booleans as `bool` in FMI 3.0 and as 0 or 1 in the master.

use std::ffi::{c_char, c_void, CStr, CString};
use std::fmt::{Arguments, Debug};
use std::sync::Arc;

use fmi_sys::fmi3 as sys;

use super::functions::{Functions, F};
use crate::error::{Error, FmuLog, LogRecord, Result};
use crate::fmi::instance::{c_strings, Caller};
use crate::fmi::log::LogSink;
use crate::fmi::table::c_text;
use crate::fmi::{Fmu, InstanceOptions, State, StepOutcome};

/// A snapshot of an instance (`fmi3GetFMUState`), valid for the instance that
/// took it.
#[derive(Debug)]
pub struct FmuState {
    pointer: sys::fmi3FMUState,
    time: f64,
    state: State,
}

// SAFETY: the snapshot is an opaque handle used only through its instance.
unsafe impl Send for FmuState {}

/// What the log callback is given as `instanceEnvironment`.
struct Environment {
    name: String,
    sink: Box<LogSink>,
}

/// The name of an `fmi3Status`, for messages.
fn status_name(status: sys::fmi3Status) -> &'static str {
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

/// The functions of the data calls, copied out of the table: one indirection
/// less per call.
struct DataFunctions {
    set_float64: F<sys::fmi3SetFloat64TYPE>,
    get_float64: F<sys::fmi3GetFloat64TYPE>,
    set_int32: F<sys::fmi3SetInt32TYPE>,
    get_int32: F<sys::fmi3GetInt32TYPE>,
    set_boolean: F<sys::fmi3SetBooleanTYPE>,
    get_boolean: F<sys::fmi3GetBooleanTYPE>,
    do_step: F<sys::fmi3DoStepTYPE>,
}

impl DataFunctions {
    fn of(api: &Functions) -> DataFunctions {
        DataFunctions {
            set_float64: api.set_float64,
            get_float64: api.get_float64,
            set_int32: api.set_int32,
            get_int32: api.get_int32,
            set_boolean: api.set_boolean,
            get_boolean: api.get_boolean,
            do_step: api.do_step,
        }
    }
}

/// Booleans a get or set converts in an array on the stack; more go through
/// the instance's buffer.
const STACK_BOOLEANS: usize = 8;

/// One instance of an FMI 3.0 Co-Simulation FMU.
pub struct Instance {
    instance: sys::fmi3Instance,
    api: Arc<Functions>,
    state: State,
    time: f64,
    /// Tolerance, start and stop, given to `fmi3EnterInitializationMode`.
    experiment: (Option<f64>, f64, Option<f64>),
    /// Value references of the Enumeration variables, sorted.
    enumerations: Vec<u32>,
    /// The C array of the gets and sets of many Booleans.
    booleans: Vec<bool>,
    log_calls: bool,
    /// The status after which a data call needs nothing more: `fmi3OK`, or
    /// none when calls are logged.
    quiet_ok: sys::fmi3Status,
    data: DataFunctions,
    environment: Box<Environment>,
    /// Last: keeps the binary loaded and the unpacked folder in place.
    fmu: Fmu,
}

// SAFETY: an FMI 3.0 instance may be used from any thread as long as calls on it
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
        let environment = Box::new(Environment {
            name: name.to_owned(),
            sink: LogSink::new(options.echo_log),
        });
        let token = fmu.guid_c();
        let resources = fmu.resources_uri_c();
        let env_pointer = (&*environment as *const Environment)
            .cast_mut()
            .cast::<c_void>();
        // SAFETY: all strings are NUL-terminated and outlive the call; the
        // environment lives as long as the instance.
        let instance = unsafe {
            (api.instantiate_co_simulation)(
                c_name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                options.debug_logging,
                false,
                false,
                std::ptr::null(),
                0,
                env_pointer,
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
        if instance.is_null() {
            return Err(Error::Instantiate {
                fmu: fmu.label(),
                instance: name.to_owned(),
                log: environment.sink.take(),
            });
        }
        let mut enumerations: Vec<u32> = fmu
            .variables()
            .iter()
            .filter(|v| v.base == crate::fmi::BaseType::Enumeration)
            .map(|v| v.vr)
            .collect();
        enumerations.sort_unstable();
        Ok(Instance {
            instance,
            api: Arc::clone(api),
            state: State::Instantiated,
            time: 0.0,
            experiment: (None, 0.0, None),
            enumerations,
            booleans: Vec::new(),
            log_calls: options.log_calls,
            quiet_ok: if options.log_calls {
                sys::fmi3Status_fmi3Fatal + 1
            } else {
                sys::fmi3Status_fmi3OK
            },
            data: DataFunctions::of(api),
            environment,
            fmu: fmu.clone(),
        })
    }

    /// The instance name given to `fmi3InstantiateCoSimulation`.
    pub fn name(&self) -> &str {
        &self.environment.name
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
        self.environment.sink.take()
    }

    fn log_call(&self, call: Arguments<'_>, status: sys::fmi3Status) {
        if self.log_calls {
            eprintln!(
                "[{}] {call} -> {}",
                self.environment.name,
                status_name(status)
            );
        }
    }

    #[inline(always)]
    fn check(&mut self, status: sys::fmi3Status, function: &'static str) -> Result<()> {
        if status == sys::fmi3Status_fmi3OK {
            Ok(())
        } else {
            self.status_error(status, function)
        }
    }

    #[cold]
    #[inline(never)]
    fn status_error(&mut self, status: sys::fmi3Status, function: &'static str) -> Result<()> {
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
            instance: &self.environment.name,
            sink: &self.environment.sink,
        }
    }

    /// `fmi3SetDebugLogging` for the given categories (all when empty).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        let owned = c_strings(categories);
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: the pointer array and strings outlive the call.
        let status = unsafe {
            (self.api.set_debug_logging)(self.instance, on, pointers.len(), pointers.as_ptr())
        };
        self.log_call(
            format_args!(
                "fmi3SetDebugLogging(loggingOn={on}, nCategories={}, categories={categories:?})",
                categories.len()
            ),
            status,
        );
        self.check(status, "fmi3SetDebugLogging")
    }

    /// Keeps the experiment for `fmi3EnterInitializationMode` (FMI 3.0 has no
    /// separate call); the instance's time becomes `start_time`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        self.experiment = (tolerance, start_time, stop_time);
        self.time = start_time;
        Ok(())
    }

    /// `fmi3EnterInitializationMode` with the experiment.
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        let (tolerance, start, stop) = self.experiment;
        // SAFETY: plain values.
        let status = unsafe {
            (self.api.enter_initialization_mode)(
                self.instance,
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

    /// A call that takes only the instance and, when it succeeds, moves it to
    /// `next`.
    fn instance_call(
        &mut self,
        f: unsafe extern "C" fn(sys::fmi3Instance) -> sys::fmi3Status,
        function: &'static str,
        next: State,
    ) -> Result<()> {
        // SAFETY: valid instance.
        let status = unsafe { f(self.instance) };
        self.log_call(format_args!("{function}()"), status);
        self.check(status, function)?;
        self.state = next;
        Ok(())
    }

    /// `fmi3ExitInitializationMode`: the instance is in Step Mode.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        self.instance_call(
            self.api.exit_initialization_mode,
            "fmi3ExitInitializationMode",
            State::Stepping,
        )
    }

    /// `fmi3Terminate`.
    pub fn terminate(&mut self) -> Result<()> {
        self.instance_call(self.api.terminate, "fmi3Terminate", State::Terminated)
    }

    /// `fmi3Reset`: back to the state after instantiation.
    pub fn reset(&mut self) -> Result<()> {
        self.instance_call(self.api.reset, "fmi3Reset", State::Instantiated)
    }

    /// `fmi3SetFloat64`.
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3SetFloat64", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.set_float64)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.data_check(status, "fmi3SetFloat64", vrs, &values)
    }

    /// `fmi3GetFloat64`.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3GetFloat64", vrs.len(), values.len()));
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.get_float64)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        self.data_check(status, "fmi3GetFloat64", vrs, &values)
    }

    fn is_enumeration(&self, vr: u32) -> bool {
        self.enumerations.binary_search(&vr).is_ok()
    }

    /// `fmi3SetInt32`; Enumerations with `fmi3SetInt64`.
    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3SetInt32", vrs.len(), values.len()));
        }
        if !self.enumerations.is_empty() && vrs.iter().any(|&vr| self.is_enumeration(vr)) {
            return self.set_with_enumerations(vrs, values);
        }
        self.set_int32(vrs, values)
    }

    /// `fmi3SetInt32` of values of equal length.
    #[inline(always)]
    fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.set_int32)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.data_check(status, "fmi3SetInt32", vrs, &values)
    }

    /// [`Instance::set_integer`] one by one, the Enumerations as Int64.
    #[inline(never)]
    fn set_with_enumerations(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        for (vr, &value) in vrs.iter().zip(values) {
            if self.is_enumeration(*vr) {
                let wide = [i64::from(value)];
                // SAFETY: one value reference, one value.
                let status =
                    unsafe { (self.api.set_int64)(self.instance, vr, 1, wide.as_ptr(), 1) };
                self.data_check(status, "fmi3SetInt64", std::slice::from_ref(vr), &wide)?;
            } else {
                self.set_int32(std::slice::from_ref(vr), &[value])?;
            }
        }
        Ok(())
    }

    /// `fmi3GetInt32`; Enumerations with `fmi3GetInt64`.
    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3GetInt32", vrs.len(), values.len()));
        }
        if !self.enumerations.is_empty() && vrs.iter().any(|&vr| self.is_enumeration(vr)) {
            return self.get_with_enumerations(vrs, values);
        }
        self.get_int32(vrs, values)
    }

    /// `fmi3GetInt32` of values of equal length.
    #[inline(always)]
    fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.get_int32)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        self.data_check(status, "fmi3GetInt32", vrs, &values)
    }

    /// [`Instance::get_integer`] one by one, the Enumerations as Int64.
    #[inline(never)]
    fn get_with_enumerations(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            if self.is_enumeration(*vr) {
                let mut wide = [0i64];
                // SAFETY: one value reference, one value.
                let status =
                    unsafe { (self.api.get_int64)(self.instance, vr, 1, wide.as_mut_ptr(), 1) };
                self.data_check(status, "fmi3GetInt64", std::slice::from_ref(vr), &wide)?;
                *value = i32::try_from(wide[0]).map_err(|_| {
                    Error::config(
                        format!("instance '{}': fmi3GetInt64", self.environment.name),
                        format!(
                            "enumeration value {} of value reference {vr} does not fit 32 bits",
                            wide[0]
                        ),
                    )
                })?;
            } else {
                self.get_int32(std::slice::from_ref(vr), std::slice::from_mut(value))?;
            }
        }
        Ok(())
    }

    /// `fmi3SetBoolean` (non-zero is true).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3SetBoolean", vrs.len(), values.len()));
        }
        if vrs.len() > STACK_BOOLEANS {
            return self.set_many_booleans(vrs, values);
        }
        let mut booleans = [false; STACK_BOOLEANS];
        self.set_boolean_through(vrs, values, &mut booleans[..vrs.len()])
    }

    /// [`Instance::set_boolean`] of more than [`STACK_BOOLEANS`] values.
    #[inline(never)]
    fn set_many_booleans(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        self.through_buffer(vrs.len(), |i, booleans| {
            i.set_boolean_through(vrs, values, booleans)
        })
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
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.set_boolean)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                booleans.as_ptr(),
                booleans.len(),
            )
        };
        self.data_check(status, "fmi3SetBoolean", vrs, &booleans)
    }

    /// `fmi3GetBoolean` (0 or 1).
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3GetBoolean", vrs.len(), values.len()));
        }
        if vrs.len() > STACK_BOOLEANS {
            return self.get_many_booleans(vrs, values);
        }
        let mut booleans = [false; STACK_BOOLEANS];
        self.get_boolean_through(vrs, values, &mut booleans[..vrs.len()])
    }

    /// [`Instance::get_boolean`] of more than [`STACK_BOOLEANS`] values.
    #[inline(never)]
    fn get_many_booleans(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        self.through_buffer(vrs.len(), |i, booleans| {
            i.get_boolean_through(vrs, values, booleans)
        })
    }

    /// Runs `call` with `n` Booleans of the instance's buffer as its C array.
    fn through_buffer(
        &mut self,
        n: usize,
        call: impl FnOnce(&mut Self, &mut [bool]) -> Result<()>,
    ) -> Result<()> {
        let mut booleans = std::mem::take(&mut self.booleans);
        booleans.clear();
        booleans.resize(n, false);
        let result = call(self, &mut booleans);
        self.booleans = booleans;
        result
    }

    /// `fmi3GetBoolean` with `booleans` (as long as `values`) as the C array.
    #[inline(always)]
    fn get_boolean_through(
        &mut self,
        vrs: &[u32],
        values: &mut [i32],
        booleans: &mut [bool],
    ) -> Result<()> {
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.data.get_boolean)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                booleans.as_mut_ptr(),
                booleans.len(),
            )
        };
        for (dst, &b) in values.iter_mut().zip(booleans.iter()) {
            *dst = i32::from(b);
        }
        self.data_check(status, "fmi3GetBoolean", vrs, &booleans)
    }

    /// The status of a get or set: one comparison when the call succeeded and
    /// calls are not logged.
    #[inline(always)]
    fn data_check(
        &mut self,
        status: sys::fmi3Status,
        function: &'static str,
        vrs: &[u32],
        values: &dyn Debug,
    ) -> Result<()> {
        if status == self.quiet_ok {
            Ok(())
        } else {
            self.data_call_end(status, function, vrs, values)
        }
    }

    /// [`Instance::data_check`] off the hot path: the call's log line, then the
    /// status.
    #[cold]
    #[inline(never)]
    fn data_call_end(
        &mut self,
        status: sys::fmi3Status,
        function: &'static str,
        vrs: &[u32],
        values: &dyn Debug,
    ) -> Result<()> {
        self.log_call(
            format_args!("{function}(valueReferences={vrs:?}, values={values:?})"),
            status,
        );
        self.check(status, function)
    }

    /// `fmi3SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self
                .caller()
                .length_mismatch("fmi3SetString", vrs.len(), values.len()));
        }
        let mut owned = Vec::with_capacity(values.len());
        for v in values {
            owned.push(CString::new(*v).map_err(|_| {
                Error::config(
                    format!("instance '{}': fmi3SetString", self.environment.name),
                    format!("string {v:?} contains a NUL character"),
                )
            })?);
        }
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements; the strings outlive the call.
        let status = unsafe {
            (self.api.set_string)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_ptr(),
                pointers.len(),
            )
        };
        self.log_call(
            format_args!("fmi3SetString(valueReferences={vrs:?}, values={values:?})"),
            status,
        );
        self.check(status, "fmi3SetString")
    }

    /// `fmi3GetString`: copies of the FMU's strings.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut pointers: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let status = unsafe {
            (self.api.get_string)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                pointers.as_mut_ptr(),
                pointers.len(),
            )
        };
        let values: Vec<String> = pointers
            .iter()
            .map(|&p| {
                if p.is_null() || status != sys::fmi3Status_fmi3OK {
                    String::new()
                } else {
                    // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        self.log_call(
            format_args!("fmi3GetString(valueReferences={vrs:?}, values={values:?})"),
            status,
        );
        self.check(status, "fmi3GetString")?;
        Ok(values)
    }

    /// Can this instance save and restore its state (canGetAndSetFMUState and the
    /// three functions present)?
    pub fn can_get_and_set_state(&self) -> bool {
        self.fmu.description().can_get_and_set_state
            && self.api.get_fmu_state.is_some()
            && self.api.set_fmu_state.is_some()
            && self.api.free_fmu_state.is_some()
    }

    fn state_fn_missing(&self, function: &'static str) -> Error {
        Error::Status {
            fmu: self.fmu.label(),
            instance: self.environment.name.clone(),
            function,
            status: "no result: the FMU does not support FMU states",
            time: None,
            log: FmuLog::default(),
        }
    }

    /// `fmi3GetFMUState`.
    pub fn get_fmu_state(&mut self) -> Result<FmuState> {
        let (true, Some(f)) = (self.can_get_and_set_state(), self.api.get_fmu_state) else {
            return Err(self.state_fn_missing("fmi3GetFMUState"));
        };
        let mut pointer: sys::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: valid instance and out-pointer (NULL asks for a new snapshot).
        let status = unsafe { f(self.instance, &mut pointer) };
        self.log_call(
            format_args!("fmi3GetFMUState(FMUState={pointer:p})"),
            status,
        );
        self.check(status, "fmi3GetFMUState")?;
        Ok(FmuState {
            pointer,
            time: self.time,
            state: self.state,
        })
    }

    /// `fmi3SetFMUState`: returns to a snapshot this instance took.
    pub fn set_fmu_state(&mut self, snapshot: &FmuState) -> Result<()> {
        let Some(f) = self.api.set_fmu_state else {
            return Err(self.state_fn_missing("fmi3SetFMUState"));
        };
        // SAFETY: valid instance; the snapshot came from this instance.
        let status = unsafe { f(self.instance, snapshot.pointer) };
        self.log_call(
            format_args!("fmi3SetFMUState(FMUState={:p})", snapshot.pointer),
            status,
        );
        self.check(status, "fmi3SetFMUState")?;
        self.time = snapshot.time;
        self.state = snapshot.state;
        Ok(())
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&mut self, snapshot: FmuState) -> Result<()> {
        let Some(f) = self.api.free_fmu_state else {
            return Err(self.state_fn_missing("fmi3FreeFMUState"));
        };
        let mut pointer = snapshot.pointer;
        // SAFETY: valid instance; the snapshot came from this instance.
        let status = unsafe { f(self.instance, &mut pointer) };
        self.log_call(
            format_args!("fmi3FreeFMUState(FMUState={:p})", snapshot.pointer),
            status,
        );
        self.check(status, "fmi3FreeFMUState")
    }

    /// Advances from the current communication point by `step`. `terminateSimulation`
    /// is reported as [`StepOutcome::Terminated`] at `lastSuccessfulTime`;
    /// `fmi3Discard` otherwise is an error that says it.
    #[inline]
    pub fn do_step(&mut self, step: f64) -> Result<StepOutcome> {
        let mut event = false;
        let mut terminate = false;
        let mut early = false;
        let mut last = f64::NAN;
        // SAFETY: valid instance and out-pointers.
        let status = unsafe {
            (self.data.do_step)(
                self.instance,
                self.time,
                step,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if status == self.quiet_ok && !(terminate | early) {
            self.time += step;
            return Ok(StepOutcome::Completed);
        }
        self.do_step_slow(status, step, [event, terminate, early], last)
    }

    /// Like [`Instance::do_step`] but with the communication point given.
    #[inline]
    pub fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.time = time;
        self.do_step(step)
    }

    #[cold]
    #[inline(never)]
    fn do_step_slow(
        &mut self,
        status: sys::fmi3Status,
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
                fmu: self.fmu.label(),
                instance: self.environment.name.clone(),
                function: "fmi3DoStep",
                time: self.time,
                last_successful_time: last,
                terminated: false,
                log: self.environment.sink.take(),
            });
        }
        self.check(status, "fmi3DoStep")?;
        self.time += step;
        Ok(StepOutcome::Completed)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        match self.state {
            State::Fatal => {}
            State::Initialization | State::Stepping => {
                // SAFETY: valid instance; terminate before free as the state machine asks.
                let status = unsafe { (self.api.terminate)(self.instance) };
                self.log_call(format_args!("fmi3Terminate()"), status);
                // SAFETY: as above, freed once.
                unsafe { (self.api.free_instance)(self.instance) };
                self.log_free();
            }
            State::Instantiated | State::Terminated | State::Error => {
                // SAFETY: valid instance, freed once.
                unsafe { (self.api.free_instance)(self.instance) };
                self.log_free();
            }
        }
    }
}

impl Instance {
    /// `fmi3FreeInstance` returns nothing: logged without a status.
    fn log_free(&self) {
        if self.log_calls {
            eprintln!("[{}] fmi3FreeInstance()", self.environment.name);
        }
    }
}
