//! An FMU's archive: opening one (a `.fmu` zip unpacked into a temporary folder,
//! or an already unpacked folder) and packing one (with [`fmu_pack`]).

use std::fs::File;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

pub use fmu_pack::{pack_folder, PackError, Packer};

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_escapes_spaces_and_keeps_slashes() {
        let uri = file_uri(Path::new("/tmp/a b/resources"));
        assert_eq!(uri, "file:///tmp/a%20b/resources/");
    }
}
