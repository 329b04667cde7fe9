//! Point Cloud Library PCD reading and writing (own parser, format version 0.7).
//!
//! # Reading
//!
//! The header (`VERSION`, `FIELDS`, `SIZE`, `TYPE`, `COUNT`, `WIDTH`, `HEIGHT`, `VIEWPOINT`,
//! `POINTS`, `DATA`, `#` comments) is checked for consistency: one `SIZE`/`TYPE`/`COUNT` entry per
//! field, `POINTS = WIDTH · HEIGHT` (`COUNT` defaults to 1, `HEIGHT` to 1, `POINTS` to
//! `WIDTH · HEIGHT`). Data may be `ascii`, `binary` (little endian) or `binary_compressed` (LZF,
//! field-major layout). Fields used: `x y z` (required), `normal_x normal_y normal_z` (all three,
//! or normals are not read) and a packed colour `rgb` or `rgba` (4 bytes, `F` or `U`/`I`;
//! `0x00RRGGBB`). Every other field is skipped.
//!
//! **Invalid points.** In an organized cloud (`HEIGHT > 1`) PCL marks missing measurements with
//! NaN coordinates: such points are **dropped** (so the result has fewer than `POINTS` points).
//! In an unorganized cloud a NaN coordinate is an error naming the point, and an infinite
//! coordinate is an error in both cases. Normals are kept as read (PCL writes NaN normals where
//! it could not estimate one).
//!
//! Counts in the header are never trusted for allocation: a `binary` body must hold `POINTS`
//! complete records before anything is reserved, and `ascii` data reserves at most what the
//! remaining bytes could hold. Fewer records than `POINTS` (or more, in `ascii`) is an error.
//!
//! # Writing
//!
//! `ascii` when [`WriteOptions::ascii`] is set, `binary` otherwise. Fields `x y z` as `F 8`
//! (doubles, so coordinates round-trip exactly), `normal_x normal_y normal_z` as `F 8` when the
//! cloud has normals, and `rgb` as `U 4` packed `0x00RRGGBB` when it has colours; `HEIGHT 1`.

use std::io::Write;
use std::path::Path;

use super::atomic::{os_err, write_atomic};
use super::xyz::{check_point_only, text};
use super::{Dataset, IoError, WriteOptions};
use crate::types::{Point3, PointCloud, Vector3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Signed,
    Unsigned,
    Float,
}

#[derive(Clone, Debug)]
struct Field {
    name: String,
    size: usize,
    kind: Kind,
    count: usize,
    /// Byte offset of the field inside a binary record.
    offset: usize,
    /// Index of the field's first value in an ascii record.
    first_value: usize,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
    BinaryCompressed,
}

struct Header {
    fields: Vec<Field>,
    height: u64,
    points: u64,
    encoding: Encoding,
    record_size: usize,
    values_per_record: usize,
    /// Byte offset of the first byte after the `DATA` line.
    body_offset: usize,
    /// Line number of the `DATA` line.
    data_line: usize,
}

/// The fields pointweave reads, as indices into `Header::fields`.
struct Used {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    rgb: Option<usize>,
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, IoError> {
    let mut names: Option<Vec<String>> = None;
    let mut sizes: Option<(usize, Vec<usize>)> = None;
    let mut types: Option<(usize, Vec<Kind>)> = None;
    let mut counts: Option<(usize, Vec<usize>)> = None;
    let mut width: Option<u64> = None;
    let mut height: Option<u64> = None;
    let mut points: Option<(usize, u64)> = None;
    for (number, start, raw) in text::lines(bytes) {
        let loc = || format!("header line {number}");
        let line = text::strip_comment(text::utf8(path, number, raw)?);
        if line.is_empty() {
            continue;
        }
        let mut tokens = line.split_ascii_whitespace();
        let keyword = tokens.next().unwrap_or_default().to_ascii_uppercase();
        let values: Vec<&str> = tokens.collect();
        let integers = |what: &str| -> Result<Vec<u64>, IoError> {
            values
                .iter()
                .map(|v| {
                    v.parse::<u64>().map_err(|_| {
                        IoError::malformed(
                            path,
                            loc(),
                            format!("{what}: expected a non-negative integer, found `{}`", text::shown(v)),
                        )
                    })
                })
                .collect()
        };
        let single = |what: &str| -> Result<u64, IoError> {
            match integers(what)?.as_slice() {
                [v] => Ok(*v),
                _ => Err(IoError::malformed(path, loc(), format!("{what} takes exactly one value"))),
            }
        };
        match keyword.as_str() {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" | "COLUMNS" => names = Some(values.iter().map(|s| s.to_string()).collect()),
            "SIZE" => {
                let v = integers("SIZE")?;
                if let Some(bad) = v.iter().find(|s| !matches!(s, 1 | 2 | 4 | 8)) {
                    return Err(IoError::malformed(path, loc(), format!("SIZE {bad} is not 1, 2, 4 or 8")));
                }
                sizes = Some((number, v.into_iter().map(|s| s as usize).collect()));
            }
            "TYPE" => {
                let mut v = Vec::with_capacity(values.len());
                for t in &values {
                    v.push(match *t {
                        "I" | "i" => Kind::Signed,
                        "U" | "u" => Kind::Unsigned,
                        "F" | "f" => Kind::Float,
                        other => {
                            return Err(IoError::malformed(
                                path,
                                loc(),
                                format!("TYPE `{}` is not I, U or F", text::shown(other)),
                            ))
                        }
                    });
                }
                types = Some((number, v));
            }
            "COUNT" => {
                let v = integers("COUNT")?;
                if let Some(bad) = v.iter().find(|&&c| c == 0 || c > 1 << 20) {
                    return Err(IoError::malformed(path, loc(), format!("COUNT {bad} is out of range 1..=1048576")));
                }
                counts = Some((number, v.into_iter().map(|c| c as usize).collect()));
            }
            "WIDTH" => width = Some(single("WIDTH")?),
            "HEIGHT" => height = Some(single("HEIGHT")?),
            "POINTS" => points = Some((number, single("POINTS")?)),
            "DATA" => {
                let encoding = match values.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary") => Encoding::Binary,
                    Some("binary_compressed") => Encoding::BinaryCompressed,
                    _ => {
                        return Err(IoError::malformed(
                            path,
                            loc(),
                            "DATA must be `ascii`, `binary` or `binary_compressed`",
                        ))
                    }
                };
                let body_offset = match bytes[start..].iter().position(|&b| b == b'\n') {
                    Some(i) => start + i + 1,
                    None => bytes.len(),
                };
                let names = names.ok_or_else(|| IoError::malformed(path, loc(), "no FIELDS line before DATA"))?;
                let n = names.len();
                let check_len = |what: &str, line: usize, len: usize| {
                    if len == n {
                        Ok(())
                    } else {
                        Err(IoError::malformed(
                            path,
                            format!("header line {line}"),
                            format!("{what} has {len} entries but FIELDS has {n}"),
                        ))
                    }
                };
                let (size_line, sizes) =
                    sizes.ok_or_else(|| IoError::malformed(path, loc(), "no SIZE line before DATA"))?;
                check_len("SIZE", size_line, sizes.len())?;
                let (type_line, types) =
                    types.ok_or_else(|| IoError::malformed(path, loc(), "no TYPE line before DATA"))?;
                check_len("TYPE", type_line, types.len())?;
                let counts = match counts {
                    Some((line, c)) => {
                        check_len("COUNT", line, c.len())?;
                        c
                    }
                    None => vec![1; n],
                };
                let width = width.ok_or_else(|| IoError::malformed(path, loc(), "no WIDTH line before DATA"))?;
                let height = height.unwrap_or(1);
                let cells = width.checked_mul(height);
                let (points_line, points) = points.unwrap_or((number, cells.unwrap_or(u64::MAX)));
                if cells != Some(points) {
                    return Err(IoError::malformed(
                        path,
                        format!("header line {points_line}"),
                        format!("POINTS {points} differs from WIDTH {width} × HEIGHT {height}"),
                    ));
                }
                let mut fields = Vec::with_capacity(n);
                let (mut offset, mut first_value) = (0usize, 0usize);
                for (i, name) in names.into_iter().enumerate() {
                    if types[i] == Kind::Float && sizes[i] < 4 {
                        return Err(IoError::malformed(
                            path,
                            format!("header line {type_line}"),
                            format!("field `{name}`: a float must have SIZE 4 or 8, not {}", sizes[i]),
                        ));
                    }
                    fields.push(Field { name, size: sizes[i], kind: types[i], count: counts[i], offset, first_value });
                    offset += sizes[i] * counts[i];
                    first_value += counts[i];
                }
                return Ok(Header {
                    fields,
                    height,
                    points,
                    encoding,
                    record_size: offset,
                    values_per_record: first_value,
                    body_offset,
                    data_line: number,
                });
            }
            other => {
                return Err(IoError::malformed(path, loc(), format!("unknown header keyword `{}`", text::shown(other))))
            }
        }
    }
    Err(IoError::malformed(path, "header", "no DATA line (not a PCD file, or the header is truncated)"))
}

fn used_fields(path: &Path, header: &Header) -> Result<Used, IoError> {
    let find = |name: &str| header.fields.iter().position(|f| f.name == name);
    let mut xyz = [0; 3];
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        let i = find(name)
            .ok_or_else(|| IoError::malformed(path, "header", format!("no `{name}` field (a point needs x y z)")))?;
        if header.fields[i].count != 1 {
            return Err(IoError::malformed(path, "header", format!("field `{name}` must have COUNT 1")));
        }
        xyz[k] = i;
    }
    let normal = match (find("normal_x"), find("normal_y"), find("normal_z")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let rgb = find("rgb").or_else(|| find("rgba"));
    if let Some(i) = rgb {
        let f = &header.fields[i];
        if f.size != 4 {
            return Err(IoError::malformed(
                path,
                "header",
                format!("field `{}` must be a 4-byte packed colour, found SIZE {}", f.name, f.size),
            ));
        }
    }
    Ok(Used { xyz, normal, rgb })
}

/// Decodes one binary value as `f64`.
fn binary_value(b: &[u8], kind: Kind) -> f64 {
    let mut buf = [0u8; 8];
    buf[..b.len()].copy_from_slice(b);
    match (kind, b.len()) {
        (Kind::Float, 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        (Kind::Float, _) => f64::from_le_bytes(buf),
        (Kind::Unsigned, _) => u64::from_le_bytes(buf) as f64,
        (Kind::Signed, n) => {
            let shift = 64 - 8 * n as u32;
            ((i64::from_le_bytes(buf) << shift) >> shift) as f64
        }
    }
}

fn unpack_rgb(packed: u32) -> [u8; 3] {
    [(packed >> 16) as u8, (packed >> 8) as u8, packed as u8]
}

/// Collects points, applying the NaN rule, and the optional attributes.
struct Collector<'a> {
    path: &'a Path,
    organized: bool,
    cloud: PointCloud,
}

impl Collector<'_> {
    fn push(
        &mut self,
        location: &dyn Fn() -> String,
        p: Point3,
        n: Option<Vector3>,
        c: Option<[u8; 3]>,
    ) -> Result<(), IoError> {
        if !p.is_finite() {
            if self.organized && !p.x.is_infinite() && !p.y.is_infinite() && !p.z.is_infinite() {
                return Ok(());
            }
            return Err(IoError::malformed(
                self.path,
                location(),
                format!("non-finite coordinate ({}, {}, {})", p.x, p.y, p.z),
            ));
        }
        self.cloud.positions.push(p);
        if let (Some(normals), Some(n)) = (&mut self.cloud.normals, n) {
            normals.push(n);
        }
        if let (Some(colors), Some(c)) = (&mut self.cloud.colors, c) {
            colors.push(c);
        }
        Ok(())
    }
}

/// LZF decompression (liblzf format, as used by PCL's `binary_compressed`).
fn lzf_decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    let mut out: Vec<u8> = Vec::with_capacity(expected);
    let mut ip = 0usize;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            if ip + len > input.len() {
                return Err(format!("literal run at byte {} runs past the compressed data", ip - 1));
            }
            if out.len() + len > expected {
                return Err("decompresses to more bytes than announced".into());
            }
            out.extend_from_slice(&input[ip..ip + len]);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or("back reference truncated")? as usize;
                ip += 1;
            }
            let low = *input.get(ip).ok_or("back reference truncated")? as usize;
            ip += 1;
            len += 2;
            let distance = ((ctrl & 0x1f) << 8) + low + 1;
            if distance > out.len() {
                return Err(format!("back reference at byte {} points before the start", ip - 1));
            }
            if out.len() + len > expected {
                return Err("decompresses to more bytes than announced".into());
            }
            let start = out.len() - distance;
            for k in 0..len {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected {
        return Err(format!("decompresses to {} bytes, expected {expected}", out.len()));
    }
    Ok(out)
}

/// Reads a PCD file.
///
/// # Errors
/// [`IoError::Os`] when the file cannot be read; [`IoError::Malformed`] naming the header line,
/// the point and its line (ascii) or byte offset (binary) for an empty file, an inconsistent
/// header, missing `x y z`, non-numeric values, wrong value counts, fewer or more records than
/// `POINTS`, a truncated binary body, corrupt compressed data, or a non-finite coordinate (see
/// the module documentation for organized clouds).
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let bytes = text::read_nonempty(path, "header")?;
    let header = parse_header(path, &bytes)?;
    let used = used_fields(path, &header)?;
    let body = &bytes[header.body_offset.min(bytes.len())..];
    let record = header.record_size.max(1);
    let capacity = match header.encoding {
        // Each ascii value takes at least two bytes ("0 ").
        Encoding::Ascii => header.points.min((body.len() / (2 * header.values_per_record.max(1))) as u64),
        _ => header.points.min((body.len() / record) as u64),
    } as usize;
    let mut collector = Collector {
        path,
        organized: header.height > 1,
        cloud: PointCloud {
            positions: Vec::with_capacity(capacity),
            normals: used.normal.map(|_| Vec::with_capacity(capacity)),
            colors: used.rgb.map(|_| Vec::with_capacity(capacity)),
        },
    };
    match header.encoding {
        Encoding::Ascii => read_ascii(path, &header, &used, &bytes, &mut collector)?,
        Encoding::Binary => {
            let needed = header.points.checked_mul(header.record_size as u64);
            if needed.is_none_or(|n| n > body.len() as u64) {
                let complete = body.len() / record;
                return Err(IoError::malformed(
                    path,
                    format!("point {complete} (byte {})", header.body_offset + complete * header.record_size),
                    format!(
                        "truncated binary data: header says POINTS {} of {} bytes, but the body holds only {complete} complete points",
                        header.points, header.record_size
                    ),
                ));
            }
            read_records(&header, &used, &mut collector, |i, k| {
                let field = &header.fields[k];
                let start = i * header.record_size + field.offset;
                (&body[start..start + field.size * field.count], header.body_offset + start)
            })?;
        }
        Encoding::BinaryCompressed => {
            let loc = || format!("compressed data (byte {})", header.body_offset);
            if body.len() < 8 {
                return Err(IoError::malformed(path, loc(), "missing the compressed/uncompressed size words"));
            }
            let compressed = u32::from_le_bytes([body[0], body[1], body[2], body[3]]) as usize;
            let uncompressed = u32::from_le_bytes([body[4], body[5], body[6], body[7]]) as u64;
            let needed = header.points.checked_mul(header.record_size as u64);
            if needed != Some(uncompressed) {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!(
                        "uncompressed size {uncompressed} does not match POINTS {} × {} bytes",
                        header.points, header.record_size
                    ),
                ));
            }
            if compressed > body.len() - 8 {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!("compressed size {compressed} exceeds the {} bytes left in the file", body.len() - 8),
                ));
            }
            // LZF expands at most 88-fold (a 3-byte back reference yields 264 bytes).
            if uncompressed > 90 * compressed as u64 + 64 {
                return Err(IoError::malformed(
                    path,
                    loc(),
                    format!("{compressed} compressed bytes cannot expand to {uncompressed}"),
                ));
            }
            let data = lzf_decompress(&body[8..8 + compressed], uncompressed as usize)
                .map_err(|m| IoError::malformed(path, loc(), format!("corrupt LZF data: {m}")))?;
            let n = header.points as usize;
            let mut field_start = Vec::with_capacity(header.fields.len());
            let mut acc = 0usize;
            for f in &header.fields {
                field_start.push(acc);
                acc += n * f.size * f.count;
            }
            read_records(&header, &used, &mut collector, |i, k| {
                let field = &header.fields[k];
                let width = field.size * field.count;
                let start = field_start[k] + i * width;
                (&data[start..start + width], header.body_offset + 8)
            })?;
        }
    }
    Ok(Dataset::from_cloud(collector.cloud))
}

/// Reads `POINTS` binary records; `value(i, k)` returns the bytes of field `k` for point `i`
/// and their byte offset in the file (for messages).
fn read_records<'b>(
    header: &Header,
    used: &Used,
    collector: &mut Collector<'_>,
    value: impl Fn(usize, usize) -> (&'b [u8], usize),
) -> Result<(), IoError> {
    let f = |i: usize, k: usize| {
        let field = &header.fields[k];
        binary_value(&value(i, k).0[..field.size], field.kind)
    };
    for i in 0..header.points as usize {
        let p = Point3::new(f(i, used.xyz[0]), f(i, used.xyz[1]), f(i, used.xyz[2]));
        let n = used.normal.map(|[a, b, c]| Vector3::new(f(i, a), f(i, b), f(i, c)));
        let c = used.rgb.map(|k| {
            let b = value(i, k).0;
            unpack_rgb(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        });
        let location = || format!("point {i} (byte {})", value(i, used.xyz[0]).1);
        collector.push(&location, p, n, c)?;
    }
    Ok(())
}

fn read_ascii(
    path: &Path,
    header: &Header,
    used: &Used,
    bytes: &[u8],
    collector: &mut Collector<'_>,
) -> Result<(), IoError> {
    let mut index = 0u64;
    let mut last_line = header.data_line;
    let mut values: Vec<&str> = Vec::with_capacity(header.values_per_record);
    for (number, _, raw) in text::lines(bytes).skip(header.data_line) {
        last_line = number;
        let line = text::strip_comment(text::utf8(path, number, raw)?);
        if line.is_empty() {
            continue;
        }
        let location = || format!("point {index} (line {number})");
        if index >= header.points {
            return Err(IoError::malformed(
                path,
                format!("line {number}"),
                format!("more data records than the header's POINTS {}", header.points),
            ));
        }
        values.clear();
        values.extend(line.split_ascii_whitespace());
        if values.len() != header.values_per_record {
            return Err(IoError::malformed(
                path,
                location(),
                format!("expected {} values (FIELDS × COUNT), found {}", header.values_per_record, values.len()),
            ));
        }
        let number_of = |k: usize| -> Result<f64, IoError> {
            let field = &header.fields[k];
            text::parse_f64(path, &location, values[field.first_value], &field.name)
        };
        let p = Point3::new(number_of(used.xyz[0])?, number_of(used.xyz[1])?, number_of(used.xyz[2])?);
        let n = match used.normal {
            Some([a, b, c]) => Some(Vector3::new(number_of(a)?, number_of(b)?, number_of(c)?)),
            None => None,
        };
        let c = match used.rgb {
            Some(k) => {
                let field = &header.fields[k];
                let token = values[field.first_value];
                let packed = match field.kind {
                    Kind::Float => token.parse::<f32>().map(f32::to_bits).ok(),
                    Kind::Unsigned => token.parse::<u32>().ok(),
                    Kind::Signed => token.parse::<i32>().map(|v| v as u32).ok(),
                };
                let packed = packed.ok_or_else(|| {
                    IoError::malformed(
                        path,
                        location(),
                        format!("expected a packed colour for `{}`, found `{}`", field.name, text::shown(token)),
                    )
                })?;
                Some(unpack_rgb(packed))
            }
            None => None,
        };
        collector.push(&location, p, n, c)?;
        index += 1;
    }
    if index < header.points {
        return Err(IoError::malformed(
            path,
            format!("line {last_line}"),
            format!("the data ends after {index} points but the header says POINTS {}", header.points),
        ));
    }
    Ok(())
}

/// Writes a PCD file atomically: `ascii` when `options.ascii`, else `binary` (see the module
/// documentation for the fields).
///
/// # Errors
/// [`IoError::Unsupported`] for triangles, edges, polylines, texture coordinates, attribute
/// arrays of the wrong length or non-finite positions; [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, options: &WriteOptions) -> Result<(), IoError> {
    check_point_only(path, data, "PCD")?;
    let cloud = &data.cloud;
    let n = cloud.len();
    let mut fields = vec!["x", "y", "z"];
    let mut sizes = vec!["8"; 3];
    let mut types = vec!["F"; 3];
    if cloud.normals.is_some() {
        fields.extend(["normal_x", "normal_y", "normal_z"]);
        sizes.extend(["8"; 3]);
        types.extend(["F"; 3]);
    }
    if cloud.colors.is_some() {
        fields.push("rgb");
        sizes.push("4");
        types.push("U");
    }
    let packed = |c: [u8; 3]| (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
    write_atomic(path, |w| {
        let e = os_err(path);
        writeln!(w, "# .PCD v0.7 - Point Cloud Data file format (written by pointweave)").map_err(&e)?;
        writeln!(w, "VERSION 0.7").map_err(&e)?;
        writeln!(w, "FIELDS {}", fields.join(" ")).map_err(&e)?;
        writeln!(w, "SIZE {}", sizes.join(" ")).map_err(&e)?;
        writeln!(w, "TYPE {}", types.join(" ")).map_err(&e)?;
        writeln!(w, "COUNT {}", vec!["1"; fields.len()].join(" ")).map_err(&e)?;
        writeln!(w, "WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}").map_err(&e)?;
        writeln!(w, "DATA {}", if options.ascii { "ascii" } else { "binary" }).map_err(&e)?;
        for (i, p) in cloud.positions.iter().enumerate() {
            let normal = cloud.normals.as_ref().map(|v| v[i]);
            let color = cloud.colors.as_ref().map(|c| packed(c[i]));
            if options.ascii {
                write!(w, "{} {} {}", p.x, p.y, p.z).map_err(&e)?;
                if let Some(v) = normal {
                    write!(w, " {} {} {}", v.x, v.y, v.z).map_err(&e)?;
                }
                if let Some(c) = color {
                    write!(w, " {c}").map_err(&e)?;
                }
                w.write_all(b"\n").map_err(&e)?;
            } else {
                for v in p.to_array().into_iter().chain(normal.map(|v| v.to_array()).into_iter().flatten()) {
                    w.write_all(&v.to_le_bytes()).map_err(&e)?;
                }
                if let Some(c) = color {
                    w.write_all(&c.to_le_bytes()).map_err(&e)?;
                }
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_bytes(content: &[u8]) -> Result<Dataset, IoError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.pcd");
        std::fs::write(&path, content).unwrap();
        read(&path)
    }

    /// A small LZF compressor (literal runs only) to exercise the decompressor's literal path,
    /// plus a hand-made back reference.
    #[test]
    fn lzf_literals_and_back_references() {
        // "abc" literal, then a back reference of length 6 at distance 3: "abcabcabc".
        let input = [2u8, b'a', b'b', b'c', (4 << 5), 2];
        assert_eq!(lzf_decompress(&input, 9).unwrap(), b"abcabcabc");
        assert!(lzf_decompress(&input, 8).is_err());
        assert!(lzf_decompress(&[(1 << 5), 9], 3).is_err());
    }

    #[test]
    fn binary_compressed_pcl_style() {
        // Two points, fields x y z (F 4) and rgb (U 4), field-major, stored as literals.
        let mut soa = Vec::new();
        for v in [1.0f32, 4.0, 2.0, 5.0, 3.0, 6.0] {
            soa.extend_from_slice(&v.to_le_bytes());
        }
        for c in [0x00ff_0000u32, 0x0000_ff00] {
            soa.extend_from_slice(&c.to_le_bytes());
        }
        let mut compressed = Vec::new();
        for chunk in soa.chunks(32) {
            compressed.push(chunk.len() as u8 - 1);
            compressed.extend_from_slice(chunk);
        }
        let mut file = b"VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary_compressed\n".to_vec();
        file.extend_from_slice(&(compressed.len() as u32).to_le_bytes());
        file.extend_from_slice(&(soa.len() as u32).to_le_bytes());
        file.extend_from_slice(&compressed);
        let d = read_bytes(&file).unwrap();
        assert_eq!(d.cloud.positions, vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]);
        assert_eq!(d.cloud.colors, Some(vec![[255, 0, 0], [0, 255, 0]]));
    }

    #[test]
    fn pcl_ascii_with_float_rgb_and_extra_fields() {
        let rgb = f32::from_bits(0x0010_2030);
        let text = format!(
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb normal_x normal_y normal_z curvature\nSIZE 4 4 4 4 4 4 4 4\n\
             TYPE F F F F F F F F\nCOUNT 1 1 1 1 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n\
             0.5 1.5 -2 {rgb:e} 0 0 1 0.01\n"
        );
        let d = read_bytes(text.as_bytes()).unwrap();
        assert_eq!(d.cloud.positions, vec![Point3::new(0.5, 1.5, -2.0)]);
        assert_eq!(d.cloud.normals, Some(vec![Vector3::Z]));
        assert_eq!(d.cloud.colors, Some(vec![[0x10, 0x20, 0x30]]));
    }

    #[test]
    fn organized_cloud_drops_nan_points_unorganized_rejects_them() {
        let head = |h: u32| {
            format!(
                "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT {h}\nPOINTS {}\nDATA ascii\n",
                2 * h
            )
        };
        let d = read_bytes(format!("{}1 2 3\nnan nan nan\n4 5 6\n7 8 9\n", head(2)).as_bytes()).unwrap();
        assert_eq!(d.cloud.len(), 3);
        let e = read_bytes(format!("{}1 2 3\nnan 0 0\n", head(1)).as_bytes()).unwrap_err().to_string();
        assert!(e.contains("point 1 (line 11)") && e.contains("non-finite"), "{e}");
    }
}
