//! The boolean spatial hash grid of the thesis (§2.4): only non-empty voxels are stored.
//!
//! A point `p` lies in the voxel with key `(i, j, k) = floor((p - origin) / h)` per axis, for a
//! grid `origin` (usually the minimum corner of the data) and cell size `h`. Keys have 21 bits
//! per axis (0 ..= 2,097,151) and are packed into one `u64` ([`VoxelKey::pack`]: i in bits 0–20,
//! j in 21–41, k in 42–62) and kept in an `FxHashSet`. A point whose cell would fall outside
//! that range (below the origin, or more than 2²¹ cells away from it) is an error naming the
//! point and the axis, never a silent wrap-around.

use rustc_hash::FxHashSet;

use crate::types::{Aabb, Point3};

/// Number of cells per axis, `2^21`.
pub const CELLS_PER_AXIS: u32 = 1 << 21;
const MASK: u64 = (1 << 21) - 1;

/// The integer coordinates `(i, j, k)` of a voxel, each below [`CELLS_PER_AXIS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VoxelKey {
    /// Cell index along x.
    pub i: u32,
    /// Cell index along y.
    pub j: u32,
    /// Cell index along z.
    pub k: u32,
}

/// Which voxels count as neighbours of a voxel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Connectivity {
    /// The 6 voxels sharing a face.
    Face6,
    /// The 18 voxels sharing a face or an edge.
    Edge18,
    /// The 26 voxels sharing a face, an edge or a corner.
    #[default]
    Vertex26,
}

impl Connectivity {
    /// Whether the offset `(di, dj, dk)` (each in −1..=1, not all zero) is a neighbour.
    fn admits(self, di: i32, dj: i32, dk: i32) -> bool {
        let nonzero = (di != 0) as u32 + (dj != 0) as u32 + (dk != 0) as u32;
        match self {
            Connectivity::Face6 => nonzero == 1,
            Connectivity::Edge18 => nonzero <= 2,
            Connectivity::Vertex26 => true,
        }
    }
}

/// Why a point or key does not fit the grid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum HashGridError {
    /// The cell size is not a positive finite number.
    #[error("cell size {cell_size} must be positive and finite")]
    BadCellSize {
        /// The cell size given.
        cell_size: f64,
    },
    /// The grid origin has a NaN or infinite coordinate.
    #[error("grid origin ({}, {}, {}) is not finite", .origin.x, .origin.y, .origin.z)]
    BadOrigin {
        /// The origin given.
        origin: Point3,
    },
    /// A point's cell along some axis lies outside `0 .. 2^21`.
    #[error(
        "point {} at ({}, {}, {}) falls in cell {cell} along axis {axis}, outside 0..{}",
        .point.map_or("(unindexed)".to_string(), |p| p.to_string()), .position.x, .position.y, .position.z, CELLS_PER_AXIS
    )]
    PointOutOfRange {
        /// Index of the point, when it came from a slice.
        point: Option<usize>,
        /// The point's coordinates.
        position: Point3,
        /// The axis (`'x'`, `'y'` or `'z'`) whose cell is out of range.
        axis: char,
        /// The cell coordinate it would have (`floor((p - origin) / h)`, NaN for a non-finite
        /// coordinate).
        cell: f64,
    },
    /// A key coordinate is at least `2^21`.
    #[error("voxel key ({i}, {j}, {k}) has a coordinate outside 0..{}", CELLS_PER_AXIS)]
    KeyOutOfRange {
        /// Cell index along x.
        i: u32,
        /// Cell index along y.
        j: u32,
        /// Cell index along z.
        k: u32,
    },
}

impl VoxelKey {
    /// The key `(i, j, k)`.
    ///
    /// # Errors
    /// [`HashGridError::KeyOutOfRange`] when a coordinate is at least [`CELLS_PER_AXIS`].
    pub fn new(i: u32, j: u32, k: u32) -> Result<Self, HashGridError> {
        if i >= CELLS_PER_AXIS || j >= CELLS_PER_AXIS || k >= CELLS_PER_AXIS {
            return Err(HashGridError::KeyOutOfRange { i, j, k });
        }
        Ok(Self { i, j, k })
    }

    /// Packs the key into a `u64`: `i | j << 21 | k << 42` (coordinates are masked to 21 bits;
    /// keys made by [`VoxelKey::new`] already fit).
    ///
    /// ```
    /// use pointweave::spatial::VoxelKey;
    /// let key = VoxelKey::new(1, 2, 3).unwrap();
    /// assert_eq!(key.pack(), 1 | 2 << 21 | 3 << 42);
    /// assert_eq!(VoxelKey::unpack(key.pack()), key);
    /// ```
    #[inline]
    pub fn pack(self) -> u64 {
        (u64::from(self.i) & MASK) | (u64::from(self.j) & MASK) << 21 | (u64::from(self.k) & MASK) << 42
    }

    /// The key packed by [`VoxelKey::pack`] (bits above 62 are ignored).
    #[inline]
    pub fn unpack(packed: u64) -> Self {
        Self { i: (packed & MASK) as u32, j: (packed >> 21 & MASK) as u32, k: (packed >> 42 & MASK) as u32 }
    }

    /// The in-range neighbours of this voxel for `connectivity`, in increasing packed order (k,
    /// then j, then i). Neighbours beyond the grid's faces are left out.
    pub fn neighbours(self, connectivity: Connectivity) -> impl Iterator<Item = VoxelKey> {
        (-1i32..=1)
            .flat_map(|dk| (-1i32..=1).flat_map(move |dj| (-1i32..=1).map(move |di| (di, dj, dk))))
            .filter(move |&(di, dj, dk)| (di, dj, dk) != (0, 0, 0) && connectivity.admits(di, dj, dk))
            .filter_map(move |(di, dj, dk)| {
                let shift = |v: u32, d: i32| v.checked_add_signed(d).filter(|&x| x < CELLS_PER_AXIS);
                Some(VoxelKey { i: shift(self.i, di)?, j: shift(self.j, dj)?, k: shift(self.k, dk)? })
            })
    }
}

/// A set of non-empty voxels of a regular grid; see the [module documentation](self).
///
/// ```
/// use pointweave::spatial::{Connectivity, HashGrid};
/// use pointweave::Point3;
///
/// let points = [Point3::ZERO, Point3::new(0.5, 0.0, 0.0), Point3::new(1.5, 0.2, 0.0)];
/// let grid = HashGrid::from_points(&points, 1.0).unwrap();
/// assert_eq!(grid.len(), 2);
/// let key = grid.key_of(Point3::new(0.9, 0.9, 0.9)).unwrap();
/// assert_eq!(grid.occupied_neighbours(key, Connectivity::Face6).len(), 1);
/// ```
#[derive(Clone, Debug)]
pub struct HashGrid {
    origin: Point3,
    cell_size: f64,
    keys: FxHashSet<u64>,
}

impl HashGrid {
    /// An empty grid with corner `origin` and cell size `cell_size` (in coordinate units).
    ///
    /// # Errors
    /// [`HashGridError::BadCellSize`] unless `cell_size` is positive and finite;
    /// [`HashGridError::BadOrigin`] for a non-finite origin.
    pub fn new(origin: Point3, cell_size: f64) -> Result<Self, HashGridError> {
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(HashGridError::BadCellSize { cell_size });
        }
        if !origin.is_finite() {
            return Err(HashGridError::BadOrigin { origin });
        }
        Ok(Self { origin, cell_size, keys: FxHashSet::default() })
    }

    /// The grid with origin at the minimum corner of `points` holding the voxel of every point.
    /// An empty slice gives an empty grid with origin zero.
    ///
    /// # Errors
    /// [`HashGridError::BadCellSize`]; [`HashGridError::PointOutOfRange`] naming the first point
    /// (by index) that is non-finite or more than 2²¹ cells from the origin.
    pub fn from_points(points: &[Point3], cell_size: f64) -> Result<Self, HashGridError> {
        if let Some(point) = crate::types::first_non_finite(points) {
            Self::new(Point3::ZERO, cell_size)?;
            let position = points[point];
            let axis = if !position.x.is_finite() {
                'x'
            } else if !position.y.is_finite() {
                'y'
            } else {
                'z'
            };
            return Err(HashGridError::PointOutOfRange { point: Some(point), position, axis, cell: f64::NAN });
        }
        let origin = Aabb::from_points(points).map_or(Point3::ZERO, |b| b.min);
        let mut grid = Self::new(origin, cell_size)?;
        grid.keys.reserve(points.len() / 4);
        for (index, p) in points.iter().enumerate() {
            let key = grid.key_of(*p).map_err(|e| match e {
                HashGridError::PointOutOfRange { position, axis, cell, .. } => {
                    HashGridError::PointOutOfRange { point: Some(index), position, axis, cell }
                }
                other => other,
            })?;
            grid.keys.insert(key.pack());
        }
        Ok(grid)
    }

    /// The grid's minimum corner.
    pub fn origin(&self) -> Point3 {
        self.origin
    }

    /// The cell size `h`.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// The key of the voxel containing `p`: `floor((p - origin) / h)` per axis.
    ///
    /// # Errors
    /// [`HashGridError::PointOutOfRange`] (with `point: None`) when a cell coordinate is negative,
    /// at least 2²¹, or not finite.
    pub fn key_of(&self, p: Point3) -> Result<VoxelKey, HashGridError> {
        let cells = ((p - self.origin) / self.cell_size).floor();
        let mut out = [0u32; 3];
        for (axis, (&c, slot)) in ['x', 'y', 'z'].into_iter().zip(cells.to_array().iter().zip(&mut out)) {
            if !(c >= 0.0 && c < f64::from(CELLS_PER_AXIS)) {
                return Err(HashGridError::PointOutOfRange { point: None, position: p, axis, cell: c });
            }
            *slot = c as u32;
        }
        Ok(VoxelKey { i: out[0], j: out[1], k: out[2] })
    }

    /// The minimum corner of voxel `key` in coordinates.
    pub fn cell_min(&self, key: VoxelKey) -> Point3 {
        self.origin + Point3::new(f64::from(key.i), f64::from(key.j), f64::from(key.k)) * self.cell_size
    }

    /// Marks the voxel of `p` as occupied; returns whether it was new.
    ///
    /// # Errors
    /// As [`HashGrid::key_of`].
    pub fn insert_point(&mut self, p: Point3) -> Result<bool, HashGridError> {
        let key = self.key_of(p)?;
        Ok(self.keys.insert(key.pack()))
    }

    /// Marks voxel `key` as occupied; returns whether it was new.
    ///
    /// # Errors
    /// [`HashGridError::KeyOutOfRange`] for a coordinate of at least 2²¹.
    pub fn insert_key(&mut self, key: VoxelKey) -> Result<bool, HashGridError> {
        let key = VoxelKey::new(key.i, key.j, key.k)?;
        Ok(self.keys.insert(key.pack()))
    }

    /// Unmarks voxel `key`; returns whether it was occupied.
    pub fn remove_key(&mut self, key: VoxelKey) -> bool {
        self.contains(key) && self.keys.remove(&key.pack())
    }

    /// Whether voxel `key` is occupied (always false for an out-of-range key).
    pub fn contains(&self, key: VoxelKey) -> bool {
        key.i < CELLS_PER_AXIS && key.j < CELLS_PER_AXIS && key.k < CELLS_PER_AXIS && self.keys.contains(&key.pack())
    }

    /// Whether the voxel containing `p` is occupied (false for a point outside the grid).
    pub fn contains_point(&self, p: Point3) -> bool {
        self.key_of(p).is_ok_and(|k| self.contains(k))
    }

    /// Number of occupied voxels.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether no voxel is occupied.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The occupied voxels sorted by packed key (k, then j, then i): a deterministic order,
    /// O(m log m).
    pub fn sorted_keys(&self) -> Vec<VoxelKey> {
        let mut packed: Vec<u64> = self.keys.iter().copied().collect();
        packed.sort_unstable();
        packed.into_iter().map(VoxelKey::unpack).collect()
    }

    /// The occupied neighbours of voxel `key` for `connectivity`, in increasing packed order.
    pub fn occupied_neighbours(&self, key: VoxelKey, connectivity: Connectivity) -> Vec<VoxelKey> {
        key.neighbours(connectivity).filter(|n| self.keys.contains(&n.pack())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_unpack_round_trip_at_the_extremes() {
        let m = CELLS_PER_AXIS - 1;
        for (i, j, k) in [(0, 0, 0), (m, 0, 0), (0, m, 0), (0, 0, m), (m, m, m), (12345, 678, 2_000_000)] {
            let key = VoxelKey::new(i, j, k).unwrap();
            assert_eq!(VoxelKey::unpack(key.pack()), key);
        }
        assert_eq!(VoxelKey::new(m, m, m).unwrap().pack(), (1 << 63) - 1);
        assert_eq!(
            VoxelKey::new(0, CELLS_PER_AXIS, 0),
            Err(HashGridError::KeyOutOfRange { i: 0, j: CELLS_PER_AXIS, k: 0 })
        );
    }

    #[test]
    fn neighbour_counts_are_6_18_26_inside_and_fewer_at_the_corner() {
        let key = VoxelKey::new(5, 5, 5).unwrap();
        for (c, n) in [(Connectivity::Face6, 6), (Connectivity::Edge18, 18), (Connectivity::Vertex26, 26)] {
            let v: Vec<_> = key.neighbours(c).collect();
            assert_eq!(v.len(), n);
            assert!(v.windows(2).all(|w| w[0].pack() < w[1].pack()));
        }
        let corner = VoxelKey::new(0, 0, 0).unwrap();
        assert_eq!(corner.neighbours(Connectivity::Face6).count(), 3);
        assert_eq!(corner.neighbours(Connectivity::Edge18).count(), 6);
        assert_eq!(corner.neighbours(Connectivity::Vertex26).count(), 7);
        let far = VoxelKey::new(CELLS_PER_AXIS - 1, 0, 3).unwrap();
        assert_eq!(far.neighbours(Connectivity::Vertex26).count(), 2 * 2 * 3 - 1);
    }

    #[test]
    fn points_out_of_range_are_named() {
        let pts = [Point3::ZERO, Point3::new(0.0, 3.0e6, 0.0)];
        let err = HashGrid::from_points(&pts, 1.0).unwrap_err();
        match err {
            HashGridError::PointOutOfRange { point, axis, cell, .. } => {
                assert_eq!((point, axis, cell), (Some(1), 'y', 3.0e6));
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(err.to_string().contains("point 1"), "{err}");
        let grid = HashGrid::new(Point3::ZERO, 0.5).unwrap();
        assert!(matches!(
            grid.key_of(Point3::new(-0.1, 0.0, 0.0)),
            Err(HashGridError::PointOutOfRange { axis: 'x', .. })
        ));
        assert!(HashGrid::new(Point3::ZERO, 0.0).is_err());
        assert!(HashGrid::from_points(&[Point3::new(0.0, 0.0, f64::NAN)], 1.0).is_err());
    }

    #[test]
    fn insert_contains_and_sorted_keys() {
        let mut grid = HashGrid::new(Point3::splat(-1.0), 0.25).unwrap();
        assert!(grid.insert_point(Point3::new(-1.0, -1.0, -1.0)).unwrap());
        assert!(!grid.insert_point(Point3::new(-0.9, -0.8, -0.76)).unwrap());
        assert!(grid.insert_key(VoxelKey::new(3, 0, 0).unwrap()).unwrap());
        assert!(grid.insert_key(VoxelKey { i: 0, j: 0, k: CELLS_PER_AXIS }).is_err());
        assert!(grid.insert_point(Point3::new(-0.5, 0.0, 1.0)).unwrap());
        assert_eq!(grid.len(), 3);
        assert!(grid.contains(VoxelKey::new(0, 0, 0).unwrap()));
        assert!(grid.contains_point(Point3::new(-0.2, -0.9, -0.9)));
        assert!(!grid.contains(VoxelKey { i: 0, j: 0, k: u32::MAX }));
        let keys = grid.sorted_keys();
        assert_eq!(
            keys,
            vec![VoxelKey { i: 0, j: 0, k: 0 }, VoxelKey { i: 3, j: 0, k: 0 }, VoxelKey { i: 2, j: 4, k: 8 }]
        );
        assert_eq!(grid.cell_min(keys[2]), Point3::new(-0.5, 0.0, 1.0));
        assert!(grid.remove_key(keys[1]));
        assert_eq!(grid.occupied_neighbours(VoxelKey::new(1, 1, 1).unwrap(), Connectivity::Vertex26), vec![keys[0]]);
    }
}
