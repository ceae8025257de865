//! The FMI 2.0 Co-Simulation function table of one loaded binary: every function
//! the standard declares for the interface, resolved once when the binary is loaded.
//!
//! The field types are fmi-sys's header typedefs (`fmi2DoStepTYPE`, ...), so a
//! signature can never drift from the standard's headers, and each field is the bare
//! function pointer: a call through the table is one indirect call. Each function is
//! marked required or optional; the table's [`Requirement`] decides what an optional
//! one is: [`Lenient`] (the importer's) keeps it as an `Option`, [`Strict`] requires
//! it like the others.

use std::ffi::{c_char, CStr};
use std::path::Path;

use fmi_sys::fmi2 as sys;

use crate::error::{Error, Result};

/// The function type inside a header typedef `Option<unsafe extern "C" fn ...>`.
pub trait FnType {
    /// The bare function pointer type.
    type Inner: Copy;
    /// The function, if the typedef holds one.
    fn get(self) -> Option<Self::Inner>;
}

impl<T: Copy> FnType for Option<T> {
    type Inner = T;
    fn get(self) -> Option<T> {
        self
    }
}

/// The bare function pointer of header typedef `T`.
pub type F<T> = <T as FnType>::Inner;

/// Whether a table's optional functions must be there.
pub trait Requirement {
    /// What the field of an optional function holds.
    type Slot<T: Copy>: Copy;
    /// The field for an optional function the binary has (`Some`) or lacks (`None`);
    /// `None` if the table cannot be made without it.
    fn slot<T: Copy>(found: Option<T>) -> Option<Self::Slot<T>>;
}

/// Optional functions may be missing: their fields are `Option`s.
pub enum Lenient {}

impl Requirement for Lenient {
    type Slot<T: Copy> = Option<T>;
    fn slot<T: Copy>(found: Option<T>) -> Option<Option<T>> {
        Some(found)
    }
}

/// Every function must be there: every field is a bare function pointer.
pub enum Strict {}

impl Requirement for Strict {
    type Slot<T: Copy> = T;
    fn slot<T: Copy>(found: Option<T>) -> Option<T> {
        found
    }
}

/// The type of a field of the table.
macro_rules! field_type {
    (required, $ty:ident) => { F<sys::$ty> };
    (optional, $ty:ident) => { <R as Requirement>::Slot<F<sys::$ty>> };
}

/// A field of the table resolved from `library`, or `None` if the table cannot
/// have it.
macro_rules! resolve_field {
    (required, $ty:ident, $library:expr, $name:literal) => {
        find::<sys::$ty>($library, $name)
    };
    (optional, $ty:ident, $library:expr, $name:literal) => {
        R::slot(find::<sys::$ty>($library, $name))
    };
}

/// Declares [`Functions`] and the resolution of its fields from one list, so a
/// field, its header typedef and its symbol name cannot disagree.
macro_rules! function_table {
    ($($need:ident $field:ident: $ty:ident = $name:literal,)*) => {
        /// The functions of one binary. The library handle is last so that it is
        /// closed after nothing can refer to its code any more.
        pub struct Functions<R: Requirement = Lenient> {
            $(
                #[doc = concat!("`", $name, "` (", stringify!($need), ").")]
                pub $field: field_type!($need, $ty),
            )*
            _library: libloading::Library,
        }

        impl<R: Requirement> Functions<R> {
            /// Resolves every function of the table; if one it needs is missing, the
            /// names of all those, in table order.
            fn resolve(library: libloading::Library) -> std::result::Result<Self, Vec<String>> {
                let mut missing: Vec<String> = Vec::new();
                $(
                    let $field = resolve_field!($need, $ty, &library, $name);
                    if $field.is_none() {
                        missing.push($name.to_owned());
                    }
                )*
                let ($(Some($field),)*) = ($($field,)*) else {
                    return Err(missing);
                };
                Ok(Functions {
                    $($field,)*
                    _library: library,
                })
            }
        }
    };
}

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

/// The function `name` of `library`, if it has one.
fn find<T: FnType + Copy>(library: &libloading::Library, name: &str) -> Option<T::Inner> {
    // SAFETY: `T` is the header typedef of the function named `name`.
    unsafe { library.get::<T>(name.as_bytes()) }
        .ok()
        .and_then(|s| (*s).get())
}

impl<R: Requirement> Functions<R> {
    /// Loads `binary` and resolves the table. A missing function the table needs is
    /// an error that names all that are missing; the binary must report FMI version
    /// "2.0" and the "default" types platform.
    pub fn load(binary: &Path) -> Result<Self> {
        // SAFETY: loading a shared library runs its initializers; an FMU binary is
        // trusted code by the FMI standard's design.
        let library =
            unsafe { libloading::Library::new(binary) }.map_err(|e| Error::LoadBinary {
                path: binary.to_path_buf(),
                message: e.to_string(),
            })?;
        let functions = Self::resolve(library).map_err(|symbols| Error::MissingSymbols {
            path: binary.to_path_buf(),
            symbols,
        })?;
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
                        describe(text.as_deref())
                    ),
                });
            }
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
