//! An FMU's archive: opening one (a `.fmu` zip unpacked into a temporary folder,
//! or an already unpacked folder) and packing one.

use std::fs::File;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};

use tempfile::TempDir;

use crate::error::{Error, Result};

/// The unpacked FMU on disk. The temporary folder, if any, is removed on drop.
pub(crate) struct Unpacked {
    pub root: PathBuf,
    pub temp: Option<TempDir>,
}

/// The most files an archive (FMU or SSP) may hold.
pub const MAX_ENTRIES: usize = 100_000;

/// The most bytes an archive's files may hold once unpacked (4 GiB), so that a
/// malformed or hostile archive cannot fill the disk or the memory.
pub const MAX_UNPACKED_BYTES: u64 = 4 << 30;

/// Opens a zip archive and checks it against [`MAX_ENTRIES`] and
/// [`MAX_UNPACKED_BYTES`]; `action` says what failed if it cannot be read
/// ("cannot open the FMU").
pub(crate) fn open_zip(path: &Path, action: &'static str) -> Result<zip::ZipArchive<File>> {
    let file = File::open(path).map_err(|e| Error::io(path, action, e))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| Error::NotZip {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let too_big = |message: String| Error::NotZip {
        path: path.to_path_buf(),
        message,
    };
    if archive.len() > MAX_ENTRIES {
        return Err(too_big(format!(
            "{} files, more than the {MAX_ENTRIES} an archive may hold",
            archive.len()
        )));
    }
    let mut total: u64 = 0;
    for i in 0..archive.len() {
        let entry = archive
            .by_index_raw(i)
            .map_err(|e| too_big(e.to_string()))?;
        total = total.saturating_add(entry.size());
    }
    if total > MAX_UNPACKED_BYTES {
        return Err(too_big(format!(
            "its files unpack to {total} bytes, more than the {MAX_UNPACKED_BYTES} allowed"
        )));
    }
    Ok(archive)
}

pub(crate) fn unpack(path: &Path) -> Result<Unpacked> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, "cannot open the FMU", e))?;
    if meta.is_dir() {
        return Ok(Unpacked {
            root: path.to_path_buf(),
            temp: None,
        });
    }
    let mut archive = open_zip(path, "cannot open the FMU")?;
    let temp = tempfile::Builder::new()
        .prefix("harness-fmu-")
        .tempdir()
        .map_err(|e| Error::io(path, "cannot create a folder to unpack the FMU into", e))?;
    archive.extract(temp.path()).map_err(|e| Error::NotZip {
        path: path.to_path_buf(),
        message: format!("unpacking failed: {e}"),
    })?;
    Ok(Unpacked {
        root: temp.path().to_path_buf(),
        temp: Some(temp),
    })
}

/// A `file://` URI of a folder, with the characters RFC 3986 reserves escaped.
pub(crate) fn file_uri(dir: &Path) -> String {
    let absolute = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let mut uri = String::from("file://");
    for byte in absolute.to_string_lossy().bytes() {
        let keep = byte.is_ascii_alphanumeric() || b"/-._~".contains(&byte);
        if keep {
            uri.push(char::from(byte));
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    if !uri.ends_with('/') {
        uri.push('/');
    }
    uri
}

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
            .map_err(|e| Error::config(name, format!("cannot add it to the archive: {e}")))
    }

    /// Adds every file under `dir` as `prefix/<path relative to dir>` (no prefix if
    /// `prefix` is empty), depth first with the names of each folder sorted; nothing
    /// if `dir` is not a folder.
    pub fn add_tree(&mut self, dir: &Path, prefix: &str) -> Result<()> {
        if !dir.is_dir() {
            return Ok(());
        }
        let listing =
            std::fs::read_dir(dir).map_err(|e| Error::io(dir, "cannot list the folder", e))?;
        let mut entries = Vec::new();
        for entry in listing {
            entries.push(entry.map_err(|e| Error::io(dir, "cannot list the folder", e))?);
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
                    .map_err(|e| Error::io(&path, "cannot read the file", e))?;
                self.add_file(&name, &data)?;
            }
        }
        Ok(())
    }

    /// Writes the archive's directory; the output it was written to.
    pub fn finish(self) -> Result<W> {
        self.zip
            .finish()
            .map_err(|e| Error::config("FMU archive", format!("cannot finish it: {e}")))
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

    #[test]
    fn file_uri_escapes_spaces_and_keeps_slashes() {
        let uri = file_uri(Path::new("/tmp/a b/resources"));
        assert_eq!(uri, "file:///tmp/a%20b/resources/");
    }
}
