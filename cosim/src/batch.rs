//! One runner for many independent jobs (co-simulations of a study, points of a
//! sweep): in parallel, each with a wall-clock limit if asked, with a progress bar
//! on a terminal, stoppable through a flag, and a failed or panicking job reported
//! while the others go on. Results come back in job order, and a job's result
//! depends only on the job, so they are the same whatever the number of threads.
//!
//! Each worker keeps a state between its jobs (a [`WarmSystem`](crate::master::WarmSystem),
//! say): without a limit the jobs run in contiguous chunks on a thread pool, one
//! state per chunk, so neighbouring jobs share it; with a limit every worker
//! thread takes the next job in order and keeps one state.

use std::io::IsTerminal;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::error::{Error, Result};

/// How a batch runs.
#[derive(Clone, Debug)]
pub struct BatchOptions {
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// Per-job wall-clock limit: a job past it is reported as failed and the
    /// batch goes on without waiting for it.
    pub timeout: Option<Duration>,
    /// How finished jobs are shown on stderr.
    pub progress: Progress,
    /// Without a limit: about this many chunks of jobs per thread, enough to
    /// balance the load, few enough that a chunk's state serves many jobs.
    pub chunks_per_thread: usize,
    /// Without a limit: at most this many jobs per chunk.
    pub max_chunk: usize,
    /// Once set (by a Ctrl-C handler, say), jobs that have not started are
    /// reported as interrupted; running jobs finish, or look at the flag themselves.
    pub cancel: Option<&'static AtomicBool>,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            threads: None,
            timeout: None,
            progress: Progress::Hidden,
            chunks_per_thread: 4,
            max_chunk: usize::MAX,
            cancel: None,
        }
    }
}

/// A job's result, or why there is none (its error, a panic, the time limit,
/// an interruption).
pub type JobResult<R> = std::result::Result<R, String>;

/// The number of worker threads `threads` asks for: all cores for `None`, at least one.
pub fn thread_count(threads: Option<usize>) -> usize {
    threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
        .max(1)
}

/// Runs `job` on every element of `jobs` and returns the results in job order.
/// `state` makes a worker's state, which `job` may keep between jobs; after a
/// panic the worker starts from a fresh one.
pub fn run<J, S, R, E>(
    jobs: Arc<[J]>,
    options: &BatchOptions,
    state: impl Fn() -> S + Send + Sync + 'static,
    job: impl Fn(&mut S, &J) -> std::result::Result<R, E> + Send + Sync + 'static,
) -> Result<Vec<JobResult<R>>>
where
    J: Send + Sync + 'static,
    R: Send + 'static,
    E: std::fmt::Display,
{
    run_kept(jobs, options, state, job, |r| r)
}

/// [`run`], each result passed through `keep` as soon as it is known (on the
/// thread that learns it, in no particular order) and only what `keep` returns
/// held until the end: a large result can be folded into a running aggregate
/// (an envelope's maximum, say) instead of being kept per job. The result of a
/// job abandoned past the time limit never reaches `keep`.
pub fn run_kept<J, S, R, E, T>(
    jobs: Arc<[J]>,
    options: &BatchOptions,
    state: impl Fn() -> S + Send + Sync + 'static,
    job: impl Fn(&mut S, &J) -> std::result::Result<R, E> + Send + Sync + 'static,
    keep: impl Fn(JobResult<R>) -> T + Send + Sync + 'static,
) -> Result<Vec<T>>
where
    J: Send + Sync + 'static,
    R: Send + 'static,
    E: std::fmt::Display,
    T: Send + 'static,
{
    let threads = thread_count(options.threads);
    let bar = Tracker::new(jobs.len(), options.progress);
    let worker = Worker {
        state,
        job,
        cancel: options.cancel,
    };
    let results = match options.timeout {
        None => in_chunks(&jobs, options, threads, &worker, &keep, &bar)?,
        Some(limit) => with_watchdog(jobs, threads, limit, Arc::new(worker), &keep, &bar),
    };
    bar.bar.finish_and_clear();
    Ok(results)
}

/// What every worker runs: a job on its state, isolated from the others.
struct Worker<F, G> {
    state: F,
    job: G,
    cancel: Option<&'static AtomicBool>,
}

impl<F, G> Worker<F, G> {
    /// One job: skipped once cancelled, its error or panic turned into the message.
    fn run<J, S, R, E>(&self, state: &mut S, job: &J) -> JobResult<R>
    where
        F: Fn() -> S,
        G: Fn(&mut S, &J) -> std::result::Result<R, E>,
        E: std::fmt::Display,
    {
        if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(Error::Interrupted.to_string());
        }
        match catch_unwind(AssertUnwindSafe(|| (self.job)(state, job))) {
            Ok(result) => result.map_err(|e| e.to_string()),
            Err(payload) => {
                *state = (self.state)();
                Err(panic_text(&*payload))
            }
        }
    }
}

/// How a job's panic is reported.
pub(crate) fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    format!("the job panicked: {}", panic_message(payload))
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

/// How a batch shows its progress on stderr.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    #[default]
    Hidden,
    /// A bar with the count and the time left, drawn only when stderr is a terminal.
    Bar,
    /// One line per finished job (`3 of 768 jobs finished`), which a log keeps and
    /// a script can wait for.
    Lines,
}

/// Counts finished jobs and shows them as [`Progress`] asks.
struct Tracker {
    bar: indicatif::ProgressBar,
    /// With [`Progress::Lines`]: the jobs finished so far (the lock keeps the lines in order).
    lines: Option<Mutex<usize>>,
    total: usize,
}

impl Tracker {
    fn new(total: usize, progress: Progress) -> Tracker {
        let bar = if progress == Progress::Bar && std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} jobs, {per_sec}, {eta} left",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        } else {
            indicatif::ProgressBar::hidden()
        };
        Tracker {
            bar,
            lines: (progress == Progress::Lines).then(|| Mutex::new(0)),
            total,
        }
    }

    /// One more job has finished, whatever its outcome.
    fn job_finished(&self) {
        self.bar.inc(1);
        if let Some(Ok(mut done)) = self.lines.as_ref().map(Mutex::lock) {
            *done += 1;
            eprintln!("{} of {} jobs finished", *done, self.total);
        }
    }
}

/// Contiguous chunks on a thread pool, each with its own state.
fn in_chunks<J, S, R, E, F, G, T>(
    jobs: &[J],
    options: &BatchOptions,
    threads: usize,
    worker: &Worker<F, G>,
    keep: &(impl Fn(JobResult<R>) -> T + Sync),
    bar: &Tracker,
) -> Result<Vec<T>>
where
    J: Sync,
    T: Send,
    E: std::fmt::Display,
    F: Fn() -> S + Sync,
    G: Fn(&mut S, &J) -> std::result::Result<R, E> + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::config("batch", format!("cannot start the worker threads: {e}")))?;
    let chunk = jobs
        .len()
        .div_ceil(threads * options.chunks_per_thread.max(1))
        .clamp(1, options.max_chunk.max(1));
    Ok(pool.install(|| {
        jobs.par_chunks(chunk)
            .flat_map_iter(|part| {
                let mut state = (worker.state)();
                part.iter()
                    .map(|job| {
                        let r = keep(worker.run(&mut state, job));
                        bar.job_finished();
                        r
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }))
}

/// Worker threads take jobs in order; the caller's thread watches how long each
/// job has been running. A job past `limit` is recorded as timed out, its thread
/// is abandoned (an FMU stuck in `fmi2DoStep` cannot be stopped from outside) and
/// a fresh worker takes its place.
fn with_watchdog<J, S, R, E, F, G, T>(
    jobs: Arc<[J]>,
    threads: usize,
    limit: Duration,
    worker: Arc<Worker<F, G>>,
    keep: &impl Fn(JobResult<R>) -> T,
    bar: &Tracker,
) -> Vec<T>
where
    J: Send + Sync + 'static,
    R: Send + 'static,
    E: std::fmt::Display,
    F: Fn() -> S + Send + Sync + 'static,
    G: Fn(&mut S, &J) -> std::result::Result<R, E> + Send + Sync + 'static,
{
    type Slot = Mutex<Option<(usize, Instant)>>;
    /// Marks a slot whose job was abandoned.
    const ABANDONED: usize = usize::MAX;
    let next = Arc::new(AtomicUsize::new(0));
    let (tx, rx) = mpsc::channel::<(usize, JobResult<R>)>();
    let mut slots: Vec<Arc<Slot>> = Vec::new();

    let spawn = |slots: &mut Vec<Arc<Slot>>| {
        let slot: Arc<Slot> = Arc::new(Mutex::new(None));
        slots.push(slot.clone());
        let (next, jobs, tx, worker) = (next.clone(), jobs.clone(), tx.clone(), worker.clone());
        std::thread::spawn(move || {
            let mut state = (worker.state)();
            loop {
                let index = next.fetch_add(1, Ordering::SeqCst);
                let Some(job) = jobs.get(index) else { break };
                if let Ok(mut s) = slot.lock() {
                    *s = Some((index, Instant::now()));
                }
                let result = worker.run(&mut state, job);
                if let Ok(mut s) = slot.lock() {
                    *s = None;
                }
                if tx.send((index, result)).is_err() {
                    break;
                }
            }
        });
    };
    for _ in 0..threads {
        spawn(&mut slots);
    }
    let mut results: Vec<Option<T>> = (0..jobs.len()).map(|_| None).collect();
    let mut done = 0usize;
    while done < jobs.len() {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok((index, result)) => {
                if results[index].is_none() {
                    results[index] = Some(keep(result));
                    done += 1;
                    bar.job_finished();
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        let mut abandoned = 0;
        for slot in &slots {
            let Ok(mut s) = slot.lock() else { continue };
            if let Some((index, started)) = *s {
                if index != ABANDONED && started.elapsed() > limit && results[index].is_none() {
                    results[index] = Some(keep(Err(format!(
                        "{}; the job was abandoned (an FMU did not return from a call)",
                        Error::Timeout {
                            seconds: limit.as_secs_f64()
                        }
                    ))));
                    done += 1;
                    bar.job_finished();
                    *s = Some((ABANDONED, started));
                    abandoned += 1;
                }
            }
        }
        for _ in 0..abandoned {
            spawn(&mut slots);
        }
    }
    drop(tx);
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| keep(Err("the job never ran".to_owned()))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn squares(options: &BatchOptions) -> Vec<JobResult<u64>> {
        let jobs: Arc<[u64]> = (0..40).collect();
        run(
            jobs,
            options,
            || 0u64,
            |calls: &mut u64, &x| {
                *calls += 1;
                match x {
                    7 => Err(format!("job {x} fails")),
                    13 => panic!("job {x} panics"),
                    _ => Ok(x * x),
                }
            },
        )
        .unwrap()
    }

    fn check(results: &[JobResult<u64>]) {
        assert_eq!(results.len(), 40);
        for (x, r) in results.iter().enumerate() {
            match x {
                7 => assert_eq!(r, &Err("job 7 fails".to_owned())),
                13 => assert_eq!(r, &Err("the job panicked: job 13 panics".to_owned())),
                _ => assert_eq!(r, &Ok((x * x) as u64)),
            }
        }
    }

    #[test]
    fn results_come_in_job_order_with_failures_isolated() {
        for threads in [1, 3] {
            check(&squares(&BatchOptions {
                threads: Some(threads),
                ..BatchOptions::default()
            }));
            check(&squares(&BatchOptions {
                threads: Some(threads),
                timeout: Some(Duration::from_secs(600)),
                ..BatchOptions::default()
            }));
        }
    }

    #[test]
    fn jobs_after_the_cancel_flag_are_interrupted() {
        static CANCEL: AtomicBool = AtomicBool::new(false);
        let jobs: Arc<[usize]> = (0..10).collect();
        let options = BatchOptions {
            threads: Some(1),
            cancel: Some(&CANCEL),
            ..BatchOptions::default()
        };
        let results = run(
            jobs,
            &options,
            || (),
            |(), &x| {
                if x == 3 {
                    CANCEL.store(true, Ordering::Relaxed);
                }
                Ok::<_, String>(x)
            },
        )
        .unwrap();
        assert_eq!(results[..4], [Ok(0), Ok(1), Ok(2), Ok(3)]);
        assert!(results[4..]
            .iter()
            .all(|r| r == &Err("interrupted".to_owned())));
    }

    #[test]
    fn a_job_past_the_limit_is_abandoned_and_the_others_finish() {
        let jobs: Arc<[u64]> = (0..6).collect();
        let options = BatchOptions {
            threads: Some(2),
            timeout: Some(Duration::from_secs(1)),
            ..BatchOptions::default()
        };
        let results = run(
            jobs,
            &options,
            || (),
            |(), &x| {
                if x == 2 {
                    // Stands for an FMU that never returns.
                    std::thread::sleep(Duration::from_secs(3600));
                }
                Ok::<_, String>(x)
            },
        )
        .unwrap();
        for (x, r) in results.iter().enumerate() {
            if x == 2 {
                let e = r.as_ref().unwrap_err();
                assert!(e.starts_with("timed out after 1 s"), "{e}");
            } else {
                assert_eq!(r, &Ok(x as u64));
            }
        }
    }
}
