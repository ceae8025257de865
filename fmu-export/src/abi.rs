//! The C side: every FMI 2.0 Co-Simulation and Model Exchange function,
//! generic over the model.
//!
//! Each entry converts its C arguments, rejects null and inconsistent ones, runs
//! the instance method inside `catch_unwind` (a panic must never cross into the
//! host simulator) and returns an `fmi2Status`. [`export_fmu!`](crate::export_fmu)
//! instantiates these for one model under the standard's symbol names.
//!
//! FMI 3.0 ([`abi3`](crate::abi3)) runs on the same machinery: the instance
//! check and panic guard, instantiation, the typed get/set bodies and the FMU
//! state functions take the name of the function they serve, so one body
//! answers `fmi2GetFMUstate` and `fmi3GetFMUState` alike (the C types of both
//! versions are the same: `void*` instances, `unsigned int` statuses).

// Raw dereferences inside the closures passed to `with` keep their own
// `unsafe` blocks and SAFETY notes, though the enclosing call is unsafe too.
#![allow(unused_unsafe)]

use std::ffi::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmi_sys::fmi2 as sys;

use crate::instance::{
    allowed, c_message, c_str, resource_dir_from_uri, FsmState, Instance, LogSink, Read, Status,
    TypeClass,
};
use crate::model::Model;

pub use sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2EventInfo, fmi2FMUstate,
    fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};

/// Marks a live instance; cleared on free so a stale pointer is refused.
pub(crate) const MAGIC: u64 = 0x464d_4932_4353_2131;

pub(crate) struct Handle<M: Model> {
    pub(crate) magic: u64,
    pub(crate) inner: Instance<M>,
}

pub(crate) const OK: fmi2Status = sys::fmi2Status_fmi2OK;
pub(crate) const ERROR: fmi2Status = sys::fmi2Status_fmi2Error;
const FATAL: fmi2Status = sys::fmi2Status_fmi2Fatal;

fn status(s: Status) -> fmi2Status {
    s as fmi2Status
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_owned()
    }
}

/// Runs `f` on the instance behind `c`, or refuses: null or stale pointer, or an
/// instance already in the fatal state. A panic in `f` is caught, logged, and
/// leaves the instance fatal.
///
/// # Safety
/// `c` must be null or a component returned by [`instantiate`] for the same `M`.
#[inline]
pub(crate) unsafe fn with<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: the caller passes a pointer from `instantiate`; the magic check
    // refuses one that was freed through `free_instance`.
    let handle = unsafe { &mut *(c as *mut Handle<M>) };
    if handle.magic != MAGIC {
        return ERROR;
    }
    if handle.inner.state() == FsmState::Fatal {
        return handle
            .inner
            .error(function, "the instance is in the fatal state") as fmi2Status;
    }
    guarded(&mut handle.inner, function, f)
}

/// `f` on `inst` with a panic caught, logged, and leaving the instance fatal.
#[inline]
pub(crate) fn guarded<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => status(s),
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            // Logging itself must not unwind into C either.
            let _ = catch_unwind(AssertUnwindSafe(|| inst.mark_fatal(function, &message)));
            FATAL
        }
    }
}

/// The instance behind `c` and the `n` value references at `vr`, for the
/// fast paths of the getters and setters: `None` unless `c` is a live
/// instance (the pointer checks of [`with`]), `n > 0` and neither `vr` nor
/// `value` (the values' array) is null. A call with no values at all takes
/// the checked path.
///
/// # Safety
/// As for [`with`]; `vr` null or pointing to `n` value references.
#[inline(always)]
pub(crate) unsafe fn live<'a, M: Model, T>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T,
) -> Option<(&'a mut Instance<M>, &'a [fmi2ValueReference])> {
    if c.is_null() || n == 0 || vr.is_null() || value.is_null() {
        return None;
    }
    // SAFETY: as in `with`.
    let handle = unsafe { &mut *(c as *mut Handle<M>) };
    if handle.magic != MAGIC {
        return None;
    }
    // SAFETY: the caller guarantees `n` value references.
    Some((&mut handle.inner, unsafe {
        std::slice::from_raw_parts(vr, n)
    }))
}

/// Slices from C array arguments; `None` when a pointer is null but `n > 0`.
///
/// # Safety
/// Non-null pointers must point to `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: the caller guarantees `n` valid elements.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// # Safety
/// Non-null pointers must point to `n` valid, writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: the caller guarantees `n` valid elements.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// Builds the log sink that forwards messages to the importer's variadic logger
/// through a `"%s"` format, so a message is never read as a format string.
fn log_sink(functions: &fmi2CallbackFunctions, name: &str) -> Option<LogSink> {
    let logger = functions.logger?;
    let env = functions.componentEnvironment as usize;
    let name = c_message(name);
    Some(Box::new(
        move |status: Status, category: &str, message: &str| {
            let category = c_message(category);
            let message = c_message(message);
            // SAFETY: the importer gave this logger and environment for the
            // instance's lifetime; all strings are NUL-terminated.
            unsafe {
                logger(
                    env as *mut c_void,
                    name.as_ptr(),
                    status as fmi2Status,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            }
        },
    ))
}

/// What an importer asks for at instantiation, its C arguments read.
pub(crate) struct Request<'a> {
    /// `fmi2Instantiate` or `fmi3InstantiateCoSimulation`, for messages.
    pub function: &'static str,
    /// The GUID (FMI 2.0) or instantiation token (FMI 3.0) of this binary.
    pub guid: &'static str,
    /// `None` when the pointer was null.
    pub name: Option<&'a str>,
    pub passed_guid: Option<&'a str>,
    pub resource_dir: Option<std::path::PathBuf>,
    pub sink: Option<LogSink>,
    pub logging_on: bool,
    pub model_exchange: bool,
    /// Why the interface asked for is not offered, if it is not.
    pub refusal: Option<String>,
}

/// An instance for `request`, or null after a log message saying why not.
pub(crate) fn create<M: Model>(request: Request) -> fmi2Component {
    let Request {
        function,
        guid,
        name,
        passed_guid,
        resource_dir,
        sink,
        logging_on,
        model_exchange,
        refusal,
    } = request;
    let refuse = |message: &str| {
        if let Some(sink) = &sink {
            sink(
                Status::Error,
                "logStatusError",
                &format!("{function}: {message}"),
            );
        }
        std::ptr::null_mut()
    };
    let name = match name {
        Some(n) if !n.is_empty() => n,
        _ => return refuse("instanceName is null or empty"),
    };
    if let Some(why) = refusal {
        return refuse(&why);
    }
    if passed_guid != Some(guid) {
        let other = passed_guid.unwrap_or("(null)");
        return refuse(&format!("GUID {other} does not match this binary's {guid}"));
    }
    let instance =
        Instance::<M>::new_for(name, guid, resource_dir, sink, logging_on, model_exchange);
    let handle = Box::new(Handle {
        magic: MAGIC,
        inner: instance,
    });
    Box::into_raw(handle) as fmi2Component
}

/// `f` with a panic caught: a null instance then.
pub(crate) fn catch_null(f: impl FnOnce() -> fmi2Component) -> fmi2Component {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// Arguments as for `fmi2Instantiate`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    guid: &'static str,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    catch_null(|| {
        // SAFETY: the importer passes null or a valid callback struct.
        let Some(functions) = (unsafe { functions.as_ref() }) else {
            return std::ptr::null_mut();
        };
        // SAFETY: null or NUL-terminated strings, per the standard.
        let (name, passed_guid, resources) = unsafe {
            (
                c_str(instance_name),
                c_str(fmu_guid),
                c_str(resource_location),
            )
        };
        let offers_me = !M::CONTINUOUS_STATES.is_empty();
        let model_exchange = fmu_type == sys::fmi2Type_fmi2ModelExchange;
        let refusal = match fmu_type {
            sys::fmi2Type_fmi2CoSimulation => None,
            sys::fmi2Type_fmi2ModelExchange if offers_me => None,
            _ if offers_me => Some(format!(
                "fmuType {fmu_type} is neither fmi2ModelExchange nor fmi2CoSimulation"
            )),
            _ => Some(format!(
                "fmuType {fmu_type}: {} supports Co-Simulation only",
                M::info().model_identifier
            )),
        };
        create::<M>(Request {
            function: "fmi2Instantiate",
            guid,
            sink: log_sink(functions, name.unwrap_or("")),
            name,
            passed_guid,
            resource_dir: resources.and_then(resource_dir_from_uri),
            logging_on: logging_on != 0,
            model_exchange,
            refusal,
        })
    })
}

/// # Safety
/// `c` must be null or a live component of model `M`.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see `with`.
        let handle = unsafe { &mut *(c as *mut Handle<M>) };
        if handle.magic != MAGIC {
            return;
        }
        handle.magic = 0;
        // SAFETY: the pointer came from `Box::into_raw` in `instantiate`.
        drop(unsafe { Box::from_raw(c as *mut Handle<M>) });
    }));
}

/// # Safety
/// Arguments as for `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    function: &'static str,
    c: fmi2Component,
    logging_on: bool,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `n` category pointers per the standard.
    let cats = unsafe { slice(categories, n) };
    unsafe {
        with::<M>(c, function, |inst| {
            let Some(cats) = cats else {
                return inst.error(function, "categories is null but nCategories > 0");
            };
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                // SAFETY: each category is null or NUL-terminated.
                match unsafe { c_str(p) } {
                    Some(s) => names.push(s),
                    None => return inst.error(function, "a category is null or not UTF-8"),
                }
            }
            inst.set_debug_logging(function, logging_on, &names)
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let stop = (stop_time_defined != 0).then_some(stop_time);
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |i| {
            i.setup_experiment("fmi2SetupExperiment", start_time, stop)
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode("fmi2EnterInitializationMode")
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn exit_initialization_mode<M: Model>(
    function: &'static str,
    c: fmi2Component,
) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.exit_initialization_mode(function)) }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn terminate<M: Model>(function: &'static str, c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.terminate(function)) }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn reset<M: Model>(function: &'static str, c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.reset(function)) }
}

/// Shared body of the typed getters: the common case inline as a leaf, one
/// pass that checks each value reference and reads its slot
/// ([`Instance::read_into`]); outputs to compute first, and everything else,
/// out of line.
///
/// # Safety
/// `vr` and `value` must point to `n` elements (or be null with `n == 0`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn get_values<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    class: TypeClass,
    time_vr: Option<u32>,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> fmi2Status {
    // SAFETY: per the function's contract.
    if let Some((inst, vrs)) = unsafe { live::<M, T>(c, vr, n, value) } {
        // SAFETY: `value` is not null and points to `n` elements.
        let out = unsafe { std::slice::from_raw_parts_mut(value, n) };
        match inst.read_into(class, vrs, out, &convert) {
            Read::Done => return OK,
            Read::Due => {
                return unsafe {
                    read_refreshed::<M, T>(c, function, class, time_vr, vr, n, value, convert)
                }
            }
            Read::Declined => {}
        }
    }
    unsafe { get_values_checked::<M, T>(c, function, class, time_vr, vr, n, value, convert) }
}

/// The common read when outputs are due: computed first (the outputs a step
/// deferred, as `Instance::get` would), under the guard of every model call,
/// then read as [`get_values`] does, or left to `Instance::get`. The
/// arguments of [`get_values`], so that it ends in a plain jump.
///
/// # Safety
/// As for [`get_values`], with `c` a live instance.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn read_refreshed<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    class: TypeClass,
    time_vr: Option<u32>,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> fmi2Status {
    // SAFETY: per the function's contract.
    if let Some((inst, vrs)) = unsafe { live::<M, T>(c, vr, n, value) } {
        // SAFETY: `value` is not null and points to `n` elements.
        let out = unsafe { std::slice::from_raw_parts_mut(value, n) };
        let s = guarded(inst, function, |i| {
            i.refresh_outputs();
            Status::Ok
        });
        if s != OK || inst.read_into(class, vrs, out, &convert) == Read::Done {
            return s;
        }
    }
    unsafe { get_values_checked::<M, T>(c, function, class, time_vr, vr, n, value, convert) }
}

/// [`get_values`] with every check and its error report.
///
/// # Safety
/// As for [`get_values`].
#[inline(never)]
#[allow(clippy::too_many_arguments)]
unsafe fn get_values_checked<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    class: TypeClass,
    time_vr: Option<u32>,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> fmi2Status {
    // SAFETY: per the function's contract.
    let (vrs, out) = unsafe { (slice(vr, n), slice_mut(value, n)) };
    unsafe {
        with::<M>(c, function, |inst| match (vrs, out) {
            (Some(vrs), Some(out)) => {
                inst.get(function, class, vrs, time_vr, |i, v| out[i] = convert(v))
            }
            _ => inst.error(function, "vr or value is null but nvr > 0"),
        })
    }
}

/// Shared body of the typed setters.
///
/// # Safety
/// As for [`get_values`].
#[inline]
pub(crate) unsafe fn set_values<M: Model, T: Copy>(
    c: fmi2Component,
    function: &'static str,
    class: TypeClass,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T,
    convert: impl Fn(T) -> f64,
) -> fmi2Status {
    // SAFETY: per the function's contract.
    let (vrs, vals) = unsafe { (slice(vr, n), slice(value, n)) };
    unsafe {
        with::<M>(c, function, |inst| match (vrs, vals) {
            (Some(vrs), Some(vals)) => inst.set(function, class, vrs, |i| convert(vals[i])),
            _ => inst.error(function, "vr or value is null but nvr > 0"),
        })
    }
}

/// # Safety
/// As for [`get_values`].
#[inline(always)]
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe { get_values::<M, _>(c, "fmi2GetReal", TypeClass::Real, None, vr, n, value, |v| v) }
}

/// # Safety
/// As for [`get_values`].
#[inline(always)]
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        get_values::<M, _>(
            c,
            "fmi2GetInteger",
            TypeClass::Integer,
            None,
            vr,
            n,
            value,
            |v| v as fmi2Integer,
        )
    }
}

/// # Safety
/// As for [`get_values`].
#[inline(always)]
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        get_values::<M, _>(
            c,
            "fmi2GetBoolean",
            TypeClass::Boolean,
            None,
            vr,
            n,
            value,
            |v| fmi2Boolean::from(v != 0.0),
        )
    }
}

/// # Safety
/// As for [`get_values`].
#[inline(always)]
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // The common case first, the inputs an importer sets every step: a small
    // leaf with no error machinery, which changes nothing when it declines.
    // SAFETY: per the function's contract.
    if let Some((inst, vrs)) = unsafe { live::<M, _>(c, vr, n, value) } {
        // SAFETY: `value` is not null and points to `n` elements.
        let vals = unsafe { std::slice::from_raw_parts(value, n) };
        if inst.set_real_inputs(vrs, vals) {
            return OK;
        }
    }
    unsafe { set_real_checked::<M>(c, vr, n, value) }
}

/// [`set_real`] with every check and its error report.
///
/// # Safety
/// As for [`get_values`].
#[inline(never)]
unsafe fn set_real_checked<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe { set_values::<M, _>(c, "fmi2SetReal", TypeClass::Real, vr, n, value, |v| v) }
}

/// # Safety
/// As for [`get_values`].
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        set_values::<M, _>(
            c,
            "fmi2SetInteger",
            TypeClass::Integer,
            vr,
            n,
            value,
            f64::from,
        )
    }
}

/// # Safety
/// As for [`get_values`].
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        set_values::<M, _>(c, "fmi2SetBoolean", TypeClass::Boolean, vr, n, value, |v| {
            f64::from(u8::from(v != 0))
        })
    }
}

/// These models have no String variables: any value reference is unknown.
///
/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn no_strings<M: Model>(
    c: fmi2Component,
    function: &'static str,
    n: usize,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if let Err(s) = inst.check_state(function, allowed::GET) {
                if function == "fmi2GetString" {
                    return s;
                }
            }
            if n == 0 {
                Status::Ok
            } else {
                inst.error(
                    function,
                    "unknown value reference: the model has no String variables",
                )
            }
        })
    }
}

/// # Safety
/// `state` must be null or writable.
pub unsafe fn get_fmu_state<M: Model>(
    function: &'static str,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if state.is_null() {
                return inst.error(function, "FMUstate is null");
            }
            // SAFETY: checked non-null; the importer owns the slot.
            let slot = unsafe { &mut *state };
            match inst.get_fmu_state(function, *slot as usize) {
                Ok(p) => {
                    *slot = p as fmi2FMUstate;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`]; the state is checked against the instance's own.
pub unsafe fn set_fmu_state<M: Model>(
    function: &'static str,
    c: fmi2Component,
    state: fmi2FMUstate,
) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.set_fmu_state(function, state as usize)) }
}

/// # Safety
/// `state` must be null or readable and writable.
pub unsafe fn free_fmu_state<M: Model>(
    function: &'static str,
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if state.is_null() {
                return Status::Ok;
            }
            // SAFETY: checked non-null.
            let slot = unsafe { &mut *state };
            let s = inst.free_fmu_state(function, *slot as usize);
            if s == Status::Ok {
                *slot = std::ptr::null_mut();
            }
            s
        })
    }
}

/// # Safety
/// `size` must be null or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    function: &'static str,
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if size.is_null() {
                return inst.error(function, "size is null");
            }
            match inst.serialize_fmu_state(function, state as usize) {
                Ok(bytes) => {
                    // SAFETY: checked non-null.
                    unsafe { *size = bytes.len() };
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `bytes` must be null or point to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    function: &'static str,
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: per the contract.
    let out = unsafe { slice_mut(bytes as *mut u8, size) };
    unsafe {
        with::<M>(c, function, |inst| {
            let Some(out) = out else {
                return inst.error(function, "serializedState is null");
            };
            match inst.serialize_fmu_state(function, state as usize) {
                Ok(data) if data.len() == out.len() => {
                    out.copy_from_slice(&data);
                    Status::Ok
                }
                Ok(data) => inst.error(
                    function,
                    format_args!(
                        "size {} differs from the state's serialized size {}",
                        out.len(),
                        data.len()
                    ),
                ),
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `bytes` must be null or point to `size` bytes; `state` null or writable.
pub unsafe fn deserialize_fmu_state<M: Model>(
    function: &'static str,
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: per the contract.
    let data = unsafe { slice(bytes as *const u8, size) };
    unsafe {
        with::<M>(c, function, |inst| {
            let Some(data) = data else {
                return inst.error(function, "serializedState is null");
            };
            if state.is_null() {
                return inst.error(function, "FMUstate is null");
            }
            // SAFETY: checked non-null.
            let slot = unsafe { &mut *state };
            match inst.deserialize_fmu_state(function, data, *slot as usize) {
                Ok(p) => {
                    *slot = p as fmi2FMUstate;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// A function this FMU does not support (its capability flag is false): it
/// returns `fmi2Error` with a log message, in every state it could be called in.
///
/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn unsupported<M: Model>(c: fmi2Component, function: &'static str) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            inst.error(
                function,
                "not supported by this FMU (see its capability flags)",
            )
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current: fmi2Real,
    step: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2DoStep";
    unsafe { with::<M>(c, F, |i| i.do_step(F, current, step)) }
}

/// # Safety
/// `value` must be null or writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        with::<M>(c, F, |inst| {
            if value.is_null() {
                return inst.error(F, "value is null");
            }
            if kind != sys::fmi2StatusKind_fmi2DoStepStatus {
                return inst.error(
                    F,
                    format_args!("status kind {kind} is not provided (only fmi2DoStepStatus)"),
                );
            }
            match inst.do_step_status() {
                Ok(s) => {
                    // SAFETY: checked non-null.
                    unsafe { *value = status(s) };
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `value` must be null or writable.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    unsafe {
        with::<M>(c, F, |inst| {
            if value.is_null() {
                return inst.error(F, "value is null");
            }
            if kind != sys::fmi2StatusKind_fmi2LastSuccessfulTime {
                return inst.error(
                    F,
                    format_args!(
                        "status kind {kind} is not provided (only fmi2LastSuccessfulTime)"
                    ),
                );
            }
            match inst.last_successful_time() {
                Ok(t) => {
                    // SAFETY: checked non-null.
                    unsafe { *value = t };
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `value` must be null or writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    unsafe {
        with::<M>(c, F, |inst| {
            if value.is_null() {
                return inst.error(F, "value is null");
            }
            if kind != sys::fmi2StatusKind_fmi2Terminated {
                return inst.error(
                    F,
                    format_args!("status kind {kind} is not provided (only fmi2Terminated)"),
                );
            }
            match inst.terminated_status() {
                Ok(t) => {
                    // SAFETY: checked non-null.
                    unsafe { *value = fmi2Boolean::from(t) };
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// Status kinds this FMU does not report through a typed getter.
///
/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn status_not_provided<M: Model>(
    c: fmi2Component,
    function: &'static str,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            inst.error(
                function,
                "no status of this type is provided (synchronous FMU)",
            )
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn set_time<M: Model>(
    function: &'static str,
    c: fmi2Component,
    time: fmi2Real,
) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.set_time(function, time)) }
}

/// # Safety
/// `x` must be null or point to `nx` elements.
pub unsafe fn set_continuous_states<M: Model>(
    function: &'static str,
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: per the contract.
    let x = unsafe { slice(x, nx) };
    unsafe {
        with::<M>(c, function, |inst| match x {
            Some(x) => inst.set_continuous_states(function, x),
            None => inst.error(function, "x is null but nx > 0"),
        })
    }
}

/// The body of the Model Exchange functions that fill an array of `n` reals.
///
/// # Safety
/// `out` must be null or point to `n` writable elements.
unsafe fn fill_reals<M: Model>(
    c: fmi2Component,
    function: &'static str,
    out: *mut fmi2Real,
    n: usize,
    fill: impl FnOnce(&mut Instance<M>, &mut [f64]) -> Status,
) -> fmi2Status {
    // SAFETY: per the contract.
    let out = unsafe { slice_mut(out, n) };
    unsafe {
        with::<M>(c, function, |inst| match out {
            Some(out) => fill(inst, out),
            None => inst.error(function, "the array is null but its length > 0"),
        })
    }
}

/// # Safety
/// `x` must be null or point to `nx` writable elements.
pub unsafe fn get_continuous_states<M: Model>(
    function: &'static str,
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe { fill_reals::<M>(c, function, x, nx, |i, x| i.continuous_states(function, x)) }
}

/// # Safety
/// `dx` must be null or point to `nx` writable elements.
pub unsafe fn get_derivatives<M: Model>(
    function: &'static str,
    c: fmi2Component,
    dx: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe { fill_reals::<M>(c, function, dx, nx, |i, dx| i.derivatives(function, dx)) }
}

/// # Safety
/// `nominals` must be null or point to `nx` writable elements.
pub unsafe fn get_nominals<M: Model>(
    function: &'static str,
    c: fmi2Component,
    nominals: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe { fill_reals::<M>(c, function, nominals, nx, |i, n| i.nominals(function, n)) }
}

/// # Safety
/// `indicators` must be null or point to `ni` writable elements.
pub unsafe fn get_event_indicators<M: Model>(
    function: &'static str,
    c: fmi2Component,
    indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe {
        fill_reals::<M>(c, function, indicators, ni, |i, z| {
            i.event_indicators(function, z.len())
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn enter_event_mode<M: Model>(function: &'static str, c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.enter_event_mode(function)) }
}

/// # Safety
/// `info` must be null or writable.
pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    unsafe {
        with::<M>(c, F, |inst| {
            if info.is_null() {
                return inst.error(F, "fmi2EventInfo is null");
            }
            match inst.new_discrete_states(F) {
                Ok(next) => {
                    // SAFETY: checked non-null; the importer owns the struct.
                    let info = unsafe { &mut *info };
                    info.newDiscreteStatesNeeded = 0;
                    info.terminateSimulation = 0;
                    info.nominalsOfContinuousStatesChanged = 0;
                    info.valuesOfContinuousStatesChanged = 0;
                    info.nextEventTimeDefined = fmi2Boolean::from(next.is_some());
                    info.nextEventTime = next.unwrap_or(0.0);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// # Safety
/// `c` as for [`free_instance`].
pub unsafe fn enter_continuous_time_mode<M: Model>(
    function: &'static str,
    c: fmi2Component,
) -> fmi2Status {
    unsafe { with::<M>(c, function, |i| i.enter_continuous_time_mode(function)) }
}

/// # Safety
/// The out-arguments must be null or writable.
/// (`B`: `fmi2Boolean` or `fmi3Boolean`.)
pub unsafe fn completed_integrator_step<M: Model, B: From<bool>>(
    function: &'static str,
    c: fmi2Component,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
) -> fmi2Status {
    unsafe {
        with::<M>(c, function, |inst| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return inst.error(function, "enterEventMode or terminateSimulation is null");
            }
            let s = inst.completed_integrator_step(function);
            if s == Status::Ok {
                // SAFETY: checked non-null.
                unsafe {
                    *enter_event_mode = B::from(false);
                    *terminate_simulation = B::from(false);
                }
            }
            s
        })
    }
}

/// `fmi2OK` for the tests that drive the ABI from Rust.
pub const STATUS_OK: fmi2Status = OK;
/// `fmi2Error`.
pub const STATUS_ERROR: fmi2Status = ERROR;
/// `fmi2Fatal`.
pub const STATUS_FATAL: fmi2Status = FATAL;
