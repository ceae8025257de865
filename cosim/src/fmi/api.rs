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

type F<T> = <T as FnType>::Inner;

/// Resolved functions. The library handle is last so that it is closed after
/// nothing can refer to its code any more.
pub(crate) struct Api {
    pub get_types_platform: F<sys::fmi2GetTypesPlatformTYPE>,
    pub get_version: F<sys::fmi2GetVersionTYPE>,
    pub set_debug_logging: F<sys::fmi2SetDebugLoggingTYPE>,
    pub instantiate: F<sys::fmi2InstantiateTYPE>,
    pub free_instance: F<sys::fmi2FreeInstanceTYPE>,
    pub setup_experiment: F<sys::fmi2SetupExperimentTYPE>,
    pub enter_initialization_mode: F<sys::fmi2EnterInitializationModeTYPE>,
    pub exit_initialization_mode: F<sys::fmi2ExitInitializationModeTYPE>,
    pub terminate: F<sys::fmi2TerminateTYPE>,
    pub reset: F<sys::fmi2ResetTYPE>,
    pub get_real: F<sys::fmi2GetRealTYPE>,
    pub get_integer: F<sys::fmi2GetIntegerTYPE>,
    pub get_boolean: F<sys::fmi2GetBooleanTYPE>,
    pub get_string: F<sys::fmi2GetStringTYPE>,
    pub set_real: F<sys::fmi2SetRealTYPE>,
    pub set_integer: F<sys::fmi2SetIntegerTYPE>,
    pub set_boolean: F<sys::fmi2SetBooleanTYPE>,
    pub set_string: F<sys::fmi2SetStringTYPE>,
    pub do_step: F<sys::fmi2DoStepTYPE>,
    pub cancel_step: F<sys::fmi2CancelStepTYPE>,
    pub get_status: F<sys::fmi2GetStatusTYPE>,
    pub get_real_status: F<sys::fmi2GetRealStatusTYPE>,
    pub get_boolean_status: F<sys::fmi2GetBooleanStatusTYPE>,
    /// Only FMUs with canGetAndSetFMUstate must provide these.
    pub get_fmu_state: Option<F<sys::fmi2GetFMUstateTYPE>>,
    pub set_fmu_state: Option<F<sys::fmi2SetFMUstateTYPE>>,
    pub free_fmu_state: Option<F<sys::fmi2FreeFMUstateTYPE>>,
    _library: libloading::Library,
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
        let mut missing: Vec<String> = Vec::new();

        fn symbol<T: FnType + Copy>(
            library: &libloading::Library,
            name: &str,
            missing: &mut Vec<String>,
        ) -> Option<T::Inner> {
            // SAFETY: `T` is the header typedef of the function named `name`.
            let found = unsafe { library.get::<T>(name.as_bytes()) }
                .ok()
                .and_then(|s| (*s).get());
            if found.is_none() {
                missing.push(name.to_owned());
            }
            found
        }
        fn optional<T: FnType + Copy>(
            library: &libloading::Library,
            name: &str,
        ) -> Option<T::Inner> {
            // SAFETY: as in `symbol`.
            unsafe { library.get::<T>(name.as_bytes()) }
                .ok()
                .and_then(|s| (*s).get())
        }

        macro_rules! required {
            ($ty:ident, $name:literal) => {
                symbol::<sys::$ty>(&library, $name, &mut missing)
            };
        }
        let get_types_platform = required!(fmi2GetTypesPlatformTYPE, "fmi2GetTypesPlatform");
        let get_version = required!(fmi2GetVersionTYPE, "fmi2GetVersion");
        let set_debug_logging = required!(fmi2SetDebugLoggingTYPE, "fmi2SetDebugLogging");
        let instantiate = required!(fmi2InstantiateTYPE, "fmi2Instantiate");
        let free_instance = required!(fmi2FreeInstanceTYPE, "fmi2FreeInstance");
        let setup_experiment = required!(fmi2SetupExperimentTYPE, "fmi2SetupExperiment");
        let enter_init = required!(
            fmi2EnterInitializationModeTYPE,
            "fmi2EnterInitializationMode"
        );
        let exit_init = required!(fmi2ExitInitializationModeTYPE, "fmi2ExitInitializationMode");
        let terminate = required!(fmi2TerminateTYPE, "fmi2Terminate");
        let reset = required!(fmi2ResetTYPE, "fmi2Reset");
        let get_real = required!(fmi2GetRealTYPE, "fmi2GetReal");
        let get_integer = required!(fmi2GetIntegerTYPE, "fmi2GetInteger");
        let get_boolean = required!(fmi2GetBooleanTYPE, "fmi2GetBoolean");
        let get_string = required!(fmi2GetStringTYPE, "fmi2GetString");
        let set_real = required!(fmi2SetRealTYPE, "fmi2SetReal");
        let set_integer = required!(fmi2SetIntegerTYPE, "fmi2SetInteger");
        let set_boolean = required!(fmi2SetBooleanTYPE, "fmi2SetBoolean");
        let set_string = required!(fmi2SetStringTYPE, "fmi2SetString");
        let do_step = required!(fmi2DoStepTYPE, "fmi2DoStep");
        let cancel_step = required!(fmi2CancelStepTYPE, "fmi2CancelStep");
        let get_status = required!(fmi2GetStatusTYPE, "fmi2GetStatus");
        let get_real_status = required!(fmi2GetRealStatusTYPE, "fmi2GetRealStatus");
        let get_boolean_status = required!(fmi2GetBooleanStatusTYPE, "fmi2GetBooleanStatus");

        let (
            Some(get_types_platform),
            Some(get_version),
            Some(set_debug_logging),
            Some(instantiate),
            Some(free_instance),
            Some(setup_experiment),
            Some(enter_initialization_mode),
            Some(exit_initialization_mode),
            Some(terminate),
            Some(reset),
            Some(get_real),
            Some(get_integer),
            Some(get_boolean),
            Some(get_string),
            Some(set_real),
            Some(set_integer),
            Some(set_boolean),
            Some(set_string),
            Some(do_step),
            Some(cancel_step),
            Some(get_status),
            Some(get_real_status),
            Some(get_boolean_status),
        ) = (
            get_types_platform,
            get_version,
            set_debug_logging,
            instantiate,
            free_instance,
            setup_experiment,
            enter_init,
            exit_init,
            terminate,
            reset,
            get_real,
            get_integer,
            get_boolean,
            get_string,
            set_real,
            set_integer,
            set_boolean,
            set_string,
            do_step,
            cancel_step,
            get_status,
            get_real_status,
            get_boolean_status,
        )
        else {
            return Err(Error::MissingSymbols {
                path: binary.to_path_buf(),
                symbols: missing,
            });
        };

        let api = Api {
            get_types_platform,
            get_version,
            set_debug_logging,
            instantiate,
            free_instance,
            setup_experiment,
            enter_initialization_mode,
            exit_initialization_mode,
            terminate,
            reset,
            get_real,
            get_integer,
            get_boolean,
            get_string,
            set_real,
            set_integer,
            set_boolean,
            set_string,
            do_step,
            cancel_step,
            get_status,
            get_real_status,
            get_boolean_status,
            get_fmu_state: optional::<sys::fmi2GetFMUstateTYPE>(&library, "fmi2GetFMUstate"),
            set_fmu_state: optional::<sys::fmi2SetFMUstateTYPE>(&library, "fmi2SetFMUstate"),
            free_fmu_state: optional::<sys::fmi2FreeFMUstateTYPE>(&library, "fmi2FreeFMUstate"),
            _library: library,
        };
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
