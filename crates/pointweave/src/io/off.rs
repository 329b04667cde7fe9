//! OFF (Object File Format) reading and writing.
//!
//! # Reading
//!
//! The headers `OFF`, `COFF` (per-vertex colours), `NOFF` (per-vertex normals) and `CNOFF` (both)
//! are read; the counts `vertices faces [edges]` may follow the keyword on the same line or stand
//! on the next one. `#` starts a comment (anywhere on a line) and blank lines are ignored. One
//! vertex or face per line:
//!
//! * vertex: `x y z`, then `nx ny nz` for `N…OFF`, then `r g b [a]` for `C…OFF`. Colours written
//!   as integers are taken as 0–255, colours with a decimal point or exponent as 0–1.
//! * face: `n i0 … i(n-1)`, optionally followed by a face colour (up to four values, ignored).
//!   Polygons are fan-triangulated (`[i0, ik, ik+1]`). The edge count of the header is ignored.
//!
//! Binary OFF and the `ST`, `4` and `n` variants are rejected with [`IoError::Malformed`], as are
//! missing or garbled magic, fewer records than announced or data after the last face,
//! non-numeric values, non-finite coordinates (naming the vertex), faces with fewer than three
//! vertices and faces whose indices are negative or past the vertex list (naming the face and the
//! index). Memory is reserved only up to what the remaining bytes can hold. Every error names the
//! file, the element and the line.
//!
//! # Writing
//!
//! Plain text with shortest round-trip formatting of every `f64` (no precision is lost):
//! `OFF` for positions and triangles, `NOFF`/`COFF`/`CNOFF` when normals and/or colours are
//! present (colours as integer `r g b 255`), counts `vertices faces 0`.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::ply::{check_for_write, excerpt, format_f64, parse_number};
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, Vector3};

/// Non-blank, comment-stripped lines with their numbers, tokenized.
struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    /// Fills `out` with the tokens of the next line that has any, returning its number.
    fn next_tokens(&mut self, out: &mut Vec<&'a [u8]>) -> Option<usize> {
        while self.pos < self.data.len() {
            let rest = &self.data[self.pos..];
            let (line, next) = match rest.iter().position(|&b| b == b'\n') {
                Some(i) => (&rest[..i], self.pos + i + 1),
                None => (rest, self.data.len()),
            };
            self.pos = next;
            self.line += 1;
            let line = match line.iter().position(|&b| b == b'#') {
                Some(i) => &line[..i],
                None => line,
            };
            out.clear();
            out.extend(line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()));
            if !out.is_empty() {
                return Some(self.line);
            }
        }
        None
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

fn token_str(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(&tok[..tok.len().min(24)]).into_owned();
    if tok.len() > 24 {
        format!("{s}…")
    } else {
        s
    }
}

/// Parses a non-negative integer count or index token.
fn parse_integer(tok: &[u8]) -> Option<i64> {
    std::str::from_utf8(tok).ok()?.parse::<i64>().ok()
}

/// Reads an OFF file.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the line and the
/// vertex or face of the first problem (see the [module documentation](self)).
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    parse(path, &bytes)
}

/// Parses OFF `bytes`; `path` is only used in error messages.
fn parse(path: &Path, bytes: &[u8]) -> Result<Dataset, IoError> {
    let mut lines = Lines { data: bytes, pos: 0, line: 0 };
    let mut toks: Vec<&[u8]> = Vec::new();
    let Some(magic_line) = lines.next_tokens(&mut toks) else {
        return Err(IoError::malformed(path, "header", "empty file (no OFF header)"));
    };
    let loc = |line: usize| format!("line {line}");
    let magic = toks[0];
    let (normals, colours) = match magic {
        b"OFF" => (false, false),
        b"COFF" => (false, true),
        b"NOFF" => (true, false),
        b"CNOFF" => (true, true),
        m if m.ends_with(b"OFF") && m.is_ascii() => {
            return Err(IoError::malformed(
                path,
                loc(magic_line),
                format!("unsupported OFF variant `{}` (supported: OFF, COFF, NOFF, CNOFF)", token_str(m)),
            ))
        }
        m => {
            return Err(IoError::malformed(
                path,
                loc(magic_line),
                format!("missing OFF magic: expected OFF, COFF, NOFF or CNOFF, found {}", excerpt(m)),
            ))
        }
    };
    if toks.get(1).is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY")) {
        return Err(IoError::malformed(path, loc(magic_line), "binary OFF is not supported"));
    }
    let counts_line = if toks.len() > 1 {
        toks.remove(0);
        magic_line
    } else {
        lines.next_tokens(&mut toks).ok_or_else(|| {
            IoError::malformed(path, format!("line {}", lines.line + 1), "file ends before the counts line")
        })?
    };
    if !(2..=3).contains(&toks.len()) {
        return Err(IoError::malformed(
            path,
            loc(counts_line),
            format!("expected `vertices faces [edges]` counts, found {} values", toks.len()),
        ));
    }
    let mut counts = [0u64; 3];
    for (i, tok) in toks.iter().enumerate() {
        counts[i] = parse_integer(tok).and_then(|v| u64::try_from(v).ok()).ok_or_else(|| {
            IoError::malformed(
                path,
                loc(counts_line),
                format!("count `{}` is not a non-negative integer", token_str(tok)),
            )
        })?;
    }
    let [vertex_count, face_count, _edge_count] = counts;
    if vertex_count > u32::MAX as u64 {
        return Err(IoError::malformed(
            path,
            loc(counts_line),
            format!("{vertex_count} vertices announced; at most 2^32 - 1 are supported"),
        ));
    }

    // A vertex line holds at least "0 0 0\n" (6 bytes), a face line "3 0 0 0\n" (8 bytes).
    let capacity =
        |count: u64, min_line: usize, remaining: usize| count.min((remaining / min_line + 1) as u64) as usize;
    let mut data = Dataset::default();
    let mut positions = Vec::with_capacity(capacity(vertex_count, 6, lines.remaining()));
    let mut normal_values: Option<Vec<Vector3>> = normals.then(|| Vec::with_capacity(positions.capacity()));
    let mut colour_values: Option<Vec<[u8; 3]>> = colours.then(|| Vec::with_capacity(positions.capacity()));
    let base = 3 + if normals { 3 } else { 0 };
    for index in 0..vertex_count {
        let Some(line) = lines.next_tokens(&mut toks) else {
            return Err(IoError::malformed(
                path,
                format!("line {} (end of file), vertex {index}", lines.line + 1),
                format!("file ends after {index} of {vertex_count} vertices announced by the header"),
            ));
        };
        let loc = || format!("line {line}, vertex {index}");
        let ok_len = if colours { toks.len() == base + 3 || toks.len() == base + 4 } else { toks.len() == base };
        if !ok_len {
            return Err(IoError::malformed(
                path,
                loc(),
                format!(
                    "expected {base} values{} per vertex, found {}",
                    if colours { " and 3 or 4 colour values" } else { "" },
                    toks.len()
                ),
            ));
        }
        let mut values = [0.0f64; 6];
        for (k, tok) in toks[..base].iter().enumerate() {
            values[k] = parse_number(tok)
                .ok_or_else(|| IoError::malformed(path, loc(), format!("`{}` is not a number", token_str(tok))))?;
        }
        let p = Point3::new(values[0], values[1], values[2]);
        if !p.is_finite() {
            return Err(super::non_finite_vertex(path, loc(), index, p));
        }
        positions.push(p);
        if let Some(nv) = normal_values.as_mut() {
            nv.push(Vector3::new(values[3], values[4], values[5]));
        }
        if let Some(cv) = colour_values.as_mut() {
            let mut c = [0u8; 3];
            for (k, tok) in toks[base..base + 3].iter().enumerate() {
                let v = parse_number(tok).ok_or_else(|| {
                    IoError::malformed(path, loc(), format!("colour `{}` is not a number", token_str(tok)))
                })?;
                let float = tok.iter().any(|b| matches!(b, b'.' | b'e' | b'E'));
                let v = if float { v * 255.0 } else { v };
                c[k] = v.round().clamp(0.0, 255.0) as u8;
            }
            cv.push(c);
        }
    }
    data.cloud.positions = positions;
    data.cloud.normals = normal_values;
    data.cloud.colors = colour_values;

    data.triangles.reserve(capacity(face_count, 8, lines.remaining()));
    let mut poly: Vec<u32> = Vec::new();
    for index in 0..face_count {
        let Some(line) = lines.next_tokens(&mut toks) else {
            return Err(IoError::malformed(
                path,
                format!("line {} (end of file), face {index}", lines.line + 1),
                format!("file ends after {index} of {face_count} faces announced by the header"),
            ));
        };
        let loc = || format!("line {line}, face {index}");
        let n = parse_integer(toks[0]).ok_or_else(|| {
            IoError::malformed(path, loc(), format!("vertex count `{}` is not an integer", token_str(toks[0])))
        })?;
        if n < 3 {
            return Err(IoError::malformed(
                path,
                loc(),
                format!("face {index} has {n} vertices; a face needs at least 3"),
            ));
        }
        let available = toks.len() - 1;
        if (n as u64) > available as u64 {
            return Err(IoError::malformed(
                path,
                loc(),
                format!("face {index} announces {n} vertices but the line holds only {available} values"),
            ));
        }
        let n = n as usize;
        if available - n > 4 {
            return Err(IoError::malformed(
                path,
                loc(),
                format!(
                    "face {index}: {} values after the {n} vertex indices (at most a 4-value colour is allowed)",
                    available - n
                ),
            ));
        }
        poly.clear();
        for tok in &toks[1..=n] {
            let Some(v) = parse_integer(tok) else {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!("face {index}: vertex index `{}` is not an integer", token_str(tok)),
                ));
            };
            if v < 0 {
                return Err(IoError::malformed(path, loc(), format!("face {index} has a negative vertex index {v}")));
            }
            if v as u64 >= vertex_count {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!(
                        "face {index} refers to vertex {v}, past the end of the vertex list ({vertex_count} vertices)"
                    ),
                ));
            }
            poly.push(v as u32);
        }
        for tok in &toks[n + 1..] {
            if parse_number(tok).is_none() {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!("face {index}: colour `{}` is not a number", token_str(tok)),
                ));
            }
        }
        for k in 1..n - 1 {
            data.triangles.push([poly[0], poly[k], poly[k + 1]]);
        }
    }
    if let Some(line) = lines.next_tokens(&mut toks) {
        return Err(IoError::malformed(
            path,
            format!("line {line}"),
            format!("extra data after the last face announced by the header: `{}`", token_str(toks[0])),
        ));
    }
    Ok(data)
}

/// Writes an OFF file atomically (`options` is unused: OFF is text only).
///
/// # Errors
/// [`IoError::Unsupported`] when the data holds edges, polylines or texture coordinates (OFF
/// cannot store them) or is inconsistent (attribute lengths, non-finite coordinates, indices past
/// the vertex list); [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    let unsupported = |message: &str| IoError::Unsupported { path: path.to_path_buf(), message: message.into() };
    if !data.edges.is_empty() {
        return Err(unsupported("OFF cannot store edges; write PLY instead"));
    }
    if !data.polylines.is_empty() {
        return Err(unsupported("OFF cannot store polylines; write OBJ or PLY instead"));
    }
    if data.texcoords.is_some() {
        return Err(unsupported("OFF cannot store texture coordinates; write OBJ or PLY instead"));
    }
    check_for_write(path, data)?;
    let cloud = &data.cloud;
    let magic = match (cloud.normals.is_some(), cloud.colors.is_some()) {
        (false, false) => "OFF",
        (true, false) => "NOFF",
        (false, true) => "COFF",
        (true, true) => "CNOFF",
    };
    write_atomic(path, |w| {
        let e = os_err(path);
        writeln!(w, "{magic}\n{} {} 0", cloud.len(), data.triangles.len()).map_err(&e)?;
        let mut line = String::new();
        for (i, p) in cloud.positions.iter().enumerate() {
            line.clear();
            let mut push = |v: f64| {
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(&format_f64(v));
            };
            p.to_array().into_iter().for_each(&mut push);
            if let Some(nv) = &cloud.normals {
                nv[i].to_array().into_iter().for_each(&mut push);
            }
            if let Some(cv) = &cloud.colors {
                let [r, g, b] = cv[i];
                line.push_str(&format!(" {r} {g} {b} 255"));
            }
            line.push('\n');
            w.write_all(line.as_bytes()).map_err(&e)?;
        }
        for [a, b, c] in &data.triangles {
            writeln!(w, "3 {a} {b} {c}").map_err(&e)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("t.off")
    }

    #[test]
    fn counts_on_the_magic_line_and_inline_comments() {
        let d =
            parse(p(), b"OFF 4 2 0 # counts\n0 0 0\n1 0 0 # a\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n3 0 1 2\n").unwrap();
        assert_eq!(d.cloud.len(), 4);
        assert_eq!(d.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    }

    #[test]
    fn colour_conventions() {
        let d = parse(p(), b"COFF\n2 0 0\n0 0 0 255 0 0 255\n1 1 1 0.5 1.0 0\n").unwrap();
        assert_eq!(d.cloud.colors, Some(vec![[255, 0, 0], [128, 255, 0]]));
    }

    #[test]
    fn variants_are_named() {
        let e = parse(p(), b"STOFF\n0 0 0\n").unwrap_err().to_string();
        assert!(e.contains("unsupported OFF variant"), "{e}");
        let e = parse(p(), b"OFF BINARY\n").unwrap_err().to_string();
        assert!(e.contains("binary"), "{e}");
    }
}
