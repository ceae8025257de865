//! Opening an FMU: a `.fmu` zip archive (unpacked into a temporary folder) or an
//! already unpacked folder.

use std::fs::File;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

use crate::error::{Error, Result};

/// The unpacked FMU on disk. The temporary folder, if any, is removed on drop.
pub(crate) struct Unpacked {
    pub root: PathBuf,
    pub temp: Option<TempDir>,
}

pub(crate) fn unpack(path: &Path) -> Result<Unpacked> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, "cannot open the FMU", e))?;
    if meta.is_dir() {
        return Ok(Unpacked {
            root: path.to_path_buf(),
            temp: None,
        });
    }
    let file = File::open(path).map_err(|e| Error::io(path, "cannot open the FMU", e))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| Error::NotZip {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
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
