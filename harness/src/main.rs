//! `harness`: simulate FMI 2.0 and 3.0 Co-Simulation FMUs, run scenarios, reproduce the
//! paper's study and measure co-simulation speed.

fn main() -> std::process::ExitCode {
    harness::cli::main()
}
