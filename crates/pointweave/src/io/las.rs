//! ASPRS LAS and LASzip-compressed LAZ reading and writing (through the `las` crate).
//!
//! # Reading
//!
//! Every point format (0–10) is read; pointweave keeps the coordinates and, when the point
//! format has them, the colours. The header's per-axis scale and offset are returned in
//! [`Dataset::quantization`], so writing the dataset back reproduces the stored integers
//! exactly.
//!
//! * **Coordinates** are `offset + scale · n` for the stored integer `n`, evaluated as
//!   `(offset·m + n) / m` with `m = 1/scale` when `m` and `offset·m` are integers (true for the
//!   usual decimal scales 0.01, 0.001, …): that is the correctly rounded value of the decimal
//!   number the file stores, so coordinates that came from decimal text (or were written by
//!   pointweave from such values) come back bit-exact. Other scales use `offset + scale·n`.
//! * **Colours** are 16 bits per channel in LAS. When every channel value of the file is at most
//!   255 (writers that store 8-bit values unscaled) they are taken as they are; otherwise each is
//!   shifted right by 8 (`value >> 8`).
//!
//! Truncated files are detected before reading points (the body must hold the header's point
//! count), and points are read in chunks, so a header claiming 10^12 points never causes a huge
//! allocation.
//!
//! # Writing
//!
//! LAS 1.2, point format 0 (or 2 with colours, stored as `c · 257` so that `>> 8` gives `c`
//! back); `.laz` is compressed with LASzip. The quantization is [`Dataset::quantization`] when
//! present. Otherwise pointweave chooses, per axis, `offset = floor(min)` and the finest scale
//! `10^-k`, `k` in 3..=9, for which `(max − offset) / scale` fits in an `i32` — at least
//! millimetres (`0.001`) for coordinates in metres, finer when the extent allows (e.g. `10^-6`
//! for an extent under 2147 units). Coordinates on a decimal grid no finer than the chosen scale
//! round-trip bit-exact. A coordinate that does not fit the `i32` range (with the dataset's
//! quantization, or an extent above ~2.1·10^6 units at 0.001) is refused with
//! [`IoError::Unsupported`]. LAS holds points only: normals, texture coordinates, triangles,
//! edges and polylines are refused rather than dropped.

use std::io::{Cursor, Read, Seek, SeekFrom, Write};
use std::path::Path;

use las::point::Format as PointFormat;
use las::{Builder, Color, Point, Transform, Vector};

use super::atomic::{os_err, write_atomic};
use super::xyz::check_point_only;
use super::{Dataset, IoError, Quantization, WriteOptions};
use crate::types::{Point3, PointCloud};

/// Points decoded per chunk.
const CHUNK: u64 = 1 << 16;
/// Most bytes of point records decoded at once (16 MiB).
const CHUNK_BYTES: u64 = 1 << 24;

fn malformed(path: &Path, location: impl Into<String>, error: impl std::fmt::Display) -> IoError {
    IoError::malformed(path, location, error.to_string())
}

/// Decodes a stored integer exactly (see the module documentation).
struct Decoder {
    transform: Transform,
    /// `(m, offset·m)` when the exact decimal path applies.
    exact: Option<(f64, f64)>,
}

impl Decoder {
    fn new(transform: Transform) -> Self {
        let inverse = 1.0 / transform.scale;
        let m = inverse.round();
        let om = transform.offset * m;
        let exact = (transform.scale > 0.0
            && (1.0..=1e15).contains(&m)
            && (inverse - m).abs() <= 1e-9 * m
            && om.fract() == 0.0
            && om.abs() < 2f64.powi(52))
        .then_some((m, om));
        Self { transform, exact }
    }

    fn decode(&self, n: i32) -> f64 {
        match self.exact {
            Some((m, om)) => (om + f64::from(n)) / m,
            None => self.transform.offset + self.transform.scale * f64::from(n),
        }
    }
}

fn u16_at(b: &[u8], i: usize) -> u64 {
    u64::from(u16::from_le_bytes([b[i], b[i + 1]]))
}

fn u32_at(b: &[u8], i: usize) -> u64 {
    u64::from(u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]))
}

fn u64_at(b: &[u8], i: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    u64::from_le_bytes(a)
}

/// What the raw public header block says about the layout of the file.
struct RawLayout {
    file_len: u64,
    offset_to_point_data: u64,
    record_len: u64,
}

/// Validates the public header block before the `las` crate sees it, so that no count or
/// length read from the file can make it allocate more than the file could hold: the
/// signature, the point count times the record length, the first EVLR's length (LAS 1.4) and
/// the LAZ chunk count.
fn precheck(path: &Path, file: &mut std::fs::File) -> Result<RawLayout, IoError> {
    let os = |e| IoError::os(path, e);
    let file_len = file.metadata().map_err(os)?.len();
    if file_len == 0 {
        return Err(malformed(path, "file", "empty file (no LAS header)"));
    }
    let mut head = Vec::with_capacity(375);
    file.seek(SeekFrom::Start(0)).map_err(os)?;
    (&mut *file).take(375).read_to_end(&mut head).map_err(os)?;
    if head.len() < 227 {
        return Err(malformed(
            path,
            "header",
            format!("truncated public header block ({} of at least 227 bytes)", head.len()),
        ));
    }
    if &head[0..4] != b"LASF" {
        return Err(malformed(path, "header (byte 0)", "no `LASF` signature: not a LAS/LAZ file"));
    }
    let minor = head[25];
    let offset_to_point_data = u32_at(&head, 96);
    let format_byte = head[104];
    let record_len = u16_at(&head, 105);
    let mut points = u32_at(&head, 107);
    if minor >= 4 && head.len() >= 375 {
        points = points.max(u64_at(&head, 247));
        let (start, count) = (u64_at(&head, 235), u32_at(&head, 243));
        if start > 0 && count > 0 {
            // An EVLR header is 60 bytes: reserved u16, user id [16], record id u16, length
            // u64, description [32].
            let mut evlr = [0u8; 60];
            let fits = file.seek(SeekFrom::Start(start)).is_ok()
                && file.read_exact(&mut evlr).is_ok()
                && u64_at(&evlr, 20) <= file_len.saturating_sub(start.saturating_add(60));
            if !fits {
                return Err(malformed(
                    path,
                    format!("extended VLR (byte {start})"),
                    "truncated or longer than the file",
                ));
            }
        }
    }
    if points.checked_mul(record_len).and_then(|n| n.checked_add(offset_to_point_data)).is_none() {
        return Err(malformed(path, "header", format!("{points} points of {record_len} bytes overflow any file size")));
    }
    if format_byte & 0xC0 != 0 {
        // LAZ: the LASzip VLR must describe at least one item (the decoder assumes so).
        let mut at = u16_at(&head, 94);
        for _ in 0..u32_at(&head, 100) {
            let mut vlr = [0u8; 54];
            if file.seek(SeekFrom::Start(at)).is_err() || file.read_exact(&mut vlr).is_err() {
                break;
            }
            let length = u16_at(&vlr, 20);
            if &vlr[2..16] == b"laszip encoded" && u16_at(&vlr, 18) == 22204 {
                let mut data = vec![0u8; length as usize];
                let items = match file.read_exact(&mut data) {
                    Ok(()) if data.len() >= 34 => u16_at(&data, 32),
                    _ => 0,
                };
                if items == 0 || data.len() < 34 + 6 * items as usize {
                    return Err(malformed(path, format!("LASzip VLR (byte {at})"), "describes no point items"));
                }
            }
            at += 54 + length;
        }
        // LAZ: the chunk table (offset at the start of the point data, or in the last 8 bytes)
        // announces its number of chunks, which the decoder reserves up front.
        let read_i64 = |file: &mut std::fs::File, at: SeekFrom| -> Option<i64> {
            let mut word = [0u8; 8];
            file.seek(at).ok()?;
            file.read_exact(&mut word).ok()?;
            Some(i64::from_le_bytes(word))
        };
        let data_start = offset_to_point_data as i64;
        let mut table = read_i64(file, SeekFrom::Start(offset_to_point_data));
        if table.is_some_and(|t| t <= data_start) && file_len >= 8 {
            table = read_i64(file, SeekFrom::End(-8));
        }
        if let Some(table) = table.filter(|&t| t > data_start) {
            let mut counts = [0u8; 8];
            if file.seek(SeekFrom::Start(table as u64)).is_ok() && file.read_exact(&mut counts).is_ok() {
                let chunks = u32_at(&counts, 4);
                if chunks > file_len {
                    return Err(malformed(
                        path,
                        format!("LAZ chunk table (byte {table})"),
                        format!("claims {chunks} chunks in a file of {file_len} bytes"),
                    ));
                }
            }
        }
    }
    Ok(RawLayout { file_len, offset_to_point_data, record_len })
}

/// Reads a LAS or LAZ file (compression is detected from the header, not the extension).
///
/// # Errors
/// [`IoError::Os`] when the file cannot be opened; [`IoError::Malformed`] for an empty file,
/// an invalid header, a body shorter than the header's point count (naming the first missing
/// point and its byte offset), corrupt compressed data (naming the chunk's first point), or a
/// point whose coordinates come out NaN or infinite from the header's scale and offset.
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let mut file = std::fs::File::open(path).map_err(|e| IoError::os(path, e))?;
    let layout = precheck(path, &mut file)?;
    file.seek(SeekFrom::Start(0)).map_err(|e| IoError::os(path, e))?;
    // The prechecks keep every allocation bounded; a panic inside the third-party decoder on
    // some other corruption is still turned into an error rather than escaping.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode(path, file, &layout)))
        .unwrap_or_else(|_| Err(malformed(path, "point data", "corrupt data (the LAS/LAZ decoder gave up on it)")))
}

fn decode(path: &Path, file: std::fs::File, layout: &RawLayout) -> Result<Dataset, IoError> {
    let len = layout.file_len;
    let mut reader = las::Reader::new(std::io::BufReader::new(file)).map_err(|e| malformed(path, "header", e))?;
    let header = reader.header().clone();
    let total = header.number_of_points();
    let format = *header.point_format();
    if !format.is_compressed {
        let offset = layout.offset_to_point_data;
        let record = layout.record_len.max(u64::from(format.len())).max(1);
        let room = len.saturating_sub(offset) / record;
        if room < total {
            return Err(malformed(
                path,
                format!("point {room} (byte {})", offset + room * record),
                format!(
                    "truncated: the header says {total} points of {record} bytes from byte {offset}, \
                     but the file ({len} bytes) holds only {room}"
                ),
            ));
        }
    }
    let transforms = *header.transforms();
    let decoders = [Decoder::new(transforms.x), Decoder::new(transforms.y), Decoder::new(transforms.z)];
    // Reserve no more than the file could hold even at LASzip's best compression of a few bytes
    // per point; the vectors grow as decoded points arrive.
    let capacity = total.min(len / 2) as usize;
    let mut positions = Vec::with_capacity(capacity.min(1 << 24));
    let mut colors16: Vec<[u16; 3]> = Vec::new();
    let mut done = 0u64;
    // The decoder allocates a chunk's records before it reads them: keep that below
    // CHUNK_BYTES whatever record length the header claims (up to 65,535 bytes).
    let record = layout.record_len.max(u64::from(format.len())).max(1);
    let per_chunk = CHUNK.min((CHUNK_BYTES / record).max(1));
    while done < total {
        let want = per_chunk.min(total - done);
        let chunk = reader.read_points(want).map_err(|e| {
            malformed(path, format!("points {done}..{} (chunk starting at point {done})", done + want), e)
        })?;
        if chunk.is_empty() {
            return Err(malformed(
                path,
                format!("point {done}"),
                format!("the data ends after {done} points but the header says {total}"),
            ));
        }
        for ((x, y), z) in chunk.x_raw().zip(chunk.y_raw()).zip(chunk.z_raw()) {
            let p = Point3::new(decoders[0].decode(x), decoders[1].decode(y), decoders[2].decode(z));
            if !p.is_finite() {
                // A scale or offset of the header that is NaN, infinite or so large that
                // offset + scale * integer overflows.
                let index = positions.len();
                return Err(super::non_finite_vertex(path, format!("point {index}"), index, p));
            }
            positions.push(p);
        }
        if let Some(rgb) = chunk.rgb() {
            colors16.extend(rgb.map(|(r, g, b)| [r, g, b]));
        }
        done += chunk.len() as u64;
    }
    let colors = format.has_color.then(|| {
        let max = colors16.iter().flatten().copied().max().unwrap_or(0);
        let shift = if max <= 255 { 0 } else { 8 };
        colors16.iter().map(|c| c.map(|v| (v >> shift) as u8)).collect()
    });
    let cloud = PointCloud { positions, normals: None, colors };
    let quantization = Some(Quantization {
        scale: [transforms.x.scale, transforms.y.scale, transforms.z.scale],
        offset: [transforms.x.offset, transforms.y.offset, transforms.z.offset],
    });
    Ok(Dataset { cloud, quantization, ..Dataset::default() })
}

/// The quantization pointweave chooses for `points` (see the module documentation), or a
/// message naming the axis whose extent is too large.
pub fn choose_quantization(points: &[Point3]) -> Result<Quantization, String> {
    let mut scale = [0.001; 3];
    let mut offset = [0.0; 3];
    for axis in 0..3 {
        let (lo, hi) = points
            .iter()
            .map(|p| p[axis])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if points.is_empty() {
            continue;
        }
        offset[axis] = lo.floor();
        let extent = hi - offset[axis];
        let fits = |k: i32| extent * 10f64.powi(k) <= f64::from(i32::MAX) - 1.0;
        if !fits(3) {
            return Err(format!(
                "the {} extent {extent} is too large for LAS integers at scale 0.001 (at most {})",
                ["x", "y", "z"][axis],
                (f64::from(i32::MAX) - 1.0) / 1000.0
            ));
        }
        let k = (3..=9).rev().find(|&k| fits(k)).unwrap_or(3);
        scale[axis] = 10f64.powi(-k);
    }
    Ok(Quantization { scale, offset })
}

/// Writes a LAS file, or a LASzip-compressed one when the extension is `.laz`, atomically.
///
/// # Errors
/// [`IoError::Unsupported`] for normals, texture coordinates, topology, attribute arrays of the
/// wrong length, non-finite positions, or coordinates that do not fit the `i32` range of the
/// quantization; [`IoError::Os`] when writing fails.
pub fn write(path: &Path, data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    let unsupported = |message: String| IoError::Unsupported { path: path.to_path_buf(), message };
    check_point_only(path, data, "LAS")?;
    let cloud = &data.cloud;
    if cloud.normals.is_some() {
        return Err(unsupported("LAS point formats have no normals; remove them before writing LAS/LAZ".into()));
    }
    let compressed = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("laz"));
    let q = match data.quantization {
        Some(q) => q,
        None => choose_quantization(&cloud.positions).map_err(unsupported)?,
    };
    for axis in 0..3 {
        if !(q.scale[axis].is_finite() && q.scale[axis] > 0.0 && q.offset[axis].is_finite()) {
            return Err(unsupported(format!("invalid quantization on axis {axis}: {q:?}")));
        }
    }
    for (i, p) in cloud.positions.iter().enumerate() {
        for axis in 0..3 {
            let n = ((p[axis] - q.offset[axis]) / q.scale[axis]).round();
            if !(f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&n) {
                return Err(unsupported(format!(
                    "point {i}: {} = {} does not fit a LAS i32 with scale {} and offset {}",
                    ["x", "y", "z"][axis],
                    p[axis],
                    q.scale[axis],
                    q.offset[axis]
                )));
            }
        }
    }
    let mut builder = Builder::from((1, 2));
    builder.generating_software = "pointweave".into();
    let mut point_format =
        PointFormat::new(if cloud.colors.is_some() { 2 } else { 0 }).map_err(|e| unsupported(e.to_string()))?;
    point_format.is_compressed = compressed;
    builder.point_format = point_format;
    let t = |a: usize| Transform { scale: q.scale[a], offset: q.offset[a] };
    builder.transforms = Vector { x: t(0), y: t(1), z: t(2) };
    let header = builder.into_header().map_err(|e| unsupported(e.to_string()))?;
    // The `las` writer needs an owned, seekable stream: encode in memory (writes to memory
    // cannot fail, so its close-on-drop never panics), then copy atomically.
    let encode = || -> Result<Vec<u8>, las::Error> {
        let mut writer = las::Writer::new(Cursor::new(Vec::new()), header)?;
        for (i, p) in cloud.positions.iter().enumerate() {
            let color = cloud.colors.as_ref().map(|c| {
                let [r, g, b] = c[i].map(|v| u16::from(v) * 257);
                Color::new(r, g, b)
            });
            writer.write_point(Point { x: p.x, y: p.y, z: p.z, color, ..Point::default() })?;
        }
        Ok(writer.into_inner()?.into_inner())
    };
    let bytes = encode().map_err(|e| unsupported(format!("LAS encoder: {e}")))?;
    write_atomic(path, |w| w.write_all(&bytes).map_err(os_err(path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoder_is_the_correctly_rounded_decimal() {
        let d = Decoder::new(Transform { scale: 0.001, offset: 500000.0 });
        assert!(d.exact.is_some());
        for n in [0, 1, 123, 999_999, 123_456_789, -5] {
            let expected = (500_000_000.0 + f64::from(n)) / 1000.0;
            assert_eq!(d.decode(n).to_bits(), expected.to_bits());
        }
        let odd = Decoder::new(Transform { scale: 0.3, offset: 0.0 });
        assert!(odd.exact.is_none());
        assert_eq!(odd.decode(10), 0.3 * 10.0);
    }

    #[test]
    fn chosen_quantization_is_as_fine_as_the_extent_allows() {
        let q = choose_quantization(&[Point3::new(500_000.2, 0.5, -3.7), Point3::new(500_900.0, 0.75, 100.0)]).unwrap();
        assert_eq!(q.offset, [500_000.0, 0.0, -4.0]);
        assert_eq!(q.scale, [1e-6, 1e-9, 1e-7]);
        assert!(choose_quantization(&[Point3::ZERO, Point3::new(3e6, 0.0, 0.0)]).is_err());
    }
}
