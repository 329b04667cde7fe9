//! Spatial indices: nearest-neighbour and ball queries (thesis §2.5–2.6).
//!
//! Every index implements [`SpatialIndex`]; [`BruteForce`] is the oracle the others are tested
//! against. Query semantics, identical for every implementation (so results can be compared
//! exactly):
//!
//! * results are sorted by `(distance_squared, index)` ascending: ties in distance are broken by
//!   the smaller point index, so the result set is unique even with duplicate points;
//! * distances are compared as squared Euclidean distances computed as `(p - q).length_squared()`
//!   in `f64`, the same expression in every implementation;
//! * a query may exclude one index (the query point itself); other points at distance zero
//!   (duplicates) are returned like any other.
//!
//! Indices: [`KdTree`] (median-split kd-tree with leaf buckets; the default and the fastest),
//! [`Octree`] (the thesis's octree with granularity `n_g` and adaptive-radius kNN) and
//! [`BruteForce`] (the oracle). Also here: [`HashGrid`], the thesis's boolean voxel hash grid
//! (§2.4), and [`morton`] codes for a locality-preserving query order.

pub mod brute_force;
pub mod hash_grid;
pub mod kdtree;
pub mod morton;
pub mod octree;

pub use brute_force::BruteForce;
pub use hash_grid::{Connectivity, HashGrid, HashGridError, VoxelKey};
pub use kdtree::KdTree;
pub use octree::{Octree, OctreeParams};

use crate::types::Point3;

/// One neighbour found by a query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Index of the neighbour in the indexed point set.
    pub index: u32,
    /// Squared Euclidean distance from the query point.
    pub distance_squared: f64,
}

impl Neighbour {
    /// The total order used to sort and truncate results: distance, then index.
    #[inline]
    pub fn cmp_key(&self, other: &Self) -> std::cmp::Ordering {
        self.distance_squared.total_cmp(&other.distance_squared).then(self.index.cmp(&other.index))
    }
}

/// Why an index could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpatialError {
    /// A point has a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// Index of the offending point.
        point: usize,
    },
    /// More points than `u32` indices can address.
    #[error("{points} points exceed the supported maximum of {max}")]
    TooManyPoints {
        /// Number of points given.
        points: usize,
        /// Largest supported number of points.
        max: usize,
    },
}

/// Checks the common preconditions of every index: finite coordinates, at most `u32::MAX` points.
///
/// # Errors
/// [`SpatialError::NonFinite`] naming the first bad point, or [`SpatialError::TooManyPoints`].
pub fn check_points(points: &[Point3]) -> Result<(), SpatialError> {
    if points.len() > u32::MAX as usize {
        return Err(SpatialError::TooManyPoints { points: points.len(), max: u32::MAX as usize });
    }
    match crate::types::first_non_finite(points) {
        Some(point) => Err(SpatialError::NonFinite { point }),
        None => Ok(()),
    }
}

/// A spatial index over a fixed point set.
pub trait SpatialIndex: Sync {
    /// The indexed points, in their original order.
    fn points(&self) -> &[Point3];

    /// The `k` nearest points to `query` within distance `max_distance` (inclusive; pass
    /// `f64::INFINITY` for none), skipping the point with index `exclude`. Clears `out`, then fills
    /// it sorted by [`Neighbour::cmp_key`].
    fn knn(&self, query: Point3, k: usize, max_distance: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>);

    /// All points within distance `radius` (inclusive) of `query`, skipping `exclude`. Clears `out`,
    /// then fills it sorted by [`Neighbour::cmp_key`].
    fn ball(&self, query: Point3, radius: f64, exclude: Option<u32>, out: &mut Vec<Neighbour>);

    /// Number of indexed points.
    fn len(&self) -> usize {
        self.points().len()
    }

    /// Whether the index holds no points.
    fn is_empty(&self) -> bool {
        self.points().is_empty()
    }
}
