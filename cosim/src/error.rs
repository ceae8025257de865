//! One error type for importing, simulating and scripting; every variant names the
//! file (or instance) and the problem, so a message is enough to fix the input.

use std::fmt;
use std::path::PathBuf;

/// A message an FMU sent through the logger callback.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct LogRecord {
    /// The instance name the FMU gave.
    pub instance: String,
    /// The status it logged with (`fmi2Error`, ...).
    pub status: String,
    /// The log category.
    pub category: String,
    /// The message, formatted.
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

/// What went wrong; the message names the file, FMU or instance and the problem.
/// Fields: `path` the file, `fmu` an FMU's label, `instance` an instance's name,
/// `context` where a spec came from, `message` what is wrong, `log` what the FMU
/// logged before.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    /// The path is neither a folder nor a zip archive.
    #[error("{path}: not an FMU: neither a folder nor a readable zip archive ({message})")]
    NotZip { path: PathBuf, message: String },

    /// The FMU has no modelDescription.xml.
    #[error("{path}: the FMU has no modelDescription.xml at its root")]
    NoModelDescription { path: PathBuf },

    /// modelDescription.xml is not well-formed.
    #[error("{path} (modelDescription.xml): line {line}, column {column}: {message}")]
    Xml {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },

    /// modelDescription.xml breaks the standard.
    #[error("{path}: modelDescription.xml: invalid <{element}>: {message}")]
    InvalidDescription {
        path: PathBuf,
        element: String,
        message: String,
    },

    /// An FMI version the importer does not read.
    #[error("{path}: fmiVersion is \"{found}\"; the importer reads FMI 2.0 and FMI 3.0")]
    FmiVersion { path: PathBuf, found: String },

    /// A Model Exchange only FMU.
    #[error("{path}: the FMU does not support Co-Simulation (no <CoSimulation> element; Model Exchange only)")]
    NotCoSimulation { path: PathBuf },

    /// No binary for this platform; `available` lists those present.
    #[error("{path}: no binary for this platform: expected {expected}{}", available_note(.available))]
    MissingBinary {
        path: PathBuf,
        expected: String,
        available: Vec<String>,
    },

    /// The binary could not be loaded.
    #[error("{path}: cannot load the binary: {message}")]
    LoadBinary { path: PathBuf, message: String },

    /// The binary lacks functions the importer calls.
    #[error("{path}: the binary lacks required FMI 2.0 functions: {}", .symbols.join(", "))]
    MissingSymbols { path: PathBuf, symbols: Vec<String> },

    /// The binary reports another FMI version or types platform.
    #[error("{path}: incompatible binary: {message}")]
    IncompatibleBinary { path: PathBuf, message: String },

    /// `fmi2Instantiate` returned NULL.
    #[error("{fmu}: fmi2Instantiate of instance '{instance}' failed (returned NULL; a GUID mismatch or a bad resource location are the usual causes){log}")]
    Instantiate {
        fmu: String,
        instance: String,
        log: FmuLog,
    },

    /// An FMI call returned an error status.
    #[error("instance '{instance}' ({fmu}): {function} returned {status}{}{log}", time_note(*.time))]
    Status {
        fmu: String,
        instance: String,
        function: &'static str,
        status: &'static str,
        /// The communication point, once stepping.
        time: Option<f64>,
        log: FmuLog,
    },

    /// `fmi2DoStep` discarded the step.
    #[error("instance '{instance}' ({fmu}): {function} discarded the step at t = {time}: the FMU computed only up to t = {last_successful_time}{}{log}", terminated_note(*.terminated))]
    Discard {
        fmu: String,
        instance: String,
        function: &'static str,
        time: f64,
        last_successful_time: f64,
        /// The FMU asked to end the simulation.
        terminated: bool,
        log: FmuLog,
    },

    /// A variable name the FMU does not have; `suggestions` are close names.
    #[error("{context}: unknown variable '{name}' in {fmu}{}", suggestion_note(.suggestions))]
    UnknownVariable {
        context: String,
        fmu: String,
        name: String,
        suggestions: Vec<String>,
    },

    /// A value that does not fit its variable.
    #[error("{context}: {message}")]
    Variable { context: String, message: String },

    /// A problem at a line and column of a scenario or SSD file.
    #[error("{path}: line {line}, column {column}: {message}")]
    Scenario {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },

    /// A system, experiment or option that cannot run.
    #[error("{context}: {message}")]
    Config { context: String, message: String },

    /// An output that could not be produced.
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },

    /// Stopped by the cancel flag.
    #[error("interrupted")]
    Interrupted,

    /// A job ran past its time limit.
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
    /// [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            action,
            source,
        }
    }

    /// [`Error::Config`].
    pub fn config(context: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config {
            context: context.into(),
            message: message.into(),
        }
    }
}

/// Packing errors keep the file, folder or entry they name.
impl From<fmu_pack::PackError> for Error {
    fn from(e: fmu_pack::PackError) -> Self {
        use fmu_pack::PackError;
        match e {
            PackError::Io {
                path,
                action,
                source,
            } => Error::io(path, action, source),
            PackError::Add { name, source } => {
                Error::config(name, format!("cannot add it to the archive: {source}"))
            }
            PackError::Finish(source) => {
                Error::config("FMU archive", format!("cannot finish it: {source}"))
            }
        }
    }
}

/// This crate's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;
