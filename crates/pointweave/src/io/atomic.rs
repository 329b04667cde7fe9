//! Atomic file writes: write to a temporary file next to the target, then rename.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::IoError;

/// Writes `path` atomically: `write` fills a buffered temporary file in the same directory, which
/// is flushed, synced and renamed over `path` only if `write` succeeded. On any error the
/// temporary file is removed and `path` is left as it was.
///
/// # Errors
/// [`IoError::Os`] for operating-system errors, or whatever `write` returned.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), IoError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), IoError>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| IoError::os(&tmp, e))?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush().map_err(|e| IoError::os(path, e))?;
        let file = w.into_inner().map_err(|e| IoError::os(path, e.into_error()))?;
        file.sync_all().map_err(|e| IoError::os(path, e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| IoError::os(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Converts a write error on `path` into an [`IoError`]; for use with `?` inside writers.
pub fn os_err(path: &Path) -> impl Fn(std::io::Error) -> IoError + '_ {
    move |e| IoError::os(path, e)
}
