//! The FMI 2.0 Co-Simulation function table of one loaded binary.
//!
//! The types are fmi-sys's header typedefs (`fmi2DoStepTYPE`, ...), so a signature
//! can never drift from the standard's headers.

use std::ffi::{c_char, CStr};
use std::path::Path;

use fmi_sys::fmi2 as sys;

use crate::error::{Error, Result};

/// The function type inside a header typedef `Option<unsafe extern "C" fn ...>`.
pub(crate) trait FnType {
    type Inner: Copy;
    fn get(self) -> Option<Self::Inner>;
}

impl<T: Copy> FnType for Option<T> {
    type Inner = T;
    fn get(self) -> Option<T> {
        self
    }
}

pub(crate) type F<T> = <T as FnType>::Inner;

/// Declares [`Api`] and the resolution of its functions from one list, so a field,
/// its header typedef and its symbol name cannot disagree.
macro_rules! function_table {
    (
        required { $($field:ident: $ty:ident = $name:literal,)* }
        optional { $($ofield:ident: $oty:ident = $oname:literal,)* }
    ) => {
        /// Resolved functions. The library handle is last so that it is closed after
        /// nothing can refer to its code any more.
        pub(crate) struct Api {
            $(pub $field: F<sys::$ty>,)*
            /// Only FMUs with canGetAndSetFMUstate must provide these.
            $(pub $ofield: Option<F<sys::$oty>>,)*
            _library: libloading::Library,
        }

        impl Api {
            /// Resolves every function of the table; a missing required one gives
            /// the names of all that are missing, in table order.
            fn resolve(library: libloading::Library) -> std::result::Result<Api, Vec<String>> {
                let mut missing: Vec<String> = Vec::new();
                $(let $field = symbol::<sys::$ty>(&library, $name, &mut missing);)*
                let ($(Some($field),)*) = ($($field,)*) else {
                    return Err(missing);
                };
                Ok(Api {
                    $($field,)*
                    $($ofield: optional::<sys::$oty>(&library, $oname),)*
                    _library: library,
                })
            }
        }
    };
}

function_table! {
    required {
        get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
        get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
        set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
        instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
        free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
        setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
        enter_initialization_mode: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
        exit_initialization_mode: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
        terminate: fmi2TerminateTYPE = "fmi2Terminate",
        reset: fmi2ResetTYPE = "fmi2Reset",
        get_real: fmi2GetRealTYPE = "fmi2GetReal",
        get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
        get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
        get_string: fmi2GetStringTYPE = "fmi2GetString",
        set_real: fmi2SetRealTYPE = "fmi2SetReal",
        set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
        set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
        set_string: fmi2SetStringTYPE = "fmi2SetString",
        do_step: fmi2DoStepTYPE = "fmi2DoStep",
        cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
        get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
        get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
        get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    }
    optional {
        get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
        set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
        free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    }
}

/// A required function, or `None` with its name added to `missing`.
fn symbol<T: FnType + Copy>(
    library: &libloading::Library,
    name: &str,
    missing: &mut Vec<String>,
) -> Option<T::Inner> {
    let found = optional::<T>(library, name);
    if found.is_none() {
        missing.push(name.to_owned());
    }
    found
}

/// A function the binary may lack.
fn optional<T: FnType + Copy>(library: &libloading::Library, name: &str) -> Option<T::Inner> {
    // SAFETY: `T` is the header typedef of the function named `name`.
    unsafe { library.get::<T>(name.as_bytes()) }
        .ok()
        .and_then(|s| (*s).get())
}

impl Api {
    /// Loads `binary` and resolves every function the importer calls; a missing
    /// one is an error that lists all that are missing.
    pub fn load(binary: &Path) -> Result<Api> {
        // SAFETY: loading a shared library runs its initializers; an FMU binary is
        // trusted code by the FMI standard's design.
        let library =
            unsafe { libloading::Library::new(binary) }.map_err(|e| Error::LoadBinary {
                path: binary.to_path_buf(),
                message: e.to_string(),
            })?;
        let api = Api::resolve(library).map_err(|symbols| Error::MissingSymbols {
            path: binary.to_path_buf(),
            symbols,
        })?;
        api.check_platform(binary)?;
        Ok(api)
    }

    /// The binary must report FMI version "2.0" and the "default" types platform.
    fn check_platform(&self, binary: &Path) -> Result<()> {
        // SAFETY: both functions take no argument and return a static C string.
        let version = c_text(unsafe { (self.get_version)() });
        let platform = c_text(unsafe { (self.get_types_platform)() });
        if version.as_deref() != Some("2.0") {
            return Err(Error::IncompatibleBinary {
                path: binary.to_path_buf(),
                message: format!(
                    "fmi2GetVersion returned {}, expected \"2.0\"",
                    describe(version.as_deref())
                ),
            });
        }
        if platform.as_deref() != Some("default") {
            return Err(Error::IncompatibleBinary {
                path: binary.to_path_buf(),
                message: format!(
                    "fmi2GetTypesPlatform returned {}, expected \"default\"",
                    describe(platform.as_deref())
                ),
            });
        }
        Ok(())
    }
}

fn describe(text: Option<&str>) -> String {
    match text {
        Some(t) => format!("\"{t}\""),
        None => "NULL".to_owned(),
    }
}

/// Copies a C string owned by the FMU, or `None` for NULL.
pub(crate) fn c_text(ptr: *const c_char) -> Option<String> {
    if ptr.is_null() {
        None
    } else {
        // SAFETY: a non-NULL string from the FMU is NUL-terminated (FMI 2.0, 2.1.3).
        Some(
            unsafe { CStr::from_ptr(ptr) }
                .to_string_lossy()
                .into_owned(),
        )
    }
}
