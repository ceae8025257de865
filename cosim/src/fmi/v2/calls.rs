//! Logging of every FMI call of an instance with its arguments and status, as
//! fmusim's `--log-fmi-calls` does: `fmi2DoStep(currentCommunicationPoint=0,
//! communicationStepSize=0.001, noSetFMUStatePriorToCurrentPoint=fmi2True) -> fmi2OK`.
//!
//! The data calls (get/set, `fmi2DoStep`) are logged by the wrappers below, which
//! take the place of the FMU's functions in the instance and receive the
//! [`CallLog`] in place of the component. The choice is made once, when the
//! instance is created: an instance that does not log calls the FMU's functions
//! directly, exactly as without this module.

use std::ffi::c_void;
use std::fmt::{Arguments, Display};

use fmi_sys::fmi2 as sys;

use super::functions::{Functions as Api, F};
use super::log::status_name;

/// The FMU's data functions and component behind the wrappers, and the name the
/// lines carry.
pub(crate) struct CallLog {
    pub(crate) component: sys::fmi2Component,
    pub(crate) name: String,
    pub(crate) fmu: DataFunctions,
}

/// The data functions an instance calls: the FMU's own, or the logging wrappers.
pub(crate) struct DataFunctions {
    pub(crate) set_real: F<sys::fmi2SetRealTYPE>,
    pub(crate) get_real: F<sys::fmi2GetRealTYPE>,
    pub(crate) set_integer: F<sys::fmi2SetIntegerTYPE>,
    pub(crate) get_integer: F<sys::fmi2GetIntegerTYPE>,
    pub(crate) set_boolean: F<sys::fmi2SetBooleanTYPE>,
    pub(crate) get_boolean: F<sys::fmi2GetBooleanTYPE>,
    pub(crate) do_step: F<sys::fmi2DoStepTYPE>,
}

impl DataFunctions {
    /// The FMU's own.
    pub(crate) fn of(api: &Api) -> DataFunctions {
        DataFunctions {
            set_real: api.set_real,
            get_real: api.get_real,
            set_integer: api.set_integer,
            get_integer: api.get_integer,
            set_boolean: api.set_boolean,
            get_boolean: api.get_boolean,
            do_step: api.do_step,
        }
    }
}

impl CallLog {
    /// Prints one call on stderr.
    pub(crate) fn line(&self, call: Arguments<'_>, status: sys::fmi2Status) {
        eprintln!("[{}] {call} -> {}", self.name, status_name(status));
    }

    /// The wrappers, to be called with `self` (boxed, so that its address stays
    /// put) as the component.
    pub(crate) fn wrappers() -> DataFunctions {
        DataFunctions {
            set_real,
            get_real,
            set_integer,
            get_integer,
            set_boolean,
            get_boolean,
            do_step,
        }
    }

    /// The address the wrappers are given as component: that of the boxed log,
    /// which stays put as long as the box lives.
    pub(crate) fn as_component(&self) -> sys::fmi2Component {
        (self as *const CallLog).cast_mut().cast::<c_void>()
    }
}

/// `fmi2True` or `fmi2False`.
pub(crate) fn boolean(b: sys::fmi2Boolean) -> &'static str {
    if b == 0 {
        "fmi2False"
    } else {
        "fmi2True"
    }
}

/// `{1, 2, 3}`: the `n` values at `p`.
///
/// # Safety
/// `p` points to `n` values (or `n` is 0).
unsafe fn list<T: Display>(p: *const T, n: usize) -> String {
    if n == 0 || p.is_null() {
        return "{}".to_owned();
    }
    // SAFETY: the caller's promise.
    let values = unsafe { std::slice::from_raw_parts(p, n) };
    let shown: Vec<String> = values.iter().map(ToString::to_string).collect();
    format!("{{{}}}", shown.join(", "))
}

/// A wrapper of a get or set function: calls the FMU's, then logs the call with
/// the values (for a get, those the FMU returned).
macro_rules! data_wrapper {
    ($wrapper:ident, $field:ident, $name:literal, $value:ty) => {
        /// # Safety
        /// `c` is the address of a live [`CallLog`]; the arrays hold `nvr` elements.
        unsafe extern "C" fn $wrapper(
            c: sys::fmi2Component,
            vr: *const sys::fmi2ValueReference,
            nvr: usize,
            value: $value,
        ) -> sys::fmi2Status {
            // SAFETY: the instance passes its boxed CallLog as the component.
            let log = unsafe { &*(c as *const CallLog) };
            // SAFETY: the arguments are the caller's, passed on unchanged.
            let status = unsafe { (log.fmu.$field)(log.component, vr, nvr, value) };
            // SAFETY: both arrays hold `nvr` elements.
            let (vrs, values) = unsafe { (list(vr, nvr), list(value as *const _, nvr)) };
            log.line(
                format_args!(
                    concat!($name, "(vr={}, nvr={}, value={})"),
                    vrs, nvr, values
                ),
                status,
            );
            status
        }
    };
}

data_wrapper!(set_real, set_real, "fmi2SetReal", *const sys::fmi2Real);
data_wrapper!(get_real, get_real, "fmi2GetReal", *mut sys::fmi2Real);
data_wrapper!(
    set_integer,
    set_integer,
    "fmi2SetInteger",
    *const sys::fmi2Integer
);
data_wrapper!(
    get_integer,
    get_integer,
    "fmi2GetInteger",
    *mut sys::fmi2Integer
);
data_wrapper!(
    set_boolean,
    set_boolean,
    "fmi2SetBoolean",
    *const sys::fmi2Boolean
);
data_wrapper!(
    get_boolean,
    get_boolean,
    "fmi2GetBoolean",
    *mut sys::fmi2Boolean
);

/// # Safety
/// `c` is the address of a live [`CallLog`].
unsafe extern "C" fn do_step(
    c: sys::fmi2Component,
    current_communication_point: sys::fmi2Real,
    communication_step_size: sys::fmi2Real,
    no_set_fmu_state_prior_to_current_point: sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: the instance passes its boxed CallLog as the component.
    let log = unsafe { &*(c as *const CallLog) };
    // SAFETY: plain values, passed on unchanged.
    let status = unsafe {
        (log.fmu.do_step)(
            log.component,
            current_communication_point,
            communication_step_size,
            no_set_fmu_state_prior_to_current_point,
        )
    };
    log.line(
        format_args!(
            "fmi2DoStep(currentCommunicationPoint={current_communication_point}, communicationStepSize={communication_step_size}, noSetFMUStatePriorToCurrentPoint={})",
            boolean(no_set_fmu_state_prior_to_current_point)
        ),
        status,
    );
    status
}
