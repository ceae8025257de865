//! How the studies show their progress on stderr: a bar when stderr is a
//! terminal, or, with `HARNESS_PROGRESS=lines`, one line per finished job, which a
//! log keeps and a script can wait for (`3 of 768 jobs finished`).
//! `HARNESS_PROGRESS=off` shows nothing.

use cosim::batch::Progress;

/// The environment variable that chooses how progress is shown.
pub const PROGRESS_ENV: &str = "HARNESS_PROGRESS";

/// The progress a study shows: nothing unless `show`, else as `HARNESS_PROGRESS` says
/// (a bar by default).
pub fn progress(show: bool) -> Progress {
    if !show {
        return Progress::Hidden;
    }
    match std::env::var(PROGRESS_ENV).as_deref() {
        Ok("lines") => Progress::Lines,
        Ok("off") => Progress::Hidden,
        _ => Progress::Bar,
    }
}
