//! File helpers shared by the readers and writers: opening with the path in
//! the error, and atomic writes (a temporary file beside the target, then a
//! rename, so a reader never sees a half-written file).

use std::fs::File;
use std::path::Path;

use crate::ModelError;

/// Opens `path` for reading.
pub(crate) fn open(path: &Path) -> Result<File, ModelError> {
    File::open(path).map_err(|source| io_error(path, source))
}

/// An I/O error naming `path`.
pub(crate) fn io_error(path: &Path, source: std::io::Error) -> ModelError {
    ModelError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Whether the file name ends in `.gz`.
pub(crate) fn wants_gzip(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// Runs `write` on a temporary file `.NAME.tmp-XXXXXX` next to `path`
/// (`tempfile`'s unique names), syncs it and renames it over `path`. On failure the
/// temporary file is removed and `path` is untouched.
pub(crate) fn atomic_write(
    path: &Path,
    write: impl FnOnce(&File) -> Result<(), ModelError>,
) -> Result<(), ModelError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}.tmp-"))
        .tempfile_in(dir)
        .map_err(|source| io_error(path, source))?;
    write(tmp.as_file())?;
    tmp.as_file()
        .sync_all()
        .map_err(|source| io_error(tmp.path(), source))?;
    tmp.persist(path).map_err(|e| io_error(path, e.error))?;
    Ok(())
}
