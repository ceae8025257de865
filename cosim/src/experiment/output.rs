//! CSV output: `time` and the chosen variables at the output points.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::fmi::WireType;
use crate::master::{Probe, System};

/// Writes `time` and the chosen variables at the output points.
pub struct CsvRecorder<W: Write> {
    writer: csv::Writer<W>,
    prefix: Vec<String>,
    probes: Vec<Probe>,
    row: Vec<String>,
    rows: u64,
}

impl<W: Write> CsvRecorder<W> {
    /// Records `variables` (qualified names of probes of `system`). `header`, if
    /// given, is written first (see [`header`]); `prefix` are fixed leading values
    /// written on every row (e.g. a sweep's run number and values).
    pub fn new(
        inner: W,
        system: &System,
        variables: &[String],
        header: Option<Vec<String>>,
        prefix: Vec<String>,
    ) -> Result<Self> {
        let probes = variables
            .iter()
            .map(|v| system.probe(v))
            .collect::<Result<Vec<_>>>()?;
        let mut writer = csv::WriterBuilder::new().from_writer(inner);
        if let Some(columns) = header {
            writer
                .write_record(&columns)
                .map_err(|e| Error::config(system.context(), format!("writing CSV: {e}")))?;
        }
        Ok(CsvRecorder {
            writer,
            prefix,
            probes,
            row: Vec::new(),
            rows: 0,
        })
    }

    /// Writes one row: the prefix, `t` and the variables' current values.
    pub fn record(&mut self, t: f64, system: &System) -> Result<()> {
        self.row.clear();
        self.row.extend(self.prefix.iter().cloned());
        self.row.push(format!("{t}"));
        for probe in &self.probes {
            let x = system.real(*probe);
            self.row.push(match probe.wire {
                WireType::Real => format!("{x}"),
                _ => format!("{}", x as i64),
            });
        }
        self.writer
            .write_record(&self.row)
            .map_err(|e| Error::config(system.context(), format!("writing CSV: {e}")))?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes what was written to the underlying writer.
    pub fn flush(&mut self) -> Result<()> {
        self.writer
            .flush()
            .map_err(|e| Error::config("CSV output", format!("flushing: {e}")))
    }

    /// Rows written so far (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// The underlying writer, flushed.
    pub fn into_inner(self) -> Result<W> {
        self.writer
            .into_inner()
            .map_err(|e| Error::config("CSV output", format!("flushing: {e}")))
    }
}

/// A CSV header: the prefix columns, `time`, then the column names.
pub fn header(prefix_columns: &[String], names: &[String]) -> Vec<String> {
    let mut columns: Vec<String> = prefix_columns.to_vec();
    columns.push("time".to_owned());
    columns.extend(names.iter().cloned());
    columns
}

/// Opens `path` for a CSV recorder, creating parent folders.
pub fn create_output(path: &Path) -> Result<std::io::BufWriter<std::fs::File>> {
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::io(parent, "cannot create the output folder", e))?;
        }
    }
    let file = std::fs::File::create(path)
        .map_err(|e| Error::io(path, "cannot create the output file", e))?;
    Ok(std::io::BufWriter::new(file))
}
