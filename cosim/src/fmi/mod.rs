//! FMI 2.0 Co-Simulation importer.
//!
//! [`Fmu::open`] unpacks (if needed), parses and checks modelDescription.xml, and
//! loads `binaries/linux64/<modelIdentifier>.so` once; [`Fmu::instantiate`]
//! creates any number of independent [`Instance`]s from that one binary. An `Fmu`
//! is a cheap handle (`Arc`), shareable between threads.

mod api;
mod archive;
mod describe;
mod instance;

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use describe::{BaseType, Causality, Description, VarInfo, Variability, WireType};
pub use instance::{FmuState, Instance, InstanceOptions, State, StepOutcome};

use crate::error::{Error, Result};

/// The platform folder this build loads binaries from.
pub const PLATFORM: &str = if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
    "linux64"
} else if cfg!(all(target_os = "linux", target_pointer_width = "32")) {
    "linux32"
} else if cfg!(all(target_os = "macos")) {
    "darwin64"
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    "win64"
} else {
    "win32"
};

const LIBRARY_SUFFIX: &str = if cfg!(target_os = "macos") {
    "dylib"
} else if cfg!(target_os = "windows") {
    "dll"
} else {
    "so"
};

struct Inner {
    /// First field: dropped (library closed) before the folder is removed.
    api: api::Api,
    description: Description,
    source: PathBuf,
    root: PathBuf,
    guid: CString,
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
        let md_path = unpacked.root.join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(Error::NoModelDescription {
                path: path.to_path_buf(),
            });
        }
        let xml = std::fs::read_to_string(&md_path)
            .map_err(|e| Error::io(path, "cannot read modelDescription.xml", e))?;
        let description = describe::parse(path, &xml)?;

        let binaries = unpacked.root.join("binaries");
        let binary = binaries
            .join(PLATFORM)
            .join(format!("{}.{LIBRARY_SUFFIX}", description.model_identifier));
        if !binary.is_file() {
            let mut available: Vec<String> = Vec::new();
            if let Ok(entries) = std::fs::read_dir(&binaries) {
                for entry in entries.flatten() {
                    let platform = entry.file_name().to_string_lossy().into_owned();
                    if let Ok(files) = std::fs::read_dir(entry.path()) {
                        for file in files.flatten() {
                            available
                                .push(format!("{platform}/{}", file.file_name().to_string_lossy()));
                        }
                    }
                }
            }
            available.sort();
            return Err(Error::MissingBinary {
                path: path.to_path_buf(),
                expected: format!(
                    "binaries/{PLATFORM}/{}.{LIBRARY_SUFFIX}",
                    description.model_identifier
                ),
                available,
            });
        }
        let api = api::Api::load(&binary).map_err(|e| match e {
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
        })?;
        let guid =
            CString::new(description.guid.as_str()).map_err(|_| Error::InvalidDescription {
                path: path.to_path_buf(),
                element: "fmiModelDescription".to_owned(),
                message: "the guid contains a NUL character".to_owned(),
            })?;
        let resources_uri = CString::new(archive::file_uri(&unpacked.root.join("resources")))
            .map_err(|_| {
                Error::config(path.display().to_string(), "path contains a NUL character")
            })?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                api,
                description,
                source: path.to_path_buf(),
                root: unpacked.root,
                guid,
                resources_uri,
                _temp: unpacked.temp,
            }),
        })
    }

    pub(crate) fn api(&self) -> &api::Api {
        &self.inner.api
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

    /// The `file://` URI of the `resources/` folder passed to `fmi2Instantiate`.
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

    pub fn description(&self) -> &Description {
        &self.inner.description
    }

    pub fn model_identifier(&self) -> &str {
        &self.inner.description.model_identifier
    }

    pub fn guid(&self) -> &str {
        &self.inner.description.guid
    }

    pub fn variables(&self) -> &[VarInfo] {
        &self.inner.description.variables
    }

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
        self.variable(name).ok_or_else(|| Error::UnknownVariable {
            context: context.to_owned(),
            fmu: self.label(),
            name: name.to_owned(),
            suggestions: suggestions(name, self.variables().iter().map(|v| v.name.as_str())),
        })
    }

    /// Creates an instance (`fmi2Instantiate` with this FMU's GUID and resources).
    pub fn instantiate(&self, name: &str, options: InstanceOptions) -> Result<Instance> {
        Instance::new(self, name, options)
    }
}

/// Up to three names within a small edit distance of `name`.
pub(crate) fn suggestions<'a>(
    name: &str,
    candidates: impl Iterator<Item = &'a str>,
) -> Vec<String> {
    let limit = (name.chars().count() / 3).max(2);
    let mut scored: Vec<(usize, &str)> = candidates
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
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
    fn suggestions_find_close_names() {
        let names = ["ym", "y", "u_applied", "disturbance_time"];
        let s = suggestions("disturbance_tme", names.iter().copied());
        assert_eq!(s, vec!["'disturbance_time'".to_owned()]);
        assert!(suggestions("completely_else", names.iter().copied()).is_empty());
    }
}
