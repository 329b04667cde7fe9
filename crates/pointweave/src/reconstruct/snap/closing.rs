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

use super::grid::BITS;

/// The closing of the sorted key set `sorted` (module docs): returns the new sorted keys.
///
/// A step along an axis adds or subtracts one constant from every key (the grid's margin keeps
/// it from wrapping), so a shifted sorted set is still sorted: each dilation pass is a merge of
/// three sorted runs and each erosion pass a walk of two cursors, linear in the set's size (a
/// sort and a hash set per pass took 6.3 s of a 1M-point torus; these take a fraction of it).
pub(crate) fn close(sorted: &[u64]) -> Vec<u64> {
    let units = [1u64, 1 << BITS, 1 << (2 * BITS)];
    let mut set = sorted.to_vec();
    for &unit in &units {
        set = dilate(&set, unit);
    }
    for &unit in &units {
        set = erode(&set, unit);
    }
    // A closing by a box that contains its centre is extensive: every original voxel is kept.
    set
}

/// `set ∪ (set − unit) ∪ (set + unit)` of a sorted, duplicate-free set, sorted.
fn dilate(set: &[u64], unit: u64) -> Vec<u64> {
    let n = set.len();
    let mut out = Vec::with_capacity(n + n / 2);
    let (mut a, mut b, mut c) = (0, 0, 0);
    loop {
        let va = if a < n { set[a] - unit } else { u64::MAX };
        let vb = if b < n { set[b] } else { u64::MAX };
        let vc = if c < n { set[c] + unit } else { u64::MAX };
        let m = va.min(vb).min(vc);
        if m == u64::MAX {
            break;
        }
        if out.last() != Some(&m) {
            out.push(m);
        }
        a += usize::from(va == m);
        b += usize::from(vb == m);
        c += usize::from(vc == m);
    }
    out
}

/// The keys `k` of a sorted set with both `k − unit` and `k + unit` in it, sorted.
fn erode(set: &[u64], unit: u64) -> Vec<u64> {
    let (mut below, mut above) = (0, 0);
    let mut out = Vec::with_capacity(set.len());
    for &k in set {
        while set[below] < k - unit {
            below += 1;
        }
        while above < set.len() && set[above] < k + unit {
            above += 1;
        }
        if set[below] == k - unit && above < set.len() && set[above] == k + unit {
            out.push(k);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::grid::pack;
    use super::*;
    use rustc_hash::FxHashSet;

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

    /// The closing by sorts and hash sets (the definition, one pass per axis and direction).
    fn close_by_sets(sorted: &[u64]) -> Vec<u64> {
        let mut set: Vec<u64> = sorted.to_vec();
        for axis in 0..3u8 {
            let mut grown: Vec<u64> = set
                .iter()
                .flat_map(|&k| [super::super::grid::step(k, 2 * axis + 1), k, super::super::grid::step(k, 2 * axis)])
                .collect();
            grown.sort_unstable();
            grown.dedup();
            set = grown;
        }
        for axis in 0..3u8 {
            let member: FxHashSet<u64> = set.iter().copied().collect();
            set.retain(|&k| {
                member.contains(&super::super::grid::step(k, 2 * axis))
                    && member.contains(&super::super::grid::step(k, 2 * axis + 1))
            });
        }
        set
    }

    #[test]
    fn the_linear_closing_equals_the_definition_on_random_sets() {
        // Random blobs and sheets in a 40³ box inside the margin, seeded.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = |m: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % m
        };
        for density in [5u64, 30, 70] {
            let mut keys: Vec<u64> = (0..4000)
                .filter_map(|_| {
                    let (i, j, k) = (4 + next(40), 4 + next(40), 4 + next(40));
                    (next(100) < density).then(|| pack(i, j, k))
                })
                .collect();
            keys.extend((4..44).flat_map(|i| (4..44).map(move |j| pack(i, j, 20))));
            keys.sort_unstable();
            keys.dedup();
            assert_eq!(close(&keys), close_by_sets(&keys), "density {density}");
        }
    }
}
