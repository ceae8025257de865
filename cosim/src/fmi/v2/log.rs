//! The FMI 2.0 callbacks an instance is created with: the logger, which keeps the
//! FMU's messages for the errors that follow, and the memory functions.

use std::ffi::{c_char, c_int, c_void};

use fmi_sys::fmi2 as sys;

use super::functions::c_text;
use crate::error::LogRecord;
use crate::fmi::log::Environment;

/// The name of an `fmi2Status`, for messages.
pub(crate) fn status_name(status: sys::fmi2Status) -> &'static str {
    match status {
        sys::fmi2Status_fmi2OK => "fmi2OK",
        sys::fmi2Status_fmi2Warning => "fmi2Warning",
        sys::fmi2Status_fmi2Discard => "fmi2Discard",
        sys::fmi2Status_fmi2Error => "fmi2Error",
        sys::fmi2Status_fmi2Fatal => "fmi2Fatal",
        sys::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "an invalid status",
    }
}

fn lossy(ptr: *const c_char) -> String {
    c_text(ptr).unwrap_or_default()
}

/// Called by the C shim with the formatted message.
///
/// # Safety
/// `environment` is NULL or the `Environment` of a live instance; the strings are
/// NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn cosim_fmi2_log_message(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let record = LogRecord {
        instance: lossy(instance_name),
        status: status_name(status as sys::fmi2Status).to_owned(),
        category: lossy(category),
        message: lossy(message),
    };
    if environment.is_null() {
        eprintln!("{record}");
        return;
    }
    // SAFETY: the environment is the one the instance was created with; it lives
    // in a Box owned by the instance and outlives every call into the FMU.
    let env = unsafe { &*(environment as *const Environment) };
    env.sink.push(record);
}

extern "C" {
    fn cosim_fmi2_logger(
        environment: *mut c_void,
        instance_name: *const c_char,
        status: c_int,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

unsafe extern "C" fn allocate(count: usize, size: usize) -> *mut c_void {
    // SAFETY: plain C allocation, as the standard's examples do.
    unsafe { libc::calloc(count, size) }
}

unsafe extern "C" fn release(object: *mut c_void) {
    // SAFETY: `object` came from `allocate` (or is NULL).
    unsafe { libc::free(object) }
}

/// The callbacks of an instance whose messages go to `env`, its
/// `componentEnvironment`, which must outlive the instance, as must the returned
/// struct (the FMU may keep the pointer).
pub(crate) fn callbacks(env: &Environment) -> Box<sys::fmi2CallbackFunctions> {
    let environment = env.as_pointer();
    // SAFETY: the shim has the logger's C signature; fmi-sys declares the
    // parameter as `unsigned int` status, the shim as `int`: same size and
    // calling convention, and every status value fits both.
    let logger: sys::fmi2CallbackLogger = Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(
                *mut c_void,
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                ...
            ),
            unsafe extern "C" fn(
                sys::fmi2ComponentEnvironment,
                sys::fmi2String,
                sys::fmi2Status,
                sys::fmi2String,
                sys::fmi2String,
                ...
            ),
        >(cosim_fmi2_logger)
    });
    Box::new(sys::fmi2CallbackFunctions {
        logger,
        allocateMemory: Some(allocate),
        freeMemory: Some(release),
        stepFinished: None,
        componentEnvironment: environment,
    })
}
