//! Replays the committed seeds and findings of the fuzz target
//! `fmu_state_controller` (serialized states of fmu_controller::SchedulingQft).

use robustness::{fmu_state, state_seeds, workspace_root};

mod support;

type M = fmu_controller::SchedulingQft;
const NAME: &str = "fmu_state_controller";

#[test]
fn committed_states_are_read_within_their_bound() {
    support::replay(NAME, |data| {
        fmu_state::<M>(data);
    });
}

#[test]
fn a_fresh_state_is_accepted_and_stepped() {
    let seeds = state_seeds::<M>();
    assert_eq!(seeds.len(), 1);
    assert!(fmu_state::<M>(&seeds[0]));
    let mut truncated = seeds[0].clone();
    truncated.pop();
    assert!(!fmu_state::<M>(&truncated));
}

/// Rewrites the seeds of the fuzz target (after a change of the state layout):
/// `cargo test -p robustness --test replay_state_controller -- --ignored`.
#[test]
#[ignore]
fn write_seeds() {
    let dir = workspace_root().join("fuzz/seeds").join(NAME);
    std::fs::create_dir_all(&dir).unwrap();
    for (i, s) in state_seeds::<M>().iter().enumerate() {
        std::fs::write(dir.join(format!("state-{i}.bin")), s).unwrap();
    }
}

/// The first finding of the state fuzzer: a state whose envelope parameters
/// differ from the defaults, accepted within the work budget and stepped (the
/// replay test holds its time).
#[test]
fn a_state_with_other_envelope_parameters_is_accepted_within_the_budget() {
    let file = workspace_root()
        .join("fuzz/regressions")
        .join(NAME)
        .join("envelope-within-budget");
    let bytes = std::fs::read(file).unwrap();
    assert!(fmu_state::<M>(&bytes));
}
