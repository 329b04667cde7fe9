//! Morphological closing of the black voxel set by the 3×3×3 box: a dilation by one voxel, then
//! an erosion by one voxel, each as three passes along the axes.
//!
//! The Delaunay cover of a randomly sampled cloud has gaps: where five or more points are nearly
//! cocircular around a large empty circle, the local triangulations of the points around it
//! choose differently and no fan covers the middle (seen on a 1M-point random torus: a gap of
//! about 1.7 spacings across, two spacings from the nearest point). A gap wider than the black
//! shell's thickness lets the outside in. The closing fills every hole of the shell up to about
//! two voxels across and gives back the shell's thickness elsewhere, so the outer surface stays
//! where it was; it also fills concave slots narrower than about three voxels, which a grid
//! that fine could not resolve anyway.

use rayon::prelude::*;
use rustc_hash::FxHashSet;

use super::grid::step;

/// The closing of the sorted key set `sorted` (module docs): returns the new sorted keys.
pub(crate) fn close(sorted: &[u64]) -> Vec<u64> {
    let mut set = sorted.to_vec();
    for axis in 0..3u8 {
        let mut grown: Vec<u64> =
            set.par_iter().flat_map_iter(|&k| [step(k, 2 * axis + 1), k, step(k, 2 * axis)]).collect();
        grown.par_sort_unstable();
        grown.dedup();
        set = grown;
    }
    for axis in 0..3u8 {
        let member: FxHashSet<u64> = set.iter().copied().collect();
        set = set
            .par_iter()
            .copied()
            .filter(|&k| member.contains(&step(k, 2 * axis)) && member.contains(&step(k, 2 * axis + 1)))
            .collect();
    }
    // A closing by a box that contains its centre is extensive: every original voxel is kept.
    set
}

#[cfg(test)]
mod tests {
    use super::super::grid::pack;
    use super::*;

    #[test]
    fn a_hole_of_two_voxels_in_a_sheet_is_filled_and_the_sheet_keeps_its_thickness() {
        let mut keys = Vec::new();
        for j in 5..25u64 {
            for i in 5..25u64 {
                if !((12..14).contains(&i) && (12..14).contains(&j)) {
                    keys.push(pack(i, j, 10));
                }
            }
        }
        keys.sort_unstable();
        let closed = close(&keys);
        let set: FxHashSet<u64> = closed.iter().copied().collect();
        assert!(set.contains(&pack(12, 12, 10)) && set.contains(&pack(13, 13, 10)));
        // Nothing grew above or below the sheet, nor past its rim.
        assert!(closed.iter().all(|&k| super::super::grid::unpack(k)[2] == 10));
        assert_eq!(closed.len(), 400);
        assert!(keys.iter().all(|k| set.contains(k)), "the closing keeps every original voxel");
    }
}
