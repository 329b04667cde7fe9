//! Plain-text point lists (`.xyz`, `.txt`, `.csv`, `.pts`).
//!
//! # Reading
//!
//! One point per line, values separated by whitespace and/or commas. The column count decides
//! what a line holds, and is the same for every line of the file:
//!
//! | columns | meaning |
//! |---|---|
//! | 3 | `x y z` |
//! | 6 | `x y z nx ny nz` (always normals, never colours) |
//! | 9 | `x y z nx ny nz r g b` (colours are integers 0..=255) |
//!
//! `#` starts a comment that runs to the end of the line; blank lines are skipped; `\n` and
//! `\r\n` line endings may be mixed. When the first data line is a single integer it is taken as
//! the point count of a PTS file and skipped (the count itself is not trusted). Coordinates must
//! be finite (a NaN or infinite coordinate is an error naming the point and the line); normals
//! are kept as read. A file without any point is an error.
//!
//! # Writing
//!
//! 3 columns, 6 when the cloud has normals, 9 when it has normals and colours. Every number is
//! printed as the shortest decimal that parses back to the same `f64`, so a write–read round
//! trip is exact. Data the format cannot hold (triangles, edges, polylines, texture coordinates,
//! colours without normals) is refused with [`IoError::Unsupported`] rather than dropped.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, PointCloud, Vector3};

/// Line-oriented text helpers shared by the text readers (XYZ, OBJ, PCD headers).
pub(crate) mod text {
    use std::path::Path;

    use crate::io::IoError;

    /// Reads the whole file; an empty (or whitespace-only) file is [`IoError::Malformed`].
    pub(crate) fn read_nonempty(path: &Path, what: &str) -> Result<Vec<u8>, IoError> {
        let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
        if bytes.iter().all(|b| b.is_ascii_whitespace()) {
            return Err(IoError::malformed(path, "file", format!("empty file (no {what})")));
        }
        Ok(bytes)
    }

    /// Iterates over `(line number starting at 1, byte offset of the line, line bytes)`, with
    /// the line terminator (`\n` or `\r\n`) removed.
    pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, usize, &[u8])> + '_ {
        let mut offset = 0usize;
        let mut number = 0usize;
        std::iter::from_fn(move || {
            if offset >= bytes.len() {
                return None;
            }
            let start = offset;
            let rest = &bytes[start..];
            let (line, advance) = match rest.iter().position(|&b| b == b'\n') {
                Some(i) => (&rest[..i], i + 1),
                None => (rest, rest.len()),
            };
            offset += advance;
            number += 1;
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            Some((number, start, line))
        })
    }

    /// The line as UTF-8, or an error naming the line and the first bad byte.
    pub(crate) fn utf8<'a>(path: &Path, line_number: usize, line: &'a [u8]) -> Result<&'a str, IoError> {
        std::str::from_utf8(line).map_err(|e| {
            IoError::malformed(
                path,
                format!("line {line_number}"),
                format!("not valid UTF-8 text (bad byte at column {})", e.valid_up_to() + 1),
            )
        })
    }

    /// The line without its `#` comment, trimmed.
    pub(crate) fn strip_comment(line: &str) -> &str {
        match line.find('#') {
            Some(i) => line[..i].trim(),
            None => line.trim(),
        }
    }

    /// A token shortened for an error message.
    pub(crate) fn shown(token: &str) -> String {
        let mut s: String = token.chars().take(32).collect();
        if s.len() < token.len() {
            s.push('…');
        }
        s
    }

    /// Parses a number, with an error naming `what` and the offending token.
    pub(crate) fn parse_f64(
        path: &Path,
        location: &dyn Fn() -> String,
        token: &str,
        what: &str,
    ) -> Result<f64, IoError> {
        token.parse::<f64>().map_err(|_| {
            IoError::malformed(path, location(), format!("expected a number for {what}, found `{}`", shown(token)))
        })
    }
}

/// Reads an XYZ/TXT/CSV/PTS file.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the line for an
/// empty file, non-UTF-8 text, a non-numeric token, a column count other than 3/6/9 or different
/// from the first data line, a colour outside 0..=255, or a non-finite coordinate (also naming
/// the point).
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = text::read_nonempty(path, "points")?;
    // Every point line holds at least "0 0 0" (6 bytes with its line end), so this never
    // reserves more than the file can hold.
    let capacity = bytes.len() / 6 + 1;
    let mut positions: Vec<Point3> = Vec::with_capacity(capacity);
    let mut normals: Vec<Vector3> = Vec::new();
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut columns: Option<(usize, usize)> = None; // (count, line of first data row)
    let mut first_data_line = true;
    let mut values = [0f64; 6];
    for (number, _, raw) in text::lines(&bytes) {
        let line = text::strip_comment(text::utf8(path, number, raw)?);
        if line.is_empty() {
            continue;
        }
        let tokens = line.split(|c: char| c.is_ascii_whitespace() || c == ',').filter(|t| !t.is_empty());
        let location = || format!("line {number}");
        if first_data_line {
            first_data_line = false;
            let mut it = tokens.clone();
            if let (Some(only), None) = (it.next(), it.next()) {
                if only.parse::<u64>().is_ok() {
                    continue; // PTS point count line
                }
            }
        }
        let count = tokens.clone().count();
        match columns {
            None => {
                if !matches!(count, 3 | 6 | 9) {
                    return Err(IoError::malformed(
                        path,
                        location(),
                        format!("expected 3, 6 or 9 columns (x y z [nx ny nz [r g b]]), found {count}"),
                    ));
                }
                columns = Some((count, number));
                if count >= 6 {
                    normals.reserve(capacity);
                }
                if count == 9 {
                    colors.reserve(capacity);
                }
            }
            Some((expected, first)) if expected != count => {
                return Err(IoError::malformed(
                    path,
                    location(),
                    format!("expected {expected} columns like line {first}, found {count}"),
                ));
            }
            Some(_) => {}
        }
        let mut color = [0u8; 3];
        for (i, token) in tokens.enumerate() {
            if i < 6 {
                let what = ["x", "y", "z", "nx", "ny", "nz"][i];
                values[i] = text::parse_f64(path, &location, token, what)?;
            } else {
                color[i - 6] = token.parse::<u8>().map_err(|_| {
                    IoError::malformed(
                        path,
                        location(),
                        format!("expected a colour value 0..=255, found `{}`", text::shown(token)),
                    )
                })?;
            }
        }
        let p = Point3::new(values[0], values[1], values[2]);
        if !p.is_finite() {
            return Err(IoError::malformed(
                path,
                format!("point {} (line {number})", positions.len()),
                format!("non-finite coordinate ({}, {}, {})", p.x, p.y, p.z),
            ));
        }
        positions.push(p);
        if count >= 6 {
            normals.push(Vector3::new(values[3], values[4], values[5]));
        }
        if count == 9 {
            colors.push(color);
        }
    }
    let Some((count, _)) = columns else {
        return Err(IoError::malformed(path, "file", "no points (only comments, blank lines or a count line)"));
    };
    let cloud =
        PointCloud { positions, normals: (count >= 6).then_some(normals), colors: (count == 9).then_some(colors) };
    Ok(Dataset::from_cloud(cloud))
}

/// Checks what every point-only writer (XYZ, PCD, LAS) needs: consistent attribute lengths,
/// finite positions, and no topology or texture coordinates.
pub(crate) fn check_point_only(path: &Path, data: &Dataset, format: &str) -> Result<(), IoError> {
    let unsupported = |message: String| IoError::Unsupported { path: path.to_path_buf(), message };
    data.cloud.validate().map_err(|e| unsupported(e.to_string()))?;
    if let Some(i) = data.cloud.first_non_finite() {
        let p = data.cloud.positions[i];
        return Err(unsupported(format!("point {i} has a non-finite coordinate ({}, {}, {})", p.x, p.y, p.z)));
    }
    let topology =
        [("triangles", data.triangles.len()), ("edges", data.edges.len()), ("polylines", data.polylines.len())];
    for (what, n) in topology {
        if n > 0 {
            return Err(unsupported(format!("{format} stores points only; cannot write {n} {what}")));
        }
    }
    if data.texcoords.is_some() {
        return Err(unsupported(format!("{format} cannot store texture coordinates")));
    }
    Ok(())
}

/// Writes an XYZ file atomically (3, 6 or 9 columns, see the module documentation).
///
/// # Errors
/// [`IoError::Unsupported`] for triangles, edges, polylines, texture coordinates, colours
/// without normals, attribute arrays of the wrong length or non-finite positions;
/// [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    check_point_only(path, data, "XYZ")?;
    let cloud = &data.cloud;
    if cloud.colors.is_some() && cloud.normals.is_none() {
        return Err(IoError::Unsupported {
            path: path.to_path_buf(),
            message:
                "XYZ stores colours only after normals (x y z nx ny nz r g b); this cloud has colours but no normals"
                    .into(),
        });
    }
    write_atomic(path, |w| {
        let e = os_err(path);
        for (i, p) in cloud.positions.iter().enumerate() {
            write!(w, "{} {} {}", p.x, p.y, p.z).map_err(&e)?;
            if let Some(n) = &cloud.normals {
                let n = n[i];
                write!(w, " {} {} {}", n.x, n.y, n.z).map_err(&e)?;
            }
            if let Some(c) = &cloud.colors {
                let c = c[i];
                write!(w, " {} {} {}", c[0], c[1], c[2]).map_err(&e)?;
            }
            w.write_all(b"\n").map_err(&e)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip(cloud: PointCloud) -> Dataset {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.xyz");
        write(&path, &Dataset::from_cloud(cloud), &WriteOptions::default()).unwrap();
        read(&path).unwrap()
    }

    #[test]
    fn lines_strip_mixed_endings() {
        let got: Vec<_> = text::lines(b"a\r\nb\nc\r\n\nd").map(|(n, o, l)| (n, o, l.to_vec())).collect();
        assert_eq!(
            got,
            vec![
                (1, 0, b"a".to_vec()),
                (2, 3, b"b".to_vec()),
                (3, 5, b"c".to_vec()),
                (4, 8, vec![]),
                (5, 9, b"d".to_vec())
            ]
        );
    }

    #[test]
    fn roundtrip_is_exact_for_awkward_values() {
        let positions = vec![
            Point3::new(0.1, -0.0, 1e-300),
            Point3::new(5.0e5 + 0.123, 5.7e6 + 1.0 / 3.0, f64::MAX),
            Point3::new(f64::MIN_POSITIVE, -1.5e-7, 123_456_789.123_456_79),
        ];
        let got = roundtrip(PointCloud::from_positions(positions.clone()));
        for (a, b) in got.cloud.positions.iter().zip(&positions) {
            assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
    }

    #[test]
    fn roundtrip_with_normals_and_colours() {
        let cloud = PointCloud {
            positions: vec![Point3::new(1.0, 2.0, 3.0), Point3::new(-4.0, 5.5, 6.25)],
            normals: Some(vec![Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.6, 0.8, 0.0)]),
            colors: Some(vec![[0, 128, 255], [1, 2, 3]]),
        };
        assert_eq!(roundtrip(cloud.clone()).cloud, cloud);
        let no_colour = PointCloud { colors: None, ..cloud };
        assert_eq!(roundtrip(no_colour.clone()).cloud, no_colour);
    }
}
