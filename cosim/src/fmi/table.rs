//! What the function tables of every FMI version share: the bare function pointer
//! of a header typedef, required and optional functions, and the macro that declares
//! a table and its resolution from one list.

use std::ffi::{c_char, CStr};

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
    (required, $ty:ident) => { $crate::fmi::table::F<sys::$ty> };
    (optional, $ty:ident) => { <R as $crate::fmi::table::Requirement>::Slot<$crate::fmi::table::F<sys::$ty>> };
}

/// A field of the table resolved from `library`, or `None` if the table cannot
/// have it.
macro_rules! resolve_field {
    (required, $ty:ident, $library:expr, $name:literal) => {
        $crate::fmi::table::find::<sys::$ty>($library, $name)
    };
    (optional, $ty:ident, $library:expr, $name:literal) => {
        R::slot($crate::fmi::table::find::<sys::$ty>($library, $name))
    };
}

/// Declares [`Functions`] and the resolution of its fields from one list, so a
/// field, its header typedef and its symbol name cannot disagree.
macro_rules! function_table {
    ($($need:ident $field:ident: $ty:ident = $name:literal,)*) => {
        /// The functions of one binary. The library handle is last so that it is
        /// closed after nothing can refer to its code any more.
        pub struct Functions<R: $crate::fmi::table::Requirement = $crate::fmi::table::Lenient> {
            $(
                #[doc = concat!("`", $name, "` (", stringify!($need), ").")]
                pub $field: $crate::fmi::table::field_type!($need, $ty),
            )*
            _library: libloading::Library,
        }

        impl<R: $crate::fmi::table::Requirement> Functions<R> {
            /// Resolves every function of the table; if one it needs is missing, the
            /// names of all those, in table order.
            fn resolve(library: libloading::Library) -> std::result::Result<Self, Vec<String>> {
                let mut missing: Vec<String> = Vec::new();
                $(
                    let $field = $crate::fmi::table::resolve_field!($need, $ty, &library, $name);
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

            /// Loads `binary` and resolves the table; a missing function the table
            /// needs is an error that names all that are missing.
            fn open(binary: &std::path::Path) -> $crate::error::Result<Self> {
                let library = $crate::fmi::table::load_library(binary)?;
                Self::resolve(library).map_err(|symbols| $crate::error::Error::MissingSymbols {
                    path: binary.to_path_buf(),
                    symbols,
                })
            }
        }
    };
}

/// Loads a shared library, an error naming it if it cannot be loaded.
pub(crate) fn load_library(binary: &std::path::Path) -> crate::error::Result<libloading::Library> {
    // SAFETY: loading a shared library runs its initializers; an FMU binary is
    // trusted code by the FMI standard's design.
    unsafe { libloading::Library::new(binary) }.map_err(|e| crate::error::Error::LoadBinary {
        path: binary.to_path_buf(),
        message: e.to_string(),
    })
}

/// The function `name` of `library`, if it has one.
pub(crate) fn find<T: FnType + Copy>(
    library: &libloading::Library,
    name: &str,
) -> Option<T::Inner> {
    // SAFETY: `T` is the header typedef of the function named `name`.
    unsafe { library.get::<T>(name.as_bytes()) }
        .ok()
        .and_then(|s| (*s).get())
}

/// A C string for messages: quoted, or NULL.
pub(crate) fn quoted(text: Option<&str>) -> String {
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
        // SAFETY: a non-NULL string from the FMU is NUL-terminated (FMI 2.0, 2.1.3; FMI 3.0, 2.2.2).
        Some(
            unsafe { CStr::from_ptr(ptr) }
                .to_string_lossy()
                .into_owned(),
        )
    }
}

pub(crate) use {field_type, function_table, resolve_field};
