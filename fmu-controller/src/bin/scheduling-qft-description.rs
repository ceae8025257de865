//! Prints SchedulingQFT's modelDescription.xml (used by `cargo xtask fmu`).
fn main() -> std::process::ExitCode {
    fmu_export::description::print::<fmu_controller::SchedulingQft>()
}
