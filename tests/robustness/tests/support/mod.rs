//! The replay loop shared by the test binaries.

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
