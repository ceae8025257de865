//! The FMI 3.0 Co-Simulation function table of one loaded binary: the functions the
//! importer calls, resolved once when the binary is loaded (fmi-sys's header
//! typedefs, so a signature cannot drift from the standard's headers).

use std::path::Path;

use fmi_sys::fmi3 as sys;

use crate::error::{Error, Result};
use crate::fmi::table::{c_text, function_table, quoted};
pub use crate::fmi::table::{Lenient, Requirement, Strict, F};

// Required: what the importer calls on every FMU. Optional: the FMU state and its
// serialization (only FMUs with canGetAndSetFMUState, canSerializeFMUState must
// implement them).
function_table! {
    required get_version: fmi3GetVersionTYPE = "fmi3GetVersion",
    required set_debug_logging: fmi3SetDebugLoggingTYPE = "fmi3SetDebugLogging",
    required instantiate_co_simulation: fmi3InstantiateCoSimulationTYPE = "fmi3InstantiateCoSimulation",
    required free_instance: fmi3FreeInstanceTYPE = "fmi3FreeInstance",
    required enter_initialization_mode: fmi3EnterInitializationModeTYPE = "fmi3EnterInitializationMode",
    required exit_initialization_mode: fmi3ExitInitializationModeTYPE = "fmi3ExitInitializationMode",
    required terminate: fmi3TerminateTYPE = "fmi3Terminate",
    required reset: fmi3ResetTYPE = "fmi3Reset",
    required get_float64: fmi3GetFloat64TYPE = "fmi3GetFloat64",
    required set_float64: fmi3SetFloat64TYPE = "fmi3SetFloat64",
    required get_int32: fmi3GetInt32TYPE = "fmi3GetInt32",
    required set_int32: fmi3SetInt32TYPE = "fmi3SetInt32",
    required get_int64: fmi3GetInt64TYPE = "fmi3GetInt64",
    required set_int64: fmi3SetInt64TYPE = "fmi3SetInt64",
    required get_boolean: fmi3GetBooleanTYPE = "fmi3GetBoolean",
    required set_boolean: fmi3SetBooleanTYPE = "fmi3SetBoolean",
    required get_string: fmi3GetStringTYPE = "fmi3GetString",
    required set_string: fmi3SetStringTYPE = "fmi3SetString",
    required do_step: fmi3DoStepTYPE = "fmi3DoStep",
    optional get_fmu_state: fmi3GetFMUStateTYPE = "fmi3GetFMUState",
    optional set_fmu_state: fmi3SetFMUStateTYPE = "fmi3SetFMUState",
    optional free_fmu_state: fmi3FreeFMUStateTYPE = "fmi3FreeFMUState",
    optional serialized_fmu_state_size: fmi3SerializedFMUStateSizeTYPE = "fmi3SerializedFMUStateSize",
    optional serialize_fmu_state: fmi3SerializeFMUStateTYPE = "fmi3SerializeFMUState",
    optional deserialize_fmu_state: fmi3DeserializeFMUStateTYPE = "fmi3DeserializeFMUState",
}

impl<R: Requirement> Functions<R> {
    /// Loads `binary` and resolves the table. A missing function the table needs is
    /// an error that names all that are missing; the binary must report an FMI 3
    /// version.
    pub fn load(binary: &Path) -> Result<Self> {
        let functions = Self::open(binary)?;
        // SAFETY: takes no argument and returns a static C string.
        let version = c_text(unsafe { (functions.get_version)() });
        if !version.as_deref().is_some_and(|v| v.starts_with("3.")) {
            return Err(Error::IncompatibleBinary {
                path: binary.to_path_buf(),
                message: format!(
                    "fmi3GetVersion returned {}, expected \"3.x\"",
                    quoted(version.as_deref())
                ),
            });
        }
        Ok(functions)
    }
}
