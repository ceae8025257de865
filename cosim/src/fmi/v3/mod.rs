//! FMI 3.0 Co-Simulation: the description's schema, the C function table and the
//! calls on an instance.

pub(crate) mod describe;
pub mod functions;
mod instance;

pub use functions::{Functions, Lenient, Requirement, Strict};
pub(crate) use instance::V3;

/// The platform folder this build loads binaries from (FMI 3.0 names:
/// `<architecture>-<operating system>`).
pub const PLATFORM: &str = if cfg!(all(target_arch = "x86_64", target_os = "linux")) {
    "x86_64-linux"
} else if cfg!(all(target_arch = "aarch64", target_os = "linux")) {
    "aarch64-linux"
} else if cfg!(all(target_arch = "x86", target_os = "linux")) {
    "x86-linux"
} else if cfg!(all(target_arch = "aarch64", target_os = "macos")) {
    "aarch64-darwin"
} else if cfg!(target_os = "macos") {
    "x86_64-darwin"
} else if cfg!(all(target_arch = "x86_64", target_os = "windows")) {
    "x86_64-windows"
} else {
    "x86-windows"
};
