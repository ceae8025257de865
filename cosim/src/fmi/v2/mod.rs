//! FMI 2.0 Co-Simulation: the description's schema, the C function table and the
//! calls on an instance.

pub(crate) mod describe;
pub mod functions;
mod instance;
mod log;

pub use functions::{Functions, Lenient, Requirement, Strict};
pub use instance::PENDING_LIMIT;
pub(crate) use instance::V2;

/// The platform folder this build loads binaries from (FMI 2.0 names).
pub const PLATFORM: &str = if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
    "linux64"
} else if cfg!(all(target_os = "linux", target_pointer_width = "32")) {
    "linux32"
} else if cfg!(all(target_os = "macos")) {
    "darwin64"
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    "win64"
} else {
    "win32"
};

/// The file suffix of a binary on this platform.
pub(crate) const LIBRARY_SUFFIX: &str = if cfg!(target_os = "macos") {
    "dylib"
} else if cfg!(target_os = "windows") {
    "dll"
} else {
    "so"
};
