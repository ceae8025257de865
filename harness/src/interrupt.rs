//! Ctrl-C for every long command: the first lets running jobs stop at their next
//! check and the finished ones be written (reported as interrupted); the second
//! exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the handler; running jobs look at it and stop.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// First Ctrl-C: let running jobs stop and write what finished; second: exit.
pub fn install_handler() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("harness: interrupted; finishing the outputs of the completed jobs (Ctrl-C again to quit now)");
    });
}
