//! How the studies show their progress on stderr: a bar when stderr is a
//! terminal, or, with `HARNESS_PROGRESS=lines`, one line per finished job, which a
//! log keeps and a script can wait for (`3 of 768 jobs finished`).
//! `HARNESS_PROGRESS=off` shows nothing. A single long run (`harness simulate`)
//! shows how far in time it has come, the same ways.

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

/// How far a run has come, on stderr as `HARNESS_PROGRESS` says: a bar on a
/// terminal once the run has taken a second (a short run shows nothing), or a
/// line at every tenth of the time span.
pub struct RunProgress {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    start: f64,
    span: f64,
    /// The next tenth a line is printed at.
    next_tenth: u32,
    clock: std::time::Instant,
    calls: u32,
}

impl RunProgress {
    /// Per mille of the time span, the bar's unit.
    const STEPS: u64 = 1000;

    /// The progress of a run from `start` to `stop`, shown unless `show` is false.
    pub fn new(start: f64, stop: f64, show: bool) -> RunProgress {
        use std::io::IsTerminal;
        let mode = progress(show);
        let bar = (mode == Progress::Bar && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(Self::STEPS),
                indicatif::ProgressDrawTarget::hidden(),
            );
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] t = {msg} s, {percent}%, {eta} left",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        RunProgress {
            bar,
            lines: mode == Progress::Lines,
            start,
            span: stop - start,
            next_tenth: 1,
            clock: std::time::Instant::now(),
            calls: 0,
        }
    }

    /// The run has reached time `t`.
    pub fn at(&mut self, t: f64) {
        let done = ((t - self.start) / self.span).clamp(0.0, 1.0);
        while self.lines
            && self.next_tenth <= 10
            && done * 10.0 >= f64::from(self.next_tenth) - 1e-9
        {
            eprintln!("simulated {}0% (t = {t} s)", self.next_tenth);
            self.next_tenth += 1;
        }
        // A clock read and a redraw every few thousand steps cost nothing next to them.
        self.calls = self.calls.wrapping_add(1);
        if self.calls % 4096 != 0 {
            return;
        }
        if let Some(bar) = &self.bar {
            if bar.is_hidden() && self.clock.elapsed().as_secs_f64() >= 1.0 {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position((done * Self::STEPS as f64) as u64);
            bar.set_message(format!("{t:.6}"));
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
