//! Writes FMU archives (and any zip of a folder, as SSP packages): entries in
//! the order added, deflated, with the mode an unpacked FMU needs, so the same
//! files give the same bytes.
//!
//! A crate of its own so that the build tool packing the FMUs compiles without
//! the importer (whose FMI headers need libclang): `cargo xtask setup` must build
//! on a machine that has nothing installed yet.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

/// What failed while packing.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// An entry could not be written.
    #[error("{name}: cannot add it to the archive: {source}")]
    Add {
        name: String,
        source: zip::result::ZipError,
    },
    /// A file or folder to pack could not be read.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: std::io::Error,
    },
    /// The archive's directory could not be written.
    #[error("FMU archive: cannot finish it: {0}")]
    Finish(zip::result::ZipError),
}

impl PackError {
    fn io(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        PackError::Io {
            path: path.to_owned(),
            action,
            source,
        }
    }
}

/// The result of packing.
pub type Result<T> = std::result::Result<T, PackError>;

/// Writes an FMU archive entry by entry, deflated, each entry with the mode an
/// unpacked FMU needs: 0o755 under `binaries/` (shared libraries), 0o644 otherwise.
/// The entries are in the order added, so the same files give the same bytes.
pub struct Packer<W: Write + Seek> {
    zip: zip::ZipWriter<W>,
}

impl<W: Write + Seek> Packer<W> {
    /// An empty archive written to `out`.
    pub fn new(out: W) -> Self {
        Packer {
            zip: zip::ZipWriter::new(out),
        }
    }

    /// Adds `data` as the entry `name` (`/`-separated).
    pub fn add_file(&mut self, name: &str, data: &[u8]) -> Result<()> {
        let mode = if name.starts_with("binaries/") {
            0o755
        } else {
            0o644
        };
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(mode);
        self.zip
            .start_file(name, options)
            .and_then(|()| {
                self.zip
                    .write_all(data)
                    .map_err(zip::result::ZipError::from)
            })
            .map_err(|source| PackError::Add {
                name: name.to_owned(),
                source,
            })
    }

    /// Adds every file under `dir` as `prefix/<path relative to dir>` (no prefix if
    /// `prefix` is empty), depth first with the names of each folder sorted; nothing
    /// if `dir` is not a folder.
    pub fn add_tree(&mut self, dir: &Path, prefix: &str) -> Result<()> {
        if !dir.is_dir() {
            return Ok(());
        }
        let listing =
            std::fs::read_dir(dir).map_err(|e| PackError::io(dir, "cannot list the folder", e))?;
        let mut entries = Vec::new();
        for entry in listing {
            entries.push(entry.map_err(|e| PackError::io(dir, "cannot list the folder", e))?);
        }
        entries.sort_by_key(|e| e.file_name());
        for entry in entries {
            let path = entry.path();
            let file_name = entry.file_name();
            let file_name = file_name.to_string_lossy();
            let name = if prefix.is_empty() {
                file_name.into_owned()
            } else {
                format!("{prefix}/{file_name}")
            };
            if path.is_dir() {
                self.add_tree(&path, &name)?;
            } else {
                let data = std::fs::read(&path)
                    .map_err(|e| PackError::io(&path, "cannot read the file", e))?;
                self.add_file(&name, &data)?;
            }
        }
        Ok(())
    }

    /// Writes the archive's directory; the output it was written to.
    pub fn finish(self) -> Result<W> {
        self.zip.finish().map_err(PackError::Finish)
    }
}

/// An unpacked FMU folder as the bytes of its `.fmu` archive, files in the order of
/// [`Packer::add_tree`].
pub fn pack_folder(folder: &Path) -> Result<Vec<u8>> {
    let mut packer = Packer::new(std::io::Cursor::new(Vec::new()));
    packer.add_tree(folder, "")?;
    Ok(packer.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_folders_keep_order_modes_and_contents() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        for (name, text) in [
            ("modelDescription.xml", "<a/>"),
            ("binaries/linux64/M.so", "elf"),
            ("resources/b/c.txt", "c"),
            ("resources/a.txt", "a"),
        ] {
            let path = root.join(name);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, text).unwrap();
        }
        let bytes = pack_folder(root).unwrap();
        assert_eq!(pack_folder(root).unwrap(), bytes);
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        let mut entries = Vec::new();
        for i in 0..zip.len() {
            let mut file = zip.by_index(i).unwrap();
            let mut text = String::new();
            std::io::Read::read_to_string(&mut file, &mut text).unwrap();
            let mode = file.unix_mode().unwrap() & 0o777;
            entries.push((file.name().unwrap().into_owned(), mode, text));
        }
        let expected = [
            ("binaries/linux64/M.so", 0o755, "elf"),
            ("modelDescription.xml", 0o644, "<a/>"),
            ("resources/a.txt", 0o644, "a"),
            ("resources/b/c.txt", 0o644, "c"),
        ]
        .map(|(n, m, t)| (n.to_owned(), m, t.to_owned()));
        assert_eq!(entries, expected);
    }
}
