//! PLY (Stanford polygon file format) reading and writing.
//!
//! # Reading
//!
//! All three encodings are read: `ascii`, `binary_little_endian` and `binary_big_endian`, with every
//! scalar type of the format (`char`/`int8`, `uchar`/`uint8`, `short`/`int16`, `ushort`/`uint16`,
//! `int`/`int32`, `uint`/`uint32`, `float`/`float32`, `double`/`float64`).
//!
//! * `vertex`: `x`, `y`, `z` (any numeric type, usually `float` or `double`) are required; `nx`,
//!   `ny`, `nz` become normals and `red`, `green`, `blue` (or `diffuse_red`, …) become colours when
//!   all three are present. Integer colours are taken as 0–255, floating-point colours as 0–1.
//!   `u`/`v` (or `s`/`t`, `texture_u`/`texture_v`) become texture coordinates. Every other vertex
//!   property, list properties included, is skipped.
//! * `face`: the list property `vertex_indices` (or `vertex_index`), with any count and index
//!   types; polygons are fan-triangulated (`[v0, vi, vi+1]`). Other face properties are skipped.
//! * `edge`: the scalar properties `vertex1` and `vertex2`.
//! * Any other element is skipped: by lines in ascii files, by sizes (lists included) in binary
//!   ones. `comment` and `obj_info` header lines are ignored.
//!
//! In ascii files every record stands on its own line (blank lines are ignored); a record with
//! missing or extra values is an error.
//!
//! Binary vertex records of fixed size (no list properties, the usual case) take a fast path: the
//! whole vertex block is a single slice of the file, decoded record by record with
//! `from_le_bytes`/`from_be_bytes` at precomputed offsets.
//!
//! Headers are never trusted: before anything is reserved, the announced number of records times
//! the smallest possible record size is checked against the bytes that remain, so a header
//! claiming 10^12 vertices fails at once with [`IoError::Malformed`]. Every error names the file,
//! the element, and the position (`line N` for ascii, record index and byte offset for binary).
//! Coordinates must be finite, face indices must lie in the vertex list and faces need at least
//! three vertices.
//!
//! # Writing
//!
//! Binary little endian by default, ascii with [`WriteOptions::ascii`]. Coordinates are written as
//! `double` (large, e.g. UTM, coordinates keep their full precision), normals as `double`, colours
//! as `uchar`, texture coordinates as `double u, v`, triangles as `vertex_indices` (`uchar` count,
//! `int` indices). An `edge` element (`int vertex1, vertex2`) holds [`Dataset::edges`] followed by
//! the segments of every polyline (PLY has no polylines; a closed polyline contributes its closing
//! segment too), so polylines come back as edges.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, Vector3};

/// Body encoding named by the `format` header line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Decodes a value of this type from the start of `b` (which holds at least `self.size()`
    /// bytes).
    #[inline(always)]
    fn decode(self, b: &[u8], little: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if little {
                    <$t>::from_le_bytes(a) as f64
                } else {
                    <$t>::from_be_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropertyKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropertyKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

impl Element {
    /// Smallest number of bytes one binary record can occupy (lists count as empty).
    fn min_record_size(&self) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) => s.size(),
                PropertyKind::List { count, .. } => count.size(),
            })
            .sum()
    }

    /// The record size when no property is a list.
    fn fixed_record_size(&self) -> Option<usize> {
        if self.properties.iter().all(|p| matches!(p.kind, PropertyKind::Scalar(_))) {
            Some(self.min_record_size())
        } else {
            None
        }
    }

    fn find(&self, names: &[&str]) -> Option<usize> {
        self.properties.iter().position(|p| names.contains(&p.name.as_str()))
    }
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body_start: usize,
    /// Line number (1-based) of the first body line.
    body_line: usize,
}

/// Splits `data[pos..]` at the next `\n`; returns the line without `\n`/`\r\n` and the start of
/// the next line.
fn next_line(data: &[u8], pos: usize) -> (&[u8], usize) {
    let rest = &data[pos..];
    let (line, next) = match rest.iter().position(|&b| b == b'\n') {
        Some(i) => (&rest[..i], pos + i + 1),
        None => (rest, data.len()),
    };
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    (line, next)
}

/// A short printable excerpt of possibly binary bytes, for error messages.
pub(crate) fn excerpt(bytes: &[u8]) -> String {
    let s = String::from_utf8_lossy(&bytes[..bytes.len().min(24)]).into_owned();
    let mut out: String = s.chars().take(24).collect();
    if bytes.len() > 24 {
        out.push('…');
    }
    format!("{out:?}")
}

fn parse_header(path: &Path, data: &[u8]) -> Result<Header, IoError> {
    if data.is_empty() {
        return Err(IoError::malformed(path, "header", "empty file"));
    }
    let (first, mut pos) = next_line(data, 0);
    if first.trim_ascii_end() != b"ply" {
        return Err(IoError::malformed(
            path,
            "line 1",
            format!("missing PLY magic: expected `ply`, found {}", excerpt(first)),
        ));
    }
    let mut line_no = 1usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= data.len() {
            return Err(IoError::malformed(
                path,
                format!("line {}", line_no + 1),
                "header ends without an `end_header` line",
            ));
        }
        let (raw, next) = next_line(data, pos);
        line_no += 1;
        pos = next;
        let loc = || format!("line {line_no}");
        let line =
            std::str::from_utf8(raw).map_err(|_| IoError::malformed(path, loc(), "header line is not valid UTF-8"))?;
        let mut tokens = line.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue; // tolerate blank header lines
        };
        let rest: Vec<&str> = tokens.collect();
        match keyword {
            "comment" | "obj_info" => {}
            "end_header" => break,
            "format" => {
                if encoding.is_some() {
                    return Err(IoError::malformed(path, loc(), "second `format` line"));
                }
                let e = match rest.first().copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::BinaryLittleEndian,
                    Some("binary_big_endian") => Encoding::BinaryBigEndian,
                    other => {
                        return Err(IoError::malformed(
                            path,
                            loc(),
                            format!(
                                "unknown PLY format `{}` (expected ascii, binary_little_endian or binary_big_endian)",
                                other.unwrap_or("")
                            ),
                        ))
                    }
                };
                match rest.get(1) {
                    Some(v) if v.starts_with('1') => {}
                    Some(v) => {
                        return Err(IoError::malformed(path, loc(), format!("unsupported PLY version `{v}`")));
                    }
                    None => return Err(IoError::malformed(path, loc(), "`format` line without a version")),
                }
                encoding = Some(e);
            }
            "element" => {
                let [name, count] = rest[..] else {
                    return Err(IoError::malformed(path, loc(), "expected `element <name> <count>`"));
                };
                let count: u64 = count.parse().map_err(|_| {
                    IoError::malformed(
                        path,
                        loc(),
                        format!("element `{name}` count `{count}` is not a non-negative integer"),
                    )
                })?;
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(IoError::malformed(path, loc(), "`property` before any `element`"));
                };
                let scalar = |name: &str| {
                    Scalar::parse(name).ok_or_else(|| {
                        IoError::malformed(
                            path,
                            loc(),
                            format!("unsupported property type `{name}` in element `{}`", element.name),
                        )
                    })
                };
                let (kind, name) = match rest[..] {
                    ["list", count, item, name] => {
                        let count = scalar(count)?;
                        if count.is_float() {
                            return Err(IoError::malformed(
                                path,
                                loc(),
                                format!("list `{name}` has a floating-point count type"),
                            ));
                        }
                        (PropertyKind::List { count, item: scalar(item)? }, name)
                    }
                    [ty, name] if ty != "list" => (PropertyKind::Scalar(scalar(ty)?), name),
                    _ => {
                        return Err(IoError::malformed(
                            path,
                            loc(),
                            "expected `property <type> <name>` or `property list <count type> <item type> <name>`",
                        ))
                    }
                };
                element.properties.push(Property { name: name.to_string(), kind });
            }
            other => {
                return Err(IoError::malformed(path, loc(), format!("unknown header keyword `{other}`")));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| IoError::malformed(path, "header", "no `format` line"))?;
    Ok(Header { encoding, elements, body_start: pos, body_line: line_no + 1 })
}

/// What a vertex property is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Skip,
    Position(usize),
    Normal(usize),
    Colour(usize),
    TexCoord(usize),
}

/// Finds the roles of the vertex properties; `x`, `y`, `z` are required.
fn vertex_roles(path: &Path, element: &Element) -> Result<(Vec<Role>, bool, bool, bool), IoError> {
    let mut roles = vec![Role::Skip; element.properties.len()];
    let scalar_triple = |names: [&[&str]; 3]| -> Option<[usize; 3]> {
        let mut out = [0; 3];
        for (axis, n) in names.iter().enumerate() {
            let i = element.find(n)?;
            if !matches!(element.properties[i].kind, PropertyKind::Scalar(_)) {
                return None;
            }
            out[axis] = i;
        }
        Some(out)
    };
    let Some(pos) = scalar_triple([&["x"], &["y"], &["z"]]) else {
        return Err(IoError::malformed(path, "header", "element `vertex` needs scalar properties `x`, `y` and `z`"));
    };
    for (axis, &i) in pos.iter().enumerate() {
        roles[i] = Role::Position(axis);
    }
    let normals = scalar_triple([&["nx"], &["ny"], &["nz"]]);
    if let Some(n) = normals {
        for (axis, &i) in n.iter().enumerate() {
            roles[i] = Role::Normal(axis);
        }
    }
    let colours = scalar_triple([&["red", "diffuse_red"], &["green", "diffuse_green"], &["blue", "diffuse_blue"]]);
    if let Some(c) = colours {
        for (axis, &i) in c.iter().enumerate() {
            roles[i] = Role::Colour(axis);
        }
    }
    let tex = (|| {
        for (u, v) in [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")] {
            let (Some(iu), Some(iv)) = (element.find(&[u]), element.find(&[v])) else { continue };
            if matches!(element.properties[iu].kind, PropertyKind::Scalar(_))
                && matches!(element.properties[iv].kind, PropertyKind::Scalar(_))
            {
                return Some([iu, iv]);
            }
        }
        None
    })();
    if let Some(t) = tex {
        for (axis, &i) in t.iter().enumerate() {
            roles[i] = Role::TexCoord(axis);
        }
    }
    Ok((roles, normals.is_some(), colours.is_some(), tex.is_some()))
}

/// A colour channel from a stored value: floats are 0–1, integers 0–255; clamped.
#[inline]
fn colour_channel(value: f64, float: bool) -> u8 {
    let v = if float { value * 255.0 } else { value };
    // `as` saturates and maps NaN to 0.
    v.round().clamp(0.0, 255.0) as u8
}

/// Accumulates what the body holds.
struct Builder {
    data: Dataset,
    normals: Option<Vec<Vector3>>,
    colours: Option<Vec<[u8; 3]>>,
    texcoords: Option<Vec<[f64; 2]>>,
    /// Number of vertices announced by the header (0 without a vertex element).
    vertex_count: u64,
    faces_seen: bool,
    vertices_seen: bool,
    edges_seen: bool,
}

/// The vertex columns being read: positions always, each optional attribute when the header
/// declares it. Shared by the ascii and both binary vertex readers.
struct VertexColumns {
    positions: Vec<Point3>,
    normals: Option<Vec<Vector3>>,
    colours: Option<Vec<[u8; 3]>>,
    tex: Option<Vec<[f64; 2]>>,
}

impl VertexColumns {
    /// Empty columns with room for `capacity` vertices.
    fn with_capacity(capacity: usize, has_normals: bool, has_colours: bool, has_tex: bool) -> Self {
        Self {
            positions: Vec::with_capacity(capacity),
            normals: has_normals.then(|| Vec::with_capacity(capacity)),
            colours: has_colours.then(|| Vec::with_capacity(capacity)),
            tex: has_tex.then(|| Vec::with_capacity(capacity)),
        }
    }

    /// Appends one vertex; attributes the file does not declare are dropped. `p` must already be
    /// checked finite by the caller (which knows how to locate the error).
    #[inline]
    fn push(&mut self, p: Point3, n: [f64; 3], c: [u8; 3], t: [f64; 2]) {
        self.positions.push(p);
        if let Some(nv) = self.normals.as_mut() {
            nv.push(Vector3::from_array(n));
        }
        if let Some(cv) = self.colours.as_mut() {
            cv.push(c);
        }
        if let Some(tv) = self.tex.as_mut() {
            tv.push(t);
        }
    }

    /// Moves the columns into the builder.
    fn finish(self, b: &mut Builder) {
        b.data.cloud.positions = self.positions;
        b.normals = self.normals;
        b.colours = self.colours;
        b.texcoords = self.tex;
    }
}

/// Checks a face/edge index value, returning it as `u32`.
fn check_index(
    path: &Path,
    loc: &dyn Fn() -> String,
    (kind, index): (&str, usize),
    value: f64,
    vertex_count: u64,
) -> Result<u32, IoError> {
    let what = format_args!("{kind} {index}");
    if !value.is_finite() || value.fract() != 0.0 {
        return Err(IoError::malformed(path, loc(), format!("{what} has a non-integer vertex index {value}")));
    }
    if value < 0.0 {
        return Err(IoError::malformed(path, loc(), format!("{what} has a negative vertex index {value}")));
    }
    if value >= vertex_count as f64 {
        return Err(IoError::malformed(
            path,
            loc(),
            format!("{what} refers to vertex {value}, past the end of the vertex list ({vertex_count} vertices)"),
        ));
    }
    Ok(value as u32)
}

/// Checks a list count value.
fn check_count(path: &Path, loc: &dyn Fn() -> String, list: &str, value: f64) -> Result<usize, IoError> {
    if !value.is_finite() || value.fract() != 0.0 || value < 0.0 {
        return Err(IoError::malformed(path, loc(), format!("list `{list}` has an invalid count {value}")));
    }
    Ok(value as usize)
}

/// Converts an announced count to a capacity no larger than what `remaining` bytes can hold.
fn capped_capacity(count: u64, remaining: usize, min_record: usize) -> usize {
    let fit = remaining / min_record.max(1);
    count.min(fit as u64) as usize
}

/// Reads a PLY file.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the element and the
/// position (line, or record index and byte offset) of the first problem: empty file, missing
/// magic, unsupported format or property type, non-UTF-8 header, fewer records than announced or
/// data after the last one, truncated binary body, non-numeric values, non-finite coordinates,
/// face indices that are negative or past the vertex list, faces with fewer than three vertices,
/// impossible list counts.
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    parse(path, &bytes)
}

/// Parses PLY `bytes`; `path` is only used in error messages.
fn parse(path: &Path, bytes: &[u8]) -> Result<Dataset, IoError> {
    let header = parse_header(path, bytes)?;
    let vertex_count = header.elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    if vertex_count > u32::MAX as u64 {
        return Err(IoError::malformed(
            path,
            "header",
            format!("element `vertex` announces {vertex_count} vertices; at most 2^32 - 1 are supported"),
        ));
    }
    let mut b = Builder {
        data: Dataset::default(),
        normals: None,
        colours: None,
        texcoords: None,
        vertex_count,
        faces_seen: false,
        vertices_seen: false,
        edges_seen: false,
    };
    match header.encoding {
        Encoding::Ascii => read_ascii(path, bytes, &header, &mut b)?,
        Encoding::BinaryLittleEndian => read_binary(path, bytes, &header, true, &mut b)?,
        Encoding::BinaryBigEndian => read_binary(path, bytes, &header, false, &mut b)?,
    }
    let mut data = b.data;
    data.cloud.normals = b.normals;
    data.cloud.colors = b.colours;
    data.texcoords = b.texcoords;
    Ok(data)
}

/// Duplicate element guard: a second `vertex`, `face` or `edge` element would mix index spaces.
fn mark_seen(path: &Path, seen: &mut bool, name: &str) -> Result<(), IoError> {
    if std::mem::replace(seen, true) {
        return Err(IoError::malformed(path, "header", format!("more than one `{name}` element")));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// ascii
// ---------------------------------------------------------------------------------------------

/// Non-blank lines of an ascii body, with line numbers.
struct AsciiLines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> AsciiLines<'a> {
    /// The next non-blank line and its number, or `None` at the end of the file.
    fn next_record(&mut self) -> Option<(usize, &'a [u8])> {
        while self.pos < self.data.len() {
            let (line, next) = next_line(self.data, self.pos);
            self.pos = next;
            self.line += 1;
            if line.iter().any(|b| !b.is_ascii_whitespace()) {
                return Some((self.line, line));
            }
        }
        None
    }
}

fn tokens<'a>(line: &'a [u8], out: &mut Vec<&'a [u8]>) {
    out.clear();
    out.extend(line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()));
}

/// Parses a numeric token.
pub(crate) fn parse_number(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse::<f64>().ok()
}

/// Sequential access to the tokens of one ascii record.
struct TokenCursor<'t, 'a> {
    tokens: &'t [&'a [u8]],
    next: usize,
}

impl TokenCursor<'_, '_> {
    fn number(&mut self, path: &Path, loc: &dyn Fn() -> String, property: &str) -> Result<f64, IoError> {
        let Some(tok) = self.tokens.get(self.next) else {
            return Err(IoError::malformed(
                path,
                loc(),
                format!("record ends before property `{property}` ({} values found)", self.tokens.len()),
            ));
        };
        self.next += 1;
        parse_number(tok).ok_or_else(|| {
            IoError::malformed(path, loc(), format!("property `{property}`: `{}` is not a number", excerpt_str(tok)))
        })
    }

    fn skip(&mut self, path: &Path, loc: &dyn Fn() -> String, n: usize, property: &str) -> Result<(), IoError> {
        if self.tokens.len() - self.next < n {
            return Err(IoError::malformed(
                path,
                loc(),
                format!(
                    "list `{property}` announces {n} entries but only {} values remain on the line",
                    self.tokens.len() - self.next
                ),
            ));
        }
        self.next += n;
        Ok(())
    }

    fn finish(&self, path: &Path, loc: &dyn Fn() -> String) -> Result<(), IoError> {
        if let Some(tok) = self.tokens.get(self.next) {
            return Err(IoError::malformed(
                path,
                loc(),
                format!(
                    "extra value `{}` after the last property ({} values, {} expected)",
                    excerpt_str(tok),
                    self.tokens.len(),
                    self.next
                ),
            ));
        }
        Ok(())
    }
}

fn excerpt_str(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(&tok[..tok.len().min(24)]).into_owned();
    if tok.len() > 24 {
        format!("{s}…")
    } else {
        s
    }
}

fn read_ascii(path: &Path, bytes: &[u8], header: &Header, b: &mut Builder) -> Result<(), IoError> {
    let mut lines = AsciiLines { data: bytes, pos: header.body_start, line: header.body_line - 1 };
    let mut toks: Vec<&[u8]> = Vec::new();
    for element in &header.elements {
        if element.properties.is_empty() {
            continue;
        }
        let remaining = bytes.len() - lines.pos;
        // Each record needs one line with at least one value (a byte and a separator) per
        // property, and a face at least three indices more.
        let min_values = element.properties.len() + if element.name == "face" { 3 } else { 0 };
        let capacity = capped_capacity(element.count, remaining + 1, 2 * min_values);
        let name = element.name.as_str();
        let missing = |lines: &AsciiLines, index: u64| {
            IoError::malformed(
                path,
                format!("line {} (end of file), {name} {index}", lines.line + 1),
                format!("file ends after {index} of {} `{name}` records announced by the header", element.count),
            )
        };
        match name {
            "vertex" => {
                mark_seen(path, &mut b.vertices_seen, name)?;
                let (roles, has_normals, has_colours, has_tex) = vertex_roles(path, element)?;
                let colour_float: Vec<bool> = element
                    .properties
                    .iter()
                    .map(|p| matches!(p.kind, PropertyKind::Scalar(s) if s.is_float()))
                    .collect();
                let mut columns = VertexColumns::with_capacity(capacity, has_normals, has_colours, has_tex);
                for index in 0..element.count {
                    let (line_no, line) = lines.next_record().ok_or_else(|| missing(&lines, index))?;
                    let loc = || format!("line {line_no}, vertex {index}");
                    tokens(line, &mut toks);
                    let mut cur = TokenCursor { tokens: &toks, next: 0 };
                    let (mut p, mut n, mut c, mut t) = ([0.0; 3], [0.0; 3], [0u8; 3], [0.0; 2]);
                    for (i, prop) in element.properties.iter().enumerate() {
                        match prop.kind {
                            PropertyKind::Scalar(_) => {
                                let v = cur.number(path, &loc, &prop.name)?;
                                match roles[i] {
                                    Role::Position(a) => p[a] = v,
                                    Role::Normal(a) => n[a] = v,
                                    Role::Colour(a) => c[a] = colour_channel(v, colour_float[i]),
                                    Role::TexCoord(a) => t[a] = v,
                                    Role::Skip => {}
                                }
                            }
                            PropertyKind::List { .. } => {
                                let count = cur.number(path, &loc, &prop.name)?;
                                let count = check_count(path, &loc, &prop.name, count)?;
                                cur.skip(path, &loc, count, &prop.name)?;
                            }
                        }
                    }
                    cur.finish(path, &loc)?;
                    let p = Point3::from_array(p);
                    if !p.is_finite() {
                        return Err(super::non_finite_vertex(path, loc(), index, p));
                    }
                    columns.push(p, n, c, t);
                }
                columns.finish(b);
            }
            "face" => {
                mark_seen(path, &mut b.faces_seen, name)?;
                let list = face_list(path, element)?;
                b.data.triangles.reserve(capacity);
                let mut poly: Vec<u32> = Vec::new();
                for index in 0..element.count {
                    let (line_no, line) = lines.next_record().ok_or_else(|| missing(&lines, index))?;
                    let loc = || format!("line {line_no}, face {index}");
                    tokens(line, &mut toks);
                    let mut cur = TokenCursor { tokens: &toks, next: 0 };
                    for (i, prop) in element.properties.iter().enumerate() {
                        match prop.kind {
                            PropertyKind::Scalar(_) => {
                                cur.number(path, &loc, &prop.name)?;
                            }
                            PropertyKind::List { .. } => {
                                let count = cur.number(path, &loc, &prop.name)?;
                                let count = check_count(path, &loc, &prop.name, count)?;
                                if i != list {
                                    cur.skip(path, &loc, count, &prop.name)?;
                                    continue;
                                }
                                if cur.tokens.len() - cur.next < count {
                                    // Reports the impossible count; never allocates for it.
                                    cur.skip(path, &loc, count, &prop.name)?;
                                }
                                poly.clear();
                                for _ in 0..count {
                                    let v = cur.number(path, &loc, &prop.name)?;
                                    poly.push(check_index(path, &loc, ("face", index as usize), v, b.vertex_count)?);
                                }
                                push_polygon(path, &loc, index, &poly, &mut b.data.triangles)?;
                            }
                        }
                    }
                    cur.finish(path, &loc)?;
                }
            }
            "edge" => {
                mark_seen(path, &mut b.edges_seen, name)?;
                let [i1, i2] = edge_props(path, element)?;
                b.data.edges.reserve(capacity);
                for index in 0..element.count {
                    let (line_no, line) = lines.next_record().ok_or_else(|| missing(&lines, index))?;
                    let loc = || format!("line {line_no}, edge {index}");
                    tokens(line, &mut toks);
                    let mut cur = TokenCursor { tokens: &toks, next: 0 };
                    let mut e = [0u32; 2];
                    for (i, prop) in element.properties.iter().enumerate() {
                        match prop.kind {
                            PropertyKind::Scalar(_) => {
                                let v = cur.number(path, &loc, &prop.name)?;
                                if i == i1 || i == i2 {
                                    let k = check_index(path, &loc, ("edge", index as usize), v, b.vertex_count)?;
                                    e[usize::from(i == i2)] = k;
                                }
                            }
                            PropertyKind::List { .. } => {
                                let count = cur.number(path, &loc, &prop.name)?;
                                let count = check_count(path, &loc, &prop.name, count)?;
                                cur.skip(path, &loc, count, &prop.name)?;
                            }
                        }
                    }
                    cur.finish(path, &loc)?;
                    b.data.edges.push(e);
                }
            }
            _ => {
                // Unknown element: one line per record, content not interpreted.
                for index in 0..element.count {
                    lines.next_record().ok_or_else(|| missing(&lines, index))?;
                }
            }
        }
    }
    if let Some((line_no, line)) = lines.next_record() {
        return Err(IoError::malformed(
            path,
            format!("line {line_no}"),
            format!("extra data after the last element announced by the header: {}", excerpt(line)),
        ));
    }
    Ok(())
}

/// Index of the face's vertex index list.
fn face_list(path: &Path, element: &Element) -> Result<usize, IoError> {
    match element.find(&["vertex_indices", "vertex_index"]) {
        Some(i) if matches!(element.properties[i].kind, PropertyKind::List { .. }) => Ok(i),
        _ => Err(IoError::malformed(
            path,
            "header",
            "element `face` needs a list property `vertex_indices` (or `vertex_index`)",
        )),
    }
}

/// Indices of `vertex1` and `vertex2` in an edge element.
fn edge_props(path: &Path, element: &Element) -> Result<[usize; 2], IoError> {
    let scalar =
        |name: &str| element.find(&[name]).filter(|&i| matches!(element.properties[i].kind, PropertyKind::Scalar(_)));
    match (scalar("vertex1"), scalar("vertex2")) {
        (Some(a), Some(b)) => Ok([a, b]),
        _ => Err(IoError::malformed(path, "header", "element `edge` needs scalar properties `vertex1` and `vertex2`")),
    }
}

/// Fan-triangulates a polygon of at least three vertices.
fn push_polygon(
    path: &Path,
    loc: &dyn Fn() -> String,
    index: u64,
    poly: &[u32],
    triangles: &mut Vec<[u32; 3]>,
) -> Result<(), IoError> {
    if poly.len() < 3 {
        return Err(IoError::malformed(
            path,
            loc(),
            format!("face {index} has {} vertices; a face needs at least 3", poly.len()),
        ));
    }
    for i in 1..poly.len() - 1 {
        triangles.push([poly[0], poly[i], poly[i + 1]]);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// binary
// ---------------------------------------------------------------------------------------------

/// Reads binary values sequentially, reporting truncation with the record index and offset.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl Cursor<'_> {
    #[inline]
    fn scalar(&mut self, ty: Scalar) -> Option<f64> {
        let end = self.pos.checked_add(ty.size())?;
        let b = self.data.get(self.pos..end)?;
        self.pos = end;
        Some(ty.decode(b, self.little))
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

fn read_binary(path: &Path, bytes: &[u8], header: &Header, little: bool, b: &mut Builder) -> Result<(), IoError> {
    let mut cur = Cursor { data: bytes, pos: header.body_start, little };
    for element in &header.elements {
        if element.properties.is_empty() {
            continue;
        }
        let name = element.name.as_str();
        let min = element.min_record_size();
        let remaining = cur.remaining();
        // Refuse impossible counts before reserving anything.
        let fit = (remaining / min) as u64;
        if element.count > fit {
            return Err(IoError::malformed(
                path,
                format!("{name} {fit} (byte {})", cur.pos + fit as usize * min),
                format!(
                    "truncated body: the header announces {} `{name}` records of at least {min} bytes, \
                     but only {remaining} bytes remain ({fit} records)",
                    element.count
                ),
            ));
        }
        let count = element.count as usize; // fits: count <= remaining bytes
        match name {
            "vertex" => {
                mark_seen(path, &mut b.vertices_seen, name)?;
                read_binary_vertices(path, &mut cur, element, count, b)?;
            }
            "face" => {
                mark_seen(path, &mut b.faces_seen, name)?;
                let list = face_list(path, element)?;
                // A valid face holds at least three indices: reserve no more triangles than the
                // remaining bytes could describe.
                let smallest_face = match element.properties[list].kind {
                    PropertyKind::List { item, .. } => min + 3 * item.size(),
                    PropertyKind::Scalar(_) => min,
                };
                b.data.triangles.reserve(capped_capacity(count as u64, remaining, smallest_face));
                let mut poly: Vec<u32> = Vec::new();
                for index in 0..count {
                    let start = cur.pos;
                    let loc = || format!("face {index} (byte {start})");
                    for (i, prop) in element.properties.iter().enumerate() {
                        match prop.kind {
                            PropertyKind::Scalar(ty) => skip_bytes(path, &mut cur, ty.size(), &loc, element, index)?,
                            PropertyKind::List { count, item } => {
                                let n = read_list_count(path, &mut cur, count, item, &loc, prop, element, index)?;
                                if i != list {
                                    skip_bytes(path, &mut cur, n * item.size(), &loc, element, index)?;
                                    continue;
                                }
                                poly.clear();
                                for _ in 0..n {
                                    // Length was checked by read_list_count.
                                    let v = cur.scalar(item).unwrap_or(f64::NAN);
                                    poly.push(check_index(path, &loc, ("face", index), v, b.vertex_count)?);
                                }
                                push_polygon(path, &loc, index as u64, &poly, &mut b.data.triangles)?;
                            }
                        }
                    }
                }
            }
            "edge" => {
                mark_seen(path, &mut b.edges_seen, name)?;
                let [i1, i2] = edge_props(path, element)?;
                b.data.edges.reserve(count);
                for index in 0..count {
                    let start = cur.pos;
                    let loc = || format!("edge {index} (byte {start})");
                    let mut e = [0u32; 2];
                    for (i, prop) in element.properties.iter().enumerate() {
                        match prop.kind {
                            PropertyKind::Scalar(ty) => {
                                let Some(v) = cur.scalar(ty) else {
                                    return Err(truncated(path, &loc, element, index));
                                };
                                if i == i1 || i == i2 {
                                    let k = check_index(path, &loc, ("edge", index), v, b.vertex_count)?;
                                    e[usize::from(i == i2)] = k;
                                }
                            }
                            PropertyKind::List { count, item } => {
                                let n = read_list_count(path, &mut cur, count, item, &loc, prop, element, index)?;
                                skip_bytes(path, &mut cur, n * item.size(), &loc, element, index)?;
                            }
                        }
                    }
                    b.data.edges.push(e);
                }
            }
            _ => {
                if let Some(size) = element.fixed_record_size() {
                    // Checked above: count * size <= remaining.
                    cur.pos += count * size;
                } else {
                    for index in 0..count {
                        let start = cur.pos;
                        let loc = || format!("{name} {index} (byte {start})");
                        for prop in &element.properties {
                            match prop.kind {
                                PropertyKind::Scalar(ty) => {
                                    skip_bytes(path, &mut cur, ty.size(), &loc, element, index)?
                                }
                                PropertyKind::List { count, item } => {
                                    let n = read_list_count(path, &mut cur, count, item, &loc, prop, element, index)?;
                                    skip_bytes(path, &mut cur, n * item.size(), &loc, element, index)?;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    if cur.remaining() > 0 {
        return Err(IoError::malformed(
            path,
            format!("byte {}", cur.pos),
            format!("{} bytes of extra data after the last element announced by the header", cur.remaining()),
        ));
    }
    Ok(())
}

fn truncated(path: &Path, loc: &dyn Fn() -> String, element: &Element, index: usize) -> IoError {
    IoError::malformed(
        path,
        loc(),
        format!("truncated body: file ends inside `{}` record {index} of {}", element.name, element.count),
    )
}

fn skip_bytes(
    path: &Path,
    cur: &mut Cursor,
    n: usize,
    loc: &dyn Fn() -> String,
    element: &Element,
    index: usize,
) -> Result<(), IoError> {
    if cur.remaining() < n {
        return Err(truncated(path, loc, element, index));
    }
    cur.pos += n;
    Ok(())
}

/// Reads a list count and checks that the list fits in the remaining bytes.
#[allow(clippy::too_many_arguments)]
fn read_list_count(
    path: &Path,
    cur: &mut Cursor,
    count_type: Scalar,
    item: Scalar,
    loc: &dyn Fn() -> String,
    prop: &Property,
    element: &Element,
    index: usize,
) -> Result<usize, IoError> {
    let Some(v) = cur.scalar(count_type) else {
        return Err(truncated(path, loc, element, index));
    };
    let n = check_count(path, loc, &prop.name, v)?;
    let need = n as u128 * item.size() as u128;
    if need > cur.remaining() as u128 {
        return Err(IoError::malformed(
            path,
            loc(),
            format!(
                "list `{}` announces {n} entries ({need} bytes) but only {} bytes remain (truncated body or absurd count)",
                prop.name,
                cur.remaining()
            ),
        ));
    }
    Ok(n)
}

/// Where a vertex attribute sits in a fixed-size record.
#[derive(Clone, Copy)]
struct Field {
    offset: usize,
    ty: Scalar,
}

fn read_binary_vertices(
    path: &Path,
    cur: &mut Cursor,
    element: &Element,
    count: usize,
    b: &mut Builder,
) -> Result<(), IoError> {
    let (roles, has_normals, has_colours, has_tex) = vertex_roles(path, element)?;
    let little = cur.little;
    let mut columns = VertexColumns::with_capacity(count, has_normals, has_colours, has_tex);
    let non_finite = |index: usize, byte: usize, p: Point3| {
        super::non_finite_vertex(path, format!("vertex {index} (byte {byte})"), index, p)
    };
    if let Some(size) = element.fixed_record_size() {
        // Fast path: one slice, fixed offsets.
        let mut fields = [Field { offset: 0, ty: Scalar::U8 }; 11];
        let mut offset = 0;
        for (prop, role) in element.properties.iter().zip(&roles) {
            let PropertyKind::Scalar(ty) = prop.kind else { continue };
            let slot = match *role {
                Role::Position(a) => Some(a),
                Role::Normal(a) => Some(3 + a),
                Role::Colour(a) => Some(6 + a),
                Role::TexCoord(a) => Some(9 + a),
                Role::Skip => None,
            };
            if let Some(s) = slot {
                fields[s] = Field { offset, ty };
            }
            offset += ty.size();
        }
        let start = cur.pos;
        let body = &cur.data[start..start + count * size];
        let get = |rec: &[u8], f: Field| f.ty.decode(&rec[f.offset..], little);
        let [fx, fy, fz] = [fields[0], fields[1], fields[2]];
        let all_f32_le = little && [fx, fy, fz].iter().all(|f| f.ty == Scalar::F32);
        for (index, rec) in body.chunks_exact(size.max(1)).take(count).enumerate() {
            let p = if all_f32_le {
                Point3::new(le_f32(rec, fx.offset), le_f32(rec, fy.offset), le_f32(rec, fz.offset))
            } else {
                Point3::new(get(rec, fx), get(rec, fy), get(rec, fz))
            };
            if !p.is_finite() {
                return Err(non_finite(index, start + index * size, p));
            }
            // Attributes are decoded only when declared (this is the hot path for large files).
            columns.positions.push(p);
            if let Some(nv) = columns.normals.as_mut() {
                nv.push(Vector3::new(get(rec, fields[3]), get(rec, fields[4]), get(rec, fields[5])));
            }
            if let Some(cv) = columns.colours.as_mut() {
                cv.push([6, 7, 8].map(|s| colour_channel(get(rec, fields[s]), fields[s].ty.is_float())));
            }
            if let Some(tv) = columns.tex.as_mut() {
                tv.push([get(rec, fields[9]), get(rec, fields[10])]);
            }
        }
        cur.pos = start + count * size;
    } else {
        for index in 0..count {
            let start = cur.pos;
            let loc = || format!("vertex {index} (byte {start})");
            let (mut p, mut n, mut c, mut t) = ([0.0; 3], [0.0; 3], [0u8; 3], [0.0; 2]);
            for (prop, role) in element.properties.iter().zip(&roles) {
                match prop.kind {
                    PropertyKind::Scalar(ty) => {
                        let Some(v) = cur.scalar(ty) else {
                            return Err(truncated(path, &loc, element, index));
                        };
                        match *role {
                            Role::Position(a) => p[a] = v,
                            Role::Normal(a) => n[a] = v,
                            Role::Colour(a) => c[a] = colour_channel(v, ty.is_float()),
                            Role::TexCoord(a) => t[a] = v,
                            Role::Skip => {}
                        }
                    }
                    PropertyKind::List { count, item } => {
                        let k = read_list_count(path, cur, count, item, &loc, prop, element, index)?;
                        skip_bytes(path, cur, k * item.size(), &loc, element, index)?;
                    }
                }
            }
            let p = Point3::from_array(p);
            if !p.is_finite() {
                return Err(non_finite(index, start, p));
            }
            columns.push(p, n, c, t);
        }
    }
    columns.finish(b);
    Ok(())
}

#[inline(always)]
fn le_f32(rec: &[u8], offset: usize) -> f64 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&rec[offset..offset + 4]);
    f32::from_le_bytes(a) as f64
}

// ---------------------------------------------------------------------------------------------
// writing
// ---------------------------------------------------------------------------------------------

/// Checks that `data` is consistent before writing: attribute lengths, finite coordinates and
/// indices inside the vertex list. Shared by the PLY, OFF, OBJ and STL writers.
pub(crate) fn check_for_write(path: &Path, data: &Dataset) -> Result<(), IoError> {
    let unsupported = |message: String| IoError::Unsupported { path: path.to_path_buf(), message };
    data.cloud.validate().map_err(|e| unsupported(format!("cannot write: {e}")))?;
    let n = data.cloud.positions.len();
    if let Some(i) = data.cloud.first_non_finite() {
        return Err(unsupported(format!("cannot write: point {i} has a non-finite coordinate")));
    }
    if let Some(t) = &data.texcoords {
        if t.len() != n {
            return Err(unsupported(format!("cannot write: {} texture coordinates for {n} points", t.len())));
        }
    }
    let bad = |what: String, v: u32| {
        unsupported(format!("cannot write: {what} refers to vertex {v} but there are only {n} points"))
    };
    for (i, t) in data.triangles.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= n) {
            return Err(bad(format!("triangle {i}"), v));
        }
    }
    for (i, e) in data.edges.iter().enumerate() {
        if let Some(&v) = e.iter().find(|&&v| v as usize >= n) {
            return Err(bad(format!("edge {i}"), v));
        }
    }
    for (i, l) in data.polylines.iter().enumerate() {
        if let Some(&v) = l.indices.iter().find(|&&v| v as usize >= n) {
            return Err(bad(format!("polyline {i}"), v));
        }
    }
    Ok(())
}

/// Formats `v` so that it parses back to exactly the same `f64` (shortest round-trip digits),
/// switching to exponent notation for very large or small magnitudes.
pub(crate) fn format_f64(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The edges written to the `edge` element: explicit edges, then the segments of each polyline.
fn all_edges(data: &Dataset) -> Vec<[u32; 2]> {
    let mut edges = data.edges.clone();
    for l in &data.polylines {
        edges.extend(l.indices.windows(2).map(|w| [w[0], w[1]]));
        if l.closed && l.indices.len() > 2 {
            if let (Some(&first), Some(&last)) = (l.indices.first(), l.indices.last()) {
                edges.push([last, first]);
            }
        }
    }
    edges
}

/// Writes a PLY file atomically: binary little endian by default, ascii with
/// `options.ascii`. See the [module documentation](self) for the layout.
///
/// # Errors
/// [`IoError::Unsupported`] when the data is inconsistent (attribute lengths, non-finite
/// coordinates, indices past the vertex list) or has more than 2^31 - 1 points (indices are
/// written as `int`); [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, options: &WriteOptions) -> Result<(), IoError> {
    check_for_write(path, data)?;
    let cloud = &data.cloud;
    let n = cloud.positions.len();
    if n > i32::MAX as usize {
        return Err(IoError::Unsupported {
            path: path.to_path_buf(),
            message: format!("{n} points: PLY `int` indices address at most 2^31 - 1"),
        });
    }
    let edges = all_edges(data);
    let mut head = String::from("ply\n");
    head.push_str(if options.ascii { "format ascii 1.0\n" } else { "format binary_little_endian 1.0\n" });
    head.push_str("comment written by pointweave\n");
    head.push_str(&format!("element vertex {n}\nproperty double x\nproperty double y\nproperty double z\n"));
    if cloud.normals.is_some() {
        head.push_str("property double nx\nproperty double ny\nproperty double nz\n");
    }
    if cloud.colors.is_some() {
        head.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if data.texcoords.is_some() {
        head.push_str("property double u\nproperty double v\n");
    }
    if !data.triangles.is_empty() {
        head.push_str(&format!("element face {}\nproperty list uchar int vertex_indices\n", data.triangles.len()));
    }
    if !edges.is_empty() {
        head.push_str(&format!("element edge {}\nproperty int vertex1\nproperty int vertex2\n", edges.len()));
    }
    head.push_str("end_header\n");

    write_atomic(path, |w| {
        let e = os_err(path);
        w.write_all(head.as_bytes()).map_err(&e)?;
        if options.ascii {
            let mut line = String::new();
            for i in 0..n {
                line.clear();
                let p = cloud.positions[i];
                push_values(&mut line, &[p.x, p.y, p.z]);
                if let Some(nv) = &cloud.normals {
                    push_values(&mut line, &nv[i].to_array());
                }
                if let Some(cv) = &cloud.colors {
                    let [r, g, b] = cv[i];
                    line.push_str(&format!(" {r} {g} {b}"));
                }
                if let Some(tv) = &data.texcoords {
                    push_values(&mut line, &tv[i]);
                }
                line.push('\n');
                w.write_all(line.trim_start().as_bytes()).map_err(&e)?;
            }
            for [a, b, c] in &data.triangles {
                writeln!(w, "3 {a} {b} {c}").map_err(&e)?;
            }
            for [a, b] in &edges {
                writeln!(w, "{a} {b}").map_err(&e)?;
            }
        } else {
            let mut rec: Vec<u8> = Vec::with_capacity(88);
            for i in 0..n {
                rec.clear();
                for v in cloud.positions[i].to_array() {
                    rec.extend_from_slice(&v.to_le_bytes());
                }
                if let Some(nv) = &cloud.normals {
                    for v in nv[i].to_array() {
                        rec.extend_from_slice(&v.to_le_bytes());
                    }
                }
                if let Some(cv) = &cloud.colors {
                    rec.extend_from_slice(&cv[i]);
                }
                if let Some(tv) = &data.texcoords {
                    for v in tv[i] {
                        rec.extend_from_slice(&v.to_le_bytes());
                    }
                }
                w.write_all(&rec).map_err(&e)?;
            }
            for t in &data.triangles {
                rec.clear();
                rec.push(3);
                for &v in t {
                    rec.extend_from_slice(&(v as i32).to_le_bytes());
                }
                w.write_all(&rec).map_err(&e)?;
            }
            for ed in &edges {
                rec.clear();
                for &v in ed {
                    rec.extend_from_slice(&(v as i32).to_le_bytes());
                }
                w.write_all(&rec).map_err(&e)?;
            }
        }
        Ok(())
    })
}

fn push_values(line: &mut String, values: &[f64]) {
    for &v in values {
        line.push(' ');
        line.push_str(&format_f64(v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("t.ply")
    }

    #[test]
    fn scalar_types_decode_both_endiannesses() {
        assert_eq!(Scalar::I16.decode(&(-2i16).to_be_bytes(), false), -2.0);
        assert_eq!(Scalar::U32.decode(&7u32.to_le_bytes(), true), 7.0);
        assert_eq!(Scalar::F64.decode(&1.25f64.to_be_bytes(), false), 1.25);
        assert_eq!(Scalar::I8.decode(&[0xff], true), -1.0);
        assert_eq!(Scalar::parse("float64"), Some(Scalar::F64));
        assert_eq!(Scalar::parse("int64"), None);
    }

    #[test]
    fn header_is_parsed_with_comments_and_lists() {
        let text = b"ply\r\nformat ascii 1.0\r\ncomment hi\r\nobj_info x\r\nelement vertex 2\r\nproperty float x\r\n\
property float y\r\nproperty float z\r\nelement face 0\r\nproperty list uchar int vertex_indices\r\nend_header\r\n";
        let h = parse_header(p(), text).unwrap();
        assert_eq!(h.encoding, Encoding::Ascii);
        assert_eq!(h.elements.len(), 2);
        assert_eq!(h.elements[0].count, 2);
        assert_eq!(h.elements[1].min_record_size(), 1);
        assert_eq!(h.body_start, text.len());
    }

    #[test]
    fn colour_channels_scale_and_clamp() {
        assert_eq!(colour_channel(1.0, true), 255);
        assert_eq!(colour_channel(0.5, true), 128);
        assert_eq!(colour_channel(300.0, false), 255);
        assert_eq!(colour_channel(f64::NAN, true), 0);
    }

    #[test]
    fn float_formatting_round_trips() {
        for v in [0.0, -0.0, 1.0, 0.1, 1e-300, 5e-324, 1e300, f64::MAX, 123456.789012345, -4.2e-7, 1e16] {
            assert_eq!(format_f64(v).parse::<f64>().unwrap().to_bits(), v.to_bits(), "{v}");
        }
    }

    #[test]
    fn capacity_is_capped_by_remaining_bytes() {
        assert_eq!(capped_capacity(1_000_000_000_000, 100, 12), 8);
        assert_eq!(capped_capacity(3, 100, 12), 3);
    }
}
