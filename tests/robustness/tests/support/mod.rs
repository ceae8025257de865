//! The replay loop and the state-target tests shared by the test binaries.

use std::time::{Duration, Instant};

/// The longest a debug build may take to read one committed input. The fuzzer
/// runs with a 2 s limit per input on an optimized build; a debug build is
/// about 10x slower, so anything above this is a hang, not noise.
const LIMIT: Duration = Duration::from_secs(20);

/// Runs `read` on every seed and finding of reader `name`, failing on a panic
/// (the test harness reports it) or on an input that exceeds [`LIMIT`].
pub fn replay(name: &str, read: fn(&[u8])) {
    for (file, bytes) in robustness::committed_inputs(name) {
        let start = Instant::now();
        read(&bytes);
        let took = start.elapsed();
        assert!(
            took < LIMIT,
            "{} took {took:?}, more than {LIMIT:?}",
            file.display()
        );
    }
}

/// The tests of a serialized-state fuzz target: its committed inputs replayed,
/// a fresh state accepted and a truncated one refused, and (ignored) the writer
/// of its seed, to run after a change of the state layout with
/// `cargo test -p robustness --test <file> -- --ignored`.
#[macro_export]
macro_rules! state_target_tests {
    ($model:ty, $name:expr) => {
        type M = $model;
        const NAME: &str = $name;

        #[test]
        fn committed_states_are_read_within_their_bound() {
            support::replay(NAME, |data| {
                robustness::fmu_state::<M>(data);
            });
        }

        #[test]
        fn a_fresh_state_is_accepted_and_stepped() {
            let seeds = robustness::state_seeds::<M>();
            assert_eq!(seeds.len(), 1);
            assert!(robustness::fmu_state::<M>(&seeds[0]));
            let mut truncated = seeds[0].clone();
            truncated.pop();
            assert!(!robustness::fmu_state::<M>(&truncated));
        }

        #[test]
        #[ignore]
        fn write_seeds() {
            let dir = robustness::workspace_root().join("fuzz/seeds").join(NAME);
            std::fs::create_dir_all(&dir).unwrap();
            for (i, s) in robustness::state_seeds::<M>().iter().enumerate() {
                std::fs::write(dir.join(format!("state-{i}.bin")), s).unwrap();
            }
        }
    };
}
