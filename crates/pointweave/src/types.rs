//! Plain geometric data shared by every stage (thesis §2.1–2.2).
//!
//! One small-vector type is used everywhere: [`Point3`] = [`glam::DVec3`] (`f64`, `#[repr(C)]`, so a
//! `&[Point3]` can be viewed as `&[[f64; 3]]` with [`bytemuck`]). Topology is stored with `u32`
//! indices.

use serde::{Deserialize, Serialize};

/// A point in 3D space (`f64` coordinates).
pub type Point3 = glam::DVec3;
/// A direction or displacement in 3D space.
pub type Vector3 = glam::DVec3;

/// A point cloud: positions with optional per-point normals and colours.
///
/// Invariant (checked by [`PointCloud::validate`]): every present attribute array has the same
/// length as `positions`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// Point positions.
    pub positions: Vec<Point3>,
    /// Optional per-point normals (not necessarily unit length when read from a file).
    pub normals: Option<Vec<Vector3>>,
    /// Optional per-point colours, 8 bits per channel.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// An attribute array whose length disagrees with the number of positions.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("point cloud attribute `{attribute}` has {found} entries but there are {expected} points")]
pub struct AttributeLengthError {
    /// Name of the attribute (`"normals"`, `"colors"` or, for a dataset, `"texcoords"`).
    pub attribute: &'static str,
    /// Number of points.
    pub expected: usize,
    /// Number of entries of the attribute.
    pub found: usize,
}

impl PointCloud {
    /// A cloud with positions only.
    pub fn from_positions(positions: Vec<Point3>) -> Self {
        Self { positions, normals: None, colors: None }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks that every attribute has one entry per point.
    ///
    /// # Errors
    /// [`AttributeLengthError`] naming the first attribute of the wrong length.
    pub fn validate(&self) -> Result<(), AttributeLengthError> {
        let n = self.positions.len();
        if let Some(nm) = &self.normals {
            if nm.len() != n {
                return Err(AttributeLengthError { attribute: "normals", expected: n, found: nm.len() });
            }
        }
        if let Some(c) = &self.colors {
            if c.len() != n {
                return Err(AttributeLengthError { attribute: "colors", expected: n, found: c.len() });
            }
        }
        Ok(())
    }

    /// Index of the first point with a NaN or infinite coordinate, if any.
    pub fn first_non_finite(&self) -> Option<usize> {
        first_non_finite(&self.positions)
    }
}

/// Index of the first point with a NaN or infinite coordinate, if any.
pub fn first_non_finite(points: &[Point3]) -> Option<usize> {
    points.iter().position(|p| !p.is_finite())
}

/// A triangle mesh: vertex positions and triangles as vertex-index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3>,
    /// Triangles, each three indices into `vertices`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// A polygonal curve through indexed points.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Polyline {
    /// Vertex indices in order along the curve. A closed polyline does not repeat its first index.
    pub indices: Vec<u32>,
    /// Whether the last vertex joins the first.
    pub closed: bool,
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Point3,
    /// Largest corner.
    pub max: Point3,
}

impl Aabb {
    /// The bounding box of `points`, or `None` when there are no points.
    /// Non-finite coordinates are ignored.
    pub fn from_points(points: &[Point3]) -> Option<Self> {
        let mut it = points.iter().filter(|p| p.is_finite());
        let first = *it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        Some(Self { min, max })
    }

    /// Extent along each axis.
    pub fn size(&self) -> Vector3 {
        self.max - self.min
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        self.size().length()
    }

    /// Centre of the box.
    pub fn center(&self) -> Point3 {
        (self.min + self.max) * 0.5
    }
}

/// Views a slice of points as plain `[f64; 3]` arrays (no copy).
pub fn as_arrays(points: &[Point3]) -> &[[f64; 3]] {
    bytemuck::cast_slice(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aabb_of_points_ignores_non_finite() {
        let pts = [Point3::new(1.0, 2.0, 3.0), Point3::new(f64::NAN, 0.0, 0.0), Point3::new(-1.0, 5.0, 0.0)];
        let b = Aabb::from_points(&pts).unwrap();
        assert_eq!(b.min, Point3::new(-1.0, 2.0, 0.0));
        assert_eq!(b.max, Point3::new(1.0, 5.0, 3.0));
        assert!(Aabb::from_points(&[]).is_none());
    }

    #[test]
    fn validate_catches_attribute_length() {
        let mut c = PointCloud::from_positions(vec![Point3::ZERO; 3]);
        assert!(c.validate().is_ok());
        c.normals = Some(vec![Vector3::Z; 2]);
        assert_eq!(c.validate().unwrap_err().attribute, "normals");
        assert_eq!(c.first_non_finite(), None);
    }

    #[test]
    fn arrays_view_is_layout_compatible() {
        let pts = [Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)];
        assert_eq!(as_arrays(&pts), &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    }
}
