//! Replays the committed seeds and minimized findings of the fuzz targets that
//! need no FMU model linked in, on the stable toolchain.

use robustness::{committed_inputs, READERS};

mod support;

#[test]
fn every_reader_has_seeds() {
    for (name, _) in READERS {
        assert!(
            !committed_inputs(name).is_empty(),
            "no seeds in fuzz/seeds/{name}"
        );
    }
}

#[test]
fn committed_inputs_are_read_within_their_bound() {
    for (name, read) in READERS {
        support::replay(name, *read);
    }
}
