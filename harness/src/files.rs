//! Atomic file output: write beside the target, then rename, so a reader never sees a
//! half-written file and an earlier good file survives a failed rewrite.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file in the same directory.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_atomic_with(path, |w| w.write_all(bytes).map_err(|e| e.to_string()))
}

/// Runs `fill` on a temporary file in `path`'s directory and renames it to `path`.
pub(crate) fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<(), String>,
) -> Result<(), String> {
    let dir = parent_dir(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(".tmp-");
    // Temporary files are private (0600) by default; outputs are ordinary files, so
    // ask for 0666 and let the umask decide, as File::create does.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder
        .tempfile_in(&dir)
        .map_err(|e| format!("{}: cannot create a temporary file: {e}", dir.display()))?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| format!("{}: {e}", path.display()))?;
        w.flush()
            .map_err(|e| format!("{}: write failed: {e}", path.display()))?;
    }
    tmp.persist(path)
        .map_err(|e| format!("{}: cannot rename into place: {}", path.display(), e.error))?;
    Ok(())
}

/// Creates the file through `render(tmp_path)` (for writers that insist on a path and
/// infer the format from its extension), then renames it to `path`.
pub(crate) fn write_atomic_via_path(
    path: &Path,
    render: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let dir = parent_dir(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".tmp-{}-{name}", std::process::id()));
    let outcome = render(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path)
            .map_err(|e| format!("{}: cannot rename into place: {e}", path.display()))
    });
    if outcome.is_err() {
        // The temporary file may not exist; nothing else to clean up.
        let _ = std::fs::remove_file(&tmp);
    }
    outcome
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let err = write_atomic_with(&p, |_| Err("boom".into())).unwrap_err();
        assert!(err.contains("boom") && err.contains("a.txt"), "{err}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let err = write_atomic_via_path(&p, |_| Err("render failed".into())).unwrap_err();
        assert!(err.contains("render failed"));
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_ne!(
                mode & 0o044,
                0,
                "readable by others as with File::create: {mode:o}"
            );
        }
    }
}
