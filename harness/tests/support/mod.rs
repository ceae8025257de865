//! The toy FMU of cosim/tests/support, and the application's binary and FMUs.
#![allow(dead_code)]
// Test scaffolding: a failed step should stop the test with its message.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

#[path = "../../../cosim/tests/support/mod.rs"]
mod toy;
#[allow(unused_imports)]
pub use toy::*;

/// The `harness` binary of this build.
pub fn harness() -> Command {
    Command::new(env!("CARGO_BIN_EXE_harness"))
}

/// Runs the CLI; returns (exit code, stdout, stderr).
pub fn run_cli(args: &[&str]) -> (i32, String, String) {
    let out = harness().args(args).output().expect("run harness");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the harness crate sits in the workspace")
        .to_path_buf()
}

/// The folder with the project's built FMUs (`HARNESS_FMUS` or target/fmu); fails
/// the test with how to build them.
pub fn fmus_dir() -> PathBuf {
    let dir = std::env::var_os("HARNESS_FMUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmu"));
    for name in [harness::paper::PLANT_FMU, harness::paper::CONTROLLER_FMU] {
        assert!(
            dir.join(name).is_file(),
            "{} is missing: run `cargo xtask fmu` first",
            dir.join(name).display()
        );
    }
    dir
}

/// The project's two FMUs, opened.
pub fn fmus() -> harness::paper::PaperFmus {
    harness::paper::PaperFmus::open(&fmus_dir()).unwrap()
}

/// A scenario of two toy instances next to `Toy.fmu`: a clock into an
/// integrator; `clock.u` is left unconnected.
pub const TOY_LOOP: &str = r#"description = "clock into integrator"
connections = ["clock.y -> integrator.u"]
record = ["integrator.y"]

[experiment]
stop = 0.5
step = 0.01

[[instance]]
name = "clock"
fmu = "Toy.fmu"
start = { kind = 2 }

[[instance]]
name = "integrator"
fmu = "Toy.fmu"
start = { kind = 3 }
"#;
