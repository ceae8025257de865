//! The FMI 2.0 Co-Simulation function table of one loaded binary: every function
//! the standard declares for the interface, resolved once when the binary is loaded.
//!
//! The field types are fmi-sys's header typedefs (`fmi2DoStepTYPE`, ...), so a
//! signature can never drift from the standard's headers, and each field is the bare
//! function pointer: a call through the table is one indirect call. Each function is
//! marked required or optional; the table's [`Requirement`] decides what an optional
//! one is: [`Lenient`] (the importer's) keeps it as an `Option`, [`Strict`] requires
//! it like the others.

use std::path::Path;

use fmi_sys::fmi2 as sys;

use crate::error::{Error, Result};

pub(crate) use crate::fmi::table::c_text;
use crate::fmi::table::{function_table, quoted};
pub use crate::fmi::table::{FnType, Lenient, Requirement, Strict, F};

// Required: what the importer calls on every FMU. Optional: the FMU state (only
// FMUs with canGetAndSetFMUstate must implement it), its serialization, the
// derivatives, and the Integer and String status queries the importer never makes.
function_table! {
    required get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    required get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    required set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    required instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    required free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    required setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    required enter_initialization_mode: fmi2EnterInitializationModeTYPE = "fmi2EnterInitializationMode",
    required exit_initialization_mode: fmi2ExitInitializationModeTYPE = "fmi2ExitInitializationMode",
    required terminate: fmi2TerminateTYPE = "fmi2Terminate",
    required reset: fmi2ResetTYPE = "fmi2Reset",
    required get_real: fmi2GetRealTYPE = "fmi2GetReal",
    required get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    required get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    required get_string: fmi2GetStringTYPE = "fmi2GetString",
    required set_real: fmi2SetRealTYPE = "fmi2SetReal",
    required set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    required set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    required set_string: fmi2SetStringTYPE = "fmi2SetString",
    optional get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    optional set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    optional free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    optional serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    optional serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    optional deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    optional get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    optional set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    optional get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    required do_step: fmi2DoStepTYPE = "fmi2DoStep",
    required cancel_step: fmi2CancelStepTYPE = "fmi2CancelStep",
    required get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    required get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    optional get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    required get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    optional get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}

impl<R: Requirement> Functions<R> {
    /// Loads `binary` and resolves the table. A missing function the table needs is
    /// an error that names all that are missing; the binary must report FMI version
    /// "2.0" and the "default" types platform.
    pub fn load(binary: &Path) -> Result<Self> {
        let functions = Self::open(binary)?;
        functions.check_platform(binary)?;
        Ok(functions)
    }

    /// The binary must report FMI version "2.0" and the "default" types platform.
    fn check_platform(&self, binary: &Path) -> Result<()> {
        // SAFETY: both functions take no argument and return a static C string.
        let reported = [
            (
                "fmi2GetVersion",
                c_text(unsafe { (self.get_version)() }),
                "2.0",
            ),
            (
                "fmi2GetTypesPlatform",
                c_text(unsafe { (self.get_types_platform)() }),
                "default",
            ),
        ];
        for (function, text, expected) in reported {
            if text.as_deref() != Some(expected) {
                return Err(Error::IncompatibleBinary {
                    path: binary.to_path_buf(),
                    message: format!(
                        "{function} returned {}, expected \"{expected}\"",
                        quoted(text.as_deref())
                    ),
                });
            }
        }
        Ok(())
    }
}
