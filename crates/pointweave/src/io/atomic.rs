//! Atomic file writes: write to a temporary file next to the target, then rename.
//!
//! The temporary files being written are registered, so that a program stopped by a signal can
//! remove them ([`remove_unfinished`]; the CLI does so on Ctrl-C): neither a partial output nor a
//! stray temporary file is left, and an existing output is never touched by a run that fails.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::IoError;

/// The temporary files of the writes in progress.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes the temporary files of every write still in progress (for a signal handler that is
/// about to end the process). Returns how many it removed.
pub fn remove_unfinished() -> usize {
    remove_unfinished_where(|_| true)
}

/// [`remove_unfinished`] for the temporary files that `select` accepts.
fn remove_unfinished_where(select: impl Fn(&Path) -> bool) -> usize {
    let Ok(list) = UNFINISHED.lock() else { return 0 };
    list.iter().filter(|p| select(p) && std::fs::remove_file(p).is_ok()).count()
}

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
    if let Ok(mut list) = UNFINISHED.lock() {
        list.push(tmp.clone());
    }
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
    if let Ok(mut list) = UNFINISHED.lock() {
        list.retain(|p| p != &tmp);
    }
    result
}

/// Converts a write error on `path` into an [`IoError`]; for use with `?` inside writers.
pub fn os_err(path: &Path) -> impl Fn(std::io::Error) -> IoError + '_ {
    move |e| IoError::os(path, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interrupted_write_leaves_neither_output_nor_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        std::fs::write(&path, b"old").unwrap();
        // The signal handler runs while the write is in progress.
        let result = write_atomic(&path, |w| {
            w.write_all(b"partial").map_err(os_err(&path))?;
            // (Only this test's files: other tests write in parallel in this process.)
            assert_eq!(remove_unfinished_where(|p| p.starts_with(dir.path())), 1, "the temporary file is registered");
            Ok(())
        });
        assert!(result.is_err(), "the rename of a removed temporary file fails");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.txt")]);
        // A finished write is no longer registered.
        write_atomic(&path, |w| w.write_all(b"new").map_err(os_err(&path))).unwrap();
        assert_eq!(remove_unfinished_where(|p| p.starts_with(dir.path())), 0);
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
    }
}
