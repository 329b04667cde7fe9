//! STL reading and writing (binary and ascii).
//!
//! # Reading
//!
//! * **Binary or ascii?** A file is binary exactly when its size is `84 + 50·n`, `n` being the
//!   little-endian `u32` triangle count at byte 80; otherwise it is parsed as ascii. (Many binary
//!   files start their 80-byte header with `solid`, so the first word decides nothing.) A file
//!   that is neither — a binary count disagreeing with the file size, or a truncated binary file —
//!   is reported as such; when it also starts with `solid` but is not valid ascii, the message
//!   gives both reasons.
//! * **Binary**: 80-byte header (ignored), `u32` count, then per triangle a 50-byte record: facet
//!   normal `f32 × 3`, three vertices `f32 × 3`, a `u16` attribute (ignored). The `f32` values are
//!   converted to `f64` exactly.
//! * **Ascii**: `solid [name]`, then facets `facet normal nx ny nz` / `outer loop` /
//!   `vertex x y z` × 3 / `endloop` / `endfacet`, then `endsolid [name]`. Keywords are
//!   case-insensitive and tokens may be separated by any whitespace. Several solids in one file
//!   are read one after the other into the same mesh. A missing final `endsolid` is accepted
//!   (many exporters forget it), but a file that ends inside a facet is an error.
//! * **Welding.** STL is a triangle soup; the reader merges vertices whose three coordinates are
//!   *bit-identical* into one indexed vertex, numbered in order of first occurrence, so that the
//!   result is a real mesh: [`Dataset::triangles`] index into `cloud.positions`, and shared edges
//!   are shared. Nothing else is merged (`0.0` and `-0.0` stay distinct, as do points that differ
//!   in the last bit); for tolerance-based welding use [`crate::mesh::weld_duplicates`].
//! * **Facet normals are ignored** on reading (they are often wrong or zero, and the triangle's
//!   winding defines the orientation); the dataset has no normals.
//!
//! Errors ([`IoError::Malformed`]) name the file, the facet and the position (byte offset for
//! binary, line for ascii): an empty file, a binary count that disagrees with the file size, a
//! truncated binary file, non-numeric tokens, unexpected keywords, a facet with other than three
//! vertices, a file ending inside a facet, non-finite (NaN or infinite) coordinates. Memory is
//! reserved only up to what the file's bytes can hold; a binary count can only be trusted when
//! the file size matches it, so a header claiming `u32::MAX` triangles (214 GB of records) fails
//! before anything is allocated.
//!
//! # Writing
//!
//! Binary by default, ascii with [`WriteOptions::ascii`]. Each triangle is written with its facet
//! normal computed from the triangle (`(p1 − p0) × (p2 − p0)` normalized, right-handed with the
//! winding; the zero vector for a degenerate triangle). **Binary STL stores `f32`**: coordinates
//! are rounded to the nearest `f32` (about 7 significant digits; a round trip keeps positions only
//! to `f32` precision, and vertices that differ only beyond `f32` precision are welded on
//! reading). Coordinates beyond the `f32` range are refused. **Ascii** writes every coordinate with
//! shortest round-trip `f64` digits, so an ascii round trip is exact.
//!
//! STL stores triangles only: data without triangles, or with edges or polylines, is refused
//! ([`IoError::Unsupported`]). Per-vertex normals, colours and texture coordinates have no place in
//! STL and are not written; vertices used by no triangle are lost.

use std::io::Write;
use std::path::Path;

use rustc_hash::FxHashMap;

use super::atomic::{os_err, write_atomic};
use super::ply::{check_for_write, excerpt, format_f64, parse_number};
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, Vector3};

/// Size of the binary header (80 bytes) plus the triangle count (4 bytes).
const BINARY_PREAMBLE: u64 = 84;
/// Size of one binary triangle record.
const BINARY_RECORD: u64 = 50;
/// The fewest bytes an ascii facet can take:
/// `facet normal 0 0 0 outer loop vertex 0 0 0 vertex 0 0 0 vertex 0 0 0 endloop endfacet`.
const MIN_ASCII_FACET: usize = 84;

/// Reads an STL file (binary or ascii, see the [module documentation](self)), welding vertices
/// with bit-identical coordinates.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the facet and the
/// byte offset or line of the first problem.
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    parse(path, &bytes)
}

/// Parses STL `bytes`; `path` is only used in error messages.
fn parse(path: &Path, bytes: &[u8]) -> Result<Dataset, IoError> {
    if bytes.is_empty() {
        return Err(IoError::malformed(path, "header", "empty file (neither binary nor ascii STL)"));
    }
    let len = bytes.len() as u64;
    let count = (len >= BINARY_PREAMBLE).then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]));
    if let Some(count) = count {
        if BINARY_PREAMBLE + BINARY_RECORD * count as u64 == len {
            return parse_binary(path, bytes, count);
        }
    }
    // Why the file is not binary STL: (location, message).
    let binary_error = || match count {
        None => (
            "header".to_string(),
            format!("file of {len} bytes is too short for binary STL (84-byte header and count) and is not ascii STL"),
        ),
        Some(count) => {
            let expected = BINARY_PREAMBLE + BINARY_RECORD * count as u64;
            if len < expected {
                let triangle = (len - BINARY_PREAMBLE) / BINARY_RECORD;
                let byte = BINARY_PREAMBLE + triangle * BINARY_RECORD;
                (
                    format!("facet {triangle} (byte {byte})"),
                    format!(
                        "truncated binary STL: the header announces {count} triangles ({expected} bytes) \
                         but the file has {len} bytes and ends in facet {triangle}"
                    ),
                )
            } else {
                (
                    "header (byte 80)".to_string(),
                    format!(
                        "binary STL triangle count {count} needs {expected} bytes but the file has {len} \
                         ({} bytes too many)",
                        len - expected
                    ),
                )
            }
        }
    };
    if !starts_with_solid(bytes) {
        let (location, message) = binary_error();
        return Err(IoError::malformed(path, location, message));
    }
    match parse_ascii(path, bytes) {
        Ok(data) => Ok(data),
        Err(IoError::Malformed { location, message, .. }) if looks_binary(bytes) && count.is_some() => {
            let (bl, bm) = binary_error();
            Err(IoError::malformed(
                path,
                bl,
                format!("{bm}; it starts with `solid` but is not ascii STL either ({location}: {message})"),
            ))
        }
        Err(e) => Err(e),
    }
}

/// Whether the first word of the file (after leading whitespace) is `solid` (any case).
fn starts_with_solid(bytes: &[u8]) -> bool {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    let rest = &bytes[start..];
    rest.len() >= 5 && rest[..5].eq_ignore_ascii_case(b"solid") && rest.get(5).is_none_or(|b| b.is_ascii_whitespace())
}

/// Whether `b` is a control character that never occurs in text (NUL and the like).
fn is_binary_byte(b: u8) -> bool {
    b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

/// Whether `bytes` holds control characters that never occur in text.
fn looks_binary(bytes: &[u8]) -> bool {
    bytes.iter().any(|&b| is_binary_byte(b))
}

/// Builds the welded mesh: bit-identical positions share one index, in order of first occurrence.
struct Welder {
    positions: Vec<Point3>,
    index: FxHashMap<[u64; 3], u32>,
    triangles: Vec<[u32; 3]>,
}

impl Welder {
    fn with_capacity(triangles: usize) -> Self {
        // A closed triangle mesh has about half as many vertices as triangles.
        let vertices = triangles / 2 + 3;
        Self {
            positions: Vec::with_capacity(vertices),
            index: FxHashMap::with_capacity_and_hasher(vertices, Default::default()),
            triangles: Vec::with_capacity(triangles),
        }
    }

    /// The index of `p`, adding it when new; `None` when the `u32` index space is exhausted.
    fn vertex(&mut self, p: Point3) -> Option<u32> {
        let key = p.to_array().map(f64::to_bits);
        if let Some(&i) = self.index.get(&key) {
            return Some(i);
        }
        let i = u32::try_from(self.positions.len()).ok().filter(|&i| i < u32::MAX)?;
        self.positions.push(p);
        self.index.insert(key, i);
        Some(i)
    }

    fn finish(self) -> Dataset {
        let mut data = Dataset::default();
        data.cloud.positions = self.positions;
        data.triangles = self.triangles;
        data
    }
}

/// The error for a facet with a non-finite corner.
fn non_finite(path: &Path, location: String, facet: u64, corner: usize, p: Point3) -> IoError {
    IoError::malformed(
        path,
        location,
        format!("facet {facet}, vertex {corner} has a non-finite coordinate ({}, {}, {})", p.x, p.y, p.z),
    )
}

fn too_many_vertices(path: &Path, location: String) -> IoError {
    IoError::malformed(path, location, "more than 2^32 - 1 distinct vertices; indices are u32")
}

/// Reads the `count` records of a binary file whose size has been checked to be `84 + 50·count`.
fn parse_binary(path: &Path, bytes: &[u8], count: u32) -> Result<Dataset, IoError> {
    let mut welder = Welder::with_capacity(count as usize);
    let f32_at = |rec: &[u8], o: usize| f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]) as f64;
    for (facet, rec) in bytes[BINARY_PREAMBLE as usize..].chunks_exact(BINARY_RECORD as usize).enumerate() {
        let byte = BINARY_PREAMBLE + facet as u64 * BINARY_RECORD;
        let loc = || format!("facet {facet} (byte {byte})");
        let mut tri = [0u32; 3];
        for (corner, t) in tri.iter_mut().enumerate() {
            let o = 12 + 12 * corner;
            let p = Point3::new(f32_at(rec, o), f32_at(rec, o + 4), f32_at(rec, o + 8));
            if !p.is_finite() {
                return Err(non_finite(path, loc(), facet as u64, corner, p));
            }
            *t = welder.vertex(p).ok_or_else(|| too_many_vertices(path, loc()))?;
        }
        welder.triangles.push(tri);
    }
    Ok(welder.finish())
}

/// Whitespace-separated tokens with their line numbers.
struct Tokens<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// The next token and its line, or `None` at the end of the data.
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            if self.data[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos == self.data.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        Some((&self.data[start..self.pos], self.line))
    }

    /// Skips the rest of the current line (a solid's name).
    fn skip_line(&mut self) {
        match self.data[self.pos..].iter().position(|&b| b == b'\n') {
            Some(i) => {
                self.pos += i + 1;
                self.line += 1;
            }
            None => self.pos = self.data.len(),
        }
    }
}

/// Parses an ascii STL file (known to start with `solid`).
fn parse_ascii(path: &Path, bytes: &[u8]) -> Result<Dataset, IoError> {
    if let Some(at) = bytes.iter().position(|&b| is_binary_byte(b)) {
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        return Err(IoError::malformed(
            path,
            format!("line {line} (byte {at})"),
            format!("control byte 0x{:02x} is not text", bytes[at]),
        ));
    }
    let mut toks = Tokens { data: bytes, pos: 0, line: 1 };
    let mut welder = Welder::with_capacity(bytes.len() / MIN_ASCII_FACET);
    let mut facet: u64 = 0;
    // Whether we are between `solid` and `endsolid`.
    let mut in_solid = false;
    loop {
        let Some((tok, line)) = toks.next() else {
            // End of file between facets: a missing `endsolid` is accepted.
            return Ok(welder.finish());
        };
        if !in_solid {
            if !tok.eq_ignore_ascii_case(b"solid") {
                return Err(IoError::malformed(
                    path,
                    format!("line {line}"),
                    format!("expected `solid` (after `endsolid`), found {}", excerpt(tok)),
                ));
            }
            toks.skip_line();
            in_solid = true;
        } else if tok.eq_ignore_ascii_case(b"endsolid") {
            toks.skip_line();
            in_solid = false;
        } else if tok.eq_ignore_ascii_case(b"facet") {
            let tri = parse_facet(path, &mut toks, &mut welder, facet, line)?;
            welder.triangles.push(tri);
            facet += 1;
        } else {
            return Err(IoError::malformed(
                path,
                format!("line {line}, facet {facet}"),
                format!("expected `facet` or `endsolid`, found {}", excerpt(tok)),
            ));
        }
    }
}

/// Parses one facet after its `facet` keyword (on line `start_line`), returning its welded indices.
fn parse_facet(
    path: &Path,
    toks: &mut Tokens,
    welder: &mut Welder,
    facet: u64,
    start_line: usize,
) -> Result<[u32; 3], IoError> {
    let truncated = |toks: &Tokens, what: &str| {
        IoError::malformed(
            path,
            format!("line {} (end of file), facet {facet}", toks.line),
            format!("file ends inside facet {facet} (started on line {start_line}): expected {what}"),
        )
    };
    let keyword = |toks: &mut Tokens, word: &str| -> Result<(), IoError> {
        let (tok, line) = toks.next().ok_or_else(|| truncated(toks, &format!("`{word}`")))?;
        if tok.eq_ignore_ascii_case(word.as_bytes()) {
            Ok(())
        } else {
            Err(IoError::malformed(
                path,
                format!("line {line}, facet {facet}"),
                format!("expected `{word}`, found {}", excerpt(tok)),
            ))
        }
    };
    let number = |toks: &mut Tokens, what: &str| -> Result<f64, IoError> {
        let (tok, line) = toks.next().ok_or_else(|| truncated(toks, what))?;
        parse_number(tok).ok_or_else(|| {
            IoError::malformed(
                path,
                format!("line {line}, facet {facet}"),
                format!("{what}: {} is not a number", excerpt(tok)),
            )
        })
    };
    keyword(toks, "normal")?;
    for axis in ["x", "y", "z"] {
        number(toks, &format!("normal {axis}"))?; // facet normals are ignored
    }
    keyword(toks, "outer")?;
    keyword(toks, "loop")?;
    let mut tri = [0u32; 3];
    let mut corners = 0usize;
    loop {
        let (tok, line) = toks.next().ok_or_else(|| truncated(toks, "`vertex` or `endloop`"))?;
        let loc = || format!("line {line}, facet {facet}");
        if tok.eq_ignore_ascii_case(b"endloop") {
            if corners != 3 {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!("facet {facet} has {corners} vertices; STL facets are triangles (exactly 3)"),
                ));
            }
            break;
        }
        if !tok.eq_ignore_ascii_case(b"vertex") {
            return Err(IoError::malformed(
                path,
                loc(),
                format!("expected `vertex` or `endloop`, found {}", excerpt(tok)),
            ));
        }
        let mut c = [0.0f64; 3];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            c[k] = number(toks, &format!("vertex {corners} {axis}"))?;
        }
        let p = Point3::from_array(c);
        if !p.is_finite() {
            return Err(non_finite(path, loc(), facet, corners, p));
        }
        if corners < 3 {
            tri[corners] = welder.vertex(p).ok_or_else(|| too_many_vertices(path, loc()))?;
        }
        corners += 1;
    }
    keyword(toks, "endfacet")?;
    Ok(tri)
}

/// The unit normal of the triangle `a b c` (right-handed with the winding), or zero when the
/// triangle is degenerate. The edges are scaled to unit maximum first so that neither huge nor
/// tiny coordinates overflow or underflow the cross product.
fn facet_normal(a: Point3, b: Point3, c: Point3) -> Vector3 {
    let (u, v) = (b - a, c - a);
    let scale = u.abs().max_element().max(v.abs().max_element());
    if !(scale > 0.0 && scale.is_finite()) {
        return Vector3::ZERO;
    }
    (u / scale).cross(v / scale).try_normalize().unwrap_or(Vector3::ZERO)
}

/// Writes an STL file atomically: binary by default, ascii with `options.ascii` (see the
/// [module documentation](self) for what is stored and what is lost).
///
/// # Errors
/// [`IoError::Unsupported`] when the data has no triangles, has edges or polylines, is
/// inconsistent (indices past the vertex list, non-finite coordinates), holds more than `u32::MAX`
/// triangles or (binary) a coordinate outside the `f32` range; [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, options: &WriteOptions) -> Result<(), IoError> {
    let unsupported = |message: String| IoError::Unsupported { path: path.to_path_buf(), message };
    if data.triangles.is_empty() {
        return Err(unsupported("STL stores triangles only, and the data has none; write PLY or XYZ instead".into()));
    }
    if !data.edges.is_empty() {
        return Err(unsupported("STL stores triangles only and cannot store edges; write PLY instead".into()));
    }
    if !data.polylines.is_empty() {
        return Err(unsupported(
            "STL stores triangles only and cannot store polylines; write OBJ or PLY instead".into(),
        ));
    }
    check_for_write(path, data)?;
    let count = u32::try_from(data.triangles.len())
        .map_err(|_| unsupported(format!("{} triangles; binary STL counts are u32", data.triangles.len())))?;
    let positions = &data.cloud.positions;
    if !options.ascii {
        let limit = f32::MAX as f64;
        if let Some(i) = positions.iter().position(|p| p.abs().max_element() > limit) {
            return Err(unsupported(format!(
                "point {i} ({}) is outside the f32 range of binary STL; write ascii STL instead",
                positions[i]
            )));
        }
    }
    write_atomic(path, |w| {
        let e = os_err(path);
        if options.ascii {
            let mut text = String::new();
            w.write_all(b"solid pointweave\n").map_err(&e)?;
            for t in &data.triangles {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                let n = facet_normal(a, b, c);
                text.clear();
                text.push_str("  facet normal ");
                push_xyz(&mut text, n);
                text.push_str("\n    outer loop\n");
                for p in [a, b, c] {
                    text.push_str("      vertex ");
                    push_xyz(&mut text, p);
                    text.push('\n');
                }
                text.push_str("    endloop\n  endfacet\n");
                w.write_all(text.as_bytes()).map_err(&e)?;
            }
            w.write_all(b"endsolid pointweave\n").map_err(&e)?;
        } else {
            // The header must not start with `solid`, or naive readers take the file for ascii.
            let mut header = [b' '; 80];
            let banner = b"binary STL written by pointweave";
            header[..banner.len()].copy_from_slice(banner);
            w.write_all(&header).map_err(&e)?;
            w.write_all(&count.to_le_bytes()).map_err(&e)?;
            let mut rec = [0u8; BINARY_RECORD as usize];
            for t in &data.triangles {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                let n = facet_normal(a, b, c);
                for (k, v) in [n, a, b, c].iter().enumerate() {
                    for (j, x) in v.to_array().iter().enumerate() {
                        let o = 12 * k + 4 * j;
                        rec[o..o + 4].copy_from_slice(&(*x as f32).to_le_bytes());
                    }
                }
                // rec[48..50], the attribute byte count, stays 0.
                w.write_all(&rec).map_err(&e)?;
            }
        }
        Ok(())
    })
}

fn push_xyz(text: &mut String, v: Vector3) {
    for (k, x) in v.to_array().iter().enumerate() {
        if k > 0 {
            text.push(' ');
        }
        text.push_str(&format_f64(*x));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("t.stl")
    }

    #[test]
    fn ascii_keywords_any_case_and_whitespace_weld() {
        let text = b"  SOLID my part\r\nFacet Normal 0 0 1 OUTER\tLOOP\n vertex 0 0 0 vertex 1 0 0\n\n vertex 0 1 0\n\
ENDLOOP endfacet facet normal 0 0 0 outer loop vertex 1 0 0 vertex 1 1 0 vertex 0 1 0 endloop endfacet\nendsolid my part\n";
        let d = parse(p(), text).unwrap();
        assert_eq!(d.cloud.len(), 4);
        assert_eq!(d.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        assert!(d.cloud.normals.is_none());
    }

    #[test]
    fn negative_zero_is_not_welded() {
        let text = b"solid\nfacet normal 0 0 0 outer loop vertex 0 0 0 vertex -0 0 0 vertex 0 1 0 endloop endfacet\n";
        let d = parse(p(), text).unwrap();
        assert_eq!(d.cloud.len(), 3);
    }

    #[test]
    fn facet_normals() {
        let n = facet_normal(Point3::ZERO, Point3::X, Point3::Y);
        assert_eq!(n, Vector3::Z);
        assert_eq!(facet_normal(Point3::ZERO, Point3::X, Point3::X * 2.0), Vector3::ZERO);
        assert_eq!(facet_normal(Point3::ONE, Point3::ONE, Point3::ONE), Vector3::ZERO);
        let big = facet_normal(Point3::ZERO, Point3::X * 1e300, Point3::Y * 1e300);
        assert_eq!(big, Vector3::Z);
        let tiny = facet_normal(Point3::ZERO, Point3::X * 1e-300, Point3::Y * 1e-300);
        assert_eq!(tiny, Vector3::Z);
    }

    #[test]
    fn solid_detection() {
        assert!(starts_with_solid(b"solid"));
        assert!(starts_with_solid(b" \nSoLiD x"));
        assert!(!starts_with_solid(b"solidworks"));
        assert!(!starts_with_solid(b"soli"));
    }
}
