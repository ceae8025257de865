//! Replays the committed seeds and findings of the fuzz target
//! `fmu_state_controller` (serialized states of fmu_controller::SchedulingQft).

mod support;

crate::state_target_tests!(fmu_controller::SchedulingQft, "fmu_state_controller");

/// The first finding of the state fuzzer: a state whose envelope parameters
/// differ from the defaults, accepted within the work budget and stepped (the
/// replay test holds its time).
#[test]
fn a_state_with_other_envelope_parameters_is_accepted_within_the_budget() {
    let file = robustness::workspace_root()
        .join("fuzz/regressions")
        .join(NAME)
        .join("envelope-within-budget");
    let bytes = std::fs::read(file).unwrap();
    assert!(robustness::fmu_state::<M>(&bytes));
}
