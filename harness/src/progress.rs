//! Progress of a batch of jobs on stderr: a bar when stderr is a terminal, or,
//! with `HARNESS_PROGRESS=lines`, one line per finished job, which a log keeps
//! and a script can wait for (`harness: 3 of 768 jobs finished`).
//! `HARNESS_PROGRESS=off` shows nothing.

use std::io::IsTerminal;
use std::sync::Mutex;

/// The environment variable that chooses how progress is shown.
pub const PROGRESS_ENV: &str = "HARNESS_PROGRESS";

/// Shows how many of a batch's jobs have finished.
pub struct JobProgress {
    bar: indicatif::ProgressBar,
    /// With line output: the jobs finished so far (the lock keeps the lines in order).
    lines: Option<Mutex<usize>>,
    total: usize,
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Style {
    Off,
    /// A bar, drawn only when stderr is a terminal.
    Bar,
    Lines,
}

impl Style {
    fn from_env() -> Style {
        match std::env::var(PROGRESS_ENV).as_deref() {
            Ok("lines") => Style::Lines,
            Ok("off") => Style::Off,
            _ => Style::Bar,
        }
    }
}

impl JobProgress {
    /// Progress of `total` jobs; nothing is shown unless `show`.
    pub fn new(total: usize, show: bool) -> JobProgress {
        let style = if show { Style::from_env() } else { Style::Off };
        let bar = if style == Style::Bar && std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(template) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} jobs ({eta} left)",
            ) {
                bar.set_style(template.progress_chars("=> "));
            }
            bar
        } else {
            indicatif::ProgressBar::hidden()
        };
        JobProgress {
            bar,
            lines: (style == Style::Lines).then(|| Mutex::new(0)),
            total,
        }
    }

    /// One more job has finished, whatever its outcome.
    pub fn job_finished(&self) {
        self.bar.inc(1);
        if let Some(Ok(mut done)) = self.lines.as_ref().map(Mutex::lock) {
            *done += 1;
            eprintln!("harness: {} of {} jobs finished", *done, self.total);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
