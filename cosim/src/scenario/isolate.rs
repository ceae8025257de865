//! A study's runs in worker processes: an FMU is native code, and one that
//! crashes takes its process with it, so each worker computes runs for the
//! study process and a dead worker loses only the run it was computing.
//!
//! The study process writes a run number per line to the worker's stdin; the
//! worker answers each with one line on stdout, [`REPLY_TAG`] then a JSON
//! [`Reply`]. Numbers travel as their bits, so the rows and envelopes are those
//! of an in-process run bit for bit. Other lines on the worker's stdout (an FMU
//! printing) are passed on to stderr.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::ExitStatusExt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use super::study::Measured;
use super::Scenario;
use crate::batch::panic_text;
use crate::error::{Error, Result};

/// Makes the command of one worker process, which runs [`serve_runs`] on the
/// study's scenario file (`harness run --isolate` starts its own binary again).
pub type Launcher = Arc<dyn Fn() -> Command + Send + Sync>;

/// Starts every reply line, so that an FMU's own output on stdout is told apart.
const REPLY_TAG: &str = "cosim-study-reply ";

/// How long a worker whose stdin was closed may take to exit before it is killed.
const EXIT_GRACE: Duration = Duration::from_secs(5);

/// One run's outcome, as a worker sends it.
#[derive(serde::Serialize, serde::Deserialize)]
struct Reply {
    run: u64,
    /// The scalar metrics' bits (`f64::to_bits`).
    #[serde(default)]
    metrics: Vec<Option<u64>>,
    /// Each envelope's samples, as bits.
    #[serde(default)]
    envelopes: Vec<Vec<u64>>,
    /// The run's error, as an in-process run reports it.
    #[serde(default)]
    error: Option<String>,
}

/// The worker's side: reads run numbers from `input` until it ends, answers each
/// on `output`.
pub fn serve_runs(scenario: &Scenario, input: impl BufRead, mut output: impl Write) -> Result<()> {
    let mc = scenario.monte_carlo()?;
    let total = scenario.study_runs();
    let io = |e| Error::io("stdout", "cannot answer the study process", e);
    for line in input.lines() {
        let line = line.map_err(|e| Error::io("stdin", "cannot read a run number", e))?;
        let run: u64 = match line.trim().parse() {
            Ok(r) if r < total => r,
            _ => {
                return Err(Error::config(
                    "study worker",
                    format!("'{line}' is not a run of this study (0 to {})", total - 1),
                ))
            }
        };
        let outcome = match catch_unwind(AssertUnwindSafe(|| scenario.measure(mc, run))) {
            Ok(measured) => measured.map_err(|e| e.to_string()),
            Err(payload) => Err(panic_text(&*payload)),
        };
        let reply = match outcome {
            Ok((metrics, envelopes)) => Reply {
                run,
                metrics: metrics.iter().map(|m| m.map(f64::to_bits)).collect(),
                envelopes: envelopes
                    .iter()
                    .map(|e| e.iter().map(|x| x.to_bits()).collect())
                    .collect(),
                error: None,
            },
            Err(error) => Reply {
                run,
                metrics: Vec::new(),
                envelopes: Vec::new(),
                error: Some(error),
            },
        };
        let text = serde_json::to_string(&reply)
            .map_err(|e| Error::config("study worker", format!("JSON: {e}")))?;
        writeln!(output, "{REPLY_TAG}{text}").map_err(io)?;
        output.flush().map_err(io)?;
    }
    Ok(())
}

/// One worker process, seen from the study process.
pub(super) struct WorkerProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    /// The worker's stdout, line by line, from a reader thread.
    lines: mpsc::Receiver<String>,
}

impl WorkerProcess {
    /// Starts a worker; the error says why it could not be.
    pub(super) fn start(launch: &Launcher) -> std::result::Result<WorkerProcess, String> {
        let mut child = launch()
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start a worker process: {e}"))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err("a worker process has no stdin or stdout".to_owned());
        };
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(WorkerProcess {
            child,
            stdin: Some(stdin),
            lines,
        })
    }

    /// Has the worker compute run `r`: the run's outcome, or (the outer error)
    /// how the worker was lost: it died, or ran past `limit` and was killed.
    pub(super) fn run(
        &mut self,
        r: u64,
        limit: Option<Duration>,
    ) -> std::result::Result<std::result::Result<Measured, String>, String> {
        let sent = self
            .stdin
            .as_mut()
            .map(|stdin| writeln!(stdin, "{r}").and_then(|()| stdin.flush()));
        if !matches!(sent, Some(Ok(()))) {
            return Err(self.death());
        }
        let deadline = limit.map(|l| Instant::now() + l);
        loop {
            let line = match deadline {
                None => self
                    .lines
                    .recv()
                    .map_err(|_| mpsc::RecvTimeoutError::Disconnected),
                Some(d) => self
                    .lines
                    .recv_timeout(d.saturating_duration_since(Instant::now())),
            };
            let line = match line {
                Ok(line) => line,
                Err(mpsc::RecvTimeoutError::Disconnected) => return Err(self.death()),
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    return Err(format!(
                        "{}; its worker process was killed",
                        Error::Timeout {
                            seconds: limit.map_or(0.0, |l| l.as_secs_f64())
                        }
                    ));
                }
            };
            let Some(at) = line.find(REPLY_TAG) else {
                eprintln!("{line}");
                continue;
            };
            let (before, text) = (&line[..at], &line[at + REPLY_TAG.len()..]);
            if !before.is_empty() {
                eprintln!("{before}");
            }
            let reply: Reply = serde_json::from_str(text)
                .map_err(|e| format!("the worker process sent an unreadable reply: {e}"))?;
            if reply.run != r {
                return Err(format!(
                    "the worker process answered run {} for run {r}",
                    reply.run
                ));
            }
            return Ok(match reply.error {
                Some(e) => Err(e),
                None => Ok((
                    reply
                        .metrics
                        .iter()
                        .map(|m| m.map(f64::from_bits))
                        .collect(),
                    reply
                        .envelopes
                        .iter()
                        .map(|e| e.iter().map(|&x| f64::from_bits(x)).collect())
                        .collect(),
                )),
            });
        }
    }

    /// How the worker ended, once its stdout closed.
    fn death(&mut self) -> String {
        self.stdin = None;
        match self.child.wait() {
            Ok(status) => exit_text(status),
            Err(e) => format!("the worker process was lost: {e}"),
        }
    }
}

impl Drop for WorkerProcess {
    /// Closing stdin ends an idle worker; one that does not end soon is killed.
    fn drop(&mut self) {
        self.stdin = None;
        let until = Instant::now() + EXIT_GRACE;
        while Instant::now() < until {
            match self.child.try_wait() {
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                _ => return,
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `the worker process was killed by signal 11 (SIGSEGV)`.
fn exit_text(status: ExitStatus) -> String {
    match (status.signal(), status.code()) {
        (Some(signal), _) => format!(
            "the worker process was killed by signal {signal} ({})",
            signal_name(signal)
        ),
        (None, Some(code)) => format!("the worker process exited with status {code}"),
        (None, None) => format!("the worker process ended: {status}"),
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGSYS => "SIGSYS",
        _ => "another signal",
    }
}
