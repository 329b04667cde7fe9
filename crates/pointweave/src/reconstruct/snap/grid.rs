//! Voxel and corner keys of the snapping grid, and the six face directions.
//!
//! A voxel `(i, j, k)` is the cube `origin + h·[i, i+1] × [j, j+1] × [k, k+1]`; its key packs i in
//! bits 0–20, j in 21–41 and k in 42–62 (the layout of [`crate::spatial::VoxelKey::pack`]).
//! Corner (grid vertex) keys use the same packing of the corner's integer coordinates. The grid
//! keeps a margin of [`MARGIN`] empty cells on every side of the data, so that the neighbours
//! and corners of every black voxel have valid keys and stepping never wraps around.

use crate::types::Point3;

/// Bits per axis.
pub(crate) const BITS: u32 = 21;
/// Cells per axis.
pub(crate) const CELLS: u64 = 1 << BITS;
const MASK: u64 = CELLS - 1;
/// Empty cells kept on every side of the data.
pub(crate) const MARGIN: u64 = 3;

/// Packs integer coordinates (each below [`CELLS`]).
#[inline]
pub(crate) fn pack(i: u64, j: u64, k: u64) -> u64 {
    i | (j << BITS) | (k << (2 * BITS))
}

/// The integer coordinates of a key.
#[inline]
pub(crate) fn unpack(key: u64) -> [u64; 3] {
    [key & MASK, (key >> BITS) & MASK, (key >> (2 * BITS)) & MASK]
}

/// The key one step along direction `dir` (0: +x, 1: −x, 2: +y, 3: −y, 4: +z, 5: −z).
#[inline]
pub(crate) fn step(key: u64, dir: u8) -> u64 {
    let unit = 1u64 << (BITS * u32::from(dir / 2));
    if dir.is_multiple_of(2) {
        key + unit
    } else {
        key - unit
    }
}

/// The opposite direction.
#[inline]
pub(crate) fn opposite(dir: u8) -> u8 {
    dir ^ 1
}

/// The unit vector of a direction.
pub(crate) fn dir_vector(dir: u8) -> Point3 {
    let mut v = [0.0; 3];
    v[usize::from(dir / 2)] = if dir.is_multiple_of(2) { 1.0 } else { -1.0 };
    Point3::from_array(v)
}

/// Lexicographic `(x, y, z)` order of keys: x most significant.
#[inline]
pub(crate) fn xyz_order(key: u64) -> (u64, u64, u64) {
    let [i, j, k] = unpack(key);
    (i, j, k)
}

/// The snapping grid: origin and voxel size.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid {
    /// Minimum corner of voxel (0, 0, 0).
    pub origin: Point3,
    /// Voxel edge length.
    pub h: f64,
}

impl Grid {
    /// Position of a corner key.
    #[inline]
    pub(crate) fn corner_position(&self, corner: u64) -> Point3 {
        let [i, j, k] = unpack(corner);
        self.origin + Point3::new(i as f64, j as f64, k as f64) * self.h
    }

    /// The continuous cell coordinates of `p` (not floored).
    #[inline]
    pub(crate) fn cell_coords(&self, p: Point3) -> Point3 {
        (p - self.origin) / self.h
    }
}

/// The four corners of face `(cell, dir)`, counter-clockwise seen from outside (along `dir`).
pub(crate) fn face_corners(cell: u64, dir: u8) -> [u64; 4] {
    let a = usize::from(dir / 2);
    let (u, w) = ((a + 1) % 3, (a + 2) % 3);
    let mut base = unpack(cell);
    if dir.is_multiple_of(2) {
        base[a] += 1;
    }
    let at = |du: u64, dw: u64| {
        let mut c = base;
        c[u] += du;
        c[w] += dw;
        pack(c[0], c[1], c[2])
    };
    if dir.is_multiple_of(2) {
        [at(0, 0), at(1, 0), at(1, 1), at(0, 1)]
    } else {
        [at(0, 0), at(0, 1), at(1, 1), at(1, 0)]
    }
}

/// The four directions perpendicular to `dir`, in a fixed order.
pub(crate) fn side_directions(dir: u8) -> [u8; 4] {
    let a = dir / 2;
    let (u, w) = ((a + 1) % 3, (a + 2) % 3);
    [2 * u, 2 * u + 1, 2 * w, 2 * w + 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_step_and_corners_agree() {
        let key = pack(5, 6, 7);
        assert_eq!(unpack(key), [5, 6, 7]);
        assert_eq!(unpack(step(key, 0)), [6, 6, 7]);
        assert_eq!(unpack(step(key, 3)), [5, 5, 7]);
        assert_eq!(unpack(step(key, 5)), [5, 6, 6]);
        for dir in 0..6u8 {
            let corners = face_corners(key, dir).map(|c| {
                let [i, j, k] = unpack(c);
                Point3::new(i as f64, j as f64, k as f64)
            });
            // Counter-clockwise seen from outside: the quad normal points along dir.
            let n = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
            assert!((n - dir_vector(dir)).length() < 1e-12, "dir {dir}: {n:?}");
            // The face lies on the cell's side `dir`.
            let centre = (corners[0] + corners[2]) * 0.5;
            let cell_centre = Point3::new(5.5, 6.5, 7.5);
            assert!((centre - cell_centre - dir_vector(dir) * 0.5).length() < 1e-12);
        }
    }
}
