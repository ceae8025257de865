//! One error type for importing, simulating and scripting; every variant names the
//! file (or instance) and the problem, so a message is enough to fix the input.

use std::fmt;
use std::path::PathBuf;

/// A message an FMU sent through the logger callback.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct LogRecord {
    pub instance: String,
    pub status: String,
    pub category: String,
    pub message: String,
}

impl fmt::Display for LogRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] {} {}: {}",
            self.instance, self.status, self.category, self.message
        )
    }
}

/// Log lines appended to an error message, one per line.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FmuLog(pub Vec<LogRecord>);

impl fmt::Display for FmuLog {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, " (the FMU logged nothing)");
        }
        write!(f, "; FMU log:")?;
        for record in &self.0 {
            write!(f, "\n  {record}")?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    #[error("{path}: not an FMU: neither a folder nor a readable zip archive ({message})")]
    NotZip { path: PathBuf, message: String },

    #[error("{path}: the FMU has no modelDescription.xml at its root")]
    NoModelDescription { path: PathBuf },

    #[error("{path}: modelDescription.xml line {line}, column {column}: {message}")]
    Xml {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },

    #[error("{path}: modelDescription.xml: invalid <{element}>: {message}")]
    InvalidDescription {
        path: PathBuf,
        element: String,
        message: String,
    },

    #[error("{path}: fmiVersion is \"{found}\"; only FMI 2.0 is supported")]
    FmiVersion { path: PathBuf, found: String },

    #[error("{path}: the FMU does not support Co-Simulation (no <CoSimulation> element; Model Exchange only)")]
    NotCoSimulation { path: PathBuf },

    #[error("{path}: no binary for this platform: expected {expected}{}", available_note(.available))]
    MissingBinary {
        path: PathBuf,
        expected: String,
        available: Vec<String>,
    },

    #[error("{path}: cannot load the binary: {message}")]
    LoadBinary { path: PathBuf, message: String },

    #[error("{path}: the binary lacks required FMI 2.0 functions: {}", .symbols.join(", "))]
    MissingSymbols { path: PathBuf, symbols: Vec<String> },

    #[error("{path}: incompatible binary: {message}")]
    IncompatibleBinary { path: PathBuf, message: String },

    #[error("{fmu}: fmi2Instantiate of instance '{instance}' failed (returned NULL; a GUID mismatch or a bad resource location are the usual causes){log}")]
    Instantiate {
        fmu: String,
        instance: String,
        log: FmuLog,
    },

    #[error("instance '{instance}' ({fmu}): {function} returned {status}{}{log}", time_note(*.time))]
    Status {
        fmu: String,
        instance: String,
        function: &'static str,
        status: &'static str,
        time: Option<f64>,
        log: FmuLog,
    },

    #[error("instance '{instance}' ({fmu}): {function} discarded the step at t = {time}: the FMU computed only up to t = {last_successful_time}{}{log}", terminated_note(*.terminated))]
    Discard {
        fmu: String,
        instance: String,
        function: &'static str,
        time: f64,
        last_successful_time: f64,
        terminated: bool,
        log: FmuLog,
    },

    #[error("{context}: unknown variable '{name}' in {fmu}{}", suggestion_note(.suggestions))]
    UnknownVariable {
        context: String,
        fmu: String,
        name: String,
        suggestions: Vec<String>,
    },

    #[error("{context}: {message}")]
    Variable { context: String, message: String },

    #[error("{path}: line {line}, column {column}: {message}")]
    Scenario {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },

    #[error("{context}: {message}")]
    Config { context: String, message: String },

    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },

    #[error("interrupted")]
    Interrupted,

    #[error("timed out after {seconds} s")]
    Timeout { seconds: f64 },
}

fn available_note(available: &[String]) -> String {
    if available.is_empty() {
        " (the FMU has no binaries/ folder)".to_owned()
    } else {
        format!(" (binaries present: {})", available.join(", "))
    }
}

fn time_note(time: Option<f64>) -> String {
    time.map(|t| format!(" at t = {t}")).unwrap_or_default()
}

fn terminated_note(terminated: bool) -> &'static str {
    if terminated {
        " and asked to terminate the simulation"
    } else {
        "; the step cannot be redone with a shorter step"
    }
}

fn suggestion_note(suggestions: &[String]) -> String {
    if suggestions.is_empty() {
        String::new()
    } else {
        format!(" (did you mean {}?)", suggestions.join(", "))
    }
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            action,
            source,
        }
    }

    pub fn config(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config {
            context: context.into(),
            message: message.into(),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
