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
            && m >= 1.0
            && m <= 1e15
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

/// Reads the offset to the point data (bytes 96..100) and the record length (bytes 105..107)
/// straight from the public header block.
fn raw_layout(path: &Path) -> Result<(u64, u64, u64), IoError> {
    let mut file = std::fs::File::open(path).map_err(|e| IoError::os(path, e))?;
    let len = file.metadata().map_err(|e| IoError::os(path, e))?.len();
    let mut head = [0u8; 107];
    file.seek(SeekFrom::Start(0)).map_err(|e| IoError::os(path, e))?;
    file.read_exact(&mut head).map_err(|_| malformed(path, "header", "truncated public header block"))?;
    let offset = u32::from_le_bytes([head[96], head[97], head[98], head[99]]);
    let record = u16::from_le_bytes([head[105], head[106]]);
    Ok((len, u64::from(offset), u64::from(record)))
}

/// Reads a LAS or LAZ file (compression is detected from the header, not the extension).
///
/// # Errors
/// [`IoError::Os`] when the file cannot be opened; [`IoError::Malformed`] for an empty file,
/// an invalid header, a body shorter than the header's point count (naming the first missing
/// point and its byte offset), or corrupt compressed data (naming the chunk's first point).
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let file = std::fs::File::open(path).map_err(|e| IoError::os(path, e))?;
    let len = file.metadata().map_err(|e| IoError::os(path, e))?.len();
    if len == 0 {
        return Err(malformed(path, "file", "empty file (no LAS header)"));
    }
    let mut reader = las::Reader::new(std::io::BufReader::new(file)).map_err(|e| malformed(path, "header", e))?;
    let header = reader.header().clone();
    let total = header.number_of_points();
    let format = *header.point_format();
    if !format.is_compressed {
        let (len, offset, record) = raw_layout(path)?;
        let record = record.max(u64::from(format.len())).max(1);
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
    while done < total {
        let want = CHUNK.min(total - done);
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
            positions.push(Point3::new(decoders[0].decode(x), decoders[1].decode(y), decoders[2].decode(z)));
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
