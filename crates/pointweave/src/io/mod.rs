//! Reading and writing point clouds, meshes and polylines.
//!
//! Formats are chosen from the file extension ([`Format::from_path`]); an unknown extension is an
//! error that lists the known ones. Every reader returns a [`Dataset`]; every writer writes
//! atomically through [`atomic::write_atomic`] (a temporary file in the same directory, renamed over
//! the target only when everything was written), so a failed write never leaves a half-written
//! file behind.
//!
//! Readers never trust counts in headers: memory is reserved only up to what the remaining file
//! size can actually hold, so a header claiming 10^12 vertices fails with a clear error instead of
//! an allocation failure. Every error names the file, the element and the position (line, or
//! element index and byte offset for binary data) where reading went wrong.

pub mod atomic;
#[cfg(feature = "las")]
pub mod las;
pub mod obj;
pub mod off;
pub mod par_text;
pub mod pcd;
pub mod ply;
pub mod signal;
pub mod stl;
pub mod xyz;

use std::path::{Path, PathBuf};

use crate::types::{PointCloud, Polyline};

/// A file format known to pointweave.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Stanford PLY (ascii, binary little or big endian).
    Ply,
    /// Wavefront OBJ.
    Obj,
    /// Object File Format.
    Off,
    /// STL triangle soup (ascii or binary); vertices are welded on reading.
    Stl,
    /// Plain text, one point per line (`x y z` or `x y z nx ny nz`).
    Xyz,
    /// Point Cloud Library PCD (ascii or binary).
    Pcd,
    /// ASPRS LAS.
    Las,
    /// LASzip-compressed LAS.
    Laz,
}

impl Format {
    /// Every known format with its extensions (lower case, without the dot).
    pub const EXTENSIONS: &'static [(&'static str, Format)] = &[
        ("ply", Format::Ply),
        ("obj", Format::Obj),
        ("off", Format::Off),
        ("stl", Format::Stl),
        ("xyz", Format::Xyz),
        ("txt", Format::Xyz),
        ("csv", Format::Xyz),
        ("pts", Format::Xyz),
        // CGAL's points with normals: `x y z nx ny nz` lines, the XYZ layout.
        ("pwn", Format::Xyz),
        ("pcd", Format::Pcd),
        ("las", Format::Las),
        ("laz", Format::Laz),
    ];

    /// The format named by the extension of `path` (case-insensitive).
    ///
    /// # Errors
    /// [`IoError::UnknownFormat`] when the extension is missing or not one of
    /// [`Format::EXTENSIONS`].
    pub fn from_path(path: &Path) -> Result<Format, IoError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
        Self::EXTENSIONS
            .iter()
            .find(|(e, _)| *e == ext)
            .map(|(_, f)| *f)
            .ok_or_else(|| IoError::UnknownFormat { path: path.to_path_buf(), extension: ext })
    }
}

/// What a file holds: points with their attributes, and any topology.
///
/// Indices in `triangles`, `edges` and `polylines` refer to `cloud.positions`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    /// Positions with optional normals and colours.
    pub cloud: PointCloud,
    /// Triangles (polygons are fan-triangulated on reading).
    pub triangles: Vec<[u32; 3]>,
    /// Single edges (PLY `edge` element).
    pub edges: Vec<[u32; 2]>,
    /// Polylines (OBJ `l` lines); closed ones do not repeat their first index.
    pub polylines: Vec<Polyline>,
    /// Optional per-vertex texture coordinates (OBJ `vt`).
    pub texcoords: Option<Vec<[f64; 2]>>,
    /// The scale and offset the coordinates were stored with (LAS/LAZ), reused on writing so that
    /// a read–write round trip keeps every coordinate exact.
    pub quantization: Option<Quantization>,
}

impl Dataset {
    /// A dataset holding only a point cloud.
    pub fn from_cloud(cloud: PointCloud) -> Self {
        Self { cloud, ..Self::default() }
    }

    /// Checks what every reader promises of its result: attributes with one entry per point
    /// (normals, colours, texture coordinates), finite positions, triangle, edge and polyline
    /// indices below the number of points, and polylines of at least two points.
    ///
    /// # Errors
    /// The first problem found, as a [`DatasetError`] naming the point or element.
    pub fn validate(&self) -> Result<(), DatasetError> {
        self.cloud.validate()?;
        let n = self.cloud.len();
        if let Some(t) = &self.texcoords {
            if t.len() != n {
                return Err(
                    crate::types::AttributeLengthError { attribute: "texcoords", expected: n, found: t.len() }.into()
                );
            }
        }
        if let Some(point) = self.cloud.first_non_finite() {
            return Err(DatasetError::NonFinite { point });
        }
        let check = |what: &'static str, item: usize, indices: &[u32]| match indices.iter().find(|&&i| i as usize >= n)
        {
            Some(&index) => Err(DatasetError::IndexOutOfRange { what, item, index, points: n }),
            None => Ok(()),
        };
        for (item, t) in self.triangles.iter().enumerate() {
            check("triangle", item, t)?;
        }
        for (item, e) in self.edges.iter().enumerate() {
            check("edge", item, e)?;
        }
        for (item, l) in self.polylines.iter().enumerate() {
            check("polyline", item, &l.indices)?;
            if l.indices.len() < 2 {
                return Err(DatasetError::ShortPolyline { item, points: l.indices.len() });
            }
        }
        Ok(())
    }
}

/// What [`Dataset::validate`] found wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DatasetError {
    /// An attribute with the wrong number of entries.
    #[error(transparent)]
    AttributeLength(#[from] crate::types::AttributeLengthError),
    /// A point with a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: usize,
    },
    /// An element that refers to a point past the end.
    #[error("{what} {item} refers to point {index}, but there are {points} points")]
    IndexOutOfRange {
        /// `"triangle"`, `"edge"` or `"polyline"`.
        what: &'static str,
        /// The element's position in its list.
        item: usize,
        /// The offending index.
        index: u32,
        /// Number of points.
        points: usize,
    },
    /// A polyline with fewer than two points.
    #[error("polyline {item} has {points} point(s); at least 2 are needed")]
    ShortPolyline {
        /// The polyline's position in the list.
        item: usize,
        /// Its number of points.
        points: usize,
    },
}

/// Integer storage of coordinates: `coordinate = offset + scale * integer`, per axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Quantization {
    /// Scale per axis.
    pub scale: [f64; 3],
    /// Offset per axis.
    pub offset: [f64; 3],
}

/// Options for writing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Write text where the format has both (PLY, PCD). Default: binary.
    pub ascii: bool,
}

/// Why reading or writing failed. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system reported an error.
    #[error("{}: {source}", path.display())]
    Os {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The extension names no known format.
    #[error(
        "{}: {} (known: ply, obj, off, stl, xyz/txt/csv/pts/pwn, pcd, las, laz)",
        path.display(),
        if extension.is_empty() { "no file extension to tell the format".to_string() } else { format!("unknown file format `.{extension}`") }
    )]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extension found (lower case, possibly empty).
        extension: String,
    },
    /// The file content is not valid for its format.
    #[error("{}: {location}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where it went wrong, e.g. `line 12`, `vertex 1234 (byte 56789)`, `header`.
        location: String,
        /// What is wrong, e.g. `expected 3 coordinates, found 2`.
        message: String,
    },
    /// The data cannot be stored in this format (e.g. triangles in an XYZ file).
    #[error("{}: {message}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What cannot be stored.
        message: String,
    },
}

impl IoError {
    /// A [`IoError::Malformed`] error.
    pub fn malformed(path: &Path, location: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Malformed { path: path.to_path_buf(), location: location.into(), message: message.into() }
    }

    /// An [`IoError::Os`] error.
    pub fn os(path: &Path, source: std::io::Error) -> Self {
        IoError::Os { path: path.to_path_buf(), source }
    }
}

/// Reads `path` in the format named by its extension.
///
/// # Errors
/// [`IoError::UnknownFormat`] for an unknown extension, [`IoError::Os`] when the file cannot be
/// read, [`IoError::Malformed`] naming the element and position of the first problem.
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    match Format::from_path(path)? {
        Format::Ply => ply::read(path),
        Format::Obj => obj::read(path),
        Format::Off => off::read(path),
        Format::Stl => stl::read(path),
        Format::Xyz => xyz::read(path),
        Format::Pcd => pcd::read(path),
        Format::Las | Format::Laz => read_las(path),
    }
}

/// Writes `data` to `path` atomically, in the format named by its extension.
///
/// # Errors
/// [`IoError::UnknownFormat`], [`IoError::Unsupported`] when the format cannot hold the data
/// (e.g. triangles in XYZ), or [`IoError::Os`].
pub fn write(path: &Path, data: &Dataset, options: &WriteOptions) -> Result<(), IoError> {
    match Format::from_path(path)? {
        Format::Ply => ply::write(path, data, options),
        Format::Obj => obj::write(path, data, options),
        Format::Off => off::write(path, data, options),
        Format::Stl => stl::write(path, data, options),
        Format::Xyz => xyz::write(path, data, options),
        Format::Pcd => pcd::write(path, data, options),
        Format::Las | Format::Laz => write_las(path, data, options),
    }
}

#[cfg(feature = "las")]
fn read_las(path: &Path) -> Result<Dataset, IoError> {
    las::read(path)
}

#[cfg(feature = "las")]
fn write_las(path: &Path, data: &Dataset, options: &WriteOptions) -> Result<(), IoError> {
    las::write(path, data, options)
}

#[cfg(not(feature = "las"))]
fn read_las(path: &Path) -> Result<Dataset, IoError> {
    Err(IoError::Unsupported {
        path: path.to_path_buf(),
        message: "LAS/LAZ support was not compiled in (feature `las`)".into(),
    })
}

#[cfg(not(feature = "las"))]
fn write_las(path: &Path, _data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    read_las(path).map(|_| ())
}

/// The `Malformed` error of a reader that met a vertex with a NaN or infinite coordinate
/// (shared by the OFF and PLY readers so the message is the same): `location` is the reader's
/// own (line or byte), `index` the vertex.
pub(crate) fn non_finite_vertex(
    path: &Path,
    location: String,
    index: impl std::fmt::Display,
    p: crate::types::Point3,
) -> IoError {
    IoError::malformed(
        path,
        location,
        format!("vertex {index} has a non-finite coordinate ({}, {}, {})", p.x, p.y, p.z),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Point3;

    #[test]
    fn formats_come_from_the_extension_and_a_missing_one_is_named() {
        assert_eq!(Format::from_path(Path::new("a/oni.PWN")).unwrap(), Format::Xyz);
        assert_eq!(Format::from_path(Path::new("scan.laz")).unwrap(), Format::Laz);
        let none = Format::from_path(Path::new("data/SOURCE")).unwrap_err().to_string();
        assert!(none.starts_with("data/SOURCE: no file extension to tell the format (known: ply"), "{none}");
        let odd = Format::from_path(Path::new("x.inr")).unwrap_err().to_string();
        assert!(odd.contains("unknown file format `.inr`"), "{odd}");
    }

    #[test]
    fn dataset_validate_names_the_first_problem() {
        let mut d = Dataset::from_cloud(PointCloud::from_positions(vec![Point3::ZERO, Point3::X, Point3::Y]));
        d.triangles.push([0, 1, 2]);
        d.edges.push([0, 2]);
        d.polylines.push(Polyline { indices: vec![0, 1], closed: false });
        assert_eq!(d.validate(), Ok(()));
        let mut bad = d.clone();
        bad.triangles.push([0, 1, 3]);
        assert_eq!(
            bad.validate(),
            Err(DatasetError::IndexOutOfRange { what: "triangle", item: 1, index: 3, points: 3 })
        );
        let mut bad = d.clone();
        bad.edges[0] = [7, 0];
        assert_eq!(bad.validate(), Err(DatasetError::IndexOutOfRange { what: "edge", item: 0, index: 7, points: 3 }));
        let mut bad = d.clone();
        bad.polylines.push(Polyline { indices: vec![2], closed: true });
        assert_eq!(bad.validate(), Err(DatasetError::ShortPolyline { item: 1, points: 1 }));
        let mut bad = d.clone();
        bad.cloud.positions[1].z = f64::NAN;
        assert_eq!(bad.validate(), Err(DatasetError::NonFinite { point: 1 }));
        let mut bad = d.clone();
        bad.texcoords = Some(vec![[0.0, 0.0]]);
        assert!(matches!(bad.validate(), Err(DatasetError::AttributeLength(e)) if e.attribute == "texcoords"));
        let mut bad = d;
        bad.cloud.normals = Some(vec![]);
        assert!(matches!(bad.validate(), Err(DatasetError::AttributeLength(e)) if e.attribute == "normals"));
    }
}
