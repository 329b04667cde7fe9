//! Files for reader tests: write hand-made bytes, and check the error a reader gives on them.

use std::path::{Path, PathBuf};

use pointweave::io::{Dataset, IoError};

/// Writes `bytes` to `dir/name` and returns the path.
///
/// # Panics
/// If the file cannot be written (a test set-up failure).
pub fn write_bytes(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}

/// Asserts that `result` is a one-line [`IoError::Malformed`] naming `path`, whose location
/// contains `location` and whose message contains `message`.
///
/// # Panics
/// When it is not (that is the assertion).
pub fn assert_malformed(result: Result<Dataset, IoError>, path: &Path, location: &str, message: &str) {
    match result {
        Err(e @ IoError::Malformed { .. }) => {
            let text = e.to_string();
            let IoError::Malformed { path: p, location: l, message: m } = e else { unreachable!() };
            assert_eq!(p, path);
            assert!(l.contains(location), "location {l:?} should contain {location:?} ({text})");
            assert!(m.contains(message), "message {m:?} should contain {message:?} ({text})");
            assert!(text.contains(&path.display().to_string()), "{text}");
            assert!(!text.contains('\n'), "error must be one line: {text:?}");
        }
        Err(e) => panic!("expected Malformed, got {e}"),
        Ok(d) => panic!(
            "expected Malformed ({location}: {message}), got {} points and {} triangles",
            d.cloud.len(),
            d.triangles.len()
        ),
    }
}
