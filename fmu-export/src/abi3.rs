//! The C side of FMI 3.0 Co-Simulation: the instance, state table, argument
//! checks and panic guard of [`abi`](crate::abi), behind FMI 3.0's arguments,
//! types and out-arguments. [`export_fmu!`](crate::export_fmu) instantiates
//! these under the standard's symbol names.
//!
//! FMI 3.0 exchanges Real variables as `Float64`, Integer ones as `Int32`,
//! Enumerations as `Int64` and Booleans as `Boolean`; a getter or setter of any
//! other type names the value reference it was given and fails. Functions of
//! Model Exchange, Scheduled Execution, event mode and clocks fail with a log
//! message: the modelDescription declares none of them.

#![allow(unused_unsafe)]

use std::ffi::c_char;
use std::path::PathBuf;

use fmi_sys::fmi3 as sys;

use crate::abi::{self, catch_null, create, get_values, live, set_values, slice, with, Request};
use crate::instance::{c_message, c_str, LogSink, Status, TypeClass};
use crate::model::Model;

pub use sys::{
    fmi3Binary, fmi3Boolean, fmi3Byte, fmi3Clock, fmi3DependencyKind, fmi3FMUState, fmi3Float32,
    fmi3Float64, fmi3Instance, fmi3InstanceEnvironment, fmi3Int16, fmi3Int32, fmi3Int64, fmi3Int8,
    fmi3IntermediateUpdateCallback, fmi3IntervalQualifier, fmi3LogMessageCallback, fmi3Status,
    fmi3String, fmi3UInt16, fmi3UInt32, fmi3UInt64, fmi3UInt8, fmi3ValueReference,
};

/// The value reference of `time`, the one independent variable FMI 3.0 requires:
/// the first after the table's, so every table reference keeps its number.
pub fn time_vr<M: Model>() -> u32 {
    M::info().variables.len() as u32
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The log sink over FMI 3.0's logger, which takes the message as it is.
fn log_sink(env: fmi3InstanceEnvironment, logger: fmi3LogMessageCallback) -> Option<LogSink> {
    let logger = logger?;
    let env = env as usize;
    Some(Box::new(
        move |status: Status, category: &str, message: &str| {
            let category = c_message(category);
            let message = c_message(message);
            // SAFETY: the importer gave this logger and environment for the
            // instance's lifetime; both strings are NUL-terminated.
            unsafe {
                logger(
                    env as fmi3InstanceEnvironment,
                    status as fmi3Status,
                    category.as_ptr(),
                    message.as_ptr(),
                )
            }
        },
    ))
}

/// `fmi3InstantiateCoSimulation`, or with `model_exchange`
/// `fmi3InstantiateModelExchange` (refused unless the model has continuous states).
///
/// # Safety
/// Arguments as for `fmi3InstantiateCoSimulation`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    model_exchange: bool,
    token: &'static str,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    logging_on: bool,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
) -> fmi3Instance {
    catch_null(|| {
        // SAFETY: null or NUL-terminated strings, per the standard.
        let (name, passed, resources) = unsafe {
            (
                c_str(instance_name),
                c_str(instantiation_token),
                c_str(resource_path),
            )
        };
        let function = if model_exchange {
            "fmi3InstantiateModelExchange"
        } else {
            "fmi3InstantiateCoSimulation"
        };
        let refusal = (model_exchange && M::CONTINUOUS_STATES.is_empty()).then(|| {
            format!(
                "{} does not provide Model Exchange, only Co-Simulation",
                M::info().model_identifier
            )
        });
        create::<M>(Request {
            function,
            guid: token,
            name,
            passed_guid: passed,
            resource_dir: resources.filter(|p| !p.is_empty()).map(PathBuf::from),
            sink: log_sink(env, logger),
            logging_on,
            model_exchange,
            refusal,
        })
    })
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`:
/// null, after a log message naming the interface this FMU lacks.
///
/// # Safety
/// `logger` null or a valid logger for `env`.
pub unsafe fn refuse_instantiation<M: Model>(
    function: &'static str,
    interface: &str,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
) -> fmi3Instance {
    catch_null(|| {
        if let Some(sink) = log_sink(env, logger) {
            sink(
                Status::Error,
                "logStatusError",
                &format!(
                    "{function}: {} does not provide {interface}, only Co-Simulation",
                    M::info().model_identifier
                ),
            );
        }
        std::ptr::null_mut()
    })
}

/// `fmi3UpdateDiscreteStates`: FMI 2.0's `fmi2NewDiscreteStates` with one
/// out-argument each.
///
/// # Safety
/// The out-arguments must be null or writable.
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    out: [*mut fmi3Boolean; 5],
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        with::<M>(c, F, |inst| {
            if out.iter().any(|p| p.is_null()) || next_event_time.is_null() {
                return inst.error(F, "an out-argument is null");
            }
            match inst.new_discrete_states(F) {
                Ok(next) => {
                    // SAFETY: checked non-null; the importer owns them.
                    unsafe {
                        for p in &out[..4] {
                            **p = false;
                        }
                        *out[4] = next.is_some();
                        *next_event_time = next.unwrap_or(0.0);
                    }
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators`
/// (`states` false): for a Model Exchange instance.
///
/// # Safety
/// `n` must be null or writable.
pub unsafe fn number_of<M: Model>(
    function: &'static str,
    c: fmi3Instance,
    states: bool,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if n.is_null() {
                return inst.error(function, "the out-argument is null");
            }
            if !inst.is_model_exchange() {
                return inst.error(function, "not a Model Exchange instance");
            }
            let count = if states {
                M::CONTINUOUS_STATES.len()
            } else {
                0
            };
            // SAFETY: checked non-null.
            unsafe { *n = count };
            Status::Ok
        })
    }
}

/// `fmi3EnterInitializationMode`: the experiment (FMI 2.0's
/// `fmi2SetupExperiment`) and the change of state, checked alike.
///
/// # Safety
/// `c` null or an instance of `M`.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    start_time: fmi3Float64,
    stop_time_defined: bool,
    stop_time: fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3EnterInitializationMode";
    let stop = stop_time_defined.then_some(stop_time);
    unsafe {
        with::<M>(c, F, |i| match i.setup_experiment(F, start_time, stop) {
            Status::Ok => i.enter_initialization_mode(F),
            refused => refused,
        })
    }
}

/// The getters' and setters' `nValues` must equal `nValueReferences`: every
/// variable of these models is a scalar.
///
/// # Safety
/// `c` null or an instance of `M`.
#[cold]
#[inline(never)]
unsafe fn count_mismatch<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    n_vr: usize,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with::<M>(c, function, |i| {
            i.error(
                function,
                format_args!(
                    "nValues {n_values} differs from nValueReferences {n_vr} (all variables are scalars)"
                ),
            )
        })
    }
}

/// # Safety
/// `vr` and `value` point to `n` elements (or `n == 0`).
#[inline(always)]
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetFloat64";
    if n_values != n {
        return unsafe { count_mismatch::<M>(c, F, n, n_values) };
    }
    let time = Some(time_vr::<M>());
    unsafe { get_values::<M, _>(c, F, TypeClass::Float64, time, vr, n, value, |v| v) }
}

/// # Safety
/// As for [`get_float64`].
#[inline(always)]
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetInt32";
    if n_values != n {
        return unsafe { count_mismatch::<M>(c, F, n, n_values) };
    }
    unsafe { get_values::<M, _>(c, F, TypeClass::Int32, None, vr, n, value, |v| v as i32) }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetInt64";
    if n_values != n {
        return unsafe { count_mismatch::<M>(c, F, n, n_values) };
    }
    unsafe { get_values::<M, _>(c, F, TypeClass::Int64, None, vr, n, value, |v| v as i64) }
}

/// # Safety
/// As for [`get_float64`].
#[inline(always)]
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetBoolean";
    if n_values != n {
        return unsafe { count_mismatch::<M>(c, F, n, n_values) };
    }
    unsafe { get_values::<M, _>(c, F, TypeClass::Boolean3, None, vr, n, value, |v| v != 0.0) }
}

/// # Safety
/// As for [`get_float64`].
#[inline(always)]
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // The inputs an importer sets every step, as `abi::set_real` does.
    // SAFETY: per the function's contract.
    if let (Some((inst, vrs)), true) = (unsafe { live::<M, _>(c, vr, n, value) }, n_values == n) {
        // SAFETY: `value` is not null and points to `n` elements.
        let vals = unsafe { std::slice::from_raw_parts(value, n) };
        if inst.set_real_inputs(vrs, vals) {
            return abi::OK;
        }
    }
    unsafe { set_float64_checked::<M>(c, vr, n, value, n_values) }
}

/// [`set_float64`] with every check and its error report; its arguments in
/// the same order, so the fast path ends in a plain jump.
///
/// # Safety
/// As for [`get_float64`].
#[inline(never)]
unsafe fn set_float64_checked<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetFloat64";
    unsafe { set_checked::<M, _>(c, F, TypeClass::Float64, vr, n, value, n_values, |v| v) }
}

/// A setter with every check and its error report.
///
/// # Safety
/// As for [`get_float64`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn set_checked<M: Model, T: Copy>(
    c: fmi3Instance,
    function: &'static str,
    class: TypeClass,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const T,
    n_values: usize,
    convert: impl Fn(T) -> f64,
) -> fmi3Status {
    if n_values != n {
        return unsafe { count_mismatch::<M>(c, function, n, n_values) };
    }
    unsafe { set_values::<M, T>(c, function, class, vr, n, value, convert) }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_checked::<M, _>(
            c,
            "fmi3SetInt32",
            TypeClass::Int32,
            vr,
            n,
            value,
            n_values,
            f64::from,
        )
    }
}

/// Enumeration values beyond `i32` are no item, and stay so as `f64`.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_checked::<M, _>(
            c,
            "fmi3SetInt64",
            TypeClass::Int64,
            vr,
            n,
            value,
            n_values,
            |v| v as f64,
        )
    }
}

/// Reads the values as bytes: a C `bool` other than 0 or 1 is true, not
/// undefined behaviour.
///
/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let bytes = value as *const u8;
    unsafe {
        set_checked::<M, u8>(
            c,
            "fmi3SetBoolean",
            TypeClass::Boolean3,
            vr,
            n,
            bytes,
            n_values,
            |v| f64::from(u8::from(v != 0)),
        )
    }
}

/// A getter or setter of a type no variable has (`Float32`, the 8-, 16- and
/// unsigned integers, `String`, `Binary`, `Clock`): an error naming the first
/// value reference and what it is.
///
/// # Safety
/// `vr` points to `n` value references (or `n == 0`).
pub unsafe fn no_variable_of_type<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    n: usize,
) -> fmi3Status {
    // SAFETY: per the function's contract.
    let vrs = unsafe { slice(vr, n) };
    unsafe {
        with::<M>(c, function, |inst| match vrs {
            Some(vrs) => inst.no_variable_of_type(function, type_name, vrs, time_vr::<M>()),
            None => inst.error(function, "valueReferences is null but nValueReferences > 0"),
        })
    }
}

/// `fmi3DoStep`: the step and its out-arguments. These FMUs never need event
/// handling, never end the simulation and never return early.
///
/// # Safety
/// The out-pointers null or writable.
#[allow(clippy::too_many_arguments)]
#[inline]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    current: fmi3Float64,
    step: fmi3Float64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    unsafe {
        with::<M>(c, F, |i| {
            // The constant out-arguments are written as their pointers are
            // checked, before the step: one test and one store each.
            for p in [event_handling_needed, terminate_simulation, early_return] {
                // SAFETY: null or writable; the importer owns it.
                match unsafe { p.as_mut() } {
                    Some(p) => *p = false,
                    None => return out_argument_null(i),
                }
            }
            // SAFETY: as above.
            let Some(last_successful_time) = (unsafe { last_successful_time.as_mut() }) else {
                return out_argument_null(i);
            };
            let s = i.do_step(F, current, step);
            *last_successful_time = i.time();
            s
        })
    }
}

#[cold]
fn out_argument_null<M: Model>(i: &mut crate::instance::Instance<M>) -> Status {
    i.error(
        "fmi3DoStep",
        "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is null",
    )
}

/// A function this FMU does not provide, with the reason in the log.
///
/// # Safety
/// `c` null or an instance of `M`.
pub unsafe fn not_provided<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    why: &'static str,
) -> fmi3Status {
    unsafe { with::<M>(c, function, |inst| inst.error(function, why)) }
}

/// Why an FMI 3.0 function is not provided, per group.
pub mod why {
    pub const EVENT_MODE: &str = "this FMU has no event mode (hasEventMode = false)";
    pub const CLOCKS: &str = "this FMU has no clocks";
    pub const SCHEDULED: &str = "this FMU offers no Scheduled Execution";
    pub const CONFIGURATION: &str = "this FMU has no structural parameters to configure";
    pub const DERIVATIVES: &str =
        "this FMU provides no partial derivatives (providesDirectionalDerivatives and providesAdjointDerivatives = false)";
    pub const DEPENDENCIES: &str =
        "this FMU provides no per-element dependencies (providesPerElementDependencies = false); its ModelStructure lists them";
    pub const OUTPUT_DERIVATIVES: &str =
        "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)";
}
