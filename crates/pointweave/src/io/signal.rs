//! One-column text signals (`.csv`, `.txt`, `.dat`): a 1D function sampled at equal steps, such
//! as a histogram or a profile, for the smoothing of signals (ALGORITHMS.md §9.8).
//!
//! # Reading
//!
//! One number per line. `#` starts a comment; blank lines are skipped; `\n` and `\r\n` may be
//! mixed. The first data line may be a header (a line that is not a number, such as `value`).
//! A line with more than one field (separated by commas or whitespace) is an error: several
//! columns are a point list (see [`super::xyz`]). Values must be finite. A file without any
//! value is an error.
//!
//! # Writing
//!
//! One value per line, each the shortest decimal that parses back to the same `f64`; written
//! atomically.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::xyz::text;
use super::IoError;

fn fields(line: &str) -> impl Iterator<Item = &str> + Clone {
    line.split(|c: char| c.is_ascii_whitespace() || c == ',').filter(|t| !t.is_empty())
}

/// Whether `path` looks like a one-column signal: a text extension (`csv`, `txt`, `dat`) and a
/// single field on each of its first two data lines (the header line aside). Unreadable files
/// are not signals (the real reader reports the error).
pub fn is_signal_file(path: &Path) -> bool {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if !matches!(ext.as_str(), "csv" | "txt" | "dat") {
        return false;
    }
    let Ok(bytes) = std::fs::read(path) else { return false };
    let mut seen = 0;
    for (_, _, raw) in text::lines(&bytes) {
        let Ok(line) = std::str::from_utf8(raw) else { return false };
        let line = text::strip_comment(line);
        if line.is_empty() {
            continue;
        }
        if fields(line).count() != 1 {
            return false;
        }
        seen += 1;
        if seen == 2 {
            break;
        }
    }
    seen > 0
}

/// Reads a one-column signal (module docs).
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the line for an
/// empty file, non-UTF-8 text, a line with several fields, a non-numeric value after the header
/// or a non-finite value.
pub fn read_signal(path: &Path) -> Result<Vec<f64>, IoError> {
    let bytes = text::read_nonempty(path, "values")?;
    // Every value line holds at least one digit and its line end.
    let mut values = Vec::with_capacity(bytes.len() / 2 + 1);
    let mut first = true;
    for (number, _, raw) in text::lines(&bytes) {
        let line = text::strip_comment(text::utf8(path, number, raw)?);
        if line.is_empty() {
            continue;
        }
        let location = || format!("line {number}");
        let mut it = fields(line);
        let count = it.clone().count();
        if count != 1 {
            return Err(IoError::malformed(
                path,
                location(),
                format!("expected one value per line (a one-column signal), found {count} fields"),
            ));
        }
        let token = it.next().expect("one field");
        let header = first && token.parse::<f64>().is_err();
        first = false;
        if header {
            continue;
        }
        let v = text::parse_f64(path, &location, token, "the value")?;
        if !v.is_finite() {
            return Err(IoError::malformed(path, location(), format!("value {} is not finite", values.len())));
        }
        values.push(v);
    }
    if values.is_empty() {
        return Err(IoError::malformed(path, "file", "no values"));
    }
    Ok(values)
}

/// Writes `values` one per line, atomically (module docs).
///
/// # Errors
/// [`IoError::Os`] for operating-system errors.
pub fn write_signal(path: &Path, values: &[f64]) -> Result<(), IoError> {
    write_atomic(path, |w| {
        for v in values {
            writeln!(w, "{v}").map_err(os_err(path))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_header_comments_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.csv");
        std::fs::write(&p, "value\r\n1.5\n# note\n\n-2e-3 # trailing\n7\n").unwrap();
        assert!(is_signal_file(&p));
        assert_eq!(read_signal(&p).unwrap(), vec![1.5, -2e-3, 7.0]);
        let values = vec![0.1, 1.0 / 3.0, -1e300, 5e-324];
        write_signal(&p, &values).unwrap();
        assert_eq!(read_signal(&p).unwrap(), values);
        for (content, needle) in [
            ("1 2\n", "line 1: expected one value per line"),
            ("1\nx\n", "line 2: expected a number"),
            ("1\nNaN\n", "line 2: value 1 is not finite"),
            ("header\n", "no values"),
            ("", "empty file"),
        ] {
            std::fs::write(&p, content).unwrap();
            let e = read_signal(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{content:?}: {e}");
        }
        std::fs::write(&p, "1 2 3\n4 5 6\n").unwrap();
        assert!(!is_signal_file(&p));
        assert!(!is_signal_file(&dir.path().join("s.ply")));
    }
}
