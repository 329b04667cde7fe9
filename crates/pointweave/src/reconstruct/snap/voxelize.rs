//! Conservative voxelization of the Delaunay cover (ALGORITHMS.md §8.2, the exact route): every
//! voxel that a cover triangle touches is black. For each triangle the voxels of its bounding box
//! are tested with the separating-axis triangle/box test (3 box axes, the triangle normal, the
//! 9 edge × axis cross products), with the box grown by a relative 1e-9 so that rounding can
//! only add voxels. No sampling gaps: a 6-connected chain of white voxels cannot cross a cover
//! without gaps (Jordan–Brouwer), so leaks come only from gaps in the cover itself.

use rayon::prelude::*;

use super::grid::{pack, Grid};
use crate::types::Point3;

/// Whether the triangle `v` (coordinates relative to the box centre) overlaps the axis-aligned
/// cube of half edge `e` centred at the origin.
pub(crate) fn triangle_box_overlap(v: [Point3; 3], e: f64) -> bool {
    // Box axes.
    for axis in [Point3::X, Point3::Y, Point3::Z] {
        let (lo, hi) = min_max([v[0].dot(axis), v[1].dot(axis), v[2].dot(axis)]);
        if lo > e || hi < -e {
            return false;
        }
    }
    let f = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    // Triangle normal.
    let n = f[0].cross(f[1]);
    let r = e * (n.x.abs() + n.y.abs() + n.z.abs());
    if n.dot(v[0]).abs() > r {
        return false;
    }
    // Edge × axis cross products.
    for unit in [Point3::X, Point3::Y, Point3::Z] {
        for fj in f {
            let a = unit.cross(fj);
            if a == Point3::ZERO {
                continue;
            }
            let (lo, hi) = min_max([v[0].dot(a), v[1].dot(a), v[2].dot(a)]);
            let r = e * (a.x.abs() + a.y.abs() + a.z.abs());
            if lo > r || hi < -r {
                return false;
            }
        }
    }
    true
}

fn min_max(x: [f64; 3]) -> (f64, f64) {
    (x[0].min(x[1]).min(x[2]), x[0].max(x[1]).max(x[2]))
}

/// The voxels of the bounding box of triangle `t` (inclusive integer ranges per axis).
pub(crate) fn bbox_cells(grid: &Grid, t: [Point3; 3]) -> [(u64, u64); 3] {
    let a = grid.cell_coords(t[0]);
    let b = grid.cell_coords(t[1]);
    let c = grid.cell_coords(t[2]);
    let lo = a.min(b).min(c);
    let hi = a.max(b).max(c);
    // A point on a cell face belongs to both cells: extend by a hair on both sides.
    let eps = 1e-9;
    [0, 1, 2].map(|axis| ((lo[axis] - eps).floor().max(0.0) as u64, (hi[axis] + eps).floor().max(0.0) as u64))
}

/// Number of voxels in the bounding boxes of all triangles (an upper bound on the work).
pub(crate) fn bbox_volume(grid: &Grid, triangles: &[[Point3; 3]]) -> u64 {
    triangles.par_iter().map(|&t| bbox_cells(grid, t).iter().map(|(lo, hi)| hi - lo + 1).product::<u64>()).sum()
}

/// The sorted, deduplicated keys of the voxels touched by `triangles`.
pub(crate) fn voxelize(grid: &Grid, triangles: &[[Point3; 3]]) -> Vec<u64> {
    let e = 0.5 * grid.h * (1.0 + 1e-9);
    let mut keys: Vec<u64> = triangles
        .par_chunks(4096)
        .flat_map_iter(|chunk| {
            let mut local = Vec::new();
            for &t in chunk {
                let [(i0, i1), (j0, j1), (k0, k1)] = bbox_cells(grid, t);
                for k in k0..=k1 {
                    for j in j0..=j1 {
                        for i in i0..=i1 {
                            let centre = grid.origin + (Point3::new(i as f64, j as f64, k as f64) + 0.5) * grid.h;
                            if triangle_box_overlap(t.map(|p| p - centre), e) {
                                local.push(pack(i, j, k));
                            }
                        }
                    }
                }
            }
            local.sort_unstable();
            local.dedup();
            local
        })
        .collect();
    keys.par_sort_unstable();
    keys.dedup();
    keys
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: sample the triangle densely; every sample's cell must be black.
    #[test]
    fn every_point_of_a_triangle_lies_in_a_black_voxel() {
        let grid = Grid { origin: Point3::new(-1.0, -1.0, -1.0), h: 0.0731 };
        let tris = [
            [Point3::new(0.1, 0.2, 0.3), Point3::new(0.9, 0.25, 0.1), Point3::new(0.4, 0.8, 0.7)],
            [Point3::new(0.0, 0.0, 0.0), Point3::new(0.5, 0.0, 0.0), Point3::new(0.0, 0.5, 0.0)],
            [Point3::new(0.3, 0.3, 0.3), Point3::new(0.31, 0.3, 0.3), Point3::new(0.3, 0.31, 0.9)],
        ];
        let black: rustc_hash::FxHashSet<u64> = voxelize(&grid, &tris).into_iter().collect();
        for t in tris {
            for a in 0..=60 {
                for b in 0..=(60 - a) {
                    let (u, v) = (a as f64 / 60.0, b as f64 / 60.0);
                    let p = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
                    let c = grid.cell_coords(p).floor();
                    assert!(black.contains(&pack(c.x as u64, c.y as u64, c.z as u64)), "{p:?}");
                }
            }
        }
        // And it is not the whole bounding box: a thin diagonal triangle leaves cells out.
        let total = bbox_volume(&grid, &tris[..1]);
        let marked = voxelize(&grid, &tris[..1]).len() as u64;
        assert!(marked < total, "{marked} of {total}");
    }

    #[test]
    fn separating_axes_reject_and_accept() {
        let e = 0.5;
        let near = [Point3::new(0.4, 0.4, 0.4), Point3::new(2.0, 0.4, 0.4), Point3::new(0.4, 2.0, 0.4)];
        assert!(triangle_box_overlap(near, e));
        // Cuts past the corner along the (1,1,1) diagonal: only the edge-axis test separates.
        let corner = [Point3::new(1.2, 0.0, 0.3), Point3::new(0.0, 1.2, 0.3), Point3::new(1.2, 1.2, 0.3)];
        assert!(!triangle_box_overlap(corner, e));
        let far = [Point3::new(3.0, 0.0, 0.0), Point3::new(4.0, 0.0, 0.0), Point3::new(3.0, 1.0, 0.0)];
        assert!(!triangle_box_overlap(far, e));
    }
}
