//! Where an instance's log messages go, whatever the FMI version: kept for the
//! errors that follow, and echoed on stderr if asked.

use std::collections::VecDeque;
use std::sync::Mutex;

use crate::error::{FmuLog, LogRecord};

/// How many log records an instance keeps (the newest); bounds memory when an
/// FMU logs on every step.
const MAX_RECORDS: usize = 256;

/// Where the logger callback puts an instance's messages.
pub(crate) struct LogSink {
    records: Mutex<VecDeque<LogRecord>>,
    echo: bool,
}

impl LogSink {
    /// An empty sink; with `echo`, each message is also printed on stderr.
    pub(crate) fn new(echo: bool) -> LogSink {
        LogSink {
            records: Mutex::new(VecDeque::new()),
            echo,
        }
    }

    pub(crate) fn push(&self, record: LogRecord) {
        if self.echo {
            eprintln!("{record}");
        }
        if let Ok(mut records) = self.records.lock() {
            if records.len() == MAX_RECORDS {
                records.pop_front();
            }
            records.push_back(record);
        }
    }

    /// The messages kept so far; the sink is empty afterwards.
    pub(crate) fn take(&self) -> FmuLog {
        match self.records.lock() {
            Ok(mut records) => FmuLog(records.drain(..).collect()),
            Err(_) => FmuLog::default(),
        }
    }
}

/// What the FMU's logger callback is given as its environment (FMI 2.0
/// `componentEnvironment`, FMI 3.0 `instanceEnvironment`): boxed by the instance,
/// so that its address stays put as long as the instance lives.
pub(crate) struct Environment {
    /// The instance name, for the records of an FMU that does not pass it.
    pub(crate) name: String,
    pub(crate) sink: LogSink,
}

impl Environment {
    /// The address the FMU is given.
    pub(crate) fn as_pointer(&self) -> *mut std::ffi::c_void {
        (self as *const Environment).cast_mut().cast()
    }
}
