//! The FMI importer: open an FMU, check it, load its binary once and create
//! instances.
//!
//! [`Fmu::open`] unpacks (if needed), parses and checks modelDescription.xml, and
//! loads `binaries/linux64/<modelIdentifier>.so` once; [`Fmu::instantiate`]
//! creates any number of independent [`Instance`]s from that one binary. An `Fmu`
//! is a cheap handle (`Arc`), shareable between threads.
//!
//! This front is the same for every FMI version: the archive (zip or folder), the
//! variables ([`variable`]), the handle and the [`Instance`] the master steps,
//! whose checks, status errors, FMU states, call log and `Drop` are written once
//! in the instance core (`core.rs`). What a version defines, the description's
//! schema, the C function table, its names and signatures and the calls that
//! differ (instantiation, the experiment, the step), lives in its own module:
//! [`v2`] for FMI 2.0 and [`v3`] for FMI 3.0 Co-Simulation.

pub mod archive;
mod core;
mod instance;
mod log;
mod table;
pub mod v2;
pub mod v3;
pub mod variable;

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub(crate) use instance::{DataCalls, Exchange};
pub use instance::{FmuState, Instance, State};
pub use v2::PLATFORM;
pub use variable::{
    BaseType, Causality, Description, NotExchanged, VarInfo, Variability, WireType,
};

use crate::error::{Error, Result};

/// What a completed step means for the master.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepOutcome {
    /// The FMU reached the end of the step.
    Completed,
    /// The FMU ended the simulation at the given time (FMI 2.0: `fmi2Discard`
    /// with `fmi2Terminated`; FMI 3.0: `terminateSimulation`).
    Terminated {
        /// The FMU's last successful time.
        at: f64,
    },
}

/// Options for creating an instance.
#[derive(Clone, Copy, Debug, Default)]
pub struct InstanceOptions {
    /// `loggingOn` of `fmi2Instantiate` (all log categories).
    pub debug_logging: bool,
    /// Print each log message on stderr as it arrives.
    pub echo_log: bool,
    /// Print every FMI call (function, arguments, status) on stderr, as fmusim's
    /// `--log-fmi-calls` does; chosen at instantiation, so that an instance
    /// without it runs the plain calls.
    pub log_calls: bool,
}

/// The loaded binary's function table, of the description's FMI version.
pub(crate) enum Binary {
    V2(Arc<v2::Functions>),
    V3(Arc<v3::Functions>),
}

struct Inner {
    /// First field: dropped (library closed) before the folder is removed.
    binary: Binary,
    description: Description,
    source: PathBuf,
    root: PathBuf,
    guid: CString,
    /// FMI 2.0: the `file://` URI of `resources/`; FMI 3.0: its path, ending
    /// with a separator.
    resources_uri: CString,
    _temp: Option<tempfile::TempDir>,
}

/// An opened FMU: its description and its loaded binary.
#[derive(Clone)]
pub struct Fmu {
    inner: Arc<Inner>,
}

/// Two handles are equal when they share one opened FMU.
impl PartialEq for Fmu {
    fn eq(&self, other: &Fmu) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("source", &self.inner.source)
            .field("model_identifier", &self.inner.description.model_identifier)
            .finish()
    }
}

impl Fmu {
    /// Opens a `.fmu` archive or an unpacked FMU folder.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let unpacked = archive::unpack(path)?;
        let description = read_description(path, &unpacked.root)?;
        let v3 = description.fmi_version.starts_with("3.");
        let platform = if v3 { v3::PLATFORM } else { PLATFORM };
        let library = binary_path(path, &unpacked.root, platform, &description)?;
        let binary = if v3 {
            Binary::V3(Arc::new(
                v3::Functions::load(&library).map_err(|e| named_after(path, e))?,
            ))
        } else {
            Binary::V2(Arc::new(
                v2::Functions::load(&library).map_err(|e| named_after(path, e))?,
            ))
        };
        let guid =
            CString::new(description.guid.as_str()).map_err(|_| Error::InvalidDescription {
                path: path.to_path_buf(),
                element: "fmiModelDescription".to_owned(),
                message: "the guid contains a NUL character".to_owned(),
            })?;
        let resources = unpacked.root.join("resources");
        let resources = if v3 {
            format!("{}{}", resources.display(), std::path::MAIN_SEPARATOR)
        } else {
            archive::file_uri(&resources)
        };
        let resources_uri = CString::new(resources).map_err(|_| {
            Error::config(path.display().to_string(), "path contains a NUL character")
        })?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                binary,
                description,
                source: path.to_path_buf(),
                root: unpacked.root,
                guid,
                resources_uri,
                _temp: unpacked.temp,
            }),
        })
    }

    pub(crate) fn guid_c(&self) -> &CString {
        &self.inner.guid
    }

    pub(crate) fn resources_uri_c(&self) -> &CString {
        &self.inner.resources_uri
    }

    /// What the FMU was opened from.
    pub fn source(&self) -> &Path {
        &self.inner.source
    }

    /// The unpacked folder.
    pub fn root(&self) -> &Path {
        &self.inner.root
    }

    /// The `resources/` folder as instantiation is given it: FMI 2.0 a `file://`
    /// URI, FMI 3.0 a path ending with a separator.
    pub fn resources_uri(&self) -> &str {
        self.inner.resources_uri.to_str().unwrap_or_default()
    }

    /// A name for messages: the model identifier and the file it came from.
    pub fn label(&self) -> String {
        format!(
            "{} ({})",
            self.inner.description.model_identifier,
            self.inner.source.display()
        )
    }

    /// What the importer read from modelDescription.xml.
    pub fn description(&self) -> &Description {
        &self.inner.description
    }

    /// The model identifier of the Co-Simulation interface (the binary's name).
    pub fn model_identifier(&self) -> &str {
        &self.inner.description.model_identifier
    }

    /// The description's GUID (FMI 3.0: its instantiation token).
    pub fn guid(&self) -> &str {
        &self.inner.description.guid
    }

    /// Every scalar variable, in file order.
    pub fn variables(&self) -> &[VarInfo] {
        &self.inner.description.variables
    }

    /// The variable named `name`, if there is one.
    pub fn variable(&self, name: &str) -> Option<&VarInfo> {
        self.inner
            .description
            .by_name
            .get(name)
            .and_then(|&i| self.inner.description.variables.get(i))
    }

    /// Like [`Fmu::variable`], but an unknown name is an error naming `context`
    /// and suggesting close names.
    pub fn lookup(&self, name: &str, context: &str) -> Result<&VarInfo> {
        if let Some(n) = self
            .inner
            .description
            .not_exchanged
            .iter()
            .find(|n| n.name == name)
        {
            return Err(Error::Variable {
                context: context.to_owned(),
                message: format!(
                    "variable '{name}' of {} is of type {}, which the importer does not exchange (it exchanges Float64, Int32, Boolean, String and Enumeration)",
                    self.label(),
                    n.type_name
                ),
            });
        }
        self.variable(name).ok_or_else(|| Error::UnknownVariable {
            context: context.to_owned(),
            fmu: self.label(),
            name: name.to_owned(),
            suggestions: suggestions(name, self.variables().iter().map(|v| v.name.as_str())),
        })
    }

    /// Creates an instance (`fmi2Instantiate` or `fmi3InstantiateCoSimulation`
    /// with this FMU's GUID or instantiation token and its resources).
    pub fn instantiate(&self, name: &str, options: InstanceOptions) -> Result<Instance> {
        Instance::new(self, &self.inner.binary, name, options)
    }
}

/// Reads and parses the description at the root of an unpacked FMU. The version
/// is read first, so that a file of another version gets a version error rather
/// than a list of what FMI 2.0 misses in it.
fn read_description(path: &Path, root: &Path) -> Result<Description> {
    let md_path = root.join("modelDescription.xml");
    if !md_path.is_file() {
        return Err(Error::NoModelDescription {
            path: path.to_path_buf(),
        });
    }
    let xml = std::fs::read_to_string(&md_path)
        .map_err(|e| Error::io(path, "cannot read modelDescription.xml", e))?;
    parse_description(path, &xml)
}

/// Parses the text of a modelDescription.xml; `path` names the FMU in errors.
pub fn parse_description(path: &Path, xml: &str) -> Result<Description> {
    match sniff_fmi_version(xml) {
        Some(found) if found.starts_with("3.") => v3::describe::parse(path, xml),
        Some(found) if found != "2.0" => Err(Error::FmiVersion {
            path: path.to_path_buf(),
            found,
        }),
        _ => v2::describe::parse(path, xml),
    }
}

/// Reads the description of a `.fmu` archive or an unpacked FMU folder without
/// loading its binary, so that an FMU built for another platform can be read.
pub fn describe(path: impl AsRef<Path>) -> Result<Description> {
    let path = path.as_ref();
    let unpacked = archive::unpack(path)?;
    read_description(path, &unpacked.root)
}

/// The binary for this platform, or an error listing the binaries the FMU has.
fn binary_path(
    path: &Path,
    root: &Path,
    platform: &str,
    description: &Description,
) -> Result<PathBuf> {
    let binaries = root.join("binaries");
    let file = format!("{}.{}", description.model_identifier, v2::LIBRARY_SUFFIX);
    let binary = binaries.join(platform).join(&file);
    if binary.is_file() {
        return Ok(binary);
    }
    let mut available: Vec<String> = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&binaries) {
        for entry in entries.flatten() {
            let platform = entry.file_name().to_string_lossy().into_owned();
            if let Ok(files) = std::fs::read_dir(entry.path()) {
                for file in files.flatten() {
                    available.push(format!("{platform}/{}", file.file_name().to_string_lossy()));
                }
            }
        }
    }
    available.sort();
    Err(Error::MissingBinary {
        path: path.to_path_buf(),
        expected: format!("binaries/{platform}/{file}"),
        available,
    })
}

/// A binary's load error told of the FMU it came from rather than its `.so`.
fn named_after(path: &Path, e: Error) -> Error {
    match e {
        Error::LoadBinary { message, .. } => Error::LoadBinary {
            path: path.to_path_buf(),
            message,
        },
        Error::MissingSymbols { symbols, .. } => Error::MissingSymbols {
            path: path.to_path_buf(),
            symbols,
        },
        Error::IncompatibleBinary { message, .. } => Error::IncompatibleBinary {
            path: path.to_path_buf(),
            message,
        },
        other => other,
    }
}

/// Reads `fmiVersion` from the root element without a full parse, so that the
/// right version's reader parses the file and an FMI 1.0 file gets a version error
/// rather than a list of missing attributes.
fn sniff_fmi_version(xml: &str) -> Option<String> {
    let start = xml.find("<fmiModelDescription")?;
    let rest = &xml[start..];
    let end = rest.find('>')?;
    let tag = &rest[..end];
    let at = tag.find("fmiVersion")?;
    let after = tag[at + "fmiVersion".len()..]
        .trim_start()
        .strip_prefix('=')?
        .trim_start();
    let quote = after.chars().next()?;
    if quote != '"' && quote != '\'' {
        return None;
    }
    let value = &after[1..];
    let close = value.find(quote)?;
    Some(value[..close].to_owned())
}

/// Up to three names within a small edit distance of `name`, or that `name`
/// abbreviates (a prefix of three or more characters: `resid` for `residual`).
pub(crate) fn suggestions<'a>(
    name: &str,
    candidates: impl Iterator<Item = &'a str>,
) -> Vec<String> {
    let limit = (name.chars().count() / 3).max(2);
    let lower = name.to_lowercase();
    let abbreviates = |c: &str| lower.chars().count() >= 3 && c.to_lowercase().starts_with(&lower);
    let mut scored: Vec<(usize, &str)> = candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, c)| *d <= limit || abbreviates(c))
        .collect();
    scored.sort();
    scored
        .into_iter()
        .take(3)
        .map(|(_, c)| format!("'{c}'"))
        .collect()
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniff_reads_the_root_attribute_only() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription
  modelName="x" fmiVersion = '1.0' guid="g">
<ModelVariables/></fmiModelDescription>"#;
        assert_eq!(sniff_fmi_version(xml).as_deref(), Some("1.0"));
        assert_eq!(sniff_fmi_version("<a/>"), None);
    }

    #[test]
    fn suggestions_find_close_names() {
        let names = ["ym", "y", "u_applied", "disturbance_time"];
        let s = suggestions("disturbance_tme", names.iter().copied());
        assert_eq!(s, vec!["'disturbance_time'".to_owned()]);
        assert!(suggestions("completely_else", names.iter().copied()).is_empty());
    }
}
